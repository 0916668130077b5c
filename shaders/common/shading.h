// Per-fragment PRT shading (docs/rendering.md "Shading function"), written once for GLSL and C++: the one
// function the shell fragment shader calls, and the CPU twin and tests call too.
//
// docs/conventions.md "Data path": a voxel's transfer is one zonal lobe per band, (g*_l, s_l) with s_l in the
// tangent frame (docs/bake.md). A lobe's SH coefficients are g*_l Y_lm(s_l) (docs/conventions.md "ZH lobes"),
// so its product with the lighting L_lm is, per band,
//   g*_l sum_m Y_lm(axis_world) L_lm,   axis_world = normalize(TBN s_l),
// and the radiance is albedo * max(0, g0 Y_00 L_00 + sum_{l>=1} g*_l sum_m Y_lm(axis_world) L_lm).
// Only band l is evaluated for lobe l (2l+1 basis functions, docs/rendering.md "Per-fragment cost"): the full
// basis per lobe and dynamically indexed 25..64-element arrays are what made the naive fragment shader slow.
#ifndef PELT_SHADING_H
#define PELT_SHADING_H

#include "sh.h"

// One lobe per band l = 1 .. SH_MAX_BANDS-1; band 0 is the scalar g0.
PELT_CONST int SHADING_MAX_LOBES = SH_MAX_BANDS - 1;

// Band l alone at the unit direction d: y[l + m] = Y_l,m(d), m = -l..l; y[j] for j > 2l is untouched.
// The same Cartesian recurrence as sh_eval (shaders/common/sh.h), restricted to band l: for each m <= l,
// Q_l^m from Q_m^m upwards, then C_m, S_m. Constant trip counts with guards, so both loops unroll and,
// when the caller's l is a constant (the unrolled lobe loop of shade_prt), fold to straight-line code
// with static indices. At most 8 * 8 guarded iterations, all unrolled: nothing counts against
// lavapipe's loop budget.
PELT_FN void sh_eval_band(int l, vec3 d, PELT_OUT_ARRAY(float, y, SH_MAX_BAND_WIDTH)) {
    const float sqrt2 = sqrt(2.0f);
    float c = 1.0f; // C_m
    float s = 0.0f; // S_m
    float qmm = 1.0f / sqrt(4.0f * PELT_PI);
    PELT_UNROLL for (int m = 0; m < SH_MAX_BANDS; ++m) {
        if (m <= l) {
            if (m > 0) {
                const float c_next = d.x * c - d.y * s;
                s = d.x * s + d.y * c;
                c = c_next;
                qmm *= -sqrt(float(2 * m + 1) / float(2 * m));
            }
            float q2 = 0.0f; // Q_{k-2}^m
            float q1 = qmm;  // Q_{k-1}^m, starting at k = m
            PELT_UNROLL for (int k = 1; k < SH_MAX_BANDS; ++k) {
                if (k > m && k <= l) {
                    const float q = sh_a(k, m) * d.z * q1 - (k > m + 1 ? sh_b(k, m) * q2 : 0.0f);
                    q2 = q1;
                    q1 = q;
                }
            }
            if (m == 0) {
                y[l] = q1;
            } else {
                y[l + m] = sqrt2 * q1 * c;
                y[l - m] = sqrt2 * q1 * s;
            }
        }
    }
}

// sum_m Y_lm(d) L_lm for band l >= 0 (d unit): band l of the lighting seen along d.
PELT_FN vec3 sh_band_dot(int l, vec3 d, PELT_IN_ARRAY(vec3, lighting, SH_MAX_COEFFS)) {
    float y[SH_MAX_BAND_WIDTH];
    sh_eval_band(l, d, y);
    vec3 sum = vec3(0.0f);
    PELT_UNROLL for (int j = 0; j < SH_MAX_BAND_WIDTH; ++j) {
        if (j <= 2 * l) {
            sum += y[j] * lighting[l * l + j]; // index l*l + l + m with j = l + m
        }
    }
    return sum;
}

// The shading function (docs/rendering.md "Shading function").
//   lobes[l - 1] = (g*_l, axis s_l) for l = 1 .. bands-1, the axis in the tangent frame (x = T, y = B,
//                  z = N; docs/bake.md), unit length up to the texture's quantisation: it is normalised
//                  after the rotation. A zero axis contributes nothing (instead of a NaN).
//   g0           = band 0's coefficient (the DC term, Y_00 constant).
//   tbn          = columns T, B, N in world space, orthonormal (a mirrored frame is fine).
//   lighting[i]  = RGB SH of the incident radiance, i = l*l + l + m; bands >= `bands` unused.
//   bands        = 1 .. SH_MAX_BANDS.
// The sum is clamped at 0 per channel: a truncated SH product rings negative on the side away from a
// bright light (docs/lighting.md "Windows (de-ringing)": a sun through 5 bands), and negative radiance is not
// light; the clamp hides the ringing rather than fixing it (a window on the lighting does that,
// docs/lighting.md).
PELT_FN vec3 shade_prt(PELT_IN_ARRAY(vec4, lobes, SHADING_MAX_LOBES), float g0, mat3 tbn,
                       PELT_IN_ARRAY(vec3, lighting, SH_MAX_COEFFS), int bands, vec3 albedo) {
    vec3 sum = (g0 / sqrt(4.0f * PELT_PI)) * lighting[0];
    // Unrolled with l = k + 1 constant in each copy: sh_eval_band folds to band l's polynomials.
    PELT_UNROLL for (int k = 0; k < SHADING_MAX_LOBES; ++k) {
        const int l = k + 1;
        if (l < bands) {
            const vec3 axis = tbn * vec3(lobes[k].y, lobes[k].z, lobes[k].w);
            const float length2 = dot(axis, axis);
            if (length2 > 0.0f) {
                sum += lobes[k].x * sh_band_dot(l, axis / sqrt(length2), lighting);
            }
        }
    }
    return albedo * max(sum, vec3(0.0f));
}

// shade_prt with every band's basis functions evaluated per lobe (sh_eval) and band l's kept: the same
// sum, the straightforward way to write it, kept as the baseline of the per-fragment strategies
// (SHELL_EVAL_FULL, docs/rendering.md "Per-fragment cost").
PELT_FN vec3 shade_prt_full(PELT_IN_ARRAY(vec4, lobes, SHADING_MAX_LOBES), float g0, mat3 tbn,
                            PELT_IN_ARRAY(vec3, lighting, SH_MAX_COEFFS), int bands, vec3 albedo) {
    vec3 sum = (g0 / sqrt(4.0f * PELT_PI)) * lighting[0];
    PELT_UNROLL for (int k = 0; k < SHADING_MAX_LOBES; ++k) {
        const int l = k + 1;
        if (l < bands) {
            const vec3 axis = tbn * vec3(lobes[k].y, lobes[k].z, lobes[k].w);
            const float length2 = dot(axis, axis);
            if (length2 > 0.0f) {
                float y[SH_MAX_COEFFS];
                sh_eval(axis / sqrt(length2), bands, y);
                vec3 band = vec3(0.0f);
                PELT_UNROLL for (int m = -SH_MAX_BANDS + 1; m < SH_MAX_BANDS; ++m) {
                    if (m >= -l && m <= l) {
                        band += y[l * l + l + m] * lighting[l * l + l + m];
                    }
                }
                sum += lobes[k].x * band;
            }
        }
    }
    return albedo * max(sum, vec3(0.0f));
}

// g*_l of the clamped cosine max(0, N . w) about N in the lobe convention above (its SH coefficients are
// g*_l Y_lm(N)): g*_l = 2 pi integral_0^1 x P_l(x) dx, the irradiance factors A_l (pi, 2 pi / 3, pi / 4,
// 0, -pi / 24, 0, pi / 64, 0 for l = 0 .. 7; zero for odd l > 1). A skin with no fur above it is lit by
// lobes along N with these weights: albedo times its irradiance.
PELT_FN float clamped_cosine_lobe(int l) {
    return l == 0   ? PELT_PI
           : l == 1 ? 2.0f * PELT_PI / 3.0f
           : l == 2 ? PELT_PI / 4.0f
           : l == 4 ? -PELT_PI / 24.0f
           : l == 6 ? PELT_PI / 64.0f
                    : 0.0f;
}

#endif
