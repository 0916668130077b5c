// The directional lights' refitted transfer (docs/rendering.md "Direct lights", shaders/common/direct_light.h
// transfer_fit_toward, engine/src/direct_light.cpp): transfers whose fit is known in closed form (a constant
// over the light's directions, the bare skin's cosine), the SH transfer itself at off-cap weight 1, an
// independent brute-force weighted least-squares fit, the skin's horizon against the bent slab's geometry,
// and the arguments it refuses.
#include "common/cxx.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/core/sphere_points.h"
#include "pelt/engine/direct_light.h"

namespace {

namespace ps = pelt::shader;
namespace engine = pelt::engine;

constexpr int kFitted = 5; // the default fur's bands
constexpr int kCoeffs = kFitted * kFitted;

// The SH coefficients t_l0 (l < bands) of a function of z alone, value(z) on z > horizon and 0 below, by the
// midpoint rule in z in double (2 pi integral Y_l0(z) value(z) dz).
std::array<double, kFitted> zonal_coefficients(double horizon, int bands, double (*value)(double)) {
    std::array<double, kFitted> t{};
    constexpr int steps = 200000;
    const double dz = (1.0 - horizon) / steps;
    for (int i = 0; i < steps; ++i) {
        const double z = horizon + (i + 0.5) * dz;
        float y[ps::SH_MAX_COEFFS] = {};
        ps::sh_eval(ps::vec3(float(std::sqrt(1.0 - z * z)), 0.0f, float(z)), bands, y);
        for (int l = 0; l < bands; ++l) {
            t[size_t(l)] += 2.0 * std::numbers::pi * dz * double(y[l * l + l]) * value(z);
        }
    }
    return t;
}

// The lobes of a zonal transfer about the normal: axis z, g*_l = t_l0 / Y_l0(z), g*_0 = t_00 / Y_00.
struct Lobes {
    ps::vec4 lobes[ps::SHADING_MAX_LOBES] = {};
    float g0 = 0.0f;
};

Lobes zonal_lobes(const std::array<double, kFitted>& t, int bands) {
    float y[ps::SH_MAX_COEFFS] = {};
    ps::sh_eval(ps::vec3(0.0f, 0.0f, 1.0f), bands, y);
    Lobes out;
    out.g0 = float(t[0] / y[0]);
    for (int l = 1; l < bands; ++l) {
        out.lobes[l - 1] = ps::vec4(float(t[size_t(l)] / y[l * l + l]), 0.0f, 0.0f, 1.0f);
    }
    return out;
}

float fit_at(const Lobes& v, glm::vec3 d, int bands, const engine::DirectLightFit& fit) {
    ps::vec4 rows[ps::DIRECT_FIT_ROWS];
    std::copy(fit.begin(), fit.end(), rows);
    return ps::transfer_fit_toward(v.lobes, v.g0, d, bands, rows);
}

// How closely the fit over the cap alone reproduces a function in its space: float rounding of the lobes
// through W^-1, whose condition grows with the bands.
double tolerance(int bands) {
    return bands <= 3 ? 2e-5 : 1e-3;
}

double half_value(double) {
    return 0.5;
}

double cosine_value(double z) {
    return z;
}

TEST(DirectLightFit, ConstantOverTheCapIsReproduced) {
    // T = 1/2 wherever a light can arrive, 0 below the horizon: a constant is in the fit's space, so the fit
    // over the cap alone (off-cap weight 0) returns it exactly, whatever the ringing of the SH transfer.
    // Up to 4 bands: W^-1 without weight off the cap grows ill-conditioned with the bands, and the lobes'
    // float rounding comes back as 2e-4 at 4 bands over the hemisphere and 7e-3 at 5 (one reason the
    // renderer's weight is not 0): tolerance() above.
    for (const int bands : {2, 3, 4}) {
        for (const double horizon : {0.0, -0.35}) {
            const Lobes v = zonal_lobes(zonal_coefficients(horizon, bands, half_value), bands);
            const engine::DirectLightFit fit =
                engine::direct_light_fit(uint32_t(bands), float(horizon), 0.0f);
            double worst = 0.0;
            for (const glm::vec3 d : pelt::fibonacci_sphere(2000)) {
                const float f = fit_at(v, d, bands, fit);
                worst = std::max(worst, std::abs(double(f) - (d.z > horizon ? 0.5 : 0.0)));
            }
            EXPECT_LT(worst, tolerance(bands)) << bands << " bands, horizon " << horizon;
            std::printf("[ measured ] constant 1/2, %d bands, horizon %.2f: worst |f - T| %.2e\n", bands,
                        horizon, worst);
            // The SH transfer of the same voxel rings: the point evaluation the fit replaces.
            const float at_zenith = ps::transfer_toward(v.lobes, v.g0, ps::vec3(0.0f, 0.0f, 1.0f), bands);
            if (bands == 4 && horizon == 0.0) {
                EXPECT_GT(std::abs(at_zenith - 0.5f), 0.02f) << "the SH transfer at the zenith";
            }
        }
    }
}

TEST(DirectLightFit, BareSkinIsItsCosine) {
    // The clamped cosine max(0, z) over the flat skin's hemisphere is z on the cap, in the fit's space (up
    // to 4 bands, as above).
    for (const int bands : {2, 3, 4}) {
        const Lobes v = zonal_lobes(zonal_coefficients(0.0, bands, cosine_value), bands);
        const engine::DirectLightFit fit = engine::direct_light_fit(uint32_t(bands), 0.0f, 0.0f);
        double worst = 0.0;
        for (const glm::vec3 d : pelt::fibonacci_sphere(2000)) {
            worst = std::max(worst, std::abs(double(fit_at(v, d, bands, fit)) - std::max(double(d.z), 0.0)));
        }
        EXPECT_LT(worst, tolerance(bands)) << bands << " bands";
    }
}

// Lobes of a transfer near 1/2 with random axes and coefficients small enough that f stays inside (0, 1).
Lobes random_lobes(std::mt19937& rng) {
    std::uniform_real_distribution<float> g(-0.4f, 0.4f);
    std::normal_distribution<float> n(0.0f, 1.0f);
    Lobes v;
    v.g0 = 0.5f * 4.0f * std::numbers::pi_v<float>;
    for (int l = 1; l < kFitted; ++l) {
        v.lobes[l - 1] = ps::vec4(g(rng), glm::normalize(glm::vec3(n(rng), n(rng), n(rng))));
    }
    return v;
}

TEST(DirectLightFit, OffCapWeightOneIsTheShTransfer) {
    std::mt19937 rng(7);
    const engine::DirectLightFit fit = engine::direct_light_fit(kFitted, -0.2f, 1.0f);
    for (int trial = 0; trial < 20; ++trial) {
        const Lobes v = random_lobes(rng);
        for (const glm::vec3 d : pelt::fibonacci_sphere(300)) {
            if (d.z > -0.2f) {
                EXPECT_NEAR(fit_at(v, d, kFitted, fit), ps::transfer_toward(v.lobes, v.g0, d, kFitted),
                            2e-5f);
            }
        }
    }
}

TEST(DirectLightFit, MatchesABruteForceWeightedLeastSquaresFit) {
    // W = integral of weight(w) Y_i Y_j over 400 000 Fibonacci directions (weight 1 above the horizon,
    // lambda below), c = W^-1 t in double by Gaussian elimination over all 25 coefficients, then the m != 0
    // ones put back to t's (the renderer refits the zonal part, whose coefficients are the full fit's: W has
    // no block coupling m = 0 to the rest), f = c . Y(d): computed without the cap's symmetry, the zonal
    // form or the Gauss-Legendre rule.
    constexpr float horizon = -0.25f;
    constexpr float lambda = 0.1f;
    std::vector<double> w(size_t(kCoeffs) * kCoeffs, 0.0);
    const std::vector<glm::vec3> quadrature = pelt::fibonacci_sphere(400000);
    for (const glm::vec3 d : quadrature) {
        float y[ps::SH_MAX_COEFFS] = {};
        ps::sh_eval(d, kFitted, y);
        const double weight =
            (d.z > horizon ? 1.0 : double(lambda)) * 4.0 * std::numbers::pi / quadrature.size();
        for (int i = 0; i < kCoeffs; ++i) {
            for (int j = 0; j < kCoeffs; ++j) {
                w[size_t(i * kCoeffs + j)] += weight * double(y[i]) * double(y[j]);
            }
        }
    }
    const engine::DirectLightFit fit = engine::direct_light_fit(kFitted, horizon, lambda);
    std::mt19937 rng(11);
    double worst = 0.0;
    int inside = 0;
    int count = 0;
    for (int trial = 0; trial < 10; ++trial) {
        const Lobes v = random_lobes(rng);
        // t = the lobes' SH coefficients, g*_l Y_lm(a_l).
        std::vector<double> a = w;
        std::vector<double> c(size_t(kCoeffs), 0.0);
        float ya[ps::SH_MAX_COEFFS] = {};
        c[0] = double(v.g0) / std::sqrt(4.0 * std::numbers::pi);
        for (int l = 1; l < kFitted; ++l) {
            ps::sh_eval(glm::vec3(v.lobes[l - 1].y, v.lobes[l - 1].z, v.lobes[l - 1].w), kFitted, ya);
            for (int m = -l; m <= l; ++m) {
                c[size_t(l * l + l + m)] = double(v.lobes[l - 1].x) * double(ya[l * l + l + m]);
            }
        }
        const std::vector<double> t = c;
        for (int p = 0; p < kCoeffs; ++p) {
            for (int r = p + 1; r < kCoeffs; ++r) {
                const double f = a[size_t(r * kCoeffs + p)] / a[size_t(p * kCoeffs + p)];
                for (int k = p; k < kCoeffs; ++k) {
                    a[size_t(r * kCoeffs + k)] -= f * a[size_t(p * kCoeffs + k)];
                }
                c[size_t(r)] -= f * c[size_t(p)];
            }
        }
        for (int p = kCoeffs; p-- > 0;) {
            for (int k = p + 1; k < kCoeffs; ++k) {
                c[size_t(p)] -= a[size_t(p * kCoeffs + k)] * c[size_t(k)];
            }
            c[size_t(p)] /= a[size_t(p * kCoeffs + p)];
        }
        for (int l = 0; l < kFitted; ++l) {
            for (int m = -l; m <= l; ++m) {
                if (m != 0) {
                    c[size_t(l * l + l + m)] = t[size_t(l * l + l + m)];
                }
            }
        }
        for (const glm::vec3 d : pelt::fibonacci_sphere(500)) {
            if (!(d.z > horizon)) {
                EXPECT_EQ(fit_at(v, d, kFitted, fit), 0.0f) << "below the horizon";
                continue;
            }
            float y[ps::SH_MAX_COEFFS] = {};
            ps::sh_eval(d, kFitted, y);
            double expected = 0.0;
            for (int i = 0; i < kCoeffs; ++i) {
                expected += c[size_t(i)] * double(y[i]);
            }
            ++count;
            inside += expected > 0.0 && expected < 1.0;
            worst = std::max(worst,
                             std::abs(double(fit_at(v, d, kFitted, fit)) - std::clamp(expected, 0.0, 1.0)));
        }
    }
    EXPECT_GT(inside, count * 3 / 4) << "most values unclamped, so that the comparison bites";
    EXPECT_LT(worst, 1e-3);
    std::printf("[ measured ] against the brute-force fit: worst %.2e over %d directions\n", worst, count);
}

TEST(DirectLightFit, HorizonIsWhereARayGrazesTheBentSkin) {
    pelt::bake::BakeConfig config = pelt::bake::default_config();
    EXPECT_EQ(engine::direct_light_horizon(config, 0), 0.0f) << "the flat slab";
    config.transfer.below = pelt::bake::Below::open;
    EXPECT_EQ(engine::direct_light_horizon(config, 3), -1.0f) << "nothing blocks";
    config.transfer.below = pelt::bake::Below::opaque;
    config.transfer.curvature = 0.3f;
    const double height = config.volume.height;
    const double rho = height / config.transfer.curvature;
    const uint32_t levels = config.volume.size[2];
    for (uint32_t k = 0; k < levels; ++k) {
        // The ray from the level's centre at the horizon's cosine passes the skin's sphere at distance rho.
        const double z0 = engine::direct_light_horizon(config, k);
        ASSERT_LT(z0, 0.0);
        const double r = rho + (k + 0.5) * height / levels;
        const double closest = r * std::sqrt(1.0 - z0 * z0); // distance of the line from the sphere's centre
        EXPECT_NEAR(closest / rho, 1.0, 1e-6) << "level " << k;
    }
    EXPECT_THROW(engine::direct_light_horizon(config, levels), pelt::Error);
}

TEST(DirectLightFit, TableHoldsEveryLevel) {
    pelt::bake::BakeConfig config = pelt::bake::default_config();
    config.transfer.curvature = 0.1f;
    const std::vector<glm::vec4> table = engine::direct_light_fit_table(config);
    const size_t rows = std::tuple_size_v<engine::DirectLightFit>;
    ASSERT_EQ(table.size(), config.volume.size[2] * rows);
    for (uint32_t k = 0; k < config.volume.size[2]; ++k) {
        const engine::DirectLightFit fit =
            engine::direct_light_fit(config.transfer.bands, engine::direct_light_horizon(config, k));
        for (size_t r = 0; r < rows; ++r) {
            EXPECT_EQ(table[k * rows + r], fit[r]) << "level " << k << " row " << r;
        }
    }
    for (uint32_t bands = 1; bands <= uint32_t(ps::SH_MAX_BANDS); ++bands) {
        const int n = int(bands);
        const engine::DirectLightFit fit = engine::direct_light_fit(bands, -0.5f);
        EXPECT_EQ(fit[size_t(n * n / 4)][n * n % 4], -0.5f) << "the horizon after the block";
        EXPECT_LE(ps::direct_fit_rows(n), ps::DIRECT_FIT_ROWS);
    }
}

TEST(DirectLightFit, RefusesBadArguments) {
    EXPECT_THROW(engine::direct_light_fit(0, 0.0f), pelt::Error);
    EXPECT_THROW(engine::direct_light_fit(9, 0.0f), pelt::Error);
    EXPECT_THROW(engine::direct_light_fit(5, 1.0f), pelt::Error);
    EXPECT_THROW(engine::direct_light_fit(5, -1.5f), pelt::Error);
    EXPECT_THROW(engine::direct_light_fit(5, std::nanf("")), pelt::Error);
    EXPECT_THROW(engine::direct_light_fit(5, 0.0f, -0.1f), pelt::Error);
    EXPECT_THROW(engine::direct_light_fit(5, 0.0f, 1.5f), pelt::Error);
    EXPECT_NO_THROW(engine::direct_light_fit(8, -1.0f, 0.0f)) << "the whole sphere, 8 bands (5 fitted)";
}

} // namespace
