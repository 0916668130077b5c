#pragma once

// Directions in double for the SH and ZH tests (tests/unit/sh_test.cpp, zh_test.cpp, transfer_math_test.cpp):
// the oracles work in double, the code under test in float, so a direction is held in double and converted
// once. A namespace of its own: shading_cases.h has a float random_unit.

#include <cmath>
#include <random>

#include "common/cxx.h"

namespace pelt::test::sphere {

struct Dir {
    double x;
    double y;
    double z;
};

inline Dir normalized(Dir d) {
    const double len = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    return {d.x / len, d.y / len, d.z / len};
}

inline double dot(Dir a, Dir b) {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

inline Dir cross(Dir a, Dir b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

inline double length(Dir d) {
    return std::sqrt(dot(d, d));
}

inline shader::vec3 to_float(Dir d) {
    return shader::vec3(float(d.x), float(d.y), float(d.z));
}

inline Dir to_double(shader::vec3 v) {
    return {double(v.x), double(v.y), double(v.z)};
}

// Uniform on the sphere: a normalised Gaussian vector (x, y, z drawn in that order).
inline Dir random_unit(std::mt19937& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    for (;;) {
        const Dir d{n(rng), n(rng), n(rng)};
        if (dot(d, d) > 1e-12) {
            return normalized(d);
        }
    }
}

} // namespace pelt::test::sphere
