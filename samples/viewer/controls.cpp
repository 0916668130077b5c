#include "controls.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>
#include <glm/gtc/constants.hpp>

namespace pelt::viewer {

float turn_per_pixel(uint32_t height) {
    return glm::pi<float>() / float(std::max(height, 1u));
}

glm::vec3 right_axis(const engine::Camera& camera) {
    return glm::normalize(glm::cross(camera.target - camera.eye, camera.up));
}

engine::Camera orbit(const engine::Camera& camera, glm::vec2 turn) {
    const glm::vec3 up = glm::normalize(camera.up);
    engine::Camera turned = camera;
    const glm::vec3 offset = glm::angleAxis(turn.x, up) * (camera.eye - camera.target);
    const glm::vec3 level = offset - glm::dot(offset, up) * up; // the offset's part orthogonal to up
    // Rotating about offset x up by a positive angle tips the offset towards up.
    const glm::vec3 tilted = glm::angleAxis(turn.y, glm::normalize(glm::cross(offset, up))) * offset;
    const float height = glm::dot(tilted, up) / glm::length(tilted);
    // Over a pole the level part turns round; within 1 degree of one the view is nearly parallel to up.
    const bool over_pole = glm::dot(tilted - glm::dot(tilted, up) * up, level) < 0.0f;
    const float cos_limit = std::cos(glm::radians(1.0f));
    if (over_pole || std::abs(height) > cos_limit) {
        const float pole = over_pole ? (turn.y > 0.0f ? 1.0f : -1.0f) : (height > 0.0f ? 1.0f : -1.0f);
        const float sin_limit = std::sqrt(1.0f - cos_limit * cos_limit);
        turned.eye =
            camera.target + glm::length(offset) * (pole * cos_limit * up + sin_limit * glm::normalize(level));
    } else {
        turned.eye = camera.target + tilted;
    }
    return turned;
}

engine::Camera dolly(const engine::Camera& camera, float factor, float min_distance, float max_distance) {
    const glm::vec3 offset = camera.eye - camera.target;
    const float distance = glm::length(offset);
    const float scaled = std::clamp(distance * factor, min_distance, max_distance);
    engine::Camera moved = camera;
    moved.eye = camera.target + offset * (scaled / distance);
    return moved;
}

glm::quat lighting_turn(const engine::Camera& camera, glm::vec2 turn) {
    return glm::angleAxis(turn.y, right_axis(camera)) * glm::angleAxis(turn.x, glm::normalize(camera.up));
}

} // namespace pelt::viewer
