#pragma once

// An independent SH evaluation for tests, in double and through angles: the paper's eq. 2.2 with the
// associated Legendre recurrence, Y_lm = sqrt(2) K_l^m P_l^|m|(cos theta) times cos(m phi) (m > 0) or
// sin(|m| phi) (m < 0), K_l^m P_l^0 for m = 0, Condon-Shortley phase in P. Deliberately unlike
// shaders/common/sh.h (Cartesian recurrence, float), so agreement means something.

#include <cmath>
#include <cstdlib>

namespace pelt::test::oracle {

inline constexpr double pi = 3.14159265358979323846;

inline double factorial(int n) {
    double f = 1.0;
    for (int k = 2; k <= n; ++k) {
        f *= k;
    }
    return f;
}

// Associated Legendre P_l^m(x), m >= 0, with the Condon-Shortley phase: P_m^m = (-1)^m (2m-1)!! sin^m,
// P_{m+1}^m = x (2m+1) P_m^m, (l-m) P_l^m = (2l-1) x P_{l-1}^m - (l+m-1) P_{l-2}^m.
inline double assoc_legendre(int l, int m, double x, double sin_theta) {
    double p_mm = 1.0;
    for (int k = 1; k <= m; ++k) {
        p_mm *= -(2.0 * k - 1.0) * sin_theta;
    }
    if (l == m) {
        return p_mm;
    }
    double p_prev = p_mm;
    double p = x * (2.0 * m + 1.0) * p_mm;
    for (int k = m + 2; k <= l; ++k) {
        const double next = ((2.0 * k - 1.0) * x * p - (k + m - 1.0) * p_prev) / (k - m);
        p_prev = p;
        p = next;
    }
    return p;
}

// Y_lm at the direction (x, y, z) (normalised here).
inline double sh(int l, int m, double x, double y, double z) {
    const double len = std::sqrt(x * x + y * y + z * z);
    x /= len;
    y /= len;
    z /= len;
    const double theta = std::atan2(std::hypot(x, y), z);
    const double phi = std::atan2(y, x);
    const int am = std::abs(m);
    const double k = std::sqrt((2.0 * l + 1.0) / (4.0 * pi) * factorial(l - am) / factorial(l + am));
    const double p = assoc_legendre(l, am, std::cos(theta), std::sin(theta));
    if (m == 0) {
        return k * p;
    }
    return std::sqrt(2.0) * k * p * (m > 0 ? std::cos(m * phi) : std::sin(am * phi));
}

} // namespace pelt::test::oracle
