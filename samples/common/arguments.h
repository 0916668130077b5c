#pragma once

// Argument parsing shared by the sample programs (pelt, pelt-viewer): the values, without the messages,
// which each program words in its own style.
#include <cmath>
#include <cstdint>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "pelt/gpu/error.h"

namespace pelt::samples {

// A bad command line: the programs exit with status 2 (a runtime pelt::Error exits 1).
struct UsageError : Error {
    using Error::Error;
};

// `text` as comma-separated finite numbers ("1,2.5,-3"), or nullopt when a part is empty, not a number or not
// finite.
inline std::optional<std::vector<float>> split_floats(const std::string& text) {
    std::vector<float> out;
    size_t start = 0;
    while (start <= text.size()) {
        const size_t end = std::min(text.find(',', start), text.size());
        const std::string part = text.substr(start, end - start);
        size_t used = 0;
        float v = 0.0f;
        try {
            v = std::stof(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (part.empty() || used != part.size() || !std::isfinite(v)) {
            return std::nullopt;
        }
        out.push_back(v);
        start = end + 1;
    }
    return out;
}

// `text` as a decimal integer in [min, max] (digits only, at most 9 of them), or nullopt.
inline std::optional<uint32_t> parse_uint(const std::string& text, uint32_t min, uint32_t max) {
    if (text.empty() || text.size() > 9 || text.find_first_not_of("0123456789") != std::string::npos) {
        return std::nullopt;
    }
    const unsigned long v = std::stoul(text);
    if (v < min || v > max) {
        return std::nullopt;
    }
    return uint32_t(v);
}

} // namespace pelt::samples
