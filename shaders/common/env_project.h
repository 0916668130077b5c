// Environment-map SH projection (docs/lighting.md "Projection"): the partial sum of one segment of one row
// of an equirectangular map, c_i += L(w_p) Y_i(w_p) dOmega_p over the segment's pixels. The per-row and
// per-column trigonometry comes in as tables computed once on the host (in double), so the GPU shader
// and the CPU twin run only this arithmetic, in the same order.
#ifndef PELT_ENV_PROJECT_H
#define PELT_ENV_PROJECT_H

#include "sh.h"

// Pixels per invocation: with sh_eval's loops (at most 44 iterations per pixel at 8 bands) an invocation
// runs at most 128 * 45 = 5760 loop iterations, far below lavapipe's silent cut-off at 65535.
PELT_CONST uint ENV_SEGMENT = 128u;
PELT_CONST uint ENV_GROUP_SIZE = 64u;
PELT_CONST int ENV_SPEC_BANDS = 0; // specialization constant id: the bands L projected

struct EnvProjectParams {
    uint width;    // pixels per row
    uint height;   // rows
    uint segments; // segments per row: ceil(width / ENV_SEGMENT)
    uint pad;
};

// Buffers (std430, all of vec4 or vec2 so nothing hits the vec3 padding trap):
//   radiance[y * width + x]       = (r, g, b, 0), row 0 = top (+z);
//   env_rows[y]                   = (sin theta_y, cos theta_y, dOmega_y, 0) at the row centre;
//   env_columns[x]                = (cos phi_x, sin phi_x) at the column centre;
//   partial[item * SH_MAX_COEFFS + i], item = y * segments + s: the segment's rgb sum of coefficient i.
// Sums segment `s` of row `y` into c[0 .. bands*bands-1]; c[i] for larger i is left zero.
PELT_FN void env_project_segment(PELT_BUFFER_ARG(vec4, radiance) PELT_BUFFER_ARG(vec4, env_rows)
                                     PELT_BUFFER_ARG(vec2, env_columns) EnvProjectParams p,
                                 uint y, uint s, int bands, PELT_OUT_ARRAY(vec3, c, SH_MAX_COEFFS)) {
    PELT_UNROLL for (int i = 0; i < SH_MAX_COEFFS; ++i) {
        c[i] = vec3(0.0f);
    }
    const vec4 row = env_rows[y];
    const uint begin = s * ENV_SEGMENT;
    const uint end = min(begin + ENV_SEGMENT, p.width);
    float basis[SH_MAX_COEFFS];
    for (uint x = begin; x < end; ++x) {
        const vec2 column = env_columns[x];
        // The pixel centre's direction, (sin theta cos phi, sin theta sin phi, cos theta).
        const vec3 d = vec3(row.x * column.x, row.x * column.y, row.y);
        sh_eval(d, bands, basis);
        const vec3 l = vec3(radiance[y * p.width + x]);
        PELT_UNROLL for (int i = 0; i < SH_MAX_COEFFS; ++i) {
            if (i < bands * bands) {
                c[i] += l * basis[i];
            }
        }
    }
    // Every pixel of a row has the same solid angle: one multiply per coefficient, after the sum.
    PELT_UNROLL for (int i = 0; i < SH_MAX_COEFFS; ++i) {
        c[i] *= row.z;
    }
}

#endif
