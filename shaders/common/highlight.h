// The hair fibres' highlight (docs/rendering.md "Highlights"), written once for GLSL (the shell shader)
// and C++ (the CPU twin, tests, the reference renderer).
//
// A hair is a thin cylinder along its unit tangent t. Light arriving from the unit direction l is
// reflected by the cylinder's surface into the cone of directions r with t . r = -t . l (the mirror
// directions about every normal of the cylinder). Kajiya and Kay's lobe is a power of the cosine between
// the view direction v (towards the viewer) and the nearest direction of that cone:
//   cos = sin_l sin_v - (t . l)(t . v),   sin_x = sqrt(1 - (t . x)^2),
//   S(t, l, v) = max(cos, 0)^exponent,
// 1 exactly on the cone and symmetric in t -> -t (a hair has no preferred end for its reflection). A
// directional light of radiance E (docs/lighting.md: a delta of integral pi E) then adds
//   strength * E * S(t, l, v) * T(l)
// to the fibres' radiance, T(l) the fur's transmittance towards the light, so that `strength` is the
// highlight's peak radiance relative to the radiance a white Lambertian surface facing the light reflects.
// For any incident radiance L(w) the same rule is strength / pi * integral L(w) T(w) S(t, w, v) dw (what
// the reference renderer integrates, docs/accuracy.md).
#ifndef PELT_HIGHLIGHT_H
#define PELT_HIGHLIGHT_H

#include "shading.h"

// The most directional lights the shell renderer's highlight takes (ShellFrame::highlight_*).
PELT_CONST int HIGHLIGHT_MAX_LIGHTS = 4;

// The environment's highlight. S(t, w, v) depends on the light's direction w only through x = t . w: it is
// zonal about the fibre, so by the Funk-Hecke theorem, for incident radiance of SH coefficients L_lm,
//   integral L(w) S(t, w, v) dw = sum_l k_l(t . v) sum_m L_lm Y_lm(t),
//   k_l(c) = 2 pi integral_{-1}^{1} S_c(x) P_l(x) dx,   S_c(x) = max(sqrt(1 - x^2) sqrt(1 - c^2) - x c, 0)^p,
// and k_l(-c) = (-1)^l k_l(c) (x -> -x). The renderer tabulates k_l at c = j / HIGHLIGHT_KERNEL_STEPS,
// j = 0 .. HIGHLIGHT_KERNEL_STEPS (engine::highlight_kernel), and interpolates linearly in |c|.
PELT_CONST int HIGHLIGHT_KERNEL_STEPS = 32;
// The bands of the rest of the lighting that the renderer reflects: 0 .. 2. Once the lights are taken out,
// the rest is smooth; its bands 3 and 4 changed the error against the reference by 0.01 dB or less on the
// sphere and the torus and cost half of the term on lavapipe (docs/rendering.md "Highlights").
PELT_CONST int HIGHLIGHT_ENVIRONMENT_BANDS = 3;

// The hair direction stored per voxel as its (x, y) (docs/bake.md "Hair direction"), back to a unit vector
// in the fur's tangent frame: z = sqrt(1 - x^2 - y^2). A filtered texel's (x, y) is a blend of unit
// vectors' (a shorter vector, or one a rounding step past the unit circle): z from it still gives a unit
// vector, up to that rounding, which the max keeps from a NaN.
PELT_FN vec3 hair_direction(vec2 xy) {
    return vec3(xy.x, xy.y, sqrt(max(1.0f - xy.x * xy.x - xy.y * xy.y, 0.0f)));
}

// S(t, l, v) above, all three unit vectors. The sines' max keeps a rounding step past |t . x| = 1 from a
// NaN.
PELT_FN float highlight_lobe(vec3 t, vec3 l, vec3 v, float exponent) {
    const float tl = dot(t, l);
    const float tv = dot(t, v);
    const float c = sqrt(max(1.0f - tl * tl, 0.0f)) * sqrt(max(1.0f - tv * tv, 0.0f)) - tl * tv;
    return c > 0.0f ? pow(c, exponent) : 0.0f;
}

// The fur's transmittance towards the unit direction d (in the tangent frame) from a voxel's lobes, the
// SH transfer evaluated at d: by the addition theorem, sum_m Y_lm(a) Y_lm(d) = (2l + 1) / (4 pi) P_l(a . d),
// so with the lobes' coefficients g*_l Y_lm(a_l) (shaders/common/shading.h)
//   T(d) = sum_{l < bands} g*_l (2l + 1) / (4 pi) P_l(a_l . d),   g*_0 = g0, P_0 = 1,
// P_l by Bonnet's recursion (l + 1) P_{l+1}(x) = (2l + 1) x P_l(x) - l P_{l-1}(x). The lobes' axes are
// normalised first (a quantised axis is unit only to its storage's precision); a zero axis adds nothing.
// The truncated series rings: it can exceed 1 towards a clear sky or dip below 0 behind the skin, where a
// transmittance cannot go, so it is clamped to [0, 1] (docs/rendering.md "Highlights" measures how much).
PELT_FN float transfer_toward(PELT_IN_ARRAY(vec4, lobes, SHADING_MAX_LOBES), float g0, vec3 d, int bands) {
    float sum = g0;
    PELT_UNROLL for (int k = 0; k < SHADING_MAX_LOBES; ++k) {
        const int l = k + 1;
        if (l < bands) {
            const vec3 axis = vec3(lobes[k].y, lobes[k].z, lobes[k].w);
            const float length2 = dot(axis, axis);
            if (length2 > 0.0f) {
                const float x = dot(axis, d) / sqrt(length2);
                float p0 = 1.0f; // P_{j-1}
                float p1 = x;    // P_j
                PELT_UNROLL for (int j = 1; j < SHADING_MAX_LOBES; ++j) {
                    if (j < l) {
                        const float p2 = (float(2 * j + 1) * x * p1 - float(j) * p0) / float(j + 1);
                        p0 = p1;
                        p1 = p2;
                    }
                }
                sum += lobes[k].x * float(2 * l + 1) * p1;
            }
        }
    }
    return clamp(sum / (4.0f * PELT_PI), 0.0f, 1.0f);
}

#endif
