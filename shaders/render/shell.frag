#version 460
// The shell renderer's fragment shader (docs/rendering.md "Shell renderer"). Skin: opaque, shade_prt
// with fur level 0's lobes (the light that reaches the skin through the fur above it). Shells: the
// density of the shell's level, discarded at 0 before any PRT math, then shade_prt with that level's
// lobes; premultiplied output with alpha = density. Fill: density only, the fill-rate floor.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/octahedral.h"
#include "common/shading.h"
#include "common/shell_interface.h"

layout(constant_id = 0) const int PASS = SHELL_PASS_SKIN;
layout(constant_id = 1) const int AXES = SHELL_AXES_OCT;

layout(location = 0) in vec3 in_normal;
layout(location = 1) in vec4 in_tangent;
layout(location = 2) in vec2 in_uv;
layout(location = 3) flat in uint in_level;

layout(location = 0) out vec4 out_color;

layout(std140, binding = 0) uniform FrameBlock { ShellFrame frame; };
layout(binding = 1) uniform sampler2DArray density_texture;
layout(binding = 2) uniform sampler2DArray coefficient_texture;
layout(binding = 3) uniform sampler2DArray axis_texture;
layout(push_constant) uniform Push { ShellPush push; };

void main() {
    const float level = float(in_level);
    float alpha = 1.0;
    if (PASS != SHELL_PASS_SKIN) {
        alpha = clamp(texture(density_texture, vec3(in_uv, level)).r, 0.0, 1.0);
        if (alpha <= 0.0) {
            discard;
        }
    }
    if (PASS == SHELL_PASS_FILL) {
        out_color = vec4(alpha);
        return;
    }
    const float z = float(push.levels);
    const int bands = int(push.bands);
    vec4 lobes[SHADING_MAX_LOBES];
    [[unroll]] for (int k = 0; k < SHADING_MAX_LOBES; ++k) {
        const int l = k + 1;
        lobes[k] = vec4(0.0);
        if (l < bands) {
            const float g = texture(coefficient_texture, vec3(in_uv, float(l) * z + level)).r;
            const vec3 at = vec3(in_uv, float(l - 1) * z + level);
            const vec3 axis =
                AXES == SHELL_AXES_OCT ? oct_decode(texture(axis_texture, at).rg) : texture(axis_texture, at).xyz;
            lobes[k] = vec4(g, axis);
        }
    }
    const float g0 = texture(coefficient_texture, vec3(in_uv, level)).r;
    vec3 lighting[SH_MAX_COEFFS];
    [[unroll]] for (int j = 0; j < SH_MAX_COEFFS; ++j) {
        lighting[j] = frame.lighting[j].rgb;
    }
    const vec3 n = normalize(in_normal);
    const vec3 t = normalize(in_tangent.xyz - dot(in_tangent.xyz, n) * n);
    const vec3 b = in_tangent.w * cross(n, t);
    const vec3 radiance = shade_prt(lobes, g0, mat3(t, b, n), lighting, bands, frame.albedo.rgb);
    out_color = vec4(radiance * alpha, alpha);
}
