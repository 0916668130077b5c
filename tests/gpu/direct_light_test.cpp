// Directional lights shaded per fragment (docs/rendering.md "Direct lights", Frame::direct_lights) on the GPU
// against their CPU twin: a plane of uniform fur under an orthographic view lit by one directional light
// alone, each pixel against albedo pi E f(w) (shaders/common/direct_light.h, the fur's decoded texels and
// its fit rows, w the light's direction in the fur volume of the plane's stretched layout), which the shells
// composite over the skin; the skin of a bent fur against its level 0's fit (the table is read per level); no
// light below the horizon; a light of radiance 0 is the image without direct lights; and the lights the
// renderer refuses.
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

constexpr uint32_t kBands = 5;
constexpr uint32_t kSize = 48;

class DirectLightTest : public VulkanTest {};

// Uniform fur: density 0.4, g*_0 = 4, a band-1 lobe along the normal and tilted lobes of bands 2 .. 4: a
// transmittance between 0.1 and 0.9 towards the test's light (away from the clamps), where the fit differs
// from the SH transfer by more than the image's rounding.
bake::BakeResult uniform_bake(float curvature) {
    bake::BakeResult bake =
        filled_bake({8, 8, 4}, kBands, [](uint32_t, uint32_t, uint32_t, float& d, float* lobe) {
            d = 0.4f;
            lobe[0] = 4.0f;
            const float lobes[4][4] = {{1.0f, 0.0f, 0.0f, 1.0f},
                                       {0.8f, 0.6f, 0.0f, 0.8f},
                                       {-0.3f, 0.0f, 0.6f, 0.8f},
                                       {0.2f, 0.0f, 0.0f, 1.0f}};
            for (int l = 0; l < 4; ++l) {
                for (int c = 0; c < 4; ++c) {
                    lobe[1 + 4 * l + c] = lobes[l][c];
                }
            }
        });
    bake.config.transfer.curvature = curvature;
    return bake;
}

struct Scene {
    engine::Mesh mesh = engine::make_plane();
    engine::Frame frame;
    engine::DirectionalSource light{glm::normalize(glm::vec3(0.8f, -0.6f, 0.4f)),
                                    glm::vec3(1.0f, 0.9f, 0.7f)};

    Scene() {
        // The light alone: what the SH path leaves once it is taken out is exactly nothing.
        frame.lighting = engine::directional_light(light.direction, light.radiance, kBands);
        frame.direct_lights = {light};
        frame.albedo = glm::vec3(0.6f, 0.5f, 0.4f);
        frame.shells = 8;
        frame.fur_length = 0.2f;
        frame.tiling = glm::vec2(2.0f);
        frame.fins = false;
        // The infinite slab the twin has: the light through the plane's sides is open_edges_test.cpp's.
        frame.open_edges = false;
        const glm::vec3 towards = glm::normalize(glm::vec3(0.2f, -0.4f, 0.9f));
        const glm::mat4 vp = glm::orthoRH_ZO(-0.7f, 0.7f, -0.7f, 0.7f, 0.1f, 10.0f) *
                             glm::lookAt(4.0f * towards, glm::vec3(0.0f), glm::vec3(0.0f, 1.0f, 0.0f));
        frame.view_projection = glm::scale(glm::mat4(1.0f), glm::vec3(1, -1, 1)) * vp;
    }
    glm::mat3 tbn() const {
        const glm::vec3 n = glm::normalize(mesh.normals[0]);
        const glm::vec3 t = glm::normalize(glm::vec3(mesh.tangents[0]));
        return glm::mat3(t, mesh.tangents[0].w * glm::cross(n, t), n);
    }
};

// albedo pi E f(w) of the fur's first voxel of `level`, decoded as the shader reads it, with the fur's fit.
glm::vec3 expected_radiance(const engine::FurAsset& fur, const bake::BakeResult& bake, const Scene& s,
                            uint32_t level) {
    const engine::FurTextures textures = engine::encode_fur_textures(bake, fur.storage());
    const std::vector<float> decoded = engine::decode_lobes(textures);
    const size_t voxel = size_t(level) * bake.config.volume.size[0] * bake.config.volume.size[1];
    const float* v = decoded.data() + voxel * bake.config.lobe_floats();
    shader::vec4 lobes[shader::SHADING_MAX_LOBES] = {};
    for (uint32_t l = 1; l < kBands; ++l) {
        lobes[l - 1] =
            glm::vec4(v[1 + 4 * (l - 1)], v[2 + 4 * (l - 1)], v[3 + 4 * (l - 1)], v[4 + 4 * (l - 1)]);
    }
    const engine::DirectLightFit fit =
        engine::direct_light_fit(kBands, engine::direct_light_horizon(bake.config, level));
    shader::vec4 rows[shader::DIRECT_FIT_ROWS];
    std::copy(fit.begin(), fit.end(), rows);
    // The light in the volume's directions: the plane's layout stretches the fur (tile 1 in the world, fur
    // 0.2 long, against the bake's tile and height).
    const glm::vec2 stretch =
        engine::fur_anisotropy(engine::uv_scale(s.mesh), s.frame.tiling, s.frame.fur_length,
                               bake.config.volume.tile, bake.config.volume.height);
    EXPECT_GT(std::abs(stretch.x - 1.0f), 0.1f) << "the test's layout must stretch the fur";
    const glm::vec3 d = shader::fur_volume_direction(glm::transpose(s.tbn()) * s.light.direction, stretch);
    const float f = shader::transfer_fit_toward(lobes, v[0], d, int(kBands), rows);
    EXPECT_TRUE(f > 0.1f && f < 0.9f) << "f = " << f << ": the comparison must not sit on a clamp";
    return s.frame.albedo * shader::PELT_PI * s.light.radiance * f;
}

// The largest relative difference over every pixel and channel (the plane fills the view).
float worst_relative(const std::vector<std::byte>& image, glm::vec3 expected) {
    float worst = 0.0f;
    for (size_t i = 0; i < size_t(kSize) * kSize; ++i) {
        const glm::vec4 got = texel(image, i);
        for (int k = 0; k < 3; ++k) {
            worst = std::max(worst, std::abs(got[k] - expected[k]) / expected[k]);
        }
    }
    return worst;
}

struct Plane {
    Scene scene;
    engine::MeshGpu mesh;
    engine::ShellRenderer renderer;
    engine::OffscreenTarget target;

    explicit Plane(const gpu::Context& ctx)
        : mesh(ctx, scene.mesh), renderer(ctx, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT),
          target(ctx, kSize, kSize, VK_FORMAT_R16G16B16A16_SFLOAT) {}
};

TEST_F(DirectLightTest, ShellsAndSkinMatchTheirCpuTwin) {
    Plane p(ctx());
    const bake::BakeResult bake = uniform_bake(0.0f);
    const engine::FurAsset fur(ctx(), bake);
    const std::vector<std::byte> image =
        engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, fur, p.scene.frame);
    // Every level of the flat fur has the same lobes and fit, and the skin reads level 0's: each shell adds
    // alpha times the same radiance over the skin's, so every pixel is that radiance whatever its coverage
    // (a shell or the skin that got another value would show).
    const glm::vec3 expected = expected_radiance(fur, bake, p.scene, 0);
    ASSERT_GT(expected.g, 0.05f);
    const float worst = worst_relative(image, expected);
    EXPECT_LE(worst, 3e-3f);
    std::printf("[ measured ] direct light, shells: %.4f %.4f %.4f, worst relative difference %.2e\n",
                expected.r, expected.g, expected.b, worst);
    // The point evaluation it replaces is measurably different for this voxel.
    engine::Frame sh = p.scene.frame;
    sh.direct_lights.clear();
    const std::vector<std::byte> sh_image =
        engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, fur, sh);
    EXPECT_GT(std::abs(texel(sh_image, kSize * kSize / 2).g - texel(image, kSize * kSize / 2).g),
              0.01f * texel(image, kSize * kSize / 2).g);
}

TEST_F(DirectLightTest, SkinReadsItsLevelsFit) {
    Plane p(ctx());
    // A bent fur: each level has its own horizon and fit; the skin is lit through level 0's.
    const bake::BakeResult bake = uniform_bake(0.5f);
    const engine::FurAsset fur(ctx(), bake);
    ASSERT_NE(engine::direct_light_horizon(bake.config, 0), engine::direct_light_horizon(bake.config, 3));
    engine::Frame skin = p.scene.frame;
    skin.shells = 0;
    const std::vector<std::byte> image =
        engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, fur, skin);
    const glm::vec3 expected = expected_radiance(fur, bake, p.scene, 0);
    const float worst = worst_relative(image, expected);
    EXPECT_LE(worst, 2e-3f);
    std::printf("[ measured ] direct light, bent skin: worst relative difference %.2e\n", worst);
}

TEST_F(DirectLightTest, NothingBelowTheHorizonAndADarkLightChangesNothing) {
    Plane p(ctx());
    const bake::BakeResult bake = uniform_bake(0.0f);
    const engine::FurAsset fur(ctx(), bake);
    // A light under the flat skin's plane reaches nothing, whatever the SH transfer rings there.
    Scene below;
    below.light.direction = glm::normalize(glm::vec3(0.3f, 0.2f, -0.2f));
    below.frame.lighting = engine::directional_light(below.light.direction, below.light.radiance, kBands);
    below.frame.direct_lights = {below.light};
    const std::vector<std::byte> dark =
        engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, fur, below.frame);
    float brightest = 0.0f;
    for (size_t i = 0; i < size_t(kSize) * kSize; ++i) {
        brightest = std::max({brightest, texel(dark, i).r, texel(dark, i).g, texel(dark, i).b});
    }
    EXPECT_EQ(brightest, 0.0f);
    // A direct light of radiance 0 takes nothing out of the SH lighting and adds nothing: the direct
    // pipeline's image is the one without direct lights, bit for bit (its SH path is untouched).
    engine::Frame none = p.scene.frame;
    none.direct_lights.clear();
    engine::Frame dark_light = p.scene.frame;
    dark_light.direct_lights = {{p.scene.light.direction, glm::vec3(0.0f)}};
    EXPECT_EQ(engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, fur, dark_light),
              engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, fur, none));
}

TEST_F(DirectLightTest, BadLightsAreRefusedNamingThem) {
    Plane p(ctx());
    const engine::FurAsset fur(ctx(), uniform_bake(0.0f));
    const auto error_of = [&](const std::vector<engine::DirectionalSource>& lights) {
        engine::Frame frame = p.scene.frame;
        frame.direct_lights = lights;
        try {
            (void)engine::render_to_image(ctx(), p.renderer, p.target, p.mesh, fur, frame);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    const engine::DirectionalSource sun = p.scene.light;
    EXPECT_NE(error_of({sun, sun, sun, sun, sun}).find("direct_lights has 5 lights; at most 4"),
              std::string::npos);
    EXPECT_NE(error_of({{glm::vec3(0.0f), glm::vec3(1.0f)}}).find("direct_lights light 0"),
              std::string::npos);
    EXPECT_NE(error_of({sun, {sun.direction, glm::vec3(NAN)}}).find("direct_lights light 1"),
              std::string::npos);
    EXPECT_EQ(error_of({sun, sun}), "no error");
}

} // namespace
} // namespace pelt::test
