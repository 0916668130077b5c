// The direct-light map (docs/bake.md "Direct-light map", docs/rendering.md "Direct-light map"): the bake's
// two backends against each other and against a homogeneous slab's closed form, and the renderer's lookup
// on the GPU against its CPU twin (a map linear in the square coordinate, which bilinear filtering
// reproduces exactly, on uniform fur: every pixel is albedo pi E T(w), w the light's direction in the fur
// volume of the test's stretched layout).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/direct_map.h"
#include "pelt/bake/stages.h"
#include "pelt/engine/direct_light.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/shell_renderer.h"
#include "support/half_texel.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

class DirectMapTest : public VulkanTest {};

bake::BakeConfig small_config(uint32_t map) {
    bake::BakeConfig config = bake::default_config();
    config.volume.size = {12, 10, 6};
    config.transfer.directions = 64;
    config.transfer.direct_map = map;
    config.hair.coats[0].count = 150;
    config.hair.coats[1].count = 20;
    return config;
}

TEST_F(DirectMapTest, BackendsAgreeFlatAndBent) {
    for (const float curvature : {0.0f, 0.3f}) {
        bake::BakeConfig config = small_config(8);
        config.transfer.curvature = curvature;
        const std::vector<float> density = bake::voxelize::run_cpu(config);
        const std::vector<float> gpu = bake::direct_map::run_gpu(ctx(), config, density);
        const std::vector<float> cpu = bake::direct_map::run_cpu(config, density);
        ASSERT_EQ(gpu.size(), config.voxel_count() * 64);
        ASSERT_EQ(cpu.size(), gpu.size());
        float worst = 0.0f;
        size_t between = 0; // values strictly inside (0, 1): the comparison is not only of clamps
        for (size_t i = 0; i < cpu.size(); ++i) {
            worst = std::max(worst, std::abs(gpu[i] - cpu[i]));
            between += cpu[i] > 0.01f && cpu[i] < 0.99f ? 1 : 0;
            ASSERT_TRUE(cpu[i] >= 0.0f && cpu[i] <= 1.0f) << "value " << i << " = " << cpu[i];
            ASSERT_EQ(bake::direct_map_round(cpu[i]), cpu[i]) << "value " << i << " is not a half float";
        }
        // The same walk in float on both; half rounding can split one float ulp into two half steps.
        EXPECT_LE(worst, 1e-3f) << "curvature " << curvature;
        EXPECT_GT(between, cpu.size() / 4) << "curvature " << curvature;
        std::printf(
            "[ measured ] direct map, curvature %.1f: GPU vs CPU worst %.2e, %zu of %zu inside (0, 1)\n",
            curvature, worst, between, cpu.size());
    }
}

TEST_F(DirectMapTest, HomogeneousSlabIsTheClosedForm) {
    // Density rho everywhere, flat slab, opaque below: T(w) = exp(-r rho (H - z) / w.z) from a voxel centre
    // at height z towards w above the horizon, 0 where it falls below min_transmittance.
    bake::BakeConfig config = small_config(6);
    config.transfer.skip_hidden = false;
    config.transfer.max_distance = 100.0f;
    const float rho = 0.05f;
    const std::vector<float> density(config.voxel_count(), rho);
    const std::vector<float> map = bake::direct_map::run_cpu(config, density);
    const std::vector<float> gpu = bake::direct_map::run_gpu(ctx(), config, density);
    const std::vector<glm::vec3> directions = bake::direct_map_directions(config);
    const auto [X, Y, Z] = config.volume.size;
    const float H = config.volume.height;
    for (uint32_t k = 0; k < Z; ++k) {
        const double z = (double(k) + 0.5) * H / Z;
        const size_t voxel = (size_t(k) * Y + 3) * X + 5;
        for (size_t n = 0; n < directions.size(); ++n) {
            ASSERT_GT(directions[n].z, 0.0f); // the flat map's cap is the upper hemisphere
            double expected = std::exp(-double(config.transfer.extinction) * rho * (H - z) / directions[n].z);
            if (expected < config.transfer.min_transmittance) {
                expected = 0.0;
            }
            // Half rounding (2^-11 relative) and float path sums.
            EXPECT_NEAR(map[voxel * directions.size() + n], expected, 1e-3 * expected + 1e-5)
                << "level " << k << " texel " << n;
            EXPECT_NEAR(gpu[voxel * directions.size() + n], expected, 1e-3 * expected + 1e-5)
                << "level " << k << " texel " << n;
        }
    }
}

TEST_F(DirectMapTest, BakeRunsTheStageOnlyWithAMap) {
    bake::BakeOptions options;
    options.context = &ctx();
    bake::BakeTimings timings;
    const bake::BakeResult without = bake::bake(small_config(0), options, &timings);
    EXPECT_FALSE(without.has_direct_map());
    EXPECT_FALSE(timings.direct_map.has_value());
    const bake::BakeResult with = bake::bake(small_config(4), options, &timings);
    ASSERT_TRUE(with.has_direct_map());
    EXPECT_TRUE(timings.direct_map.has_value());
    EXPECT_EQ(with.direct_map.size(), with.config.voxel_count() * 16);
    // The rest of the bake is the same bits.
    EXPECT_EQ(with.lobes, without.lobes);
    EXPECT_EQ(with.density, without.density);
}

// Uniform fur whose every voxel's map is linear in the square coordinate e: T = 0.45 + 0.3 e.x - 0.2 e.y.
bake::BakeResult linear_map_bake(uint32_t m) {
    bake::BakeResult bake =
        filled_bake({8, 8, 4}, 5, [](uint32_t, uint32_t, uint32_t, float& d, float* lobe) {
            d = 0.4f;
            lobe[0] = 4.0f;
            lobe[1] = 1.0f;
            lobe[4] = 1.0f; // band 1 along the normal; the map, not the lobes, lights the direct term
        });
    bake.config.transfer.direct_map = m;
    bake.direct_map.resize(bake.config.voxel_count() * m * m);
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        for (uint32_t n = 0; n < m * m; ++n) {
            const glm::vec2 e = 2.0f * (glm::vec2(float(n % m), float(n / m)) + 0.5f) / float(m) - 1.0f;
            bake.direct_map[v * m * m + n] = bake::direct_map_round(0.45f + 0.3f * e.x - 0.2f * e.y);
        }
    }
    return bake;
}

// The plane drawn headless at size x size, lit by `light` alone and shaded per fragment: the SH lighting
// less that light is nothing.
struct LitPlane {
    engine::Mesh plane = engine::make_plane();
    engine::MeshGpu mesh;
    engine::ShellRenderer renderer;
    engine::OffscreenTarget target;
    engine::Frame frame;

    LitPlane(const gpu::Context& ctx, uint32_t size, const engine::DirectionalSource& light)
        : mesh(ctx, plane), renderer(ctx, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT),
          target(ctx, size, size, VK_FORMAT_R16G16B16A16_SFLOAT) {
        frame.lighting = engine::directional_light(light.direction, light.radiance, 5);
        frame.direct_lights = {light};
        frame.fins = false;
        // The infinite slab the twin has: the light through the plane's sides is open_edges_test.cpp's.
        frame.open_edges = false;
    }
    std::vector<std::byte> render(const gpu::Context& ctx, const engine::FurAsset& fur,
                                  const engine::Frame& f) {
        return engine::render_to_image(ctx, renderer, target, mesh, fur, f);
    }
};

TEST_F(DirectMapTest, RendererReadsTheMapAsItsCpuTwin) {
    constexpr uint32_t kSize = 48;
    const engine::DirectionalSource light{glm::normalize(glm::vec3(0.4f, -0.3f, 0.85f)),
                                          glm::vec3(1.0f, 0.9f, 0.7f)};
    LitPlane lit(ctx(), kSize, light);
    const engine::Mesh& plane = lit.plane;
    engine::Frame& frame = lit.frame;
    frame.albedo = glm::vec3(0.6f, 0.5f, 0.4f);
    frame.shells = 8;
    frame.fur_length = 0.2f;
    frame.tiling = glm::vec2(2.0f);
    const glm::vec3 towards = glm::normalize(glm::vec3(0.2f, -0.4f, 0.9f));
    frame.view_projection = glm::scale(glm::mat4(1.0f), glm::vec3(1, -1, 1)) *
                            glm::orthoRH_ZO(-0.7f, 0.7f, -0.7f, 0.7f, 0.1f, 10.0f) *
                            glm::lookAt(4.0f * towards, glm::vec3(0.0f), glm::vec3(0.0f, 1.0f, 0.0f));
    const glm::vec3 n = glm::normalize(plane.normals[0]);
    const glm::vec3 t = glm::normalize(glm::vec3(plane.tangents[0]));
    const glm::mat3 tbn(t, plane.tangents[0].w * glm::cross(n, t), n);
    const glm::vec3 d = glm::transpose(tbn) * light.direction;
    for (const uint32_t m : {5u, 16u}) {
        const bake::BakeResult bake = linear_map_bake(m);
        const engine::FurAsset fur(ctx(), bake);
        ASSERT_TRUE(fur.has_direct_map());
        // The light in the volume's directions: the plane's layout stretches the fur (tile 1 in the world,
        // fur 0.2 long, against the bake's tile and height).
        const glm::vec2 stretch =
            engine::fur_anisotropy(engine::uv_scale(plane), frame.tiling, frame.fur_length,
                                   bake.config.volume.tile, bake.config.volume.height);
        EXPECT_GT(std::abs(stretch.x - 1.0f), 0.1f) << "the test's layout must stretch the fur";
        const glm::vec2 e = shader::direct_map_encode(shader::fur_volume_direction(d, stretch),
                                                      bake::direct_map_horizon(bake.config));
        const float expected_t = 0.45f + 0.3f * e.x - 0.2f * e.y;
        const glm::vec3 expected = frame.albedo * shader::PELT_PI * light.radiance * expected_t;
        const std::vector<std::byte> image = lit.render(ctx(), fur, frame);
        float worst = 0.0f;
        for (size_t i = 0; i < size_t(kSize) * kSize; ++i) {
            const glm::vec4 got = texel(image, i);
            for (int c = 0; c < 3; ++c) {
                worst = std::max(worst, std::abs(got[c] - expected[c]) / expected[c]);
            }
        }
        // Filtering weights of 8 sub-texel bits (lavapipe) on a map that changes 0.5 / M per texel, half
        // texels and the image's float16.
        EXPECT_LE(worst, 4e-3f) << "map " << m;
        std::printf("[ measured ] direct map %u: T = %.4f, worst relative difference %.2e\n", m, expected_t,
                    worst);
        // Off: the same fur through the refit instead, measurably different.
        engine::Frame fit = frame;
        fit.direct_map = false;
        const std::vector<std::byte> refit = lit.render(ctx(), fur, fit);
        EXPECT_GT(std::abs(texel(refit, kSize * kSize / 2).g - texel(image, kSize * kSize / 2).g),
                  0.02f * texel(image, kSize * kSize / 2).g);
    }
}

// The blend between voxels and the tile's wrap: every voxel's map holds one value v(i, j), varying sharply
// from voxel to voxel; the skin alone, seen from straight above, reads at each pixel's fur point the four
// voxels around it blended bilinearly, across the tile's edges too (tiling 2: the plane holds two tiles a
// side). The plane's point (x, y) has uv ((x + 1) / 2, (y + 1) / 2) (make_plane), the fur point uv x tiling.
TEST_F(DirectMapTest, SkinBlendsTheVoxelsAroundItsFurPointAcrossTheTile) {
    constexpr uint32_t kSize = 64;
    LitPlane lit(ctx(), kSize, {glm::normalize(glm::vec3(0.2f, 0.1f, 0.9f)), glm::vec3(1.0f)});
    engine::Frame& frame = lit.frame;
    frame.albedo = glm::vec3(0.5f);
    frame.shells = 0;
    frame.tiling = glm::vec2(2.0f);
    frame.view_projection =
        glm::scale(glm::mat4(1.0f), glm::vec3(1, -1, 1)) *
        glm::orthoRH_ZO(-1.0f, 1.0f, -1.0f, 1.0f, 0.1f, 10.0f) *
        glm::lookAt(glm::vec3(0.0f, 0.0f, 4.0f), glm::vec3(0.0f), glm::vec3(0.0f, 1.0f, 0.0f));
    bake::BakeResult bake = linear_map_bake(4);
    const auto [X, Y, Z] = bake.config.volume.size;
    const auto value = [&](int i, int j) {
        const int wrapped_i = (i % int(X) + int(X)) % int(X);
        const int wrapped_j = (j % int(Y) + int(Y)) % int(Y);
        return 0.2f + 0.15f * float((wrapped_i * 7 + wrapped_j * 3) % 5);
    };
    for (uint32_t k = 0; k < Z; ++k) {
        for (uint32_t j = 0; j < Y; ++j) {
            for (uint32_t i = 0; i < X; ++i) {
                float* map = bake.direct_map.data() + ((size_t(k) * Y + j) * X + i) * 16;
                std::fill(map, map + 16, bake::direct_map_round(value(int(i), int(j))));
            }
        }
    }
    const engine::FurAsset fur(ctx(), bake);
    const std::vector<std::byte> image = lit.render(ctx(), fur, frame);
    float worst = 0.0f;
    for (uint32_t py = 0; py < kSize; ++py) {
        for (uint32_t px = 0; px < kSize; ++px) {
            const glm::vec2 world(-1.0f + 2.0f * (float(px) + 0.5f) / kSize,
                                  1.0f - 2.0f * (float(py) + 0.5f) / kSize);
            const glm::vec2 fur_uv = (0.5f * world + 0.5f) * frame.tiling;
            const glm::vec2 s = fur_uv * glm::vec2(float(X), float(Y)) - 0.5f;
            const glm::vec2 base = glm::floor(s);
            const glm::vec2 f = s - base;
            const int i = int(base.x);
            const int j = int(base.y);
            const float t = (1 - f.y) * ((1 - f.x) * value(i, j) + f.x * value(i + 1, j)) +
                            f.y * ((1 - f.x) * value(i, j + 1) + f.x * value(i + 1, j + 1));
            const float expected = frame.albedo.g * shader::PELT_PI * t;
            worst = std::max(worst, std::abs(texel(image, size_t(py) * kSize + px).g - expected) / expected);
        }
    }
    // Float16 values in the texture and the image; the spatial weights are the shader's own floats.
    EXPECT_LE(worst, 3e-3f);
    std::printf(
        "[ measured ] direct map across voxels and the tile's edges: worst relative difference %.2e\n",
        worst);
}

TEST_F(DirectMapTest, LightBelowTheHorizonIsDark) {
    constexpr uint32_t kSize = 16;
    LitPlane lit(ctx(), kSize, {glm::normalize(glm::vec3(0.6f, 0.2f, -0.3f)), glm::vec3(1.0f)});
    engine::Frame& frame = lit.frame;
    frame.shells = 8;
    frame.fur_length = 0.2f;
    frame.view_projection =
        glm::scale(glm::mat4(1.0f), glm::vec3(1, -1, 1)) *
        glm::orthoRH_ZO(-0.7f, 0.7f, -0.7f, 0.7f, 0.1f, 10.0f) *
        glm::lookAt(glm::vec3(0.0f, 0.0f, 4.0f), glm::vec3(0.0f), glm::vec3(0.0f, 1.0f, 0.0f));
    const engine::FurAsset fur(ctx(), linear_map_bake(8));
    const std::vector<std::byte> image = lit.render(ctx(), fur, frame);
    for (size_t i = 0; i < size_t(kSize) * kSize; ++i) {
        EXPECT_EQ(texel(image, i).g, 0.0f) << "pixel " << i;
    }
}

} // namespace
} // namespace pelt::test
