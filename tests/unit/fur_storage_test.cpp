// The measurement behind StorageOptions' defaults (docs/rendering.md "Fur textures and precision"): the
// default bake's lobes through every storage option's exact encode and decode (encode_fur_textures /
// decode_lobes: glm half conversion and the octahedral mapping of shaders/common/octahedral.h, as the GPU
// holds and samples them), compared as band-4 lobe values g*_4 Y_4m(axis), m = -4 .. 4.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/gpu/error.h"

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
    for (const Precision precision : {Precision::float32, Precision::float16}) {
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

TEST(FurStorage, MalformedBakeIsRefused) {
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.density.assign(bake.config.voxel_count(), 0.0f);
    bake.lobes.assign(7, 0.0f);
    EXPECT_THROW(engine::encode_fur_textures(bake, {}), Error);
}

} // namespace
} // namespace pelt::test
