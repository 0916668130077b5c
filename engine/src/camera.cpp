#include "pelt/engine/camera.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "pelt/core/error.h"

namespace pelt::engine {

namespace {

bool finite(glm::vec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

} // namespace

glm::vec3 default_view_direction() {
    return glm::vec3(std::sqrt(3.0f), -3.0f, 2.0f) / 4.0f;
}

Camera default_camera(glm::vec3 bounds_min, glm::vec3 bounds_max) {
    Camera camera;
    camera.target = 0.5f * (bounds_min + bounds_max);
    const float radius = std::max(0.5f * glm::length(bounds_max - bounds_min), 1e-6f);
    const float distance = radius / (0.9f * std::sin(0.5f * glm::radians(camera.vertical_fov_degrees)));
    camera.eye = camera.target + distance * default_view_direction();
    return camera;
}

void validate_camera(const Camera& camera) {
    if (!finite(camera.eye) || !finite(camera.target) || !finite(camera.up) ||
        !std::isfinite(camera.vertical_fov_degrees)) {
        throw Error("camera: eye, target, up and vertical_fov_degrees must be finite");
    }
    const glm::vec3 view = camera.target - camera.eye;
    const float length = glm::length(view);
    if (!(length > 0.0f)) {
        throw Error("camera: eye and target must differ");
    }
    const float up_length = glm::length(camera.up);
    // sin of the angle between up and the view direction, from the cross product of the two
    if (!(up_length > 0.0f) || glm::length(glm::cross(view, camera.up)) <= 1e-6f * length * up_length) {
        throw Error("camera: up must be non-zero and not parallel to the view direction");
    }
    if (!(camera.vertical_fov_degrees > 0.0f && camera.vertical_fov_degrees < 180.0f)) {
        throw Error("camera: vertical_fov_degrees must be in (0, 180), got " +
                    std::to_string(camera.vertical_fov_degrees));
    }
}

glm::mat4 view_projection(const Camera& camera, float aspect, glm::vec3 bounds_min, glm::vec3 bounds_max) {
    validate_camera(camera);
    if (!(std::isfinite(aspect) && aspect > 0.0f)) {
        throw Error("camera: aspect must be finite and > 0, got " + std::to_string(aspect));
    }
    const glm::vec3 centre = 0.5f * (bounds_min + bounds_max);
    const float radius = std::max(0.5f * glm::length(bounds_max - bounds_min), 1e-6f);
    const float distance = glm::length(centre - camera.eye);
    // Twice the radius each way: room for fur beyond the mesh's bounds.
    const float far_plane = distance + 2.0f * radius;
    const float near_plane = std::max(distance - 2.0f * radius, 1e-3f * std::max(distance, radius));
    const glm::mat4 view = glm::lookAtRH(camera.eye, camera.target, camera.up);
    glm::mat4 projection =
        glm::perspectiveRH_ZO(glm::radians(camera.vertical_fov_degrees), aspect, near_plane, far_plane);
    projection[1][1] = -projection[1][1]; // Vulkan's clip-space y points down
    return projection * view;
}

glm::vec4 camera_eye(const glm::mat4& view_projection) {
    // The camera centre C is the null vector of the clip transform's x, y and w rows: every point along
    // a ray through C maps to the same (x/w, y/w), and C itself to w = 0. inverse(VP) (0, 0, 1, 0) is
    // that null vector up to scale (its x, y, w rows give 0); for an orthographic view it is the
    // direction of increasing depth, w = 0.
    const glm::dvec4 h = glm::inverse(glm::dmat4(view_projection)) * glm::dvec4(0.0, 0.0, 1.0, 0.0);
    const double scale = glm::length(glm::dvec3(h));
    if (!(scale > 0.0) || !std::isfinite(scale) || !std::isfinite(h.w)) {
        throw Error("camera_eye: the view-projection matrix is singular or not finite");
    }
    // |w| below 1e-12 of |xyz|: a camera farther than 1e12 scene units, orthographic to float precision.
    if (std::abs(h.w) > 1e-12 * scale) {
        return glm::vec4(glm::vec3(glm::dvec3(h) / h.w), 1.0f);
    }
    return glm::vec4(glm::vec3(-glm::dvec3(h) / scale), 0.0f);
}

glm::mat4 orbit_view_projection(glm::vec3 bounds_min, glm::vec3 bounds_max, float aspect) {
    return view_projection(default_camera(bounds_min, bounds_max), aspect, bounds_min, bounds_max);
}

} // namespace pelt::engine
