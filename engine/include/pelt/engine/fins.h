#pragma once

// The fins' edges (docs/rendering.md "Fins"): the edges of a mesh's furry triangles with the triangles on
// either side, from which the selection pass (shaders/render/fin_select.comp) picks the silhouette edges
// each frame; and that pass's CPU twin.

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "pelt/engine/mesh.h"

namespace pelt::engine {

// One edge (shaders/common/fin_interface.h FinEdge, the GPU layout): the vertices a -> b in the winding of
// the triangle that owns it, that triangle's third vertex, the third vertex of the triangle across the
// edge, and the object-space width of the strip of surface the fin stands for, (A_own + A_across) /
// (3 |ab|).
struct FinEdge {
    uint32_t a = 0;
    uint32_t b = 0;
    uint32_t own = 0;
    uint32_t across = 0;
    float width = 0.0f;
};

// The edges of `triangles` (indices into the mesh's vertices, three per triangle), vertices welded by
// position (welded_vertices), that are shared by two triangles winding them in opposite directions.
// Triangles of zero area add nothing. No fin goes on a boundary edge (one triangle: the shells' stack
// already holds the side of the fur's slab; docs/rendering.md "Fins" has the measurement), an edge of three
// or more triangles, or an edge whose two triangles wind it the same way (a mis-oriented mesh: there is
// no front to compare); with a grooming map, nor on an edge whose two ends have groomed length 0. Ordered
// by welded vertex ids. Throws pelt::Error for an index count not a multiple of 3 or an index out of range.
std::vector<FinEdge> fin_edges(const Mesh& mesh, std::span<const uint32_t> triangles);

// The CPU twin of the selection pass: the indices into `edges` of the silhouette edges (fin_silhouette
// in shaders/common/fin_interface.h) seen from `eye` (homogeneous, object space: (position, 1) or
// (direction towards the camera, 0)), ascending.
std::vector<uint32_t> silhouette_edges_cpu(std::span<const FinEdge> edges,
                                           std::span<const glm::vec3> positions, glm::vec4 eye);

} // namespace pelt::engine
