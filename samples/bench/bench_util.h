#pragma once

// Small helpers shared by pelt-bench's cases: number formatting and the median of timed rounds.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace pelt::bench {

// `v` with `digits` decimals; `infinite` for an infinite value (a PSNR of identical images).
inline std::string fixed(double v, int digits, const char* infinite = "inf") {
    if (std::isinf(v)) {
        return infinite;
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", digits, v);
    return buf;
}

// The median (the mean of the two middle values for an even count); NaN for no values.
inline double median(std::vector<double> v) {
    if (v.empty()) {
        return NAN;
    }
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

} // namespace pelt::bench
