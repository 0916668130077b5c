#include "pelt/engine/scene_defaults.h"

#include <numbers>

#include <glm/geometric.hpp>

namespace pelt::engine {

glm::vec3 default_albedo() {
    return glm::vec3(0.8f, 0.6f, 0.4f) / std::numbers::pi_v<float>;
}

glm::vec3 albedo_for(const Mesh& mesh) {
    return mesh.colors.empty() ? default_albedo() : glm::vec3(1.0f / std::numbers::pi_v<float>);
}

DirectionalSource default_sun() {
    return {glm::normalize(glm::vec3(-0.4f, -0.6f, 0.7f)), glm::vec3(1.0f, 0.96f, 0.9f)};
}

ShLighting default_lighting(uint32_t bands) {
    const DirectionalSource sun = default_sun();
    ShLighting lighting = directional_light(sun.direction, sun.radiance, bands);
    accumulate(lighting, project_environment_cpu(builtin_sky(), bands));
    return lighting;
}

} // namespace pelt::engine
