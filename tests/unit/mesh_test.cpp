// Tests of the meshes (engine/src/mesh.cpp, docs/meshes.md): the built-ins' frames against their
// parameterisations (evaluated here independently, by finite differences), generated normals and
// tangents against the analytic ones, the shipped glTF models, and the loader's errors.
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/model.h"

#include <gtest/gtest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <span>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

#include "pelt/core/error.h"
#include "support/scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using pelt::engine::Mesh;

constexpr double kPi = 3.14159265358979323846;

// The documented parameterisations, in double.
glm::dvec3 sphere_point(double u, double v) {
    const double phi = 2.0 * kPi * u, theta = kPi * (1.0 - v);
    return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}
glm::dvec3 torus_point(double u, double v) {
    const double phi = 2.0 * kPi * u, psi = 2.0 * kPi * v;
    const double rho = 1.0 + 0.4 * std::cos(psi);
    return {rho * std::cos(phi), rho * std::sin(phi), 0.4 * std::sin(psi)};
}
glm::dvec3 plane_point(double u, double v) {
    return {(u - 0.5) * 2.0, (v - 0.5) * 2.0, 0.0};
}

using pelt::test::error_of;

void expect_valid_frames(const Mesh& m, const std::string& name) {
    SCOPED_TRACE(name);
    ASSERT_EQ(m.normals.size(), m.positions.size());
    ASSERT_EQ(m.tangents.size(), m.positions.size());
    ASSERT_EQ(m.uvs.size(), m.positions.size());
    ASSERT_EQ(m.indices.size() % 3, 0u);
    ASSERT_FALSE(m.indices.empty());
    for (uint32_t i : m.indices) {
        ASSERT_LT(i, m.positions.size());
    }
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const glm::vec3 p = m.positions[i], n = m.normals[i], t = glm::vec3(m.tangents[i]);
        ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) << "vertex " << i;
        ASSERT_TRUE(std::isfinite(m.uvs[i].x) && std::isfinite(m.uvs[i].y)) << "vertex " << i;
        ASSERT_NEAR(glm::length(n), 1.0f, 1e-4f) << "vertex " << i;
        ASSERT_NEAR(glm::length(t), 1.0f, 1e-4f) << "vertex " << i;
        ASSERT_NEAR(glm::dot(n, t), 0.0f, 1e-4f) << "vertex " << i;
        ASSERT_TRUE(m.tangents[i].w == 1.0f || m.tangents[i].w == -1.0f) << "vertex " << i;
    }
}

// Every non-degenerate triangle is counter-clockwise seen from its vertices' normals.
void expect_outward_winding(const Mesh& m) {
    for (size_t t = 0; t < m.indices.size(); t += 3) {
        const glm::dvec3 p0 = m.positions[m.indices[t]], p1 = m.positions[m.indices[t + 1]],
                         p2 = m.positions[m.indices[t + 2]];
        const glm::dvec3 face = glm::cross(p1 - p0, p2 - p0);
        if (glm::length(face) < 1e-9) {
            continue;
        }
        const glm::dvec3 n = glm::dvec3(m.normals[m.indices[t]]) + glm::dvec3(m.normals[m.indices[t + 1]]) +
                             glm::dvec3(m.normals[m.indices[t + 2]]);
        ASSERT_GT(glm::dot(face, n), 0.0) << "triangle " << t / 3;
    }
}

// Tangent along dp/du and bitangent w * cross(n, t) along dp/dv, by central differences of `point`.
void expect_frame_matches(const Mesh& m, const std::function<glm::dvec3(double, double)>& point,
                          const std::function<bool(glm::vec2)>& skip) {
    const double h = 1e-4;
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const glm::vec2 uv = m.uvs[i];
        if (skip(uv)) {
            continue;
        }
        const glm::dvec3 dp_du = glm::normalize(point(uv.x + h, uv.y) - point(uv.x - h, uv.y));
        const glm::dvec3 dp_dv = glm::normalize(point(uv.x, uv.y + h) - point(uv.x, uv.y - h));
        const glm::dvec3 n = m.normals[i], t = glm::dvec3(m.tangents[i]);
        const glm::dvec3 b = double(m.tangents[i].w) * glm::cross(n, t);
        ASSERT_GT(glm::dot(t, dp_du), 0.9999) << "vertex " << i << " uv " << uv.x << "," << uv.y;
        ASSERT_GT(glm::dot(b, dp_dv), 0.9999) << "vertex " << i << " uv " << uv.x << "," << uv.y;
        ASSERT_LT(glm::length(glm::dvec3(m.positions[i]) - point(uv.x, uv.y)), 1e-5)
            << "vertex " << i << " is not at its uv";
    }
}

TEST(MeshBuiltins, PlaneFrameAndUvMapping) {
    const Mesh m = pelt::engine::make_plane(2.0f, 4);
    expect_valid_frames(m, "plane");
    expect_outward_winding(m);
    EXPECT_EQ(m.positions.size(), 25u);
    EXPECT_EQ(m.indices.size(), 4u * 4u * 6u);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        EXPECT_EQ(m.normals[i], glm::vec3(0, 0, 1));
        EXPECT_NEAR(m.uvs[i].x, m.positions[i].x / 2.0f + 0.5f, 1e-6f);
        EXPECT_NEAR(m.uvs[i].y, m.positions[i].y / 2.0f + 0.5f, 1e-6f);
        EXPECT_EQ(m.positions[i].z, 0.0f);
    }
    expect_frame_matches(m, plane_point, [](glm::vec2) { return false; });
}

TEST(MeshBuiltins, SphereNormalsAreRadialAndFramesFollowUv) {
    const Mesh m = pelt::engine::make_sphere(1.0f, 64, 32);
    expect_valid_frames(m, "sphere");
    expect_outward_winding(m);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        EXPECT_NEAR(glm::length(m.positions[i]), 1.0f, 1e-5f);
        EXPECT_GT(glm::dot(m.normals[i], glm::normalize(m.positions[i])), 0.99999f) << i;
    }
    // dp/du vanishes at the poles: compare away from them.
    expect_frame_matches(m, sphere_point, [](glm::vec2 uv) { return uv.y < 1e-3f || uv.y > 1.0f - 1e-3f; });
    const Mesh r2 = pelt::engine::make_sphere(2.5f, 8, 4);
    EXPECT_NEAR(glm::length(r2.positions[5]), 2.5f, 1e-5f);
}

TEST(MeshBuiltins, TorusNormalsAreAnalyticAndFramesFollowUv) {
    const Mesh m = pelt::engine::make_builtin("torus");
    expect_valid_frames(m, "torus");
    expect_outward_winding(m);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const glm::vec3 p = m.positions[i];
        const glm::vec3 centre = glm::normalize(glm::vec3(p.x, p.y, 0.0f)); // on the major circle, R = 1
        const glm::vec3 n = (p - centre) / 0.4f;
        EXPECT_NEAR(glm::length(p - centre), 0.4f, 1e-5f) << i;
        EXPECT_GT(glm::dot(m.normals[i], n), 0.99999f) << i;
    }
    expect_frame_matches(m, torus_point, [](glm::vec2) { return false; });
    // u and v each run 0..1 once.
    float u_max = 0, v_max = 0;
    for (glm::vec2 uv : m.uvs) {
        EXPECT_GE(uv.x, 0.0f);
        EXPECT_GE(uv.y, 0.0f);
        u_max = std::max(u_max, uv.x);
        v_max = std::max(v_max, uv.y);
    }
    EXPECT_EQ(u_max, 1.0f);
    EXPECT_EQ(v_max, 1.0f);
}

// The cube [0, a]^3 as 12 triangles sharing its 8 corners, counter-clockwise seen from outside.
Mesh make_cube(float a) {
    Mesh cube;
    for (int i = 0; i < 8; ++i) {
        cube.positions.emplace_back(a * float(i & 1), a * float((i >> 1) & 1), a * float((i >> 2) & 1));
    }
    cube.indices = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                    2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    return cube;
}

// mean_curvature: the sphere's 1 / R and the torus's 1 / (2 r) on the built-in tessellations (their seams
// welded), 0 on the plane, a cube's pi / (2 a) (each edge a quarter turn: the integral of H is 3 pi a over
// 6 a^2), negative with the winding turned over; and default_curvature's range.
TEST(MeshCurvature, MeanCurvatureOfKnownShapes) {
    using pelt::engine::mean_curvature;
    EXPECT_NEAR(mean_curvature(pelt::engine::make_sphere(1.0f)), 1.0f, 0.01f);
    EXPECT_NEAR(mean_curvature(pelt::engine::make_sphere(2.0f)), 0.5f, 0.005f);
    EXPECT_NEAR(mean_curvature(pelt::engine::make_torus(1.0f, 0.4f)), 1.0f / 0.8f, 0.0125f);
    EXPECT_EQ(mean_curvature(pelt::engine::make_plane()), 0.0f);
    const float a = 2.0f;
    const Mesh cube = make_cube(a);
    const float pi = 3.14159265f;
    EXPECT_NEAR(mean_curvature(cube), pi / (2.0f * a), 1e-5f);
    Mesh inside_out = cube;
    for (size_t t = 0; t < inside_out.indices.size(); t += 3) {
        std::swap(inside_out.indices[t + 1], inside_out.indices[t + 2]);
    }
    EXPECT_NEAR(mean_curvature(inside_out), -pi / (2.0f * a), 1e-5f);
    EXPECT_EQ(pelt::engine::default_curvature(inside_out, 0.1f), 0.0f); // concave: the flat slab
    EXPECT_NEAR(pelt::engine::default_curvature(pelt::engine::make_sphere(1.0f), 0.0866f), 0.0866f, 0.001f);
    EXPECT_EQ(pelt::engine::default_curvature(pelt::engine::make_sphere(0.01f), 0.5f), 1.0f);
    EXPECT_EQ(mean_curvature(Mesh{}), 0.0f);
}

// The exact mean curvature of make_torus(major, minor) at a point p on it: (1 / r + cos psi / (R + r cos
// psi)) / 2, cos psi = (|p.xy| - R) / r.
double torus_mean_curvature(glm::vec3 p, double major, double minor) {
    const double c = (std::hypot(double(p.x), double(p.y)) - major) / minor;
    return 0.5 * (1.0 / minor + c / (major + minor * c));
}

// A third of each face's area at each of its vertices (what vertex_mean_curvatures divides by).
std::vector<double> barycentric_areas(const Mesh& mesh) {
    std::vector<double> area(mesh.positions.size(), 0.0);
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const glm::dvec3 a(mesh.positions[mesh.indices[t]]);
        const glm::dvec3 b(mesh.positions[mesh.indices[t + 1]]);
        const glm::dvec3 c(mesh.positions[mesh.indices[t + 2]]);
        for (int k = 0; k < 3; ++k) {
            area[mesh.indices[t + k]] += glm::length(glm::cross(b - a, c - a)) / 6.0;
        }
    }
    return area;
}

// vertex_mean_curvatures: the sphere's 1 / R at every vertex, the torus's exact H at each vertex, 0 on the
// plane; weighted by the vertices' areas they average to
// mean_curvature (the same discrete integral, split between the vertices).
TEST(MeshCurvature, VertexCurvatureOfKnownShapes) {
    using pelt::engine::vertex_mean_curvatures;
    const Mesh sphere = pelt::engine::make_sphere(2.0f);
    const std::vector<float> h_sphere = vertex_mean_curvatures(sphere);
    ASSERT_EQ(h_sphere.size(), sphere.positions.size());
    float worst_sphere = 0.0f;
    for (const float h : h_sphere) {
        worst_sphere = std::max(worst_sphere, std::abs(h * 2.0f - 1.0f));
    }
    const Mesh torus = pelt::engine::make_torus(1.0f, 0.4f);
    const std::vector<float> h_torus = vertex_mean_curvatures(torus);
    ASSERT_EQ(h_torus.size(), torus.positions.size());
    double worst_torus = 0.0;
    for (size_t i = 0; i < h_torus.size(); ++i) {
        const double exact = torus_mean_curvature(torus.positions[i], 1.0, 0.4);
        worst_torus = std::max(worst_torus, std::abs(h_torus[i] / exact - 1.0));
    }
    // The facets' estimate: the torus's vertices within 0.3% of the exact H; the sphere's within 25% (the
    // poles' fans of thin triangles), 1% away from the poles.
    EXPECT_LT(worst_torus, 0.003);
    EXPECT_LT(worst_sphere, 0.25f);
    for (size_t i = 0; i < h_sphere.size(); ++i) {
        if (std::abs(sphere.positions[i].z) < 0.9f * 2.0f) {
            EXPECT_NEAR(h_sphere[i], 0.5f, 0.005f) << i;
        }
    }
    for (const float h : vertex_mean_curvatures(pelt::engine::make_plane())) {
        EXPECT_EQ(h, 0.0f);
    }
    for (const Mesh* mesh : {&sphere, &torus}) {
        const std::vector<double> area = barycentric_areas(*mesh);
        const std::vector<float> h = vertex_mean_curvatures(*mesh);
        double integral = 0.0;
        double total = 0.0;
        for (size_t i = 0; i < h.size(); ++i) {
            integral += h[i] * area[i];
            total += area[i];
        }
        EXPECT_NEAR(integral / total, pelt::engine::mean_curvature(*mesh), 1e-5);
    }
    EXPECT_TRUE(vertex_mean_curvatures(Mesh{}).empty());
}

// vertex_mean_curvatures at a scale: over the torus's disc of radius 0.1 its H within 3% of the exact
// (H varies smoothly; the ball's mean is H's to second order in its radius); the cube's, whose H lies on its
// edges, is each corner's own at radius 0 and the whole cube's pi / (2 a) once the radius takes in every
// vertex; a negative radius is refused by name.
TEST(MeshCurvature, VertexCurvatureAtAScale) {
    using pelt::engine::vertex_mean_curvatures;
    const Mesh torus = pelt::engine::make_torus(1.0f, 0.4f);
    const std::vector<float> h = vertex_mean_curvatures(torus, 0.1f);
    double worst = 0.0;
    for (size_t i = 0; i < h.size(); ++i) {
        worst = std::max(worst, std::abs(h[i] / torus_mean_curvature(torus.positions[i], 1.0, 0.4) - 1.0));
    }
    EXPECT_LT(worst, 0.03);  // 2.1% measured, at the inner equator
    EXPECT_GT(worst, 0.003); // the neighbourhood is not the vertex alone
    const float a = 2.0f;
    const Mesh cube = make_cube(a);
    const std::vector<float> corners = vertex_mean_curvatures(cube);
    const std::vector<float> whole = vertex_mean_curvatures(cube, 4.0f * a);
    for (size_t i = 0; i < whole.size(); ++i) {
        EXPECT_NEAR(whole[i], std::numbers::pi_v<float> / (2.0f * a), 1e-5f) << i;
        EXPECT_GT(corners[i], 0.0f) << i;
    }
    // Wherever the mesh lies: the torus moved 1000 away reads as in place, to the positions' float rounding.
    Mesh moved = torus;
    for (glm::vec3& p : moved.positions) {
        p += glm::vec3(1000.0f, -1000.0f, 1000.0f);
    }
    const std::vector<float> h_moved = vertex_mean_curvatures(moved, 0.1f);
    for (size_t i = 0; i < h.size(); i += 97) {
        EXPECT_NEAR(h_moved[i], h[i], 0.02f * h[i]) << i;
    }
    // A radius below 2^-40 of the diagonal: each vertex its own value.
    EXPECT_EQ(vertex_mean_curvatures(torus, 1e-15f), vertex_mean_curvatures(torus));
    EXPECT_NE(error_of([&] { vertex_mean_curvatures(cube, -1.0f); }).find("radius must be finite and >= 0"),
              std::string::npos);
}

// default_bend_curvatures: one bend, default_curvature, where the curvature hardly spreads (the sphere, the
// plane, a concave mesh clamped to the flat slab); two on the torus, the ends of L H over it (the inner
// equator's L (1 / r - 1 / (R - r)) / 2 and the outer's L (1 / r + 1 / (R + r)) / 2, to the quantiles'
// and the facets' few percent); with the fur groomed away from the tube's outer half, its upper end the
// top and bottom circles' L / (2 r) less the quantile's tail; the outer half alone spreads too little (L / (2
// r) .. 0.161).
TEST(MeshCurvature, DefaultBendsFollowTheCurvaturesSpread) {
    using pelt::engine::default_bend_curvatures;
    const float length = 0.1f;
    const Mesh sphere = pelt::engine::make_sphere(1.0f);
    const std::vector<float> one = default_bend_curvatures(sphere, length);
    ASSERT_EQ(one.size(), 1u);
    EXPECT_EQ(one[0], pelt::engine::default_curvature(sphere, length));
    EXPECT_EQ(default_bend_curvatures(pelt::engine::make_plane(), length), std::vector<float>{0.0f});
    const Mesh torus = pelt::engine::make_torus(1.0f, 0.4f);
    const std::vector<float> two = default_bend_curvatures(torus, length);
    ASSERT_EQ(two.size(), 2u);
    // The vertices' curvature computed once by the caller gives the same bends; a wrong count is refused.
    const std::vector<float> h = pelt::engine::fur_vertex_curvatures(torus);
    EXPECT_EQ(default_bend_curvatures(torus, length, h), two);
    EXPECT_THROW(default_bend_curvatures(torus, length, std::span<const float>(h).first(h.size() - 1)),
                 pelt::Error);
    EXPECT_NEAR(two[0], length * 0.5 * (1.0 / 0.4 - 1.0 / 0.6), 0.03 * length);
    EXPECT_NEAR(two[1], length * 0.5 * (1.0 / 0.4 + 1.0 / 1.4), 0.03 * length);
    Mesh outer = torus; // fur on the tube's outer half only
    outer.groom.resize(outer.positions.size());
    for (size_t i = 0; i < outer.positions.size(); ++i) {
        const glm::vec3 p = outer.positions[i];
        outer.groom[i] = glm::vec2(std::hypot(p.x, p.y) >= 1.0f ? 1.0f : 0.0f, 1.0f);
    }
    EXPECT_EQ(default_bend_curvatures(outer, length).size(), 1u);
    Mesh inner = outer;
    for (glm::vec2& g : inner.groom) {
        g.x = 1.0f - g.x;
    }
    const std::vector<float> groomed = default_bend_curvatures(inner, length);
    ASSERT_EQ(groomed.size(), 2u);
    EXPECT_NEAR(groomed[0], two[0], 1e-4f);
    // The top 1% of the inner half's area lies where H climbs fastest, up to the circles' L / (2 r).
    EXPECT_LE(groomed[1], length * 0.5f / 0.4f + 1e-4f);
    EXPECT_GT(groomed[1], 0.9f * length * 0.5f / 0.4f);
    EXPECT_EQ(default_bend_curvatures(Mesh{}, length), std::vector<float>{0.0f});

    // A range wider than default_bend_ratio: the sphere's fur groomed from 2% of its length at the south
    // pole to all of it at the north, k from 0.002 to 0.1, is narrowed to the ratio about the median.
    Mesh groomed_sphere = sphere;
    groomed_sphere.groom.resize(sphere.positions.size());
    for (size_t i = 0; i < sphere.positions.size(); ++i) {
        groomed_sphere.groom[i] = glm::vec2(0.02f + 0.98f * 0.5f * (sphere.positions[i].z + 1.0f), 1.0f);
    }
    const std::vector<float> narrowed = default_bend_curvatures(groomed_sphere, length);
    ASSERT_EQ(narrowed.size(), 2u);
    // The median's groomed length: half the area lies below z = 0, where the length is 0.51 L; the lower
    // end half of it, the upper twice it unless the range's top (the 99% quantile, 0.98 L) is below.
    const float median = 0.51f * length;
    EXPECT_NEAR(narrowed[0], median / 2.0f, 0.01f * length);
    EXPECT_LE(narrowed[1], 2.0f * median + 0.01f * length);
    EXPECT_GT(narrowed[1], 0.95f * length);
    EXPECT_LE(narrowed[1] / narrowed[0], pelt::engine::default_bend_ratio * (1.0f + 1e-5f));
}

TEST(MeshBuiltins, BuiltinNamesAndArguments) {
    EXPECT_EQ(pelt::engine::make_builtin("plane").positions.size(),
              pelt::engine::make_plane().positions.size());
    EXPECT_EQ(pelt::engine::make_builtin("sphere").indices, pelt::engine::make_sphere().indices);
    const std::string unknown = error_of([] { pelt::engine::make_builtin("cube"); });
    EXPECT_NE(unknown.find("'cube'"), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("plane, sphere, torus"), std::string::npos) << unknown;
    EXPECT_NE(error_of([] { pelt::engine::make_torus(1.0f, 1.5f, 8, 8); }).find("minor_radius"),
              std::string::npos);
    EXPECT_NE(error_of([] { pelt::engine::make_sphere(1.0f, 2, 8); }).find("segments"), std::string::npos);
    EXPECT_NE(error_of([] { pelt::engine::make_plane(0.0f, 2); }).find("size"), std::string::npos);
}

// make_builtin's detail multiplies the subdivisions of the same surface: the finer sphere's and torus's
// vertices lie on the exact surface, its facets' midpoints closer to it (the chord error falls as the square
// of the facet), and the bounds stay those of the default facets (every default vertex is a finer one).
TEST(MeshBuiltins, DetailRefinesTheSameSurface) {
    EXPECT_EQ(pelt::engine::make_builtin("sphere", 1).indices, pelt::engine::make_sphere().indices);
    EXPECT_EQ(pelt::engine::make_builtin("sphere", 4).indices,
              pelt::engine::make_sphere(1.0f, 256, 128).indices);
    EXPECT_EQ(pelt::engine::make_builtin("torus", 2).indices,
              pelt::engine::make_torus(1.0f, 0.4f, 192, 96).indices);
    EXPECT_EQ(pelt::engine::make_builtin("plane", 3).positions.size(),
              pelt::engine::make_plane(2.0f, 24).positions.size());
    // The largest distance from a triangle's centroid to the unit sphere, per detail.
    const auto chord_error = [](const Mesh& m) {
        float worst = 0.0f;
        for (size_t t = 0; t + 2 < m.indices.size(); t += 3) {
            const glm::vec3 c =
                (m.positions[m.indices[t]] + m.positions[m.indices[t + 1]] + m.positions[m.indices[t + 2]]) /
                3.0f;
            worst = std::max(worst, 1.0f - glm::length(c));
        }
        return worst;
    };
    const Mesh coarse = pelt::engine::make_builtin("sphere");
    const Mesh fine = pelt::engine::make_builtin("sphere", 4);
    for (const glm::vec3& p : fine.positions) {
        ASSERT_NEAR(glm::length(p), 1.0f, 1e-6f);
    }
    // A quarter of the facet, a sixteenth of the chord error (to within the grid's uneven rows).
    EXPECT_LT(chord_error(fine), chord_error(coarse) / 12.0f);
    EXPECT_GT(chord_error(fine), chord_error(coarse) / 20.0f);
    const pelt::engine::Bounds a = pelt::engine::mesh_bounds(coarse);
    const pelt::engine::Bounds b = pelt::engine::mesh_bounds(fine);
    EXPECT_NEAR(glm::length(a.min - b.min), 0.0f, 1e-6f);
    EXPECT_NEAR(glm::length(a.max - b.max), 0.0f, 1e-6f);
    EXPECT_NE(error_of([] { pelt::engine::make_builtin("sphere", 0); }).find("detail"), std::string::npos);
    EXPECT_NE(error_of([] { pelt::engine::make_builtin("torus", 65); }).find("detail"), std::string::npos);
}

// Regenerated from positions and uvs only, the frames match the analytic ones away from seams and poles.
void expect_regenerated_match(const Mesh& analytic, const std::function<bool(glm::vec2)>& skip) {
    Mesh m = analytic;
    m.normals.clear();
    m.tangents.clear();
    pelt::engine::generate_normals(m);
    pelt::engine::generate_tangents(m);
    expect_valid_frames(m, "regenerated");
    size_t compared = 0;
    for (size_t i = 0; i < m.positions.size(); ++i) {
        if (skip(m.uvs[i])) {
            continue;
        }
        ++compared;
        ASSERT_GT(glm::dot(m.normals[i], analytic.normals[i]), 0.999f) << "vertex " << i;
        ASSERT_GT(glm::dot(glm::vec3(m.tangents[i]), glm::vec3(analytic.tangents[i])), 0.999f)
            << "vertex " << i;
        ASSERT_EQ(m.tangents[i].w, analytic.tangents[i].w) << "vertex " << i;
    }
    EXPECT_GT(compared, m.positions.size() / 2);
}

TEST(MeshGenerated, MatchAnalyticFramesOnBuiltins) {
    const auto seam = [](glm::vec2 uv) { return uv.x < 1e-3f || uv.x > 1.0f - 1e-3f; };
    expect_regenerated_match(pelt::engine::make_plane(), [](glm::vec2) { return false; });
    expect_regenerated_match(pelt::engine::make_sphere(),
                             [&](glm::vec2 uv) { return seam(uv) || uv.y < 0.05f || uv.y > 0.95f; });
    expect_regenerated_match(pelt::engine::make_torus(),
                             [&](glm::vec2 uv) { return seam(uv) || uv.y < 1e-3f || uv.y > 1.0f - 1e-3f; });
}

TEST(MeshGenerated, DegenerateTrianglesUseTheFallbacks) {
    Mesh m;
    // Triangle 0 is a proper one; triangle 1 has zero area (vertex 3 on 4-5's line... all collinear);
    // triangle 2 has area but zero UV area.
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 5}, {1, 0, 5},
                   {2, 0, 5}, {0, 0, 9}, {1, 0, 9}, {0, 1, 9}};
    m.uvs = {{0, 0}, {1, 0}, {0, 1}, {0, 0}, {1, 0}, {0, 1}, {0.5f, 0.5f}, {0.5f, 0.5f}, {0.5f, 0.5f}};
    m.indices = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    pelt::engine::generate_normals(m);
    pelt::engine::generate_tangents(m);
    expect_valid_frames(m, "degenerate");
    EXPECT_EQ(m.normals[0], glm::vec3(0, 0, 1));
    EXPECT_EQ(glm::vec3(m.tangents[0]), glm::vec3(1, 0, 0));
    EXPECT_EQ(m.normals[3], glm::vec3(0, 0, 1)); // zero area: the documented fallback
    EXPECT_EQ(m.normals[6], glm::vec3(0, 0, 1)); // a real normal; its tangent comes from the ONB fallback
    EXPECT_EQ(m.tangents[6].w, 1.0f);
}

// ---------------------------------------------------------------------------------------------------------
// glTF

fs::path models_dir() {
    return fs::path(PELT_SHARED_DIR) / "assets" / "models";
}

#define SKIP_WITHOUT_ASSETS()                                                                                \
    if (!fs::is_directory(models_dir())) {                                                                   \
        GTEST_SKIP() << "no " << models_dir() << " (the shared test assets are absent)";                     \
    }

TEST(MeshGltf, LoadsTheSharedModels) {
    SKIP_WITHOUT_ASSETS();
    struct Expected {
        const char* file;
        size_t triangles;
    };
    for (const Expected& e : {Expected{"Fox.glb", 576}, Expected{"CesiumMan.glb", 4672},
                              Expected{"BoxTextured.glb", 12}, Expected{"sphere/sphere.gltf", 3968}}) {
        const Mesh m = pelt::engine::load_gltf(models_dir() / e.file);
        expect_valid_frames(m, e.file);
        EXPECT_EQ(m.indices.size(), 3 * e.triangles) << e.file;
    }
    // Fox has no indices: one vertex per corner, indices 0..n-1.
    const Mesh fox = pelt::engine::load_gltf(models_dir() / "Fox.glb");
    EXPECT_EQ(fox.positions.size(), 1728u);
    for (size_t i = 0; i < fox.indices.size(); ++i) {
        ASSERT_EQ(fox.indices[i], i);
    }
    // The sphere's normals in the file are radial; no transform moves its centre.
    const Mesh sphere = pelt::engine::load_gltf(models_dir() / "sphere/sphere.gltf");
    for (size_t i = 0; i < sphere.positions.size(); ++i) {
        ASSERT_NEAR(glm::length(sphere.positions[i]), 1.0f, 1e-3f);
        ASSERT_GT(glm::dot(sphere.normals[i], glm::normalize(sphere.positions[i])), 0.99f);
    }
}

TEST(MeshGltf, BoxTexturedKeepsItsRepeatedUvs) {
    SKIP_WITHOUT_ASSETS();
    const Mesh box = pelt::engine::load_gltf(models_dir() / "BoxTextured.glb");
    float u_min = 1e9f, u_max = -1e9f;
    for (glm::vec2 uv : box.uvs) {
        u_min = std::min(u_min, uv.x);
        u_max = std::max(u_max, uv.x);
    }
    EXPECT_NEAR(u_min, 0.0f, 1e-5f);
    EXPECT_NEAR(u_max, 6.0f, 1e-5f);
    expect_outward_winding(box);
}

TEST(MeshGltf, ModelWithoutUvsIsBareSkinWithAWarning) {
    SKIP_WITHOUT_ASSETS();
    const pelt::engine::Model model = pelt::engine::load_model(models_dir() / "SimpleSkin.gltf");
    ASSERT_FALSE(model.mesh.submeshes.empty());
    EXPECT_FALSE(model.mesh.submeshes[0].fur);
    ASSERT_FALSE(model.warnings.empty());
    EXPECT_NE(model.warnings[0].find("SimpleSkin.gltf"), std::string::npos) << model.warnings[0];
    EXPECT_NE(model.warnings[0].find("has no TEXCOORD_0: drawn as skin without fur"), std::string::npos)
        << model.warnings[0];
    // Skinned and animated: its one animation moves the second joint.
    EXPECT_EQ(model.joints.size(), 2u);
    ASSERT_EQ(model.animations.size(), 1u);
    EXPECT_GT(model.animations[0].duration(), 0.0f);
}

using pelt::test::ScratchDir;

// One triangle: 3 positions (36 bytes) then 3 uvs (24 bytes) in an embedded buffer.
std::string triangle_gltf(const std::string& base64, const std::string& node_extra, int mode = 4) {
    return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
  "nodes": [{"mesh": 0)" +
           node_extra + R"(}],
  "meshes": [{"name": "tri", "primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "mode": )" +
           std::to_string(mode) + R"(}]}],
  "buffers": [{"byteLength": 60, "uri": "data:application/octet-stream;base64,)" +
           base64 + R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                  {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0,0,0], "max": [1,1,0]},
                {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}]})";
}
const char* kGoodTriangle =
    "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/";
const char* kNanTriangle = "AADAfwAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAAAAAAIA/";

TEST(MeshGltf, NodeTransformsAndMirroring) {
    const ScratchDir dir;
    const Mesh plain = pelt::engine::load_gltf(dir.write("plain.gltf", triangle_gltf(kGoodTriangle, "")));
    expect_valid_frames(plain, "plain");
    // glTF's +z (the triangle's normal there) becomes Pelt's -y; +x stays: (x, y, z) -> (x, -z, y).
    EXPECT_EQ(plain.normals[0], glm::vec3(0, -1, 0));
    EXPECT_EQ(plain.tangents[0], glm::vec4(1, 0, 0, 1));

    // Mirrored in x and moved: the winding is restored and the frame still follows +u and +v.
    const Mesh m = pelt::engine::load_gltf(dir.write(
        "mirror.gltf", triangle_gltf(kGoodTriangle, R"(, "translation": [1, 2, 3], "scale": [-2, 1, 1])")));
    expect_valid_frames(m, "mirrored");
    expect_outward_winding(m);
    // (1,0,0) scaled by -2 then moved to glTF (-1, 2, 3), which is Pelt's (-1, -3, 2).
    EXPECT_EQ(m.positions[1], glm::vec3(-1, -3, 2));
    const glm::vec3 dp_du = m.positions[1] - m.positions[0], dp_dv = m.positions[2] - m.positions[0];
    for (size_t i = 0; i < 3; ++i) {
        const glm::vec3 t(m.tangents[i]);
        const glm::vec3 b = m.tangents[i].w * glm::cross(m.normals[i], t);
        EXPECT_GT(glm::dot(t, glm::normalize(dp_du)), 0.999f);
        EXPECT_GT(glm::dot(b, glm::normalize(dp_dv)), 0.999f);
    }
}

TEST(MeshGltf, BadInputNamesTheCulprit) {
    const ScratchDir dir;
    const std::string missing = error_of([] { pelt::engine::load_gltf("/nonexistent/pelt/nothing.glb"); });
    EXPECT_NE(missing.find("nothing.glb"), std::string::npos) << missing;

    const fs::path broken = dir.write("broken.gltf", R"({"asset": {"version": "2.0"}, "meshes": [)");
    const std::string not_json = error_of([&] { pelt::engine::load_gltf(broken); });
    EXPECT_NE(not_json.find("broken.gltf"), std::string::npos) << not_json;

    const fs::path nan = dir.write("nan.gltf", triangle_gltf(kNanTriangle, ""));
    const std::string nan_error = error_of([&] { pelt::engine::load_gltf(nan); });
    EXPECT_NE(nan_error.find("nan.gltf"), std::string::npos) << nan_error;
    EXPECT_NE(nan_error.find("accessor 0"), std::string::npos) << nan_error;
    EXPECT_NE(nan_error.find("POSITION"), std::string::npos) << nan_error;
    EXPECT_NE(nan_error.find("NaN"), std::string::npos) << nan_error;

    const fs::path lines = dir.write("lines.gltf", triangle_gltf(kGoodTriangle, "", 1));
    const std::string mode_error = error_of([&] { pelt::engine::load_gltf(lines); });
    EXPECT_NE(mode_error.find("mesh 'tri' primitive 0"), std::string::npos) << mode_error;
    EXPECT_NE(mode_error.find("TRIANGLES"), std::string::npos) << mode_error;
}

} // namespace

namespace {

// uv_scale of the built-in torus: |dp/du| averages 2 pi R (the major circle; area weighting of the
// (R + r cos v) factor gives exactly 2 pi (R + r^2 / (2R))), |dp/dv| is 2 pi r everywhere.
TEST(MeshUvScale, TorusMatchesItsCircles) {
    const Mesh torus = pelt::engine::make_torus(1.0f, 0.4f, 96, 48);
    const glm::vec2 scale = pelt::engine::uv_scale(torus);
    const double pi = 3.14159265358979323846;
    EXPECT_NEAR(scale.x, 2.0 * pi * (1.0 + 0.4 * 0.4 / 2.0), 0.02);
    EXPECT_NEAR(scale.y, 2.0 * pi * 0.4, 0.01);
    Mesh flat = torus;
    for (glm::vec2& uv : flat.uvs) {
        uv = glm::vec2(0.0f);
    }
    EXPECT_EQ(pelt::engine::uv_scale(flat), glm::vec2(0.0f));
}

} // namespace
