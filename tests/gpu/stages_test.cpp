// GPU vs CPU twin for every bake stage, on the default config and on small random configs with odd
// sizes: density, tint (value and hue) and SH within 1e-5 relative RMS (the tint also within 1e-5 per
// voxel, and exactly neutral where the density is 0); ZH residual per band equal within 1e-4 of |f_l|.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/bake/stages.h"
#include "pelt/core/error.h"
#include "stage_compare.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

using bake::BakeConfig;

// The tint of two voxelize runs: value and hue each within 1e-5 relative RMS and 1e-5 per voxel; `a`
// exactly (1, 0) where its density is 0.
void expect_same_tint(const bake::VoxelizeOutput& a, const bake::VoxelizeOutput& b) {
    ASSERT_EQ(a.tint.size(), 2 * a.density.size());
    ASSERT_EQ(b.tint.size(), a.tint.size());
    std::vector<float> value_a;
    std::vector<float> value_b;
    std::vector<float> hue_a;
    std::vector<float> hue_b;
    double largest = 0.0;
    for (size_t v = 0; v < a.density.size(); ++v) {
        value_a.push_back(a.tint[2 * v]);
        value_b.push_back(b.tint[2 * v]);
        hue_a.push_back(a.tint[2 * v + 1]);
        hue_b.push_back(b.tint[2 * v + 1]);
        largest = std::max({largest, std::abs(double(value_a.back()) - value_b.back()),
                            std::abs(double(hue_a.back()) - hue_b.back())});
        if (a.density[v] == 0.0f) {
            ASSERT_EQ(value_a.back(), 1.0f) << "voxel " << v;
            ASSERT_EQ(hue_a.back(), 0.0f) << "voxel " << v;
        }
        ASSERT_TRUE(value_a.back() > 0.0f && std::isfinite(value_a.back())) << "voxel " << v;
        ASSERT_LE(std::abs(hue_a.back()), 0.5f) << "voxel " << v;
    }
    const double value_rms = relative_rms(value_a, value_b);
    const double hue_rms = relative_rms(hue_a, hue_b);
    std::printf(
        "[ measured ] tint GPU vs CPU: value rel. RMS %.2e, hue rel. RMS %.2e, max |difference| %.2e\n",
        value_rms, hue_rms, largest);
    EXPECT_LE(value_rms, 1e-5);
    EXPECT_LE(hue_rms, 1e-5);
    EXPECT_LE(largest, 1e-5);
}

// The hair direction of two voxelize runs: each voxel's (x, y) within 1e-5 (the rounding of a normalised
// float vector, far below what the highlight can show); `a` exactly (0, 0) where its density is 0.
void expect_same_direction(const bake::VoxelizeOutput& a, const bake::VoxelizeOutput& b) {
    ASSERT_EQ(a.direction.size(), 2 * a.density.size());
    ASSERT_EQ(b.direction.size(), a.direction.size());
    double largest = 0.0;
    for (size_t v = 0; v < a.density.size(); ++v) {
        largest = std::max({largest, std::abs(double(a.direction[2 * v]) - b.direction[2 * v]),
                            std::abs(double(a.direction[2 * v + 1]) - b.direction[2 * v + 1])});
        if (a.density[v] == 0.0f) {
            EXPECT_EQ(a.direction[2 * v], 0.0f) << "voxel " << v;
            EXPECT_EQ(a.direction[2 * v + 1], 0.0f) << "voxel " << v;
        }
    }
    EXPECT_LE(largest, 1e-5);
}

class StagesTest : public VulkanTest {
protected:
    // Runs every stage on both backends (each backend's ZH fit from the same CPU SH, the transfer from the
    // same CPU density) and compares.
    void compare_backends(const BakeConfig& config, const std::string& label) {
        SCOPED_TRACE(label);
        const bake::VoxelizeOutput voxels_cpu = bake::voxelize::run_cpu_with_attributes(config);
        const bake::VoxelizeOutput voxels_gpu = bake::voxelize::run_gpu_with_attributes(ctx(), config);
        const auto& density_cpu = voxels_cpu.density;
        const auto& density_gpu = voxels_gpu.density;
        EXPECT_LE(relative_rms(density_gpu, density_cpu), 1e-5);
        expect_same_tint(voxels_gpu, voxels_cpu);
        expect_same_direction(voxels_gpu, voxels_cpu);
        const auto sh_cpu = bake::transfer::run_cpu(config, density_cpu);
        const auto sh_gpu = bake::transfer::run_gpu(ctx(), config, density_cpu);
        EXPECT_LE(relative_rms(sh_gpu, sh_cpu), 1e-5);
        const auto lobes_cpu = bake::zh_fit::run_cpu(config, sh_cpu);
        const auto lobes_gpu = bake::zh_fit::run_gpu(ctx(), config, sh_cpu);
        expect_same_lobe_residuals(config, sh_cpu, lobes_gpu, lobes_cpu, 1e-4);
        for (float v : density_gpu) {
            ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f) << v;
        }
        for (float v : sh_gpu) {
            ASSERT_TRUE(std::isfinite(v)) << v;
        }
        for (float v : lobes_gpu) {
            ASSERT_TRUE(std::isfinite(v)) << v;
        }
    }
};

TEST_F(StagesTest, DefaultConfigAgrees) {
    compare_backends(bake::default_config(), "default");
}

TEST_F(StagesTest, CurvedDefaultConfigAgrees) {
    BakeConfig config = bake::default_config();
    config.transfer.curvature = 0.0866f; // the built-in sphere's fur length over its radius
    compare_backends(config, "default, curvature 0.0866");
}

TEST_F(StagesTest, RandomSmallConfigsAgree) {
    std::mt19937 rng(20261213);
    const std::array<std::array<uint32_t, 3>, 5> sizes{
        {{7, 5, 3}, {13, 9, 6}, {1, 1, 5}, {17, 3, 2}, {5, 11, 9}}};
    for (size_t c = 0; c < sizes.size(); ++c) {
        BakeConfig config = bake::default_config();
        config.volume.size = sizes[c];
        config.volume.tile = std::uniform_real_distribution<float>(0.5f, 2.0f)(rng);
        config.volume.height = std::uniform_real_distribution<float>(0.3f, 1.0f)(rng) * config.volume.tile;
        config.volume.planes = 1 + rng() % 6;
        config.hair.seed = rng();
        config.hair.tint.value_jitter = std::uniform_real_distribution<float>(0.0f, 0.9f)(rng);
        config.hair.tint.hue_jitter = std::uniform_real_distribution<float>(0.0f, 0.5f)(rng);
        config.hair.tint.root_value = std::uniform_real_distribution<float>(0.1f, 2.0f)(rng);
        config.hair.tint.tip_value = std::uniform_real_distribution<float>(0.1f, 2.0f)(rng);
        for (auto& coat : config.hair.coats) {
            coat.count = 20 + rng() % 200;
            const float s = config.volume.tile;
            coat.radius = {0.004f * s, std::uniform_real_distribution<float>(0.01f, 0.2f)(rng) * s};
            coat.length = {0.3f * config.volume.height, config.volume.height};
            coat.curl = {0.0f, 0.1f * s};
        }
        config.transfer.bands = 1 + rng() % 8;
        config.transfer.directions = 17 + rng() % 300;
        config.transfer.sampling = rng() % 2 ? bake::Sampling::random : bake::Sampling::fibonacci;
        config.transfer.seed = rng();
        config.transfer.extinction = std::uniform_real_distribution<float>(1.0f, 60.0f)(rng);
        config.transfer.below = rng() % 2 ? bake::Below::open : bake::Below::opaque;
        config.transfer.min_transmittance = rng() % 2 ? 0.0f : 1e-3f;
        config.transfer.max_distance = std::uniform_real_distribution<float>(1.0f, 10.0f)(rng);
        // Every other config bends the slab (per-level crossing lists, docs/bake.md "Curvature").
        config.transfer.curvature =
            c % 2 == 1 ? std::uniform_real_distribution<float>(0.02f, 1.0f)(rng) : 0.0f;
        config.zh.mode = rng() % 2 ? bake::ZhMode::paper : bake::ZhMode::refined;
        config.zh.candidates = 1 + rng() % 400;
        compare_backends(config, "random config " + std::to_string(c) + ": " + bake::to_json(config).dump());
    }
}

} // namespace
} // namespace pelt::test

namespace pelt::test {
namespace {

// Settings at the edges of the shader loop budget (bake/include/pelt/bake/limits.h): the most directions,
// candidates and bands, and a max_distance whose step bound is close to the budget. lavapipe silently ends
// an invocation's loops past 65535 iterations, so a layout mistake shows here as a GPU/CPU mismatch.
class LoopBudgetTest : public StagesTest {};

TEST_F(LoopBudgetTest, LargestSettingsAgree) {
    BakeConfig config = bake::default_config();
    config.volume.size = {4, 4, 2};
    config.volume.planes = 64;
    config.hair.coats[0].count = 300; // about 200 hairs per column: 64 planes x 200 stays in the budget
    config.hair.coats[1].count = 100;
    config.transfer.bands = 8;
    config.transfer.directions = 32768;
    config.transfer.min_transmittance = 0.0f;
    config.transfer.extinction = 0.5f;
    // Steps per unit length: 4 + 4 + 2 / 0.5 = 12; 4900 * 12 + 3 = 58803 steps.
    config.transfer.max_distance = 4900.0f;
    config.zh.candidates = 32768;
    config.zh.mode = bake::ZhMode::paper;
    compare_backends(config, "loop budget, paper");
    config.zh.mode = bake::ZhMode::refined;
    config.transfer.directions = 4096;
    compare_backends(config, "loop budget, refined");
    // Bent (a curvature of 0.02: rho = 50 heights), each invocation walking its four voxels' lists.
    config.transfer.curvature = 0.02f;
    compare_backends(config, "loop budget, curved");
}

TEST(LoopBudget, ConfigRejectsTooLongRays) {
    nlohmann::json j;
    j["transfer"]["max_distance"] = 10000.0;
    try {
        bake::parse_config(j);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("transfer.max_distance"), std::string::npos) << e.what();
    }
}

} // namespace
} // namespace pelt::test
