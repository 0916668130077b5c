#include "pelt/engine/direct_light.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "common/cxx.h"
#include "pelt/bake/direct_map.h"
#include "pelt/core/error.h"
#include "quadrature.h"

namespace pelt::engine {
namespace {

static_assert(shader::DIRECT_FIT_ROWS == int(std::tuple_size_v<DirectLightFit>));
// The column's two floats follow the widest fit's D and z0 in the last row.
static_assert(shader::DIRECT_FIT_BANDS * shader::DIRECT_FIT_BANDS + 1 <= 4 * shader::DIRECT_COLUMN_ROW + 2 &&
              shader::DIRECT_COLUMN_ROW == shader::DIRECT_FIT_ROWS - 1);

// W's m = 0 block, row-major, at most DIRECT_FIT_BANDS wide.
using Block = std::array<double, size_t(shader::DIRECT_FIT_BANDS) * shader::DIRECT_FIT_BANDS>;

// The inverse of the symmetric positive definite n x n matrix `a` (row-major) by Gauss-Jordan elimination
// without pivoting, which such a matrix does not need; a cap of positive area keeps G, and so W, definite.
Block inverse(Block a, int n) {
    Block inv{};
    for (int i = 0; i < n; ++i) {
        inv[size_t(i * n + i)] = 1.0;
    }
    for (int p = 0; p < n; ++p) {
        const double pivot = a[size_t(p * n + p)];
        for (int k = 0; k < n; ++k) {
            a[size_t(p * n + k)] /= pivot;
            inv[size_t(p * n + k)] /= pivot;
        }
        for (int r = 0; r < n; ++r) {
            if (r == p) {
                continue;
            }
            const double f = a[size_t(r * n + p)];
            for (int k = 0; k < n; ++k) {
                a[size_t(r * n + k)] -= f * a[size_t(p * n + k)];
                inv[size_t(r * n + k)] -= f * inv[size_t(p * n + k)];
            }
        }
    }
    return inv;
}

} // namespace

float direct_light_horizon(const bake::BakeConfig& config, uint32_t level) {
    return bake::light_horizon(config, level);
}

DirectLightFit direct_light_fit(uint32_t bands, float horizon, float off_cap_weight) {
    if (bands < 1 || bands > uint32_t(shader::SH_MAX_BANDS)) {
        throw Error("direct_light_fit: bands must be 1 .. " + std::to_string(shader::SH_MAX_BANDS) +
                    ", got " + std::to_string(bands));
    }
    if (!(horizon >= -1.0f && horizon < 1.0f)) {
        throw Error("direct_light_fit: horizon must be in [-1, 1), got " + std::to_string(horizon));
    }
    if (!(off_cap_weight >= 0.0f && off_cap_weight <= 1.0f)) {
        throw Error("direct_light_fit: off_cap_weight must be in [0, 1], got " +
                    std::to_string(off_cap_weight));
    }
    const int n = std::min(int(bands), shader::DIRECT_FIT_BANDS);
    // G's m = 0 block over the cap z > horizon: 2 pi integral Y_l0 Y_l'0 dz, Y_l0 = k_l P_l(z). The product
    // is a polynomial of degree < 2 DIRECT_FIT_BANDS - 1 in z, which the DIRECT_FIT_BANDS-point
    // Gauss-Legendre rule integrates exactly.
    std::vector<double> nodes;
    std::vector<double> weights;
    gauss_legendre(shader::DIRECT_FIT_BANDS, nodes, weights);
    const auto k = [](int l) { return std::sqrt((2.0 * l + 1.0) / (4.0 * std::numbers::pi)); };
    Block w{};
    const double half = 0.5 * (1.0 - double(horizon));
    for (size_t i = 0; i < nodes.size(); ++i) {
        const double z = double(horizon) + half * (nodes[i] + 1.0);
        std::array<double, shader::DIRECT_FIT_BANDS> p{};
        p[0] = 1.0;
        for (int l = 1; l < n; ++l) {
            p[size_t(l)] = l == 1 ? z : ((2 * l - 1) * z * p[size_t(l - 1)] - (l - 1) * p[size_t(l - 2)]) / l;
        }
        for (int r = 0; r < n; ++r) {
            for (int c = 0; c < n; ++c) {
                w[size_t(r * n + c)] +=
                    2.0 * std::numbers::pi * half * weights[i] * k(r) * p[size_t(r)] * k(c) * p[size_t(c)];
            }
        }
    }
    // W_0 = (1 - lambda) G_0 + lambda I; D = k_l k_l' (W_0^-1 - I), row-major, then the horizon.
    for (int r = 0; r < n; ++r) {
        for (int c = 0; c < n; ++c) {
            w[size_t(r * n + c)] =
                (1.0 - off_cap_weight) * w[size_t(r * n + c)] + (r == c ? off_cap_weight : 0.0);
        }
    }
    const Block inv = inverse(w, n);
    DirectLightFit fit{};
    const auto put = [&fit](int index, float value) { fit[size_t(index / 4)][index % 4] = value; };
    for (int r = 0; r < n; ++r) {
        for (int c = 0; c < n; ++c) {
            put(r * n + c, float(k(r) * k(c) * (inv[size_t(r * n + c)] - (r == c ? 1.0 : 0.0))));
        }
    }
    put(n * n, horizon);
    return fit;
}

std::vector<glm::vec4> direct_light_fit_table(const bake::BakeConfig& config, float off_cap_weight) {
    const uint32_t levels = config.volume.size[2];
    std::vector<glm::vec4> table;
    table.reserve(size_t(levels) * std::tuple_size_v<DirectLightFit>);
    for (uint32_t k = 0; k < levels; ++k) {
        const DirectLightFit fit =
            direct_light_fit(config.transfer.bands, direct_light_horizon(config, k), off_cap_weight);
        table.insert(table.end(), fit.begin(), fit.end());
    }
    return table;
}

std::vector<glm::vec2> fur_column(const bake::BakeResult& bake) {
    const bake::BakeConfig& config = bake.config;
    if (bake.density.size() != config.voxel_count()) {
        throw Error("fur_column: the density has " + std::to_string(bake.density.size()) +
                    " values, expected the config's " + std::to_string(config.voxel_count()));
    }
    const uint32_t levels = config.volume.size[2];
    const size_t per_level = size_t(config.volume.size[0]) * config.volume.size[1];
    // Each level's summed density (the tile's mean times its voxels: the same factor for every level).
    std::vector<double> sum(levels, 0.0);
    for (uint32_t k = 0; k < levels; ++k) {
        for (size_t i = 0; i < per_level; ++i) {
            sum[k] += double(bake.density[size_t(k) * per_level + i]);
        }
    }
    double total = 0.0;
    for (const double s : sum) {
        total += s;
    }
    std::vector<glm::vec2> column(levels, glm::vec2(0.0f));
    double below = 0.0;
    for (uint32_t k = 0; k < levels && total > 0.0; ++k) {
        column[k] = glm::vec2(float(below / total), float((below + sum[k]) / total));
        below += sum[k];
    }
    return column;
}

} // namespace pelt::engine
