// Voxelize (paper 3.1, docs/bake.md "Voxelize"): the density of a voxel is the mean over `planes`
// horizontal planes through it of the fraction of the voxel's cell covered by hair cross-sections.
// Each hair's cross-section in a plane is the disc of its radius at that height, and the covered area of
// the cell is computed exactly (circle-rectangle intersection). Overlapping hairs combine as independent
// coverage: coverage = 1 - prod_h (1 - a_h / cell_area), which stays in [0, 1] and does not depend on
// the order of the hairs. x and y wrap: every periodic image of a disc that reaches the cell counts.
#ifndef PELT_VOXELIZE_H
#define PELT_VOXELIZE_H

#include "bake_interface.h"

// asin to float precision with only arithmetic and sqrt, so both backends agree: GLSL's built-in asin
// may be a coarse approximation (Mesa's measured about 1e-4 here). Taylor series
// asin(s) = sum_n c_n s^(2n+1), c_0 = 1, c_n = c_(n-1) (2n-1)^2 / (2n (2n+1)), for |s| <= 1/2, where
// each term shrinks by at least 4x (12 terms: below 1e-8), and the half-angle identity
// asin(x) = pi/2 - 2 asin(sqrt((1 - x) / 2)) above 1/2.
PELT_CONST int VOXELIZE_ASIN_TERMS = 12;

PELT_FN float voxelize_asin(float x) {
    const float a = min(abs(x), 1.0f);
    const bool upper = a > 0.5f;
    const float s = upper ? sqrt(0.5f * (1.0f - a)) : a;
    const float s2 = s * s;
    float term = s;
    float sum = s;
    PELT_UNROLL for (int n = 1; n < VOXELIZE_ASIN_TERMS; ++n) {
        const float odd = float(2 * n - 1);
        term *= s2 * odd * odd / (float(2 * n) * float(2 * n + 1));
        sum += term;
    }
    const float result = upper ? 0.5f * PELT_PI - 2.0f * sum : sum;
    return x < 0.0f ? -result : result;
}

// Integral of sqrt(r^2 - u^2) du from 0 to t, for |t| <= r.
PELT_FN float voxelize_half_chord_integral(float t, float r) {
    const float root = sqrt(max(r * r - t * t, 0.0f));
    return 0.5f * (t * root + r * r * voxelize_asin(t / r));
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
    const float w = sqrt(max(r * r - y * y, 0.0f));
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

// Covered fraction of cell (i, j) in the plane at height z, over the hairs of the cell's bin:
// bin_hairs[bin_begin .. bin_end) are the indices of the hairs whose footprint (the box around the axis
// from root to root + curl, widened by base_radius) overlaps column (i, j), in increasing order.
PELT_FN float voxelize_plane_coverage(PELT_BUFFER_ARG(Hair, hairs) PELT_BUFFER_ARG(uint, bin_hairs) VoxelizeParams p,
                                      uint i, uint j, uint bin_begin, uint bin_end, float z) {
    const vec2 cell = vec2(p.tile / float(p.size_x), p.tile / float(p.size_y));
    const vec2 lo = vec2(float(i) * cell.x, float(j) * cell.y);
    const vec2 hi = lo + cell;
    const vec2 mid = lo + 0.5f * cell;
    const float cell_area = cell.x * cell.y;
    float uncovered = 1.0f;
    for (uint n = bin_begin; n < bin_end; ++n) {
        const Hair hair = hairs[bin_hairs[n]];
        if (z >= hair.tip_height) {
            continue;
        }
        const float t = z / hair.tip_height;
        const float r = hair.base_radius * (1.0f - t);
        vec2 c = hair.root + hair.curl * (t * t);
        // Nearest periodic image of the centre, then its neighbours where the disc can still reach.
        c -= p.tile * floor((c - mid) / p.tile + 0.5f);
        float area = 0.0f;
        PELT_UNROLL for (int dy = -1; dy <= 1; ++dy) {
            PELT_UNROLL for (int dx = -1; dx <= 1; ++dx) {
                area += voxelize_disc_rect_area(c + p.tile * vec2(float(dx), float(dy)), r, lo, hi);
            }
        }
        uncovered *= 1.0f - min(area / cell_area, 1.0f);
    }
    return 1.0f - uncovered;
}

// Density of voxel `index` (layout in bake_interface.h): mean coverage over the planes, which sit at
// the centres of `planes` equal slabs of the voxel. The counted loops run planes x (hairs in the bin)
// iterations; voxelize checks that against the shader loop budget.
// bin_offsets[c] .. bin_offsets[c + 1] delimit column c = j * size_x + i in bin_hairs.
PELT_FN float voxelize_density(PELT_BUFFER_ARG(Hair, hairs) PELT_BUFFER_ARG(uint, bin_hairs)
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
    for (uint s = 0; s < p.planes; ++s) {
        const float z = (float(k) + (float(s) + 0.5f) / float(p.planes)) * dz;
        sum += voxelize_plane_coverage(PELT_BUFFER_PASS(hairs) PELT_BUFFER_PASS(bin_hairs) p, i, j, bin_begin, bin_end, z);
    }
    return sum / float(p.planes);
}

#endif
