// The viewer's mouse controls (samples/viewer/controls.h): rotations of vectors, checked as rotations.
#include <cmath>

#include <glm/glm.hpp>
#include <glm/gtc/constants.hpp>
#include <gtest/gtest.h>

#include "controls.h"
#include "pelt/engine/camera.h"

namespace {

using pelt::engine::Camera;

Camera test_camera() {
    Camera camera;
    camera.eye = {3.0f, -2.0f, 1.5f};
    camera.target = {0.5f, 0.25f, -0.5f};
    return camera;
}

TEST(ViewerControls, OrbitKeepsTargetAndDistance) {
    const Camera camera = test_camera();
    const float distance = glm::length(camera.eye - camera.target);
    const Camera turned = pelt::viewer::orbit(camera, {0.7f, -0.3f});
    EXPECT_EQ(turned.target, camera.target);
    EXPECT_EQ(turned.up, camera.up);
    EXPECT_NEAR(glm::length(turned.eye - turned.target), distance, 1e-5f * distance);
    EXPECT_GT(glm::length(turned.eye - camera.eye), 0.1f);
}

TEST(ViewerControls, HorizontalTurnIsAboutUp) {
    const Camera camera = test_camera();
    const float angle = 0.4f;
    const Camera turned = pelt::viewer::orbit(camera, {angle, 0.0f});
    const glm::vec3 before = camera.eye - camera.target;
    const glm::vec3 after = turned.eye - turned.target;
    // The height above the target stays; the horizontal part turns counter-clockwise seen from +z, which
    // moves the eye towards its right.
    EXPECT_NEAR(after.z, before.z, 1e-5f);
    const glm::vec2 h0(before);
    const glm::vec2 h1(after);
    const float turned_by = std::atan2(h0.x * h1.y - h0.y * h1.x, glm::dot(h0, h1));
    EXPECT_NEAR(turned_by, angle, 1e-5f);
    EXPECT_GT(glm::dot(after - before, pelt::viewer::right_axis(camera)), 0.0f);
}

TEST(ViewerControls, VerticalTurnRaisesTheEyeAndStopsShortOfThePole) {
    const Camera camera = test_camera();
    const glm::vec3 before = glm::normalize(camera.eye - camera.target);
    const Camera raised = pelt::viewer::orbit(camera, {0.0f, 0.2f});
    const glm::vec3 after = glm::normalize(raised.eye - raised.target);
    EXPECT_NEAR(std::acos(glm::clamp(glm::dot(before, after), -1.0f, 1.0f)), 0.2f, 1e-4f);
    EXPECT_GT(after.z, before.z);
    // A turn past the pole stops 1 degree short of it, on the same side, at the same distance.
    for (const float turn : {1.5f, glm::pi<float>(), -2.5f}) {
        const Camera over = pelt::viewer::orbit(camera, {0.0f, turn});
        const glm::vec3 offset = over.eye - over.target;
        EXPECT_NEAR(glm::dot(glm::normalize(offset), glm::vec3(0.0f, 0.0f, turn > 0.0f ? 1.0f : -1.0f)),
                    std::cos(glm::radians(1.0f)), 1e-5f)
            << turn;
        EXPECT_GT(glm::dot(glm::vec2(offset), glm::vec2(before)), 0.0f) << turn;
        EXPECT_NEAR(glm::length(offset), glm::length(camera.eye - camera.target), 1e-4f) << turn;
        EXPECT_NO_THROW(pelt::engine::validate_camera(over));
    }
}

TEST(ViewerControls, DollyScalesAndClampsTheDistance) {
    const Camera camera = test_camera();
    const float distance = glm::length(camera.eye - camera.target);
    const Camera closer = pelt::viewer::dolly(camera, 0.5f, 0.1f, 100.0f);
    EXPECT_NEAR(glm::length(closer.eye - closer.target), 0.5f * distance, 1e-5f);
    EXPECT_NEAR(
        glm::dot(glm::normalize(closer.eye - closer.target), glm::normalize(camera.eye - camera.target)),
        1.0f, 1e-6f);
    const Camera clamped = pelt::viewer::dolly(camera, 1e-3f, 0.5f, 100.0f);
    EXPECT_NEAR(glm::length(clamped.eye - clamped.target), 0.5f, 1e-5f);
}

TEST(ViewerControls, LightingTurnIsARotation) {
    const Camera camera = test_camera();
    const glm::mat3 r = glm::mat3_cast(pelt::viewer::lighting_turn(camera, {0.5f, -0.8f}));
    const glm::mat3 product = glm::transpose(r) * r;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            EXPECT_NEAR(product[i][j], i == j ? 1.0f : 0.0f, 1e-5f);
        }
    }
    EXPECT_NEAR(glm::determinant(r), 1.0f, 1e-5f);
    // A horizontal drag alone turns about up: +z stays.
    const glm::mat3 about_up = glm::mat3_cast(pelt::viewer::lighting_turn(camera, {0.5f, 0.0f}));
    const glm::vec3 z = about_up * glm::vec3(0.0f, 0.0f, 1.0f);
    EXPECT_NEAR(glm::length(z - glm::vec3(0.0f, 0.0f, 1.0f)), 0.0f, 1e-6f);
}

} // namespace
