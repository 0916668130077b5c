// Mesh loading and generation (docs/meshes.md).
#include "pelt/engine/mesh.h"

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <numbers>
#include <string>
#include <unordered_map>

#include "pelt/core/error.h"

namespace pelt::engine {

namespace {

// Used when a vertex touches no triangle of non-zero area, so no normal can be formed from the surface.
// Such a vertex draws nothing of its own; any unit vector keeps the frame valid.
constexpr glm::vec3 kFallbackNormal{0.0f, 0.0f, 1.0f};

// A unit vector orthogonal to the unit vector n without a branch on its direction: the first vector of
// the orthonormal basis of Duff et al., "Building an Orthonormal Basis, Revisited" (JCGT 2017).
glm::vec3 any_orthogonal(glm::vec3 n) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    return {1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x};
}

// Gram-Schmidt of t against the unit normal n, with the handedness of b (the direction of +v). Falls back
// to any_orthogonal(n), w = +1, when t has no component off the normal.
glm::vec4 orthonormal_tangent(glm::vec3 n, glm::vec3 t, glm::vec3 b) {
    glm::vec3 t_perp = t - n * glm::dot(n, t);
    const float length = glm::length(t_perp);
    if (!(length > 1e-12f) || !std::isfinite(length)) {
        return {any_orthogonal(n), 1.0f};
    }
    t_perp /= length;
    const float w = glm::dot(glm::cross(n, t_perp), b) < 0.0f ? -1.0f : 1.0f;
    return {t_perp, w};
}

// Hash of the exact bit pattern of a float vector: generated normals are shared between vertices at the
// same position, generated tangents between vertices with the same position, uv and normal.
template <size_t N>
struct BitsHash {
    size_t operator()(const std::array<uint32_t, N>& key) const {
        size_t h = 0;
        for (uint32_t k : key) {
            h = h * 0x9e3779b97f4a7c15ull + k;
        }
        return h;
    }
};

uint32_t bits(float f) {
    return std::bit_cast<uint32_t>(f == 0.0f ? 0.0f : f);
} // -0 welds with +0

void check_triangles(const Mesh& mesh, const char* what) {
    if (mesh.indices.size() % 3 != 0) {
        throw Error(std::string(what) + ": index count " + std::to_string(mesh.indices.size()) +
                    " is not a multiple of 3");
    }
    for (uint32_t i : mesh.indices) {
        if (i >= mesh.positions.size()) {
            throw Error(std::string(what) + ": index " + std::to_string(i) + " out of range (" +
                        std::to_string(mesh.positions.size()) + " vertices)");
        }
    }
}

} // namespace

void generate_normals(Mesh& mesh) {
    check_triangles(mesh, "generate_normals");
    // Welding by position: an unindexed mesh (Fox.glb) would otherwise get flat normals and its shells,
    // offset along them, would split apart along every edge.
    std::unordered_map<std::array<uint32_t, 3>, uint32_t, BitsHash<3>> weld;
    std::vector<uint32_t> group(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3 p = mesh.positions[i];
        group[i] = weld.try_emplace({bits(p.x), bits(p.y), bits(p.z)}, uint32_t(weld.size())).first->second;
    }
    std::vector<glm::dvec3> sum(weld.size(), glm::dvec3(0.0));
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const glm::dvec3 p0 = mesh.positions[mesh.indices[t]];
        const glm::dvec3 p1 = mesh.positions[mesh.indices[t + 1]];
        const glm::dvec3 p2 = mesh.positions[mesh.indices[t + 2]];
        // |cross| = twice the area: area weighting for free; a zero-area triangle adds zero.
        const glm::dvec3 area_normal = glm::cross(p1 - p0, p2 - p0);
        for (int k = 0; k < 3; ++k) {
            sum[group[mesh.indices[t + k]]] += area_normal;
        }
    }
    mesh.normals.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::dvec3 s = sum[group[i]];
        const double length = glm::length(s);
        mesh.normals[i] = length > 0.0 ? glm::vec3(s / length) : kFallbackNormal;
    }
}

void generate_tangents(Mesh& mesh) {
    check_triangles(mesh, "generate_tangents");
    if (mesh.normals.size() != mesh.positions.size() || mesh.uvs.size() != mesh.positions.size()) {
        throw Error("generate_tangents: needs one normal and one uv per position");
    }
    // Vertices split only by a normal or a UV seam share one tangent, as they share one surface point.
    std::unordered_map<std::array<uint32_t, 8>, uint32_t, BitsHash<8>> weld;
    std::vector<uint32_t> group(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3 p = mesh.positions[i];
        const glm::vec3 n = mesh.normals[i];
        const glm::vec2 uv = mesh.uvs[i];
        group[i] = weld.try_emplace({bits(p.x), bits(p.y), bits(p.z), bits(n.x), bits(n.y), bits(n.z),
                                     bits(uv.x), bits(uv.y)},
                                    uint32_t(weld.size()))
                       .first->second;
    }
    // Per triangle, [e1 e2] = [dp/du dp/dv] [du1 du2; dv1 dv2] gives dp/du and dp/dv; each vertex sums
    // their directions weighted by the triangle's area, so small or badly parameterised triangles do
    // not dominate through the 1/det scale of the raw derivatives.
    std::vector<glm::dvec3> sum_u(weld.size(), glm::dvec3(0.0));
    std::vector<glm::dvec3> sum_v(weld.size(), glm::dvec3(0.0));
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const uint32_t i0 = mesh.indices[t], i1 = mesh.indices[t + 1], i2 = mesh.indices[t + 2];
        const glm::dvec3 e1 = glm::dvec3(mesh.positions[i1]) - glm::dvec3(mesh.positions[i0]);
        const glm::dvec3 e2 = glm::dvec3(mesh.positions[i2]) - glm::dvec3(mesh.positions[i0]);
        const glm::dvec2 d1 = glm::dvec2(mesh.uvs[i1]) - glm::dvec2(mesh.uvs[i0]);
        const glm::dvec2 d2 = glm::dvec2(mesh.uvs[i2]) - glm::dvec2(mesh.uvs[i0]);
        const double det = d1.x * d2.y - d2.x * d1.y;
        const double area = 0.5 * glm::length(glm::cross(e1, e2));
        if (det == 0.0 || area == 0.0) {
            continue; // zero UV area or zero area: no derivative to contribute
        }
        const glm::dvec3 dp_du = (e1 * d2.y - e2 * d1.y) / det;
        const glm::dvec3 dp_dv = (e2 * d1.x - e1 * d2.x) / det;
        const double lu = glm::length(dp_du), lv = glm::length(dp_dv);
        if (!(lu > 0.0) || !(lv > 0.0) || !std::isfinite(lu) || !std::isfinite(lv)) {
            continue;
        }
        for (uint32_t i : {i0, i1, i2}) {
            sum_u[group[i]] += dp_du * (area / lu);
            sum_v[group[i]] += dp_dv * (area / lv);
        }
    }
    mesh.tangents.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        mesh.tangents[i] =
            orthonormal_tangent(mesh.normals[i], glm::vec3(sum_u[group[i]]), glm::vec3(sum_v[group[i]]));
    }
}

glm::vec2 uv_scale(const Mesh& mesh) {
    glm::dvec2 sum(0.0);
    double weight = 0.0;
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const uint32_t i0 = mesh.indices[t], i1 = mesh.indices[t + 1], i2 = mesh.indices[t + 2];
        if (i0 >= mesh.positions.size() || i1 >= mesh.positions.size() || i2 >= mesh.positions.size() ||
            i0 >= mesh.uvs.size() || i1 >= mesh.uvs.size() || i2 >= mesh.uvs.size()) {
            continue;
        }
        const glm::dvec3 e1 = glm::dvec3(mesh.positions[i1]) - glm::dvec3(mesh.positions[i0]);
        const glm::dvec3 e2 = glm::dvec3(mesh.positions[i2]) - glm::dvec3(mesh.positions[i0]);
        const glm::dvec2 d1 = glm::dvec2(mesh.uvs[i1]) - glm::dvec2(mesh.uvs[i0]);
        const glm::dvec2 d2 = glm::dvec2(mesh.uvs[i2]) - glm::dvec2(mesh.uvs[i0]);
        const double det = d1.x * d2.y - d1.y * d2.x;
        const double area = 0.5 * glm::length(glm::cross(e1, e2));
        if (!(std::abs(det) > 0.0) || !(area > 0.0) || !std::isfinite(det) || !std::isfinite(area)) {
            continue;
        }
        // [e1 e2] = [dp/du dp/dv] [d1 d2]: solve for the two columns.
        const glm::dvec3 dp_du = (e1 * d2.y - e2 * d1.y) / det;
        const glm::dvec3 dp_dv = (e2 * d1.x - e1 * d2.x) / det;
        sum += area * glm::dvec2(glm::length(dp_du), glm::length(dp_dv));
        weight += area;
    }
    return weight > 0.0 ? glm::vec2(sum / weight) : glm::vec2(0.0f);
}

std::vector<uint32_t> welded_vertices(const Mesh& mesh) {
    if (mesh.positions.empty()) {
        return {};
    }
    const Bounds bounds = mesh_bounds(mesh);
    const double quantum = std::max(1e-30, 1e-5 * double(glm::length(bounds.max - bounds.min)));
    std::map<std::array<int64_t, 3>, uint32_t> welded;
    std::vector<uint32_t> id(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::dvec3 p = glm::dvec3(mesh.positions[i] - bounds.min) / quantum;
        const std::array<int64_t, 3> key{int64_t(std::llround(p.x)), int64_t(std::llround(p.y)),
                                         int64_t(std::llround(p.z))};
        id[i] = welded.emplace(key, uint32_t(welded.size())).first->second;
    }
    return id;
}

namespace {

// The discrete mean curvature's parts per welded vertex (welded_vertices): half of each interior edge's
// integral of H, l beta / 2, to each of its two ends, and a third of each face's area to each of its corners.
struct CurvatureParts {
    std::vector<uint32_t> id;         // the welded id of each vertex
    std::vector<glm::dvec3> position; // each welded vertex's
    std::vector<double> integral;
    std::vector<double> area;
};

CurvatureParts curvature_parts(const Mesh& mesh) {
    CurvatureParts parts;
    parts.id = welded_vertices(mesh);
    const std::vector<uint32_t>& id = parts.id;
    const size_t welded_count = id.empty() ? 0 : size_t(*std::max_element(id.begin(), id.end())) + 1;
    parts.integral.assign(welded_count, 0.0);
    parts.area.assign(welded_count, 0.0);
    // Each edge's faces: (face, the face's vertex opposite the edge).
    struct Side {
        glm::dvec3 normal;
        glm::dvec3 opposite;
    };
    std::map<std::pair<uint32_t, uint32_t>, std::vector<Side>> edges;
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const uint32_t v[3] = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
        if (v[0] >= mesh.positions.size() || v[1] >= mesh.positions.size() || v[2] >= mesh.positions.size()) {
            continue;
        }
        const glm::dvec3 p[3] = {glm::dvec3(mesh.positions[v[0]]), glm::dvec3(mesh.positions[v[1]]),
                                 glm::dvec3(mesh.positions[v[2]])};
        const glm::dvec3 cross = glm::cross(p[1] - p[0], p[2] - p[0]);
        const double twice_area = glm::length(cross);
        if (!(twice_area > 0.0)) {
            continue;
        }
        for (int e = 0; e < 3; ++e) {
            parts.area[id[v[e]]] += twice_area / 6.0;
            const uint32_t a = id[v[e]];
            const uint32_t b = id[v[(e + 1) % 3]];
            if (a != b) {
                edges[{std::min(a, b), std::max(a, b)}].push_back({cross / twice_area, p[(e + 2) % 3]});
            }
        }
    }
    std::vector<glm::dvec3>& welded_position = parts.position;
    welded_position.resize(welded_count);
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        welded_position[id[i]] = glm::dvec3(mesh.positions[i]);
    }
    for (const auto& [edge, sides] : edges) {
        if (sides.size() != 2) {
            continue;
        }
        const glm::dvec3 a = welded_position[edge.first];
        const double length = glm::length(welded_position[edge.second] - a);
        const double cosine = std::clamp(glm::dot(sides[0].normal, sides[1].normal), -1.0, 1.0);
        // Convex where the second face's far vertex lies behind the first face's plane.
        const double sign = glm::dot(sides[0].normal, sides[1].opposite - a) < 0.0 ? 1.0 : -1.0;
        const double half = 0.25 * length * sign * std::acos(cosine);
        parts.integral[edge.first] += half;
        parts.integral[edge.second] += half;
    }
    return parts;
}

} // namespace

float mean_curvature(const Mesh& mesh) {
    if (mesh.positions.empty()) {
        return 0.0f;
    }
    const CurvatureParts parts = curvature_parts(mesh);
    double integral = 0.0; // of H over the area
    double area = 0.0;
    for (size_t v = 0; v < parts.area.size(); ++v) {
        integral += parts.integral[v];
        area += parts.area[v];
    }
    return area > 0.0 ? float(integral / area) : 0.0f;
}

std::vector<float> vertex_mean_curvatures(const Mesh& mesh, float radius) {
    if (mesh.positions.empty()) {
        return {};
    }
    if (!(radius >= 0.0f) || !std::isfinite(radius)) {
        throw Error("vertex_mean_curvatures: radius must be finite and >= 0, got " + std::to_string(radius));
    }
    const CurvatureParts parts = curvature_parts(mesh);
    const size_t welded_count = parts.area.size();
    const std::vector<glm::dvec3>& position = parts.position;
    // Each welded vertex's sums over the welded vertices within `radius` of it (itself alone at 0), found
    // in a grid of cells `radius` wide: a vertex's neighbours lie in the 27 cells around its own.
    std::vector<double> integral = parts.integral;
    std::vector<double> area = parts.area;
    if (radius > 0.0f) {
        const double cell = double(radius);
        // Cells counted from the bounds' minimum corner, so that the keys stay small wherever the mesh lies;
        // a radius below the bounds' diagonal over 2^40 keeps each vertex alone (the sums are its own).
        const Bounds bounds = mesh_bounds(mesh);
        const glm::dvec3 origin(bounds.min);
        const double extent = glm::length(glm::dvec3(bounds.max) - origin);
        const bool gridded = std::isfinite(extent) && extent / cell < 0x1p40;
        const auto key = [&](glm::dvec3 p) {
            const glm::dvec3 c = glm::floor((p - origin) / cell);
            return std::array<int64_t, 3>{int64_t(c.x), int64_t(c.y), int64_t(c.z)};
        };
        std::map<std::array<int64_t, 3>, std::vector<uint32_t>> grid;
        for (uint32_t v = 0; v < welded_count && gridded; ++v) {
            grid[key(position[v])].push_back(v);
        }
        const double r2 = cell * cell;
        for (uint32_t v = 0; v < welded_count && gridded; ++v) {
            const std::array<int64_t, 3> c = key(position[v]);
            double sum_integral = 0.0;
            double sum_area = 0.0;
            for (int64_t dz = -1; dz <= 1; ++dz) {
                for (int64_t dy = -1; dy <= 1; ++dy) {
                    for (int64_t dx = -1; dx <= 1; ++dx) {
                        const auto found = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
                        if (found == grid.end()) {
                            continue;
                        }
                        for (const uint32_t u : found->second) {
                            const glm::dvec3 d = position[u] - position[v];
                            if (glm::dot(d, d) <= r2) {
                                sum_integral += parts.integral[u];
                                sum_area += parts.area[u];
                            }
                        }
                    }
                }
            }
            integral[v] = sum_integral;
            area[v] = sum_area;
        }
    }
    std::vector<float> curvatures(mesh.positions.size(), 0.0f);
    for (size_t i = 0; i < curvatures.size(); ++i) {
        const uint32_t v = parts.id[i];
        curvatures[i] = area[v] > 0.0 ? float(integral[v] / area[v]) : 0.0f;
    }
    return curvatures;
}

// ---------------------------------------------------------------------------------------------------------
// Built-ins

namespace {

constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;

// A (columns + 1) x (rows + 1) grid of vertices over (u, v) in [0,1]^2, filled by `vertex`, and two
// triangles per cell, counter-clockwise in (u, v): with T along +u and B along +v that is
// counter-clockwise seen from N = cross(T, B). Where a row's outer edge collapses to a point (the sphere's
// poles), its cells keep only the triangle that is not degenerate.
Mesh make_grid(uint32_t columns, uint32_t rows, bool collapsed_first_row, bool collapsed_last_row,
               const std::function<void(float u, float v, Mesh&)>& vertex) {
    Mesh mesh;
    const size_t count = size_t(columns + 1) * (rows + 1);
    mesh.positions.reserve(count);
    mesh.normals.reserve(count);
    mesh.tangents.reserve(count);
    mesh.uvs.reserve(count);
    for (uint32_t i = 0; i <= rows; ++i) {
        for (uint32_t j = 0; j <= columns; ++j) {
            vertex(float(j) / float(columns), float(i) / float(rows), mesh);
        }
    }
    const auto id = [&](uint32_t i, uint32_t j) { return i * (columns + 1) + j; };
    for (uint32_t i = 0; i < rows; ++i) {
        for (uint32_t j = 0; j < columns; ++j) {
            const uint32_t a = id(i, j), b = id(i, j + 1), c = id(i + 1, j + 1), d = id(i + 1, j);
            if (!(collapsed_first_row && i == 0)) {
                mesh.indices.insert(mesh.indices.end(), {a, b, c});
            }
            if (!(collapsed_last_row && i + 1 == rows)) {
                mesh.indices.insert(mesh.indices.end(), {a, c, d});
            }
        }
    }
    return mesh;
}

void require(bool ok, const std::string& message) {
    if (!ok) {
        throw Error(message);
    }
}

} // namespace

Mesh make_plane(float size, uint32_t subdivisions) {
    require(std::isfinite(size) && size > 0.0f, "make_plane: size must be finite and > 0");
    require(subdivisions >= 1, "make_plane: subdivisions must be >= 1");
    return make_grid(subdivisions, subdivisions, false, false, [size](float u, float v, Mesh& m) {
        m.positions.emplace_back((u - 0.5f) * size, (v - 0.5f) * size, 0.0f);
        m.normals.emplace_back(0.0f, 0.0f, 1.0f);
        m.tangents.emplace_back(1.0f, 0.0f, 0.0f, 1.0f);
        m.uvs.emplace_back(u, v);
    });
}

Mesh make_sphere(float radius, uint32_t segments, uint32_t rings) {
    require(std::isfinite(radius) && radius > 0.0f, "make_sphere: radius must be finite and > 0");
    require(segments >= 3, "make_sphere: segments must be >= 3");
    require(rings >= 2, "make_sphere: rings must be >= 2");
    return make_grid(segments, rings, true, true, [radius](float u, float v, Mesh& m) {
        const float phi = kTwoPi * u;
        const float theta = std::numbers::pi_v<float> * (1.0f - v); // from +z: v = 0 is the south pole
        const glm::vec3 n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
        m.positions.push_back(radius * n);
        m.normals.push_back(n);
        // dp/du = 2 pi r sin(theta) (-sin phi, cos phi, 0); its direction is kept at the poles, where
        // each column has its own pole vertex, as the limit along that column.
        m.tangents.emplace_back(-std::sin(phi), std::cos(phi), 0.0f, 1.0f);
        m.uvs.emplace_back(u, v);
    });
}

Mesh make_torus(float major_radius, float minor_radius, uint32_t segments, uint32_t sides) {
    require(std::isfinite(major_radius) && std::isfinite(minor_radius) && minor_radius > 0.0f &&
                minor_radius < major_radius,
            "make_torus: radii must be finite with 0 < minor_radius < major_radius");
    require(segments >= 3, "make_torus: segments must be >= 3");
    require(sides >= 3, "make_torus: sides must be >= 3");
    return make_grid(segments, sides, false, false, [major_radius, minor_radius](float u, float v, Mesh& m) {
        const float phi = kTwoPi * u; // around the major circle
        const float psi = kTwoPi * v; // around the tube
        const glm::vec3 radial(std::cos(phi), std::sin(phi), 0.0f);
        const glm::vec3 n = std::cos(psi) * radial + glm::vec3(0.0f, 0.0f, std::sin(psi));
        m.positions.push_back(major_radius * radial + minor_radius * n);
        m.normals.push_back(n);
        m.tangents.emplace_back(-std::sin(phi), std::cos(phi), 0.0f, 1.0f);
        m.uvs.emplace_back(u, v);
    });
}

Mesh make_builtin(std::string_view name, uint32_t detail) {
    if (detail == 0 || detail > max_builtin_detail) {
        throw Error("make_builtin: detail must be 1 .. " + std::to_string(max_builtin_detail) + ", got " +
                    std::to_string(detail));
    }
    if (name == "plane") {
        return make_plane(2.0f, 8 * detail);
    }
    if (name == "sphere") {
        return make_sphere(1.0f, 64 * detail, 32 * detail);
    }
    if (name == "torus") {
        return make_torus(1.0f, 0.4f, 96 * detail, 48 * detail);
    }
    throw Error("unknown built-in mesh '" + std::string(name) + "'; expected one of: plane, sphere, torus");
}

Bounds mesh_bounds(const Mesh& mesh) {
    if (mesh.positions.empty()) {
        throw Error("mesh_bounds: the mesh has no positions");
    }
    Bounds bounds{mesh.positions[0], mesh.positions[0]};
    for (const glm::vec3& p : mesh.positions) {
        bounds.min = glm::min(bounds.min, p);
        bounds.max = glm::max(bounds.max, p);
    }
    return bounds;
}

} // namespace pelt::engine
