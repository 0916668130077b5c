// The reference's light integral on the GPU (engine/src/reference_gpu.cpp, shaders/render/
// reference_light.comp) against its CPU twin, ReferenceRenderer::incident (docs/accuracy.md "The light
// integral on the GPU"): the light at points scattered through the fur of each built-in mesh, whole
// images of the plane, the sphere and the torus, a known answer, and the loop budget refused, not cut.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gpu/vulkan_fixture.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/reference_gpu.h"

namespace pelt::test {
namespace {

class ReferenceGpu : public VulkanTest {};

const bake::BakeResult& default_fur() {
    static const bake::BakeResult bake = [] {
        bake::BakeOptions options;
        options.backend = bake::Backend::cpu;
        return bake::bake(bake::default_config(), options);
    }();
    return bake;
}

// The default scene of `mesh` as `pelt render` frames it at w x h, with 256 environment directions (the
// CPU twin's time, not the comparison, is what the count changes).
engine::ReferenceScene default_scene(const std::string& mesh_name, uint32_t w, uint32_t h) {
    const engine::Mesh mesh = engine::make_builtin(mesh_name);
    const bake::BakeConfig& config = default_fur().config;
    const engine::FurLayout layout =
        engine::default_fur_layout(mesh, config.volume.tile, config.volume.height);
    const engine::Bounds bounds = engine::mesh_bounds(mesh);
    const glm::vec3 lo = bounds.min;
    const glm::vec3 hi = bounds.max;
    engine::ReferenceScene scene;
    scene.surface = engine::reference_surface(mesh_name);
    scene.view_projection = engine::view_projection(engine::default_camera(lo, hi), float(w) / h, lo, hi);
    scene.fur_length = layout.fur_length;
    scene.tiling = layout.tiling;
    scene.lighting = engine::default_reference_lighting();
    return scene;
}

engine::ReferenceOptions fast_options() {
    engine::ReferenceOptions options;
    options.directions = 256;
    return options;
}

// Points scattered through the fur (uniform in u, v and the height) and on the skin.
std::vector<engine::EmissionSample> fur_points(const engine::ReferenceRenderer& renderer, size_t count) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<engine::EmissionSample> samples;
    for (size_t i = 0; i < count; ++i) {
        engine::EmissionSample s;
        s.on_skin = i % 8 == 0;
        const double h = s.on_skin ? 0.0 : unit(rng);
        s.position = renderer.world_point(0.05 + 0.9 * unit(rng), 0.05 + 0.9 * unit(rng), h);
        samples.push_back(s);
    }
    return samples;
}

TEST_F(ReferenceGpu, LightAtFurPointsMatchesTheCpuTwin) {
    for (const char* mesh : {"plane", "sphere", "torus"}) {
        const engine::ReferenceRenderer renderer(default_scene(mesh, 64, 48), default_fur(), fast_options());
        const std::vector<engine::EmissionSample> samples = fur_points(renderer, 160);
        std::vector<glm::dvec3> gpu(samples.size());
        engine::ReferenceLightGpu(ctx(), renderer).evaluate(samples, gpu);
        // Errors relative to the light of every source unshadowed, so that deep, dark points count by the
        // light they miss.
        double open = 0.0;
        for (const glm::dvec3& power : renderer.medium().source_power) {
            open += glm::length(power);
        }
        double worst = 0.0;
        double mean = 0.0;
        size_t worst_index = 0;
        for (size_t i = 0; i < samples.size(); ++i) {
            const glm::dvec3 cpu = renderer.incident(samples[i].position, samples[i].on_skin);
            const double error = glm::length(gpu[i] - cpu) / open;
            if (error > worst) {
                worst = error;
                worst_index = i;
            }
            mean += error / double(samples.size());
        }
        const engine::ShellPoint at = renderer.shell_point(samples[worst_index].position);
        std::printf("%s: |E_gpu - E_cpu| / E_open over %zu points: mean %.3g, max %.3g at (u, v, h) = (%.4f, "
                    "%.4f, %.4f)%s\n",
                    mesh, samples.size(), mean, worst, at.u, at.v, at.h,
                    samples[worst_index].on_skin ? " on the skin" : "");
        EXPECT_LT(worst, 2e-4) << mesh;
    }
}

TEST_F(ReferenceGpu, ImagesMatchTheCpuReference) {
    struct Case {
        const char* mesh;
        uint32_t w;
        uint32_t h;
    };
    for (const Case c : {Case{"plane", 32, 24}, Case{"sphere", 20, 15}, Case{"torus", 20, 15}}) {
        const engine::ReferenceScene scene = default_scene(c.mesh, c.w, c.h);
        // 64 directions: the two integrate the same sources, however many.
        engine::ReferenceOptions options;
        options.directions = 64;
        const engine::ReferenceImage cpu = engine::render_reference(scene, default_fur(), c.w, c.h, options);
        const engine::ReferenceImage gpu =
            engine::render_reference_gpu(ctx(), scene, default_fur(), c.w, c.h, options);
        ASSERT_EQ(gpu.covered, cpu.covered) << c.mesh;
        const engine::ImageComparison cmp = engine::compare_with_reference(engine::to_rgba16f(gpu), cpu);
        std::printf("%s %ux%u: %zu covered pixels, GPU vs CPU reference PSNR sRGB8 %.1f dB, linear %.1f dB, "
                    "max %.0f/255\n",
                    c.mesh, c.w, c.h, cmp.covered_pixels, cmp.psnr_srgb8_covered, cmp.psnr_linear_covered,
                    cmp.max_abs_srgb8);
        EXPECT_GT(cmp.covered_pixels, size_t(c.w) * c.h / 10) << c.mesh;
        EXPECT_LE(cmp.max_abs_srgb8, 1.0) << c.mesh;
    }
}

TEST_F(ReferenceGpu, ZeroDensitySkinUnderAConstantSkyIsTwoPiAlbedo) {
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.config.volume.size = {4, 4, 2};
    bake.density.assign(32, 0.0f);
    engine::ReferenceScene scene = default_scene("plane", 8, 8);
    const glm::vec3 c(0.3f, 0.6f, 0.9f);
    engine::EnvironmentMap map;
    map.width = 8;
    map.height = 4;
    map.pixels.assign(32, c);
    scene.lighting = {};
    scene.lighting.environment = map;
    const engine::ReferenceRenderer renderer(scene, bake);
    std::vector<engine::EmissionSample> samples(2);
    samples[0].position = glm::dvec3(0.3, -0.2, 0.0);
    samples[0].on_skin = true;
    samples[1].position = glm::dvec3(-0.5, 0.1, 0.0);
    samples[1].on_skin = true;
    std::vector<glm::dvec3> e(samples.size());
    engine::ReferenceLightGpu(ctx(), renderer).evaluate(samples, e);
    for (const glm::dvec3& v : e) {
        for (int k = 0; k < 3; ++k) {
            EXPECT_NEAR(v[k], 2.0 * 3.14159265358979 * c[k], 1e-5 * c[k]);
        }
    }
}

TEST_F(ReferenceGpu, RayLongerThanTheLoopBudgetIsRefused) {
    // A thin, nearly empty medium tiled 20 000 times across the plane: a light ray a little above the
    // horizon crosses far more cells than one invocation may walk, and the optical-depth cut never comes.
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.config.volume.size = {8, 8, 2};
    bake.density.assign(128, 1e-6f);
    engine::ReferenceScene scene = default_scene("plane", 8, 8);
    scene.tiling = glm::vec2(20000.0f);
    scene.lighting = {};
    scene.lighting.lights.push_back({glm::vec3(1.0f, 0.0f, 0.02f), glm::vec3(1.0f)});
    const engine::ReferenceRenderer renderer(scene, bake);
    std::vector<engine::EmissionSample> samples(1);
    samples[0].position = glm::dvec3(-0.9, 0.0, 0.5 * scene.fur_length);
    std::vector<glm::dvec3> e(1);
    try {
        engine::ReferenceLightGpu(ctx(), renderer).evaluate(samples, e);
        FAIL() << "the light ray should have been refused";
    } catch (const Error& error) {
        EXPECT_NE(std::string(error.what()).find("loop iterations"), std::string::npos) << error.what();
    }
}

// The light pass integrates the curved medium only: the diagnostic's flat and baked light media
// (ReferenceOptions::light_medium, the CPU's) are refused by name, not integrated as the curved one.
TEST_F(ReferenceGpu, FlatLightMediaAreRefused) {
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.config.volume.size = {4, 4, 2};
    bake.density.assign(32, 0.1f);
    const engine::ReferenceScene scene = default_scene("plane", 8, 8);
    for (const auto medium : {engine::ReferenceOptions::LightMedium::flat,
                              engine::ReferenceOptions::LightMedium::flat_orthonormal}) {
        engine::ReferenceOptions options;
        options.light_medium = medium;
        const engine::ReferenceRenderer renderer(scene, bake, options);
        try {
            engine::ReferenceLightGpu light(ctx(), renderer);
            FAIL() << "a flat light medium should have been refused";
        } catch (const Error& error) {
            EXPECT_NE(std::string(error.what()).find("curved medium only"), std::string::npos)
                << error.what();
        }
    }
    // So is the light without the mesh's own shadow (ReferenceOptions::mesh_shadows), which the pass does
    // not cut short.
    engine::ReferenceOptions local;
    local.mesh_shadows = false;
    const engine::ReferenceRenderer renderer(scene, bake, local);
    try {
        engine::ReferenceLightGpu light(ctx(), renderer);
        FAIL() << "the light without the mesh's own shadow should have been refused";
    } catch (const Error& error) {
        EXPECT_NE(std::string(error.what()).find("mesh_shadows"), std::string::npos) << error.what();
    }
}

} // namespace
} // namespace pelt::test
