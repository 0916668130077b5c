// The fins' edges (engine::fin_edges) and their selection's CPU twin (engine::silhouette_edges_cpu) on
// meshes whose topology is known, the fin's fade and path (shaders/common/fin_interface.h), and the
// shells' curved slab (shell_curved_path_ratio, shell_view_curvature in shaders/common/shell_interface.h)
// against the geometry they stand for (docs/rendering.md "Fins", "Curved slabs").
#include <cmath>
#include <random>
#include <set>
#include <string>

#include <glm/gtc/constants.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "pelt/engine/fins.h"
#include "pelt/engine/mesh.h"
#include "support/convex_slab.h"

namespace pelt::test {
namespace {

size_t welded_count(const engine::Mesh& mesh) {
    const std::vector<uint32_t> id = engine::welded_vertices(mesh);
    return std::set<uint32_t>(id.begin(), id.end()).size();
}

// The triangles of non-zero area and the total area.
struct Triangles {
    size_t with_area = 0;
    double area = 0.0;
};
Triangles triangles_of(const engine::Mesh& mesh) {
    Triangles t;
    for (size_t i = 0; i < mesh.indices.size(); i += 3) {
        const glm::dvec3 a = mesh.positions[mesh.indices[i]];
        const glm::dvec3 b = mesh.positions[mesh.indices[i + 1]];
        const glm::dvec3 c = mesh.positions[mesh.indices[i + 2]];
        const double area = 0.5 * glm::length(glm::cross(b - a, c - a));
        t.with_area += area > 0.0 ? 1 : 0;
        t.area += area;
    }
    return t;
}

// Sum over edges of width x length: the strips tile the surface once where every edge has its two
// triangles.
double strip_area(const engine::Mesh& mesh, const std::vector<engine::FinEdge>& edges) {
    double sum = 0.0;
    for (const engine::FinEdge& e : edges) {
        sum +=
            double(e.width) * glm::length(glm::dvec3(mesh.positions[e.b]) - glm::dvec3(mesh.positions[e.a]));
    }
    return sum;
}

TEST(FinEdges, ClosedMeshesHaveEveryEdgeOnceAndTheirStripsTileTheSurface) {
    // Euler: V - E + F = 2 - 2g (sphere g = 0, torus g = 1), V welded across the uv seams and the poles.
    for (const auto& [mesh, genus] : {std::pair{engine::make_sphere(1.0f, 16, 8), 0},
                                      std::pair{engine::make_torus(1.0f, 0.4f, 24, 12), 1}}) {
        const std::vector<engine::FinEdge> edges = engine::fin_edges(mesh, mesh.indices);
        const Triangles triangles = triangles_of(mesh);
        const size_t expected = welded_count(mesh) + triangles.with_area - size_t(2 - 2 * genus);
        EXPECT_EQ(edges.size(), expected) << "genus " << genus;
        for (const engine::FinEdge& e : edges) {
            ASSERT_GT(e.width, 0.0f);
        }
        EXPECT_NEAR(strip_area(mesh, edges), triangles.area, 1e-4 * triangles.area) << "genus " << genus;
    }
}

TEST(FinEdges, BoundaryGroomedAndMisWoundEdgesGetNoFin) {
    // The plane: a grid of s x s quads, two triangles each; only its interior edges get fins.
    constexpr uint32_t s = 4;
    const engine::Mesh plane = engine::make_plane(2.0f, s);
    const size_t all_edges = 2 * s * (s + 1) + s * s; // grid lines and one diagonal per quad
    EXPECT_EQ(engine::fin_edges(plane, plane.indices).size(), all_edges - 4 * s);

    // Groomed length 0 at both ends removes an edge; at one end only, it stays.
    engine::Mesh groomed = plane;
    groomed.groom.assign(groomed.positions.size(), glm::vec2(1.0f));
    const std::vector<engine::FinEdge> before = engine::fin_edges(groomed, groomed.indices);
    groomed.groom[before[0].a].x = 0.0f;
    EXPECT_EQ(engine::fin_edges(groomed, groomed.indices).size(), before.size());
    groomed.groom[before[0].b].x = 0.0f;
    const std::vector<engine::FinEdge> after = engine::fin_edges(groomed, groomed.indices);
    EXPECT_LT(after.size(), before.size());
    for (const engine::FinEdge& e : after) {
        EXPECT_FALSE(groomed.groom[e.a].x == 0.0f && groomed.groom[e.b].x == 0.0f);
    }

    // One triangle wound the other way: its interior edges lose their fins (no front to compare).
    engine::Mesh flipped = plane;
    const size_t t = 3 * (2 * (s + 1) + 1); // a triangle away from the border
    std::swap(flipped.indices[t + 1], flipped.indices[t + 2]);
    EXPECT_EQ(engine::fin_edges(flipped, flipped.indices).size(), all_edges - 4 * s - 3);

    EXPECT_THROW(engine::fin_edges(plane, std::vector<uint32_t>{0, 1}), Error);
    try {
        engine::fin_edges(plane, std::vector<uint32_t>{0, 1, 9999});
        ADD_FAILURE() << "an index out of range must throw";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("9999"), std::string::npos) << e.what();
    }
}

TEST(FinEdges, SilhouetteOfASphereLiesOnItsRim) {
    const engine::Mesh sphere = engine::make_sphere(1.0f, 32, 16);
    const std::vector<engine::FinEdge> edges = engine::fin_edges(sphere, sphere.indices);
    // An orthographic view along +x and a perspective eye on the +x axis: the rim is the great circle
    // x = 0, or the small circle x = 1 / 5 seen from (5, 0, 0), within the mesh's longest edge.
    float longest = 0.0f;
    for (const engine::FinEdge& e : edges) {
        longest = std::max(longest, glm::length(sphere.positions[e.b] - sphere.positions[e.a]));
    }
    for (const glm::vec4 eye : {glm::vec4(1, 0, 0, 0), glm::vec4(5, 0, 0, 1)}) {
        const std::vector<uint32_t> selected = engine::silhouette_edges_cpu(edges, sphere.positions, eye);
        const float rim = eye.w == 0.0f ? 0.0f : 1.0f / eye.x;
        EXPECT_GE(selected.size(), size_t(32));
        for (const uint32_t i : selected) {
            const float a = sphere.positions[edges[i].a].x;
            const float b = sphere.positions[edges[i].b].x;
            EXPECT_LT(std::abs(0.5f * (a + b) - rim), longest) << "edge " << i;
        }
    }
}

TEST(FinFade, RunsFromZeroAtTheSilhouettesEdgesToOneAtTheBisector) {
    const glm::vec3 edge(1, 0, 0);
    const float theta = 0.3f; // between the two faces' normals
    const glm::vec3 n1(0, -std::sin(theta / 2), std::cos(theta / 2));
    const glm::vec3 n2(0, std::sin(theta / 2), std::cos(theta / 2));
    // The view across the bisector (phi = 90 degrees): 1; any length, any part along the edge.
    EXPECT_NEAR(shader::fin_fade(n1, n2, edge, glm::vec3(0, 3, 0)), 1.0f, 1e-6f);
    EXPECT_NEAR(shader::fin_fade(n1, n2, edge, glm::vec3(5, 3, 0)), 1.0f, 1e-6f);
    // In a face's plane (the edge enters the silhouette): 0; halfway, 1 - |cos phi| / sin(theta / 2).
    const glm::vec3 in_plane = glm::cross(edge, n1);
    EXPECT_NEAR(shader::fin_fade(n1, n2, edge, in_plane), 0.0f, 1e-5f);
    const float phi =
        0.5f * (glm::half_pi<float>() +
                std::acos(std::abs(glm::dot(glm::normalize(n1 + n2), glm::normalize(in_plane)))));
    const glm::vec3 between(0, std::sin(phi), std::cos(phi));
    EXPECT_NEAR(shader::fin_fade(n1, n2, edge, between), 1.0f - std::cos(phi) / std::sin(theta / 2), 1e-5f);
    // Flat faces and a view along the edge weigh 0.
    EXPECT_EQ(shader::fin_fade(n1, n1, edge, glm::vec3(0, 1, 0)), 0.0f);
    EXPECT_EQ(shader::fin_fade(n1, n2, edge, glm::vec3(2, 0, 0)), 0.0f);
}

TEST(FinPath, StripWidthOverTheViewsCosineInTheVolumesMetric) {
    const glm::vec3 across(0, 1, 0);
    const glm::vec2 iso(1.0f);
    EXPECT_NEAR(shader::fin_path_ratio(glm::vec3(0, 2, 0), across, iso, 0.25f), 0.25f, 1e-6f);
    EXPECT_NEAR(shader::fin_path_ratio(glm::vec3(0, 3, 4), across, iso, 0.25f), 0.25f * 5.0f / 3.0f, 1e-6f);
    EXPECT_NEAR(shader::fin_path_ratio(glm::vec3(0, 1, 0), across, glm::vec2(1.0f, 2.0f), 0.25f), 0.5f,
                1e-6f);
    // Edge-on: capped at SHELL_MAX_PATH_RATIO strip widths.
    EXPECT_EQ(shader::fin_path_ratio(glm::vec3(1, 0, 0), across, iso, 0.25f),
              0.25f * shader::SHELL_MAX_PATH_RATIO);
    EXPECT_NEAR(shader::fin_medium_opacity(0.5f, 4.0f, 0.25f, 0.5f), 0.5f * (1.0f - std::exp(-0.5f)), 1e-6f);
}

TEST(CurvedSlab, PathMatchesTheGeometryOfTheBentSlab) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    double worst = 0.0;
    int climbing = 0;
    for (int i = 0; i < 2000; ++i) {
        const double radius = 1.5 + 400.0 * unit(rng) * unit(rng);
        const double c = 0.002 + 0.998 * unit(rng);
        const glm::vec3 view(float(std::sqrt(1.0 - c * c)), 0.0f, float(c));
        const double exact = convex_slab_path(radius, c);
        // A ray passing above the inner sphere, whose path is the chord 2 R c.
        climbing += radius * std::sqrt(1.0 - c * c) >= radius - 1.0 ? 1 : 0;
        const double expected = std::min(exact, double(shader::SHELL_MAX_PATH_RATIO));
        const double got = shader::shell_curved_path_ratio(view, glm::vec2(1.0f), float(1.0 / radius));
        worst = std::max(worst, std::abs(got - expected) / expected);
    }
    EXPECT_LT(worst, 1e-4);
    // Both kinds of ray, those that end on the skin and those that climb out again, were drawn.
    EXPECT_GT(climbing, 200);
    EXPECT_LT(climbing, 1800);
    // A grazing crossing counts at most 2 sqrt(2 R - 1) thicknesses, down and out again; a flat slab would
    // count the cap.
    const glm::vec3 grazing(1.0f, 0.0f, 1e-3f);
    EXPECT_LE(shader::shell_curved_path_ratio(grazing, glm::vec2(1.0f), 0.01f),
              2.0f * std::sqrt(199.0f) + 1e-3f);
    EXPECT_EQ(shader::shell_path_ratio(grazing, glm::vec2(1.0f)), shader::SHELL_MAX_PATH_RATIO);
    // Flat, below the flat limit either way, as tight as the slab or tighter either way, NaN: the flat
    // slab's path.
    const glm::vec3 oblique(3.0f, 0.0f, 4.0f);
    const glm::vec2 stretch(2.0f, 1.0f);
    for (const float k : {0.0f, 1e-13f, -1e-13f, 1.0f, 2.0f, -1.0f, -2.0f, NAN}) {
        EXPECT_EQ(shader::shell_curved_path_ratio(oblique, stretch, k),
                  shader::shell_path_ratio(oblique, stretch))
            << k;
    }
    // The metric along the view multiplies the bent path as it does the flat one.
    EXPECT_NEAR(shader::shell_curved_path_ratio(oblique, stretch, 1e-6f),
                shader::shell_path_ratio(oblique, stretch), 1e-4f);
}

// shell_far_crossing (docs/rendering.md "Far crossings"): a back face of a convex shell stands for a far
// crossing exactly where the ray, traced back from it, meets the slab's floor (its closest approach to the
// centre below radius - 1, by explicit geometry), and the two paths there agree (the far crossing's is the
// near one's mirror image); a concave or flat slab's ray always meets its floor.
TEST(CurvedSlab, FarCrossingWhereTheRayMeetsTheSlabsFloor) {
    std::mt19937 rng(13);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    int crossings = 0;
    int tested = 0;
    for (int i = 0; i < 2000; ++i) {
        const double radius = 1.5 + 400.0 * unit(rng) * unit(rng);
        const double c = 0.002 + 0.998 * unit(rng);
        const double closest = radius * std::sqrt(1.0 - c * c);
        // Leave out the rays within float rounding of grazing the floor.
        if (std::abs(closest - (radius - 1.0)) < 1e-4 * radius) {
            continue;
        }
        ++tested;
        const bool meets_floor = closest < radius - 1.0;
        crossings += meets_floor ? 1 : 0;
        EXPECT_EQ(shader::shell_far_crossing(float(1.0 / radius), float(c)), meets_floor)
            << radius << " " << c;
    }
    // Both kinds were drawn.
    EXPECT_GT(crossings, tested / 10);
    EXPECT_LT(crossings, tested - tested / 10);
    for (const float k : {0.0f, 1e-13f, -1e-13f, -0.01f, -0.5f, 1.0f, 2.0f, -2.0f}) {
        for (const float c : {0.001f, 0.3f, 1.0f}) {
            EXPECT_TRUE(shader::shell_far_crossing(k, c)) << k << " " << c;
        }
    }
}

// The concave side (the torus's hole, a character's armpit): the ray runs from the shell, the inner sphere,
// out to the next; never longer than sqrt(2 rho + 1) thicknesses, where the flat slab counts the cap.
TEST(CurvedSlab, ConcavePathMatchesTheGeometryOfTheHollowSlab) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    double worst = 0.0;
    for (int i = 0; i < 2000; ++i) {
        const double rho = 1.5 + 400.0 * unit(rng) * unit(rng);
        const double c = 0.002 + 0.998 * unit(rng);
        const glm::vec3 view(float(std::sqrt(1.0 - c * c)), 0.0f, float(c));
        const double expected = std::min(concave_slab_path(rho, c), double(shader::SHELL_MAX_PATH_RATIO));
        const double got = shader::shell_curved_path_ratio(view, glm::vec2(1.0f), float(-1.0 / rho));
        worst = std::max(worst, std::abs(got - expected) / expected);
    }
    EXPECT_LT(worst, 1e-4);
    // Nearly flat shells, where (rho + 1)^2 - rho^2 (1 - c^2) would cancel in float.
    for (const double rho : {1e4, 1e6, 1e9}) {
        for (const double c : {0.02, 0.3}) {
            const glm::vec3 view(float(std::sqrt(1.0 - c * c)), 0.0f, float(c));
            const double expected = concave_slab_path(rho, c);
            const double got = shader::shell_curved_path_ratio(view, glm::vec2(1.0f), float(-1.0 / rho));
            EXPECT_NEAR(got / expected, 1.0, 1e-5) << rho << " " << c;
        }
    }
    const glm::vec3 grazing(1.0f, 0.0f, 1e-3f);
    const float bound = std::sqrt(2.0f * 100.0f + 1.0f);
    EXPECT_LE(shader::shell_curved_path_ratio(grazing, glm::vec2(1.0f), -0.01f), bound + 1e-3f);
    EXPECT_GT(shader::shell_curved_path_ratio(grazing, glm::vec2(1.0f), -0.01f), 0.99f * bound);
    // Along the normal one thickness whatever the curvature; shorter than the flat slab's path otherwise.
    EXPECT_NEAR(shader::shell_curved_path_ratio(glm::vec3(0.0f, 0.0f, 2.0f), glm::vec2(1.0f), -0.5f), 1.0f,
                1e-6f);
    const glm::vec3 oblique(3.0f, 0.0f, 4.0f);
    EXPECT_LT(shader::shell_curved_path_ratio(oblique, glm::vec2(1.0f), -0.1f),
              shader::shell_path_ratio(oblique, glm::vec2(1.0f)));
    EXPECT_GT(shader::shell_curved_path_ratio(oblique, glm::vec2(1.0f), -0.1f), 1.0f);
}

TEST(CurvedSlab, ViewCurvatureOfASphereAndACylinder) {
    // A sphere of radius 2 at the point (0, 0, 2): screen axes along two tangent directions, the normal
    // moving by dp / 2 along each.
    const glm::vec3 n(0, 0, 1);
    const glm::vec3 dx(0.01f, 0.002f, 0.0f);
    const glm::vec3 dy(-0.003f, 0.008f, 0.0f);
    const glm::vec3 view(0.4f, 0.7f, 0.2f);
    EXPECT_NEAR(shader::shell_view_curvature(dx, dy, dx / 2.0f, dy / 2.0f, n, view), 0.5f, 1e-4f);
    // A cylinder of radius 0.5 about the y axis: curved along x (2), straight along y (0); the view
    // picks the direction.
    const glm::vec3 ex(0.01f, 0.0f, 0.0f);
    const glm::vec3 ey(0.0f, 0.01f, 0.0f);
    const glm::vec3 nx = ex / 0.5f;
    const glm::vec3 ny(0.0f);
    EXPECT_NEAR(shader::shell_view_curvature(ex, ey, nx, ny, n, glm::vec3(1, 0, 0.3f)), 2.0f, 1e-4f);
    EXPECT_NEAR(shader::shell_view_curvature(ex, ey, nx, ny, n, glm::vec3(0, 1, 0.3f)), 0.0f, 1e-5f);
    EXPECT_NEAR(shader::shell_view_curvature(ex, ey, nx, ny, n, glm::vec3(1, 1, 0)), 1.0f, 1e-4f);
    // Parallel screen axes, or a view along the normal: 0, flat.
    EXPECT_EQ(shader::shell_view_curvature(ex, ex, nx, nx, n, view), 0.0f);
    EXPECT_EQ(shader::shell_view_curvature(ex, ey, nx, ny, n, glm::vec3(0, 0, 2)), 0.0f);
}

} // namespace
} // namespace pelt::test
