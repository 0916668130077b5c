#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "pelt/bake/config.h"
#include "pelt/core/sphere_points.h"

namespace pelt::bake {

// n i.i.d. uniform directions (rejection from the unit ball, normalised), reproducible from seed.
std::vector<glm::vec3> random_sphere(uint32_t n, uint64_t seed);

// The transfer's direction set for the config (sampling, directions, seed).
std::vector<glm::vec3> transfer_directions(const BakeConfig& config);

// SH basis values of each direction, bands*bands per direction, in the shader's float evaluation.
std::vector<float> basis_table(const std::vector<glm::vec3>& directions, uint32_t bands);

// Angular spacing (radians) of n points spread evenly over the hemisphere: sqrt(2 pi / n).
float hemisphere_spacing(uint32_t n);

} // namespace pelt::bake
