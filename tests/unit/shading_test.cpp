// The PRT shading function (shaders/common/shading.h, docs/rendering.md "Shading function") on the CPU:
// against a brute-force double-precision reference that rotates each lobe's SH explicitly
// (g*_l Y_lm(TBN s_l) for every m, basis through angles) and dots it with the lighting; rotation
// invariance (frame and lighting rotated together); a Lambertian closed form; and bad input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/shading.h"
#include "support/sh_oracle.h"
#include "support/shading_cases.h"

namespace pelt::test {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxBands = shader::SH_MAX_BANDS;

double sh_oracle(int l, int m, glm::dvec3 w) {
    return oracle::sh(l, m, w.x, w.y, w.z);
}

struct Light {
    glm::vec3 direction;
    glm::vec3 radiance;
};

std::vector<Light> random_lights(std::mt19937& rng) {
    std::uniform_int_distribution<int> count(1, 4);
    std::uniform_real_distribution<float> e(0.0f, 5.0f);
    std::vector<Light> lights(size_t(count(rng)));
    for (Light& light : lights) {
        light = {random_unit(rng), glm::vec3(e(rng), e(rng), e(rng))};
    }
    return lights;
}

// Directional lights plus a constant ambient, `rotation` applied to every direction.
engine::ShLighting make_lighting(const std::vector<Light>& lights, uint32_t bands,
                                 const glm::mat3& rotation = glm::mat3(1.0f)) {
    engine::ShLighting out = engine::constant_ambient(glm::vec3(0.2f, 0.3f, 0.4f), bands);
    for (const Light& light : lights) {
        const engine::ShLighting d =
            engine::directional_light(rotation * light.direction, light.radiance, bands);
        for (size_t i = 0; i < out.coefficients.size(); ++i) {
            out.coefficients[i] += d.coefficients[i];
        }
    }
    return out;
}

struct Shaded {
    glm::dvec3 radiance;
    glm::dvec3 magnitude; // albedo * sum of |band terms| bound: the scale of the case's rounding error
};

// The reference, in double: each lobe rotated explicitly to g*_l Y_lm(normalize(TBN s_l)) for all m.
Shaded reference(const engine::ShadingCase& c, const engine::ShLighting& lighting) {
    const auto coeff = [&](int i) {
        return size_t(i) < lighting.coefficients.size() ? glm::dvec3(lighting.coefficients[size_t(i)])
                                                        : glm::dvec3(0.0);
    };
    glm::dvec3 sum = double(c.g0) * sh_oracle(0, 0, {0, 0, 1}) * coeff(0);
    glm::dvec3 magnitude = glm::abs(sum);
    const glm::dmat3 tbn(c.tbn);
    for (int l = 1; l < int(c.bands); ++l) {
        const glm::dvec4 lobe(c.lobes[size_t(l - 1)]);
        const glm::dvec3 axis = tbn * glm::dvec3(lobe.y, lobe.z, lobe.w);
        glm::dvec3 band(0.0);
        glm::dvec3 band_abs(0.0);
        for (int m = -l; m <= l; ++m) {
            const glm::dvec3 term = lobe.x * sh_oracle(l, m, axis) * coeff(l * l + l + m);
            band += term;
            band_abs += glm::abs(term);
        }
        sum += band;
        magnitude += band_abs;
    }
    const glm::dvec3 albedo(c.albedo);
    return {albedo * glm::max(sum, glm::dvec3(0.0)), albedo * magnitude};
}

glm::vec3 shade(const engine::ShadingCase& c, const engine::ShLighting& lighting) {
    glm::vec3 l[shader::SH_MAX_COEFFS] = {};
    for (size_t i = 0; i < lighting.coefficients.size(); ++i) {
        l[i] = lighting.coefficients[i];
    }
    glm::vec4 lobes[shader::SHADING_MAX_LOBES];
    std::copy(c.lobes.begin(), c.lobes.end(), lobes);
    return shader::shade_prt(lobes, c.g0, c.tbn, l, int(c.bands), c.albedo);
}

// |a - b| per channel over (magnitude + 1e-6), worst channel.
double scaled_error(glm::dvec3 a, glm::dvec3 b, glm::dvec3 magnitude) {
    double worst = 0.0;
    for (int ch = 0; ch < 3; ++ch) {
        worst = std::max(worst, std::abs(a[ch] - b[ch]) / (magnitude[ch] + 1e-6));
    }
    return worst;
}

TEST(Shading, BandEvaluationMatchesFullBasis) {
    std::mt19937 rng(7);
    double worst = 0.0;
    for (int trial = 0; trial < 500; ++trial) {
        const glm::vec3 d = random_unit(rng);
        float full[shader::SH_MAX_COEFFS];
        shader::sh_eval(d, kMaxBands, full);
        for (int l = 0; l < kMaxBands; ++l) {
            float y[shader::SH_MAX_BAND_WIDTH];
            shader::sh_eval_band(l, d, y);
            for (int m = -l; m <= l; ++m) {
                worst = std::max(worst, double(std::abs(y[l + m] - full[shader::sh_index(l, m)])));
            }
        }
    }
    std::printf("sh_eval_band vs sh_eval: max |difference| = %.2e\n", worst);
    EXPECT_LE(worst, 1e-6);
}

TEST(Shading, MatchesRotatedLobeReference) {
    std::mt19937 rng(2024);
    double worst = 0.0;
    int cases = 0;
    int clamped = 0;
    for (uint32_t light_bands = 1; light_bands <= uint32_t(kMaxBands); ++light_bands) {
        for (int set = 0; set < 4; ++set) {
            const engine::ShLighting lighting = make_lighting(random_lights(rng), light_bands);
            for (int i = 0; i < 100; ++i) {
                // Mostly the lighting's bands; some cases with more bands than the lighting has.
                const uint32_t bands = i % 5 == 4 ? uint32_t(1 + i % kMaxBands) : light_bands;
                const engine::ShadingCase c = random_case(rng, bands);
                const Shaded ref = reference(c, lighting);
                const glm::vec3 got = shade(c, lighting);
                const double err = scaled_error(glm::dvec3(got), ref.radiance, ref.magnitude);
                worst = std::max(worst, err);
                clamped += ref.radiance.r == 0.0 || ref.radiance.g == 0.0 || ref.radiance.b == 0.0;
                ++cases;
                ASSERT_LE(err, 1e-5) << "bands " << bands << ", lighting bands " << light_bands << ", case "
                                     << i;
            }
        }
    }
    std::printf("%d cases (%d with a clamped channel): max |shade_prt - reference| / magnitude = %.2e\n",
                cases, clamped, worst);
    EXPECT_GT(clamped, 0) << "the clamp at 0 was never exercised";
}

TEST(Shading, InvariantUnderJointRotation) {
    std::mt19937 rng(99);
    double worst = 0.0;
    for (uint32_t bands = 1; bands <= uint32_t(kMaxBands); ++bands) {
        for (int trial = 0; trial < 100; ++trial) {
            const std::vector<Light> lights = random_lights(rng);
            const glm::mat3 rotation = random_rotation(rng);
            const engine::ShLighting lighting = make_lighting(lights, bands);
            const engine::ShLighting rotated_lighting = make_lighting(lights, bands, rotation);
            engine::ShadingCase c = random_case(rng, bands);
            const glm::vec3 a = shade(c, lighting);
            const Shaded ref = reference(c, lighting);
            c.tbn = rotation * c.tbn;
            const glm::vec3 b = shade(c, rotated_lighting);
            const double err = scaled_error(glm::dvec3(a), glm::dvec3(b), ref.magnitude);
            worst = std::max(worst, err);
            ASSERT_LE(err, 1e-4) << "bands " << bands << ", trial " << trial;
        }
    }
    std::printf("joint rotation: max |before - after| / magnitude = %.2e\n", worst);
}

// The clamped cosine max(0, N.w) as lobes on N: g*_l = 2 pi integral_0^1 x P_l(x) dx (its zonal
// coefficients over Y_l0(+z), docs/conventions.md "Real spherical harmonics"), i.e. pi, 2 pi / 3, pi / 4, 0,
// -pi / 24. A directional light of radiance E along N (directional_light's normalisation, docs/lighting.md)
// then gives exactly pi E albedo.
TEST(Shading, LambertianFacingLight) {
    const float g[] = {float(kPi), float(2.0 * kPi / 3.0), float(kPi / 4.0), 0.0f, float(-kPi / 24.0)};
    std::mt19937 rng(5);
    for (int trial = 0; trial < 20; ++trial) {
        engine::ShadingCase c;
        c.bands = 5;
        c.g0 = g[0];
        for (int l = 1; l < 5; ++l) {
            c.lobes[size_t(l - 1)] = glm::vec4(g[l], 0.0f, 0.0f, 1.0f); // axis = +z = N in the tangent frame
        }
        c.tbn = random_frame(rng);
        c.albedo = glm::vec3(0.8f, 0.5f, 0.2f);
        const glm::vec3 e(1.0f, 2.0f, 3.0f);
        const glm::vec3 got =
            shade(c, engine::directional_light(c.tbn[2], e, 5, engine::LightNormalization::clamped_cosine));
        const glm::vec3 want = float(kPi) * e * c.albedo;
        for (int ch = 0; ch < 3; ++ch) {
            EXPECT_NEAR(got[ch], want[ch], 1e-5 * want[ch]) << "trial " << trial << ", channel " << ch;
        }
    }
}

TEST(Shading, CpuProbeRejectsBadInput) {
    const engine::ShLighting lighting = engine::constant_ambient(glm::vec3(1.0f), 3);
    for (uint32_t bands : {0u, 9u}) {
        engine::ShadingCase c;
        c.bands = bands;
        const engine::ShadingCase cases[] = {engine::ShadingCase{}, c};
        try {
            engine::shade_probe_cpu(cases, lighting);
            ADD_FAILURE() << "bands " << bands << " accepted";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("case 1"), std::string::npos) << e.what();
        }
    }
    engine::ShLighting bad = lighting;
    bad.coefficients.pop_back();
    EXPECT_THROW(engine::shade_probe_cpu({}, bad), Error);
    bad.bands = 9;
    bad.coefficients.assign(81, glm::vec3(0.0f));
    EXPECT_THROW(engine::shade_probe_cpu({}, bad), Error);
}

TEST(Shading, CpuProbeMatchesShadeFunction) {
    std::mt19937 rng(3);
    const engine::ShLighting lighting = make_lighting(random_lights(rng), 6);
    std::vector<engine::ShadingCase> cases;
    for (int i = 0; i < 200; ++i) {
        cases.push_back(random_case(rng, uint32_t(1 + i % kMaxBands)));
    }
    const std::vector<glm::vec3> got = engine::shade_probe_cpu(cases, lighting);
    ASSERT_EQ(got.size(), cases.size());
    for (size_t i = 0; i < cases.size(); ++i) {
        EXPECT_EQ(got[i], shade(cases[i], lighting)) << "case " << i;
    }
}

} // namespace
} // namespace pelt::test
