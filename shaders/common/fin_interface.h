// Fins (docs/rendering.md "Fins"): at the mesh's silhouette edges, a quad standing on the edge from the
// skin to the fur's top, showing the slice of the fur volume under the edge. The layouts and the math of
// the selection pass (shaders/render/fin_select.comp, CPU twin engine::silhouette_edges_cpu), the fin
// vertex shader (shaders/render/fin.vert) and the fin fragments in shaders/render/shell.frag, written once
// for the shaders and their CPU twins.
#ifndef PELT_FIN_INTERFACE_H
#define PELT_FIN_INTERFACE_H

#include "polyglot.h"
#include "shell_interface.h"

PELT_CONST int FIN_GROUP = 64;   // fin_select.comp's workgroup: edges per group
PELT_CONST int FIN_VERTICES = 6; // a fin's two triangles, drawn without an index buffer

// One edge of a furry draw's triangles, welded by position (engine::fin_edges), std430, 32 bytes.
// vertices: x, y the edge's vertices in the winding of the triangle that owns it (x -> y), z that
// triangle's third vertex, w the third vertex of the triangle across the edge.
// strip: x the object-space width of the strip of surface the fin stands for, (A_own + A_across) /
// (3 |xy|): each triangle's area shared by its three edges, so the strips of all edges tile the surface
// once; yzw unused.
struct FinEdge {
    uvec4 vertices;
    vec4 strip;
};

// The selection pass's two stages (fin_select.comp): count each workgroup's silhouette edges, then write
// them in edge order.
PELT_CONST uint FIN_SELECT_COUNT = 0u;
PELT_CONST uint FIN_SELECT_WRITE = 1u;

// The selection pass's push constants: the camera in object space (ShellFrame::eye's convention taken
// through the model's inverse); one draw's edges [first_edge, first_edge + edge_count) of the edge
// buffer, whose selected edges go to the same range of the selection list and are counted in the draw's
// indirect command `draw`; the stage; the draw's first workgroup count (one per FIN_GROUP edges).
struct FinSelectPush {
    vec4 eye;
    uint first_edge;
    uint edge_count;
    uint draw;
    uint stage;
    uint first_group;
    uint pad0;
    uint pad1;
    uint pad2;
};

// Whether the triangle (a, b, c), counter-clockwise seen from its front, faces the camera `eye`
// (homogeneous, ShellFrame::eye): the eye strictly on the side its normal points to. The plane's signed
// distance is the same from any point of it, so any vertex would do.
PELT_FN bool fin_front_facing(vec3 a, vec3 b, vec3 c, vec4 eye) {
    return dot(cross(b - a, c - a), vec3(eye) - eye.w * a) > 0.0f;
}

// Whether the edge (a, b) of the triangle (a, b, c) is on the silhouette: the triangle across it, (b, a,
// d) in the same winding, faces the other way.
PELT_FN bool fin_silhouette(vec3 a, vec3 b, vec3 c, vec3 d, vec4 eye) {
    return fin_front_facing(a, b, c, eye) != fin_front_facing(b, a, d, eye);
}

// v / |v|, or 0 for a zero (or non-finite) length: a degenerate triangle or edge of a pose gives 0, not NaN.
PELT_FN vec3 fin_unit(vec3 v) {
    const float l = length(v);
    return l > 0.0f && l < SHELL_MAX_STRETCH ? v / l : vec3(0.0f);
}

// A silhouette fin's weight (docs/rendering.md "Fins"), from the unit normals n1, n2 of the two triangles,
// the unit edge direction and `view` (from a point of the edge towards the camera, any length > 0): in the
// plane across the edge, with theta the angle between n1 and n2 and phi the view's angle from their
// bisector, the edge is on the silhouette exactly while |cos phi| <= sin(theta / 2), so the weight
// 1 - |cos phi| / sin(theta / 2) runs from 0 where the edge enters or leaves the silhouette (no fin pops
// in or out) to 1 where the view bisects the two faces. max(0, ..) only absorbs rounding there; a flat
// edge (theta = 0, on the silhouette only when seen exactly edge-on), a folded one (n1 = -n2), a view
// along the edge and zero normals (fin_unit of a degenerate triangle) weigh 0.
PELT_FN float fin_fade(vec3 n1, vec3 n2, vec3 edge, vec3 view) {
    const vec3 bisector = n1 + n2;
    const vec3 across = view - dot(view, edge) * edge;
    const float half_sine = 0.5f * length(n1 - n2); // sin(theta / 2)
    const float scale = length(bisector) * length(across) * half_sine;
    return scale > 0.0f ? max(0.0f, 1.0f - abs(dot(bisector, across)) / scale) : 0.0f;
}

// A fin fragment's view path through the strip it stands for, in units of the fur's local height (the
// fur length times the groomed length, the height along which optical_height is the fur's optical depth
// at density 1): the view ray (towards the camera, any length, in the tangent frame t, b, n) crosses the
// strip of width `width_over_height` fur heights across the unit vector `across` (the fin plane's normal,
// same frame) over width / |view . across| of its length, measured in the volume's metric as
// shell_path_ratio does (A = diag(anisotropy, 1)). Capped like the shells' path: a fin seen within
// asin(1 / SHELL_MAX_PATH_RATIO) of edge-on counts SHELL_MAX_PATH_RATIO strip widths.
PELT_FN float fin_path_ratio(vec3 view, vec3 across, vec2 anisotropy, float width_over_height) {
    const float through = abs(dot(view, across));
    const float path = length(vec3(anisotropy.x * view.x, anisotropy.y * view.y, view.z));
    return width_over_height *
           (through * SHELL_MAX_PATH_RATIO > path ? path / through : SHELL_MAX_PATH_RATIO);
}

// A fin fragment's opacity: the medium's along the view through the strip, weighted by the fade.
PELT_FN float fin_medium_opacity(float density, float optical_height, float path_ratio, float fade) {
    return fade * (1.0f - exp(-density * optical_height * path_ratio));
}

#ifdef __cplusplus
static_assert(sizeof(FinEdge) == 32 && offsetof(FinEdge, strip) == 16);
static_assert(sizeof(FinSelectPush) == 48 && offsetof(FinSelectPush, first_edge) == 16 &&
              offsetof(FinSelectPush, first_group) == 32);
#endif

#endif
