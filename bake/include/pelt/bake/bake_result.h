#pragma once

#include <cstdint>
#include <vector>

#include "pelt/bake/config.h"

namespace pelt::bake {

// A baked fur volume in memory. Voxel (i, j, k) is element (k * Y + j) * X + i; level k = 0 touches the
// skin. Per voxel: density; config.coeff_count() SH coefficients (index l*l + l + m); and
// config.lobe_floats() lobe values: g*_0, then for l = 1 .. L-1 the four values (g*_l, x, y, z), the
// lobe's SH coefficients being g*_l Y_lm(axis) with a unit axis on the upper hemisphere.
struct BakeResult {
    BakeConfig config;
    std::vector<float> density;
    std::vector<float> sh;
    std::vector<float> lobes;
};

} // namespace pelt::bake
