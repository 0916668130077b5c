// Shell opacity (docs/rendering.md "Shell opacity") with a known answer: fur whose density is uniform
// within each level (and differs between levels, one of them empty) over the plane, drawn with the fill
// shading (each shell's colour is its alpha) over a skin that PRT shades black (all lobes zero). Along one
// pixel's ray every shell sees the same view direction, so the medium opacity composites to the whole
// fur's 1 - exp(-r H |A v| / |v.n| * sum_k rho_k / Z) (shell_medium_opacity) whatever the shell count,
// fewer shells than levels (the shell LOD) included, and the coverage opacity to 1 - prod_i (1 - rho of
// shell i's level). Both are checked per pixel against the CPU formulas, for shell counts below, at and
// above the level count and an anisotropic tiling; the two modes give different answers, so the check
// fails for the wrong mode. The parallax's shifted fetches are checked the same way against their CPU twin.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/gtc/packing.hpp>
#include <glm/mat4x4.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kWidth = 96;
constexpr uint32_t kHeight = 72;
// Level k's density; level 1 is empty.
constexpr float kDensity[4] = {0.08f, 0.0f, 0.03f, 0.06f};

// Density uniform per level (kDensity), every lobe zero (so PRT shades the skin black), 8 x 8 x 4 voxels,
// 3 bands.
bake::BakeResult uniform_bake() {
    return filled_bake({8, 8, 4}, 3, [](uint32_t, uint32_t, uint32_t k, float& density, float* lobe) {
        density = kDensity[k];
        for (uint32_t l = 1; l < 3; ++l) {
            lobe[4 * l] = 1.0f; // axis +z, g* = 0
        }
    });
}

// The scene both image tests draw: the plane under pelt render's default camera, fur 0.05 long, tiled
// 7 x 14 (volume units per world unit: 7 / 2 along u, 14 / 2 along v, 0.5 / 0.05 = 10 along the normal).
engine::Frame plane_frame(const engine::MeshGpu& mesh) {
    engine::Frame frame;
    frame.view_projection =
        engine::view_projection(engine::default_camera(mesh.bounds_min(), mesh.bounds_max()),
                                float(kWidth) / kHeight, mesh.bounds_min(), mesh.bounds_max());
    frame.fur_length = 0.05f;
    frame.tiling = {7.0f, 14.0f};
    return frame;
}

// Pixel (x, y)'s centre ray: its point on the near plane and its unit direction.
struct PixelRay {
    glm::dvec3 origin;
    glm::dvec3 direction;
};

// Pixel (x, y)'s centre ray, when it crosses the skin and the outermost shell well inside the square (0.05
// from its edges), so that every shell along it covers the pixel; nullopt otherwise.
std::optional<PixelRay> ray_through_fur(const engine::Frame& frame, uint32_t x, uint32_t y) {
    const glm::dmat4 inverse = glm::inverse(glm::dmat4(frame.view_projection));
    const auto unproject = [&](double z) {
        const glm::dvec4 p =
            inverse * glm::dvec4(2.0 * (x + 0.5) / kWidth - 1.0, 2.0 * (y + 0.5) / kHeight - 1.0, z, 1.0);
        return glm::dvec3(p) / p.w;
    };
    const glm::dvec3 near = unproject(0.0);
    const glm::dvec3 d = glm::normalize(unproject(1.0) - near);
    if (!(d.z < 0.0)) {
        return std::nullopt;
    }
    for (const double h : {0.0, double(frame.fur_length)}) {
        const glm::dvec3 p = near + (h - near.z) / d.z * d;
        if (!(std::abs(p.x) < 0.95 && std::abs(p.y) < 0.95)) {
            return std::nullopt;
        }
    }
    return PixelRay{near, d};
}

class ShellOpacityTest : public VulkanTest {};

TEST_F(ShellOpacityTest, LayeredFurCompositesToTheMediumsOpacityWhateverTheShellCount) {
    const bake::BakeResult bake = uniform_bake();
    const engine::FurAsset fur(ctx(), bake);
    const engine::Mesh plane = engine::make_plane(2.0f);
    const engine::MeshGpu mesh(ctx(), plane);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);

    engine::Frame frame = plane_frame(mesh);
    frame.lighting = engine::default_lighting(3);
    frame.shading = engine::ShellShading::fill;
    const glm::vec2 anisotropy =
        engine::fur_anisotropy(mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    EXPECT_NEAR(anisotropy.x, 0.35f, 1e-6f);
    EXPECT_NEAR(anisotropy.y, 0.70f, 1e-6f);
    const float optical_height = bake.config.transfer.extinction * bake.config.volume.height;

    for (const engine::ShellOpacity opacity :
         {engine::ShellOpacity::medium, engine::ShellOpacity::coverage}) {
        for (const uint32_t shells : {1u, 2u, 3u, 4u, 5u, 16u, 40u}) {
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
                    const std::optional<PixelRay> ray = ray_through_fur(frame, x, y);
                    if (!ray) {
                        continue;
                    }
                    const glm::dvec3 d = ray->direction;
                    // The view vector in the plane's tangent frame (t = +x, b = +y, n = +z) is -d.
                    double expected = 0.0;
                    if (opacity == engine::ShellOpacity::medium) {
                        // One slab of the whole fur: the composite of n thinner ones.
                        const float column = (kDensity[0] + kDensity[1] + kDensity[2] + kDensity[3]) / 4.0f;
                        expected =
                            shader::shell_medium_opacity(column, optical_height, glm::vec3(-d), anisotropy);
                    } else {
                        double clear = 1.0;
                        for (uint32_t i = 0; i < shells; ++i) {
                            clear *= 1.0 - kDensity[shader::shell_level(i, shells, 4u)];
                        }
                        expected = 1.0 - clear;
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

// The shell LOD's lighting: a slab spanning several levels is lit with the lobes of the level nearest the
// mean level index weighted by what each level adds to the pixel (front to back, outer level first).
// Level k's lobes here are g*_0 = (k + 1) / 4 and nothing else, under a constant sky, so a shell's radiance
// names the level it was lit with: with albedo a and sky radiance c, radiance = a c g*_0 (shade_prt's
// band 0, g*_0 Y_00 L_00 with L_00 = c sqrt(4 pi)). Checked per pixel against the CPU composite for 1, 2
// and 3 shells over the 4 levels (and 4 and 8, where every slab lies inside one level).
TEST_F(ShellOpacityTest, LodSlabsAreLitWithTheirWeightedLevel) {
    constexpr float kLayered[4] = {0.08f, 0.02f, 0.05f, 0.03f};
    bake::BakeResult bake = uniform_bake();
    const uint32_t floats = bake.config.lobe_floats();
    for (uint64_t v = 0; v < bake.density.size(); ++v) {
        const uint32_t k = uint32_t(v / 64);
        bake.density[v] = kLayered[k];
        bake.lobes[v * floats] = float(k + 1) / 4.0f;
    }
    const engine::FurAsset fur(ctx(), bake, {engine::Precision::float32, engine::AxisEncoding::unit_vector});
    const engine::Mesh plane = engine::make_plane(2.0f);
    const engine::MeshGpu mesh(ctx(), plane);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame = plane_frame(mesh);
    const float sky = 0.5f;
    frame.lighting = engine::constant_ambient(glm::vec3(sky), 3);
    frame.albedo = glm::vec3(1.0f);
    const glm::vec2 anisotropy =
        engine::fur_anisotropy(mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    const float optical_height = bake.config.transfer.extinction * bake.config.volume.height;
    const auto level_radiance = [&](uint32_t k) { return double(sky) * (k + 1) / 4.0; };
    for (const uint32_t shells : {1u, 2u, 3u, 4u, 8u}) {
        frame.shells = shells;
        const std::vector<std::byte> image =
            engine::render_to_image(ctx(), renderer, target, mesh, fur, frame);
        const auto* halves = reinterpret_cast<const uint16_t*>(image.data());
        size_t checked = 0;
        double worst = 0.0;
        for (uint32_t y = 0; y < kHeight; ++y) {
            for (uint32_t x = 0; x < kWidth; ++x) {
                const std::optional<PixelRay> ray = ray_through_fur(frame, x, y);
                if (!ray) {
                    continue;
                }
                const glm::dvec3 d = ray->direction;
                const float depth_per_column =
                    optical_height * shader::shell_path_ratio(glm::vec3(-d), anisotropy);
                // Outer shell first: what reaches the camera.
                double radiance = 0.0;
                double clear = 1.0;
                for (uint32_t i = shells; i-- > 0;) {
                    const uint32_t k0 = shader::shell_first_level(i, shells, 4u);
                    const uint32_t k1 = shader::shell_last_level(i, shells, 4u);
                    double slab_clear = 1.0;
                    double weight = 0.0;
                    double weighted = 0.0;
                    for (uint32_t k = k1 + 1; k-- > k0;) {
                        const double t =
                            std::exp(-double(kLayered[k]) * shader::shell_level_overlap(k, i, shells, 4u) *
                                     depth_per_column);
                        weight += slab_clear * (1.0 - t);
                        weighted += slab_clear * (1.0 - t) * k;
                        slab_clear *= t;
                    }
                    const uint32_t lit = k0 == k1 ? k0 : uint32_t(std::floor(weighted / weight + 0.5));
                    radiance += clear * (1.0 - slab_clear) * level_radiance(lit);
                    clear *= slab_clear;
                }
                radiance += clear * level_radiance(0); // the skin: level 0's lobes
                const double got = glm::unpackHalf1x16(halves[4 * (size_t(y) * kWidth + x)]);
                worst = std::max(worst, std::abs(got - radiance));
                ++checked;
            }
        }
        ASSERT_GT(checked, size_t(kWidth * kHeight / 10));
        EXPECT_LE(worst, (shells + 1) * std::ldexp(1.0, -11) * sky + 1e-4) << shells << " shells";
    }
}

// The fragments' own stretch (shell_local_anisotropy, docs/rendering.md "The fur's local metric"): the
// plane with its u squeezed into [0, 1/4] on the left half and stretched over [1/4, 1] on the right
// (world units per u: 4 and 4/3, per v 2), so the fur's stretch along u is 3 times larger on the left
// than on the right and neither is the mesh's mean. Each pixel whose ray crosses the fur inside one half
// has the medium's opacity with that half's stretch; with the mean the check fails (asserted below).
TEST_F(ShellOpacityTest, LocalStretchFollowsTheUvMap) {
    const bake::BakeResult bake = uniform_bake();
    const engine::FurAsset fur(ctx(), bake);
    engine::Mesh plane = engine::make_plane(2.0f); // 8 x 8 cells: a vertex column at u = 1/2
    for (glm::vec2& uv : plane.uvs) {
        uv.x = uv.x < 0.5f ? 0.5f * uv.x : 0.25f + 1.5f * (uv.x - 0.5f);
    }
    const engine::MeshGpu mesh(ctx(), plane);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame = plane_frame(mesh);
    frame.lighting = engine::default_lighting(3);
    frame.shading = engine::ShellShading::fill;
    frame.shells = 4;
    // isotropic_tile = fur_length * tile / height = 0.1; a tile is 4 / 7 (left) or 4 / 21 (right) wide
    // along u and 2 / 14 along v.
    const float isotropic_tile = frame.fur_length * fur.tile() / fur.height();
    const glm::vec2 left(isotropic_tile / (4.0f / 7.0f), isotropic_tile / (2.0f / 14.0f));
    const glm::vec2 right(isotropic_tile / (4.0f / 21.0f), left.y);
    const glm::vec2 mean =
        engine::fur_anisotropy(mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    EXPECT_NEAR(left.x, 0.175f, 1e-6f);
    EXPECT_NEAR(right.x, 0.525f, 1e-6f);
    const float optical_height = bake.config.transfer.extinction * bake.config.volume.height;
    const float column = (kDensity[0] + kDensity[1] + kDensity[2] + kDensity[3]) / 4.0f;
    const std::vector<std::byte> image = engine::render_to_image(ctx(), renderer, target, mesh, fur, frame);
    const auto* halves = reinterpret_cast<const uint16_t*>(image.data());
    size_t checked[2] = {0, 0};
    size_t mean_would_fail = 0;
    double worst = 0.0;
    const double tolerance = (frame.shells + 1) * std::ldexp(1.0, -11) + 1e-4;
    for (uint32_t y = 0; y < kHeight; ++y) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            const std::optional<PixelRay> ray = ray_through_fur(frame, x, y);
            if (!ray) {
                continue;
            }
            // Which half the ray crosses the fur in: the x of its skin and outer-shell points, 0.05 from
            // the seam.
            const glm::dvec3 near = ray->origin;
            const glm::dvec3 d = ray->direction;
            const double x_skin = (near + (0.0 - near.z) / d.z * d).x;
            const double x_top = (near + (frame.fur_length - near.z) / d.z * d).x;
            const int half = x_skin < -0.05 && x_top < -0.05 ? 0 : (x_skin > 0.05 && x_top > 0.05 ? 1 : -1);
            if (half < 0) {
                continue;
            }
            const glm::vec3 view(-d);
            const double expected =
                shader::shell_medium_opacity(column, optical_height, view, half == 0 ? left : right);
            const double got = glm::unpackHalf1x16(halves[4 * (size_t(y) * kWidth + x)]);
            worst = std::max(worst, std::abs(got - expected));
            mean_would_fail +=
                std::abs(got - shader::shell_medium_opacity(column, optical_height, view, mean)) > tolerance;
            ++checked[half];
        }
    }
    ASSERT_GT(checked[0], size_t(kWidth * kHeight / 40));
    ASSERT_GT(checked[1], size_t(kWidth * kHeight / 40));
    EXPECT_LE(worst, tolerance);
    EXPECT_GT(mean_would_fail, (checked[0] + checked[1]) / 2);
}

// The composite of n slabs equals one slab of the whole fur on the CPU too, and the formula has its
// limits: the path along the normal is the slab's thickness, a grazing view is capped at
// SHELL_MAX_PATH_RATIO thicknesses, a zero view vector gives the cap instead of NaN.
TEST(ShellOpacityFormula, SlabsCompositeAndTheCapHolds) {
    const glm::vec2 iso(1.0f);
    EXPECT_NEAR(shader::shell_medium_opacity(0.5f / 16.0f, 16.0f, glm::vec3(0, 0, 2), iso),
                1.0f - std::exp(-0.5f), 1e-6f);
    const glm::vec3 oblique = glm::normalize(glm::vec3(1.0f, 0.5f, 0.3f));
    for (const uint32_t n : {1u, 2u, 7u, 64u}) {
        const float a = shader::shell_medium_opacity(0.02f / float(n), 16.0f, oblique, iso);
        EXPECT_NEAR(1.0 - std::pow(1.0 - double(a), double(n)), 1.0 - std::exp(-0.02 * 16.0 / oblique.z),
                    1e-5)
            << n;
    }
    const float capped = shader::shell_medium_opacity(0.01f / 16.0f, 16.0f, glm::vec3(1, 0, 0), iso);
    EXPECT_NEAR(capped, 1.0f - std::exp(-0.01f * shader::SHELL_MAX_PATH_RATIO), 1e-6f);
    EXPECT_EQ(shader::shell_medium_opacity(0.01f / 16.0f, 16.0f, glm::vec3(0.0f), iso), capped);
    EXPECT_EQ(shader::shell_medium_opacity(0.0f, 16.0f, oblique, iso), 0.0f);
    // Anisotropy stretches the tangent part of the path only.
    EXPECT_NEAR(shader::shell_medium_opacity(0.1f, 16.0f, glm::vec3(3, 0, 4), glm::vec2(2.0f, 1.0f)),
                1.0f - std::exp(-0.1f * 16.0f * std::sqrt(36.0f + 16.0f) / 4.0f), 1e-5f);
}

// The slabs of n shells tile the fur height: for every n and Z the overlaps of each shell with its
// levels sum to 1/n, the levels of consecutive shells meet, and each level's overlaps over all shells sum
// to 1/Z; a shell inside one level holds the level of its centre (shell_level).
// shell_local_anisotropy on the CPU: a triangle whose tile is 0.4 long along u and 0.25 along v, seen
// through screen axes that mix u and v (any invertible duv/dx, duv/dy gives the same answer), and the
// fallback for a degenerate uv map (zero determinant) and a zero-length tile (an infinite stretch).
TEST(ShellOpacityFormula, LocalStretchFromScreenDerivatives) {
    const glm::vec3 dp_du(0.4f * 0.6f, 0.4f * 0.8f, 0.0f); // a tile's object-space extent along u
    const glm::vec3 dp_dv(-0.25f * 0.8f, 0.25f * 0.6f, 0.0f);
    const glm::vec2 fallback(7.0f, 9.0f);
    const float isotropic_tile = 0.1f;
    for (const glm::mat2 screen :
         {glm::mat2(1.0f), glm::mat2(0.3f, -0.2f, 0.5f, 0.7f), glm::mat2(0.0f, 2.0f, -1.5f, 0.1f)}) {
        // Columns: duv/dx and duv/dy; dp/dx = dp/du du/dx + dp/dv dv/dx.
        const glm::vec2 duv_dx = screen[0];
        const glm::vec2 duv_dy = screen[1];
        const glm::vec3 dp_dx = dp_du * duv_dx.x + dp_dv * duv_dx.y;
        const glm::vec3 dp_dy = dp_du * duv_dy.x + dp_dv * duv_dy.y;
        const glm::vec2 a =
            shader::shell_local_anisotropy(dp_dx, dp_dy, duv_dx, duv_dy, isotropic_tile, fallback);
        EXPECT_NEAR(a.x, 0.1f / 0.4f, 1e-5f);
        EXPECT_NEAR(a.y, 0.1f / 0.25f, 1e-5f);
    }
    // uv constant along the screen's y: no solution.
    EXPECT_EQ(shader::shell_local_anisotropy(dp_du, dp_dv, glm::vec2(1.0f, 0.0f), glm::vec2(0.0f),
                                             isotropic_tile, fallback),
              fallback);
    // A uv map whose u does not move the point: the tile has zero length, the stretch is infinite.
    EXPECT_EQ(shader::shell_local_anisotropy(glm::vec3(0.0f), dp_dv, glm::vec2(1.0f, 0.0f),
                                             glm::vec2(0.0f, 1.0f), isotropic_tile, fallback),
              fallback);
}

TEST(ShellOpacityFormula, SlabsTileTheLevels) {
    for (const uint32_t levels : {1u, 3u, 4u, 16u, 64u}) {
        for (const uint32_t n : {1u, 2u, 3u, 5u, 15u, 16u, 17u, 40u, 1024u}) {
            std::vector<double> per_level(levels, 0.0);
            for (uint32_t i = 0; i < n; ++i) {
                const uint32_t k0 = shader::shell_first_level(i, n, levels);
                const uint32_t k1 = shader::shell_last_level(i, n, levels);
                ASSERT_LE(k0, k1);
                ASSERT_LT(k1, levels);
                if (i + 1 < n) {
                    const uint32_t next = shader::shell_first_level(i + 1, n, levels);
                    EXPECT_TRUE(next == k1 || next == k1 + 1)
                        << levels << " levels, " << n << " shells, " << i;
                }
                if (k0 == k1) {
                    EXPECT_EQ(k0, shader::shell_level(i, n, levels));
                }
                double sum = 0.0;
                for (uint32_t k = k0; k <= k1; ++k) {
                    const double o = shader::shell_level_overlap(k, i, n, levels);
                    EXPECT_GT(o, 0.0);
                    sum += o;
                    per_level[k] += o;
                }
                EXPECT_NEAR(sum, 1.0 / n, 1e-6) << levels << " levels, " << n << " shells, shell " << i;
            }
            for (uint32_t k = 0; k < levels; ++k) {
                EXPECT_NEAR(per_level[k], 1.0 / levels, 1e-5)
                    << levels << " levels, " << n << " shells, level " << k;
            }
        }
    }
}

// The renderer's specialised pipeline for slabs inside one level (SHELL_SPEC_ONE_LEVEL_SLABS) is chosen
// by shell_slabs_in_one_level: it must hold exactly when no slab spans two levels.
TEST(ShellOpacityFormula, OneLevelSlabsExactlyWhenTheLevelsDivideTheShells) {
    size_t specialised = 0;
    for (uint32_t levels = 1; levels <= 32; ++levels) {
        for (uint32_t n = 1; n <= 96; ++n) {
            bool every_slab_in_one_level = true;
            for (uint32_t i = 0; i < n; ++i) {
                if (shader::shell_first_level(i, n, levels) != shader::shell_last_level(i, n, levels)) {
                    every_slab_in_one_level = false;
                    break;
                }
                // The specialised shader lights the slab with the shell's level (shell.vert's).
                EXPECT_EQ(shader::shell_first_level(i, n, levels), shader::shell_level(i, n, levels));
            }
            EXPECT_EQ(shader::shell_slabs_in_one_level(n, levels), every_slab_in_one_level)
                << n << " shells, " << levels << " levels";
            specialised += every_slab_in_one_level ? 1 : 0;
        }
    }
    EXPECT_GT(specialised, size_t(96)); // at least n = Z, 2 Z, ... for each Z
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

// The fur of the CPU-twin tests below: a density that varies along both tile axes (two periods of a sine
// per tile along u, one of a cosine along v, a different offset per level) over kVaryingZ levels; the mean
// keeps the composite near half opaque at the test's view, where it is most sensitive to the density.
constexpr uint32_t kVaryingX = 32;
constexpr uint32_t kVaryingY = 32;
constexpr uint32_t kVaryingZ = 4;
constexpr double kTwoPi = 6.283185307179586;
constexpr double kVaryingMean = 0.045;
constexpr double kAlongU = 0.02;
constexpr double kAlongV = 0.015;

float varying_density(uint32_t i, uint32_t j, uint32_t k) {
    return float(kVaryingMean + kAlongU * std::sin(kTwoPi * (2.0 * (i + 0.5) / kVaryingX + 0.25 * k)) +
                 kAlongV * std::cos(kTwoPi * ((j + 0.5) / kVaryingY + 0.1 * k)));
}

bake::BakeResult varying_bake() {
    return filled_bake({kVaryingX, kVaryingY, kVaryingZ}, 3,
                       [](uint32_t i, uint32_t j, uint32_t k, float& density, float* lobe) {
                           density = varying_density(i, j, k);
                           for (uint32_t l = 1; l < 3; ++l) {
                               lobe[4 * l] = 1.0f; // axis +z, g* = 0
                           }
                       });
}

// The bilinear fetch of the varying fur's level k at tiled uv with repeat wrapping, texel centres at
// (i + 1/2) / X, in double.
double varying_fetch(glm::dvec2 uv, uint32_t k) {
    const double s = uv.x * kVaryingX - 0.5;
    const double t = uv.y * kVaryingY - 0.5;
    const double i0 = std::floor(s);
    const double j0 = std::floor(t);
    const double fs = s - i0;
    const double ft = t - j0;
    const auto texel = [&](double i, double j) {
        const auto wrap = [](double a, uint32_t n) {
            return uint32_t(a - std::floor(a / double(n)) * double(n)) % n;
        };
        return double(varying_density(wrap(i, kVaryingX), wrap(j, kVaryingY), k));
    };
    return (1.0 - ft) * ((1.0 - fs) * texel(i0, j0) + fs * texel(i0 + 1.0, j0)) +
           ft * ((1.0 - fs) * texel(i0, j0 + 1.0) + fs * texel(i0 + 1.0, j0 + 1.0));
}

// The largest change of the varying fur's density between neighbouring texels (its sines' amplitudes
// times their phase steps).
constexpr double kVaryingMaxStep = kAlongU * kTwoPi * 2.0 / kVaryingX + kAlongV * kTwoPi / kVaryingY;

// The plane's tiled uv where pixel ray `ray` crosses height h (plane_frame's exact uv map).
glm::dvec2 plane_uv(const engine::Frame& frame, const PixelRay& ray, double h) {
    const glm::dvec3 p = ray.origin + (h - ray.origin.z) / ray.direction.z * ray.direction;
    return glm::dvec2(((p.x / 2.0) + 0.5) * frame.tiling.x, ((p.y / 2.0) + 0.5) * frame.tiling.y);
}

// The parallax (docs/rendering.md "Parallax") against its CPU twin: a fur whose density varies along both
// tile axes (a sine across u, a cosine across v, a different offset per level) over the plane, drawn with
// the fill shading at n = Z shells (each slab inside its level), so a shell's alpha is
// 1 - exp(-rho / n * r H * path) with rho the density where the shell reads it. With the parallax each
// shell reads at its tiled uv plus shell_parallax_shift, the offset along the view by the emission centre
// of the path's optical depth from the density at the shell point, taken to uv through the plane's exact
// uv map (u = x / 2 + 1/2, v = y / 2 + 1/2, tiled 7 x 14); the GPU takes it through the fragment's screen
// derivatives. The CPU composites the shells' alphas from the bilinear fetches of the same texels. The
// shift is large enough that the composite without it differs from the GPU's by more than the tolerance
// on most pixels, so a parallax dropped or reversed fails.
TEST_F(ShellOpacityTest, ParallaxShiftsTheFetchesAsItsCpuTwin) {
    constexpr uint32_t kZ = kVaryingZ;
    const bake::BakeResult bake = varying_bake();
    const engine::FurAsset fur(ctx(), bake, {engine::Precision::float32, engine::AxisEncoding::unit_vector});
    const engine::Mesh plane = engine::make_plane(2.0f);
    const engine::MeshGpu mesh(ctx(), plane);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame = plane_frame(mesh);
    frame.lighting = engine::default_lighting(3);
    frame.shading = engine::ShellShading::fill;
    frame.shells = kZ;
    frame.parallax = true;
    frame.slab_march = false; // the march replaces the parallax
    const glm::vec2 anisotropy =
        engine::fur_anisotropy(mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    const float optical_height = bake.config.transfer.extinction * bake.config.volume.height;
    const float thickness = frame.fur_length / float(kZ);
    // The plane's uv map, tiled: d(uv)/dx and d(uv)/dy per unit of object space.
    const glm::vec2 duv_dx(frame.tiling.x / 2.0f, 0.0f);
    const glm::vec2 duv_dy(0.0f, frame.tiling.y / 2.0f);
    const auto fetch = varying_fetch;

    const std::vector<std::byte> image = engine::render_to_image(ctx(), renderer, target, mesh, fur, frame);
    const auto* halves = reinterpret_cast<const uint16_t*>(image.data());
    // Each blend rounds to half precision (2^-11 relative at most, values <= 1): n + 1 roundings; the
    // device's bilinear weights are fixed point (8 bits of sub-texel precision here): a weight off by
    // 2^-9 moves a fetch by 2^-9 of a neighbouring texels' difference (at most the sines' amplitudes
    // times their steps' phase), times the alpha's slope r H path / n on each of the n shells.
    const double max_step = kVaryingMaxStep;
    size_t checked = 0;
    size_t discriminating = 0;
    double worst = 0.0;
    double worst_tolerance = 0.0;
    double largest_shift = 0.0;
    double unshifted_difference = 0.0;
    for (uint32_t y = 0; y < kHeight; ++y) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            const std::optional<PixelRay> ray = ray_through_fur(frame, x, y);
            if (!ray) {
                continue;
            }
            const glm::dvec3 d = ray->direction;
            const glm::vec3 view(-d);
            const float path = shader::shell_path_ratio(view, anisotropy);
            double clear = 1.0;
            double clear_unshifted = 1.0;
            double slope = 0.0;
            for (uint32_t i = 0; i < kZ; ++i) {
                const glm::dvec2 uv = plane_uv(frame, *ray, double(i + 1) / kZ * frame.fur_length);
                const uint32_t k = shader::shell_level(i, kZ, kZ);
                const float depth = float(fetch(uv, k)) / float(kZ) * optical_height * path;
                const glm::vec2 shift =
                    shader::shell_parallax_shift(glm::vec3(1, 0, 0), glm::vec3(0, 1, 0), duv_dx, duv_dy,
                                                 glm::vec3(0, 0, 1), view, thickness, 0.0f, depth);
                largest_shift = std::max(largest_shift, double(glm::length(shift)));
                const double per_density = double(optical_height) * path / kZ;
                clear *= std::exp(-fetch(uv + glm::dvec2(shift), k) * per_density);
                clear_unshifted *= std::exp(-fetch(uv, k) * per_density);
                slope += per_density;
            }
            const double expected = 1.0 - clear;
            const double tolerance = (kZ + 1) * std::ldexp(1.0, -11) + std::ldexp(1.0, -9) * max_step * slope;
            const double got = glm::unpackHalf1x16(halves[4 * (size_t(y) * kWidth + x)]);
            worst = std::max(worst, std::abs(got - expected));
            worst_tolerance = std::max(worst_tolerance, tolerance);
            EXPECT_LE(std::abs(got - expected), tolerance) << "pixel " << x << ", " << y;
            unshifted_difference += std::abs(got - (1.0 - clear_unshifted));
            if (std::abs(got - (1.0 - clear_unshifted)) > 2.0 * tolerance) {
                ++discriminating;
            }
            ++checked;
        }
    }
    ASSERT_GT(checked, size_t(kWidth * kHeight / 10));
    EXPECT_GT(discriminating, checked / 2) << "the unshifted composite must differ beyond the tolerance";
    RecordProperty("worst_alpha_difference", std::to_string(worst));
    RecordProperty("worst_tolerance", std::to_string(worst_tolerance));
    RecordProperty("largest_shift_tiles", std::to_string(largest_shift));
    RecordProperty("mean_unshifted_difference", std::to_string(unshifted_difference / double(checked)));
}

// A pixel's slab march over the plane at n = kVaryingZ shells of `frame`: the path ratio, the path's image in
// uv (shell_path_shift at fraction 1, through the plane's exact uv map), its tap count, and whether the path
// crosses within 1/100 texel of a whole number of the varying fur's texels, where the CPU and the GPU may
// count the taps differently.
struct MarchedPixel {
    double path = 0.0;
    glm::dvec2 across{0.0};
    int taps = 1;
    bool near_whole = false;
};
MarchedPixel marched_pixel(const engine::Frame& frame, glm::vec2 anisotropy, const PixelRay& ray) {
    const glm::vec3 view(-ray.direction);
    const glm::vec2 duv_dx(frame.tiling.x / 2.0f, 0.0f);
    const glm::vec2 duv_dy(0.0f, frame.tiling.y / 2.0f);
    const glm::vec2 texels(kVaryingX, kVaryingY);
    const glm::vec2 across =
        shader::shell_path_shift(glm::vec3(1, 0, 0), glm::vec3(0, 1, 0), duv_dx, duv_dy, glm::vec3(0, 0, 1),
                                 view, frame.fur_length / float(kVaryingZ), 0.0f, 1.0f);
    const double crossed = glm::length(across * texels);
    return {shader::shell_path_ratio(view, anisotropy), glm::dvec2(across),
            shader::shell_slab_taps(across, texels), std::abs(crossed - std::round(crossed)) < 0.01};
}

// The CPU twin of the shader's taps over level k from the shell point uv: their mean density and where
// their emission is centred, as a fraction of the path (each tap's alpha through those in front of it, at
// `per_density` optical depth per unit density over the whole path).
struct SlabTaps {
    double mean = 0.0;
    double centre = 0.0;
};
SlabTaps slab_taps(glm::dvec2 uv, const MarchedPixel& m, uint32_t k, double per_density) {
    double clear = 1.0;
    double emitted = 0.0;
    double centre = 0.0;
    double sum = 0.0;
    for (int j = 0; j < m.taps; ++j) {
        const double f = (j + 0.5) / m.taps;
        const double rho = varying_fetch(uv + m.across * f, k);
        const double a = clear * (1.0 - std::exp(-rho * per_density / m.taps));
        sum += rho;
        emitted += a;
        centre += a * f;
        clear -= a;
    }
    return {sum / m.taps, emitted > 0.0 ? centre / emitted : 0.0};
}

// The slab march (docs/rendering.md "Slab march") against its CPU twin: the varying fur over the plane,
// drawn with the fill shading at n = Z shells, so a shell's alpha is 1 - exp(-rho / n * r H * path) with rho
// the density averaged over shell_slab_taps bilinear fetches along the view's path through the slab, the
// path's image in uv (shell_path_shift at fraction 1) taken through the plane's exact uv map; the GPU takes
// it through the fragment's screen derivatives. At this view the paths cross one to three texels, so
// several tap counts are checked; a pixel whose path crosses within 1/100 texel of a whole number (where the
// two may count taps differently) is left out. The march's average differs from the shell point's density
// by more than the tolerance on most pixels, so a march dropped (or its taps misplaced) fails.
TEST_F(ShellOpacityTest, SlabMarchAveragesTheDensityAlongThePathAsItsCpuTwin) {
    constexpr uint32_t kZ = kVaryingZ;
    const bake::BakeResult bake = varying_bake();
    const engine::FurAsset fur(ctx(), bake, {engine::Precision::float32, engine::AxisEncoding::unit_vector});
    const engine::MeshGpu mesh(ctx(), engine::make_plane(2.0f));
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame = plane_frame(mesh);
    frame.lighting = engine::default_lighting(3);
    frame.shading = engine::ShellShading::fill;
    frame.shells = kZ;
    frame.slab_march = true;
    const glm::vec2 anisotropy =
        engine::fur_anisotropy(mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    const float optical_height = bake.config.transfer.extinction * bake.config.volume.height;

    const std::vector<std::byte> image = engine::render_to_image(ctx(), renderer, target, mesh, fur, frame);
    const auto* halves = reinterpret_cast<const uint16_t*>(image.data());
    size_t checked = 0;
    size_t discriminating = 0;
    size_t near_whole = 0;
    size_t taps_seen[shader::SHELL_SLAB_MAX_TAPS + 1] = {};
    double worst = 0.0;
    for (uint32_t y = 0; y < kHeight; ++y) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            const std::optional<PixelRay> ray = ray_through_fur(frame, x, y);
            if (!ray) {
                continue;
            }
            const MarchedPixel m = marched_pixel(frame, anisotropy, *ray);
            if (m.near_whole) {
                ++near_whole;
                continue;
            }
            const int taps = m.taps;
            double clear = 1.0;
            double clear_unmarched = 1.0;
            double slope = 0.0;
            for (uint32_t i = 0; i < kZ; ++i) {
                const glm::dvec2 uv = plane_uv(frame, *ray, double(i + 1) / kZ * frame.fur_length);
                const uint32_t k = shader::shell_level(i, kZ, kZ);
                const double per_density = double(optical_height) * m.path / kZ;
                clear *= std::exp(-slab_taps(uv, m, k, per_density).mean * per_density);
                clear_unmarched *= std::exp(-varying_fetch(uv, k) * per_density);
                slope += per_density;
            }
            // As the parallax's: n + 1 half roundings and the fixed-point bilinear weights.
            const double tolerance =
                (kZ + 1) * std::ldexp(1.0, -11) + std::ldexp(1.0, -9) * kVaryingMaxStep * slope;
            const double got = glm::unpackHalf1x16(halves[4 * (size_t(y) * kWidth + x)]);
            worst = std::max(worst, std::abs(got - (1.0 - clear)));
            EXPECT_LE(std::abs(got - (1.0 - clear)), tolerance)
                << "pixel " << x << ", " << y << ", " << taps << " taps";
            if (std::abs(got - (1.0 - clear_unmarched)) > 2.0 * tolerance) {
                ++discriminating;
            }
            ++taps_seen[taps];
            ++checked;
        }
    }
    ASSERT_GT(checked, size_t(kWidth * kHeight / 10));
    EXPECT_LT(near_whole, checked / 10);
    EXPECT_GT(discriminating, checked / 2) << "the unmarched composite must differ beyond the tolerance";
    // At least two tap counts, each on a tenth of the pixels.
    size_t counts = 0;
    for (const size_t seen : taps_seen) {
        counts += seen > checked / 10 ? 1 : 0;
    }
    EXPECT_GE(counts, size_t(2));
    RecordProperty("worst_alpha_difference", std::to_string(worst));
    RecordProperty("discriminating", std::to_string(discriminating) + " of " + std::to_string(checked));
}

// The slab march's light (docs/rendering.md "Slab march"): the shells read the fur where their taps'
// emission is centred. The varying fur with g*_0 varying along u too (and nothing else in the lobes) under a
// constant sky, PRT-shaded with no direct lights, so a shell's radiance is its alpha times sky * g*_0 at
// the point it reads (shade_prt's band 0) and the skin's the sky * g*_0 of level 0 at the skin point. The
// CPU twin composites the march's taps (their alphas through the taps in front, their centre) and reads
// g*_0 bilinearly at the shell point plus that centre's share of the path; reading it at the shell point
// instead differs beyond the tolerance on most pixels, so a march that moves the opacity and not the light
// fails.
TEST_F(ShellOpacityTest, SlabMarchReadsTheLightWhereItsTapsEmit) {
    constexpr uint32_t kZ = kVaryingZ;
    // g*_0 per texel: a sine along u, three periods per tile, a different phase per level.
    const auto g0_at = [](uint32_t i, uint32_t, uint32_t k) {
        return float(0.5 + 0.4 * std::sin(kTwoPi * (3.0 * (i + 0.5) / kVaryingX + 0.3 * k)));
    };
    bake::BakeResult bake = varying_bake();
    const uint32_t floats = bake.config.lobe_floats();
    for (uint32_t k = 0; k < kZ; ++k) {
        for (uint32_t j = 0; j < kVaryingY; ++j) {
            for (uint32_t i = 0; i < kVaryingX; ++i) {
                bake.lobes[((uint64_t(k) * kVaryingY + j) * kVaryingX + i) * floats] = g0_at(i, j, k);
            }
        }
    }
    const engine::FurAsset fur(ctx(), bake, {engine::Precision::float32, engine::AxisEncoding::unit_vector});
    const engine::MeshGpu mesh(ctx(), engine::make_plane(2.0f));
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame = plane_frame(mesh);
    const double sky = 0.5;
    frame.lighting = engine::constant_ambient(glm::vec3(float(sky)), 3);
    frame.albedo = glm::vec3(1.0f);
    frame.shells = kZ;
    frame.slab_march = true;
    const glm::vec2 anisotropy =
        engine::fur_anisotropy(mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    const double optical_height = double(bake.config.transfer.extinction) * bake.config.volume.height;
    // g*_0's bilinear fetch, as varying_fetch's.
    const auto g0_fetch = [&](glm::dvec2 uv, uint32_t k) {
        const double s = uv.x * kVaryingX - 0.5;
        const double i0 = std::floor(s);
        const double fs = s - i0;
        const auto wrap = [](double a) {
            return uint32_t(a - std::floor(a / kVaryingX) * kVaryingX) % kVaryingX;
        };
        return (1.0 - fs) * g0_at(wrap(i0), 0, k) + fs * g0_at(wrap(i0 + 1.0), 0, k);
    };

    const std::vector<std::byte> image = engine::render_to_image(ctx(), renderer, target, mesh, fur, frame);
    const auto* halves = reinterpret_cast<const uint16_t*>(image.data());
    size_t checked = 0;
    size_t discriminating = 0;
    double worst = 0.0;
    for (uint32_t y = 0; y < kHeight; ++y) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            const std::optional<PixelRay> ray = ray_through_fur(frame, x, y);
            if (!ray) {
                continue;
            }
            const MarchedPixel m = marched_pixel(frame, anisotropy, *ray);
            if (m.near_whole) {
                continue;
            }
            const double path = m.path;
            double radiance = 0.0;
            double at_shell = 0.0; // the same composite with the light read at the shell point
            double clear = 1.0;
            for (uint32_t i = kZ; i-- > 0;) {
                const glm::dvec2 uv = plane_uv(frame, *ray, double(i + 1) / kZ * frame.fur_length);
                const uint32_t k = shader::shell_level(i, kZ, kZ);
                const double per_density = optical_height * path / kZ;
                const SlabTaps taps = slab_taps(uv, m, k, per_density);
                const double alpha = 1.0 - std::exp(-taps.mean * per_density);
                const glm::dvec2 lit = uv + m.across * taps.centre;
                radiance += clear * alpha * sky * g0_fetch(lit, k);
                at_shell += clear * alpha * sky * g0_fetch(uv, k);
                clear *= 1.0 - alpha;
            }
            const double skin = clear * sky * g0_fetch(plane_uv(frame, *ray, 0.0), 0);
            radiance += skin;
            at_shell += skin;
            // n + 1 half roundings of values up to sky, the fixed-point bilinear weights (2^-9 of a texel
            // step, of the density's and of g*_0's).
            const double tolerance =
                (kZ + 1) * std::ldexp(1.0, -11) * sky +
                std::ldexp(1.0, -9) *
                    (kVaryingMaxStep * optical_height * path + 0.4 * kTwoPi * 3.0 / kVaryingX) * sky;
            const double got = glm::unpackHalf1x16(halves[4 * (size_t(y) * kWidth + x)]);
            worst = std::max(worst, std::abs(got - radiance));
            EXPECT_LE(std::abs(got - radiance), tolerance) << "pixel " << x << ", " << y;
            if (std::abs(got - at_shell) > 2.0 * tolerance) {
                ++discriminating;
            }
            ++checked;
        }
    }
    ASSERT_GT(checked, size_t(kWidth * kHeight / 10));
    EXPECT_GT(discriminating, checked / 2)
        << "the light read at the shell point must differ beyond the tolerance";
    RecordProperty("worst_radiance_difference", std::to_string(worst));
    RecordProperty("discriminating", std::to_string(discriminating) + " of " + std::to_string(checked));
}

} // namespace
} // namespace pelt::test
