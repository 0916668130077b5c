// The shell renderer (PRT, on the device) against the CPU reference renderer on the default plane scene
// (docs/accuracy.md): the two must agree roughly, so that a gross convention mismatch between them (a
// factor of pi, a frame turned upside down, a flipped image) fails. The bound is set from the measured PSNR
// with a margin, and the same comparison is shown to fail for each such mismatch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include <glm/glm.hpp>

#include "gpu/vulkan_fixture.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"

namespace pelt::test {
namespace {

class ReferenceAgreement : public VulkanTest {};

// PSNR over the covered pixels in 8-bit sRGB, PRT vs the reference: measured 27.8 dB at this size with the
// medium opacity, 26.2 dB with the paper's coverage alpha (the full-size measurement and its breakdown:
// docs/accuracy.md). A factor of pi either way, the image or the lighting upside down measured below 13 dB.
constexpr double kMinPsnr = 25.0;

TEST_F(ReferenceAgreement, PrtAgreesRoughlyWithTheReferenceOnTheDefaultPlane) {
    constexpr uint32_t w = 64;
    constexpr uint32_t h = 48;
    bake::BakeOptions bake_options;
    bake_options.context = &ctx();
    const bake::BakeConfig config = bake::default_config();
    const bake::BakeResult bake = bake::bake(config, bake_options);
    const engine::Mesh plane = engine::make_builtin("plane");
    const engine::MeshGpu mesh(ctx(), plane);
    const engine::FurLayout layout =
        engine::default_fur_layout(plane, config.volume.tile, config.volume.height);
    const glm::mat4 view_projection =
        engine::view_projection(engine::default_camera(mesh.bounds_min(), mesh.bounds_max()), float(w) / h,
                                mesh.bounds_min(), mesh.bounds_max());
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);

    const engine::FurAsset fur(ctx(), bake);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), w, h, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame;
    frame.view_projection = view_projection;
    frame.lighting = engine::default_lighting(fur.bands());
    frame.fur_length = layout.fur_length;
    frame.tiling = layout.tiling;
    const std::vector<std::byte> prt =
        engine::render_to_image(ctx(), renderer, target, mesh, fur, frame, background);

    engine::ReferenceScene scene;
    scene.surface = engine::reference_surface("plane");
    scene.view_projection = view_projection;
    scene.fur_length = layout.fur_length;
    scene.tiling = layout.tiling;
    scene.albedo = frame.albedo;
    scene.lighting = engine::default_reference_lighting();
    engine::ReferenceOptions options;
    options.directions =
        256; // the sky is smooth: 256 directions are within 0.5 dB of 4096 (docs/accuracy.md)
    const engine::ReferenceImage reference = engine::render_reference(scene, bake, w, h, options);
    const engine::ImageComparison c = engine::compare_with_reference(prt, reference);
    std::printf(
        "PRT vs reference, %ux%u: %zu covered pixels, PSNR sRGB8 covered %.2f dB, linear covered %.2f dB, "
        "mean %.4f vs %.4f\n",
        w, h, c.covered_pixels, c.psnr_srgb8_covered, c.psnr_linear_covered, c.mean_linear,
        c.mean_linear_reference);
    EXPECT_GT(c.covered_pixels, size_t(w) * h / 10);
    EXPECT_GE(c.psnr_srgb8_covered, kMinPsnr);

    // The comparison is not blind to the mistakes it is there to catch.
    const auto psnr_of = [&](const engine::ReferenceImage& other) {
        return engine::compare_with_reference(prt, other).psnr_srgb8_covered;
    };
    for (const float factor : {3.14159265f, 1.0f / 3.14159265f}) {
        engine::ReferenceImage scaled = reference;
        for (size_t p = 0; p < scaled.rgba.size(); ++p) {
            if (scaled.covered[p]) {
                scaled.rgba[p] = glm::vec4(glm::vec3(scaled.rgba[p]) * factor, 1.0f);
            }
        }
        const double psnr = psnr_of(scaled);
        std::printf("  reference x %.3f: %.2f dB\n", factor, psnr);
        EXPECT_LT(psnr, kMinPsnr);
    }
    engine::ReferenceImage flipped = reference;
    for (uint32_t y = 0; y < h; ++y) {
        std::copy_n(reference.rgba.begin() + size_t(h - 1 - y) * w, w, flipped.rgba.begin() + size_t(y) * w);
        std::copy_n(reference.covered.begin() + size_t(h - 1 - y) * w, w,
                    flipped.covered.begin() + size_t(y) * w);
    }
    std::printf("  reference upside down: %.2f dB\n", psnr_of(flipped));
    EXPECT_LT(psnr_of(flipped), kMinPsnr);
    // The lighting upside down (the sky's zenith and the sun turned to -z; 64 directions suffice here).
    engine::ReferenceScene upside_down = scene;
    upside_down.lighting.environment_rotation = glm::mat3(1, 0, 0, 0, -1, 0, 0, 0, -1);
    for (engine::DirectionalSource& light : upside_down.lighting.lights) {
        light.direction = upside_down.lighting.environment_rotation * light.direction;
    }
    engine::ReferenceOptions coarse = options;
    coarse.directions = 64;
    const double psnr_turned = psnr_of(engine::render_reference(upside_down, bake, w, h, coarse));
    std::printf("  lighting upside down: %.2f dB\n", psnr_turned);
    EXPECT_LT(psnr_turned, kMinPsnr);
}

} // namespace
} // namespace pelt::test
