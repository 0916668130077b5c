// visible_voxels (bake/include/pelt/bake/visibility.h): level 0 always, above it the 3 x 3 neighbourhood of
// any voxel with density, wrapped across the tile's edges; everything when the skip is off.
#include "pelt/bake/visibility.h"

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "pelt/core/error.h"

namespace pelt::test {
namespace {

TEST(VisibleVoxels, NeighbourhoodOfDensityWrapsAndLevelZeroIsAlwaysSeen) {
    bake::BakeConfig config = bake::default_config();
    config.volume.size = {6, 5, 3};
    const auto [X, Y, Z] = config.volume.size;
    std::vector<float> density(config.voxel_count(), 0.0f);
    const auto index = [&](uint32_t i, uint32_t j, uint32_t k) { return (k * Y + j) * X + i; };
    density[index(0, 4, 2)] = 1e-30f; // a corner voxel of level 2: its neighbourhood wraps in x and y
    const std::vector<uint32_t> visible = bake::visible_voxels(config, density);
    ASSERT_TRUE(std::is_sorted(visible.begin(), visible.end()));
    std::vector<uint32_t> expected;
    for (uint32_t j = 0; j < Y; ++j) {
        for (uint32_t i = 0; i < X; ++i) {
            expected.push_back(index(i, j, 0));
        }
    }
    for (const uint32_t j : {0u, 3u, 4u}) {
        for (const uint32_t i : {0u, 1u, 5u}) {
            expected.push_back(index(i, j, 2));
        }
    }
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(visible, expected);

    config.transfer.skip_hidden = false;
    EXPECT_EQ(bake::visible_voxels(config, density).size(), config.voxel_count());
    density.pop_back();
    EXPECT_THROW(bake::visible_voxels(config, density), Error);
}

} // namespace
} // namespace pelt::test
