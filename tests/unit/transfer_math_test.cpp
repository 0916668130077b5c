// Tests of transfer_transmittance in shaders/common/transfer.h: T = exp(-r sum rho_k l_k) from a voxel
// centre by exact traversal with x/y wrap. Checked against closed forms and against an independent
// double-precision traversal that sorts every plane crossing of the ray (no incremental stepping).
#include "common/cxx.h"
#include "support/directions.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

namespace {

namespace ps = pelt::shader;

struct Volume {
    ps::TransferParams p{};
    std::vector<float> density;

    Volume(uint32_t nx, uint32_t ny, uint32_t nz, float tile, float height, float extinction) {
        p.size_x = nx;
        p.size_y = ny;
        p.size_z = nz;
        p.tile = tile;
        p.height = height;
        p.extinction = extinction;
        p.optical_limit = 3.0e38f; // disabled
        p.max_distance = 1.0e6f;
        p.below_open = 0u;
        density.assign(std::size_t(nx) * ny * nz, 0.0f);
    }

    uint32_t index(uint32_t i, uint32_t j, uint32_t k) const { return (k * p.size_y + j) * p.size_x + i; }

    float& at(uint32_t i, uint32_t j, uint32_t k) { return density[index(i, j, k)]; }

    double cell(int axis) const {
        return axis == 2 ? double(p.height) / p.size_z : double(p.tile) / (axis == 0 ? p.size_x : p.size_y);
    }

    // 0: max_steps from the bound the bake uses (transfer_max_steps in bake/include/pelt/bake/limits.h),
    // which a ray of length max_distance never reaches; otherwise this many steps.
    uint32_t steps_override = 0;

    float transmittance(uint32_t i, uint32_t j, uint32_t k, ps::vec3 d) const {
        ps::TransferParams q = p;
        const double per_length =
            p.size_x / double(p.tile) + p.size_y / double(p.tile) + p.size_z / double(p.height);
        q.max_steps =
            steps_override != 0 ? steps_override : uint32_t(double(p.max_distance) * per_length) + 3u;
        return ps::transfer_transmittance(density.data(), q, index(i, j, k), d);
    }

    // Independent oracle: the optical depth sum rho l along the ray from the centre of voxel (i, j, k),
    // in double. Every crossing of a cell plane by the ray (up to its end) is listed and sorted; each
    // piece between consecutive crossings lies in one voxel, found from the piece's midpoint. Returns
    // a negative value where the ray ends on the opaque skin.
    double optical_depth(uint32_t i, uint32_t j, uint32_t k, ps::vec3 dir) const {
        const double d[3] = {double(dir.x), double(dir.y), double(dir.z)};
        const double start[3] = {(i + 0.5) * cell(0), (j + 0.5) * cell(1), (k + 0.5) * cell(2)};
        if (d[2] < 0.0 && p.below_open == 0u) {
            return -1.0;
        }
        double t_end = double(p.max_distance);
        if (d[2] > 0.0) {
            t_end = std::min(t_end, (double(p.height) - start[2]) / d[2]);
        } else if (d[2] < 0.0) {
            t_end = std::min(t_end, start[2] / -d[2]);
        }
        std::vector<double> ts = {0.0, t_end};
        for (int a = 0; a < 3; ++a) {
            if (d[a] == 0.0) {
                continue;
            }
            const double end = start[a] + d[a] * t_end;
            const long lo = long(std::floor(std::min(start[a], end) / cell(a)));
            const long hi = long(std::ceil(std::max(start[a], end) / cell(a)));
            for (long n = lo; n <= hi; ++n) {
                const double t = (n * cell(a) - start[a]) / d[a];
                if (t > 0.0 && t < t_end) {
                    ts.push_back(t);
                }
            }
        }
        std::sort(ts.begin(), ts.end());
        const long size[3] = {long(p.size_x), long(p.size_y), long(p.size_z)};
        double optical = 0.0;
        for (std::size_t n = 0; n + 1 < ts.size(); ++n) {
            const double mid = 0.5 * (ts[n] + ts[n + 1]);
            long v[3];
            for (int a = 0; a < 3; ++a) {
                const long c = long(std::floor((start[a] + d[a] * mid) / cell(a)));
                v[a] = a == 2 ? std::clamp(c, 0L, size[2] - 1) : ((c % size[a]) + size[a]) % size[a];
            }
            optical +=
                double(density[index(uint32_t(v[0]), uint32_t(v[1]), uint32_t(v[2]))]) * (ts[n + 1] - ts[n]);
        }
        return optical;
    }
};

ps::vec3 unit(double x, double y, double z) {
    const double len = std::sqrt(x * x + y * y + z * z);
    return ps::vec3(float(x / len), float(y / len), float(z / len));
}

ps::vec3 random_unit(std::mt19937& rng) {
    return pelt::test::sphere::to_float(pelt::test::sphere::random_unit(rng));
}

TEST(TransferTransmittance, OracleOnAClosedForm) {
    // The oracle itself: a homogeneous slab, a slanted ray, and the path to the top over w_z.
    Volume v(4, 4, 4, 1.0f, 1.0f, 1.0f);
    std::fill(v.density.begin(), v.density.end(), 1.0f);
    const ps::vec3 d = unit(0.3, 0.4, 0.5);
    EXPECT_NEAR(v.optical_depth(1, 2, 0, d), (1.0 - 0.125) / double(d.z), 1e-12);
}

TEST(TransferTransmittance, EmptyVolume) {
    Volume v(4, 5, 3, 1.0f, 0.6f, 2.0f);
    std::mt19937 rng(41);
    for (int n = 0; n < 500; ++n) {
        ps::vec3 d = random_unit(rng);
        const uint32_t i = uint32_t(n % 4);
        const uint32_t j = uint32_t(n % 5);
        const uint32_t k = uint32_t(n % 3);
        if (d.z == 0.0f) {
            continue;
        }
        v.p.below_open = 0u;
        EXPECT_EQ(v.transmittance(i, j, k, d), d.z > 0.0f ? 1.0f : 0.0f);
        v.p.below_open = 1u;
        EXPECT_EQ(v.transmittance(i, j, k, d), 1.0f);
    }
    // Straight down: blocked by the opaque skin, open otherwise.
    v.p.below_open = 0u;
    EXPECT_EQ(v.transmittance(2, 2, 2, ps::vec3(0, 0, -1)), 0.0f);
    v.p.below_open = 1u;
    EXPECT_EQ(v.transmittance(2, 2, 2, ps::vec3(0, 0, -1)), 1.0f);
    // Exactly horizontal never leaves: it ends at max_distance, still unattenuated.
    v.p.below_open = 0u;
    v.p.max_distance = 20.0f;
    EXPECT_EQ(v.transmittance(1, 1, 1, unit(1, 2, 0)), 1.0f);
}

TEST(TransferTransmittance, HomogeneousVolume) {
    const double rho = 0.5;
    const double r = 1.5;
    Volume v(8, 6, 5, 1.0f, 0.4f, float(r));
    std::fill(v.density.begin(), v.density.end(), float(rho));
    std::mt19937 rng(42);
    double worst = 0.0;
    for (int n = 0; n < 2000; ++n) {
        ps::vec3 d = random_unit(rng);
        if (d.z < 0.15f) {
            continue; // keep the optical depth ~1 so T is well scaled
        }
        const uint32_t k = uint32_t(n % 5);
        const double depth = double(v.p.height) - (k + 0.5) * v.cell(2); // from the voxel centre to the top
        const double expected = std::exp(-r * rho * depth / double(d.z));
        const double got = v.transmittance(uint32_t(n % 8), uint32_t(n % 6), k, d);
        EXPECT_NEAR(got, expected, 1e-5 * expected)
            << "k " << k << ", d (" << d.x << ", " << d.y << ", " << d.z << ")";
        worst = std::max(worst, std::abs(got - expected) / expected);
    }
    std::printf("[ measured ] homogeneous volume: max relative error of T %.3g\n", worst);
}

TEST(TransferTransmittance, VerticalRayCrossesWholeCellsAndHalfTheStart) {
    // Only column (1, 2) is dense, with a different density on every level, so each level's weight is
    // visible: the start voxel counts half a cell, every other voxel on the way one cell.
    Volume v(4, 4, 6, 1.0f, 0.9f, 0.3f);
    for (uint32_t k = 0; k < 6; ++k) {
        v.at(1, 2, k) = float(k + 1);
    }
    const double dz = v.cell(2);
    for (uint32_t k = 0; k < 6; ++k) {
        double up = 0.5 * dz * (k + 1);
        for (uint32_t m = k + 1; m < 6; ++m) {
            up += dz * (m + 1);
        }
        double down = 0.5 * dz * (k + 1);
        for (uint32_t m = 0; m < k; ++m) {
            down += dz * (m + 1);
        }
        const double t_up = std::exp(-0.3 * up);
        const double t_down = std::exp(-0.3 * down);
        v.p.below_open = 0u;
        EXPECT_NEAR(v.transmittance(1, 2, k, ps::vec3(0, 0, 1)), t_up, 1e-6 * t_up) << "k " << k;
        EXPECT_EQ(v.transmittance(1, 2, k, ps::vec3(0, 0, -1)), 0.0f);
        v.p.below_open = 1u;
        EXPECT_NEAR(v.transmittance(1, 2, k, ps::vec3(0, 0, -1)), t_down, 1e-6 * t_down) << "k " << k;
        // The neighbouring columns see none of it.
        EXPECT_EQ(v.transmittance(0, 2, k, ps::vec3(0, 0, 1)), 1.0f);
        EXPECT_EQ(v.transmittance(1, 3, k, ps::vec3(0, 0, -1)), 1.0f);
    }
}

// Length of the ray x(t) = x0 + t dx, t in [0, t_end] (dx > 0), inside the cells {x mod tile in [0, w)}.
double length_in_wrapped_column(double x0, double dx, double t_end, double tile, double w) {
    const double x1 = x0 + dx * t_end;
    double inside = 0.0;
    for (long n = long(std::floor(x0 / tile)); n <= long(std::floor(x1 / tile)); ++n) {
        const double a = std::max(x0, n * tile);
        const double b = std::min(x1, n * tile + w);
        inside += std::max(0.0, b - a);
    }
    return inside / dx;
}

TEST(TransferTransmittance, WrapsInXAndY) {
    const double tile = 1.0;
    const double height = 1.0;
    for (int axis = 0; axis < 2; ++axis) {
        // Density 1 in column x = 0 (axis 0) or row y = 0 (axis 1) only; the ray starts in the last
        // column (row) heading +x (+y), leaves through x = tile and comes back in at x = 0, many times.
        Volume v(4, 3, 4, float(tile), float(height), 1.0f);
        for (uint32_t k = 0; k < 4; ++k) {
            for (uint32_t j = 0; j < 3; ++j) {
                for (uint32_t i = 0; i < 4; ++i) {
                    v.at(i, j, k) = (axis == 0 ? i == 0 : j == 0) ? 1.0f : 0.0f;
                }
            }
        }
        const uint32_t n = axis == 0 ? 4u : 3u;
        const double w = v.cell(axis);
        for (const double slope : {0.35, 0.1, 0.031}) {
            const ps::vec3 d = axis == 0 ? unit(1.0, 0.0, slope) : unit(0.0, 1.0, slope);
            const uint32_t k = 1;
            const double z0 = (k + 0.5) * v.cell(2);
            const double t_end = (height - z0) / double(d.z);
            const double x0 = (n - 0.5) * w;
            const double expected =
                length_in_wrapped_column(x0, double(axis == 0 ? d.x : d.y), t_end, tile, w);
            ASSERT_GT(expected, 0.0);
            const float got = axis == 0 ? v.transmittance(n - 1, 1, k, d) : v.transmittance(2, n - 1, k, d);
            EXPECT_NEAR(-std::log(double(got)), expected, 1e-5 * expected)
                << "axis " << axis << ", slope " << slope;
            // Heading the other way from column (row) 1 crosses column 0 first, then wraps to the last.
            // Mirrored about x = w/2 (column 0 onto itself) it starts at -w/2 heading +x.
            const ps::vec3 back = axis == 0 ? unit(-1.0, 0.0, slope) : unit(0.0, -1.0, slope);
            const double along = std::abs(double(axis == 0 ? back.x : back.y));
            const double expected_back = length_in_wrapped_column(-0.5 * w, along, t_end, tile, w);
            const float got_back =
                axis == 0 ? v.transmittance(1, 1, k, back) : v.transmittance(2, 1, k, back);
            EXPECT_NEAR(-std::log(double(got_back)), expected_back, 1e-5 * expected_back)
                << "axis " << axis << ", slope " << slope << " (backwards)";
        }
    }
}

TEST(TransferTransmittance, MatchesSortedCrossingsOracle) {
    // Random densities and directions, including open-bottom rays and near-horizontal ones that wrap.
    std::mt19937 rng(43);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Volume v(5, 4, 6, 1.0f, 0.5f, 0.8f);
    for (float& rho : v.density) {
        rho = u(rng) < 0.3f ? 0.0f : u(rng);
    }
    v.p.below_open = 1u;
    v.p.max_distance = 12.0f;
    double worst = 0.0;
    for (int n = 0; n < 3000; ++n) {
        const ps::vec3 d = random_unit(rng);
        const uint32_t i = uint32_t(u(rng) * 5.0f) % 5;
        const uint32_t j = uint32_t(u(rng) * 4.0f) % 4;
        const uint32_t k = uint32_t(u(rng) * 6.0f) % 6;
        const double optical = v.optical_depth(i, j, k, d);
        const double expected = std::exp(-double(v.p.extinction) * optical);
        const double got = v.transmittance(i, j, k, d);
        // Relative to the optical depth (what the traversal sums), with a floor for T near 1.
        const double tol = 1e-5 * std::max(1.0, double(v.p.extinction) * optical) * expected;
        EXPECT_NEAR(got, expected, tol) << "voxel (" << i << ", " << j << ", " << k << "), d (" << d.x << ", "
                                        << d.y << ", " << d.z << ")";
        worst = std::max(worst, std::abs(got - expected) / (tol / 1e-5));
    }
    std::printf("[ measured ] random volume vs sorted-crossings oracle: max |T - T_oracle| / (max(1, r rho "
                "l) T) = %.3g\n",
                worst);
}

TEST(TransferTransmittance, OpticalLimitAndMaxDistance) {
    const double rho = 0.8;
    const double r = 2.0;
    Volume v(4, 4, 8, 1.0f, 1.0f, float(r));
    std::fill(v.density.begin(), v.density.end(), float(rho));
    const ps::vec3 up = ps::vec3(0, 0, 1);
    const double path = 1.0 - 0.5 * v.cell(2); // from the bottom voxel's centre to the top
    const double full = std::exp(-r * rho * path);
    // The limit is on r * sum rho l: just above the total, the ray is traced to the top; just below,
    // it is cut off as blocked.
    v.p.optical_limit = float(r * rho * path * 1.01);
    EXPECT_NEAR(v.transmittance(0, 0, 0, up), full, 1e-6 * full);
    v.p.optical_limit = float(r * rho * path * 0.99);
    EXPECT_EQ(v.transmittance(0, 0, 0, up), 0.0f);
    // Stopped as soon as it is exceeded, whatever the remaining path: a low voxel with a tiny limit.
    v.p.optical_limit = float(r * rho * 0.01);
    EXPECT_EQ(v.transmittance(1, 1, 0, unit(0.3, 0.2, 1.0)), 0.0f);
    v.p.optical_limit = 3.0e38f;

    // max_distance caps the path; the rest counts as empty.
    for (const double cap : {0.05, 0.3, 0.77}) {
        v.p.max_distance = float(cap);
        const double expected = std::exp(-r * rho * cap);
        EXPECT_NEAR(v.transmittance(0, 0, 0, up), expected, 1e-6 * expected) << "cap " << cap;
        const ps::vec3 slanted = unit(0.6, -0.3, 0.5);
        const double along = std::min(cap, path / double(slanted.z));
        EXPECT_NEAR(v.transmittance(2, 1, 0, slanted), std::exp(-r * rho * along), 1e-5) << "cap " << cap;
    }
    // A cap beyond the top changes nothing.
    v.p.max_distance = 5.0f;
    EXPECT_NEAR(v.transmittance(0, 0, 0, up), full, 1e-6 * full);
    // An exactly horizontal ray wraps until max_distance.
    v.p.max_distance = 7.3f;
    const double horizontal = std::exp(-r * rho * 7.3);
    EXPECT_NEAR(v.transmittance(3, 2, 5, unit(0.8, 0.6, 0.0)), horizontal, 1e-4 * horizontal);
}

TEST(TransferTransmittance, MaxStepsBoundsTheWalk) {
    // A vertical ray from the bottom voxel: step 1 is the start voxel's half cell, each further step one
    // whole cell; max_steps = n keeps exactly the first n of them.
    const double rho = 0.6;
    Volume v(2, 2, 8, 1.0f, 1.0f, 1.0f);
    std::fill(v.density.begin(), v.density.end(), float(rho));
    const double dz = v.cell(2);
    for (uint32_t n = 1; n <= 8; ++n) {
        v.steps_override = n;
        const double expected = std::exp(-rho * dz * (n - 0.5));
        EXPECT_NEAR(v.transmittance(0, 1, 0, ps::vec3(0, 0, 1)), expected, 1e-6 * expected)
            << "max_steps " << n;
    }
    // More steps than the ray needs change nothing.
    v.steps_override = 1000;
    EXPECT_NEAR(v.transmittance(0, 1, 0, ps::vec3(0, 0, 1)), std::exp(-rho * dz * 7.5), 1e-6);
}

} // namespace
