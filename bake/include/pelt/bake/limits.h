#pragma once

#include <cstdint>

#include "pelt/bake/config.h"

namespace pelt::bake {

// The most loop iterations one shader invocation of a bake stage may run. Mesa's llvmpipe (lavapipe,
// the CI device) ends every loop of an invocation once 65535 iterations have run in total (its loop
// limiter is shared by all loops of the invocation and never reset) and says nothing; the result is
// then silently wrong. The stages are laid out so that one invocation stays below this budget, and
// settings that would exceed it are rejected with an error (docs/bake.md "Limits").
inline constexpr uint64_t shader_loop_budget = 60000;

// Upper bound on the voxel steps of one transfer ray: a ray of length max_distance crosses at most
// max_distance / cell_a faces on each axis a, plus the start and end cells.
inline uint64_t transfer_max_steps(const BakeConfig& config) {
    const double per_length = double(config.volume.size[0]) / config.volume.tile +
                              double(config.volume.size[1]) / config.volume.tile +
                              double(config.volume.size[2]) / config.volume.height;
    return uint64_t(double(config.transfer.max_distance) * per_length) + 3;
}

} // namespace pelt::bake
