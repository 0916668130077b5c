// Rotation invariance of the shell renderer (a property test): turning the mesh (its
// model matrix), the lighting (rotate_lighting) and the camera (eye, target and up) by one rotation R
// leaves the image unchanged. The clip-space positions are the same up to float rounding, so only
// rounding-sized differences are allowed. The fur's lobes are tilted away from the normal, each band in
// another direction of the tangent plane, so the shading depends on the whole tangent frame: a renderer
// that rotated the normal but not the tangent, or the lighting the wrong way, fails. Each case also checks
// that those broken variants fall outside the tolerance, so that the tolerance is known to catch them.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/packing.hpp>
#include <gtest/gtest.h>

#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/shell_renderer.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kWidth = 160;
constexpr uint32_t kHeight = 120;
constexpr uint32_t kBands = 4;
constexpr float kFurLength = 0.15f;
// A cube around the bounding sphere of the furry torus (major radius 1, minor 0.4, fur 0.15), centred on
// the origin like the torus: view_projection derives near and far from the bounds' centre and radius,
// which a rotation about the origin leaves as they are, so the projection matrix is the same.
constexpr float kHalfSize = 1.6f;

// The tolerance: the image may differ by float rounding, nothing else. At most 0.1% of the pixels may have
// an sRGB channel differing by more than 2/255 (room for a few silhouette or strand-edge pixels whose
// coverage flips on other rasterizers), and over the other pixels the mean absolute difference of the
// linear RGBA values (half floats) must stay below 2e-5: a systematic error of 1/255 in sRGB at mid-grey is
// about 4e-3 in linear. Measured on lavapipe (llvmpipe, LLVM 15), all three rotations: no pixel over
// 2/255, max 1/255, mean 2.8e-7 (max 9.8e-4: one half-float step near 1). The grossly broken variants below
// change 5259..5618 of the 19200 pixels; lighting turned 0.5 degrees off R changes 14..37 pixels by more
// than 2/255 and has a mean of 3.4e-4..5.1e-4 (0.25 degrees: 1..2 pixels, mean 1.7e-4..2.6e-4).
constexpr int kSrgbThreshold = 2;           // an sRGB difference of more than this (of 255) counts the pixel
constexpr double kMaxPixelFraction = 0.001; // of all pixels, at most this many counted
constexpr double kMaxMeanLinear = 2e-5;     // mean |a - b| over the linear RGBA values of uncounted pixels

// A hand-made bake (no GPU bake, to keep lavapipe fast): 8 x 8 x 4 voxels with strands of density 0.8
// at the texels where (3i + 5j) % 4 == 0, and lobes whose axes are tilted 35..70 degrees from the normal,
// each band towards another azimuth in the tangent plane and turning from level to level.
bake::BakeResult tilted_bake() {
    return filled_bake(
        {8, 8, 4}, kBands, [](uint32_t i, uint32_t j, uint32_t k, float& density, float* lobe) {
            density = (3 * i + 5 * j) % 4 == 0 ? 0.8f : 0.0f;
            lobe[0] = 1.0f;
            for (uint32_t l = 1; l < kBands; ++l) {
                const float polar = glm::radians(25.0f + 10.0f * float(l) + 5.0f * float(k));
                const float azimuth = glm::radians(40.0f + 110.0f * float(l) + 30.0f * float(k));
                float* band = lobe + 1 + 4 * (l - 1);
                band[0] = 1.2f / float(l);
                band[1] = std::sin(polar) * std::cos(azimuth);
                band[2] = std::sin(polar) * std::sin(azimuth);
                band[3] = std::cos(polar);
            }
        });
}

void add(engine::ShLighting& sum, const engine::ShLighting& term) {
    for (size_t i = 0; i < sum.coefficients.size(); ++i) {
        sum.coefficients[i] += term.coefficients[i];
    }
}

// A warm key light from one side, a dim blue fill from below the other, and ambient: no symmetry a wrong
// rotation could hide behind.
engine::ShLighting asymmetric_lighting() {
    engine::ShLighting lighting = engine::constant_ambient(glm::vec3(0.08f), kBands);
    add(lighting, engine::directional_light({0.4f, -0.7f, 0.6f}, {1.0f, 0.85f, 0.6f}, kBands));
    add(lighting, engine::directional_light({-0.8f, 0.3f, -0.2f}, {0.15f, 0.2f, 0.35f}, kBands));
    return lighting;
}

engine::Camera base_camera() {
    engine::Camera camera;
    camera.eye = 5.9f * engine::default_view_direction();
    camera.target = glm::vec3(0.0f);
    camera.up = glm::vec3(0.0f, 0.0f, 1.0f);
    return camera;
}

glm::mat4 camera_view_projection(const engine::Camera& camera) {
    return engine::view_projection(camera, float(kWidth) / float(kHeight), glm::vec3(-kHalfSize),
                                   glm::vec3(kHalfSize));
}

// The same mesh with each tangent turned by `rotation`: uploaded with the model matrix R and rotation =
// R^T, the renderer sees object-space tangents beside world-space normals, as if it forgot to rotate them.
engine::Mesh with_turned_tangents(engine::Mesh mesh, const glm::mat3& rotation) {
    for (glm::vec4& t : mesh.tangents) {
        t = glm::vec4(rotation * glm::vec3(t), t.w);
    }
    return mesh;
}

struct Difference {
    size_t pixels_over = 0; // pixels with an sRGB channel differing by more than kSrgbThreshold
    int max_srgb = 0;
    size_t worst_pixel = 0;   // where max_srgb is reached
    double mean_linear = 0.0; // mean |a - b| over the linear RGBA values of the pixels not counted
    float max_linear = 0.0f;  // over all pixels

    bool within_tolerance() const {
        return double(pixels_over) <= kMaxPixelFraction * double(kWidth * kHeight) &&
               mean_linear <= kMaxMeanLinear;
    }
};

std::ostream& operator<<(std::ostream& os, const Difference& d) {
    return os << d.pixels_over << " pixels over " << kSrgbThreshold << "/255 (max " << d.max_srgb
              << "/255 at x " << d.worst_pixel % kWidth << ", y " << d.worst_pixel / kWidth
              << "); linear: mean " << d.mean_linear << " over the other pixels, max " << d.max_linear;
}

std::vector<float> to_floats(const std::vector<std::byte>& rgba16f) {
    std::vector<float> values(rgba16f.size() / sizeof(uint16_t));
    for (size_t i = 0; i < values.size(); ++i) {
        uint16_t half = 0;
        std::memcpy(&half, rgba16f.data() + i * sizeof(half), sizeof(half));
        values[i] = glm::unpackHalf1x16(half);
    }
    return values;
}

// a and b: R16G16B16A16_SFLOAT images of kWidth x kHeight (premultiplied linear RGBA).
Difference compare(const std::vector<std::byte>& a, const std::vector<std::byte>& b) {
    Difference d;
    const std::vector<std::byte> srgb_a = engine::encode_srgb8(a, kWidth, kHeight);
    const std::vector<std::byte> srgb_b = engine::encode_srgb8(b, kWidth, kHeight);
    const std::vector<float> linear_a = to_floats(a);
    const std::vector<float> linear_b = to_floats(b);
    double sum = 0.0;
    for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p) {
        int worst = 0;
        double pixel_sum = 0.0;
        for (size_t c = 0; c < 4; ++c) {
            worst = std::max(worst, std::abs(int(srgb_a[4 * p + c]) - int(srgb_b[4 * p + c])));
            const float diff = std::abs(linear_a[4 * p + c] - linear_b[4 * p + c]);
            pixel_sum += diff;
            d.max_linear = std::max(d.max_linear, diff);
        }
        if (worst > kSrgbThreshold) {
            ++d.pixels_over;
        } else {
            sum += pixel_sum;
        }
        if (worst > d.max_srgb) {
            d.max_srgb = worst;
            d.worst_pixel = p;
        }
    }
    const size_t inliers = size_t(kWidth) * kHeight - d.pixels_over;
    d.mean_linear = inliers > 0 ? sum / double(4 * inliers) : 0.0;
    return d;
}

struct Rotation {
    std::string name;
    float degrees;
    glm::vec3 axis;
};

void PrintTo(const Rotation& rotation, std::ostream* os) {
    *os << rotation.name;
}

class RenderInvariance : public VulkanTest, public ::testing::WithParamInterface<Rotation> {};

TEST_P(RenderInvariance, RotatingMeshLightingAndCameraTogetherChangesNothing) {
    const Rotation& param = GetParam();
    const glm::mat4 rotation4 =
        glm::rotate(glm::mat4(1.0f), glm::radians(param.degrees), glm::normalize(param.axis));
    const glm::mat3 rotation(rotation4);

    const engine::Mesh mesh = engine::make_torus(1.0f, 0.4f, 48, 24);
    const engine::MeshGpu gpu_mesh(ctx(), mesh);
    const engine::FurAsset fur(ctx(), tilted_bake());
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R16G16B16A16_SFLOAT);
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
    const auto render = [&](const engine::MeshGpu& m, const engine::Frame& frame) {
        return engine::render_to_image(ctx(), renderer, target, m, fur, frame, background);
    };

    engine::Frame frame;
    frame.view_projection = camera_view_projection(base_camera());
    frame.lighting = asymmetric_lighting();
    frame.shells = 8;
    // The exact evaluation: the band table (the default) samples a grid fixed in world space, so turning the
    // lighting moves its lookups between texels, a change of up to its interpolation error (3/255,
    // docs/rendering.md "Measured") that this test's tolerance would rightly call a difference.
    frame.evaluation = engine::ShellEvaluation::band;
    frame.fur_length = kFurLength;
    frame.tiling = {12.0f, 4.0f};
    const std::vector<std::byte> reference = render(gpu_mesh, frame);

    engine::Camera camera = base_camera();
    camera.eye = rotation * camera.eye;
    camera.target = rotation * camera.target;
    camera.up = rotation * camera.up;
    engine::Frame rotated = frame;
    rotated.model = rotation4;
    rotated.view_projection = camera_view_projection(camera);
    rotated.lighting = engine::rotate_lighting(frame.lighting, rotation);
    const std::vector<std::byte> turned = render(gpu_mesh, rotated);

    // The reference must show a lit, furry torus on the background, or there is nothing to compare.
    const std::vector<std::byte> srgb = engine::encode_srgb8(reference, kWidth, kHeight);
    const std::vector<std::byte> corner(srgb.begin(), srgb.begin() + 4);
    size_t covered = 0;
    size_t bright = 0;
    for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p) {
        covered += std::memcmp(srgb.data() + 4 * p, corner.data(), 4) != 0 ? 1 : 0;
        bright += srgb[4 * p] > std::byte{128} ? 1 : 0;
    }
    EXPECT_GT(covered, size_t(kWidth * kHeight / 5));
    EXPECT_LT(covered, size_t(kWidth * kHeight * 4 / 5));
    EXPECT_GT(bright, size_t(kWidth * kHeight / 50));

    const Difference same = compare(reference, turned);
    EXPECT_TRUE(same.within_tolerance()) << same;
    std::cout << "[ measured ] " << param.name << ": rotated vs reference: " << same << "\n";

    // The broken variants must fail the same check.
    engine::Frame unrotated_lighting = rotated;
    unrotated_lighting.lighting = frame.lighting;
    engine::Frame inverse_lighting = rotated;
    inverse_lighting.lighting = engine::rotate_lighting(frame.lighting, glm::transpose(rotation));
    engine::Frame nearly_rotated_lighting = rotated;
    const glm::mat3 half_degree(
        glm::rotate(glm::mat4(1.0f), glm::radians(0.5f), glm::vec3(0.3f, 0.9f, 0.1f)));
    nearly_rotated_lighting.lighting = engine::rotate_lighting(frame.lighting, half_degree * rotation);
    const engine::MeshGpu stale_tangents(ctx(), with_turned_tangents(mesh, glm::transpose(rotation)));
    const std::vector<std::pair<std::string, Difference>> broken = {
        {"unrotated lighting", compare(reference, render(gpu_mesh, unrotated_lighting))},
        {"lighting rotated by R^T", compare(reference, render(gpu_mesh, inverse_lighting))},
        {"tangents not rotated", compare(reference, render(stale_tangents, rotated))},
        {"lighting rotated 0.5 degrees off", compare(reference, render(gpu_mesh, nearly_rotated_lighting))},
    };
    for (const auto& [name, difference] : broken) {
        EXPECT_FALSE(difference.within_tolerance()) << name << ": " << difference;
        std::cout << "[ measured ] " << param.name << ": " << name << ": " << difference << "\n";
    }
}

// Rotations about axes off every coordinate axis and one about x alone (which turns +z, the torus's axis
// and the camera's up, into the image plane).
INSTANTIATE_TEST_SUITE_P(Rotations, RenderInvariance,
                         ::testing::Values(Rotation{"Deg70About123", 70.0f, {1.0f, 2.0f, 3.0f}},
                                           Rotation{"Deg135AboutOblique", 135.0f, {-1.0f, 0.5f, 0.2f}},
                                           Rotation{"Deg90AboutX", 90.0f, {1.0f, 0.0f, 0.0f}}),
                         [](const ::testing::TestParamInfo<Rotation>& info) { return info.param.name; });

} // namespace
} // namespace pelt::test
