#pragma once

// Which voxels the shell renderer can see (docs/bake.md "Skipping hidden voxels"): the bake gives the others
// no transfer or fit work and zero coefficients.

#include <cstdint>
#include <span>
#include <vector>

#include "pelt/bake/config.h"

namespace pelt::bake {

// The voxels any texture fetch of the shell renderer can reach, as ascending voxel indices. Every voxel of
// level 0 (the skin is shaded with level 0's lobes wherever it is drawn, without a density test), and at
// level k >= 1 every voxel with a density > 0 in its 3 x 3 neighbourhood within the level (x and y
// wrapped): a shell fragment is kept only where the bilinear density of its level is > 0, and a bilinear
// fetch at a point reads the 2 x 2 texels around it, so a voxel's lobes reach a kept fragment exactly when
// it or one of its 8 neighbours has density. Levels are fetched one at a time (never blended in z). With
// config.transfer.skip_hidden false, every voxel. Throws pelt::Error when density's size does not match.
std::vector<uint32_t> visible_voxels(const BakeConfig& config, std::span<const float> density);

} // namespace pelt::bake
