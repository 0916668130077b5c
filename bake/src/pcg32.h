#pragma once

#include <cstdint>

namespace pelt::bake {

// PCG32 (O'Neill 2014, XSH-RR output): small, fast and identical on every platform, so a seed means the
// same hairs and directions everywhere.
class Pcg32 {
public:
    explicit Pcg32(uint64_t seed, uint64_t stream = 0x5851f42d4c957f2dULL) : increment_((stream << 1u) | 1u) {
        next();
        state_ += seed;
        next();
    }

    uint32_t next() {
        const uint64_t old = state_;
        state_ = old * 6364136223846793005ULL + increment_;
        const auto xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        const auto rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }

    // Uniform in [0, 1) with 24 random bits (exactly representable in float).
    float uniform() { return float(next() >> 8) * (1.0f / 16777216.0f); }
    float uniform(float lo, float hi) { return lo + (hi - lo) * uniform(); }

private:
    uint64_t state_ = 0;
    uint64_t increment_;
};

} // namespace pelt::bake
