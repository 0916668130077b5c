#pragma once

// The path of a straight ray through a convex or a concave slab, by explicit geometry in double: the CPU
// checks of shell_convex_path and shell_concave_path (shaders/common/shell_interface.h) for the unit tests
// of the curved slabs and the parallax.

#include <cmath>

namespace pelt::test {

// The slab between the spheres of radius `radius` and radius - 1 (slab thicknesses) about the origin; a
// ray entering the outer sphere at cos(theta) = c. Its path inside the slab: from the crossing to where it
// meets radius - 1, or, when its closest approach passes above that sphere, the whole chord across the
// slab and out again.
inline double convex_slab_path(double radius, double c) {
    const double closest = radius * std::sqrt(1.0 - c * c); // the ray's distance from the centre
    const double to_closest = radius * c;
    const double inner = radius - 1.0;
    return closest >= inner ? 2.0 * to_closest : to_closest - std::sqrt(inner * inner - closest * closest);
}

// The slab between the spheres of radius `rho` (the shell) and rho + 1 (slab thicknesses) about the origin,
// the fur growing inwards; a ray entering the inner sphere at cos(theta) = c to its outward normal. Its path
// inside the slab: from the crossing point p = (0, 0, rho) along d = (sqrt(1 - c^2), 0, c) to the outer
// sphere, the positive root t of |p + t d|^2 = (rho + 1)^2.
inline double concave_slab_path(double rho, double c) {
    const double s = std::sqrt(1.0 - c * c);
    double lo = 0.0;
    double hi = 2.0 * rho + 2.0; // beyond the outer sphere's diameter
    for (int i = 0; i < 200; ++i) {
        const double t = 0.5 * (lo + hi);
        const double x = t * s;
        const double z = rho + t * c;
        (x * x + z * z < (rho + 1.0) * (rho + 1.0) ? lo : hi) = t;
    }
    return 0.5 * (lo + hi);
}

} // namespace pelt::test
