// The band table (shaders/render/band_table.comp, docs/rendering.md "Per-fragment cost"): the GPU table
// read back equals its CPU twin band_table_cpu to float rounding; it follows the lighting when the
// lighting changes; and its bilinear lookup approximates the exact band evaluation to a small error
// (measured here and in docs/rendering.md).
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <cstring>
#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/image.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kBands = 5;

bake::BakeResult tiny_bake() {
    bake::BakeConfig config = bake::default_config();
    config.volume.size = {4, 4, 2};
    config.transfer.bands = kBands;
    config.transfer.directions = 32;
    config.zh.candidates = 32;
    return bake::bake(config, {.backend = bake::Backend::cpu});
}

engine::ShLighting lighting_from(glm::vec3 direction) {
    engine::ShLighting l = engine::directional_light(direction, glm::vec3(1.0f, 0.6f, 0.3f), kBands);
    engine::accumulate(l, engine::project_environment_cpu(engine::builtin_sky(64), kBands));
    return l;
}

// The table's texels (RGBA32F, layer-major), the first kBands - 1 layers.
std::vector<glm::vec4> read_table(const gpu::Context& ctx, engine::ShellRenderer& renderer) {
    gpu::Image& table = renderer.band_table();
    std::vector<std::byte> bytes(table.byte_size());
    gpu::read_image(ctx, table, bytes);
    const size_t texels = size_t(kBands - 1) * shader::SHELL_TABLE_SIZE * shader::SHELL_TABLE_SIZE;
    std::vector<glm::vec4> out(texels);
    std::memcpy(out.data(), bytes.data(), texels * sizeof(glm::vec4));
    return out;
}

class BandTableTest : public VulkanTest {};

TEST_F(BandTableTest, GpuTableMatchesItsCpuTwinAndFollowsTheLighting) {
    const engine::FurAsset fur(ctx(), tiny_bake());
    const engine::Mesh plane = engine::make_plane();
    const engine::MeshGpu mesh(ctx(), plane);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), 32, 24, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame;
    frame.view_projection =
        engine::orbit_view_projection(mesh.bounds_min(), mesh.bounds_max(), 32.0f / 24.0f);
    frame.evaluation = engine::ShellEvaluation::table;
    for (const glm::vec3 direction : {glm::vec3(0.3f, -0.4f, 0.8f), glm::vec3(-0.9f, 0.2f, -0.1f)}) {
        frame.lighting = lighting_from(direction);
        engine::render_offscreen(ctx(), renderer, target, mesh, fur, frame);
        const std::vector<glm::vec4> gpu = read_table(ctx(), renderer);
        const std::vector<glm::vec4> cpu = engine::band_table_cpu(frame.lighting, kBands);
        ASSERT_EQ(gpu.size(), cpu.size());
        float worst = 0.0f;
        for (size_t t = 0; t < cpu.size(); ++t) {
            for (int c = 0; c < 3; ++c) {
                // Float rounding of the same polynomials (the GPU may contract into FMAs).
                worst = std::max(worst, std::abs(gpu[t][c] - cpu[t][c]) / (std::abs(cpu[t][c]) + 1e-3f));
            }
        }
        EXPECT_LT(worst, 1.0f / 1024.0f)
            << "light from " << direction.x << "," << direction.y << "," << direction.z;
    }
}

// Bilinear interpolation of the CPU table at random directions against the exact band evaluation,
// relative to the lighting's band magnitude |L_l| sqrt((2l + 1) / 4 pi) (the band's largest value).
TEST(BandTable, BilinearLookupErrorIsSmall) {
    const engine::ShLighting lighting = lighting_from(glm::vec3(0.3f, -0.4f, 0.8f));
    const std::vector<glm::vec4> table = engine::band_table_cpu(lighting, kBands);
    const int size = shader::SHELL_TABLE_SIZE;
    std::mt19937 rng(7);
    std::normal_distribution<float> normal;
    glm::vec3 coefficients[shader::SH_MAX_COEFFS] = {};
    for (size_t i = 0; i < lighting.coefficients.size(); ++i) {
        coefficients[i] = lighting.coefficients[i];
    }
    for (int l = 1; l < int(kBands); ++l) {
        double norm2 = 0.0;
        for (int m = -l; m <= l; ++m) {
            const glm::vec3 c = coefficients[l * l + l + m];
            norm2 += double(glm::dot(c, c));
        }
        const double magnitude = std::sqrt(norm2) * std::sqrt((2.0 * l + 1.0) / (4.0 * 3.14159265358979));
        double worst = 0.0;
        for (int s = 0; s < 20000; ++s) {
            const glm::vec3 d = glm::normalize(glm::vec3(normal(rng), normal(rng), normal(rng)));
            // The sampler's bilinear filter at band_table_uv, clamp to edge.
            const glm::vec2 uv = shader::band_table_uv(shader::oct_encode(d), float(size));
            const glm::vec2 p = uv * float(size) - 0.5f;
            const glm::ivec2 p0 = glm::clamp(glm::ivec2(glm::floor(p)), glm::ivec2(0), glm::ivec2(size - 1));
            const glm::ivec2 p1 = glm::min(p0 + 1, glm::ivec2(size - 1));
            const glm::vec2 f = p - glm::floor(p);
            const auto at = [&](int x, int y) {
                return glm::vec3(table[(size_t(l - 1) * size + y) * size + x]);
            };
            const glm::vec3 v = glm::mix(glm::mix(at(p0.x, p0.y), at(p1.x, p0.y), f.x),
                                         glm::mix(at(p0.x, p1.y), at(p1.x, p1.y), f.x), f.y);
            const glm::vec3 exact = shader::sh_band_dot(l, d, coefficients);
            worst = std::max(worst, double(glm::length(v - exact)) / magnitude);
        }
        std::printf("band %d: bilinear table error max %.2e of the band's magnitude\n", l, worst);
        // 64 x 64 texels; the octahedral map bends even band 1 (linear in d) through the normalisation of
        // oct_decode, so bilinear interpolation errs at every band. Measured 1.6e-2 .. 2.6e-2 (bands 1-4)
        // in the worst of 20000 directions; a wrong texel placement (half a texel off) gives ~10x that.
        EXPECT_LT(worst, 0.03) << "band " << l;
    }
}

} // namespace
} // namespace pelt::test
