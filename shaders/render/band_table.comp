#version 460
// The band table of the shell renderer (shaders/common/shell_interface.h, docs/rendering.md "Per-fragment
// cost"): band l of the lighting, sum_m Y_lm(d) L_lm, tabulated over the sphere in an octahedral map,
// one layer per band l = 1 .. BANDS-1. Rebuilt by ShellRenderer::record only when the lighting changes.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/octahedral.h"
#include "common/shading.h"
#include "common/shell_interface.h"

layout(local_size_x = SHELL_TABLE_GROUP, local_size_y = SHELL_TABLE_GROUP) in;
layout(constant_id = SHELL_SPEC_BANDS) const int BANDS = 5;

layout(std140, binding = 0) uniform FrameBlock { ShellFrame frame; };
layout(binding = 1, rgba32f) uniform writeonly image2DArray table;

void main() {
    const ivec3 texel = ivec3(gl_GlobalInvocationID);
    if (texel.x >= SHELL_TABLE_SIZE || texel.y >= SHELL_TABLE_SIZE || texel.z >= BANDS - 1) {
        return;
    }
    vec3 lighting[SH_MAX_COEFFS];
    [[unroll]] for (int j = 0; j < SH_MAX_COEFFS; ++j) {
        lighting[j] = frame.lighting[j].rgb;
    }
    const vec3 d = oct_decode(band_table_oct(vec2(texel.xy), float(SHELL_TABLE_SIZE)));
    vec3 value = vec3(0.0);
    // One unrolled copy per band, so sh_band_dot folds to that band's polynomials.
    [[unroll]] for (int l = 1; l < SH_MAX_BANDS; ++l) {
        if (l == texel.z + 1) {
            value = sh_band_dot(l, d, lighting);
        }
    }
    imageStore(table, texel, vec4(value, 0.0));
}
