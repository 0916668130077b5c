#include "pelt/engine/shell_lod.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <glm/glm.hpp>

#include "pelt/core/error.h"
#include "pelt/engine/camera.h"

namespace pelt::engine {

float projected_fur_pixels(const glm::mat4& view_projection, const glm::mat4& model, glm::vec3 bounds_min,
                           glm::vec3 bounds_max, float fur_length, VkExtent2D extent) {
    if (extent.width == 0 || extent.height == 0) {
        throw Error("projected_fur_pixels: the viewport extent must be non-zero");
    }
    const glm::dmat4 vp = glm::dmat4(view_projection) * glm::dmat4(model);
    const glm::vec4 eye = camera_eye(view_projection * model); // in object space
    const glm::dvec3 centre = 0.5 * (glm::dvec3(bounds_min) + glm::dvec3(bounds_max));
    // The bounding sphere grows by the fur itself (object units).
    const double radius = 0.5 * glm::length(glm::dvec3(bounds_max) - glm::dvec3(bounds_min)) + fur_length;
    glm::dvec3 toward = eye.w != 0.0f ? glm::dvec3(eye) - centre : glm::dvec3(eye);
    const double distance = glm::length(toward);
    if (eye.w != 0.0f && !(distance > radius)) {
        return std::numeric_limits<float>::infinity();
    }
    toward /= distance;
    const glm::dvec3 nearest = eye.w != 0.0f ? centre + radius * toward : centre;
    // Two directions perpendicular to the view there: the fur's longest on-screen extent lies in their
    // plane (to first order in fur_length / distance).
    const glm::dvec3 helper =
        std::abs(toward.z) < 0.9 ? glm::dvec3(0.0, 0.0, 1.0) : glm::dvec3(1.0, 0.0, 0.0);
    const glm::dvec3 u = glm::normalize(glm::cross(toward, helper));
    const glm::dvec3 v = glm::cross(toward, u);
    const auto pixel = [&](glm::dvec3 p) {
        const glm::dvec4 clip = vp * glm::dvec4(p, 1.0);
        return glm::dvec2(clip.x / clip.w * 0.5 * extent.width, clip.y / clip.w * 0.5 * extent.height);
    };
    const glm::dvec2 at = pixel(nearest);
    const double length = fur_length;
    const double longest = std::max(glm::length(pixel(nearest + length * u) - at),
                                    glm::length(pixel(nearest + length * v) - at));
    return std::isfinite(longest) ? float(longest) : std::numeric_limits<float>::infinity();
}

uint32_t lod_shells(float projected_pixels, uint32_t max_shells, float pixels_per_shell,
                    uint32_t min_shells) {
    if (!(pixels_per_shell > 0.0f) || !std::isfinite(pixels_per_shell)) {
        throw Error("lod_shells: pixels_per_shell must be finite and > 0");
    }
    if (max_shells == 0) {
        return 0;
    }
    const uint32_t floor = std::min(std::max(min_shells, 1u), max_shells);
    if (!(projected_pixels < float(max_shells) * pixels_per_shell)) {
        return max_shells; // also infinite and NaN lengths
    }
    const float wanted = std::ceil(std::max(projected_pixels, 0.0f) / pixels_per_shell);
    return std::max(floor, uint32_t(wanted));
}

} // namespace pelt::engine
