#version 460
// The shading probe: shade_prt (shaders/common/shading.h, the shell fragment shader's function) over a
// buffer of cases, one invocation per case, so the GPU's result can be held to the CPU twin
// (engine/src/shading.cpp). Layout: shaders/common/shading_interface.h.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/shading_interface.h"

layout(std430, binding = 0) readonly buffer CaseBuffer { ShadingProbeCase cases[]; };
layout(std430, binding = 1) readonly buffer LightingBuffer { vec4 lighting_rgb[]; };
layout(std430, binding = 2) writeonly buffer RadianceBuffer { vec4 radiance[]; };

layout(local_size_x = SHADING_GROUP_SIZE) in;

layout(push_constant) uniform Push { ShadingProbeParams params; };

void main() {
    const uint i = gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    vec3 lighting[SH_MAX_COEFFS];
    [[unroll]] for (int j = 0; j < SH_MAX_COEFFS; ++j) {
        lighting[j] = lighting_rgb[j].rgb;
    }
    radiance[i] = vec4(shade_probe_case(cases[i], lighting), 0.0);
}
