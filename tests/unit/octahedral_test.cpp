// The octahedral encoding of shaders/common/octahedral.h: round-trip error bounds through 8, 10 and 16-bit
// SNORM quantisation over random and special unit vectors, unit-length decodes, exact poles.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"

namespace pelt::test {
namespace {

double angle_deg(glm::vec3 a, glm::vec3 b) {
    const glm::dvec3 da(a), db(b);
    return glm::degrees(std::atan2(glm::length(glm::cross(da, db)), glm::dot(da, db)));
}

glm::vec3 round_trip(glm::vec3 n, int bits) {
    return shader::oct_decode(
        shader::oct_dequantize(shader::oct_quantize(shader::oct_encode(n), bits), bits));
}

std::vector<glm::vec3> test_vectors() {
    std::vector<glm::vec3> v;
    // Poles, axes, octant edges and corners, and points just off the fold |x| + |y| = 1.
    for (const float s : {1.0f, -1.0f}) {
        v.push_back({s, 0, 0});
        v.push_back({0, s, 0});
        v.push_back({0, 0, s});
        for (const float t : {1.0f, -1.0f}) {
            v.push_back(glm::normalize(glm::vec3(s, t, 0)));
            v.push_back(glm::normalize(glm::vec3(s, 0, t)));
            v.push_back(glm::normalize(glm::vec3(0, s, t)));
            for (const float u : {1.0f, -1.0f}) {
                v.push_back(glm::normalize(glm::vec3(s, t, u)));
                v.push_back(glm::normalize(glm::vec3(s, t, u * 1e-4f)));
            }
        }
    }
    std::mt19937 rng(7);
    std::normal_distribution<float> normal;
    for (int i = 0; i < 200000; ++i) {
        glm::vec3 n(normal(rng), normal(rng), normal(rng));
        if (glm::length(n) > 1e-3f) {
            v.push_back(glm::normalize(n));
        }
    }
    return v;
}

TEST(Octahedral, RoundTripErrorBounds) {
    const std::vector<glm::vec3> vectors = test_vectors();
    // The worst angle is about the diagonal of a quantisation cell where the map stretches most;
    // bounds have ~20-30% headroom over the measured values over the whole sphere (max / mean: 8 bits
    // 0.95° / 0.34°, 10 bits 0.23° / 0.084°, 16 bits 0.0036° / 0.0013°, docs/rendering.md "Fur textures and
    // precision").
    struct Case {
        int bits;
        double max_deg;
        double mean_deg;
    };
    for (const Case c : {Case{8, 1.25, 0.4}, Case{10, 0.3, 0.1}, Case{16, 0.005, 0.0016}}) {
        double max_err = 0, mean_err = 0;
        for (const glm::vec3 n : vectors) {
            const glm::vec3 d = round_trip(n, c.bits);
            const double err = angle_deg(n, d);
            max_err = std::max(max_err, err);
            mean_err += err;
            ASSERT_NEAR(glm::length(d), 1.0f, 1e-6f) << c.bits << " bits";
        }
        mean_err /= double(vectors.size());
        std::printf("%2d bits: max %.4g°, mean %.4g°\n", c.bits, max_err, mean_err);
        EXPECT_LT(max_err, c.max_deg) << c.bits << " bits";
        EXPECT_LT(mean_err, c.mean_deg) << c.bits << " bits";
        // Finer quantisation should be near 4x (8 -> 10 bits) better; a broken scale would not be.
        EXPECT_GT(mean_err, c.mean_deg / 20) << c.bits << " bits";
    }
}

TEST(Octahedral, UnquantisedRoundTripIsNearExactAndUnitLength) {
    for (const glm::vec3 n : test_vectors()) {
        const glm::vec2 e = shader::oct_encode(n);
        ASSERT_LE(std::abs(e.x), 1.0f);
        ASSERT_LE(std::abs(e.y), 1.0f);
        const glm::vec3 d = shader::oct_decode(e);
        ASSERT_NEAR(glm::length(d), 1.0f, 1e-6f);
        ASSERT_LT(glm::length(d - n), 1e-6f) << n.x << " " << n.y << " " << n.z;
    }
}

TEST(Octahedral, PolesAreExact) {
    for (const int bits : {8, 10, 16}) {
        EXPECT_EQ(shader::oct_encode({0, 0, 1}), glm::vec2(0, 0));
        EXPECT_EQ(round_trip({0, 0, 1}, bits), glm::vec3(0, 0, 1)) << bits;
        EXPECT_EQ(round_trip({0, 0, -1}, bits), glm::vec3(0, 0, -1)) << bits;
        const glm::vec2 south = shader::oct_encode({0, 0, -1});
        EXPECT_EQ(glm::abs(south), glm::vec2(1, 1));
        const float full = float((1 << (bits - 1)) - 1);
        EXPECT_EQ(glm::abs(shader::oct_quantize(south, bits)), glm::vec2(full, full));
    }
}

TEST(Octahedral, UpperHemisphereStaysInsideTheDiamond) {
    // Why bilinear filtering of encoded axes is safe for the fur (all axes have z >= 0).
    for (const glm::vec3 n : test_vectors()) {
        if (n.z >= 0) {
            const glm::vec2 e = shader::oct_encode(n);
            ASSERT_LE(std::abs(e.x) + std::abs(e.y), 1.0f + 1e-6f);
        }
    }
}

} // namespace
} // namespace pelt::test
