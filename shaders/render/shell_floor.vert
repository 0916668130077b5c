#version 460
// The floor's vertex shader (docs/rendering.md "Floor"): the shells' geometry exactly as shell.vert places it
// (instance i offset along the normal by (i + 1) / n of the fur length, times the groomed length), and
// nothing else: no varyings for the constant-colour fragment shader.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/shell_interface.h"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 6) in vec2 in_groom;

layout(std140, binding = 0) uniform FrameBlock { ShellFrame frame; };
layout(push_constant) uniform Push { ShellPush push; };

void main() {
    const float offset = shell_offset(uint(gl_InstanceIndex), push.shells, push.fur_length, in_groom.x);
    gl_Position = frame.view_projection * (frame.model * vec4(in_position + offset * in_normal, 1.0));
}
