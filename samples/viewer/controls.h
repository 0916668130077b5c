#pragma once

// The viewer's mouse controls as vector math (docs/viewer.md "Controls"): the camera and the lighting
// are turned by rotations built from the drag, applied to their vectors; no yaw or pitch is stored.

#include <cstdint>

#include <glm/gtc/quaternion.hpp>
#include <glm/vec2.hpp>

#include "pelt/engine/camera.h"

namespace pelt::viewer {

// Radians of turn per pixel of drag for a window `height` pixels tall: a drag over the whole height turns
// by pi.
float turn_per_pixel(uint32_t height);

// The camera's right axis in world space: normalize((target - eye) x up).
glm::vec3 right_axis(const engine::Camera& camera);

// Turns the eye about the target, keeping its distance: first by turn.x radians about camera.up
// (positive moves the eye towards its right, counter-clockwise seen from up), then by turn.y radians about
// the right axis (positive raises the eye towards up). A turn.y that would bring the view within 1 degree
// of up (or its opposite), or past it, stops 1 degree short, so the view never flips over the pole.
engine::Camera orbit(const engine::Camera& camera, glm::vec2 turn);

// The eye moved along the view direction so its distance to the target is scaled by `factor`, clamped to
// [min_distance, max_distance].
engine::Camera dolly(const engine::Camera& camera, float factor, float min_distance, float max_distance);

// A world-space rotation for a drag of the lighting: turn.x radians about camera.up, then turn.y about
// the camera's right axis; the viewer composes it onto the lighting's rotation.
glm::quat lighting_turn(const engine::Camera& camera, glm::vec2 turn);

} // namespace pelt::viewer
