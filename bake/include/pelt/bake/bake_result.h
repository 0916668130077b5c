#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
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
// direction: per voxel the hair direction (x, y), 2 floats (docs/bake.md "Hair direction"): the normalised
// coverage-weighted mean of the unit tangents of the hairs crossing the voxel, in volume coordinates, its z
// = sqrt(1 - x^2 - y^2) (the hairs point up: z > 0). Empty means straight up, (0, 0), in every voxel: a bake
// of a density volume, a bake file written without it (format versions 1 and 2) or a result built by hand.
// A bake of hairs is (0, 0) exactly where its density is 0.
// Whether (x, y) is a hair direction's (BakeResult::direction): finite, of a unit vector, x^2 + y^2 <= 1 up
// to the rounding of a normalised float vector (a few units in the last place of 1; 8 float epsilons leave
// room for it and for nothing a real direction needs). The bake file, the fur textures and the reference
// check it.
inline bool is_hair_direction(float x, float y) {
    return std::isfinite(x) && std::isfinite(y) &&
           x * x + y * y <= 1.0f + 8.0f * std::numeric_limits<float>::epsilon();
}

// direct_map: per voxel config.direct_map_texels() transmittances, the direct-light map (pelt/bake/
// direct_map.h; texel b * M + a of voxel v at v * M * M + b * M + a), half-float values held as floats. Empty
// without one: transfer.direct_map 0, a bake file of format versions 1 .. 3, or a result built by hand.
struct BakeResult {
    BakeConfig config;
    std::vector<float> density;
    std::vector<float> sh;
    std::vector<float> lobes;
    std::vector<float> tint;
    std::vector<float> direction;
    std::vector<float> direct_map;

    bool has_direct_map() const { return !direct_map.empty(); }
    bool has_tint() const { return !tint.empty(); }
    // The tint of voxel v, (1, 0) without one.
    float tint_value(uint64_t v) const { return tint.empty() ? 1.0f : tint[2 * v]; }
    float tint_hue(uint64_t v) const { return tint.empty() ? 0.0f : tint[2 * v + 1]; }
    bool has_direction() const { return !direction.empty(); }
    // The hair direction's x and y of voxel v, (0, 0) without one.
    float direction_x(uint64_t v) const { return direction.empty() ? 0.0f : direction[2 * v]; }
    float direction_y(uint64_t v) const { return direction.empty() ? 0.0f : direction[2 * v + 1]; }
};

} // namespace pelt::bake
