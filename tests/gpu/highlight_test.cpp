// The fibres' highlight (docs/rendering.md "Highlights", shaders/common/highlight.h) on the GPU against its
// CPU twin: a plane of uniform fur with leaning hairs under an orthographic view, black albedo so that only
// the highlight is light, each pixel against strength E S(t, l, v) T(l) times the shells' composite
// coverage (the fill shading's image of the same shells); no highlight on the skin, none outside the
// mirror cone, none at strength 0; and the parameters the renderer refuses.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/packing.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "pelt/engine/fur_asset.h"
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

constexpr uint32_t kBands = 3;
constexpr uint32_t kSize = 64;
constexpr float kLean = 0.95f;

class HighlightTest : public VulkanTest {};

// Uniform fur: density 0.3, g*_0 = 2.5, a band-1 lobe of 1.2 along the normal and a band-2 lobe of 0.4
// tilted towards +x, every hair leaning far towards +x, (0.95, 0): fibre (0.95, 0, 0.31) in the tangent
// frame, whose mirror cone about the view reaches above the skin's horizon.
bake::BakeResult leaning_bake() {
    bake::BakeResult bake =
        filled_bake({8, 8, 4}, kBands, [](uint32_t, uint32_t, uint32_t, float& d, float* lobe) {
            d = 0.3f;
            lobe[0] = 2.5f;
            lobe[1] = 1.2f;
            lobe[2] = 0.0f;
            lobe[3] = 0.0f;
            lobe[4] = 1.0f;
            lobe[5] = 0.4f;
            lobe[6] = 0.6f;
            lobe[7] = 0.0f;
            lobe[8] = 0.8f;
        });
    bake.direction.assign(bake.config.voxel_count() * 2, 0.0f);
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        bake.direction[2 * v] = kLean;
    }
    return bake;
}

struct Scene {
    engine::Mesh mesh = engine::make_plane();
    glm::vec3 towards = glm::normalize(glm::vec3(0.3f, -0.5f, 0.8f)); // towards the camera
    engine::Frame frame;

    Scene() {
        frame.lighting = engine::default_lighting(kBands);
        frame.albedo = glm::vec3(0.0f);
        frame.shells = 8;
        frame.fur_length = 0.2f;
        frame.tiling = glm::vec2(2.0f);
        frame.fins = false;
        // The infinite slab the twin has: the light through the plane's sides is open_edges_test.cpp's.
        frame.open_edges = false;
        frame.highlight.exponent = 6.0f;
        frame.highlight.environment = false; // the lights alone, unless a test turns it on
        const glm::mat4 vp = glm::orthoRH_ZO(-0.7f, 0.7f, -0.7f, 0.7f, 0.1f, 10.0f) *
                             glm::lookAt(4.0f * towards, glm::vec3(0.0f), glm::vec3(0.0f, 1.0f, 0.0f));
        frame.view_projection = glm::scale(glm::mat4(1.0f), glm::vec3(1, -1, 1)) * vp;
    }
    // The plane's tangent frame at its first vertex (every vertex has the same).
    glm::mat3 tbn() const {
        const glm::vec3 n = glm::normalize(mesh.normals[0]);
        const glm::vec3 t = glm::normalize(glm::vec3(mesh.tangents[0]));
        return glm::mat3(t, mesh.tangents[0].w * glm::cross(n, t), n);
    }
};

// The largest relative difference over every pixel and channel between `image` and `expected` times the
// shells' composite coverage (the fill image's red); NaN (which fails any bound) where a pixel does not see
// the fur (coverage 0.2 or less). Half-float blending of 8 shells costs a few 2^-11 relative steps of each.
float worst_against_coverage(const std::vector<std::byte>& image, const std::vector<std::byte>& coverage,
                             glm::vec3 expected) {
    float worst = 0.0f;
    for (size_t i = 0; i < size_t(kSize) * kSize; ++i) {
        const float c = texel(coverage, i).r;
        if (!(c > 0.2f)) {
            ADD_FAILURE() << "pixel " << i << " does not see the fur (coverage " << c << ")";
            return NAN;
        }
        const glm::vec4 got = texel(image, i);
        for (int k = 0; k < 3; ++k) {
            worst = std::max(worst, std::abs(got[k] - expected[k] * c) / (expected[k] * c));
        }
    }
    return worst;
}

// The first voxel of the fur's textures, decoded as the shader reads it: g*_0, the lobes (g*_l, axis) of
// bands 1 .. kBands - 1 and the hair direction's (x, y).
struct DecodedVoxel {
    float g0 = 0.0f;
    glm::vec4 lobes[shader::SHADING_MAX_LOBES] = {};
    glm::vec2 direction{0.0f};

    DecodedVoxel(const engine::FurAsset& fur, const bake::BakeResult& bake) {
        const engine::FurTextures textures = engine::encode_fur_textures(bake, fur.storage());
        const std::vector<float> decoded = engine::decode_lobes(textures);
        const std::vector<float> hair = engine::decode_direction(textures);
        g0 = decoded[0];
        for (uint32_t l = 1; l < kBands; ++l) {
            lobes[l - 1] = glm::vec4(decoded[1 + 4 * (l - 1)], decoded[2 + 4 * (l - 1)],
                                     decoded[3 + 4 * (l - 1)], decoded[4 + 4 * (l - 1)]);
        }
        direction = glm::vec2(hair[0], hair[1]);
    }
};

// strength E S(t, l, v) T(l) of the fur's (decoded) texels for one light, in float as the shader has it.
glm::vec3 expected_highlight(const engine::FurAsset& fur, const bake::BakeResult& bake, const Scene& s,
                             const engine::DirectionalSource& light, float strength) {
    const DecodedVoxel voxel(fur, bake);
    const glm::mat3 tbn = s.tbn();
    const glm::vec3 fibre = glm::normalize(tbn * shader::hair_direction(voxel.direction));
    const glm::vec3 l = glm::normalize(light.direction);
    const float lobe = shader::highlight_lobe(fibre, l, s.towards, s.frame.highlight.exponent);
    const float shadow = shader::transfer_toward(voxel.lobes, voxel.g0, glm::transpose(tbn) * l, int(kBands));
    return strength * light.radiance * (lobe * shadow);
}

// The leaning fur on the plane with its renderer and target, and the shells' composite coverage (the fill
// shading's image of the same shells): with a black albedo, an image is that coverage times the highlight.
struct LeaningPlane {
    bake::BakeResult bake = leaning_bake();
    engine::FurAsset fur;
    Scene scene;
    engine::MeshGpu mesh;
    engine::ShellRenderer renderer;
    engine::OffscreenTarget target;
    std::vector<std::byte> coverage;

    explicit LeaningPlane(const gpu::Context& ctx)
        : fur(ctx, bake), mesh(ctx, scene.mesh),
          renderer(ctx, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT),
          target(ctx, kSize, kSize, VK_FORMAT_R16G16B16A16_SFLOAT) {
        engine::Frame fill = scene.frame;
        fill.shading = engine::ShellShading::fill;
        coverage = engine::render_to_image(ctx, renderer, target, mesh, fur, fill);
    }
};

TEST_F(HighlightTest, MatchesItsCpuTwinTimesTheShellsCoverage) {
    LeaningPlane p(ctx());
    ASSERT_TRUE(p.fur.directed());

    // A light on the fibre's mirror cone about the view (t . l = -t . v: v mirrored through the plane
    // normal to t) gives S = 1; a second one off the cone gives a fraction of it.
    const glm::vec3 t = glm::normalize(p.scene.tbn() * shader::hair_direction(glm::vec2(kLean, 0.0f)));
    const glm::vec3 v = p.scene.towards;
    const glm::vec3 on_cone = glm::normalize(v - 2.0f * glm::dot(t, v) * t);
    ASSERT_GT(on_cone.z, 0.3f) << "above the skin's horizon";
    const engine::DirectionalSource lights[] = {
        {on_cone, glm::vec3(1.0f, 0.9f, 0.8f)},
        {glm::normalize(glm::vec3(-0.5f, 0.6f, 0.6f)), glm::vec3(0.7f)},
    };
    constexpr float kStrength = 0.8f;
    for (const engine::DirectionalSource& light : lights) {
        Scene lit;
        lit.frame.highlight.strength = kStrength;
        lit.frame.highlight.lights = {light};
        const std::vector<std::byte> image =
            engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, p.fur, lit.frame);
        const glm::vec3 h = expected_highlight(p.fur, p.bake, lit, light, kStrength);
        ASSERT_GT(h.g, 0.02f) << "the light must give a measurable highlight";
        const float worst = worst_against_coverage(image, p.coverage, h);
        EXPECT_LE(worst, 2e-3f) << "light (" << light.direction.x << ", " << light.direction.y << ", "
                                << light.direction.z << ")";
        std::printf("[ measured ] highlight %.4f %.4f %.4f: worst relative difference %.2e\n", h.r, h.g, h.b,
                    worst);
    }
}

// The environment's highlight (Highlight::environment) with no lights: the whole lighting through the
// lobe's zonal kernel, strength / pi T(w) max(sum_l k_l(t . v) band_l(t), 0), k_l interpolated from the
// renderer's table as the shader does, T towards the mirror cone's point nearest the normal.
glm::vec3 expected_environment_highlight(const engine::FurAsset& fur, const bake::BakeResult& bake,
                                         const Scene& s, float strength) {
    const DecodedVoxel voxel(fur, bake);
    const glm::mat3 tbn = s.tbn();
    const glm::vec3 t_local = shader::hair_direction(voxel.direction);
    const glm::vec3 fibre = glm::normalize(tbn * t_local);
    const float c = glm::dot(fibre, s.towards);
    const float f = std::min(std::abs(c), 1.0f) * float(shader::HIGHLIGHT_KERNEL_STEPS);
    const int j = std::min(int(f), shader::HIGHLIGHT_KERNEL_STEPS - 1);
    const std::array<float, 8> k0 =
        engine::highlight_kernel(float(j) / shader::HIGHLIGHT_KERNEL_STEPS, s.frame.highlight.exponent);
    const std::array<float, 8> k1 =
        engine::highlight_kernel(float(j + 1) / shader::HIGHLIGHT_KERNEL_STEPS, s.frame.highlight.exponent);
    glm::vec3 lighting[shader::SH_MAX_COEFFS] = {};
    for (size_t i = 0; i < s.frame.lighting.coefficients.size(); ++i) {
        lighting[i] = s.frame.lighting.coefficients[i];
    }
    glm::vec3 sum(0.0f);
    for (int l = 0; l < int(kBands); ++l) {
        const float k =
            glm::mix(k0[size_t(l)], k1[size_t(l)], f - float(j)) * (c < 0.0f && l % 2 == 1 ? -1.0f : 1.0f);
        sum += k * shader::sh_band_dot(l, fibre, lighting);
    }
    const glm::vec3 up = glm::vec3(0.0f, 0.0f, 1.0f) - t_local.z * t_local;
    const glm::vec3 toward = -c * t_local + std::sqrt(std::max(1.0f - c * c, 0.0f)) * glm::normalize(up);
    const float shadow = shader::transfer_toward(voxel.lobes, voxel.g0, toward, int(kBands));
    return strength * glm::max(sum, glm::vec3(0.0f)) * (shadow / shader::PELT_PI);
}

TEST_F(HighlightTest, EnvironmentMatchesItsCpuTwinTimesTheShellsCoverage) {
    LeaningPlane p(ctx());
    constexpr float kStrength = 1.5f;
    p.scene.frame.highlight.strength = kStrength;
    p.scene.frame.highlight.environment = true; // no lights: all of the lighting through its SH
    const std::vector<std::byte> image =
        engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, p.fur, p.scene.frame);
    const glm::vec3 h = expected_environment_highlight(p.fur, p.bake, p.scene, kStrength);
    ASSERT_GT(h.g, 0.01f) << "the sky must give a measurable highlight";
    const float worst = worst_against_coverage(image, p.coverage, h);
    EXPECT_LE(worst, 2e-3f);
    std::printf("[ measured ] environment highlight %.4f %.4f %.4f: worst relative difference %.2e\n", h.r,
                h.g, h.b, worst);
    // A light that is the whole lighting leaves no rest: the environment adds nothing to the light's own.
    Scene lone;
    const engine::DirectionalSource light{glm::normalize(glm::vec3(-0.5f, 0.6f, 0.6f)), glm::vec3(0.7f)};
    lone.frame.lighting = engine::directional_light(light.direction, light.radiance, kBands);
    lone.frame.highlight.strength = kStrength;
    lone.frame.highlight.lights = {light};
    const std::vector<std::byte> lights_only =
        engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, p.fur, lone.frame);
    lone.frame.highlight.environment = true;
    const std::vector<std::byte> with_rest =
        engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, p.fur, lone.frame);
    float largest = 0.0f;
    float difference = 0.0f;
    for (size_t i = 0; i < size_t(kSize) * kSize; ++i) {
        for (int k = 0; k < 3; ++k) {
            largest = std::max(largest, texel(lights_only, i)[k]);
            difference = std::max(difference, std::abs(texel(with_rest, i)[k] - texel(lights_only, i)[k]));
        }
    }
    ASSERT_GT(largest, 0.0f);
    EXPECT_LE(difference, 2e-3f * largest);
}

TEST_F(HighlightTest, NoneOnTheSkinOutsideTheConeOrAtStrengthZero) {
    Scene s;
    const engine::MeshGpu mesh(ctx(), s.mesh);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kSize, kSize, VK_FORMAT_R16G16B16A16_SFLOAT);
    const auto max_value = [](const std::vector<std::byte>& image) {
        float m = 0.0f;
        for (size_t i = 0; i < size_t(kSize) * kSize; ++i) {
            const glm::vec4 p = texel(image, i);
            m = std::max({m, p.r, p.g, p.b});
        }
        return m;
    };
    // Bare fur (density 0: no shell fragment survives) under a light on the cone: the skin stays black.
    bake::BakeResult empty = leaning_bake();
    std::fill(empty.density.begin(), empty.density.end(), 0.0f);
    const engine::FurAsset bare(ctx(), empty);
    const glm::vec3 t = glm::normalize(s.tbn() * shader::hair_direction(glm::vec2(kLean, 0.0f)));
    const glm::vec3 on_cone = glm::normalize(s.towards - 2.0f * glm::dot(t, s.towards) * t);
    s.frame.highlight.strength = 1.0f;
    s.frame.highlight.lights = {{on_cone, glm::vec3(1.0f)}};
    EXPECT_EQ(max_value(engine::render_to_image(ctx(), renderer, target, mesh, bare, s.frame)), 0.0f);
    // The fur, lit along the fibre itself: sin_l = 0, so the cosine to the cone is -(t . v) < 0.
    const engine::FurAsset fur(ctx(), leaning_bake());
    s.frame.highlight.lights = {{t, glm::vec3(1.0f)}};
    EXPECT_EQ(max_value(engine::render_to_image(ctx(), renderer, target, mesh, fur, s.frame)), 0.0f);
    // On the cone at strength 0: nothing either (and the pipeline without the highlight).
    s.frame.highlight.lights = {{on_cone, glm::vec3(1.0f)}};
    s.frame.highlight.strength = 0.0f;
    EXPECT_EQ(max_value(engine::render_to_image(ctx(), renderer, target, mesh, fur, s.frame)), 0.0f);
    s.frame.highlight.strength = 1.0f;
    EXPECT_GT(max_value(engine::render_to_image(ctx(), renderer, target, mesh, fur, s.frame)), 0.05f);
}

TEST_F(HighlightTest, BadParametersAreRefusedNamingThem) {
    Scene s;
    const engine::MeshGpu mesh(ctx(), s.mesh);
    const engine::FurAsset fur(ctx(), leaning_bake());
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kSize, kSize, VK_FORMAT_R16G16B16A16_SFLOAT);
    const auto error_of = [&](const engine::Highlight& h) {
        engine::Frame frame = s.frame;
        frame.highlight = h;
        try {
            (void)engine::render_to_image(ctx(), renderer, target, mesh, fur, frame);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    const engine::DirectionalSource sun{{0.0f, 0.0f, 1.0f}, glm::vec3(1.0f)};
    EXPECT_NE(error_of({-1.0f, 8.0f, {sun}}).find("strength"), std::string::npos);
    EXPECT_NE(error_of({NAN, 8.0f, {sun}}).find("strength"), std::string::npos);
    EXPECT_NE(error_of({1.0f, 0.0f, {sun}}).find("exponent"), std::string::npos);
    EXPECT_NE(error_of({1.0f, 8.0f, {sun, sun, sun, sun, sun}}).find("at most 4"), std::string::npos);
    EXPECT_NE(error_of({1.0f, 8.0f, {{glm::vec3(0.0f), glm::vec3(1.0f)}}}).find("light 0"),
              std::string::npos);
    EXPECT_NE(error_of({1.0f, 8.0f, {sun, {sun.direction, glm::vec3(-1.0f)}}}).find("light 1"),
              std::string::npos);
}

} // namespace
} // namespace pelt::test
