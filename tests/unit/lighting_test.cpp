// Tests of the SH lighting (engine/src/lighting.cpp, docs/lighting.md) on the CPU: environment
// projections of maps with known coefficients, the directional light's normalisation, the windows, the
// errors, and the shipped maps' DC terms against their independently decoded means.
#include "pelt/engine/lighting.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "support/scratch_dir.h"
#include <glm/gtc/matrix_transform.hpp>

namespace {

namespace fs = std::filesystem;
using pelt::engine::EnvironmentMap;
using pelt::engine::ShLighting;

constexpr double kPi = 3.14159265358979323846;
const double kSqrt4Pi = std::sqrt(4.0 * kPi);

// Zonal coefficients of max(0, z), l = 0..4 (docs/conventions.md "Real spherical harmonics").
constexpr double kClampedCosine[] = {0.886227, 1.023327, 0.495416, 0.0, -0.110778};

// A map whose pixel centres take f(direction), directions by the documented convention (computed here
// independently of the library, in double through the angles).
EnvironmentMap make_map(uint32_t height, const std::function<glm::vec3(double, double, double)>& f) {
    EnvironmentMap map;
    map.height = height;
    map.width = 2 * height;
    map.pixels.resize(size_t(map.width) * height);
    for (uint32_t y = 0; y < height; ++y) {
        const double theta = kPi * (y + 0.5) / height;
        for (uint32_t x = 0; x < map.width; ++x) {
            const double phi = 2.0 * kPi * (x + 0.5) / map.width;
            map.pixels[size_t(y) * map.width + x] =
                f(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
        }
    }
    return map;
}

using pelt::test::error_of;
using pelt::test::ScratchDir;

void write_exr(const fs::path& path, int width, int height, int channels, const std::vector<float>& data) {
    auto out = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(out);
    const OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::FLOAT);
    ASSERT_TRUE(out->open(path.string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, data.data()));
    ASSERT_TRUE(out->close());
}

TEST(Lighting, ConstantMapHasOnlyDc) {
    const glm::vec3 c(0.5f, 1.0f, 2.0f);
    const EnvironmentMap map = make_map(512, [&](double, double, double) { return c; });
    const ShLighting sh = pelt::engine::project_environment_cpu(map, 8);
    ASSERT_EQ(sh.bands, 8u);
    ASSERT_EQ(sh.coefficients.size(), 64u);
    double worst_dc = 0.0;
    double worst_other = 0.0;
    for (int ch = 0; ch < 3; ++ch) {
        const double dc = c[ch] * kSqrt4Pi;
        worst_dc = std::max(worst_dc, std::abs(sh.coefficients[0][ch] - dc) / dc);
        for (size_t i = 1; i < sh.coefficients.size(); ++i) {
            worst_other = std::max(worst_other, std::abs(double(sh.coefficients[i][ch])) / dc);
        }
    }
    std::printf("constant map 1024x512, 8 bands: DC rel. error %.2e, max |other| / DC %.2e\n", worst_dc,
                worst_other);
    EXPECT_LT(worst_dc, 1e-5);
    EXPECT_LT(worst_other, 1e-5);
}

TEST(Lighting, ClampedCosineMapGivesZonalCoefficients) {
    const EnvironmentMap map =
        make_map(256, [](double, double, double z) { return glm::vec3(float(std::max(0.0, z))); });
    const ShLighting sh = pelt::engine::project_environment_cpu(map, 5);
    double worst_zonal = 0.0;
    double worst_other = 0.0;
    for (int l = 0; l < 5; ++l) {
        for (int m = -l; m <= l; ++m) {
            const glm::vec3 c = sh.coefficients[size_t(l * l + l + m)];
            for (int ch = 0; ch < 3; ++ch) {
                if (m == 0) {
                    worst_zonal = std::max(worst_zonal, std::abs(c[ch] - kClampedCosine[l]));
                    EXPECT_NEAR(c[ch], kClampedCosine[l], 1e-3) << "l = " << l;
                } else {
                    worst_other = std::max(worst_other, std::abs(double(c[ch])));
                    EXPECT_NEAR(c[ch], 0.0, 1e-5) << "l = " << l << ", m = " << m;
                }
            }
        }
    }
    std::printf("max(0, z) map 512x256, 5 bands: max |zonal - A_l| %.2e, max |non-zonal| %.2e\n", worst_zonal,
                worst_other);
}

// The azimuth convention: phi from +x towards +y. max(0, x) and max(0, y) have band-1 coefficients
// A_1 sqrt(4 pi / 3) Y_1m(axis), i.e. -1.023327 on Y_1,1 (the x term) and on Y_1,-1 (the y term).
TEST(Lighting, AzimuthRunsFromXTowardsY) {
    const ShLighting sx = pelt::engine::project_environment_cpu(
        make_map(256, [](double x, double, double) { return glm::vec3(float(std::max(0.0, x))); }), 2);
    const ShLighting sy = pelt::engine::project_environment_cpu(
        make_map(256, [](double, double y, double) { return glm::vec3(float(std::max(0.0, y))); }), 2);
    EXPECT_NEAR(sx.coefficients[3].r, -1.023327, 1e-3);
    EXPECT_NEAR(sx.coefficients[1].r, 0.0, 1e-5);
    EXPECT_NEAR(sx.coefficients[2].r, 0.0, 1e-5);
    EXPECT_NEAR(sy.coefficients[1].r, -1.023327, 1e-3);
    EXPECT_NEAR(sy.coefficients[3].r, 0.0, 1e-5);
    EXPECT_NEAR(sy.coefficients[2].r, 0.0, 1e-5);
}

TEST(Lighting, CosWeightIntegralMatchesDirectXMath) {
    // DirectXMath's CosWtInt(5) = 1/4 + 1/2 + 5/16 - 3/32.
    EXPECT_DOUBLE_EQ(pelt::engine::cos_weight_integral(5), 0.96875);
    const double expected[] = {0.25,      0.75,      17.0 / 16,   17.0 / 16,
                               31.0 / 32, 31.0 / 32, 261.0 / 256, 261.0 / 256};
    for (uint32_t bands = 1; bands <= 8; ++bands) {
        EXPECT_DOUBLE_EQ(pelt::engine::cos_weight_integral(bands), expected[bands - 1]) << bands;
    }
    // The same sum from the zonal coefficients kClampedCosine: sum_l A_l Y_l0(+z).
    double sum = 0.0;
    for (int l = 0; l < 5; ++l) {
        sum += kClampedCosine[l] * std::sqrt((2.0 * l + 1.0) / (4.0 * kPi));
    }
    EXPECT_NEAR(sum, 0.96875, 2e-6);
}

TEST(Lighting, DirectionalLightAlongZIsZonal) {
    const glm::vec3 e(1.0f, 2.0f, 3.0f);
    const ShLighting sh = pelt::engine::directional_light(glm::vec3(0.0f, 0.0f, 2.5f), e, 5,
                                                          pelt::engine::LightNormalization::clamped_cosine);
    ASSERT_EQ(sh.coefficients.size(), 25u);
    const double scale = kPi / 0.96875;
    for (int l = 0; l < 5; ++l) {
        for (int m = -l; m <= l; ++m) {
            const glm::vec3 c = sh.coefficients[size_t(l * l + l + m)];
            const double y = m == 0 ? std::sqrt((2.0 * l + 1.0) / (4.0 * kPi)) : 0.0;
            for (int ch = 0; ch < 3; ++ch) {
                EXPECT_NEAR(c[ch], e[ch] * y * scale, 2e-6 * e[ch] * scale) << "l = " << l << ", m = " << m;
            }
        }
    }
}

// A surface facing the light, shaded with the clamped-cosine transfer truncated to L = 5 bands,
// receives irradiance pi * E: sum_lm c_lm A_l sqrt(4 pi / (2l+1)) Y_lm(d) (Funk-Hecke), with A_l from
// kClampedCosine, for a direction off the axes.
TEST(Lighting, DirectionalLightIrradianceOfFacingSurfaceIsPiE) {
    const glm::vec3 d = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f));
    const glm::vec3 e(0.7f, 1.0f, 4.0f);
    const ShLighting sh =
        pelt::engine::directional_light(d * 3.0f, e, 5, pelt::engine::LightNormalization::clamped_cosine);
    float y[pelt::shader::SH_MAX_COEFFS];
    pelt::shader::sh_eval(d, 5, y);
    for (int ch = 0; ch < 3; ++ch) {
        double irradiance = 0.0;
        for (int l = 0; l < 5; ++l) {
            const double a_hat = kClampedCosine[l] * std::sqrt(4.0 * kPi / (2.0 * l + 1.0));
            for (int m = -l; m <= l; ++m) {
                irradiance += sh.coefficients[size_t(l * l + l + m)][ch] * a_hat * y[l * l + l + m];
            }
        }
        EXPECT_NEAR(irradiance / (kPi * e[ch]), 1.0, 1e-5) << "channel " << ch;
    }
}

// The default, exact: the projection of a delta of integral pi E, c_lm = pi E Y_lm(d); the clamped-cosine
// normalisation is that divided by CosWtInt(L) for every L.
TEST(Lighting, ExactDirectionalLightIsTheDeltaProjection) {
    const glm::vec3 d = glm::normalize(glm::vec3(-0.4f, 0.2f, 0.9f));
    const glm::vec3 e(0.5f, 1.0f, 2.0f);
    for (uint32_t bands = 1; bands <= 8; ++bands) {
        const ShLighting exact = pelt::engine::directional_light(d, e, bands);
        const ShLighting cosine =
            pelt::engine::directional_light(d, e, bands, pelt::engine::LightNormalization::clamped_cosine);
        float y[pelt::shader::SH_MAX_COEFFS];
        pelt::shader::sh_eval(d, int(bands), y);
        const double ratio = pelt::engine::cos_weight_integral(bands);
        for (uint32_t i = 0; i < bands * bands; ++i) {
            for (int ch = 0; ch < 3; ++ch) {
                EXPECT_NEAR(exact.coefficients[i][ch], kPi * e[ch] * y[i], 2e-6 * kPi * e[ch])
                    << bands << ", " << i;
                EXPECT_NEAR(cosine.coefficients[i][ch] * ratio, exact.coefficients[i][ch],
                            2e-6 * kPi * e[ch]);
            }
        }
    }
}

// without_lights: the lighting less each light's exact projection, the rest kept: a sky and two lights,
// less those two, is the sky to float rounding; less none, the lighting itself.
TEST(Lighting, WithoutLightsLeavesTheRest) {
    const std::vector<pelt::engine::DirectionalSource> lights = {
        {glm::vec3(-0.4f, -0.6f, 0.7f), glm::vec3(1.0f, 0.96f, 0.9f)},
        {glm::vec3(0.0f, 1.0f, 0.2f), glm::vec3(0.5f)}};
    const ShLighting sky = pelt::engine::constant_ambient(glm::vec3(0.2f, 0.3f, 0.4f), 5);
    ShLighting all = sky;
    for (const auto& light : lights) {
        pelt::engine::accumulate(all, pelt::engine::directional_light(light.direction, light.radiance, 5));
    }
    const ShLighting rest = pelt::engine::without_lights(all, lights);
    ASSERT_EQ(rest.bands, 5u);
    ASSERT_EQ(rest.coefficients.size(), sky.coefficients.size());
    for (size_t i = 0; i < rest.coefficients.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(rest.coefficients[i][c], sky.coefficients[i][c], 1e-6f) << i << " " << c;
        }
    }
    EXPECT_EQ(pelt::engine::without_lights(all, {}).coefficients, all.coefficients);
}

TEST(Lighting, ConstantAmbientIsDcOnly) {
    const ShLighting sh = pelt::engine::constant_ambient(glm::vec3(1.0f, 0.5f, 0.25f), 3);
    ASSERT_EQ(sh.coefficients.size(), 9u);
    EXPECT_NEAR(sh.coefficients[0].r, kSqrt4Pi, 1e-6);
    EXPECT_NEAR(sh.coefficients[0].b, 0.25 * kSqrt4Pi, 1e-6);
    for (size_t i = 1; i < 9; ++i) {
        EXPECT_EQ(sh.coefficients[i], glm::vec3(0.0f));
    }
}

TEST(Lighting, HannWindowScalesBands) {
    const ShLighting sh = pelt::engine::constant_ambient(glm::vec3(1.0f), 4);
    ShLighting ones = sh;
    for (glm::vec3& c : ones.coefficients) {
        c = glm::vec3(2.0f);
    }
    const ShLighting w = pelt::engine::apply_window(ones, pelt::engine::Window::hann);
    for (int l = 0; l < 4; ++l) {
        const double f = 0.5 * (1.0 + std::cos(kPi * l / 4.0));
        for (int m = -l; m <= l; ++m) {
            EXPECT_NEAR(w.coefficients[size_t(l * l + l + m)].g, 2.0 * f, 1e-6);
        }
    }
    const ShLighting none = pelt::engine::apply_window(ones, pelt::engine::Window::none);
    EXPECT_EQ(none.coefficients, ones.coefficients);
    const std::vector<float> lanczos = pelt::engine::window_factors(pelt::engine::Window::lanczos, 4);
    EXPECT_FLOAT_EQ(lanczos[0], 1.0f);
    EXPECT_NEAR(lanczos[2], std::sin(kPi / 2) / (kPi / 2), 1e-6);
}

TEST(Lighting, BadBandsAreNamed) {
    const EnvironmentMap map = make_map(8, [](double, double, double) { return glm::vec3(1.0f); });
    for (uint32_t bands : {0u, 9u}) {
        EXPECT_NE(error_of([&] { pelt::engine::project_environment_cpu(map, bands); }).find("bands"),
                  std::string::npos);
        EXPECT_NE(error_of([&] {
                      pelt::engine::directional_light(glm::vec3(0, 0, 1), glm::vec3(1), bands);
                  }).find("bands"),
                  std::string::npos);
        EXPECT_NE(error_of([&] { pelt::engine::constant_ambient(glm::vec3(1), bands); }).find("bands"),
                  std::string::npos);
    }
}

TEST(Lighting, BadDirectionIsNamed) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    for (const glm::vec3 d : {glm::vec3(0.0f), glm::vec3(nan, 0.0f, 1.0f), glm::vec3(0.0f, inf, 0.0f)}) {
        EXPECT_NE(error_of([&] { pelt::engine::directional_light(d, glm::vec3(1.0f), 3); }).find("direction"),
                  std::string::npos);
    }
}

TEST(Lighting, BadFilesAreNamed) {
    const ScratchDir dir;
    const fs::path missing = dir / "missing.hdr";
    EXPECT_NE(error_of([&] { pelt::engine::load_environment(missing); }).find(missing.string()),
              std::string::npos);

    const fs::path square = dir / "square.exr";
    write_exr(square, 16, 16, 3, std::vector<float>(16 * 16 * 3, 1.0f));
    const std::string square_error = error_of([&] { pelt::engine::load_environment(square); });
    EXPECT_NE(square_error.find(square.string()), std::string::npos) << square_error;
    EXPECT_NE(square_error.find("2:1"), std::string::npos) << square_error;

    const fs::path gray = dir / "gray.exr";
    write_exr(gray, 16, 8, 1, std::vector<float>(16 * 8, 1.0f));
    const std::string gray_error = error_of([&] { pelt::engine::load_environment(gray); });
    EXPECT_NE(gray_error.find(gray.string()), std::string::npos) << gray_error;
    EXPECT_NE(gray_error.find("3 channels"), std::string::npos) << gray_error;

    const fs::path nan = dir / "nan.exr";
    std::vector<float> pixels(16 * 8 * 3, 1.0f);
    pixels[(1 * 16 + 3) * 3 + 2] = std::numeric_limits<float>::quiet_NaN(); // pixel (3, 1), blue
    write_exr(nan, 16, 8, 3, pixels);
    const std::string nan_error = error_of([&] { pelt::engine::load_environment(nan); });
    EXPECT_NE(nan_error.find(nan.string()), std::string::npos) << nan_error;
    EXPECT_NE(nan_error.find("pixel (3, 1)"), std::string::npos) << nan_error;

    // A good one reads back as written, row 0 first.
    const fs::path good = dir / "good.exr";
    std::vector<float> ramp(16 * 8 * 3);
    for (size_t i = 0; i < ramp.size(); ++i) {
        ramp[i] = float(i);
    }
    write_exr(good, 16, 8, 3, ramp);
    const EnvironmentMap map = pelt::engine::load_environment(good);
    ASSERT_EQ(map.width, 16u);
    ASSERT_EQ(map.height, 8u);
    EXPECT_EQ(map.pixels[17], glm::vec3(51.0f, 52.0f, 53.0f));
}

TEST(Lighting, BadMapIsNamed) {
    EnvironmentMap map = make_map(8, [](double, double, double) { return glm::vec3(1.0f); });
    map.width = 8; // no longer 2:1
    EXPECT_NE(error_of([&] { pelt::engine::project_environment_cpu(map, 3); }).find("2:1"),
              std::string::npos);
}

// ../shared/assets/README.md: the maps' solid-angle-weighted means, decoded independently.
TEST(Lighting, ShippedMapsDcMatchesTheirMeans) {
    const fs::path dir = fs::path(PELT_SHARED_DIR) / "assets" / "envmaps";
    if (!fs::is_directory(dir)) {
        GTEST_SKIP() << "no shared environment maps at " << dir << " (../shared/assets is optional)";
    }
    struct Case {
        const char* file;
        glm::vec3 mean;
    };
    const Case cases[] = {{"spiaggia_di_mondello_1k.hdr", {0.812f, 0.846f, 0.877f}},
                          {"studio_small_03_1k.hdr", {1.968f, 2.261f, 2.549f}},
                          {"venice_sunset_1k.hdr", {0.511f, 0.482f, 0.613f}}};
    for (const Case& c : cases) {
        const fs::path path = dir / c.file;
        if (!fs::exists(path)) {
            ADD_FAILURE() << path << " is missing from " << dir;
            continue;
        }
        const ShLighting sh = pelt::engine::project_environment_cpu(pelt::engine::load_environment(path), 1);
        const glm::vec3 mean = sh.coefficients[0] / float(kSqrt4Pi);
        std::printf("%s: DC / sqrt(4 pi) = (%.4f, %.4f, %.4f), README (%.3f, %.3f, %.3f)\n", c.file, mean.r,
                    mean.g, mean.b, c.mean.r, c.mean.g, c.mean.b);
        for (int ch = 0; ch < 3; ++ch) {
            EXPECT_NEAR(mean[ch], c.mean[ch], 0.01 * c.mean[ch]) << c.file << " channel " << ch;
        }
    }
}

} // namespace

namespace pelt::test {
namespace {

// A rotated directional light is the light from the rotated direction, to float rounding; rotating back
// restores the original; the DC term and each band's energy are invariant.
TEST(RotateLighting, TurnsADirectionalLight) {
    const glm::vec3 from = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f));
    const glm::mat3 rotation =
        glm::mat3(glm::rotate(glm::mat4(1.0f), 1.1f, glm::normalize(glm::vec3(1, 2, 3))));
    for (uint32_t bands = 1; bands <= 8; ++bands) {
        const engine::ShLighting light = engine::directional_light(from, glm::vec3(1.0f, 0.5f, 0.25f), bands);
        const engine::ShLighting expected =
            engine::directional_light(rotation * from, glm::vec3(1.0f, 0.5f, 0.25f), bands);
        const engine::ShLighting turned = engine::rotate_lighting(light, rotation);
        const engine::ShLighting back = engine::rotate_lighting(turned, glm::transpose(rotation));
        ASSERT_EQ(turned.coefficients.size(), expected.coefficients.size());
        for (size_t i = 0; i < expected.coefficients.size(); ++i) {
            for (int c = 0; c < 3; ++c) {
                EXPECT_NEAR(turned.coefficients[i][c], expected.coefficients[i][c], 5e-6f)
                    << bands << " " << i;
                EXPECT_NEAR(back.coefficients[i][c], light.coefficients[i][c], 5e-6f) << bands << " " << i;
            }
        }
    }
}

TEST(RotateLighting, RejectsWhatIsNotARotation) {
    const engine::ShLighting light = engine::constant_ambient(glm::vec3(1.0f), 3);
    EXPECT_THROW(engine::rotate_lighting(light, glm::mat3(2.0f)), Error);
    EXPECT_THROW(engine::rotate_lighting(light, glm::mat3(-1.0f)), Error); // a reflection
    engine::ShLighting bad = light;
    bad.coefficients.pop_back();
    EXPECT_THROW(engine::rotate_lighting(bad, glm::mat3(1.0f)), Error);
}

} // namespace
} // namespace pelt::test
