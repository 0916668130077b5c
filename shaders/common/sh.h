// Real spherical harmonics, written once for GLSL and C++ (docs/bake.md "SH basis").
//
// Convention (docs/conventions.md "Real spherical harmonics"): real SH with the Condon-Shortley phase, index
// i = l*l + l + m, so that Y_1,-1 = -0.488603 y, Y_1,0 = 0.488603 z, Y_1,1 = -0.488603 x.
//
// Evaluated from Cartesian coordinates of a unit vector, never through angles:
//   Y_l,0  = Q_l^0(z)
//   Y_l,m  = sqrt(2) Q_l^m(z) C_m(x, y),   Y_l,-m = sqrt(2) Q_l^m(z) S_m(x, y)   (m > 0)
// where C_m + i S_m = (x + i y)^m (so C_m = sin^m(theta) cos(m phi)) and Q_l^m = K_l^m P_l^m / sin^m(theta)
// is the normalised associated Legendre function with the sin^m factor moved into C_m, S_m. Q obeys
//   Q_m^m     = -sqrt((2m+1)/(2m)) Q_{m-1}^{m-1},   Q_0^0 = 1/sqrt(4 pi)
//   Q_l^m     = a_l^m z Q_{l-1}^m - b_l^m Q_{l-2}^m
//   a_l^m     = sqrt((4l^2-1)/(l^2-m^2)),  b_l^m = sqrt((2l+1)/(2l-3) * ((l-1)^2-m^2)/(l^2-m^2))
// which is the textbook Legendre recurrence with K_l^m folded in.
#ifndef PELT_SH_H
#define PELT_SH_H

#include "polyglot.h"

PELT_CONST int SH_MAX_BANDS = 8;
PELT_CONST int SH_MAX_COEFFS = SH_MAX_BANDS * SH_MAX_BANDS;
PELT_CONST int SH_MAX_BAND_WIDTH = 2 * SH_MAX_BANDS - 1;

PELT_FN int sh_index(int l, int m) {
    return l * l + l + m;
}

PELT_FN float sh_a(int l, int m) {
    return sqrt(float(4 * l * l - 1) / float(l * l - m * m));
}

PELT_FN float sh_b(int l, int m) {
    return sqrt(float(2 * l + 1) / float(2 * l - 3) * float((l - 1) * (l - 1) - m * m) /
                float(l * l - m * m));
}

// All coefficients of bands 0 .. bands-1 at the unit direction d; y[i] for i >= bands*bands is untouched.
PELT_FN void sh_eval(vec3 d, int bands, PELT_INOUT_ARRAY(float, y, SH_MAX_COEFFS)) {
    const float sqrt2 = sqrt(2.0f);
    float c = 1.0f; // C_m
    float s = 0.0f; // S_m
    float qmm = 1.0f / sqrt(4.0f * PELT_PI);
    for (int m = 0; m < bands; ++m) {
        if (m > 0) {
            const float c_next = d.x * c - d.y * s;
            s = d.x * s + d.y * c;
            c = c_next;
            qmm *= -sqrt(float(2 * m + 1) / float(2 * m));
        }
        float q2 = 0.0f; // Q_{l-2}^m
        float q1 = qmm;  // Q_{l-1}^m, starting at l = m
        for (int l = m; l < bands; ++l) {
            float q = qmm;
            if (l > m) {
                q = sh_a(l, m) * d.z * q1 - (l > m + 1 ? sh_b(l, m) * q2 : 0.0f);
                q2 = q1;
                q1 = q;
            }
            if (m == 0) {
                y[sh_index(l, 0)] = q;
            } else {
                y[sh_index(l, m)] = sqrt2 * q * c;
                y[sh_index(l, -m)] = sqrt2 * q * s;
            }
        }
    }
}

// Band l alone at the unit direction d, together with the gradient of the extension
// Y(x, y, z) = Q(z) C_m(x, y) off the sphere (its tangential part is the gradient on the sphere):
// value[m + l] = Y_l,m(d), grad[m + l] = (dY/dx, dY/dy, dY/dz). Uses dC_m/dx = m C_{m-1},
// dC_m/dy = -m S_{m-1}, dS_m/dx = m S_{m-1}, dS_m/dy = m C_{m-1} and the derivative of the recurrence.
PELT_FN void sh_eval_band_grad(int l, vec3 d, PELT_OUT_ARRAY(float, value, SH_MAX_BAND_WIDTH),
                               PELT_OUT_ARRAY(vec3, grad, SH_MAX_BAND_WIDTH)) {
    const float sqrt2 = sqrt(2.0f);
    float c = 1.0f;
    float s = 0.0f;
    float c_prev = 0.0f; // C_{m-1}
    float s_prev = 0.0f; // S_{m-1}
    float qmm = 1.0f / sqrt(4.0f * PELT_PI);
    // Constant trip counts with guards (m <= l, m < k <= l), so the loops unroll.
    PELT_UNROLL for (int m = 0; m < SH_MAX_BANDS; ++m) {
        if (m <= l) {
            if (m > 0) {
                c_prev = c;
                s_prev = s;
                c = d.x * c_prev - d.y * s_prev;
                s = d.x * s_prev + d.y * c_prev;
                qmm *= -sqrt(float(2 * m + 1) / float(2 * m));
            }
            // Q_l^m(z) and dQ/dz by the recurrence from l' = m up to l.
            float q2 = 0.0f;
            float dq2 = 0.0f;
            float q1 = qmm;
            float dq1 = 0.0f;
            PELT_UNROLL for (int k = 1; k < SH_MAX_BANDS; ++k) {
                if (k > m && k <= l) {
                    const float a = sh_a(k, m);
                    const float b = k > m + 1 ? sh_b(k, m) : 0.0f;
                    const float q = a * d.z * q1 - b * q2;
                    const float dq = a * (q1 + d.z * dq1) - b * dq2;
                    q2 = q1;
                    dq2 = dq1;
                    q1 = q;
                    dq1 = dq;
                }
            }
            const float fm = float(m);
            if (m == 0) {
                value[l] = q1;
                grad[l] = vec3(0.0f, 0.0f, dq1);
            } else {
                value[l + m] = sqrt2 * q1 * c;
                grad[l + m] = sqrt2 * vec3(q1 * fm * c_prev, -q1 * fm * s_prev, dq1 * c);
                value[l - m] = sqrt2 * q1 * s;
                grad[l - m] = sqrt2 * vec3(q1 * fm * s_prev, q1 * fm * c_prev, dq1 * s);
            }
        }
    }
}

#endif
