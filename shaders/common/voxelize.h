// Voxelize (paper 3.1, docs/bake.md "Voxelize"): the density of a voxel is the mean over `planes`
// horizontal planes through it of the fraction of the voxel's cell covered by hair cross-sections.
// Each hair's cross-section in a plane is the disc of its radius at that height, and the covered area of
// the cell is computed exactly (circle-rectangle intersection). Overlapping hairs combine as independent
// coverage: coverage = 1 - prod_h (1 - a_h / cell_area), which stays in [0, 1] and does not depend on
// the order of the hairs. x and y wrap: every periodic image of a disc that reaches the cell counts.
// The voxel's tint (value, hue; docs/bake.md "Tint") is the mean of the tints of the hairs crossing it,
// each weighted by its cross-section area inside the voxel's cell summed over the planes; (1, 0) where the
// density is 0. The voxel's hair direction (docs/bake.md "Hair direction") is the same weighted mean of the
// hairs' unit tangents, normalised; straight up, (0, 0, 1), where the density is 0.
#ifndef PELT_VOXELIZE_H
#define PELT_VOXELIZE_H

#include "bake_interface.h"

// How the coverage loop reads bin entry n and hair i: a shader may define these (to read texel buffers)
// before including this header; by default the `bin_hairs` and `hairs` buffers.
#ifndef VOXELIZE_BIN_ENTRY
#define VOXELIZE_BIN_ENTRY(n) bin_hairs[n]
#endif
#ifndef VOXELIZE_HAIR
#define VOXELIZE_HAIR(i) hairs[i]
#endif

// asin(a / r) for 0 <= a <= r, to float precision with only arithmetic and sqrt, so both backends
// agree: GLSL's built-in asin may be a coarse approximation (the difference measured on lavapipe is in
// docs/bake.md "Stage 1: voxelize"). Taylor series asin(s) = sum_n c_n s^(2n+1),
// c_n = (2n)! / (4^n (n!)^2 (2n+1)), for s <= 1/2, where terms n = 0..11 leave an error below 1e-8 (each term
// shrinks at least 4x); above a = r / 2 the half-angle identity asin(x) = pi/2 - 2 asin(sqrt((1 - x) / 2))
// with its argument taken from r - a, which is exact there, instead of from the rounded a / r (sqrt would
// turn that rounding into ~sqrt(eps) near a = r). One series evaluation, Horner form, no loop.
PELT_FN float voxelize_asin_ratio(float a, float r) {
    const bool upper = a > 0.5f * r;
    const float s = upper ? sqrt(0.5f * (r - a) / r) : a / r;
    const float z = s * s;
    float p = 88179.0f / 12058624.0f;
    p = p * z + 46189.0f / 5505024.0f;
    p = p * z + 12155.0f / 1245184.0f;
    p = p * z + 6435.0f / 557056.0f;
    p = p * z + 143.0f / 10240.0f;
    p = p * z + 231.0f / 13312.0f;
    p = p * z + 63.0f / 2816.0f;
    p = p * z + 35.0f / 1152.0f;
    p = p * z + 5.0f / 112.0f;
    p = p * z + 3.0f / 40.0f;
    p = p * z + 1.0f / 6.0f;
    const float series = s + s * z * p;
    return upper ? 0.5f * PELT_PI - 2.0f * series : series;
}

// Integral of sqrt(r^2 - u^2) du from 0 to t, for |t| <= r. (r - a)(r + a), not r^2 - t^2, which cancels
// near |t| = r.
PELT_FN float voxelize_half_chord_integral(float t, float r) {
    const float a = min(abs(t), r);
    const float root = sqrt((r - a) * (r + a));
    const float h = 0.5f * (a * root + r * r * voxelize_asin_ratio(a, r));
    return t < 0.0f ? -h : h;
}

// Area of the disc of radius r at the origin inside the quadrant {u >= x, v >= y}:
// Q(x, y) = integral over u in [x, r] of clamp(s(u) - y, 0, 2 s(u)) du, s(u) = sqrt(r^2 - u^2),
// split where the chord at height y starts and ends (|u| = w, w = sqrt(r^2 - y^2)).
PELT_FN float voxelize_quadrant_area(float x, float y, float r) {
    if (y >= r || x >= r) {
        return 0.0f;
    }
    const float xl = max(x, -r);
    if (y <= -r) {
        return 2.0f * (voxelize_half_chord_integral(r, r) - voxelize_half_chord_integral(xl, r));
    }
    const float w = sqrt(max((r - y) * (r + y), 0.0f));
    // |u| < w: the chord crosses v = y, the part above y has length s(u) - y.
    const float a = clamp(xl, -w, w);
    float area = voxelize_half_chord_integral(w, r) - voxelize_half_chord_integral(a, r) - y * (w - a);
    if (y < 0.0f) {
        // w <= |u| <= r: the whole chord (length 2 s(u)) lies above y < 0.
        const float left = clamp(xl, -r, -w);
        area += 2.0f * (voxelize_half_chord_integral(-w, r) - voxelize_half_chord_integral(left, r));
        const float right = clamp(xl, w, r);
        area += 2.0f * (voxelize_half_chord_integral(r, r) - voxelize_half_chord_integral(right, r));
    }
    return area;
}

// Exact area of the disc (centre c, radius r) inside the rectangle [lo, hi].
PELT_FN float voxelize_disc_rect_area(vec2 c, float r, vec2 lo, vec2 hi) {
    if (r <= 0.0f || c.x + r <= lo.x || c.x - r >= hi.x || c.y + r <= lo.y || c.y - r >= hi.y) {
        return 0.0f;
    }
    const vec2 a = lo - c;
    const vec2 b = hi - c;
    const float area = voxelize_quadrant_area(a.x, a.y, r) - voxelize_quadrant_area(b.x, a.y, r) -
                       voxelize_quadrant_area(a.x, b.y, r) + voxelize_quadrant_area(b.x, b.y, r);
    return max(area, 0.0f); // the four terms cancel to rounding when the overlap is a sliver
}

// A bin entry: hair index << 8 | (image x shift + 8) << 4 | (image y shift + 8), the shifts in tiles
// (-8 .. 7) of the periodic image of the hair that reaches the column.
PELT_CONST uint VOXELIZE_SHIFT_BIAS = 8u;

// The value factor of the hair tint at height fraction t = z / tip_height of a hair: the config's
// root-to-tip gradient root_value + (tip_value - root_value) t (docs/bake.md "Tint"), t clamped to [0, 1]
// (above the tip the hair covers nothing, so the clamp only keeps the factor finite and positive).
PELT_FN float voxelize_value_gradient(VoxelizeParams p, float t) {
    return p.root_value + (p.tip_value - p.root_value) * clamp(t, 0.0f, 1.0f);
}

// The unit tangent of a hair's axis at height fraction t = z / tip_height, pointing up, from the root: the
// axis root + curl t^2 rises by tip_height per unit of t and moves by 2 curl t, so its derivative along z is
// (2 curl t / tip_height, 1).
PELT_FN vec3 voxelize_hair_tangent(vec2 curl, float tip_height, float t) {
    return normalize(vec3(curl * (2.0f * t / tip_height), 1.0f));
}

// Covered fraction of cell (i, j) in the plane at height z, over the entries of the cell's bin:
// bin_hairs[bin_begin .. bin_end) are the hair images whose footprint (the box around the axis from root
// to root + curl, widened by base_radius) overlaps column (i, j), in increasing hair order. One exact
// disc-rectangle area per entry: the binning already chose the image. tint_sums gains, per entry, its area
// a, a times the hair's value (times the gradient at z) and a times its hue: the coverage weights of the
// tint's mean (voxelize_mean_tint); direction_sums gains a times the hair's unit tangent at z
// (voxelize_hair_tangent), the weights of the direction's mean (voxelize_mean_direction).
PELT_FN float voxelize_plane(PELT_BUFFER_ARG(Hair, hairs) PELT_BUFFER_ARG(uint, bin_hairs) VoxelizeParams p,
                             uint i, uint j, uint bin_begin, uint bin_end, float z,
                             PELT_INOUT(vec3) tint_sums, PELT_INOUT(vec3) direction_sums) {
    const vec2 cell = vec2(p.tile / float(p.size_x), p.tile / float(p.size_y));
    const vec2 lo = vec2(float(i) * cell.x, float(j) * cell.y);
    const vec2 hi = lo + cell;
    const float cell_area = cell.x * cell.y;
    float uncovered = 1.0f;
    // Images of one hair are disjoint (r <= tile / 2) and adjacent in the bin: their areas add, and only
    // distinct hairs combine as independent coverage.
    uint current = 0xffffffffu;
    float hair_area = 0.0f;
    for (uint n = bin_begin; n < bin_end; ++n) {
        const uint entry = VOXELIZE_BIN_ENTRY(n);
        if ((entry >> 8u) != current) {
            uncovered *= 1.0f - min(hair_area / cell_area, 1.0f);
            hair_area = 0.0f;
            current = entry >> 8u;
        }
        const Hair hair = VOXELIZE_HAIR(entry >> 8u);
        const vec2 shift = vec2(float(int((entry >> 4u) & 15u) - int(VOXELIZE_SHIFT_BIAS)),
                                float(int(entry & 15u) - int(VOXELIZE_SHIFT_BIAS)));
        // Above the tip the radius is <= 0 and the area 0.
        const float t = z / hair.tip_height;
        const float r = hair.base_radius * (1.0f - t);
        const vec2 c = hair.root + hair.curl * (t * t) + p.tile * shift;
        const float area = voxelize_disc_rect_area(c, r, lo, hi);
        hair_area += area;
        tint_sums += area * vec3(1.0f, hair.value * voxelize_value_gradient(p, t), hair.hue);
        direction_sums += area * voxelize_hair_tangent(hair.curl, hair.tip_height, t);
    }
    uncovered *= 1.0f - min(hair_area / cell_area, 1.0f); // rounding can put a covered cell a hair above 1
    return 1.0f - uncovered;
}

// voxelize_plane without the tint and the direction.
PELT_FN float voxelize_plane_coverage(PELT_BUFFER_ARG(Hair, hairs) PELT_BUFFER_ARG(uint, bin_hairs)
                                          VoxelizeParams p,
                                      uint i, uint j, uint bin_begin, uint bin_end, float z) {
    vec3 tint_sums = vec3(0.0f);
    vec3 direction_sums = vec3(0.0f);
    return voxelize_plane(PELT_BUFFER_PASS(hairs) PELT_BUFFER_PASS(bin_hairs) p, i, j, bin_begin, bin_end, z,
                          tint_sums, direction_sums);
}

// The tint of a voxel (value, hue) from its density and its tint sums (weight, weight * value,
// weight * hue): the coverage-weighted mean of its hairs' tints, and exactly the neutral (1, 0) where the
// density is 0 (no hair, or only slivers whose coverage rounds to 0). The hue is averaged linearly, not on
// the circle: |hue| <= 0.5 for every hair, so the mean is too, up to the rounding that the clamp removes.
PELT_FN vec2 voxelize_mean_tint(float density, vec3 tint_sums) {
    if (!(density > 0.0f) || !(tint_sums.x > 0.0f)) {
        return vec2(1.0f, 0.0f);
    }
    return vec2(tint_sums.y / tint_sums.x, clamp(tint_sums.z / tint_sums.x, -0.5f, 0.5f));
}

// The hair direction of a voxel from its density and its direction sums (the coverage-weighted sum of its
// hairs' unit tangents): their mean, normalised, as (x, y); z = sqrt(1 - x^2 - y^2) > 0, since every
// tangent points up. Exactly (0, 0), straight up, where the density is 0 or nothing was summed.
PELT_FN vec2 voxelize_mean_direction(float density, vec3 direction_sums) {
    if (!(density > 0.0f) || !(direction_sums.z > 0.0f)) {
        return vec2(0.0f);
    }
    return vec2(direction_sums.x, direction_sums.y) / length(direction_sums);
}

// What voxelize writes per voxel: the density, the tint (value, hue) and the hair direction (x, y).
struct VoxelizeVoxel {
    float density;
    vec2 tint;
    vec2 direction;
};

// Density, tint and hair direction of voxel `index` (layout in bake_interface.h). The density is the mean
// coverage over the planes, which sit at the centres of `planes` equal slabs of the voxel; the tint and the
// direction the means of voxelize_mean_tint and voxelize_mean_direction over all planes' areas. The counted
// loops run planes x (hairs in the bin) iterations; voxelize checks that against the shader loop budget.
// bin_offsets[c] .. bin_offsets[c + 1] delimit column c = j * size_x + i in bin_hairs.
PELT_FN VoxelizeVoxel voxelize_voxel(PELT_BUFFER_ARG(Hair, hairs) PELT_BUFFER_ARG(uint, bin_hairs)
                                         PELT_BUFFER_ARG(uint, bin_offsets) VoxelizeParams p,
                                     uint index) {
    const uint i = index % p.size_x;
    const uint j = (index / p.size_x) % p.size_y;
    const uint k = index / (p.size_x * p.size_y);
    const uint column = j * p.size_x + i;
    const uint bin_begin = bin_offsets[column];
    const uint bin_end = bin_offsets[column + 1u];
    const float dz = p.height / float(p.size_z);
    float sum = 0.0f;
    vec3 tint_sums = vec3(0.0f);
    vec3 direction_sums = vec3(0.0f);
    for (uint s = 0; s < p.planes; ++s) {
        const float z = (float(k) + (float(s) + 0.5f) / float(p.planes)) * dz;
        sum += voxelize_plane(PELT_BUFFER_PASS(hairs) PELT_BUFFER_PASS(bin_hairs) p, i, j, bin_begin, bin_end,
                              z, tint_sums, direction_sums);
    }
    VoxelizeVoxel voxel;
    voxel.density = sum / float(p.planes);
    voxel.tint = voxelize_mean_tint(voxel.density, tint_sums);
    voxel.direction = voxelize_mean_direction(voxel.density, direction_sums);
    return voxel;
}

// The density alone (voxelize_voxel's density).
PELT_FN float voxelize_density(PELT_BUFFER_ARG(Hair, hairs) PELT_BUFFER_ARG(uint, bin_hairs)
                                   PELT_BUFFER_ARG(uint, bin_offsets) VoxelizeParams p,
                               uint index) {
    return voxelize_voxel(PELT_BUFFER_PASS(hairs) PELT_BUFFER_PASS(bin_hairs) PELT_BUFFER_PASS(bin_offsets) p,
                          index)
        .density;
}

#endif
