#pragma once

#include <cstdint>
#include <vector>

#include "pelt/bake/config.h"

namespace pelt::bake {

// A baked fur volume in memory. Voxel (i, j, k) is element (k * Y + j) * X + i; level k = 0 touches the
// skin. Per voxel: density; config.coeff_count() SH coefficients (index l*l + l + m); and
// config.lobe_floats() lobe values: g*_0, then for l = 1 .. L-1 the four values (g*_l, x, y, z), the
// lobe's SH coefficients being g*_l Y_lm(axis) with a unit axis on the upper hemisphere.
// tint: per voxel (value, hue), 2 floats (docs/bake.md "Tint"): the coverage-weighted mean over the hairs
// crossing the voxel of their brightness factor (> 0) and hue shift (turns, |hue| <= 0.5), which the
// renderer applies to the fur's base colour (shaders/common/tint.h). Empty means neutral, (1, 0) in every
// voxel: a bake of a density volume (no hairs), a bake file written without tint, or a result built by
// hand. A bake of hairs is (1, 0) exactly where its density is 0.
struct BakeResult {
    BakeConfig config;
    std::vector<float> density;
    std::vector<float> sh;
    std::vector<float> lobes;
    std::vector<float> tint;

    bool has_tint() const { return !tint.empty(); }
    // The tint of voxel v, (1, 0) without one.
    float tint_value(uint64_t v) const { return tint.empty() ? 1.0f : tint[2 * v]; }
    float tint_hue(uint64_t v) const { return tint.empty() ? 0.0f : tint[2 * v + 1]; }
};

} // namespace pelt::bake
