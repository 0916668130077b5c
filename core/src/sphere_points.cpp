#include "pelt/core/sphere_points.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace pelt {
namespace {

// Point i of the spiral at height z: the azimuth advances by the golden angle pi (3 - sqrt 5) per point.
glm::vec3 spiral_point(uint32_t i, double z) {
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * i;
    return glm::vec3(float(rho * std::cos(phi)), float(rho * std::sin(phi)), float(z));
}

} // namespace

std::vector<glm::vec3> fibonacci_sphere(uint32_t n) {
    std::vector<glm::vec3> points(n);
    for (uint32_t i = 0; i < n; ++i) {
        points[i] = spiral_point(i, 1.0 - (2.0 * i + 1.0) / n);
    }
    return points;
}

std::vector<glm::vec3> fibonacci_hemisphere(uint32_t n) {
    std::vector<glm::vec3> points(n);
    for (uint32_t i = 0; i < n; ++i) {
        points[i] = spiral_point(i, 1.0 - (i + 0.5) / n);
    }
    return points;
}

} // namespace pelt
