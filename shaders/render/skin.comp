#version 460
// The skinning pass (docs/characters.md "Skinning"): one invocation per vertex blends its joints' palette
// matrices and moves the bind-space vertex with skin_vertex (shaders/common/skinning.h), writing the
// geometry stream the skin and every shell draw. CPU twin: engine::skin_cpu.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/skinning.h"

layout(local_size_x = SKIN_GROUP) in;

layout(std430, binding = 0) readonly buffer BindVertices { SkinVertex bind_vertices[]; };
layout(std430, binding = 1) readonly buffer Influences { SkinInfluence influences[]; };
layout(std430, binding = 2) readonly buffer Palette { mat4 palette[]; };
layout(std430, binding = 3) writeonly buffer Posed { SkinVertex posed[]; };
layout(push_constant) uniform Push { SkinParams params; };

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= params.vertex_count) {
        return;
    }
    const SkinInfluence influence = influences[i];
    // The same sum, in the same order, as skin_cpu.
    mat4 m = mat4(0.0);
    [[unroll]] for (int k = 0; k < SKIN_MAX_INFLUENCES; ++k) {
        const float w = k < 4 ? influence.weights0[k] : influence.weights1[k - 4];
        m += w * palette[skin_joint(influence.joints, k)];
    }
    posed[i] = skin_vertex(bind_vertices[i], m);
}
