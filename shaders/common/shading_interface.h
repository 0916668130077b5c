// The GPU interface of the shading probe (shaders/render/shading_probe.comp, engine/src/shading.cpp):
// the buffer element layout, push constants and workgroup size. Everything is vec4 or 4-byte scalars, so
// std430 and C++ agree without the vec3/mat3 padding traps (the C++ side static_asserts the layout in
// shaders/common/cxx.h). tbn is three vec4 columns for the same reason (std430 pads a mat3's columns).
#ifndef PELT_SHADING_INTERFACE_H
#define PELT_SHADING_INTERFACE_H

#include "shading.h"

PELT_CONST uint SHADING_GROUP_SIZE = 64u;

// One case of shade_prt. Buffers:
//   cases[i]    = ShadingProbeCase, i = 0 .. count-1;
//   lighting[i] = (r, g, b, 0) of coefficient i, all SH_MAX_COEFFS of them (zero past the lighting's bands),
//                 shared by every case;
//   radiance[i] = (r, g, b, 0), the result of case i.
struct ShadingProbeCase {
    vec4 lobes[SHADING_MAX_LOBES]; // (g*_l, axis xyz) for l = 1 .. 7, tangent frame
    vec4 tangent;                  // xyz: T (world), w unused
    vec4 bitangent;                // xyz: B
    vec4 normal;                   // xyz: N
    vec4 albedo;                   // rgb, w unused
    float g0;
    uint bands;
    uint pad0;
    uint pad1;
};

struct ShadingProbeParams {
    uint count;
    uint pad0;
    uint pad1;
    uint pad2;
};

// The probe's per-case work, shared by the shader and the CPU twin so both unpack identically.
PELT_FN vec3 shade_probe_case(ShadingProbeCase c, PELT_IN_ARRAY(vec3, lighting, SH_MAX_COEFFS)) {
    const mat3 tbn = mat3(vec3(c.tangent), vec3(c.bitangent), vec3(c.normal));
    return shade_prt(c.lobes, c.g0, tbn, lighting, int(c.bands), vec3(c.albedo));
}

#endif
