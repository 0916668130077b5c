#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>

#include "pelt/bake/config.h"

namespace pelt::bake {

// One generated hair (docs/bake.md "Voxelize"): axis at height z is root + curl (z / tip_height)^2,
// radius base_radius (1 - z / tip_height).
struct HairSpec {
    glm::vec2 root;
    glm::vec2 curl;
    float base_radius;
    float tip_height;
};

// The config's hairs, coat by coat, from a PCG32 stream seeded with hair.seed: the same seed gives the
// same hairs on every machine and for both backends.
std::vector<HairSpec> generate_hairs(const BakeConfig& config);

} // namespace pelt::bake
