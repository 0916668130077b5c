#include "pelt/bake/visibility.h"

#include <string>

#include "pelt/core/error.h"

namespace pelt::bake {

std::vector<uint32_t> visible_voxels(const BakeConfig& config, std::span<const float> density) {
    const uint64_t voxels = config.voxel_count();
    if (density.size() != voxels) {
        throw Error("visible_voxels: density has " + std::to_string(density.size()) +
                    " voxels, volume.size needs " + std::to_string(voxels));
    }
    const auto [X, Y, Z] = config.volume.size;
    std::vector<uint32_t> visible;
    visible.reserve(voxels);
    for (uint32_t k = 0; k < Z; ++k) {
        const float* level = density.data() + uint64_t(k) * X * Y;
        for (uint32_t j = 0; j < Y; ++j) {
            for (uint32_t i = 0; i < X; ++i) {
                bool seen = k == 0 || !config.transfer.skip_hidden;
                for (int dj = -1; dj <= 1 && !seen; ++dj) {
                    const uint32_t y = uint32_t((int64_t(j) + dj + Y) % Y);
                    for (int di = -1; di <= 1 && !seen; ++di) {
                        const uint32_t x = uint32_t((int64_t(i) + di + X) % X);
                        seen = level[uint64_t(y) * X + x] > 0.0f;
                    }
                }
                if (seen) {
                    visible.push_back(uint32_t((uint64_t(k) * Y + j) * X + i));
                }
            }
        }
    }
    return visible;
}

} // namespace pelt::bake
