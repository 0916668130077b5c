// The shell renderer (docs/rendering.md "Shell renderer") on small headless targets: fur of zero density
// adds nothing to the skin, the fill variant covers exactly the pixels the PRT variant covers, shells
// grow the silhouette, and repeated frames into one target are validation-clean (the fixture fails on
// any validation or synchronization message).
#include <cstddef>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "support/render_bench.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kWidth = 128;
constexpr uint32_t kHeight = 96;
constexpr uint32_t kBands = 3;

// A hand-made bake (no GPU bake, to keep lavapipe fast): X x Y x Z voxels, density 1 on the strands
// (texels where (3i + 5j) % 4 == 0, every level) or nowhere, and the same lobes everywhere: g*_0 = 1 and
// band lobes along the normal.
bake::BakeResult synthetic_bake(bool strands) {
    return filled_bake({8, 8, 4}, kBands, [&](uint32_t i, uint32_t j, uint32_t, float& density, float* lobe) {
        density = strands && (3 * i + 5 * j) % 4 == 0 ? 1.0f : 0.0f;
        lobe[0] = 1.0f;
        for (uint32_t l = 1; l < kBands; ++l) {
            float* band = lobe + 1 + 4 * (l - 1);
            band[0] = 0.5f / float(l);
            band[3] = 1.0f; // axis (0, 0, 1): the normal
        }
    });
}

struct Scene {
    engine::Mesh mesh = engine::make_torus(1.0f, 0.4f, 48, 24);
    engine::MeshGpu gpu_mesh;
    engine::Frame frame;
    explicit Scene(const gpu::Context& ctx)
        : gpu_mesh(ctx, mesh), frame(orbit_frame(gpu_mesh, kWidth, kHeight, kBands, 0.15f, {12.0f, 4.0f})) {}
};

size_t count_alpha(const std::vector<std::byte>& rgba, bool covered) {
    size_t n = 0;
    for (size_t i = 3; i < rgba.size(); i += 4) {
        n += (rgba[i] != std::byte{0}) == covered ? 1 : 0;
    }
    return n;
}

class ShellRendererTest : public VulkanTest {};

TEST_F(ShellRendererTest, ZeroDensityFurRendersExactlyTheSkin) {
    Scene scene(ctx());
    const engine::FurAsset fur(ctx(), synthetic_bake(false));
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R8G8B8A8_UNORM);

    const auto with_shells =
        engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, scene.frame);
    engine::Frame skin_only = scene.frame;
    skin_only.shells = 0;
    const auto skin = engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, skin_only);

    // The skin is there (opaque, lit) and not everywhere, so the comparison means something.
    EXPECT_GT(count_alpha(skin, true), size_t(kWidth * kHeight / 20));
    EXPECT_GT(count_alpha(skin, false), size_t(kWidth * kHeight / 5));
    size_t lit = 0;
    for (size_t i = 0; i < skin.size(); i += 4) {
        lit += skin[i] > std::byte{10} ? 1 : 0;
    }
    EXPECT_GT(lit, size_t(0));
    EXPECT_EQ(with_shells, skin);
}

TEST_F(ShellRendererTest, FillCoversThePixelsOfPrt) {
    Scene scene(ctx());
    const engine::FurAsset fur(ctx(), synthetic_bake(true));
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R8G8B8A8_UNORM);

    const auto prt = engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, scene.frame);
    engine::Frame fill_frame = scene.frame;
    fill_frame.shading = engine::ShellShading::fill;
    const auto fill = engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, fill_frame);
    ASSERT_EQ(prt.size(), fill.size());
    size_t differ = 0;
    for (size_t i = 3; i < prt.size(); i += 4) {
        differ += (prt[i] != std::byte{0}) != (fill[i] != std::byte{0}) ? 1 : 0;
    }
    EXPECT_EQ(differ, size_t(0));
    EXPECT_GT(count_alpha(prt, true), size_t(0));
}

// The floor draws every shell fragment, whatever the fur (here none: zero density), as the constant
// premultiplied colour (a, a) with a = SHELL_FLOOR_ALPHA over grey 0.5: after k shells over a background
// value c0 a pixel holds c_k = 0.5 a (1 + (1 - a) + ... + (1 - a)^(k-1)) + (1 - a)^k c0. Every covered
// pixel must be that for some k >= 1, in colour and alpha (within the 8-bit rounding of each blend): k is
// up to n where a ray crosses the fur once, more near the torus's silhouettes, where it crosses the
// shells of two sides.
TEST_F(ShellRendererTest, FloorIsAConstantColourOverEveryShell) {
    Scene scene(ctx());
    const engine::FurAsset fur(ctx(), synthetic_bake(false));
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R8G8B8A8_UNORM);
    engine::Frame skin_only = scene.frame;
    skin_only.shells = 0;
    const auto skin = engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, skin_only);
    engine::Frame floor_frame = scene.frame;
    floor_frame.shading = engine::ShellShading::floor;
    const auto floor = engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, floor_frame);
    const double a = shader::SHELL_FLOOR_ALPHA;
    size_t checked = 0;
    for (size_t i = 0; i < floor.size(); i += 4) {
        if (floor[i + 3] == std::byte{0}) {
            EXPECT_EQ(skin[i + 3], std::byte{0}) << "the floor leaves no skin pixel uncovered";
            continue;
        }
        const double c0 = double(skin[i]) / 255.0;
        const double alpha0 = double(skin[i + 3]) / 255.0;
        bool matched = false;
        double c = c0, alpha = alpha0;
        for (uint32_t k = 1; k <= 4 * scene.frame.shells && !matched; ++k) {
            c = 0.5 * a + (1.0 - a) * c;
            alpha = a + (1.0 - a) * alpha;
            // Each blend rounds to 8 bits: allow half a step per layer.
            const double tolerance = (0.5 * std::min(k, 16u) + 1.0) / 255.0;
            matched = std::abs(double(floor[i]) / 255.0 - c) <= tolerance &&
                      std::abs(double(floor[i + 3]) / 255.0 - alpha) <= tolerance;
        }
        EXPECT_TRUE(matched) << "pixel " << i / 4 << ": " << int(floor[i]) << ", alpha " << int(floor[i + 3])
                             << " over " << int(skin[i]) << ", alpha " << int(skin[i + 3]);
        ++checked;
    }
    EXPECT_GT(checked, size_t(kWidth * kHeight / 20));
}

TEST_F(ShellRendererTest, TorusHasFurAndBackground) {
    Scene scene(ctx());
    const engine::FurAsset fur(ctx(), synthetic_bake(true));
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R8G8B8A8_UNORM);

    const auto furry = engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, scene.frame);
    engine::Frame skin_only = scene.frame;
    skin_only.shells = 0;
    const auto skin = engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, skin_only);

    size_t fur_pixels = 0; // covered by shells alone, outside the skin's silhouette
    size_t changed = 0;    // inside the silhouette, changed by the shells
    for (size_t i = 0; i < furry.size(); i += 4) {
        const bool skin_covered = skin[i + 3] != std::byte{0};
        fur_pixels += !skin_covered && furry[i + 3] != std::byte{0} ? 1 : 0;
        changed += skin_covered && (furry[i] != skin[i] || furry[i + 1] != skin[i + 1]) ? 1 : 0;
    }
    EXPECT_GT(fur_pixels, size_t(0));
    EXPECT_GT(changed, size_t(0));
    EXPECT_GT(count_alpha(furry, false), size_t(kWidth * kHeight / 5));
}

TEST_F(ShellRendererTest, HalfFloatTargetAndUnitAxes) {
    Scene scene(ctx());
    engine::StorageOptions storage;
    storage.axes = engine::AxisEncoding::unit_vector;
    const engine::FurAsset fur(ctx(), synthetic_bake(true), storage);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);
    const auto image = engine::render_to_image(ctx(), renderer, target, scene.gpu_mesh, fur, scene.frame);
    EXPECT_EQ(image.size(), size_t(kWidth) * kHeight * 8);
}

} // namespace
} // namespace pelt::test
