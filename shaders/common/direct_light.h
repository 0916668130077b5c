// Directional lights shaded per fragment (docs/rendering.md "Direct lights"), written once for GLSL (the
// shell shader) and C++ (the CPU twin, tests).
//
// A directional light of radiance E from the unit direction w adds pi E T(w) to the light a voxel receives
// (docs/lighting.md "Directional light"). Through the SH lighting that is pi E T~(w), the voxel's truncated
// SH transfer evaluated at one point, and a truncated series is poor at points: the transfer is 0 on the
// directions the skin blocks and rises steeply above them, and 5 bands of such a step ring (a voxel open to
// the whole sky reads T~ = 0.81 at the zenith and 1.11 at 44 degrees, where T = 1). Instead the transfer is
// refitted for point lights: the weighted least-squares fit f over the same bands, weight 1 on the cap
// C = {w : w.z > z0} of the tangent frame where a light can arrive (z0 the skin's horizon: 0 for the flat
// bake, below the tangent plane for a bent one, -1 with the skin open) and weight lambda off it,
//   minimise  integral_C (f - T)^2 dw + lambda integral_(S^2 - C) (f - T)^2 dw.
// T is 0 off C, so the right-hand side is T's SH coefficients t (what the lobes hold), and with G the Gram
// matrix of the bands over C (the sphere's is the identity) f's coefficients are W^-1 t, W = (1 - lambda) G
// + lambda I. C is symmetric about the normal, so W couples only equal m; the step at the horizon is zonal
// about the normal, and so is nearly all of the refit: measured over the default fur's voxels, refitting
// the m = 0 block alone is as close to the exact transmittance as refitting every block (docs/accuracy.md
// "Direct lights"). So with t_l0 = g*_l Y_l0(a_l) and Y_l0(w) = k_l P_l(w.z), k_l = sqrt((2l + 1) / (4 pi)),
//   f(w) = T~(w) + sum_{l, l' < n} P_l(a_l.z) g*_l D_ll' P_l'(w.z),   D = k_l k_l' (W_0^-1 - I)_ll',
// n = min(bands, DIRECT_FIT_BANDS), g*_0 = g0 and a_0.z = 1, T~ by the addition theorem as transfer_toward
// has it. lambda = 1 is T~ itself, lambda = 0 the fit over C alone, whose inverse amplifies the lobes' errors
// (engine::direct_light_off_cap_weight is the measured choice). The light then sees clamp(f(w), 0, 1) on C
// (a transmittance) and 0 off it. Per level (engine::direct_light_fit) D is stored row-major as n x n
// floats followed by z0, in the first direct_fit_rows(n) of DIRECT_FIT_ROWS vec4.
#ifndef PELT_DIRECT_LIGHT_H
#define PELT_DIRECT_LIGHT_H

#include "shading.h"

// The most directional lights the shell renderer shades per fragment (ShellFrame::direct_*).
PELT_CONST int DIRECT_MAX_LIGHTS = 4;
// The most bands of the refit (every band a fur can have).
PELT_CONST int DIRECT_FIT_BANDS = SH_MAX_BANDS;
// The vec4 rows that hold an n-band fit: n * n floats of D and z0.
PELT_FN int direct_fit_rows(int n) {
    return (n * n + 1 + 3) / 4;
}
PELT_CONST int DIRECT_FIT_ROWS = (DIRECT_FIT_BANDS * DIRECT_FIT_BANDS + 1 + 3) / 4;
// The row whose z and w hold the fur's column at the level's bottom and top (engine::fur_column), past the
// widest fit's D and z0.
PELT_CONST int DIRECT_COLUMN_ROW = DIRECT_FIT_ROWS - 1;

// P_0(x) .. P_{bands-1}(x) by Bonnet's recursion l P_l = (2l - 1) x P_{l-1} - (l - 1) P_{l-2}, its
// coefficients divided by l where they fold to constants (a division per step costs lavapipe more than the
// rest of the step).
PELT_FN void legendre(float x, int bands, PELT_OUT_ARRAY(float, p, SH_MAX_BANDS)) {
    p[0] = 1.0f;
    PELT_UNROLL for (int l = 1; l < SH_MAX_BANDS; ++l) {
        p[l] = 0.0f;
        if (l < bands) {
            const float a = float(2 * l - 1) / float(l);
            const float b = float(l - 1) / float(l);
            p[l] = l == 1 ? x : a * x * p[l - 1] - b * p[l - 2];
        }
    }
}

// f(d) above for the unit direction d in the tangent frame, from a voxel's lobes (shaders/common/shading.h:
// band l's coefficients are g*_l Y_lm(a_l), a_l normalised here; a zero axis adds nothing) and its level's
// fit rows; 0 off the cap, else clamped to [0, 1].
PELT_FN float transfer_fit_toward(PELT_IN_ARRAY(vec4, lobes, SHADING_MAX_LOBES), float g0, vec3 d, int bands,
                                  PELT_IN_ARRAY(vec4, fit, DIRECT_FIT_ROWS)) {
    const int n = min(bands, DIRECT_FIT_BANDS);
    const int horizon = n * n;
    if (!(d.z > fit[horizon / 4][horizon % 4])) {
        return 0.0f;
    }
    float pd[SH_MAX_BANDS]; // P_l(d.z)
    legendre(d.z, n, pd);
    // tz[l] = g*_l P_l(a_l.z); sum = 4 pi T~(d).
    float tz[SH_MAX_BANDS];
    tz[0] = g0;
    float sum = g0;
    PELT_UNROLL for (int l = 1; l < SH_MAX_BANDS; ++l) {
        tz[l] = 0.0f;
        const vec3 a = vec3(lobes[l - 1].y, lobes[l - 1].z, lobes[l - 1].w);
        const float length2 = dot(a, a);
        if (l < bands && length2 > 0.0f) {
            const vec3 axis = a * inversesqrt(length2);
            float p[SH_MAX_BANDS];
            legendre(dot(axis, d), l + 1, p);
            sum += lobes[l - 1].x * float(2 * l + 1) * p[l];
            legendre(axis.z, l + 1, p);
            tz[l] = lobes[l - 1].x * p[l];
        }
    }
    float f = sum * (1.0f / (4.0f * PELT_PI));
    PELT_UNROLL for (int r = 0; r < DIRECT_FIT_BANDS; ++r) {
        PELT_UNROLL for (int c = 0; c < DIRECT_FIT_BANDS; ++c) {
            if (r < n && c < n) {
                const int k = r * n + c;
                f += tz[r] * fit[k / 4][k % 4] * pd[c];
            }
        }
    }
    return clamp(f, 0.0f, 1.0f);
}

// Open edges (docs/rendering.md "Open edges"): where the mesh's surface ends, so does the fur, and a ray
// towards a light can leave the fur through the side. For the ray from height z0 (a fraction of the fur's
// length `length`) that reaches the boundary's wall after s units of its direction (shell_wall_crossing;
// negative: never) and rises `rise` along the normal per unit (the same units as `length`), the height it
// leaves at, z0 + s rise / length; 1 where it leaves through the top first (a climb past it, s < 0) and for
// a light at or below the tangent plane (rise <= 0, which a bent fur's cap may hold): its ray goes down
// through fur the transmittance upwards does not measure.
PELT_FN float direct_edge_exit(float s, float rise, float length, float z0) {
    if (!(s >= 0.0f) || !(rise > 0.0f) || !(length > 0.0f)) {
        return 1.0f;
    }
    return min(z0 + s * rise / length, 1.0f);
}

// The transmittance t from height z0 towards a light, taken over the part of the fur's column below the
// height the ray leaves at: with C(z) the fraction of the column's mean optical depth below z
// (engine::fur_column), c0 = C(z0) and ce = C(exit), the ray crosses the fraction f = (ce - c0) / (1 - c0) of
// the depth above z0, so its optical depth -ln t becomes f (-ln t): t^f (1 where f = 0, even for t = 0; t
// where no fur lies above z0 or f >= 1).
PELT_FN float direct_edge_transmittance(float t, float c0, float ce) {
    const float above = 1.0f - c0;
    if (!(above > 0.0f)) {
        return t;
    }
    const float f = max(ce - c0, 0.0f) / above;
    if (!(f < 1.0f)) {
        return t;
    }
    if (!(f > 0.0f)) {
        return 1.0f;
    }
    return t > 0.0f ? exp(f * log(t)) : 0.0f;
}

// The direct-light map (docs/rendering.md "Direct-light map", docs/bake.md "Direct-light map"): per voxel the
// transmittance T(w) towards an M x M grid of directions w of the cap z > z0 of the tangent frame, z0 the
// map's horizon (the lowest of the levels' horizons: a light from lower is blocked at every level). The
// cap is warped onto the upper hemisphere by the cosine's affine map z' = (z - z0) / (1 - z0), keeping the
// azimuth; the hemisphere is projected onto the octahedron's upper half, whose diamond |p.x| + |p.y| <= 1
// is turned by 45 degrees onto the square [-1, 1]^2, e = (p.x + p.y, p.x - p.y): the horizon lies on the
// square's edges, the normal at its centre. Texel (a, b) holds the direction of e = 2 ((a, b) + 1/2) / M - 1,
// so that bilinear interpolation between texel centres, clamped half a texel inside the edges, never
// reads past the horizon. A level whose own horizon is higher than z0 holds T = 0 (its rays meet the skin)
// between the two, where the fur is dark anyway.

// The square point of the unit direction d (d.z >= z0, z0 < 1).
PELT_FN vec2 direct_map_encode(vec3 d, float z0) {
    const float z = (d.z - z0) / (1.0f - z0);
    const float r2 = 1.0f - d.z * d.z; // the horizontal length squared, before and after the warp
    const float warped2 = max(1.0f - z * z, 0.0f);
    const float s = r2 > 0.0f ? sqrt(warped2 / r2) : 0.0f;
    const vec3 h = vec3(d.x * s, d.y * s, max(z, 0.0f));
    const vec2 p = vec2(h.x, h.y) / (abs(h.x) + abs(h.y) + h.z);
    return vec2(p.x + p.y, p.x - p.y);
}

// The unit direction of square point e (the inverse of direct_map_encode).
PELT_FN vec3 direct_map_decode(vec2 e, float z0) {
    const vec2 p = 0.5f * vec2(e.x + e.y, e.x - e.y);
    const vec3 h = normalize(vec3(p.x, p.y, 1.0f - abs(p.x) - abs(p.y)));
    const float z = z0 + h.z * (1.0f - z0);
    const float r2 = 1.0f - h.z * h.z;
    const float s = r2 > 0.0f ? sqrt(max(1.0f - z * z, 0.0f) / r2) : 0.0f;
    return normalize(vec3(h.x * s, h.y * s, z));
}

// The map's continuous texel coordinate of d within a voxel's M x M block (texel centres at a + 1/2), clamped
// to [1/2, M - 1/2]: the nearest texel centres' values continue to the horizon.
PELT_FN vec2 direct_map_texel(vec3 d, float z0, int size) {
    const vec2 t = (direct_map_encode(d, z0) * 0.5f + vec2(0.5f)) * float(size);
    return clamp(t, vec2(0.5f), vec2(float(size) - 0.5f));
}

#endif
