#pragma once

// Cameras for the shell renderer (docs/rendering.md "Camera"): a look-at camera given by points and
// vectors, the default view of `pelt render`, and its projection to Vulkan clip space.

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace pelt::engine {

// A perspective look-at camera in world space. `up` need not be orthogonal to the view direction but
// must not be parallel to it.
struct Camera {
    glm::vec3 eye{0.0f, 0.0f, 1.0f};
    glm::vec3 target{0.0f};
    glm::vec3 up{0.0f, 0.0f, 1.0f};
    float vertical_fov_degrees = 35.0f; // full vertical field of view, (0, 180)
};

// The direction from the target to the default camera's eye, (sqrt 3, -3, 2) / 4: 30 degrees above the
// xy plane, its horizontal part 60 degrees clockwise from +x seen from +z.
glm::vec3 default_view_direction();

// The default camera of `pelt render` for the box [bounds_min, bounds_max]: looking at the box's centre
// from default_view_direction(), +z up, 35 degree vertical field of view, at the distance where the box's
// bounding sphere fills 90% of the view's height.
Camera default_camera(glm::vec3 bounds_min, glm::vec3 bounds_max);

// Throws pelt::Error naming the field when the camera is unusable: a non-finite value, eye == target,
// up parallel to the view direction, or a field of view outside (0, 180) degrees.
void validate_camera(const Camera& camera);

// World -> Vulkan clip space (y down, depth 0..1) for a viewport of width / height = aspect. The near and
// far planes enclose twice the bounding sphere of [bounds_min, bounds_max] (room for fur beyond the
// mesh; near clamped to 1e-3 of the distance to its centre when the eye is that close). Validates the camera
// (validate_camera).
glm::mat4 view_projection(const Camera& camera, float aspect, glm::vec3 bounds_min, glm::vec3 bounds_max);

// The camera of a view-projection matrix in world space, homogeneous (ShellFrame::eye): (centre, 1) for a
// perspective projection, (unit direction towards the camera, 0) for an orthographic one. Throws
// pelt::Error for a singular or non-finite matrix.
glm::vec4 camera_eye(const glm::mat4& view_projection);

// view_projection(default_camera(bounds_min, bounds_max), aspect, bounds_min, bounds_max): the default
// view of `pelt render`.
glm::mat4 orbit_view_projection(glm::vec3 bounds_min, glm::vec3 bounds_max, float aspect);

} // namespace pelt::engine
