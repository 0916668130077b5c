// The fins' edges and the selection pass's CPU twin (docs/rendering.md "Fins").
#include "pelt/engine/fins.h"

#include <array>
#include <map>
#include <string>

#include <glm/geometric.hpp>

#include "common/cxx.h"
#include "pelt/core/error.h"

namespace pelt::engine {

std::vector<FinEdge> fin_edges(const Mesh& mesh, std::span<const uint32_t> triangles) {
    if (triangles.size() % 3 != 0) {
        throw Error("fin_edges: index count " + std::to_string(triangles.size()) + " is not a multiple of 3");
    }
    for (const uint32_t i : triangles) {
        if (i >= mesh.positions.size()) {
            throw Error("fin_edges: index " + std::to_string(i) + " out of range (" +
                        std::to_string(mesh.positions.size()) + " vertices)");
        }
    }
    const std::vector<uint32_t> id = welded_vertices(mesh);
    // Each welded edge's triangles: the edge's vertices in the triangle's winding, its third vertex, its
    // area.
    struct Side {
        uint32_t a;
        uint32_t b;
        uint32_t own;
        double area;
    };
    std::map<std::pair<uint32_t, uint32_t>, std::vector<Side>> sides;
    for (size_t t = 0; t < triangles.size(); t += 3) {
        const std::array<uint32_t, 3> v{triangles[t], triangles[t + 1], triangles[t + 2]};
        const glm::dvec3 p0(mesh.positions[v[0]]);
        const double area = 0.5 * glm::length(glm::cross(glm::dvec3(mesh.positions[v[1]]) - p0,
                                                         glm::dvec3(mesh.positions[v[2]]) - p0));
        if (!(area > 0.0)) {
            continue;
        }
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = v[k];
            const uint32_t b = v[(k + 1) % 3];
            if (id[a] != id[b]) {
                sides[{std::min(id[a], id[b]), std::max(id[a], id[b])}].push_back(
                    {a, b, v[(k + 2) % 3], area});
            }
        }
    }
    std::vector<FinEdge> edges;
    for (const auto& [key, list] : sides) {
        const Side& own = list.front();
        if (!mesh.groom.empty() && mesh.groom[own.a].x <= 0.0f && mesh.groom[own.b].x <= 0.0f) {
            continue;
        }
        const double length =
            glm::length(glm::dvec3(mesh.positions[own.b]) - glm::dvec3(mesh.positions[own.a]));
        if (list.size() == 2 && id[list[1].a] == id[own.b]) {
            edges.push_back(
                {own.a, own.b, own.own, list[1].own, float((own.area + list[1].area) / (3.0 * length))});
        }
    }
    return edges;
}

std::vector<uint32_t> silhouette_edges_cpu(std::span<const FinEdge> edges,
                                           std::span<const glm::vec3> positions, glm::vec4 eye) {
    std::vector<uint32_t> selected;
    for (size_t i = 0; i < edges.size(); ++i) {
        const FinEdge& e = edges[i];
        if (shader::fin_silhouette(positions[e.a], positions[e.b], positions[e.own], positions[e.across],
                                   eye)) {
            selected.push_back(uint32_t(i));
        }
    }
    return selected;
}

} // namespace pelt::engine
