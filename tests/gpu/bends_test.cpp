// The fur's bends (docs/rendering.md "Bends"): engine::FurAsset refuses bakes that are not one fur at
// ascending curvatures, and the shell renderer draws a fur of two bends as the blend of each bend drawn
// alone, weighted by fur_bend_weight at the mesh's vertex curvature: the first bend alone below its
// curvature, the second alone above its, and between them the mix at the interpolated weight. The bakes
// are made by hand (their lobes, direct-light maps and curvatures differ; the density is one), drawn with the
// sun shaded per fragment through the map and through the refit, so that every texture of the second bend
// is read.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/direct_map.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "support/half_texel.h"
#include "support/scratch_dir.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

class BendsTest : public VulkanTest {};

constexpr uint32_t kMap = 4;

// One bend of a small fur: uniform density 0.5, lobes and a direct-light map that depend on `light` (so
// the bends differ by more than their curvature), baked "at" `curvature`.
bake::BakeResult bend(float curvature, float light) {
    bake::BakeResult bake =
        filled_bake({8, 8, 4}, 5, [&](uint32_t, uint32_t, uint32_t k, float& d, float* lobe) {
            d = 0.5f;
            lobe[0] = light * (2.0f + 0.5f * float(k));
            for (int l = 1; l < 5; ++l) {
                float* band = lobe + 1 + 4 * (l - 1);
                band[0] = light / float(l + 1);
                const glm::vec3 axis = glm::normalize(glm::vec3(0.3f * float(l) * light, -0.2f, 1.0f));
                band[1] = axis.x;
                band[2] = axis.y;
                band[3] = axis.z;
            }
        });
    bake.config.transfer.curvature = curvature;
    bake.config.transfer.direct_map = kMap;
    bake.direct_map.resize(bake.config.voxel_count() * kMap * kMap);
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        for (uint32_t n = 0; n < kMap * kMap; ++n) {
            bake.direct_map[v * kMap * kMap + n] =
                bake::direct_map_round(std::min(1.0f, light * (0.3f + 0.05f * float(n % kMap))));
        }
    }
    return bake;
}

TEST_F(BendsTest, AssetRefusesBakesThatAreNotOneFurAtAscendingCurvatures) {
    const std::vector<bake::BakeResult> two{bend(0.05f, 0.6f), bend(0.2f, 1.0f)};
    const engine::FurAsset fur(ctx(), two);
    EXPECT_EQ(fur.bend_count(), 2u);
    EXPECT_EQ(fur.bend_curvature(0), 0.05f);
    EXPECT_EQ(fur.bend_curvature(1), 0.2f);
    EXPECT_NE(fur.direct_map_horizon(0), fur.direct_map_horizon(1)); // the horizon follows the bend
    const engine::FurAsset one(ctx(), two[0]);
    EXPECT_EQ(one.bend_count(), 1u);
    EXPECT_GT(fur.texture_bytes(), one.texture_bytes());
    EXPECT_EQ(fur.direct_map_bytes(), 2 * one.direct_map_bytes());
    EXPECT_NE(error_of([&] { (void)fur.density(2); }).find("bend 2 of 2"), std::string::npos);

    const auto refused = [&](std::vector<bake::BakeResult> bends) {
        return error_of([&] { engine::FurAsset(ctx(), bends); });
    };
    EXPECT_NE(refused({}).find("expected 1 to 2 bends, got 0"), std::string::npos);
    EXPECT_NE(refused({two[0], two[1], bend(0.3f, 1.0f)}).find("got 3"), std::string::npos);
    EXPECT_NE(refused({two[1], two[0]}).find("bend 1 has transfer.curvature"), std::string::npos);
    EXPECT_NE(refused({two[0], two[0]}).find("must ascend"), std::string::npos);
    bake::BakeResult other = two[1];
    other.config.transfer.extinction *= 2.0f;
    EXPECT_NE(refused({two[0], other}).find("differs from bend 0's in more than transfer.curvature"),
              std::string::npos);
    other = two[1];
    other.density[3] = 0.25f;
    EXPECT_NE(refused({two[0], other}).find("bend 1's density differs"), std::string::npos);
}

// The sphere seen from +x through an orthographic window on its equator, where every vertex's mean
// curvature (engine::fur_vertex_curvatures, what the renderer blends by) is 1 / R within 1%
// (MeshCurvature.VertexCurvatureOfKnownShapes), fur L = 0.1 long: k = 0.1.
struct EquatorView {
    engine::Mesh sphere = engine::make_sphere(1.0f);
    engine::MeshGpu mesh;
    engine::ShellRenderer renderer;
    engine::OffscreenTarget target;
    engine::Frame frame;
    static constexpr uint32_t kSize = 40;
    static constexpr float kLength = 0.1f;

    explicit EquatorView(const gpu::Context& ctx)
        : mesh(ctx, sphere), renderer(ctx, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT),
          target(ctx, kSize, kSize, VK_FORMAT_R16G16B16A16_SFLOAT) {
        frame.view_projection = glm::scale(glm::mat4(1.0f), glm::vec3(1, -1, 1)) *
                                glm::orthoRH_ZO(-0.5f, 0.5f, -0.5f, 0.5f, 0.1f, 10.0f) *
                                glm::lookAt(glm::vec3(4.0f, 0.0f, 0.0f), glm::vec3(0.0f), glm::vec3(0, 0, 1));
        frame.lighting = engine::default_lighting(5);
        frame.direct_lights = {engine::DirectionalSource{glm::normalize(glm::vec3(0.8f, -0.3f, 0.5f)),
                                                         glm::vec3(1.0f, 0.9f, 0.8f)}};
        frame.shells = 8;
        frame.fur_length = kLength;
        frame.tiling = glm::vec2(8.0f, 4.0f);
    }
    std::vector<std::byte> render(const gpu::Context& ctx, const engine::FurAsset& fur) {
        return engine::render_to_image(ctx, renderer, target, mesh, fur, frame);
    }
};

TEST_F(BendsTest, RendererBlendsTheBendsByTheMeshsCurvature) {
    EquatorView view(ctx());
    const size_t pixels = size_t(EquatorView::kSize) * EquatorView::kSize;
    // The window's vertices: their k = L H, whose spread bounds the blend's weights.
    float k_min = 1e9f;
    float k_max = -1e9f;
    const std::vector<float> h = engine::fur_vertex_curvatures(view.sphere);
    for (size_t i = 0; i < h.size(); ++i) {
        const glm::vec3 p = view.sphere.positions[i];
        if (p.x > 0.0f && std::abs(p.y) < 0.7f && std::abs(p.z) < 0.7f) {
            k_min = std::min(k_min, EquatorView::kLength * h[i]);
            k_max = std::max(k_max, EquatorView::kLength * h[i]);
        }
    }
    ASSERT_GT(k_min, 0.099f);
    ASSERT_LT(k_max, 0.101f);
    for (const bool map : {true, false}) {
        view.frame.direct_map = map;
        SCOPED_TRACE(map ? "the sun through the map" : "the sun through the refit");
        // Each bend alone, at the curvatures the two-bend furs below give them.
        const std::vector<std::byte> low = view.render(ctx(), engine::FurAsset(ctx(), bend(0.05f, 0.6f)));
        const std::vector<std::byte> high = view.render(ctx(), engine::FurAsset(ctx(), bend(0.15f, 1.0f)));
        double differ = 0.0;
        double lit = 0.0;
        for (size_t i = 0; i < pixels; ++i) {
            differ += std::abs(texel(high, i).g - texel(low, i).g);
            lit += texel(low, i).g;
        }
        ASSERT_GT(differ, 0.2 * lit) << "the bends must draw differently";
        // Both bends above the fur's curvature, then both below it: one bend's image, bit for bit.
        const std::vector<bake::BakeResult> above{bend(0.15f, 0.6f), bend(0.3f, 1.0f)};
        const std::vector<bake::BakeResult> below{bend(0.02f, 0.6f), bend(0.05f, 1.0f)};
        const std::vector<std::byte> first = view.render(ctx(), engine::FurAsset(ctx(), above));
        const std::vector<std::byte> second = view.render(ctx(), engine::FurAsset(ctx(), below));
        EXPECT_TRUE(first == view.render(ctx(), engine::FurAsset(ctx(), bend(0.15f, 0.6f))))
            << "bends above the curvature: the first bend's image";
        EXPECT_TRUE(second == view.render(ctx(), engine::FurAsset(ctx(), bend(0.05f, 1.0f))))
            << "bends below the curvature: the second bend's image";
        // Between them: the mix at w = (k - 0.05) / 0.1, about 1/2, within what the vertices' spread of k and
        // the three images' float16 rounding allow.
        const std::vector<bake::BakeResult> between{bend(0.05f, 0.6f), bend(0.15f, 1.0f)};
        const std::vector<std::byte> blend = view.render(ctx(), engine::FurAsset(ctx(), between));
        const float w_min = shader::fur_bend_weight(k_min, 0.05f, 0.15f);
        const float w_max = shader::fur_bend_weight(k_max, 0.05f, 0.15f);
        float worst = 0.0f;
        size_t covered = 0;
        for (size_t i = 0; i < pixels; ++i) {
            const glm::vec4 a = texel(low, i);
            const glm::vec4 b = texel(high, i);
            const glm::vec4 got = texel(blend, i);
            covered += a.a > 0.5f ? 1 : 0;
            for (int c = 0; c < 4; ++c) {
                const float expected = a[c] + 0.5f * (w_min + w_max) * (b[c] - a[c]);
                const float allowed = 0.5f * (w_max - w_min) * std::abs(b[c] - a[c]) +
                                      2e-3f * std::max(std::abs(expected), 0.05f);
                worst = std::max(worst, std::abs(got[c] - expected) / allowed);
            }
        }
        EXPECT_GT(covered, pixels / 2);
        EXPECT_LE(worst, 1.0f) << "w in [" << w_min << ", " << w_max << "]";
    }
}

} // namespace
} // namespace pelt::test
