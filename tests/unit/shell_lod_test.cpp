// The shell LOD's inputs and rule (docs/rendering.md "Shell LOD"): the fur's largest on-screen length from
// the camera and the mesh's bounds, and the shell count chosen for it.
#include <cmath>
#include <cstdint>
#include <limits>

#include <glm/mat4x4.hpp>
#include <gtest/gtest.h>

#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/shell_lod.h"
#include "pelt/engine/shell_renderer.h"

namespace pelt::test {
namespace {

// A length L perpendicular to the view at distance D spans L / (D tan(fov / 2)) * H / 2 pixels vertically
// (and as many horizontally: square pixels); D is the distance to the nearest point of the bounding sphere
// grown by the fur.
TEST(ShellLod, ProjectedFurLengthOfABoxSeenFromAfar) {
    engine::Camera camera;
    camera.eye = {10.0f, 0.0f, 0.0f};
    camera.target = {0.0f, 0.0f, 0.0f};
    camera.vertical_fov_degrees = 60.0f;
    const glm::vec3 lo(-1.0f);
    const glm::vec3 hi(1.0f);
    const glm::mat4 vp = engine::view_projection(camera, 800.0f / 600.0f, lo, hi);
    const float fur = 0.1f;
    const double distance = 10.0 - (std::sqrt(3.0) + fur);
    const double expected = fur / (distance * std::tan(3.14159265358979323846 / 6.0)) * 300.0;
    const float px = engine::projected_fur_pixels(vp, glm::mat4(1.0f), lo, hi, fur, {800, 600});
    EXPECT_NEAR(px, expected, 1e-3 * expected);
    // Twice as far (from the sphere), half as long; a model scale of 2 doubles the fur and the sphere.
    camera.eye = {float(2.0 * distance + std::sqrt(3.0) + fur), 0.0f, 0.0f};
    const glm::mat4 far = engine::view_projection(camera, 800.0f / 600.0f, lo, hi);
    EXPECT_NEAR(engine::projected_fur_pixels(far, glm::mat4(1.0f), lo, hi, fur, {800, 600}), expected / 2.0,
                1e-3 * expected);
    const glm::mat4 scaled = glm::mat4(glm::vec4(0.5f, 0, 0, 0), glm::vec4(0, 0.5f, 0, 0),
                                       glm::vec4(0, 0, 0.5f, 0), glm::vec4(0, 0, 0, 1));
    EXPECT_NEAR(engine::projected_fur_pixels(vp, scaled, 2.0f * lo, 2.0f * hi, 2.0f * fur, {800, 600}), px,
                1e-3 * expected);
    // Inside the sphere the fur can fill the screen.
    camera.eye = {1.0f, 0.0f, 0.0f};
    const glm::mat4 inside = engine::view_projection(camera, 1.0f, lo, hi);
    EXPECT_EQ(engine::projected_fur_pixels(inside, glm::mat4(1.0f), lo, hi, fur, {800, 600}),
              std::numeric_limits<float>::infinity());
    EXPECT_THROW(engine::projected_fur_pixels(vp, glm::mat4(1.0f), lo, hi, fur, {0, 600}), Error);
}

TEST(ShellLod, CountFollowsTheLengthBetweenTheFloorAndTheMaximum) {
    EXPECT_EQ(engine::lod_shells(23.0f, 16), 16u);
    EXPECT_EQ(engine::lod_shells(9.6f, 16), 10u);
    EXPECT_EQ(engine::lod_shells(9.6f, 16, 2.0f), 5u);
    EXPECT_EQ(engine::lod_shells(0.3f, 16), engine::kLodMinShells);
    EXPECT_EQ(engine::lod_shells(0.3f, 16, 1.0f, 1u), 1u);
    EXPECT_EQ(engine::lod_shells(0.0f, 16, 1.0f, 0u), 1u); // at least one shell when any is allowed
    EXPECT_EQ(engine::lod_shells(0.3f, 3), 3u);            // the floor never exceeds the maximum
    EXPECT_EQ(engine::lod_shells(5.0f, 0), 0u);
    EXPECT_EQ(engine::lod_shells(std::numeric_limits<float>::infinity(), 16), 16u);
    EXPECT_EQ(engine::lod_shells(std::numeric_limits<float>::quiet_NaN(), 16), 16u);
    EXPECT_THROW(engine::lod_shells(5.0f, 16, 0.0f), Error);
    EXPECT_THROW(engine::lod_shells(5.0f, 16, std::numeric_limits<float>::quiet_NaN()), Error);
}

} // namespace
} // namespace pelt::test
