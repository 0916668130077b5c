// Shell opacity (docs/rendering.md "Shell opacity") with a known answer: fur of one uniform density rho
// over the plane, drawn with the fill shading (each shell's colour is its alpha) over a skin that PRT
// shades black (all lobes zero). Along one pixel's ray every shell sees the same view direction, so the
// medium opacity composites to the whole fur's 1 - exp(-rho r H |A v| / |v.n|) (shell_medium_opacity)
// whatever the shell count, and the coverage opacity to 1 - (1 - rho)^n. Both are checked per pixel
// against the CPU formulas, for shell counts below, at and above the level count and an anisotropic
// tiling; the cases where the two modes give different answers make the check fail for the wrong mode.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/gtc/packing.hpp>
#include <glm/mat4x4.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/error.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kWidth = 96;
constexpr uint32_t kHeight = 72;
constexpr float kDensity = 0.05f;

// Uniform density, every lobe zero (so PRT shades the skin black), 8 x 8 x 4 voxels, 3 bands.
bake::BakeResult uniform_bake() {
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.config.volume.size = {8, 8, 4};
    bake.config.transfer.bands = 3;
    const uint64_t voxels = bake.config.voxel_count();
    bake.density.assign(voxels, kDensity);
    bake.sh.assign(voxels * bake.config.coeff_count(), 0.0f);
    bake.lobes.assign(voxels * bake.config.lobe_floats(), 0.0f);
    for (uint64_t v = 0; v < voxels; ++v) {
        for (uint32_t l = 1; l < 3; ++l) {
            bake.lobes[v * bake.config.lobe_floats() + 4 * l] = 1.0f; // axis +z, g* = 0
        }
    }
    return bake;
}

class ShellOpacityTest : public VulkanTest {};

TEST_F(ShellOpacityTest, UniformFurCompositesToTheMediumsOpacityWhateverTheShellCount) {
    const bake::BakeResult bake = uniform_bake();
    const engine::FurAsset fur(ctx(), bake);
    const engine::Mesh plane = engine::make_plane(2.0f);
    const engine::MeshGpu mesh(ctx(), plane);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);

    engine::Frame frame;
    frame.view_projection =
        engine::view_projection(engine::default_camera(mesh.bounds_min(), mesh.bounds_max()),
                                float(kWidth) / kHeight, mesh.bounds_min(), mesh.bounds_max());
    frame.lighting = engine::default_lighting(3);
    frame.shading = engine::ShellShading::fill;
    frame.fur_length = 0.05f;
    // Volume units per world unit: 7 / 2 along u, 14 / 2 along v, 0.5 / 0.05 = 10 along the normal.
    frame.tiling = {7.0f, 14.0f};
    const glm::vec2 anisotropy =
        engine::fur_anisotropy(mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    EXPECT_NEAR(anisotropy.x, 0.35f, 1e-6f);
    EXPECT_NEAR(anisotropy.y, 0.70f, 1e-6f);
    const float optical_height = bake.config.transfer.extinction * bake.config.volume.height;

    const glm::dmat4 inverse = glm::inverse(glm::dmat4(frame.view_projection));
    const auto unproject = [&](double x, double y, double z) {
        const glm::dvec4 p = inverse * glm::dvec4(x, y, z, 1.0);
        return glm::dvec3(p) / p.w;
    };
    for (const engine::ShellOpacity opacity :
         {engine::ShellOpacity::medium, engine::ShellOpacity::coverage}) {
        for (const uint32_t shells : {3u, 4u, 16u, 40u}) {
            frame.opacity = opacity;
            frame.shells = shells;
            const std::vector<std::byte> image =
                engine::render_to_image(ctx(), renderer, target, mesh, fur, frame);
            const auto* halves = reinterpret_cast<const uint16_t*>(image.data());
            size_t checked = 0;
            double worst = 0.0;
            double mean_expected = 0.0;
            for (uint32_t y = 0; y < kHeight; ++y) {
                for (uint32_t x = 0; x < kWidth; ++x) {
                    // The pixel centre's ray; checked where it crosses the skin and the outermost shell well
                    // inside the square (0.05 from its edges), so every shell of the ray covers the pixel.
                    const glm::dvec3 near =
                        unproject(2.0 * (x + 0.5) / kWidth - 1.0, 2.0 * (y + 0.5) / kHeight - 1.0, 0.0);
                    const glm::dvec3 far =
                        unproject(2.0 * (x + 0.5) / kWidth - 1.0, 2.0 * (y + 0.5) / kHeight - 1.0, 1.0);
                    const glm::dvec3 d = glm::normalize(far - near);
                    bool inside = d.z < 0.0;
                    for (const double h : {0.0, double(frame.fur_length)}) {
                        const glm::dvec3 p = near + (h - near.z) / d.z * d;
                        inside = inside && std::abs(p.x) < 0.95 && std::abs(p.y) < 0.95;
                    }
                    if (!inside) {
                        continue;
                    }
                    // The view vector in the plane's tangent frame (t = +x, b = +y, n = +z) is -d.
                    double expected = 0.0;
                    if (opacity == engine::ShellOpacity::medium) {
                        const float one = shader::shell_medium_opacity(kDensity, optical_height, 1u,
                                                                       glm::vec3(-d), anisotropy);
                        expected = one; // one slab of the whole fur: the composite of n thinner ones
                    } else {
                        expected = 1.0 - std::pow(1.0 - kDensity, double(shells));
                    }
                    const double got = glm::unpackHalf1x16(halves[4 * (size_t(y) * kWidth + x)]);
                    worst = std::max(worst, std::abs(got - expected));
                    mean_expected += expected;
                    ++checked;
                }
            }
            ASSERT_GT(checked, size_t(kWidth * kHeight / 10));
            mean_expected /= double(checked);
            // Each blend rounds to half precision (2^-11 relative at most, values <= 1): n + 1 roundings.
            const double tolerance = (shells + 1) * std::ldexp(1.0, -11) + 1e-4;
            EXPECT_LE(worst, tolerance) << (opacity == engine::ShellOpacity::medium ? "medium" : "coverage")
                                        << ", " << shells << " shells, mean expected " << mean_expected;
        }
    }
}

// The composite of n slabs equals one slab of the whole fur on the CPU too, and the formula has its
// limits: the path along the normal is the slab's thickness, a grazing view is capped at
// SHELL_MAX_PATH_RATIO thicknesses, a zero view vector gives the cap instead of NaN.
TEST(ShellOpacityFormula, SlabsCompositeAndTheCapHolds) {
    const glm::vec2 iso(1.0f);
    EXPECT_NEAR(shader::shell_medium_opacity(0.5f, 16.0f, 16u, glm::vec3(0, 0, 2), iso),
                1.0f - std::exp(-0.5f), 1e-6f);
    const glm::vec3 oblique = glm::normalize(glm::vec3(1.0f, 0.5f, 0.3f));
    for (const uint32_t n : {1u, 2u, 7u, 64u}) {
        const float a = shader::shell_medium_opacity(0.02f, 16.0f, n, oblique, iso);
        EXPECT_NEAR(1.0 - std::pow(1.0 - double(a), double(n)), 1.0 - std::exp(-0.02 * 16.0 / oblique.z), 1e-5)
            << n;
    }
    const float capped = shader::shell_medium_opacity(0.01f, 16.0f, 16u, glm::vec3(1, 0, 0), iso);
    EXPECT_NEAR(capped, 1.0f - std::exp(-0.01f * 1.0f * shader::SHELL_MAX_PATH_RATIO), 1e-6f);
    EXPECT_EQ(shader::shell_medium_opacity(0.01f, 16.0f, 16u, glm::vec3(0.0f), iso), capped);
    EXPECT_EQ(shader::shell_medium_opacity(0.0f, 16.0f, 16u, oblique, iso), 0.0f);
    // Anisotropy stretches the tangent part of the path only.
    EXPECT_NEAR(shader::shell_medium_opacity(0.1f, 16.0f, 1u, glm::vec3(3, 0, 4), glm::vec2(2.0f, 1.0f)),
                1.0f - std::exp(-0.1f * 16.0f * std::sqrt(36.0f + 16.0f) / 4.0f), 1e-5f);
}

TEST(CameraEye, PerspectiveAndOrthographic) {
    engine::Camera camera;
    camera.eye = {1.0f, -2.0f, 3.0f};
    camera.target = {0.2f, 0.1f, -0.3f};
    const glm::mat4 vp = engine::view_projection(camera, 1.5f, glm::vec3(-1.0f), glm::vec3(1.0f));
    const glm::vec4 eye = engine::camera_eye(vp);
    EXPECT_EQ(eye.w, 1.0f);
    EXPECT_NEAR(glm::length(glm::vec3(eye) - camera.eye), 0.0f, 1e-4f);
    // An orthographic projection looking down -z: the camera is towards +z, at infinity.
    const glm::mat4 ortho = glm::mat4(glm::vec4(1, 0, 0, 0), glm::vec4(0, -1, 0, 0),
                                      glm::vec4(0, 0, -0.1f, 0), glm::vec4(0, 0, 0.5f, 1));
    const glm::vec4 far_eye = engine::camera_eye(ortho);
    EXPECT_EQ(far_eye.w, 0.0f);
    EXPECT_NEAR(far_eye.z, 1.0f, 1e-6f);
    EXPECT_THROW(engine::camera_eye(glm::mat4(0.0f)), Error);
}

} // namespace
} // namespace pelt::test
