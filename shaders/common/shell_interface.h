// The GPU interface of the shell renderer (shaders/render/shell.vert, shell.frag,
// engine/render/src/shell_renderer.cpp): the vertex layout, the per-frame uniform block and the push
// constants. The uniform block is all mat4/vec4, so std140 and C++ agree without padding traps (the C++
// side static_asserts the layout in shaders/common/cxx.h).
#ifndef PELT_SHELL_INTERFACE_H
#define PELT_SHELL_INTERFACE_H

#include "sh.h"

// Specialization constants of both shell shaders (and BANDS of band_table.comp).
PELT_CONST int SHELL_SPEC_PASS = 0;       // constant_id 0: SHELL_PASS_*
PELT_CONST int SHELL_SPEC_AXES = 1;       // constant_id 1: SHELL_AXES_*
PELT_CONST int SHELL_SPEC_BANDS = 2;      // constant_id 2: the fur's bands, 1 .. SH_MAX_BANDS
PELT_CONST int SHELL_SPEC_EVAL = 3;       // constant_id 3: SHELL_EVAL_*
PELT_CONST int SHELL_SPEC_TABLE_FROM = 4; // constant_id 4: under SHELL_EVAL_TABLE, the first band fetched
PELT_CONST int SHELL_PASS_SKIN = 0;       // the opaque mesh, PRT-shaded with level 0
PELT_CONST int SHELL_PASS_PRT = 1;        // blended shells, PRT-shaded
PELT_CONST int SHELL_PASS_FILL = 2;       // blended shells, density only (the fill-rate floor)
PELT_CONST int SHELL_AXES_UNIT = 0;       // axes texture holds xyz unit vectors
PELT_CONST int SHELL_AXES_OCT = 1;        // axes texture holds two octahedral axes per texel (oct_decode)
// How a fragment evaluates band l of the lighting along its lobe's axis (docs/rendering.md "Per-fragment
// cost"): all bands' basis functions and keep band l's; band l's 2l + 1 functions only (shade_prt); or a
// bilinear fetch from the band table, band l of the lighting tabulated over the sphere in an octahedral
// map rebuilt when the lighting changes.
PELT_CONST int SHELL_EVAL_FULL = 0;
PELT_CONST int SHELL_EVAL_BAND = 1;
PELT_CONST int SHELL_EVAL_TABLE = 2;

// The band table: SHELL_TABLE_SIZE^2 texels per band l = 1 .. bands-1 (layer l - 1), RGBA32F, texel (i, j)
// holding sum_m Y_lm(d) L_lm at d = oct_decode(band_table_oct(i, j)). Texel centres sit on the square's
// edges (e = -1 and +1 are texel centres), so bilinear lookups never need the octahedral border wrap.
PELT_CONST int SHELL_TABLE_SIZE = 64;
PELT_CONST int SHELL_TABLE_GROUP = 8; // band_table.comp's workgroup: 8 x 8 texels of one layer

// Texel index (i, j) of the band table -> its octahedral coordinate in [-1, 1]^2.
PELT_FN vec2 band_table_oct(vec2 texel, float size) {
    return texel * (2.0f / (size - 1.0f)) - vec2(1.0f);
}

// An octahedral coordinate -> the normalised texture coordinate whose bilinear sample interpolates the
// texels around it: texel centre i sits at (i + 0.5) / size.
PELT_FN vec2 band_table_uv(vec2 e, float size) {
    return (e * 0.5f + vec2(0.5f)) * ((size - 1.0f) / size) + vec2(0.5f / size);
}

// Interleaved vertex (binding 0, 48 bytes, per vertex): location 0 position (xyz), 1 normal (xyz),
// 2 tangent (xyz, w = handedness), 3 uv. Vertex input is not std430, so the vec3s pack tightly.
struct ShellVertex {
    vec3 position;
    vec3 normal;
    vec4 tangent;
    vec2 uv;
};

// Uniform block (binding 0), written by vkCmdUpdateBuffer in the command buffer before each draw.
struct ShellFrame {
    mat4 view_projection;         // world -> Vulkan clip space (y down, depth 0..1)
    mat4 model;                   // object -> world
    mat4 normal_matrix;           // inverse transpose of model's upper 3x3 (in a mat4)
    vec4 albedo;                  // rgb, w unused
    vec4 lighting[SH_MAX_COEFFS]; // RGB SH of the incident radiance, zero past its bands
};

// Push constants (both stages).
struct ShellPush {
    uint shells;      // n (the instance count of the shell draw)
    uint levels;      // Z, the fur's level count
    uint bands;       // L, the fur's bands
    float fur_length; // object-space length of the outermost shell's offset
    vec2 tiling;      // fur tiles per unit of uv
    uint pad0;
    uint pad1;
};

// The fur level shell i of n samples: k = min(Z - 1, floor((i + 0.5) / n * Z)), the level whose slab
// holds the shell's centre height (docs/rendering.md "Shell renderer").
PELT_FN uint shell_level(uint i, uint n, uint levels) {
    return min(levels - 1u, uint(floor((float(i) + 0.5f) / float(n) * float(levels))));
}

#ifdef __cplusplus
// The layouts as the shaders see them (this header is included by shaders/common/cxx.h).
static_assert(sizeof(ShellVertex) == 48 && offsetof(ShellVertex, tangent) == 24 &&
              offsetof(ShellVertex, uv) == 40);
static_assert(sizeof(ShellFrame) == 1232 && offsetof(ShellFrame, lighting) == 208);
static_assert(sizeof(ShellPush) == 32 && offsetof(ShellPush, tiling) == 16);
#endif

#endif
