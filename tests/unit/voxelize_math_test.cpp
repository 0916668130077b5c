// Tests of the voxelizer's math in shaders/common/voxelize.h: the exact disc-rectangle area against
// numerical integration in double, and the coverage/density of hairs on a small periodic grid.
#include "common/cxx.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

namespace {

namespace ps = pelt::shader;

constexpr double kPi = 3.14159265358979323846;

// Area of the disc (c, r) inside [lo, hi] by integrating the clipped vertical chord over x. Substituting
// x = cx + r sin(theta) removes the square-root singularity of the chord at the disc's sides, so the
// midpoint rule converges as h^2 (the kinks where the chord meets lo.y or hi.y are O(h^2) too).
double disc_rect_area_numeric(double cx, double cy, double r, double lox, double loy, double hix, double hiy,
                              int steps = 20000) {
    const double a0 = std::asin(std::clamp((lox - cx) / r, -1.0, 1.0));
    const double a1 = std::asin(std::clamp((hix - cx) / r, -1.0, 1.0));
    if (a1 <= a0) {
        return 0.0;
    }
    const double h = (a1 - a0) / steps;
    double sum = 0.0;
    for (int i = 0; i < steps; ++i) {
        const double theta = a0 + (i + 0.5) * h;
        const double half = r * std::cos(theta); // half chord at x = cx + r sin(theta); dx = half dtheta
        const double y0 = std::max(cy - half, loy);
        const double y1 = std::min(cy + half, hiy);
        sum += std::max(0.0, y1 - y0) * half;
    }
    return sum * h;
}

struct DiscRect {
    float cx, cy, r, lox, loy, hix, hiy;
};

float area_under_test(const DiscRect& d) {
    return ps::voxelize_disc_rect_area(ps::vec2(d.cx, d.cy), d.r, ps::vec2(d.lox, d.loy),
                                       ps::vec2(d.hix, d.hiy));
}

double area_numeric(const DiscRect& d) {
    return disc_rect_area_numeric(d.cx, d.cy, d.r, d.lox, d.loy, d.hix, d.hiy);
}

// Relative 1e-4 of the overlap, but never below 2e-6 r^2 (~16 ulps of r^2): the result is a sum of four
// quadrant areas of size ~r^2, so a sliver's float value cannot be better than a few ulps of r^2, and
// the brief's 1e-9 absolute floor is only reachable for r below ~0.05.
double area_tolerance(const DiscRect& d, double expected) {
    return std::max(1e-4 * std::abs(expected), 2e-6 * double(d.r) * double(d.r));
}

void expect_area(const DiscRect& d, double expected, const char* what) {
    const double got = area_under_test(d);
    EXPECT_NEAR(got, expected, area_tolerance(d, expected))
        << what << ": disc (" << d.cx << ", " << d.cy << ") r " << d.r << ", rect [" << d.lox << ", " << d.hix
        << "] x [" << d.loy << ", " << d.hiy << "]";
}

TEST(VoxelizeAsin, MatchesTheLibraryAsin) {
    // The arithmetic-only asin(a / r) that both backends share: float rounding (~1.2e-7 near pi/2) is all
    // the error it may add, over [0, 1] including both ends and the series/half-angle switch at 1/2.
    double worst = 0.0;
    for (int i = 0; i <= 200000; ++i) {
        const float x = float(i / 200000.0);
        worst = std::max(worst, std::abs(double(ps::voxelize_asin_ratio(x, 1.0f)) - std::asin(double(x))));
    }
    for (const float x : {1.0f, 0.5f, std::nextafter(0.5f, 1.0f), std::nextafter(1.0f, 0.0f), 1e-30f}) {
        worst = std::max(worst, std::abs(double(ps::voxelize_asin_ratio(x, 1.0f)) - std::asin(double(x))));
        // Scaled: asin(a / r) depends on the ratio only.
        worst = std::max(worst,
                         std::abs(double(ps::voxelize_asin_ratio(0.25f * x, 0.25f)) - std::asin(double(x))));
    }
    EXPECT_LE(worst, 3e-7);
    std::printf("[ measured ] voxelize_asin: max |error| %.3g\n", worst);
}

TEST(VoxelizeDiscRectArea, NumericOracleIsAccurate) {
    // The oracle itself on closed forms: the whole disc, a half and a quarter.
    EXPECT_NEAR(disc_rect_area_numeric(0.0, 0.0, 1.0, -2.0, -2.0, 2.0, 2.0), kPi, 1e-9);
    EXPECT_NEAR(disc_rect_area_numeric(0.0, 0.0, 1.0, 0.0, -2.0, 2.0, 2.0), kPi / 2.0, 1e-9);
    EXPECT_NEAR(disc_rect_area_numeric(0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 2.0), kPi / 4.0, 1e-9);
    // Circular segment of height 1 - d: r^2 acos(d) - d sqrt(1 - d^2).
    EXPECT_NEAR(disc_rect_area_numeric(0.0, 0.0, 1.0, 0.6, -2.0, 2.0, 2.0), std::acos(0.6) - 0.6 * 0.8, 1e-9);
}

TEST(VoxelizeDiscRectArea, RandomDiscsAndRectangles) {
    std::mt19937 rng(31);
    std::uniform_real_distribution<float> pos(-1.0f, 1.0f);
    std::uniform_real_distribution<float> radius(0.01f, 1.0f);
    std::uniform_real_distribution<float> size(0.01f, 2.0f);
    double worst = 0.0;
    int nonzero = 0;
    for (int n = 0; n < 3000; ++n) {
        const float lox = pos(rng) - 0.5f;
        const float loy = pos(rng) - 0.5f;
        const DiscRect d{pos(rng), pos(rng), radius(rng), lox, loy, lox + size(rng), loy + size(rng)};
        const double expected = area_numeric(d);
        expect_area(d, expected, "random");
        if (expected > 0.0) {
            ++nonzero;
            worst = std::max(worst, std::abs(area_under_test(d) - expected) / (double(d.r) * d.r));
        }
    }
    EXPECT_GT(nonzero, 1000); // the sample must actually exercise overlaps
    std::printf("[ measured ] disc-rect area: max error / r^2 = %.3g over %d overlapping cases\n", worst,
                nonzero);
}

TEST(VoxelizeDiscRectArea, EdgesNearTheCentreLineOrTheRim) {
    // A rectangle side at distance k r (k = 1e-7 .. 1e-1) from the centre line or from the rim: where
    // r^2 - t^2 cancels and asin(t / r) is ill-conditioned (t near r).
    std::mt19937 rng(32);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    double worst = 0.0;
    int count = 0;
    while (count < 3000) {
        const float r = 0.05f + 0.95f * u(rng);
        const float cx = u(rng) - 0.5f;
        const float cy = u(rng) - 0.5f;
        DiscRect d{cx, cy, r, cx - 2.0f * u(rng), cy - 2.0f * u(rng), cx + 2.0f * u(rng), cy + 2.0f * u(rng)};
        const float k = std::pow(10.0f, -1.0f - 6.0f * u(rng)) * (u(rng) < 0.5f ? -1.0f : 1.0f);
        const float base = u(rng) < 0.5f ? 0.0f : (u(rng) < 0.5f ? r : -r);
        float* sides[4] = {&d.lox, &d.loy, &d.hix, &d.hiy};
        const int side = int(u(rng) * 4.0f) % 4;
        *sides[side] = (side % 2 == 0 ? cx : cy) + base + k * r;
        if (d.hix <= d.lox || d.hiy <= d.loy) {
            continue;
        }
        ++count;
        const double expected = area_numeric(d);
        expect_area(d, expected, "edge near centre or rim");
        worst = std::max(worst, std::abs(area_under_test(d) - expected) / (double(r) * r));
    }
    std::printf("[ measured ] disc-rect area, edges near centre/rim: max error / r^2 = %.3g\n", worst);
}

TEST(VoxelizeDiscRectArea, SpecialConfigurations) {
    const double pi_r2 = kPi * 0.2 * 0.2;
    expect_area({0.5f, 0.5f, 0.2f, 0.0f, 0.0f, 1.0f, 1.0f}, pi_r2, "disc inside");
    expect_area({0.5f, 0.5f, 0.2f, 0.5f, 0.5f, 5.0f, 5.0f}, pi_r2 / 4.0, "centre on the lower-left corner");
    expect_area({0.5f, 0.5f, 0.2f, -5.0f, -5.0f, 0.5f, 0.5f}, pi_r2 / 4.0,
                "centre on the upper-right corner");
    expect_area({0.5f, 0.5f, 0.2f, -5.0f, 0.5f, 0.5f, 5.0f}, pi_r2 / 4.0, "centre on the upper-left corner");
    expect_area({0.5f, 0.5f, 0.2f, 0.5f, -5.0f, 5.0f, 5.0f}, pi_r2 / 2.0, "centre on an edge");
    // Rectangle inside the disc: its own area (its corners are within 0.059 of the centre).
    expect_area({0.5f, 0.5f, 0.2f, 0.45f, 0.47f, 0.55f, 0.53f}, 0.1 * 0.06, "rect inside");
    expect_area({0.0f, 0.0f, 1.0f, -0.25f, -0.5f, 0.5f, 0.25f}, 0.75 * 0.75, "rect inside a large disc");
    // Outside, including external tangency to each side and a corner just out of reach.
    EXPECT_EQ(area_under_test({0.5f, 0.5f, 0.2f, 2.0f, 2.0f, 3.0f, 3.0f}), 0.0f);
    EXPECT_EQ(area_under_test({0.5f, 0.5f, 0.25f, 0.75f, 0.0f, 1.0f, 1.0f}), 0.0f);
    EXPECT_EQ(area_under_test({0.5f, 0.5f, 0.25f, 0.0f, 0.75f, 1.0f, 1.0f}), 0.0f);
    EXPECT_EQ(area_under_test({0.5f, 0.5f, 0.25f, -1.0f, 0.0f, 0.25f, 1.0f}), 0.0f);
    EXPECT_EQ(area_under_test({0.5f, 0.5f, 0.25f, 0.0f, -1.0f, 1.0f, 0.25f}), 0.0f);
    EXPECT_NEAR(area_under_test({0.0f, 0.0f, 1.0f, 0.71f, 0.71f, 2.0f, 2.0f}), 0.0, 1e-9);
    EXPECT_EQ(area_under_test({0.5f, 0.5f, 0.0f, 0.0f, 0.0f, 1.0f, 1.0f}), 0.0f); // zero radius
    // Internal tangency: the disc touches a side (or two) from inside.
    expect_area({0.25f, 0.5f, 0.25f, 0.0f, 0.0f, 1.0f, 1.0f}, kPi * 0.0625, "touching the left side");
    expect_area({0.75f, 0.75f, 0.25f, 0.0f, 0.0f, 1.0f, 1.0f}, kPi * 0.0625, "touching top and right");
    expect_area({0.5f, 0.5f, 0.5f, 0.0f, 0.0f, 1.0f, 1.0f}, kPi * 0.25, "inscribed");
    // A rectangle that only clips a thin segment off the rim.
    const DiscRect sliver{0.0f, 0.0f, 1.0f, 0.99f, -1.0f, 2.0f, 1.0f};
    expect_area(sliver, std::acos(0.99) - 0.99 * std::sqrt(1.0 - 0.99 * 0.99), "segment sliver");
    // The inscribed square: the rectangle's corners lie on the circle.
    const float h = float(std::sqrt(0.5));
    expect_area({0.0f, 0.0f, 1.0f, -h, -h, h, h}, 2.0, "inscribed square");
}

// ---- Plane coverage and density ----

ps::Hair straight_hair(float x, float y, float radius, float tip) {
    ps::Hair h{};
    h.root = ps::vec2(x, y);
    h.curl = ps::vec2(0.0f);
    h.base_radius = radius;
    h.tip_height = tip;
    return h;
}

ps::VoxelizeParams grid(uint32_t nx, uint32_t ny, uint32_t nz, uint32_t planes, uint32_t hairs) {
    ps::VoxelizeParams p{};
    p.size_x = nx;
    p.size_y = ny;
    p.size_z = nz;
    p.planes = planes;
    p.tile = 1.0f;
    p.height = 1.0f;
    p.hair_count = hairs;
    return p;
}

// A bin entry as voxelize.h documents it: hair index << 8 | (x shift + bias) << 4 | (y shift + bias), the
// shifts in whole tiles, selecting the periodic image root + tile * shift.
uint32_t bin_entry(uint32_t hair, int shift_x, int shift_y) {
    const int bias = int(ps::VOXELIZE_SHIFT_BIAS);
    return hair << 8 | uint32_t(shift_x + bias) << 4 | uint32_t(shift_y + bias);
}

// Every hair at each of its nine images around the tile (shifts -1..1), in hair order: a superset of
// the images whose footprint reaches a cell, so the result must be the exact periodic coverage (an
// image that misses the cell adds nothing). Choosing the images is the CPU binning's job
// (bake/src/voxelize.cpp), not tested here.
std::vector<uint32_t> all_images(uint32_t hair_count) {
    std::vector<uint32_t> bin;
    for (uint32_t h = 0; h < hair_count; ++h) {
        for (int sy = -1; sy <= 1; ++sy) {
            for (int sx = -1; sx <= 1; ++sx) {
                bin.push_back(bin_entry(h, sx, sy));
            }
        }
    }
    return bin;
}

// The bins voxelize_density reads: bin_hairs[offsets[c] .. offsets[c + 1]) for column c = j * size_x + i.
struct Bins {
    std::vector<uint32_t> hairs;
    std::vector<uint32_t> offsets;
};

Bins all_images_in_every_bin(uint32_t columns, uint32_t hair_count) {
    Bins b;
    const std::vector<uint32_t> bin = all_images(hair_count);
    for (uint32_t c = 0; c < columns; ++c) {
        b.offsets.push_back(uint32_t(b.hairs.size()));
        b.hairs.insert(b.hairs.end(), bin.begin(), bin.end());
    }
    b.offsets.push_back(uint32_t(b.hairs.size()));
    return b;
}

// Coverage of cell (i, j) by hairs[0 .. count) and all their images.
float coverage(const ps::Hair* hairs, uint32_t count, const ps::VoxelizeParams& p, uint32_t i, uint32_t j,
               float z) {
    const std::vector<uint32_t> bin = all_images(count);
    return ps::voxelize_plane_coverage(hairs, bin.data(), p, i, j, 0u, uint32_t(bin.size()), z);
}

TEST(VoxelizeDensity, StraightHairInACellCentre) {
    const ps::VoxelizeParams p = grid(4, 4, 4, 4, 1);
    const double cell_area = 0.25 * 0.25;
    const double r0 = 0.05;
    const double tip = 0.8; // the top voxel has planes above the tip
    // Cell (1, 2), centre (0.375, 0.625): i and j differ, so a swapped index would show.
    const ps::Hair hair = straight_hair(0.375f, 0.625f, float(r0), float(tip));
    const Bins bins = all_images_in_every_bin(16, 1);
    for (uint32_t index = 0; index < 4 * 4 * 4; ++index) {
        const uint32_t i = index % 4;
        const uint32_t j = (index / 4) % 4;
        const uint32_t k = index / 16;
        double expected = 0.0;
        if (i == 1 && j == 2) {
            for (int s = 0; s < 4; ++s) {
                const double z = (k + (s + 0.5) / 4.0) * 0.25;
                const double r = z < tip ? r0 * (1.0 - z / tip) : 0.0;
                expected += kPi * r * r / cell_area / 4.0;
            }
        }
        const double got = ps::voxelize_density(&hair, bins.hairs.data(), bins.offsets.data(), p, index);
        // 1 - (1 - a) loses the low bits of a small coverage a in float: ~6e-8 absolute.
        EXPECT_NEAR(got, expected, 1e-5 * expected + 2e-7) << "voxel (" << i << ", " << j << ", " << k << ")";
    }
}

TEST(VoxelizeCoverage, DiscAcrossTheTileEdgeWraps) {
    const ps::VoxelizeParams p = grid(4, 4, 4, 1, 1);
    const double cell_area = 0.0625;
    // Across x = 0 (root exactly on the edge, and a little either side), then across the corner. The last
    // two are 0.9 tiles wide: a cell can then meet two images of one disc (the nearest and a neighbour).
    struct Case {
        float x;
        float y;
        float r;
    };
    for (const Case c : {Case{0.0f, 0.625f, 0.05f}, Case{0.02f, 0.625f, 0.05f}, Case{0.98f, 0.625f, 0.05f},
                         Case{1.0f, 0.625f, 0.05f}, Case{-0.03f, 0.625f, 0.05f}, Case{0.0f, 0.0f, 0.05f},
                         Case{0.99f, 0.015f, 0.05f}, Case{0.1f, 0.5f, 0.45f}, Case{0.1f, 0.12f, 0.45f}}) {
        const double r = c.r;
        const double full = kPi * r * r;
        const ps::Hair hair = straight_hair(c.x, c.y, c.r, 10.0f); // tall: r(0) = r
        double total = 0.0;
        for (uint32_t j = 0; j < 4; ++j) {
            for (uint32_t i = 0; i < 4; ++i) {
                const double cov = coverage(&hair, 1, p, i, j, 0.0f);
                total += cov * cell_area;
                // Every cell against the oracle, summing the periodic images by hand.
                double expected = 0.0;
                for (int dy = -1; dy <= 1; ++dy) {
                    for (int dx = -1; dx <= 1; ++dx) {
                        expected += disc_rect_area_numeric(double(c.x) + dx, double(c.y) + dy, r, 0.25 * i,
                                                           0.25 * j, 0.25 * (i + 1), 0.25 * (j + 1));
                    }
                }
                // The area's float floor (see area_tolerance) in units of the cell, plus 1 - (1 - a)'s.
                const double tol = std::max(1e-5 * expected, 2e-6 * r * r) / cell_area + 2e-7;
                EXPECT_NEAR(cov, expected / cell_area, tol)
                    << "root (" << c.x << ", " << c.y << ") cell (" << i << ", " << j << ")";
            }
        }
        EXPECT_NEAR(total, full, 1e-5 * full) << "root (" << c.x << ", " << c.y << ")";
    }
    // Root exactly on x = 0: cells 0 and 3 of row 2 each hold half the disc.
    const double r = 0.05;
    const double full = kPi * r * r;
    const ps::Hair edge = straight_hair(0.0f, 0.625f, float(r), 10.0f);
    EXPECT_NEAR(coverage(&edge, 1, p, 0, 2, 0.0f) * cell_area, full / 2.0, 1e-5 * full);
    EXPECT_NEAR(coverage(&edge, 1, p, 3, 2, 0.0f) * cell_area, full / 2.0, 1e-5 * full);
}

TEST(VoxelizeCoverage, OverlappingHairsCombineIndependently) {
    const ps::VoxelizeParams p = grid(4, 4, 4, 1, 2);
    // Overlapping each other and spilling over the cell boundary at x = 0.25.
    const ps::Hair hairs[2] = {straight_hair(0.30f, 0.60f, 0.06f, 1.0f),
                               straight_hair(0.33f, 0.63f, 0.05f, 1.0f)};
    int checked = 0;
    for (const float z : {0.0f, 0.3f, 0.7f}) {
        for (uint32_t j = 0; j < 4; ++j) {
            for (uint32_t i = 0; i < 4; ++i) {
                const double a = coverage(&hairs[0], 1, p, i, j, z);
                const double b = coverage(&hairs[1], 1, p, i, j, z);
                const double both = coverage(hairs, 2, p, i, j, z);
                EXPECT_NEAR(both, 1.0 - (1.0 - a) * (1.0 - b), 2e-7) << "cell (" << i << ", " << j << ")";
                checked += (a > 0.01 && b > 0.01) ? 1 : 0;
            }
        }
    }
    EXPECT_GE(checked, 3); // the hairs really do share cells
}

TEST(VoxelizeDensity, ReadsItsColumnsBin) {
    // Two hairs over the same cell, but column (2, 1)'s bin lists only the second: the density there is
    // that hair's alone, and every other column (bins listing both) sees both.
    const ps::VoxelizeParams p = grid(4, 3, 2, 2, 2);
    const ps::Hair hairs[2] = {straight_hair(0.60f, 0.50f, 0.05f, 1.0f),
                               straight_hair(0.65f, 0.52f, 0.04f, 1.0f)};
    Bins bins;
    const std::vector<uint32_t> both = all_images(2);
    for (uint32_t c = 0; c < 12; ++c) {
        bins.offsets.push_back(uint32_t(bins.hairs.size()));
        // The second hair's nine entries follow the first's.
        bins.hairs.insert(bins.hairs.end(), both.begin() + (c == 1 * 4 + 2 ? 9 : 0), both.end());
    }
    bins.offsets.push_back(uint32_t(bins.hairs.size()));
    for (uint32_t index = 0; index < 4 * 3 * 2; ++index) {
        const uint32_t i = index % 4;
        const uint32_t j = (index / 4) % 3;
        const uint32_t k = index / 12;
        const bool only_second = i == 2 && j == 1;
        double expected = 0.0;
        for (int s = 0; s < 2; ++s) {
            const float z = float((k + (s + 0.5) / 2.0) * 0.5);
            expected +=
                0.5 * (only_second ? coverage(&hairs[1], 1, p, i, j, z) : coverage(hairs, 2, p, i, j, z));
        }
        EXPECT_NEAR(ps::voxelize_density(hairs, bins.hairs.data(), bins.offsets.data(), p, index), expected,
                    1e-6)
            << "voxel (" << i << ", " << j << ", " << k << ")";
    }
    // The check above is only meaningful if the first hair does reach that cell.
    EXPECT_GT(coverage(&hairs[0], 1, p, 2, 1, 0.25f), 0.01);
}

TEST(VoxelizeCoverage, CurledHairFollowsItsParabola) {
    const ps::VoxelizeParams p = grid(8, 8, 4, 1, 1);
    ps::Hair curled = straight_hair(0.40f, 0.45f, 0.07f, 0.9f);
    curled.curl = ps::vec2(0.3f, -0.2f);
    for (const float z : {0.1f, 0.45f, 0.8f}) {
        const float t = z / 0.9f;
        // The same disc from a straight hair rooted under the curled one's centre at this height.
        const ps::Hair straight = straight_hair(0.40f + 0.3f * t * t, 0.45f - 0.2f * t * t, 0.07f, 0.9f);
        for (uint32_t j = 0; j < 8; ++j) {
            for (uint32_t i = 0; i < 8; ++i) {
                EXPECT_NEAR(coverage(&curled, 1, p, i, j, z), coverage(&straight, 1, p, i, j, z), 1e-5);
            }
        }
    }
}

TEST(VoxelizeCoverage, HairWiderThanAVoxelCoversItsArea) {
    // 16 x 16 cells of 1/16; radius 2.5 voxels, so whole cells are covered and many are cut.
    const ps::VoxelizeParams p = grid(16, 16, 4, 1, 1);
    const double cell = 1.0 / 16.0;
    const double r = 2.5 * cell;
    const double full = kPi * r * r;
    double worst = 0.0;
    for (const ps::vec2 root : {ps::vec2(0.5f, 0.5f), ps::vec2(0.53f, 0.47f), ps::vec2(0.0f, 0.0f),
                                ps::vec2(0.97f, 0.06f), ps::vec2(0.3125f, 0.6875f)}) {
        const ps::Hair hair = straight_hair(root.x, root.y, float(r), 10.0f);
        double total = 0.0;
        int full_cells = 0;
        for (uint32_t j = 0; j < 16; ++j) {
            for (uint32_t i = 0; i < 16; ++i) {
                const double cov = coverage(&hair, 1, p, i, j, 0.0f);
                ASSERT_GE(cov, 0.0);
                ASSERT_LE(cov, 1.0);
                full_cells += cov > 1.0 - 1e-6 ? 1 : 0;
                total += cov * cell * cell;
            }
        }
        EXPECT_GE(full_cells, 9);
        EXPECT_NEAR(total, full, 1e-5 * full) << "root (" << root.x << ", " << root.y << ")";
        worst = std::max(worst, std::abs(total - full) / full);
    }
    std::printf("[ measured ] wide hair: max relative error of the covered area %.3g\n", worst);
}

} // namespace
