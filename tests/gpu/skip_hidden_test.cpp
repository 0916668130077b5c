// Skipping hidden voxels (bake/include/pelt/bake/visibility.h, docs/bake.md "Skipping hidden voxels"):
// on both backends, the default bake with the skip gives every visible voxel bit for bit the SH and lobes
// of the bake without it, and every hidden voxel zero SH and the lobes of a zero SH (g* = 0).
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "pelt/bake/config.h"
#include "pelt/bake/stages.h"
#include "pelt/bake/visibility.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

class SkipHiddenTest : public VulkanTest {};

TEST_F(SkipHiddenTest, VisibleVoxelsAreExactAndHiddenOnesZero) {
    bake::BakeConfig full = bake::default_config();
    full.transfer.directions = 128; // the comparison is bitwise; fewer directions keep it quick
    full.transfer.skip_hidden = false;
    bake::BakeConfig skipping = full;
    skipping.transfer.skip_hidden = true;
    const std::vector<float> density = bake::voxelize::run_cpu(full);
    const std::vector<uint32_t> visible = bake::visible_voxels(skipping, density);
    std::vector<bool> seen(full.voxel_count(), false);
    for (const uint32_t v : visible) {
        seen[v] = true;
    }
    const uint32_t coeffs = full.coeff_count();
    const uint32_t lobe_floats = full.lobe_floats();
    std::printf("default bake: %zu of %llu voxels visible (%.1f%%)\n", visible.size(),
                static_cast<unsigned long long>(full.voxel_count()),
                100.0 * double(visible.size()) / double(full.voxel_count()));
    ASSERT_LT(visible.size(), full.voxel_count()); // the default fur has hidden voxels to skip
    for (const bool gpu : {false, true}) {
        SCOPED_TRACE(gpu ? "gpu" : "cpu");
        const auto transfer = [&](const bake::BakeConfig& c) {
            return gpu ? bake::transfer::run_gpu(ctx(), c, density) : bake::transfer::run_cpu(c, density);
        };
        const auto fit = [&](const bake::BakeConfig& c, const std::vector<float>& sh) {
            return gpu ? bake::zh_fit::run_gpu(ctx(), c, sh) : bake::zh_fit::run_cpu(c, sh);
        };
        const std::vector<float> sh_full = transfer(full);
        const std::vector<float> sh_skip = transfer(skipping);
        const std::vector<float> lobes_full = fit(full, sh_full);
        const std::vector<float> lobes_skip = fit(skipping, sh_skip);
        const std::vector<float> zero_sh(coeffs, 0.0f);
        bake::BakeConfig one = skipping;
        one.volume.size = {1, 1, 1};
        const std::vector<float> zero_fit = fit(one, zero_sh);
        size_t mismatches = 0;
        for (uint64_t v = 0; v < full.voxel_count(); ++v) {
            for (uint32_t i = 0; i < coeffs; ++i) {
                const float expected = seen[v] ? sh_full[v * coeffs + i] : 0.0f;
                mismatches += sh_skip[v * coeffs + i] != expected ? 1 : 0;
            }
            for (uint32_t i = 0; i < lobe_floats; ++i) {
                const float expected = seen[v] ? lobes_full[v * lobe_floats + i] : zero_fit[i];
                mismatches += lobes_skip[v * lobe_floats + i] != expected ? 1 : 0;
            }
        }
        EXPECT_EQ(mismatches, 0u);
        // A zero SH fits to zero coefficients.
        EXPECT_EQ(zero_fit[0], 0.0f);
        for (uint32_t l = 1; l < full.transfer.bands; ++l) {
            EXPECT_EQ(zero_fit[1 + 4 * (l - 1)], 0.0f) << l;
        }
    }
}

} // namespace
} // namespace pelt::test
