#version 460
// The fins' vertex shader (docs/rendering.md "Fins"): instance i is the i-th edge the selection pass
// (fin_select.comp) put in the draw's range of the list; its six vertices are the quad standing on the
// edge, from the skin (height 0) to the groomed fur length along each end's normal (height 1). The outputs
// are shell.vert's, so that shell.frag shades the fin as one more slice of the fur, plus the fin's height
// and fade and, per fin, the plane's normal and the strip's width (shaders/common/fin_interface.h).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/fin_interface.h"
#include "common/shell_interface.h"

// The direct lights enter the fur through the mesh's open edges (shell.frag): the walls are read here.
layout(constant_id = SHELL_SPEC_OPEN_EDGES) const int OPEN_EDGES = 0;

layout(location = 0) out vec3 out_normal;
layout(location = 1) out vec4 out_tangent;
layout(location = 2) out vec2 out_uv;
layout(location = 3) flat out uint out_level;
layout(location = 4) out vec3 out_world;
layout(location = 5) flat out uint out_shell;
layout(location = 6) out vec2 out_color_uv;
layout(location = 7) out vec4 out_color;
layout(location = 8) out vec2 out_groom;       // the grooming scales (length, density), 0 .. 1
layout(location = 9) out vec2 out_fin;         // (height as a fraction of the fur's, fade)
layout(location = 10) flat out vec4 out_strip; // (the fin plane's normal in world space, width / height)
layout(location = 11) out float out_curvature;  // the mesh's mean curvature (ShellSurface::curvature)
layout(location = 12) out vec3 out_object;         // the base point on the skin, object space
layout(location = 13) out float out_wall_distance; // the distance to the nearest wall (ShellSurface)
// The walls of end 0's vertex (shell.vert's).
layout(location = 14) flat out vec3 out_wall_start[2];
layout(location = 16) flat out vec3 out_wall_side[2];
layout(location = 18) flat out vec4 out_wall_outward[2];

layout(std140, binding = 0) uniform FrameBlock { ShellFrame frame; };
layout(std430, binding = 7) readonly buffer Edges { FinEdge edges[]; };
layout(std430, binding = 8) readonly buffer Geometry { SkinVertex geometry[]; };
layout(std430, binding = 9) readonly buffer Surfaces { ShellSurface surfaces[]; };
layout(std430, binding = 10) readonly buffer Selected { uint selected[]; };
layout(std430, binding = 18) readonly buffer Walls { uvec2 walls[]; };
layout(push_constant) uniform Push { ShellPush push; };

void main() {
    const FinEdge edge = edges[selected[push.fin_first_edge + uint(gl_InstanceIndex)]];
    const uvec4 v = edge.vertices;
    // The quad's corners (end, height): (0, 0) (1, 0) (1, 1), (0, 0) (1, 1) (0, 1).
    const uint corner = uint(gl_VertexIndex);
    const uint end = (corner == 1u || corner == 2u || corner == 4u) ? 1u : 0u;
    const float height = (corner == 2u || corner == 4u || corner == 5u) ? 1.0 : 0.0;
    const uint index = end == 0u ? v.x : v.y;
    const SkinVertex vertex = geometry[index];
    const ShellSurface surface = surfaces[index];
    const vec3 normal = vertex.normal.xyz;
    const vec4 world =
        frame.model * vec4(vertex.position.xyz + height * push.fur_length * surface.groom.x * normal, 1.0);
    gl_Position = frame.view_projection * world;
    out_world = world.xyz;
    out_normal = mat3(frame.normal_matrix) * normal;
    out_tangent = vec4(mat3(frame.model) * vertex.tangent.xyz, vertex.tangent.w);
    out_uv = surface.uv * push.tiling;
    out_level = 0u;
    out_shell = 0u;
    out_color_uv = surface.color_uv;
    out_color = surface.color;
    out_groom = surface.groom;
    out_curvature = surface.curvature;
    out_wall_distance = surface.wall_distance;
    const uvec2 own = surfaces[v.x].walls;
    [[unroll]] for (int w = 0; w < 2; ++w) {
        out_wall_start[w] = vec3(0.0);
        out_wall_side[w] = vec3(0.0);
        out_wall_outward[w] = vec4(0.0);
        if (OPEN_EDGES != 0 && own[w] != SHELL_NO_WALL) {
            const uvec2 ends = walls[own[w]];
            const SkinVertex wa = geometry[ends.x];
            const SkinVertex wb = geometry[ends.y];
            out_wall_start[w] = wa.position.xyz;
            out_wall_side[w] = wb.position.xyz - wa.position.xyz;
            out_wall_outward[w] =
                shell_wall_outward(wa.position.xyz, wa.normal.xyz, wb.position.xyz, wb.normal.xyz);
        }
    }
    out_object = vertex.position.xyz;

    // Per fin (the same in all six invocations): the two faces' normals, the fade seen from the edge's
    // midpoint, the fin plane's normal (across the edge, in the bisector's tangent plane) and the strip's
    // width over the fin's mean height.
    const vec3 a = geometry[v.x].position.xyz;
    const vec3 b = geometry[v.y].position.xyz;
    const vec3 c = geometry[v.z].position.xyz;
    const vec3 n1 = fin_unit(cross(b - a, c - a));
    const vec3 n2 = fin_unit(cross(a - b, geometry[v.w].position.xyz - b));
    const vec3 along = fin_unit(b - a);
    const vec4 eye = frame.eye_object;
    const float fade = fin_fade(n1, n2, along, vec3(eye) - eye.w * 0.5 * (a + b));
    const vec3 across = mat3(frame.model) * cross(along, n1 + n2);
    const float mean_height = 0.5 * push.fur_length * (surfaces[v.x].groom.x + surfaces[v.y].groom.x);
    out_fin = vec2(height, fade);
    out_strip = vec4(across, edge.strip.x / mean_height);
}
