// Cameras (pelt/engine/camera.h): the default view looks at the box's centre from the documented
// direction and frames the bounding sphere; unusable cameras are rejected naming the problem.
#include "pelt/engine/camera.h"

#include <cmath>
#include <limits>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "pelt/core/error.h"

namespace pelt::test {
namespace {

TEST(Camera, DefaultViewFramesTheBox) {
    const glm::vec3 lo(-1.4f, -1.4f, -0.4f);
    const glm::vec3 hi(1.4f, 1.4f, 0.4f);
    const engine::Camera camera = engine::default_camera(lo, hi);
    EXPECT_NEAR(glm::length(engine::default_view_direction()), 1.0f, 1e-6f);
    const glm::vec3 toward_eye = glm::normalize(camera.eye - camera.target);
    EXPECT_NEAR(glm::dot(toward_eye, engine::default_view_direction()), 1.0f, 1e-6f);
    // 30 degrees above the xy plane: z = sin 30.
    EXPECT_NEAR(toward_eye.z, 0.5f, 1e-6f);
    const glm::mat4 vp = engine::view_projection(camera, 4.0f / 3.0f, lo, hi);
    // The centre projects to the middle of the view, inside the depth range.
    const glm::vec4 c = vp * glm::vec4(camera.target, 1.0f);
    EXPECT_NEAR(c.x / c.w, 0.0f, 1e-5f);
    EXPECT_NEAR(c.y / c.w, 0.0f, 1e-5f);
    EXPECT_GT(c.z / c.w, 0.0f);
    EXPECT_LT(c.z / c.w, 1.0f);
    // The sphere's silhouette straight above the centre: seen at angle asin(r / d) from the view axis,
    // with sin of it 0.9 sin(fov / 2) by the choice of distance.
    const float radius = 0.5f * glm::length(hi - lo);
    const glm::vec3 forward = -toward_eye;
    const glm::vec3 right = glm::normalize(glm::cross(forward, camera.up));
    const glm::vec3 up = glm::cross(right, forward);
    const float distance = glm::length(camera.eye - camera.target);
    // The tangent point of the sphere seen from the eye, above the centre.
    const float sin_a = radius / distance;
    const glm::vec3 tangent_dir = std::sqrt(1.0f - sin_a * sin_a) * forward + sin_a * up;
    const glm::vec4 t =
        vp * glm::vec4(camera.eye + std::sqrt(distance * distance - radius * radius) * tangent_dir, 1.0f);
    EXPECT_NEAR(sin_a, 0.9f * std::sin(glm::radians(17.5f)), 1e-6f);
    // Vulkan's y points down: up in view is -y in clip space.
    EXPECT_NEAR(-t.y / t.w, std::tan(std::asin(sin_a)) / std::tan(glm::radians(17.5f)), 1e-4f);
}

TEST(Camera, RejectsUnusableCameras) {
    const glm::vec3 lo(-1.0f);
    const glm::vec3 hi(1.0f);
    engine::Camera camera = engine::default_camera(lo, hi);
    EXPECT_NO_THROW(engine::validate_camera(camera));
    engine::Camera same = camera;
    same.target = same.eye;
    EXPECT_THROW(engine::validate_camera(same), Error);
    engine::Camera parallel = camera;
    parallel.up = camera.target - camera.eye;
    EXPECT_THROW(engine::validate_camera(parallel), Error);
    engine::Camera wide = camera;
    wide.vertical_fov_degrees = 180.0f;
    EXPECT_THROW(engine::validate_camera(wide), Error);
    engine::Camera nan = camera;
    nan.eye.x = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(engine::view_projection(nan, 1.0f, lo, hi), Error);
    EXPECT_THROW(engine::view_projection(camera, 0.0f, lo, hi), Error);
}

} // namespace
} // namespace pelt::test
