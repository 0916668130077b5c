// The GPU interface of the shell renderer (shaders/render/shell.vert, shell.frag,
// engine/render/src/shell_renderer.cpp): the vertex layout, the per-frame uniform block and the push
// constants. The uniform block is all mat4/vec4, so std140 and C++ agree without padding traps (the C++
// side static_asserts the layout in shaders/common/cxx.h).
#ifndef PELT_SHELL_INTERFACE_H
#define PELT_SHELL_INTERFACE_H

#include "sh.h"

// Specialization constants of both shell shaders.
PELT_CONST int SHELL_SPEC_PASS = 0; // constant_id 0: SHELL_PASS_*
PELT_CONST int SHELL_SPEC_AXES = 1; // constant_id 1: SHELL_AXES_*
PELT_CONST int SHELL_PASS_SKIN = 0; // the opaque mesh, PRT-shaded with level 0
PELT_CONST int SHELL_PASS_PRT = 1;  // blended shells, PRT-shaded
PELT_CONST int SHELL_PASS_FILL = 2; // blended shells, density only (the fill-rate floor)
PELT_CONST int SHELL_AXES_UNIT = 0; // axes texture holds xyz unit vectors
PELT_CONST int SHELL_AXES_OCT = 1;  // axes texture holds octahedral RG (oct_decode)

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
