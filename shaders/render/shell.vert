#version 460
// The shell renderer's vertex shader (docs/rendering.md "Shell renderer"), one pipeline per pass
// (constant_id 0): the skin draws the mesh itself; the shells are one instanced draw, instance i offset
// along the normal by (i + 1) / n * fur_length and sampling fur level shell_level(i, n, Z).
// Layout: shaders/common/shell_interface.h (two vertex streams: the geometry, which the skinning pass
// writes for a skinned mesh, and the surface).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/shell_interface.h"

layout(constant_id = SHELL_SPEC_PASS) const int PASS = SHELL_PASS_SKIN;
// The direct lights enter the fur through the mesh's open edges (shell.frag): the walls are read here.
layout(constant_id = SHELL_SPEC_OPEN_EDGES) const int OPEN_EDGES = 0;
// The shells' far side (shell.frag): instance j draws shell n - 1 - j, outer to inner.
layout(constant_id = SHELL_SPEC_FAR_SIDE) const int FAR_SIDE = 0;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_tangent;
layout(location = 3) in vec2 in_uv;
layout(location = 4) in vec2 in_color_uv;
layout(location = 5) in vec4 in_color;
layout(location = 6) in vec2 in_groom;
layout(location = 7) in float in_curvature;
layout(location = 8) in uvec2 in_walls; // the vertex's nearest two walls of the open boundary
layout(location = 9) in float in_wall_distance; // and its distance to the nearest

layout(location = 0) out vec3 out_normal;
layout(location = 1) out vec4 out_tangent;
layout(location = 2) out vec2 out_uv;
layout(location = 3) flat out uint out_level;
layout(location = 4) out vec3 out_world;
layout(location = 5) flat out uint out_shell;
layout(location = 6) out vec2 out_color_uv;
layout(location = 7) out vec4 out_color;
layout(location = 8) out vec2 out_groom; // the grooming scales (length, density), 0 .. 1
layout(location = 9) out vec2 out_fin;         // the fins' (fin.vert); unused here
layout(location = 10) flat out vec4 out_strip; // the fins' (fin.vert); unused here
layout(location = 11) out float out_curvature;  // the mesh's mean curvature (ShellSurface::curvature)
layout(location = 12) out vec3 out_object;         // the base point on the skin, object space
layout(location = 13) out float out_wall_distance; // the distance to the nearest wall (ShellSurface)
// The vertex's two walls of the open boundary (ShellSurface::walls, shell_wall_outward), object space, in
// the drawn pose: their start, side and outward normal (w = 0: none).
layout(location = 14) flat out vec3 out_wall_start[2];
layout(location = 16) flat out vec3 out_wall_side[2];
layout(location = 18) flat out vec4 out_wall_outward[2];

layout(std140, binding = 0) uniform FrameBlock { ShellFrame frame; };
layout(push_constant) uniform Push { ShellPush push; };
// The open boundary's walls' ends (MeshGpu::open_walls) in the drawn pose's geometry stream.
layout(std430, binding = 8) readonly buffer Geometry { SkinVertex geometry[]; };
layout(std430, binding = 18) readonly buffer Walls { uvec2 walls[]; };

void main() {
    float offset = 0.0;
    uint level = 0u;
    uint i = 0u;
    if (PASS != SHELL_PASS_SKIN) {
        // The back faces of the outer shells lie farther along the rays that cross them: drawn first.
        i = FAR_SIDE != 0 ? push.shells - 1u - uint(gl_InstanceIndex) : uint(gl_InstanceIndex);
        // A groomed length squashes the fur volume over the vertex (the same coat, shorter).
        offset = shell_offset(i, push.shells, push.fur_length, in_groom.x);
        level = shell_level(i, push.shells, push.levels);
    }
    const vec4 world = frame.model * vec4(in_position + offset * in_normal, 1.0);
    gl_Position = frame.view_projection * world;
    out_world = world.xyz;
    out_normal = mat3(frame.normal_matrix) * in_normal;
    out_tangent = vec4(mat3(frame.model) * in_tangent.xyz, in_tangent.w);
    out_uv = in_uv * push.tiling;
    out_level = level;
    out_shell = i;
    out_color_uv = in_color_uv;
    out_color = in_color;
    out_groom = in_groom;
    out_curvature = in_curvature;
    out_wall_distance = in_wall_distance;
    [[unroll]] for (int w = 0; w < 2; ++w) {
        out_wall_start[w] = vec3(0.0);
        out_wall_side[w] = vec3(0.0);
        out_wall_outward[w] = vec4(0.0);
        if (OPEN_EDGES != 0 && in_walls[w] != SHELL_NO_WALL) {
            const uvec2 ends = walls[in_walls[w]];
            const SkinVertex a = geometry[ends.x];
            const SkinVertex b = geometry[ends.y];
            out_wall_start[w] = a.position.xyz;
            out_wall_side[w] = b.position.xyz - a.position.xyz;
            out_wall_outward[w] =
                shell_wall_outward(a.position.xyz, a.normal.xyz, b.position.xyz, b.normal.xyz);
        }
    }
    out_object = in_position;
    out_fin = vec2(0.0);
    out_strip = vec4(0.0);
}
