#pragma once

// The path of a straight ray through a convex slab, by explicit geometry in double: the CPU check of
// shell_convex_path (shaders/common/shell_interface.h) for the unit tests of the curved slabs and the
// parallax.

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

} // namespace pelt::test
