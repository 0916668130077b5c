// The way from each vertex to the mesh's open boundary (engine::open_edge_distances) and the direct
// lights' transmittance through it (shaders/common/direct_light.h direct_edge_exit,
// direct_edge_transmittance; docs/rendering.md "Open edges").
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include "common/cxx.h"
#include "common/direct_light.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/direct_light.h"
#include "pelt/engine/mesh.h"

namespace {

using namespace pelt;

// The wall's side as a line: its outward normal in the plane z = 0 and offset, from its two ends.
struct Side {
    glm::vec2 outward;
    float offset;
};

Side side_of(const engine::Mesh& mesh, const std::array<uint32_t, 2>& wall) {
    const glm::vec3 a = mesh.positions[wall[0]];
    const glm::vec3 b = mesh.positions[wall[1]];
    const glm::vec3 n = glm::normalize(glm::cross(b - a, glm::vec3(0.0f, 0.0f, 1.0f)));
    return {glm::vec2(n), glm::dot(n, a)};
}

TEST(OpenEdges, ThePlanesWallsAreItsFourSides) {
    // The built-in plane: the square [-1, 1]^2 in z = 0, normal +z.
    const engine::Mesh plane = engine::make_plane(2.0f, 16);
    const engine::OpenEdges open = engine::open_edges(plane);
    ASSERT_EQ(open.walls.size(), 4u);
    ASSERT_EQ(open.nearest.size(), plane.positions.size());
    for (const auto& wall : open.walls) {
        // Each a whole side, its outward normal an axis, one unit from the centre.
        const Side side = side_of(plane, wall);
        EXPECT_NEAR(std::abs(side.outward.x) + std::abs(side.outward.y), 1.0f, 1e-6f);
        EXPECT_NEAR(side.offset, 1.0f, 1e-6f);
        EXPECT_NEAR(glm::length(plane.positions[wall[1]] - plane.positions[wall[0]]), 2.0f, 1e-6f);
    }
    for (size_t i = 0; i < plane.positions.size(); ++i) {
        const glm::vec2 p(plane.positions[i]);
        ASSERT_NE(open.nearest[i][0], engine::kNoWall) << "vertex " << i;
        ASSERT_NE(open.nearest[i][1], engine::kNoWall) << "vertex " << i;
        ASSERT_NE(open.nearest[i][0], open.nearest[i][1]) << "vertex " << i;
        // The first is a nearest side, the second the nearest of the other three.
        float distance[4];
        for (int w = 0; w < 4; ++w) {
            const Side side = side_of(plane, open.walls[size_t(w)]);
            distance[w] = side.offset - glm::dot(side.outward, p);
        }
        float sorted[4] = {distance[0], distance[1], distance[2], distance[3]};
        std::sort(sorted, sorted + 4);
        EXPECT_NEAR(distance[open.nearest[i][0]], sorted[0], 1e-6f) << "vertex " << i;
        EXPECT_NEAR(distance[open.nearest[i][1]], sorted[1], 1e-6f) << "vertex " << i;
    }
}

TEST(OpenEdges, ClosedMeshesHaveNone) {
    // The sphere's and the torus's uv seams and poles weld shut.
    EXPECT_TRUE(engine::open_edges(engine::make_builtin("sphere")).walls.empty());
    EXPECT_TRUE(engine::open_edges(engine::make_builtin("torus")).nearest.empty());
    EXPECT_TRUE(engine::open_edges(engine::Mesh{}).walls.empty());
}

TEST(OpenEdges, ADisconnectedPartReachesNoWall) {
    // The plane with a closed sphere beside it: the sphere's vertices reach no wall.
    engine::Mesh mesh = engine::make_plane(2.0f, 4);
    const engine::Mesh sphere = engine::make_sphere(0.5f, 8, 4);
    const uint32_t offset = uint32_t(mesh.positions.size());
    for (size_t i = 0; i < sphere.positions.size(); ++i) {
        mesh.positions.push_back(sphere.positions[i] + glm::vec3(5.0f, 0.0f, 0.0f));
        mesh.normals.push_back(sphere.normals[i]);
        mesh.tangents.push_back(sphere.tangents[i]);
        mesh.uvs.push_back(sphere.uvs[i]);
    }
    for (const uint32_t i : sphere.indices) {
        mesh.indices.push_back(i + offset);
    }
    const engine::OpenEdges open = engine::open_edges(mesh);
    ASSERT_EQ(open.nearest.size(), mesh.positions.size());
    for (size_t i = offset; i < mesh.positions.size(); ++i) {
        EXPECT_EQ(open.nearest[i][0], engine::kNoWall);
        EXPECT_EQ(open.nearest[i][1], engine::kNoWall);
    }
    EXPECT_EQ(open.walls.size(), 4u);
}

TEST(OpenEdges, AHexagonsWallsAreItsSides) {
    // A fan of six triangles: six walls, not straight with each other, each vertex's two the nearest.
    engine::Mesh mesh;
    mesh.positions.emplace_back(0.0f);
    for (int k = 0; k < 6; ++k) {
        const float angle = float(k) * std::numbers::pi_v<float> / 3.0f;
        const float c = std::cos(angle);
        const float s = std::sin(angle);
        mesh.positions.emplace_back(c, s, 0.0f);
    }
    for (uint32_t k = 0; k < 6; ++k) {
        mesh.indices.insert(mesh.indices.end(), {0u, 1u + k, 1u + (k + 1) % 6});
    }
    mesh.normals.assign(7, glm::vec3(0.0f, 0.0f, 1.0f));
    mesh.tangents.assign(7, glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
    mesh.uvs.assign(7, glm::vec2(0.0f));
    const engine::OpenEdges open = engine::open_edges(mesh);
    ASSERT_EQ(open.walls.size(), 6u);
    for (const auto& wall : open.walls) {
        // Counter-clockwise about +z: (b - a) x z points out, away from the centre.
        const Side side = side_of(mesh, wall);
        EXPECT_NEAR(side.offset, std::sqrt(0.75f), 1e-5f);
    }
    // A corner vertex: its two walls are the sides that meet there.
    for (uint32_t k = 1; k <= 6; ++k) {
        for (const uint32_t w : open.nearest[k]) {
            const auto& wall = open.walls[w];
            EXPECT_TRUE(wall[0] == k || wall[1] == k) << "vertex " << k;
        }
    }
}

TEST(OpenEdges, TheRayCrossesAWallFromInside) {
    using shader::shell_wall_crossing;
    using shader::shell_wall_outward;
    const glm::vec3 up(0.0f, 0.0f, 1.0f);
    // The wall x = 1 from y = -1 to 1 (counter-clockwise about +z seen from the inside at x < 1): outward +x.
    const glm::vec3 a(1.0f, -1.0f, 0.0f);
    const glm::vec3 b(1.0f, 1.0f, 0.0f);
    const glm::vec4 outward = shell_wall_outward(a, up, b, up);
    EXPECT_EQ(outward, glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
    EXPECT_EQ(shell_wall_outward(a, up, a, up), glm::vec4(0.0f));
    EXPECT_EQ(shell_wall_outward(a, up, b, -up), glm::vec4(0.0f));
    const glm::vec3 side = b - a;
    const glm::vec3 p(0.5f, 0.0f, 0.0f);
    // Straight out, half a unit; at 45 degrees in the plane and rising, the same x in more of g.
    EXPECT_NEAR(shell_wall_crossing(a, side, outward, p, glm::vec3(1.0f, 0.0f, 0.0f)), 0.5f, 1e-6f);
    EXPECT_NEAR(shell_wall_crossing(a, side, outward, p, glm::vec3(0.5f, 0.5f, 1.0f)), 1.0f, 1e-6f);
    // Heading in, along the wall, past its end, from outside, no wall.
    EXPECT_EQ(shell_wall_crossing(a, side, outward, p, glm::vec3(-1.0f, 0.0f, 0.0f)), -1.0f);
    EXPECT_EQ(shell_wall_crossing(a, side, outward, p, glm::vec3(0.0f, 1.0f, 0.0f)), -1.0f);
    EXPECT_EQ(shell_wall_crossing(a, side, outward, p, glm::vec3(0.2f, 1.0f, 0.0f)), -1.0f);
    EXPECT_EQ(shell_wall_crossing(a, side, outward, glm::vec3(1.5f, 0.0f, 0.0f), glm::vec3(1.0f, 0.0f, 0.0f)),
              -1.0f);
    EXPECT_EQ(shell_wall_crossing(a, side, glm::vec4(0.0f), p, glm::vec3(1.0f, 0.0f, 0.0f)), -1.0f);
    // The other way round, the wall faces -x: the point is outside it.
    EXPECT_EQ(shell_wall_crossing(b, -side, shell_wall_outward(b, up, a, up), p, glm::vec3(1.0f, 0.0f, 0.0f)),
              -1.0f);
}

TEST(OpenEdges, TheExitHeightFollowsTheRaysClimb) {
    using shader::direct_edge_exit;
    // 0.1 units of the ray to the wall, rising 0.5 per unit, fur 0.4 long, from height 0.25: it climbs 0.05,
    // an eighth of the fur.
    EXPECT_NEAR(direct_edge_exit(0.1f, 0.5f, 0.4f, 0.25f), 0.375f, 1e-6f);
    // On the wall: it leaves at once.
    EXPECT_EQ(direct_edge_exit(0.0f, 0.5f, 0.4f, 0.25f), 0.25f);
    // Through the top first, no wall, a light at or below the tangent plane, no fur.
    EXPECT_EQ(direct_edge_exit(1.0f, 0.5f, 0.4f, 0.25f), 1.0f);
    EXPECT_EQ(direct_edge_exit(-1.0f, 0.5f, 0.4f, 0.25f), 1.0f);
    EXPECT_EQ(direct_edge_exit(0.1f, 0.0f, 0.4f, 0.25f), 1.0f);
    EXPECT_EQ(direct_edge_exit(0.1f, -0.5f, 0.4f, 0.25f), 1.0f);
    EXPECT_EQ(direct_edge_exit(0.1f, 0.5f, 0.0f, 0.25f), 1.0f);
    EXPECT_EQ(direct_edge_exit(FLT_MAX, 0.5f, 0.4f, 0.25f), 1.0f);
}

TEST(OpenEdges, TheTransmittanceCountsTheColumnCrossed) {
    using shader::direct_edge_transmittance;
    // Half the depth above z0 crossed: the square root.
    EXPECT_NEAR(direct_edge_transmittance(0.04f, 0.2f, 0.6f), 0.2f, 1e-6f);
    // All of it, none of it, no fur above.
    EXPECT_EQ(direct_edge_transmittance(0.04f, 0.2f, 1.0f), 0.04f);
    EXPECT_EQ(direct_edge_transmittance(0.04f, 0.2f, 0.2f), 1.0f);
    EXPECT_EQ(direct_edge_transmittance(0.0f, 0.2f, 0.2f), 1.0f);
    EXPECT_EQ(direct_edge_transmittance(0.0f, 0.2f, 0.6f), 0.0f);
    EXPECT_EQ(direct_edge_transmittance(0.7f, 1.0f, 1.0f), 0.7f);
}

TEST(OpenEdges, TheColumnIsTheMeanDepthBelowEachLevel) {
    bake::BakeResult bake;
    bake.config.volume.size = {2, 1, 3};
    // Level sums 1, 0, 3: C = 0, 1/4, 1/4, 1.
    bake.density = {0.25f, 0.75f, 0.0f, 0.0f, 1.0f, 2.0f};
    const std::vector<glm::vec2> column = engine::fur_column(bake);
    ASSERT_EQ(column.size(), 3u);
    EXPECT_EQ(column[0], glm::vec2(0.0f, 0.25f));
    EXPECT_EQ(column[1], glm::vec2(0.25f, 0.25f));
    EXPECT_EQ(column[2], glm::vec2(0.25f, 1.0f));
    bake.density.assign(6, 0.0f);
    EXPECT_EQ(engine::fur_column(bake)[2], glm::vec2(0.0f));
    bake.density.pop_back();
    EXPECT_THROW(engine::fur_column(bake), Error);
}

} // namespace
