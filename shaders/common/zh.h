// ZH fit (paper 2.2 eq. 2.7-2.10, docs/bake.md "ZH fit"): per band l >= 1 one rotated zonal lobe
// g* Y_lm(s) approximating the band's coefficients f_lm. For a fixed unit axis s the best coefficient is
// g* = 4 pi / (2l+1) * p(s) with p(s) = sum_m Y_lm(s) f_lm, and the squared residual is
// |f_l|^2 - 4 pi / (2l+1) * p(s)^2, so the best axis maximises |p(s)| on the sphere.
#ifndef PELT_ZH_H
#define PELT_ZH_H

#include "bake_interface.h"
#include "sh.h"

// How the candidate search reads candidate_basis[i]: a shader may define it (to read a texel buffer)
// before including this header; by default the `candidate_basis` buffer.
#ifndef ZH_CANDIDATE_BASIS
#define ZH_CANDIDATE_BASIS(i) candidate_basis[i]
#endif

PELT_CONST int ZH_NEWTON_ITERATIONS = 8;
// Refined mode polishes the best candidate of this many distinct peaks of |p|: the best-scoring candidate
// need not sit on the highest peak, so polishing one peak can miss the optimum (miss counts:
// docs/bake.md "Stage 3: ZH fit").
PELT_CONST int ZH_PEAKS = 3;
// Candidates within this many candidate spacings of a peak's best candidate belong to that peak.
PELT_CONST float ZH_PEAK_SEPARATION = 2.5f;
// Central-difference step (radians) for the Hessian of p from its analytic gradient: the truncation
// error is O(h^2) and the rounding error O(eps / h); h = 1e-3 balances the two in float32.
PELT_CONST float ZH_HESSIAN_STEP = 1.0e-3f;

// Orthonormal tangent vectors t1, t2 with (t1, t2, n) right-handed, for any unit n
// (Duff et al. 2017, "Building an orthonormal basis, revisited").
PELT_FN void zh_tangent_frame(vec3 n, PELT_OUT(vec3) t1, PELT_OUT(vec3) t2) {
    const float sgn = n.z >= 0.0f ? 1.0f : -1.0f;
    const float a = -1.0f / (sgn + n.z);
    const float b = n.x * n.y * a;
    t1 = vec3(1.0f + sgn * n.x * n.x * a, sgn * b, -sgn * n.x);
    t2 = vec3(b, sgn + n.y * n.y * a, -n.y);
}

// p(s) and its ambient gradient for band l with coefficients f[m + l].
PELT_FN float zh_band_value_grad(int l, vec3 s, PELT_IN_ARRAY(float, f, SH_MAX_BAND_WIDTH),
                                 PELT_OUT(vec3) grad) {
    float value[SH_MAX_BAND_WIDTH];
    vec3 g[SH_MAX_BAND_WIDTH];
    sh_eval_band_grad(l, s, value, g);
    float p = 0.0f;
    grad = vec3(0.0f);
    PELT_UNROLL for (int k = 0; k < SH_MAX_BAND_WIDTH; ++k) {
        if (k < 2 * l + 1) {
            p += value[k] * f[k];
            grad += f[k] * g[k];
        }
    }
    return p;
}

PELT_FN float zh_band_value(int l, vec3 s, PELT_IN_ARRAY(float, f, SH_MAX_BAND_WIDTH)) {
    vec3 unused;
    return zh_band_value_grad(l, s, f, unused);
}

// The lobe's axis on the upper hemisphere (s and -s give the same lobe): z > 0, or on the equator y > 0,
// or x > 0 on the line z = y = 0.
PELT_FN vec3 zh_canonical_axis(vec3 s) {
    const bool flip = s.z < 0.0f || (s.z == 0.0f && (s.y < 0.0f || (s.y == 0.0f && s.x < 0.0f)));
    return flip ? -s : s;
}

// Band 1: p(s) = 0.488603 * dot((-f_1,1, -f_1,-1, f_1,0), s), maximised exactly by that vector.
PELT_FN vec3 zh_band1_axis(PELT_IN_ARRAY(float, f, SH_MAX_BAND_WIDTH)) {
    const vec3 v = vec3(-f[2], -f[0], f[1]);
    const float len2 = dot(v, v);
    return len2 > 0.0f ? v * inversesqrt(len2) : vec3(0.0f, 0.0f, 1.0f);
}

// Band 2: on the unit sphere p(s) = s^T A s with A symmetric and traceless (3z^2 - 1 = 2z^2 - x^2 - y^2),
// so |p| is largest on the eigenvector of A with the largest |eigenvalue|. Cyclic Jacobi rotations.
PELT_FN vec3 zh_band2_axis(PELT_IN_ARRAY(float, f, SH_MAX_BAND_WIDTH)) {
    // Y_2,-2 = k xy, Y_2,-1 = -k yz, Y_2,0 = c (3z^2 - 1), Y_2,1 = -k xz, Y_2,2 = k/2 (x^2 - y^2),
    // k = sqrt(15 / (4 pi)), c = sqrt(5 / (16 pi)).
    const float k = sqrt(15.0f / (4.0f * PELT_PI));
    const float c = sqrt(5.0f / (16.0f * PELT_PI));
    mat3 a = mat3(0.0f);
    a[0][0] = -c * f[2] + 0.5f * k * f[4];
    a[1][1] = -c * f[2] - 0.5f * k * f[4];
    a[2][2] = 2.0f * c * f[2];
    a[0][1] = 0.5f * k * f[0];
    a[1][0] = a[0][1];
    a[1][2] = -0.5f * k * f[1];
    a[2][1] = a[1][2];
    a[0][2] = -0.5f * k * f[3];
    a[2][0] = a[0][2];
    mat3 v = mat3(1.0f);
    PELT_UNROLL for (int sweep = 0; sweep < 8; ++sweep) {
        PELT_UNROLL for (int pq = 0; pq < 3; ++pq) {
            const int p = pq == 2 ? 1 : 0;
            const int q = pq == 0 ? 1 : 2;
            const float apq = a[p][q];
            if (abs(apq) <= 1.0e-30f) {
                continue;
            }
            // Rotation that zeroes a[p][q]: tan = sign(theta) / (|theta| + sqrt(theta^2 + 1)).
            const float theta = (a[q][q] - a[p][p]) / (2.0f * apq);
            const float t = (theta >= 0.0f ? 1.0f : -1.0f) / (abs(theta) + sqrt(theta * theta + 1.0f));
            const float cs = inversesqrt(t * t + 1.0f);
            const float sn = t * cs;
            mat3 r = mat3(1.0f);
            r[p][p] = cs;
            r[q][q] = cs;
            r[q][p] = sn; // row p, column q (GLSL and GLM index [column][row])
            r[p][q] = -sn;
            a = transpose(r) * a * r;
            v = v * r;
        }
    }
    int best = 0;
    PELT_UNROLL for (int i = 1; i < 3; ++i) {
        if (abs(a[i][i]) > abs(a[best][best])) {
            best = i;
        }
    }
    return normalize(v[best]);
}

// Newton's method on the sphere for a stationary point of p near s (the caller keeps the start when the
// result is worse). The Riemannian Hessian is P Hess(F) P - (s . grad F) I in the tangent
// plane; the ambient part comes from central differences of the analytic gradient.
PELT_FN vec3 zh_refine_axis(int l, vec3 s0, PELT_IN_ARRAY(float, f, SH_MAX_BAND_WIDTH), float max_step) {
    vec3 s = s0;
    PELT_DONT_UNROLL for (int it = 0; it < ZH_NEWTON_ITERATIONS; ++it) {
        vec3 t1;
        vec3 t2;
        zh_tangent_frame(s, t1, t2);
        const float h = ZH_HESSIAN_STEP;
        // The gradient at s and at s +- h t1, s +- h t2, in one rolled loop: one copy of the (large)
        // gradient code instead of five keeps the shader small and quick to compile.
        vec3 grad = vec3(0.0f);
        vec3 gp1 = vec3(0.0f);
        vec3 gm1 = vec3(0.0f);
        vec3 gp2 = vec3(0.0f);
        vec3 gm2 = vec3(0.0f);
        PELT_DONT_UNROLL for (int point = 0; point < 5; ++point) {
            const vec3 offset =
                point == 1 ? t1 : (point == 2 ? -t1 : (point == 3 ? t2 : (point == 4 ? -t2 : vec3(0.0f))));
            vec3 g;
            zh_band_value_grad(l, normalize(s + h * offset), f, g);
            grad = point == 0 ? g : grad;
            gp1 = point == 1 ? g : gp1;
            gm1 = point == 2 ? g : gm1;
            gp2 = point == 3 ? g : gp2;
            gm2 = point == 4 ? g : gm2;
        }
        const vec2 g = vec2(dot(grad, t1), dot(grad, t2));
        const float radial = dot(grad, s);
        const float h11 = dot(gp1 - gm1, t1) / (2.0f * h) - radial;
        const float h22 = dot(gp2 - gm2, t2) / (2.0f * h) - radial;
        const float h12 = 0.5f * (dot(gp1 - gm1, t2) + dot(gp2 - gm2, t1)) / (2.0f * h);
        const float det = h11 * h22 - h12 * h12;
        vec2 delta = vec2(0.0f);
        if (abs(det) > 0.0f) {
            delta = -vec2(h22 * g.x - h12 * g.y, h11 * g.y - h12 * g.x) / det;
        }
        const float len = length(delta);
        if (!(len <= max_step)) {
            break; // outside the candidate's basin (or not finite): keep what we have
        }
        s = normalize(s + delta.x * t1 + delta.y * t2);
        if (len < 1.0e-7f) {
            break;
        }
    }
    return s;
}

// One band's lobe: (axis, g*). Mode paper: the best of the K hemisphere candidates (the paper's method).
// Mode refined: closed forms for bands 1 and 2; for l >= 3 the best candidate refined by Newton's method.
// candidate_basis[k * coeffs + i] holds Y_i at candidate k. The candidate loop (K <= 32768), the peaks
// and the Newton iterations are the only counted loops; the last two stay rolled (PELT_DONT_UNROLL).
PELT_FN vec4 zh_fit_band(PELT_BUFFER_ARG(vec4, candidates) PELT_BUFFER_ARG(float, candidate_basis)
                             ZhFitParams p,
                         int coeffs, int l, PELT_IN_ARRAY(float, f, SH_MAX_BAND_WIDTH)) {
    vec3 s;
    const bool refined = p.mode == ZH_MODE_REFINED;
    if (refined && l == 1) {
        s = zh_band1_axis(f);
    } else if (refined && l == 2) {
        s = zh_band2_axis(f);
    } else {
        // The best candidate of each of the ZH_PEAKS highest peaks of |p| (peak = candidates closer than
        // ZH_PEAK_SEPARATION spacings): the global optimum's peak is not always the one whose best
        // candidate scores highest, so refined mode polishes all of them. peak_i = (axis, |p|).
        const float same_peak = cos(ZH_PEAK_SEPARATION * p.candidate_step);
        vec4 peak0 = vec4(0.0f, 0.0f, 1.0f, -1.0f);
        vec4 peak1 = peak0;
        vec4 peak2 = peak0;
        for (uint k = 0u; k < p.candidate_count; ++k) {
            const uint base = k * uint(coeffs) + uint(l * l);
            float v = 0.0f;
            PELT_UNROLL for (int m = 0; m < SH_MAX_BAND_WIDTH; ++m) {
                if (m < 2 * l + 1) {
                    v += ZH_CANDIDATE_BASIS(base + uint(m)) * f[m];
                }
            }
            v = abs(v);
            if (v > peak2.w) {
                const vec4 c = candidates[k];
                const vec4 e = vec4(c.x, c.y, c.z, v);
                const vec3 a = vec3(c.x, c.y, c.z);
                // |dot|: s and -s are the same lobe, and the hemisphere's rim meets itself.
                const bool near0 =
                    peak0.w >= 0.0f && abs(dot(a, vec3(peak0.x, peak0.y, peak0.z))) > same_peak;
                const bool near1 =
                    peak1.w >= 0.0f && abs(dot(a, vec3(peak1.x, peak1.y, peak1.z))) > same_peak;
                if (near0) {
                    peak0 = v > peak0.w ? e : peak0;
                } else if (near1) {
                    peak1 = v > peak1.w ? e : peak1;
                } else {
                    peak2 = e; // a new peak (or the third's better candidate) replaces the lowest
                }
                // Keep peak0.w >= peak1.w >= peak2.w.
                if (peak2.w > peak1.w) {
                    const vec4 t = peak1;
                    peak1 = peak2;
                    peak2 = t;
                }
                if (peak1.w > peak0.w) {
                    const vec4 t = peak0;
                    peak0 = peak1;
                    peak1 = t;
                }
            }
        }
        s = vec3(peak0.x, peak0.y, peak0.z);
        if (refined) {
            // Each peak's start and its Newton result compete (Newton may wander to a saddle): 2 x ZH_PEAKS
            // points, scored in one rolled loop (one copy of the band evaluation).
            float best = -1.0f;
            vec3 polished = s;
            PELT_DONT_UNROLL for (int i = 0; i < 2 * ZH_PEAKS; ++i) {
                const vec4 peak = i < 2 ? peak0 : (i < 4 ? peak1 : peak2);
                if (peak.w >= 0.0f) {
                    const vec3 start = vec3(peak.x, peak.y, peak.z);
                    if (i % 2 == 1) {
                        polished = zh_refine_axis(l, start, f, p.candidate_step);
                    }
                    const vec3 point = i % 2 == 1 ? polished : start;
                    const float v = abs(zh_band_value(l, point, f));
                    if (v > best) {
                        best = v;
                        s = point;
                    }
                }
            }
        }
    }
    s = zh_canonical_axis(s);
    const float g = 4.0f * PELT_PI / float(2 * l + 1) * zh_band_value(l, s, f);
    return vec4(s.x, s.y, s.z, g);
}

#endif
