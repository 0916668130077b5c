#version 460
// The floor of the shell pass (docs/rendering.md "Floor"): the shells' geometry (shell_floor.vert), depth
// test and blending with a constant premultiplied colour, no input, no texture and no arithmetic; every
// other shading variant's cost is stated as a ratio to it.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/shell_interface.h"

layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(vec3(0.5 * SHELL_FLOOR_ALPHA), SHELL_FLOOR_ALPHA);
}
