#include "pelt/bake/sampling.h"

#include <cmath>
#include <numbers>

#include "common/cxx.h"
#include "pcg32.h"

namespace pelt::bake {

std::vector<glm::vec3> random_sphere(uint32_t n, uint64_t seed) {
    Pcg32 rng(seed, 0x2545f4914f6cdd1dULL);
    std::vector<glm::vec3> points(n);
    for (uint32_t i = 0; i < n; ++i) {
        double x, y, z, len2;
        do {
            x = 2.0 * rng.uniform() - 1.0;
            y = 2.0 * rng.uniform() - 1.0;
            z = 2.0 * rng.uniform() - 1.0;
            len2 = x * x + y * y + z * z;
        } while (len2 > 1.0 || len2 < 1.0e-6);
        const double inv = 1.0 / std::sqrt(len2);
        points[i] = glm::vec3(float(x * inv), float(y * inv), float(z * inv));
    }
    return points;
}

std::vector<glm::vec3> transfer_directions(const BakeConfig& config) {
    return config.transfer.sampling == Sampling::fibonacci
               ? fibonacci_sphere(config.transfer.directions)
               : random_sphere(config.transfer.directions, config.transfer.seed);
}

std::vector<float> basis_table(const std::vector<glm::vec3>& directions, uint32_t bands) {
    const uint32_t coeffs = bands * bands;
    std::vector<float> table(directions.size() * coeffs);
    for (size_t n = 0; n < directions.size(); ++n) {
        float y[shader::SH_MAX_COEFFS];
        shader::sh_eval(directions[n], int(bands), y);
        std::copy(y, y + coeffs, table.begin() + ptrdiff_t(n * coeffs));
    }
    return table;
}

float hemisphere_spacing(uint32_t n) {
    return float(std::sqrt(2.0 * std::numbers::pi / n));
}

} // namespace pelt::bake
