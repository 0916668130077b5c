#pragma once

// Random inputs for the shading-function tests (tests/unit/shading_test.cpp,
// tests/gpu/shading_probe_test.cpp): unit vectors, tangent frames (including mirrored and near-degenerate
// ones) and shading cases.

#include <cmath>
#include <random>

#include <glm/glm.hpp>

#include "pelt/engine/shading.h"

namespace pelt::test {

inline glm::vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (;;) {
        const glm::vec3 v(n(rng), n(rng), n(rng));
        const float len = glm::length(v);
        if (len > 1e-3f) {
            return v / len;
        }
    }
}

inline glm::mat3 random_rotation(std::mt19937& rng) {
    const glm::vec3 n = random_unit(rng);
    glm::vec3 t = random_unit(rng);
    t = glm::normalize(t - glm::dot(t, n) * n);
    return glm::mat3(t, glm::cross(n, t), n);
}

// A tangent frame: a random rotation, sometimes mirrored (B flipped, as with mirrored UVs), sometimes from
// a tangent nearly parallel to the normal, orthonormalised in float (Gram-Schmidt), as a mesh with a
// degenerate UV mapping gives: orthonormal only to float rounding amplified by the near-cancellation.
inline glm::mat3 random_frame(std::mt19937& rng) {
    std::uniform_int_distribution<int> kind(0, 3);
    const int k = kind(rng);
    if (k <= 1) {
        glm::mat3 r = random_rotation(rng);
        if (k == 1) {
            r[1] = -r[1];
        }
        return r;
    }
    std::uniform_real_distribution<float> log_eps(-5.0f, -2.0f);
    const glm::vec3 n = random_unit(rng);
    const glm::vec3 t0 = glm::normalize(n + std::pow(10.0f, log_eps(rng)) * random_unit(rng));
    const glm::vec3 t = glm::normalize(t0 - glm::dot(t0, n) * n);
    return glm::mat3(t, glm::cross(n, t), n);
}

inline engine::ShadingCase random_case(std::mt19937& rng, uint32_t bands) {
    std::uniform_real_distribution<float> g(-2.5f, 2.5f);
    std::uniform_real_distribution<float> g0(0.0f, 3.5f); // DC of a transmittance in [0, 1]: <= sqrt(4 pi)
    std::uniform_real_distribution<float> albedo(0.05f, 1.0f);
    engine::ShadingCase c;
    for (glm::vec4& lobe : c.lobes) {
        lobe = glm::vec4(g(rng), random_unit(rng));
    }
    c.g0 = g0(rng);
    c.tbn = random_frame(rng);
    c.albedo = glm::vec3(albedo(rng), albedo(rng), albedo(rng));
    c.bands = bands;
    return c;
}

} // namespace pelt::test
