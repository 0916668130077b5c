#pragma once

// What the stress tests (docs/accuracy.md "Numerical stress") check over and over: every value finite, two
// backends' agreement relative to the data's scale, and (tests/support/scratch_dir.h) a scratch directory
// for the files they write.

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

#include <glm/gtc/packing.hpp>
#include <gtest/gtest.h>

#include "support/scratch_dir.h"

namespace pelt::test {

inline bool all_finite(std::span<const float> values) {
    return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
}

// max |a - b| / (max |b| + floor): the backends' agreement relative to the data's scale.
inline double relative_max(std::span<const float> a, std::span<const float> b, double floor) {
    double worst = 0.0;
    double scale = floor;
    for (const float v : b) {
        scale = std::max(scale, double(std::abs(v)));
    }
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
        worst = std::max(worst, std::abs(double(a[i]) - double(b[i])));
    }
    return worst / scale;
}

// The index of the first half float of an RGBA16F image that is NaN or infinite, or -1.
inline int64_t first_non_finite_half(std::span<const std::byte> rgba16f) {
    for (size_t i = 0; i + 1 < rgba16f.size(); i += 2) {
        uint16_t half = 0;
        std::memcpy(&half, rgba16f.data() + i, sizeof(half));
        if (!std::isfinite(glm::unpackHalf1x16(half))) {
            return int64_t(i / 2);
        }
    }
    return -1;
}

} // namespace pelt::test
