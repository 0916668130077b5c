// The open edges (docs/rendering.md "Open edges"): on a mesh with a boundary the direct lights enter the fur
// through its side. The plane's skin seen from above, lit by one sun and nothing else, against its CPU twin
// (the walls' crossing, the exit height and the column's fraction of shaders/common/direct_light.h and
// shell_interface.h, the column of engine::fur_column): by the wall the sun's transmittance T0 becomes
// T0^f, f the part of the column above the skin's level the ray crosses before it leaves, and away from it
// T0, as without the open edges; the sun from the other side lights the other wall, and a skinned pose
// carries the walls. A closed mesh draws the same image either way.
#include <array>
#include <cmath>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/direct_map.h"
#include "pelt/engine/direct_light.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "support/half_texel.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

class OpenEdgesTest : public VulkanTest {};

constexpr uint32_t kMap = 4;
constexpr uint32_t kLevels = 4;
constexpr float kT0 = 0.25f; // the map's transmittance towards every direction

// A fur whose levels hold densities 0.1, 0.2, 0.3, 0.4 (its column C: 0, 0.1, 0.3, 0.6, 1 at the levels'
// bounds) and whose direct-light map reads kT0 everywhere.
bake::BakeResult layered_fur() {
    bake::BakeResult bake =
        filled_bake({8, 8, kLevels}, 3, [](uint32_t, uint32_t, uint32_t k, float& d, float* lobe) {
            d = 0.1f * float(k + 1);
            lobe[0] = 1.0f;
        });
    bake.config.transfer.direct_map = kMap;
    bake.direct_map.assign(bake.config.voxel_count() * kMap * kMap, bake::direct_map_round(kT0));
    return bake;
}

struct TopView {
    engine::ShellRenderer renderer;
    engine::OffscreenTarget target;
    engine::Frame frame;
    static constexpr uint32_t kSize = 128;
    static constexpr float kLength = 0.2f;

    explicit TopView(const gpu::Context& ctx)
        : renderer(ctx, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT),
          target(ctx, kSize, kSize, VK_FORMAT_R16G16B16A16_SFLOAT) {
        // The square [-1, 1]^2 fills the target, +x to the right: pixel i's centre at x = -1 + (i + 1/2) 2 /
        // n.
        frame.view_projection = glm::scale(glm::mat4(1.0f), glm::vec3(1, -1, 1)) *
                                glm::orthoRH_ZO(-1.0f, 1.0f, -1.0f, 1.0f, 0.1f, 10.0f) *
                                glm::lookAt(glm::vec3(0.0f, 0.0f, 4.0f), glm::vec3(0.0f), glm::vec3(0, 1, 0));
        frame.shells = 0; // the skin alone, lit by level 0
        frame.fur_length = kLength;
        frame.tiling = glm::vec2(2.0f);
    }
    // Lit by the sun towards `sun` alone: its SH is the whole lighting, which the direct lights take out.
    std::vector<std::byte> render(const gpu::Context& ctx, const engine::MeshGpu& mesh,
                                  const engine::FurAsset& fur, glm::vec3 sun, bool open) {
        const engine::DirectionalSource light{glm::normalize(sun), glm::vec3(1.0f)};
        frame.lighting = engine::directional_light(light.direction, light.radiance, fur.bands());
        frame.direct_lights = {light};
        frame.open_edges = open;
        return engine::render_to_image(ctx, renderer, target, mesh, fur, frame);
    }
};

// The CPU twin: the ratio of the skin's light with the open edges to without at the base point x on the row
// y = 0 of the plane, the sun towards (sx, 0, 1) normalised, sx = -1 or +1.
float expected_ratio(const bake::BakeResult& bake, float x, float sx) {
    const std::vector<glm::vec2> column = engine::fur_column(bake);
    const glm::vec3 g = glm::normalize(glm::vec3(sx, 0.0f, 1.0f));
    const glm::vec3 up(0.0f, 0.0f, 1.0f);
    // The wall x = sx: counter-clockwise about +z seen from inside.
    const glm::vec3 a(sx, -sx, 0.0f);
    const glm::vec3 b(sx, sx, 0.0f);
    const float s = shader::shell_wall_crossing(a, b - a, shader::shell_wall_outward(a, up, b, up),
                                                glm::vec3(x, 0.0f, 0.0f), g);
    const float z0 = 0.5f / float(kLevels);
    const float exit = shader::direct_edge_exit(s, glm::dot(g, up), TopView::kLength, z0);
    if (!(exit < 1.0f)) {
        return 1.0f;
    }
    const float k = std::min(std::floor(exit * float(kLevels)), float(kLevels - 1));
    const float c0 = 0.5f * (column[0].x + column[0].y);
    const float ce = glm::mix(column[size_t(k)].x, column[size_t(k)].y, exit * float(kLevels) - k);
    return shader::direct_edge_transmittance(kT0, c0, ce) / kT0;
}

TEST_F(OpenEdgesTest, TheSunEntersThePlanesSideAsItsTwinHasIt) {
    const bake::BakeResult bake = layered_fur();
    const engine::FurAsset fur(ctx(), bake);
    const engine::MeshGpu plane(ctx(), engine::make_plane(2.0f, 8));
    ASSERT_TRUE(plane.open_edges());
    TopView view(ctx());
    constexpr uint32_t n = TopView::kSize;
    for (const float sx : {-1.0f, 1.0f}) {
        const glm::vec3 sun(sx, 0.0f, 1.0f);
        const std::vector<std::byte> open = view.render(ctx(), plane, fur, sun, true);
        const std::vector<std::byte> closed = view.render(ctx(), plane, fur, sun, false);
        const float base = texel(closed, size_t(n / 2) * n + n / 2).g;
        ASSERT_GT(base, 0.0f);
        uint32_t lit = 0;
        for (uint32_t i = 0; i < n; ++i) {
            const float x = -1.0f + (float(i) + 0.5f) * 2.0f / float(n);
            const float expected = expected_ratio(bake, x, sx);
            lit += expected > 1.0f ? 1 : 0;
            // Without the open edges every pixel of the row reads T0's light; with them, the twin's ratio
            // to it (float16 rounding of both).
            const size_t centre_row = size_t(n / 2) * n + i;
            EXPECT_NEAR(texel(closed, centre_row).g, base, 1e-3f * base) << "sun " << sx << ", pixel " << i;
            EXPECT_NEAR(texel(open, centre_row).g / base, expected, 2e-3f * expected)
                << "sun " << sx << ", pixel " << i;
        }
        // The strip the sun reaches through the side: a climb of (1 - z0) L over a unit of the way out, 0.175
        // of the plane's 2, about 11 pixels.
        EXPECT_GE(lit, 10u) << "sun " << sx;
        EXPECT_LE(lit, 12u) << "sun " << sx;
    }
}

TEST_F(OpenEdgesTest, TheWallsFollowASkinnedPose) {
    // The plane bound to one joint, posed turned a quarter about +z, against the unskinned plane turned by
    // its model matrix: the same image, the strip lit through the side on the side the sun is on in the
    // pose (walls read from the rest pose would light the side that faced the sun before the turn).
    engine::Mesh bound = engine::make_plane(2.0f, 8);
    bound.joints.assign(bound.positions.size(), {});
    std::array<float, engine::kMaxInfluences> one{};
    one[0] = 1.0f;
    bound.weights.assign(bound.positions.size(), one);
    const std::vector<glm::mat4> rest{glm::mat4(1.0f)};
    engine::MeshGpu skinned(ctx(), bound, rest);
    // x to y, y to -x.
    const glm::mat4 turn(glm::vec4(0, 1, 0, 0), glm::vec4(-1, 0, 0, 0), glm::vec4(0, 0, 1, 0),
                         glm::vec4(0, 0, 0, 1));
    const std::vector<glm::mat4> pose{turn};
    engine::Skinner skinner(ctx());
    ctx().submit_and_wait([&](VkCommandBuffer cmd) { skinner.record(cmd, skinned, pose); });
    const engine::MeshGpu rigid(ctx(), engine::make_plane(2.0f, 8));
    const bake::BakeResult bake = layered_fur();
    const engine::FurAsset fur(ctx(), bake);
    TopView view(ctx());
    const glm::vec3 sun(-1.0f, 0.0f, 1.0f);
    const std::vector<std::byte> posed = view.render(ctx(), skinned, fur, sun, true);
    const std::vector<std::byte> closed = view.render(ctx(), skinned, fur, sun, false);
    view.frame.model = turn;
    const std::vector<std::byte> turned = view.render(ctx(), rigid, fur, sun, true);
    constexpr uint32_t n = TopView::kSize;
    uint32_t lit = 0;
    for (uint32_t i = 0; i < n; ++i) {
        const size_t centre_row = size_t(n / 2) * n + i;
        const float got = texel(posed, centre_row).g;
        EXPECT_NEAR(got, texel(turned, centre_row).g, 2e-3f * got) << "pixel " << i;
        // The twin's ratio along world x: the posed plane's side x = -1 faces the sun.
        const float x = -1.0f + (float(i) + 0.5f) * 2.0f / float(n);
        const float expected = expected_ratio(bake, x, -1.0f);
        EXPECT_NEAR(got / texel(closed, centre_row).g, expected, 2e-3f * expected) << "pixel " << i;
        lit += expected > 1.0f ? 1 : 0;
    }
    EXPECT_GE(lit, 10u);
}

TEST_F(OpenEdgesTest, TheHighlightsShadowEntersTooAndNothingElseChanges) {
    // The shells with the fibres' highlight of one light and no direct lights: by the wall the light faces
    // the highlight is brighter with the open edges (its shadow taken through the side), and beyond the ray's
    // reach, x > -1 + (1 - z0) L for a light at 45 degrees, every pixel is the same bit for bit.
    // Hairs leaning along +x, (0.8, 0, 0.6), so that the light at 45 degrees from -x and the view from
    // above lie on the fibre's mirror cone's lit side.
    bake::BakeResult bake = layered_fur();
    bake.direction.clear();
    for (uint64_t v = 0; v < bake.config.voxel_count(); ++v) {
        bake.direction.insert(bake.direction.end(), {0.8f, 0.0f});
    }
    const engine::FurAsset fur(ctx(), bake);
    const engine::MeshGpu plane(ctx(), engine::make_plane(2.0f, 8));
    TopView view(ctx());
    view.frame.shells = 8;
    const engine::DirectionalSource light{glm::normalize(glm::vec3(-1.0f, 0.0f, 1.0f)), glm::vec3(1.0f)};
    view.frame.lighting = engine::directional_light(light.direction, light.radiance, fur.bands());
    view.frame.highlight.strength = 1.0f;
    view.frame.highlight.lights = {light};
    const auto draw = [&](bool open) {
        view.frame.open_edges = open;
        return engine::render_to_image(ctx(), view.renderer, view.target, plane, fur, view.frame);
    };
    const std::vector<std::byte> open = draw(true);
    const std::vector<std::byte> closed = draw(false);
    constexpr uint32_t n = TopView::kSize;
    const float reach = -1.0f + TopView::kLength;
    uint32_t brighter = 0;
    for (uint32_t j = 0; j < n; ++j) {
        for (uint32_t i = 0; i < n; ++i) {
            const size_t p = size_t(j) * n + i;
            const float x = -1.0f + (float(i) + 0.5f) * 2.0f / float(n);
            if (x > reach) {
                ASSERT_EQ(texel(open, p), texel(closed, p)) << "pixel " << i << ", " << j;
            } else {
                EXPECT_GE(texel(open, p).g, texel(closed, p).g) << "pixel " << i << ", " << j;
                brighter += texel(open, p).g > texel(closed, p).g ? 1 : 0;
            }
        }
    }
    EXPECT_GT(brighter, n * 4) << "the highlight by the wall";
}

TEST_F(OpenEdgesTest, AClosedMeshDrawsTheSameEitherWay) {
    const engine::FurAsset fur(ctx(), layered_fur());
    const engine::MeshGpu sphere(ctx(), engine::make_sphere(1.0f));
    ASSERT_FALSE(sphere.open_edges());
    TopView view(ctx());
    view.frame.shells = 4;
    const glm::vec3 sun(-1.0f, 0.2f, 1.0f);
    EXPECT_EQ(view.render(ctx(), sphere, fur, sun, true), view.render(ctx(), sphere, fur, sun, false));
}

} // namespace
} // namespace pelt::test
