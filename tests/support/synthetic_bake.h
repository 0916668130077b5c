#pragma once

// Bakes made by hand for the renderer's tests, instead of running the bake stages (no GPU bake, to keep
// lavapipe fast): the default config at a given size and band count, zero SH, and the density and lobes
// each test chooses.

#include <array>
#include <cstdint>

#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"

namespace pelt::test {

// The default config at `size` voxels (X, Y, Z) and `bands` bands, without a direct-light map: every density
// `density`, every SH
// coefficient and lobe float 0.
inline bake::BakeResult blank_bake(std::array<uint32_t, 3> size, uint32_t bands, float density = 0.0f) {
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.config.volume.size = size;
    bake.config.transfer.bands = bands;
    bake.config.transfer.direct_map = 0; // no direct-light map: a test that wants one fills it
    const uint64_t voxels = bake.config.voxel_count();
    bake.density.assign(voxels, density);
    bake.sh.assign(voxels * bake.config.coeff_count(), 0.0f);
    bake.lobes.assign(voxels * bake.config.lobe_floats(), 0.0f);
    return bake;
}

// blank_bake, then fill(i, j, k, density, lobe) for every voxel (i, j, k), element (k Y + j) X + i:
// `density` (float&) starts at 0, `lobe` (float*) points at the voxel's lobe_floats() zeros, g*_0 then
// (g*_l, x, y, z) for l = 1 .. bands-1.
template <class Fill>
bake::BakeResult filled_bake(std::array<uint32_t, 3> size, uint32_t bands, Fill fill) {
    bake::BakeResult bake = blank_bake(size, bands);
    const auto [X, Y, Z] = size;
    for (uint32_t k = 0; k < Z; ++k) {
        for (uint32_t j = 0; j < Y; ++j) {
            for (uint32_t i = 0; i < X; ++i) {
                const uint64_t v = (uint64_t(k) * Y + j) * X + i;
                fill(i, j, k, bake.density[v], bake.lobes.data() + v * bake.config.lobe_floats());
            }
        }
    }
    return bake;
}

} // namespace pelt::test
