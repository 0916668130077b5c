// Numerical stress at the largest volume the issue names, 256 x 256 x 64 (4.2 M voxels; docs/accuracy.md
// "Numerical stress"): the transfer and the ZH fit on both backends, with an opaque and an open skin, then
// the fur textures built from the GPU's bake and uploaded. And fur textures past the device's image
// limits, refused naming the texture.
//
// The settings keep the test near 30 s on lavapipe (CI's 2-core machine; 16 to 31 s measured, 27 s with
// Mesa's shader cache off) while stressing what the size stresses, the length of the traversals: 16 Fibonacci
// directions and 3 bands (the quadrature and the band count are stressed at small sizes; these reach
// every code path: the trace batches directions to stay inside lavapipe's loop budget, the projection, a
// coefficient group and two-lobe octahedral texels), 32 ZH candidates, and a sparse density: 1-voxel
// columns of density 1 every 32 voxels (8 x 8 per tile), 16 to 64 levels tall. min_transmittance does not
// stop the rays early, so the skin's rays run to the top of the fur or to max_distance, up to max_steps =
// 5123 voxels (the most the config allows at this size), crossing several columns on the way. Only the
// voxels the shells can see are traced (skip_hidden: all of level 0 and the columns' neighbourhoods, 88 k
// voxels); the rest of the volume goes through the visibility pass, the compaction, the scatter and the
// textures all the same. The default hair synthesis at this size (measured: 1.0 M visible voxels, 23 s of
// transfer per backend) stops most rays within a few voxels.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../gpu/vulkan_fixture.h"
#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"
#include "pelt/bake/limits.h"
#include "pelt/bake/stages.h"
#include "pelt/bake/visibility.h"
#include "pelt/core/error.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/image.h"
#include "stress_support.h"
#include "support/synthetic_bake.h"

namespace pelt::test {
namespace {

constexpr uint32_t kX = 256;
constexpr uint32_t kY = 256;
constexpr uint32_t kZ = 64;
constexpr uint32_t kPeriod = 32;

bake::BakeConfig large_config() {
    bake::BakeConfig config = bake::default_config();
    config.volume.size = {kX, kY, kZ};
    config.transfer.bands = 3;
    config.transfer.directions = 16;
    config.zh.candidates = 32;
    return config;
}

// Columns every kPeriod voxels in x and y, kZ / 4 .. kZ levels tall (four heights in a pattern).
std::vector<float> column_density(const bake::BakeConfig& config) {
    std::vector<float> density(config.voxel_count(), 0.0f);
    for (uint32_t j = 0; j < kY; j += kPeriod) {
        for (uint32_t i = 0; i < kX; i += kPeriod) {
            const uint32_t top = kZ / 4 * (1 + (3 * i / kPeriod + 5 * j / kPeriod) % 4);
            for (uint32_t k = 0; k < top; ++k) {
                density[(uint64_t(k) * kY + j) * kX + i] = 1.0f;
            }
        }
    }
    return density;
}

// Checks the textures the asset uploaded against the CPU encoding, byte for byte.
void expect_uploaded(const gpu::Context& ctx, gpu::Image& image, const engine::FurTexture& texture,
                     const char* name) {
    ASSERT_EQ(image.layers(), texture.layers) << name;
    ASSERT_EQ(image.byte_size(), texture.texels.size()) << name;
    std::vector<std::byte> back(texture.texels.size());
    gpu::read_image(ctx, image, back);
    EXPECT_TRUE(back == texture.texels) << name;
}

class StressLargeVolume : public VulkanTest {
protected:
    // The transfer and the ZH fit of `density` on both backends, checked (finite, GPU equal to CPU); the
    // GPU's bake.
    bake::BakeResult bake_both(const bake::BakeConfig& config, const std::vector<float>& density) {
        bake::BakeResult bake;
        bake.config = config;
        bake.density = density;
        bake::StageTiming timing[4];
        bake.sh = bake::transfer::run_gpu(ctx(), config, bake.density, &timing[0]);
        std::vector<float> lobes_cpu;
        {
            const std::vector<float> sh_cpu = bake::transfer::run_cpu(config, bake.density, &timing[1]);
            EXPECT_TRUE(all_finite(bake.sh));
            EXPECT_TRUE(all_finite(sh_cpu));
            // float32 sums of 16 terms in another order: 1e-5 of the largest coefficient, as the other bakes.
            EXPECT_LE(relative_max(bake.sh, sh_cpu, 1e-6), 1e-5);
            // The skin's rays met columns on their long way: the mean c_00 of level 0 lies strictly between
            // a sky hidden from every direction and an open one (the directions that leave the fur, 8 up
            // or all 16 with an open skin, of weight 4 pi / 16, times Y_00 = 0.2821).
            const uint32_t coeffs = config.coeff_count();
            double mean = 0.0;
            for (uint64_t v = 0; v < uint64_t(kX) * kY; ++v) {
                mean += sh_cpu[v * coeffs];
            }
            mean /= double(kX) * kY;
            const double leaving = config.transfer.below == bake::Below::open ? 16.0 : 8.0;
            const double open = leaving * (4.0 * 3.14159265358979 / 16.0) * 0.28209479;
            EXPECT_GT(mean, 0.5 * open);
            EXPECT_LT(mean, 0.999 * open);
            lobes_cpu = bake::zh_fit::run_cpu(config, sh_cpu, &timing[3]);
        }
        bake.lobes = bake::zh_fit::run_gpu(ctx(), config, bake.sh, &timing[2]);
        EXPECT_TRUE(all_finite(bake.lobes));
        EXPECT_TRUE(all_finite(lobes_cpu));
        // Band 0's g0 is sqrt(4 pi) c_00 on both: the same to float rounding.
        const uint32_t lobe_floats = config.lobe_floats();
        size_t g0_off = 0;
        for (uint64_t v = 0; v < config.voxel_count(); ++v) {
            const float g = bake.lobes[v * lobe_floats];
            const float c = lobes_cpu[v * lobe_floats];
            g0_off += std::abs(g - c) > 1e-5f * std::max(1.0f, std::abs(c)) ? 1 : 0;
        }
        EXPECT_EQ(g0_off, 0u) << "voxels whose g0 differs by more than 1e-5 relative";
        std::printf("transfer: GPU %.1f s, CPU %.1f s; ZH fit: GPU %.1f s, CPU %.1f s\n",
                    timing[0].wall_ms / 1e3, timing[1].wall_ms / 1e3, timing[2].wall_ms / 1e3,
                    timing[3].wall_ms / 1e3);
        return bake;
    }
};

TEST_F(StressLargeVolume, TransferZhFitAndTexturesAt256x256x64) {
    bake::BakeConfig config = large_config();
    ASSERT_EQ(bake::transfer_max_steps(config), 5123u);
    const std::vector<float> density = column_density(config);
    const size_t traced = bake::visible_voxels(config, density).size();
    std::printf("256 x 256 x 64: %zu of %llu voxels traced, %u directions, at most %llu steps per ray\n",
                traced, static_cast<unsigned long long>(config.voxel_count()), config.transfer.directions,
                static_cast<unsigned long long>(bake::transfer_max_steps(config)));
    // An open skin traces the downward half of the directions too, out through the bottom.
    config.transfer.below = bake::Below::open;
    {
        SCOPED_TRACE("open skin");
        (void)bake_both(config, density);
    }
    config.transfer.below = bake::Below::opaque;
    SCOPED_TRACE("opaque skin");
    const bake::BakeResult bake = bake_both(config, density);
    ASSERT_FALSE(HasFailure());

    // The textures at this size: Z = 64 layers for the density, one coefficient group, one octahedral
    // axis group (bands 1 and 2 in one texel), all within the device's limits here (the Vulkan minimums,
    // 4096 wide and 256 layers, too).
    const VkPhysicalDeviceLimits& limits = ctx().properties().limits;
    ASSERT_LE(kX, limits.maxImageDimension2D);
    ASSERT_LE(kZ, limits.maxImageArrayLayers);
    const engine::FurTextures textures = engine::encode_fur_textures(bake, {});
    EXPECT_EQ(textures.density.layers, kZ);
    EXPECT_EQ(textures.coefficients.layers, kZ);
    EXPECT_EQ(textures.axes.layers, kZ);
    EXPECT_TRUE(all_finite(engine::decode_density(textures)));
    EXPECT_TRUE(all_finite(engine::decode_lobes(textures)));
    engine::FurAsset fur(ctx(), bake);
    EXPECT_EQ(fur.size(), config.volume.size);
    expect_uploaded(ctx(), fur.density(), textures.density, "density");
    expect_uploaded(ctx(), fur.coefficients(), textures.coefficients, "coefficients");
    expect_uploaded(ctx(), fur.axes(), textures.axes, "axes");
}

// A one-voxel-wide bake whose textures need more than the device allows, in layers or in width.
bake::BakeResult thin_bake(uint32_t x, uint32_t z, uint32_t bands) {
    return blank_bake({x, 1, z}, bands, 0.5f);
}

void expect_refused(const gpu::Context& ctx, const bake::BakeResult& bake,
                    const engine::StorageOptions& storage, const std::string& texture,
                    const std::vector<std::string>& numbers) {
    try {
        const engine::FurAsset fur(ctx, bake, storage);
        ADD_FAILURE() << texture << ": no error";
    } catch (const Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("\"" + texture + "\""), std::string::npos) << what;
        for (const std::string& n : numbers) {
            EXPECT_NE(what.find(n), std::string::npos) << n << " in " << what;
        }
    }
}

TEST_F(StressLargeVolume, TexturesPastTheDeviceLimitsAreRefusedNamingTheTexture) {
    const VkPhysicalDeviceLimits& limits = ctx().properties().limits;
    const uint32_t max_layers = limits.maxImageArrayLayers;
    const uint32_t max_width = limits.maxImageDimension2D;
    std::printf("maxImageArrayLayers %u, maxImageDimension2D %u\n", max_layers, max_width);
    // More levels than layers: the density texture (one layer per level) already.
    expect_refused(ctx(), thin_bake(1, max_layers + 1, 1), {}, "fur density",
                   {std::to_string(max_layers + 1) + " layers",
                    std::to_string(max_layers) + " layers (maxImageArrayLayers)"});
    // 8 bands with unit-vector axes need 7 layers per level: past the limit while the density and the
    // coefficients (2 per level) fit; octahedral axes (4 per level) fit too.
    const uint32_t levels = max_layers / 7 + 1;
    const bake::BakeResult banded = thin_bake(1, levels, 8);
    expect_refused(ctx(), banded, {engine::Precision::float16, engine::AxisEncoding::unit_vector},
                   "fur lobe axes", {std::to_string(7 * levels) + " layers", "maxImageArrayLayers"});
    EXPECT_NO_THROW(
        engine::FurAsset(ctx(), banded, {engine::Precision::float16, engine::AxisEncoding::octahedral16}));
    // Wider than an image may be.
    expect_refused(ctx(), thin_bake(max_width + 1, 1, 1), {}, "fur density",
                   {std::to_string(max_width + 1) + " x 1",
                    std::to_string(max_width) + " texels wide and high (maxImageDimension2D)"});
}

} // namespace
} // namespace pelt::test
