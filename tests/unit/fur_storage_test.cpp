// The measurement behind StorageOptions' defaults (docs/rendering.md "Fur textures and precision"): the
// default bake's lobes through every storage option's exact encode and decode (encode_fur_textures /
// decode_lobes: glm half conversion, the 8-bit codes and their scales, and the octahedral mapping of
// shaders/common/octahedral.h, as the GPU holds and samples them), compared as band-4 lobe values
// g*_4 Y_4m(axis), m = -4 .. 4; and the 8-bit encoding's quantization bound and refusals.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/fur_asset.h"

namespace pelt::test {
namespace {

using engine::AxisEncoding;
using engine::Precision;
using engine::StorageOptions;

constexpr int kBand = 4;

// The SH coefficients of band l's lobe, in double for the comparison (the basis is float, as in shaders).
std::vector<double> lobe_values(const float* lobe, int l) {
    float y[shader::SH_MAX_BAND_WIDTH];
    shader::sh_eval_band(l, glm::vec3(lobe[1], lobe[2], lobe[3]), y);
    std::vector<double> values(2 * l + 1);
    for (int m = 0; m < 2 * l + 1; ++m) {
        values[m] = double(lobe[0]) * y[m];
    }
    return values;
}

struct Errors {
    double max_abs = 0, mean_abs = 0; // |c - c'| over the 9 coefficients (Euclidean)
    double max_rel = 0, mean_rel = 0; // / |c| = |g*_4| sqrt(9 / 4 pi), the lobe's magnitude
    double max_angle_deg = 0, mean_angle_deg = 0;
    std::size_t bytes = 0;
};

const bake::BakeResult& default_bake() {
    static const bake::BakeResult result =
        bake::bake(bake::default_config(), {.backend = bake::Backend::cpu});
    return result;
}

Errors measure(const bake::BakeResult& bake, const StorageOptions& storage) {
    const engine::FurTextures textures = engine::encode_fur_textures(bake, storage);
    const std::vector<float> decoded = engine::decode_lobes(textures);
    const uint32_t stride = bake.config.lobe_floats();
    const uint32_t offset = 1 + 4 * (kBand - 1);
    const double norm = std::sqrt((2.0 * kBand + 1.0) / (4.0 * 3.14159265358979323846));
    Errors e;
    e.bytes = textures.byte_size();
    std::size_t counted = 0;
    const std::size_t voxels = bake.config.voxel_count();
    for (std::size_t v = 0; v < voxels; ++v) {
        const float* a = &bake.lobes[v * stride + offset];
        const float* b = &decoded[v * stride + offset];
        const std::vector<double> ca = lobe_values(a, kBand);
        const std::vector<double> cb = lobe_values(b, kBand);
        double diff = 0;
        for (int m = 0; m < 2 * kBand + 1; ++m) {
            diff += (ca[m] - cb[m]) * (ca[m] - cb[m]);
        }
        diff = std::sqrt(diff);
        const double magnitude = std::abs(double(a[0])) * norm;
        const glm::dvec3 axis_a(a[1], a[2], a[3]);
        const glm::dvec3 axis_b(b[1], b[2], b[3]);
        const double angle =
            glm::degrees(std::atan2(glm::length(glm::cross(axis_a, axis_b)), glm::dot(axis_a, axis_b)));
        e.max_abs = std::max(e.max_abs, diff);
        e.mean_abs += diff;
        e.max_angle_deg = std::max(e.max_angle_deg, angle);
        e.mean_angle_deg += angle;
        if (magnitude > 0) {
            e.max_rel = std::max(e.max_rel, diff / magnitude);
            e.mean_rel += diff / magnitude;
            ++counted;
        }
    }
    e.mean_abs /= double(voxels);
    e.mean_angle_deg /= double(voxels);
    e.mean_rel /= double(std::max<std::size_t>(counted, 1));
    return e;
}

TEST(FurStorage, DefaultIsTheSmallestOptionUnderTheBand4Tolerance) {
    const bake::BakeResult& bake = default_bake();
    ASSERT_GE(bake.config.transfer.bands, uint32_t(kBand + 1));
    const StorageOptions defaults{};
    const Errors chosen = measure(bake, defaults);

    std::printf("| precision | axes | bytes | axis max ° | axis mean ° | band-4 max abs | band-4 mean abs | "
                "band-4 max rel | band-4 mean rel |\n|---|---|---|---|---|---|---|---|---|\n");
    for (const Precision precision : {Precision::float32, Precision::float16, Precision::unorm8}) {
        for (const AxisEncoding axes :
             {AxisEncoding::unit_vector, AxisEncoding::octahedral16, AxisEncoding::octahedral8}) {
            const StorageOptions storage{precision, axes};
            const Errors e = measure(bake, storage);
            std::printf("| %s | %s | %zu | %.2e | %.2e | %.2e | %.2e | %.2e | %.2e |\n", to_string(precision),
                        to_string(axes), e.bytes, e.max_angle_deg, e.mean_angle_deg, e.max_abs, e.mean_abs,
                        e.max_rel, e.mean_rel);
            // Every option that is smaller than the default breaks the tolerance, so none could replace it.
            if (e.bytes < chosen.bytes) {
                EXPECT_GE(e.max_rel, 1e-3) << to_string(precision) << " " << to_string(axes);
            }
        }
    }
    EXPECT_LT(chosen.max_rel, 1e-3);
}

TEST(FurStorage, Float32UnitVectorsAreExact) {
    const bake::BakeResult& bake = default_bake();
    const engine::FurTextures textures =
        engine::encode_fur_textures(bake, {Precision::float32, AxisEncoding::unit_vector});
    EXPECT_EQ(engine::decode_lobes(textures), bake.lobes);
    EXPECT_EQ(engine::decode_density(textures), bake.density);
}

// Float storage reads g* as stored: every scale is 1 (a multiplication the shader does exactly).
TEST(FurStorage, FloatStorageHasUnitScales) {
    for (const Precision precision : {Precision::float32, Precision::float16}) {
        const engine::FurTextures textures = engine::encode_fur_textures(default_bake(), {precision});
        for (const float scale : textures.coefficient_scales) {
            EXPECT_EQ(scale, 1.0f) << to_string(precision);
        }
    }
}

// 8-bit storage: s_l = max |g*_l| (so the largest value takes the largest code), every decoded value
// within the rounding bound of the formats' conversions (UNORM c / 255: half a step is 1 / 510; SNORM c /
// 127: 1 / 254) times s_l, plus the float rounding of the decode (a few ulps of s_l), and unit-vector axes
// (SNORM xyz, each component within 1 / 254) within asin(sqrt(3) / 254) = 0.391 degrees.
TEST(FurStorage, Unorm8RoundTripStaysWithinTheQuantizationBound) {
    const bake::BakeResult& bake = default_bake();
    const uint32_t bands = bake.config.transfer.bands;
    const uint32_t stride = bake.config.lobe_floats();
    const std::size_t voxels = bake.config.voxel_count();
    const engine::FurTextures textures =
        engine::encode_fur_textures(bake, {Precision::unorm8, AxisEncoding::unit_vector});
    EXPECT_EQ(textures.density.format, VK_FORMAT_R8G8_UNORM);
    EXPECT_EQ(textures.coefficients.format, VK_FORMAT_R8G8B8A8_SNORM);
    EXPECT_EQ(textures.axes.format, VK_FORMAT_R8G8B8A8_SNORM);
    const std::vector<float> density = engine::decode_density(textures);
    const std::vector<float> lobes = engine::decode_lobes(textures);
    const auto g = [&](const std::vector<float>& values, std::size_t v, uint32_t l) {
        return values[v * stride + (l == 0 ? 0 : 1 + 4 * (l - 1))];
    };

    std::array<float, engine::fur_max_bands> largest{};
    for (std::size_t v = 0; v < voxels; ++v) {
        for (uint32_t l = 0; l < bands; ++l) {
            largest[l] = std::max(largest[l], std::abs(g(bake.lobes, v, l)));
        }
    }
    for (uint32_t l = 0; l < engine::fur_max_bands; ++l) {
        ASSERT_TRUE(l >= bands || largest[l] > 0.0f) << "band " << l << " of the default bake is all 0";
        EXPECT_EQ(textures.coefficient_scales[l], l < bands ? largest[l] : 1.0f) << "band " << l;
    }

    const double density_bound = 1.0 / 510.0 + 1e-7;
    double density_error = 0.0;
    std::array<double, engine::fur_max_bands> error{};
    double angle_deg = 0.0;
    bool extreme_exact[engine::fur_max_bands] = {};
    for (std::size_t v = 0; v < voxels; ++v) {
        density_error = std::max(density_error, std::abs(double(density[v]) - bake.density[v]));
        for (uint32_t l = 0; l < bands; ++l) {
            const double stored = g(lobes, v, l);
            const double exact = g(bake.lobes, v, l);
            error[l] = std::max(error[l], std::abs(stored - exact));
            if (std::abs(exact) == largest[l]) {
                extreme_exact[l] = extreme_exact[l] || stored == exact;
            }
        }
        for (uint32_t l = 1; l < bands; ++l) {
            const float* a = &bake.lobes[v * stride + 1 + 4 * (l - 1)];
            const float* b = &lobes[v * stride + 1 + 4 * (l - 1)];
            const glm::dvec3 axis_a(a[1], a[2], a[3]);
            const glm::dvec3 axis_b(b[1], b[2], b[3]);
            angle_deg = std::max(angle_deg, glm::degrees(std::atan2(glm::length(glm::cross(axis_a, axis_b)),
                                                                    glm::dot(axis_a, axis_b))));
        }
    }
    // The thinnest fur is lost: a density under 1 / 510 rounds to 0, which the shells discard.
    const std::size_t vanishing = std::count_if(bake.density.begin(), bake.density.end(),
                                                [](float d) { return d > 0.0f && d < 1.0f / 510.0f; });
    std::printf("8-bit: density max error %.3e (bound %.3e); %zu of %zu voxels' densities in (0, 1/510) "
                "round to 0\n",
                density_error, 1.0 / 510.0, vanishing, voxels);
    EXPECT_LE(density_error, density_bound);
    for (uint32_t l = 0; l < bands; ++l) {
        const double s = textures.coefficient_scales[l];
        const double bound = s * (l == 0 ? 1.0 / 510.0 : 1.0 / 254.0);
        std::printf("8-bit: g*_%u scale %.6f, max error %.3e (bound %.3e, %.2f of it)\n", l, s, error[l],
                    bound, error[l] / bound);
        EXPECT_LE(error[l], bound + 4e-7 * s) << "band " << l;
        // The value that set the scale takes the extreme code and decodes to itself: 255 / 255 * s_0 or
        // +-127 / 127 * s_l.
        EXPECT_TRUE(extreme_exact[l]) << "band " << l;
    }
    const double angle_bound = glm::degrees(std::asin(std::sqrt(3.0) / 254.0));
    std::printf("8-bit unit axes: max angle %.3f deg (bound %.3f)\n", angle_deg, angle_bound);
    EXPECT_LE(angle_deg, angle_bound);
}

// A band that is 0 everywhere keeps the scale 1 (no division by 0) and decodes to 0.
TEST(FurStorage, Unorm8ZeroBandHasScaleOne) {
    bake::BakeResult bake = default_bake();
    const uint32_t stride = bake.config.lobe_floats();
    for (std::size_t v = 0; v < bake.config.voxel_count(); ++v) {
        bake.lobes[v * stride + 1 + 4 * 1] = 0.0f; // g*_2
    }
    const engine::FurTextures textures = engine::encode_fur_textures(bake, {Precision::unorm8});
    EXPECT_EQ(textures.coefficient_scales[2], 1.0f);
    EXPECT_GT(textures.coefficient_scales[1], 0.0f);
    const std::vector<float> lobes = engine::decode_lobes(textures);
    for (std::size_t v = 0; v < bake.config.voxel_count(); ++v) {
        ASSERT_EQ(lobes[v * stride + 1 + 4 * 1], 0.0f) << "voxel " << v;
    }
}

// What 8-bit storage cannot hold is refused, naming the voxel (index and (i, j, level)) and the value; the
// float storages take it.
TEST(FurStorage, Unorm8RefusesValuesOutsideItsRange) {
    const bake::BakeResult& good = default_bake();
    const auto [X, Y, Z] = good.config.volume.size;
    const std::size_t v = (std::size_t(3) * Y + 5) * X + 7; // voxel (7, 5, 3)
    const std::string voxel = "voxel " + std::to_string(v) + " (7, 5, 3)";
    const uint32_t stride = good.config.lobe_floats();
    struct Case {
        const char* name;
        std::size_t index; // into density (density) or lobes
        bool density;
        float value;
        std::vector<std::string> culprits;
    };
    const std::vector<Case> cases = {
        {"density over 1", v, true, 1.25f, {"density", "1.25", "[0, 1]"}},
        {"negative density", v, true, -0.5f, {"density", "-0.5", "[0, 1]"}},
        {"NaN density", v, true, std::nanf(""), {"density", "nan"}},
        {"negative g*_0", v * stride, false, -1e-3f, {"g*_0", "-0.001"}},
        {"infinite g*_3",
         v * stride + 1 + 4 * 2,
         false,
         std::numeric_limits<float>::infinity(),
         {"g*_3", "inf"}},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.name);
        bake::BakeResult bake = good;
        (c.density ? bake.density : bake.lobes)[c.index] = c.value;
        try {
            engine::encode_fur_textures(bake, {Precision::unorm8});
            ADD_FAILURE() << "not refused";
        } catch (const Error& e) {
            const std::string message = e.what();
            EXPECT_NE(message.find(voxel), std::string::npos) << message;
            for (const std::string& culprit : c.culprits) {
                EXPECT_NE(message.find(culprit), std::string::npos) << culprit << " not in: " << message;
            }
        }
        if (std::isfinite(c.value)) {
            EXPECT_NO_THROW(engine::encode_fur_textures(bake, {Precision::float32}));
        }
    }
}

TEST(FurStorage, MalformedBakeIsRefused) {
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.density.assign(bake.config.voxel_count(), 0.0f);
    bake.lobes.assign(7, 0.0f);
    EXPECT_THROW(engine::encode_fur_textures(bake, {}), Error);
}

} // namespace
} // namespace pelt::test
