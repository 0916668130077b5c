#version 460
// Environment-map SH projection, one invocation per (row, segment of ENV_SEGMENT pixels): writes the
// segment's partial sums; the host adds them up (engine/src/lighting.cpp). The math is
// shaders/common/env_project.h, which the CPU twin runs too.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

// The buffers come before the header: its functions reach them as globals (shaders/common/polyglot.h).
layout(std430, binding = 0) readonly buffer RadianceBuffer { vec4 radiance[]; };
layout(std430, binding = 1) readonly buffer RowBuffer { vec4 env_rows[]; };
layout(std430, binding = 2) readonly buffer ColumnBuffer { vec2 env_columns[]; };
layout(std430, binding = 3) writeonly buffer PartialBuffer { vec4 partial[]; };

#include "common/env_project.h"

layout(local_size_x = ENV_GROUP_SIZE) in;
layout(constant_id = ENV_SPEC_BANDS) const int BANDS = 5;
const int COEFFS = BANDS * BANDS;

layout(push_constant) uniform Push { EnvProjectParams params; };

void main() {
    const uint item = gl_GlobalInvocationID.x;
    if (item >= params.height * params.segments) {
        return;
    }
    vec3 c[SH_MAX_COEFFS];
    env_project_segment(params, item / params.segments, item % params.segments, BANDS, c);
    [[unroll]] for (int i = 0; i < COEFFS; ++i) {
        partial[item * SH_MAX_COEFFS + i] = vec4(c[i], 0.0);
    }
}
