// The shells' far crossings (docs/rendering.md "Far crossings", Frame::far_crossings) with a known answer:
// fur of one density everywhere over the sphere, seen close up at its silhouette, where the view rays pass
// through the fur beyond the skin without meeting it. Unlit (no light, no sky) over a white background,
// every pixel's value is the view ray's transmittance through the fur: the reference renderer's is exact
// (the curved medium, the exact sphere), the shells' is the product of their slabs' alphas. With the far
// crossings the fringe's optical depth is the fur's along the whole chord, the way out as well as the way
// in; without them it misses the way out, about half of it where the ray dips deep, and the check fails.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/packing.hpp>
#include <gtest/gtest.h>

#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/shell_renderer.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kWidth = 64;
constexpr uint32_t kHeight = 48;
// The fur's density: a grazing chord through the sphere's fur (up to 2 sqrt(2 R L) long, nearly ten fur
// lengths) reaches an optical depth of about 1.5 at the skin's silhouette, so that the transmittance stays
// well inside (0, 1) across the fringe.
constexpr float kDensity = 0.01f;

class FarCrossingsTest : public VulkanTest {};

// The fringe pixels' optical depths: the shells' (-ln of the pixel) and the reference's, where the
// reference's ray passes through the fur without meeting the skin and neither image is opaque.
struct Fringe {
    std::vector<double> shells;
    std::vector<double> reference;
};

Fringe fringe_depths(const std::vector<std::byte>& image, const engine::ReferenceImage& reference) {
    Fringe fringe;
    for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p) {
        if (reference.covered[p] == 0 || reference.skin[p] != 0) {
            continue;
        }
        uint16_t half[4];
        std::memcpy(half, image.data() + 8 * p, sizeof(half));
        const double shells = glm::unpackHalf1x16(half[0]);
        const double exact = reference.rgba[p].r;
        // The transmittance through the fur alone: below 1e-3 the pixel is opaque to half-float precision.
        if (!(shells > 1e-3 && exact > 1e-3 && exact < 0.999)) {
            continue;
        }
        fringe.shells.push_back(-std::log(shells));
        fringe.reference.push_back(-std::log(exact));
    }
    return fringe;
}

TEST_F(FarCrossingsTest, FringeTakesTheFursOpticalDepthAlongTheWholeChord) {
    const bake::BakeResult bake = blank_bake({8, 8, 16}, 3, kDensity);
    const engine::FurAsset fur(ctx(), bake);
    // Finer facets than the built-in default's, so that the faceted skin and shells stand close to the
    // reference's exact sphere.
    const engine::Mesh sphere = engine::make_builtin("sphere", 4);
    const engine::MeshGpu mesh(ctx(), sphere);
    const engine::FurLayout layout =
        engine::default_fur_layout(sphere, bake.config.volume.tile, bake.config.volume.height);
    // A close-up of the silhouette on the equator: the eye on the -y axis, the view 6 degrees wide around
    // the skin's limb at x = 1.
    engine::Camera camera;
    camera.eye = {0.0f, -4.0f, 0.0f};
    camera.target = {1.02f, 0.0f, 0.0f};
    camera.vertical_fov_degrees = 6.0f;
    const glm::mat4 view_projection =
        engine::view_projection(camera, float(kWidth) / kHeight, mesh.bounds_min(), mesh.bounds_max());
    const glm::vec4 white(1.0f);

    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame;
    frame.view_projection = view_projection;
    frame.lighting.bands = 3;
    frame.lighting.coefficients.assign(9, glm::vec3(0.0f)); // unlit: the shells add no light, only alpha
    frame.fur_length = layout.fur_length;
    frame.tiling = layout.tiling;
    frame.fins = false; // the shells' own opacity
    frame.far_crossings = true;
    const std::vector<std::byte> with =
        engine::render_to_image(ctx(), renderer, target, mesh, fur, frame, white);
    frame.far_crossings = false;
    const std::vector<std::byte> without =
        engine::render_to_image(ctx(), renderer, target, mesh, fur, frame, white);

    engine::ReferenceScene scene;
    scene.surface = engine::reference_surface("sphere");
    scene.view_projection = view_projection;
    scene.fur_length = layout.fur_length;
    scene.tiling = layout.tiling;
    scene.background = white; // no lighting: a pixel is the background through the fur
    engine::ReferenceOptions options;
    options.directions = 1;
    const engine::ReferenceImage reference = engine::render_reference(scene, bake, kWidth, kHeight, options);

    const auto ratio = [](const Fringe& f) {
        double shells = 0.0;
        double exact = 0.0;
        for (size_t i = 0; i < f.shells.size(); ++i) {
            shells += f.shells[i];
            exact += f.reference[i];
        }
        return shells / exact;
    };
    const Fringe far = fringe_depths(with, reference);
    const Fringe near = fringe_depths(without, reference);
    ASSERT_GT(far.shells.size(), 100u); // the fringe spans a good part of the view
    double worst = 0.0;
    for (size_t i = 0; i < far.shells.size(); ++i) {
        worst = std::max(worst, std::abs(std::exp(-far.shells[i]) - std::exp(-far.reference[i])));
    }
    std::printf("fringe: %zu pixels; optical depth, shells over reference: %.3f with the far crossings, "
                "%.3f without; worst transmittance error with them %.4f\n",
                far.shells.size(), ratio(far), ratio(near), worst);
    EXPECT_NEAR(ratio(far), 1.0, 0.08);
    EXPECT_LT(worst, 0.08);
    EXPECT_LT(ratio(near), 0.85);

    // The shell LOD's slabs over two levels each (8 shells over the 16 levels: no slab march, the levels
    // composited inner first on the far side) give the same fringe.
    frame.far_crossings = true;
    frame.shells = 8;
    const Fringe lod =
        fringe_depths(engine::render_to_image(ctx(), renderer, target, mesh, fur, frame, white), reference);
    ASSERT_GT(lod.shells.size(), 100u);
    std::printf("fringe at 8 shells: optical depth, shells over reference: %.3f\n", ratio(lod));
    EXPECT_NEAR(ratio(lod), 1.0, 0.08);
}

} // namespace
} // namespace pelt::test
