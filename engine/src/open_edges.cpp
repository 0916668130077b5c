// The mesh's open boundary, its straight walls and each vertex's nearest two (pelt/engine/mesh.h,
// docs/rendering.md "Open edges").
#include <glm/geometric.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <map>
#include <numeric>
#include <queue>
#include <utility>
#include <vector>

#include "pelt/engine/mesh.h"

namespace pelt::engine {

namespace {

double segment_distance(glm::dvec3 p, glm::dvec3 a, glm::dvec3 b) {
    const glm::dvec3 e = b - a;
    const double e2 = glm::dot(e, e);
    const double s = e2 > 0.0 ? std::clamp(glm::dot(p - a, e) / e2, 0.0, 1.0) : 0.0;
    return glm::length(a + s * e - p);
}

// A boundary edge: its ends as mesh vertices (in its face's order) and welded ids, its wall's unit outward
// normal (across the edge in the face's plane, away from the face) and offset (dot(outward, x) = offset).
struct BoundaryEdge {
    std::array<uint32_t, 2> vertex;
    std::array<uint32_t, 2> welded;
    glm::dvec3 outward;
    double offset;
};

// The welded graph (each welded vertex's position and neighbours) and its boundary edges.
struct Boundary {
    std::vector<uint32_t> id;
    std::vector<glm::dvec3> position;
    std::vector<std::vector<uint32_t>> neighbours;
    std::vector<BoundaryEdge> edges;
};

Boundary find_boundary(const Mesh& mesh) {
    Boundary out;
    out.id = welded_vertices(mesh);
    const size_t count = out.id.empty() ? 0 : size_t(*std::max_element(out.id.begin(), out.id.end())) + 1;
    out.position.resize(count);
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        out.position[out.id[i]] = glm::dvec3(mesh.positions[i]);
    }
    // Every face edge between two welded vertices, keyed by its undirected pair: sorted, a key that appears
    // once is a boundary edge (a sort rather than a map: a few hundred milliseconds less at 300 000
    // vertices, paid by every mesh the renderer loads).
    struct FaceEdge {
        uint64_t key;
        uint32_t face; // the index of its first index in mesh.indices
        uint32_t e;    // the edge from corner e to corner e + 1
    };
    std::vector<FaceEdge> face_edges;
    face_edges.reserve(mesh.indices.size());
    const auto corners = [&](size_t t) {
        return std::array<uint32_t, 3>{mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
    };
    const auto normal_of = [&](const std::array<uint32_t, 3>& v) {
        const glm::dvec3 p0 = out.position[out.id[v[0]]];
        return glm::cross(out.position[out.id[v[1]]] - p0, out.position[out.id[v[2]]] - p0);
    };
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const std::array<uint32_t, 3> v = corners(t);
        if (v[0] >= mesh.positions.size() || v[1] >= mesh.positions.size() || v[2] >= mesh.positions.size() ||
            !(glm::length(normal_of(v)) > 0.0)) {
            continue;
        }
        for (uint32_t e = 0; e < 3; ++e) {
            const uint64_t a = out.id[v[e]];
            const uint64_t b = out.id[v[(e + 1) % 3]];
            if (a != b) {
                face_edges.push_back({std::min(a, b) << 32 | std::max(a, b), uint32_t(t), e});
            }
        }
    }
    std::sort(face_edges.begin(), face_edges.end(),
              [](const FaceEdge& x, const FaceEdge& y) { return x.key < y.key; });
    for (size_t i = 0; i < face_edges.size();) {
        size_t j = i + 1;
        while (j < face_edges.size() && face_edges[j].key == face_edges[i].key) {
            ++j;
        }
        if (j == i + 1) {
            const FaceEdge& f = face_edges[i];
            const std::array<uint32_t, 3> v = corners(f.face);
            const uint32_t va = v[f.e];
            const uint32_t vb = v[(f.e + 1) % 3];
            const glm::dvec3 pa = out.position[out.id[va]];
            // Counter-clockwise about the normal: (b - a) x n points away from the face.
            const glm::dvec3 outward =
                glm::normalize(glm::cross(out.position[out.id[vb]] - pa, normal_of(v)));
            out.edges.push_back({{va, vb}, {out.id[va], out.id[vb]}, outward, glm::dot(outward, pa)});
        }
        i = j;
    }
    if (out.edges.empty()) {
        return out;
    }
    // The welded graph's neighbours, for the propagation: each face edge's two ends.
    out.neighbours.resize(count);
    for (const FaceEdge& f : face_edges) {
        const uint32_t a = uint32_t(f.key >> 32);
        const uint32_t b = uint32_t(f.key & 0xffffffffu);
        out.neighbours[a].push_back(b);
        out.neighbours[b].push_back(a);
    }
    for (std::vector<uint32_t>& n : out.neighbours) {
        std::sort(n.begin(), n.end());
        n.erase(std::unique(n.begin(), n.end()), n.end());
    }
    return out;
}

// The walls: each boundary edge's wall index, and each wall's two ends (welded ids and mesh vertices), its
// edges' extreme ends along their direction. Edges sharing a welded end join where their walls are one
// plane within `step` (the offsets) and its ratio to the mesh's size (1 - the normals' cosine).
struct Walls {
    std::vector<uint32_t> of_edge;
    std::vector<std::array<uint32_t, 2>> welded;
    std::vector<std::array<uint32_t, 2>> vertex;
};

Walls find_walls(const Boundary& boundary, double step, double size) {
    const std::vector<BoundaryEdge>& edges = boundary.edges;
    std::vector<uint32_t> parent(edges.size());
    std::iota(parent.begin(), parent.end(), 0u);
    const auto root = [&](uint32_t e) {
        while (parent[e] != e) {
            e = parent[e] = parent[parent[e]];
        }
        return e;
    };
    std::map<uint32_t, std::vector<uint32_t>> at_vertex;
    for (uint32_t e = 0; e < edges.size(); ++e) {
        at_vertex[edges[e].welded[0]].push_back(e);
        at_vertex[edges[e].welded[1]].push_back(e);
    }
    const double cosine = 1.0 - (size > 0.0 ? step / size : 0.0);
    for (const auto& [vertex, around] : at_vertex) {
        for (size_t i = 0; i < around.size(); ++i) {
            for (size_t j = i + 1; j < around.size(); ++j) {
                const BoundaryEdge& e = edges[around[i]];
                const BoundaryEdge& f = edges[around[j]];
                if (glm::dot(e.outward, f.outward) >= cosine && std::abs(e.offset - f.offset) <= step) {
                    parent[root(around[i])] = root(around[j]);
                }
            }
        }
    }
    Walls out;
    out.of_edge.resize(edges.size());
    std::map<uint32_t, uint32_t> index; // root edge -> wall
    // Per wall: its direction (its first edge's) and the ends' extreme positions along it.
    std::vector<std::pair<double, double>> extent;
    std::vector<glm::dvec3> direction;
    for (uint32_t e = 0; e < edges.size(); ++e) {
        const auto [found, added] = index.try_emplace(root(e), uint32_t(index.size()));
        const uint32_t w = found->second;
        out.of_edge[e] = w;
        const BoundaryEdge& edge = edges[e];
        if (added) {
            direction.push_back(boundary.position[edge.welded[1]] - boundary.position[edge.welded[0]]);
            out.welded.push_back(edge.welded);
            out.vertex.push_back(edge.vertex);
            extent.emplace_back(glm::dot(direction[w], boundary.position[edge.welded[0]]),
                                glm::dot(direction[w], boundary.position[edge.welded[1]]));
        }
        for (int k = 0; k < 2; ++k) {
            const double s = glm::dot(direction[w], boundary.position[edge.welded[k]]);
            if (s < extent[w].first) {
                extent[w].first = s;
                out.welded[w][0] = edge.welded[k];
                out.vertex[w][0] = edge.vertex[k];
            }
            if (s > extent[w].second) {
                extent[w].second = s;
                out.welded[w][1] = edge.welded[k];
                out.vertex[w][1] = edge.vertex[k];
            }
        }
    }
    return out;
}

} // namespace

OpenEdges open_edges(const Mesh& mesh) {
    const Boundary boundary = find_boundary(mesh);
    if (boundary.edges.empty()) {
        return {};
    }
    const std::vector<glm::dvec3>& position = boundary.position;
    // Walls are one plane within the welding's step (welded_vertices: 1e-5 of the bounds' diagonal).
    const Bounds bounds = mesh_bounds(mesh);
    const double size = double(glm::length(bounds.max - bounds.min));
    const Walls walls = find_walls(boundary, 1e-5 * size, size);
    // Each welded vertex's two nearest walls so far (kNoWall: none yet) and their distances.
    struct Nearest {
        std::array<uint32_t, 2> wall{kNoWall, kNoWall};
        std::array<double, 2> distance{HUGE_VAL, HUGE_VAL};
    };
    std::vector<Nearest> nearest(position.size());
    // Offers wall w to welded vertex v; true when it changed v's two.
    const auto offer = [&](uint32_t v, uint32_t w) {
        Nearest& n = nearest[v];
        if (w == n.wall[0] || w == n.wall[1]) {
            return false;
        }
        const double d =
            segment_distance(position[v], position[walls.welded[w][0]], position[walls.welded[w][1]]);
        if (d < n.distance[0]) {
            n.wall[1] = n.wall[0];
            n.distance[1] = n.distance[0];
            n.wall[0] = w;
            n.distance[0] = d;
            return true;
        }
        if (d < n.distance[1]) {
            n.wall[1] = w;
            n.distance[1] = d;
            return true;
        }
        return false;
    };
    // Label-correcting propagation from the boundary's vertices: a vertex whose two changed offers them to
    // its neighbours, nearest first.
    using Entry = std::pair<double, uint32_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
    for (uint32_t e = 0; e < boundary.edges.size(); ++e) {
        for (const uint32_t v : boundary.edges[e].welded) {
            if (offer(v, walls.of_edge[e])) {
                queue.push({nearest[v].distance[0], v});
            }
        }
    }
    while (!queue.empty()) {
        const auto [d, v] = queue.top();
        queue.pop();
        if (d > nearest[v].distance[0]) {
            continue; // superseded
        }
        const Nearest n = nearest[v];
        for (const uint32_t u : boundary.neighbours[v]) {
            bool changed = false;
            for (const uint32_t w : n.wall) {
                changed = (w != kNoWall && offer(u, w)) || changed;
            }
            if (changed) {
                queue.push({nearest[u].distance[0], u});
            }
        }
    }
    OpenEdges out;
    out.walls = walls.vertex;
    out.nearest.resize(mesh.positions.size());
    out.distance.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const Nearest& n = nearest[boundary.id[i]];
        out.nearest[i] = n.wall;
        out.distance[i] = n.wall[0] == kNoWall ? FLT_MAX : float(n.distance[0]);
    }
    return out;
}

} // namespace pelt::engine
