#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

namespace pelt {

// Spherical Fibonacci point i of n (docs/conventions.md "Direction sets"): z = 1 - (2i+1)/n,
// azimuth i pi (3 - sqrt 5).
std::vector<glm::vec3> fibonacci_sphere(uint32_t n);
// The same spiral over the upper hemisphere only: z = 1 - (i + 1/2)/n (every z > 0).
std::vector<glm::vec3> fibonacci_hemisphere(uint32_t n);

} // namespace pelt
