// The per-hair tint (docs/bake.md "Tint"): fur_tint's hue rotation (shaders/common/tint.h), the hairs'
// tints (generate_hairs), the voxel tint of voxelize.h against hand-computed coverage-weighted means (and the
// voxel's hair direction, docs/bake.md "Hair direction", which voxelize averages the same way), the
// CPU voxelize stage on the default config, bake_volume's neutral tint and the tint texture of the fur
// textures (encode_fur_textures / decode_tint).
#include "common/cxx.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <glm/gtc/packing.hpp>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/bake/hairs.h"
#include "pelt/bake/stages.h"
#include "pelt/core/error.h"
#include "pelt/engine/fur_asset.h"

namespace {

namespace ps = pelt::shader;
using pelt::bake::BakeConfig;

constexpr double kPi = 3.14159265358979323846;

void expect_near3(ps::vec3 a, ps::vec3 b, float tolerance, const std::string& what) {
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(a[c], b[c], tolerance) << what << ", channel " << c;
    }
}

// Colours whose rotations all stay non-negative (rho sqrt(2/3) <= m, tint.h), so fur_tint does not clamp,
// and saturated ones that do.
const ps::vec3 kSoft[] = {{0.8f, 0.6f, 0.4f}, {0.3f, 0.35f, 0.5f}, {0.55f, 0.5f, 0.45f}, {0.0f, 0.0f, 0.0f}};
const ps::vec3 kSaturated[] = {{1.0f, 0.0f, 0.0f}, {0.9f, 0.1f, 0.05f}, {0.0f, 0.2f, 1.0f}};

TEST(FurTint, NeutralIsTheIdentity) {
    for (const ps::vec3 c : kSoft) {
        EXPECT_EQ(ps::fur_tint(c, ps::vec2(1.0f, 0.0f)), c); // exact: cos 0 = 1, sin 0 = 0
    }
    for (const ps::vec3 c : kSaturated) {
        EXPECT_EQ(ps::fur_tint(c, ps::vec2(1.0f, 0.0f)), c);
    }
}

TEST(FurTint, GreyStaysGrey) {
    for (const float grey : {0.0f, 0.18f, 0.5f, 1.0f, 3.0f}) {
        for (const float hue : {-0.5f, -0.21f, 0.02f, 0.25f, 0.5f}) {
            const ps::vec3 out = ps::fur_tint(ps::vec3(grey), ps::vec2(1.0f, hue));
            expect_near3(out, ps::vec3(grey), 1e-6f * std::max(grey, 1.0f), "grey " + std::to_string(grey));
        }
    }
}

TEST(FurTint, WholeTurnsAreTheIdentity) {
    for (const ps::vec3 c : kSoft) {
        for (const float turns : {1.0f, -1.0f}) {
            expect_near3(ps::fur_hue_rotate(c, turns), c, 2e-6f, "a whole turn");
        }
        // Half a turn twice, either way round.
        expect_near3(ps::fur_hue_rotate(ps::fur_hue_rotate(c, 0.5f), 0.5f), c, 2e-6f, "two half turns");
        expect_near3(ps::fur_hue_rotate(ps::fur_hue_rotate(c, 0.5f), -0.5f), c, 2e-6f, "half and back");
    }
}

// The rotation about the grey axis keeps the grey part (r + g + b) / 3, so the channel sum, and the
// distance from the axis; hue and -hue are inverse; a third of a turn cycles the channels.
TEST(FurTint, RotationKeepsTheChannelSumAndTheChroma) {
    for (const ps::vec3 c : {kSoft[0], kSoft[1], kSoft[2], kSaturated[0], kSaturated[1], kSaturated[2]}) {
        const float sum = c.r + c.g + c.b;
        const ps::vec3 grey = ps::vec3(sum / 3.0f);
        for (int n = -10; n <= 10; ++n) {
            const float hue = 0.05f * float(n);
            const ps::vec3 out = ps::fur_hue_rotate(c, hue);
            EXPECT_NEAR(out.r + out.g + out.b, sum, 1e-6f) << hue;
            EXPECT_NEAR(glm::length(out - grey), glm::length(c - grey), 1e-6f) << hue;
            expect_near3(ps::fur_hue_rotate(out, -hue), c, 2e-6f, "back by -hue");
        }
        expect_near3(ps::fur_hue_rotate(c, 1.0f / 3.0f), ps::vec3(c.b, c.r, c.g), 2e-6f, "a third of a turn");
    }
    // For the soft colours fur_tint is the rotation itself (no clamping), so it keeps the sum too.
    for (const ps::vec3 c : kSoft) {
        for (const float hue : {-0.5f, -0.1f, 0.02f, 0.3f}) {
            const ps::vec3 out = ps::fur_tint(c, ps::vec2(1.0f, hue));
            EXPECT_EQ(out, ps::fur_hue_rotate(c, hue));
            EXPECT_NEAR(out.r + out.g + out.b, c.r + c.g + c.b, 1e-6f);
        }
    }
}

TEST(FurTint, RotationAgreesWithRodriguesInDouble) {
    const glm::dvec3 k = glm::normalize(glm::dvec3(1.0));
    for (const ps::vec3 c : {kSoft[0], kSoft[1], kSaturated[1], kSaturated[2]}) {
        for (const double hue : {-0.37, -0.02, 0.013, 0.125, 0.49}) {
            const double theta = 2.0 * kPi * hue;
            const glm::dvec3 v(c);
            const glm::dvec3 expected = v * std::cos(theta) + glm::cross(k, v) * std::sin(theta) +
                                        k * glm::dot(k, v) * (1.0 - std::cos(theta));
            expect_near3(ps::fur_hue_rotate(c, float(hue)), ps::vec3(expected), 1e-6f, "Rodrigues");
        }
    }
}

TEST(FurTint, ValueScalesAndNegativeChannelsClampToZero) {
    const ps::vec3 c = kSoft[0];
    expect_near3(ps::fur_tint(c, ps::vec2(0.75f, 0.0f)), 0.75f * c, 0.0f, "value 0.75");
    expect_near3(ps::fur_tint(c, ps::vec2(1.1f, 0.02f)), 1.1f * ps::fur_hue_rotate(c, 0.02f), 1e-7f, "value");
    // Pure red a sixth of a turn on is (2/3, 2/3, -1/3) (tint.h): the blue channel clamps to 0.
    expect_near3(ps::fur_hue_rotate(kSaturated[0], 1.0f / 6.0f),
                 ps::vec3(2.0f / 3.0f, 2.0f / 3.0f, -1.0f / 3.0f), 1e-6f, "red, unclamped");
    expect_near3(ps::fur_tint(kSaturated[0], ps::vec2(2.0f, 1.0f / 6.0f)),
                 ps::vec3(4.0f / 3.0f, 4.0f / 3.0f, 0.0f), 2e-6f, "red, clamped");
    for (const ps::vec3 s : kSaturated) {
        for (int n = -10; n <= 10; ++n) {
            const ps::vec3 out = ps::fur_tint(s, ps::vec2(1.3f, 0.05f * float(n)));
            EXPECT_GE(std::min({out.r, out.g, out.b}), 0.0f);
        }
    }
}

// The tint draws come from a stream of their own: changing the tint config leaves every hair's geometry
// bit for bit as it was, and the tints are in their ranges and reproducible.
TEST(HairTint, TintNeverChangesTheGeometry) {
    const BakeConfig config = pelt::bake::default_config();
    BakeConfig other = config;
    other.hair.tint = {0.9f, 0.5f, 3.0f, 0.01f};
    const auto hairs = pelt::bake::generate_hairs(config);
    const auto others = pelt::bake::generate_hairs(other);
    ASSERT_EQ(hairs.size(), others.size());
    ASSERT_EQ(hairs.size(), 1700u);
    for (size_t h = 0; h < hairs.size(); ++h) {
        EXPECT_EQ(hairs[h].root, others[h].root) << h;
        EXPECT_EQ(hairs[h].curl, others[h].curl) << h;
        EXPECT_EQ(hairs[h].base_radius, others[h].base_radius) << h;
        EXPECT_EQ(hairs[h].tip_height, others[h].tip_height) << h;
    }
    EXPECT_EQ(pelt::bake::voxelize::run_cpu(config), pelt::bake::voxelize::run_cpu(other));
}

TEST(HairTint, TintsAreUniformInTheirRanges) {
    const BakeConfig config = pelt::bake::default_config();
    const auto& tint = config.hair.tint;
    const auto hairs = pelt::bake::generate_hairs(config);
    double value_sum = 0.0;
    double hue_sum = 0.0;
    float value_min = 10.0f;
    float value_max = 0.0f;
    for (const auto& h : hairs) {
        EXPECT_GE(h.value, 1.0f - tint.value_jitter);
        EXPECT_LT(h.value, 1.0f + tint.value_jitter);
        EXPECT_GE(h.hue, -tint.hue_jitter);
        EXPECT_LT(h.hue, tint.hue_jitter);
        value_sum += h.value;
        hue_sum += h.hue;
        value_min = std::min(value_min, h.value);
        value_max = std::max(value_max, h.value);
    }
    const double n = double(hairs.size());
    // Standard errors of the means: 0.3 / sqrt(12 n) = 2.1e-3 and 0.04 / sqrt(12 n) = 2.8e-4; 5 of them.
    EXPECT_NEAR(value_sum / n, 1.0, 0.0105);
    EXPECT_NEAR(hue_sum / n, 0.0, 1.4e-3);
    EXPECT_GT(value_max - value_min, 0.28f); // they spread over the range
    // The same seed gives the same tints; another seed other ones.
    EXPECT_EQ(pelt::bake::generate_hairs(config)[7].value, hairs[7].value);
    BakeConfig reseeded = config;
    reseeded.hair.seed = 2;
    EXPECT_NE(pelt::bake::generate_hairs(reseeded)[7].value, hairs[7].value);
    // Without jitter every hair is neutral.
    BakeConfig flat = config;
    flat.hair.tint.value_jitter = 0.0f;
    flat.hair.tint.hue_jitter = 0.0f;
    for (const auto& h : pelt::bake::generate_hairs(flat)) {
        ASSERT_EQ(h.value, 1.0f);
        ASSERT_EQ(h.hue, 0.0f);
    }
}

ps::Hair tinted_hair(float x, float y, float radius, float tip, float value, float hue) {
    ps::Hair h{};
    h.root = ps::vec2(x, y);
    h.curl = ps::vec2(0.0f);
    h.base_radius = radius;
    h.tip_height = tip;
    h.value = value;
    h.hue = hue;
    return h;
}

ps::VoxelizeParams grid(uint32_t n, uint32_t nz, uint32_t planes, float root_value, float tip_value) {
    ps::VoxelizeParams p{};
    p.size_x = n;
    p.size_y = n;
    p.size_z = nz;
    p.planes = planes;
    p.tile = 1.0f;
    p.height = 1.0f;
    p.root_value = root_value;
    p.tip_value = tip_value;
    return p;
}

// Every hair in every column (all the images a cell can meet, shifts -1..1), as voxelize.h's bins.
struct Bins {
    std::vector<uint32_t> hairs;
    std::vector<uint32_t> offsets;
};

Bins every_hair_everywhere(uint32_t columns, uint32_t hair_count) {
    Bins b;
    const int bias = int(ps::VOXELIZE_SHIFT_BIAS);
    for (uint32_t c = 0; c < columns; ++c) {
        b.offsets.push_back(uint32_t(b.hairs.size()));
        for (uint32_t h = 0; h < hair_count; ++h) {
            for (int sy = -1; sy <= 1; ++sy) {
                for (int sx = -1; sx <= 1; ++sx) {
                    b.hairs.push_back(h << 8 | uint32_t(sx + bias) << 4 | uint32_t(sy + bias));
                }
            }
        }
    }
    b.offsets.push_back(uint32_t(b.hairs.size()));
    return b;
}

// One straight hair inside cell (1, 2) of a 4 x 4 x 4 grid, 4 planes per voxel: in its column the tint is
// the hair's hue and its value times the gradient averaged with the weights pi r(z)^2 of the planes; every
// other column is exactly neutral.
TEST(VoxelTint, OneHairGivesItsTintWithTheAreaWeightedGradient) {
    const float root_value = 0.5f;
    const float tip_value = 1.5f;
    const ps::VoxelizeParams p = grid(4, 4, 4, root_value, tip_value);
    const double r0 = 0.05;
    const double tip = 0.8;
    const ps::Hair hair = tinted_hair(0.375f, 0.625f, float(r0), float(tip), 1.2f, 0.1f);
    const Bins bins = every_hair_everywhere(16, 1);
    for (uint32_t index = 0; index < 64; ++index) {
        const uint32_t i = index % 4;
        const uint32_t j = (index / 4) % 4;
        const uint32_t k = index / 16;
        const ps::VoxelizeVoxel voxel =
            ps::voxelize_voxel(&hair, bins.hairs.data(), bins.offsets.data(), p, index);
        if (i != 1 || j != 2) {
            EXPECT_EQ(voxel.density, 0.0f) << "voxel " << index;
            EXPECT_EQ(voxel.tint, ps::vec2(1.0f, 0.0f)) << "voxel " << index;
            EXPECT_EQ(voxel.direction, ps::vec2(0.0f)) << "voxel " << index;
            continue;
        }
        double weight = 0.0;
        double weighted = 0.0;
        for (int s = 0; s < 4; ++s) {
            const double z = (k + (s + 0.5) / 4.0) * 0.25;
            const double t = z / tip;
            const double r = t < 1.0 ? r0 * (1.0 - t) : 0.0;
            const double area = kPi * r * r;
            weight += area;
            weighted += area * 1.2 * (root_value + (tip_value - root_value) * std::min(t, 1.0));
        }
        ASSERT_GT(weight, 0.0);
        EXPECT_GT(voxel.density, 0.0f);
        EXPECT_NEAR(voxel.tint.x, weighted / weight, 2e-6) << "level " << k;
        EXPECT_NEAR(voxel.tint.y, 0.1f, 1e-7) << "level " << k;
    }
}

// Two hairs in one cell: the value and the hue are the means weighted by each one's area in the cell,
// not by the union's coverage (the overlap counts for both).
TEST(VoxelTint, TwoHairsMixByArea) {
    const ps::VoxelizeParams p = grid(4, 1, 1, 1.0f, 1.0f);
    const ps::Hair hairs[2] = {tinted_hair(0.32f, 0.57f, 0.04f, 100.0f, 0.8f, -0.04f),
                               tinted_hair(0.40f, 0.64f, 0.06f, 100.0f, 1.3f, 0.02f)};
    const Bins bins = every_hair_everywhere(16, 2);
    const uint32_t index = 2 * 4 + 1; // cell (1, 2): both discs lie inside [0.25, 0.5] x [0.5, 0.75]
    const ps::VoxelizeVoxel voxel =
        ps::voxelize_voxel(hairs, bins.hairs.data(), bins.offsets.data(), p, index);
    const double t = 0.5 / 100.0; // the single plane at z = 0.5
    const double a0 = kPi * std::pow(0.04 * (1.0 - t), 2.0);
    const double a1 = kPi * std::pow(0.06 * (1.0 - t), 2.0);
    EXPECT_NEAR(voxel.tint.x, (a0 * 0.8 + a1 * 1.3) / (a0 + a1), 3e-6);
    EXPECT_NEAR(voxel.tint.y, (a0 * -0.04 + a1 * 0.02) / (a0 + a1), 2e-7);
}

TEST(VoxelTint, NoDensityMeansExactlyNeutral) {
    // Sums from slivers whose coverage rounded to 0 are dropped, as are empty sums.
    EXPECT_EQ(ps::voxelize_mean_tint(0.0f, ps::vec3(1e-12f, 2e-12f, 1e-13f)), ps::vec2(1.0f, 0.0f));
    EXPECT_EQ(ps::voxelize_mean_tint(0.0f, ps::vec3(0.0f)), ps::vec2(1.0f, 0.0f));
    EXPECT_EQ(ps::voxelize_mean_tint(0.5f, ps::vec3(0.0f)), ps::vec2(1.0f, 0.0f));
    EXPECT_EQ(ps::voxelize_mean_tint(0.5f, ps::vec3(2.0f, 3.0f, -0.5f)), ps::vec2(1.5f, -0.25f));
    // A disc reaching 1e-6 into cell (2, 2): a tiny area whose coverage rounds to 0 in float.
    const ps::VoxelizeParams p = grid(4, 1, 1, 1.0f, 1.0f);
    const ps::Hair hair = tinted_hair(0.5f - 0.05f + 1e-6f, 0.625f, 0.05f, 100.0f, 1.4f, 0.3f);
    const Bins bins = every_hair_everywhere(16, 1);
    for (uint32_t index = 0; index < 16; ++index) {
        const ps::VoxelizeVoxel voxel =
            ps::voxelize_voxel(&hair, bins.hairs.data(), bins.offsets.data(), p, index);
        if (voxel.density == 0.0f) {
            EXPECT_EQ(voxel.density, 0.0f) << "voxel " << index;
            EXPECT_EQ(voxel.tint, ps::vec2(1.0f, 0.0f)) << "voxel " << index;
            EXPECT_EQ(voxel.direction, ps::vec2(0.0f)) << "voxel " << index;
        } else {
            EXPECT_NEAR(voxel.tint.x, 1.4f, 1e-6f) << "voxel " << index;
            EXPECT_NEAR(voxel.tint.y, 0.3f, 1e-7f) << "voxel " << index;
        }
    }
}

// The tangent of the axis root + curl (z / tip)^2 against a central difference of the axis in double.
TEST(VoxelDirection, HairTangentIsTheAxisDerivative) {
    EXPECT_EQ(ps::voxelize_hair_tangent(ps::vec2(0.0f), 0.7f, 0.4f), ps::vec3(0.0f, 0.0f, 1.0f));
    const double cx = 0.3;
    const double cy = -0.12;
    const double tip = 0.8;
    for (const double z : {0.0, 0.1, 0.35, 0.79}) {
        const auto axis = [&](double h) {
            const double t = h / tip;
            return std::array<double, 3>{cx * t * t, cy * t * t, h};
        };
        const double e = 1e-5;
        const auto a = axis(z + e);
        const auto b = axis(z - e);
        double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
        const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        const ps::vec3 u =
            ps::voxelize_hair_tangent(ps::vec2(float(cx), float(cy)), float(tip), float(z / tip));
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(u[c], d[c] / n, 2e-7) << "z " << z << ", component " << c;
        }
    }
}

// One curled hair in a 4 x 4 x 4 grid, 4 planes per voxel: where it covers a voxel the direction is the
// normalised sum of its tangents at the planes weighted by its area in the cell at each (computed here with
// voxelize_disc_rect_area); (0, 0) exactly where the density is 0.
TEST(VoxelDirection, OneHairGivesItsAreaWeightedTangent) {
    const ps::VoxelizeParams p = grid(4, 4, 4, 1.0f, 1.0f);
    ps::Hair hair = tinted_hair(0.375f, 0.625f, 0.05f, 0.9f, 1.0f, 0.0f);
    hair.curl = ps::vec2(0.3f, -0.2f);
    const Bins bins = every_hair_everywhere(16, 1);
    int covered = 0;
    for (uint32_t index = 0; index < 64; ++index) {
        const uint32_t i = index % 4;
        const uint32_t j = (index / 4) % 4;
        const uint32_t k = index / 16;
        const ps::VoxelizeVoxel voxel =
            ps::voxelize_voxel(&hair, bins.hairs.data(), bins.offsets.data(), p, index);
        if (voxel.density == 0.0f) {
            EXPECT_EQ(voxel.direction, ps::vec2(0.0f)) << "voxel " << index;
            continue;
        }
        ++covered;
        double sum[3] = {0.0, 0.0, 0.0};
        for (int s = 0; s < 4; ++s) {
            const float z = (float(k) + (float(s) + 0.5f) / 4.0f) * 0.25f;
            const float t = z / hair.tip_height;
            double area = 0.0;
            for (int sy = -1; sy <= 1; ++sy) {
                for (int sx = -1; sx <= 1; ++sx) {
                    const ps::vec2 c = hair.root + hair.curl * (t * t) + ps::vec2(float(sx), float(sy));
                    area += ps::voxelize_disc_rect_area(c, hair.base_radius * (1.0f - t),
                                                        ps::vec2(i * 0.25f, j * 0.25f),
                                                        ps::vec2((i + 1) * 0.25f, (j + 1) * 0.25f));
                }
            }
            const ps::vec3 u = ps::voxelize_hair_tangent(hair.curl, hair.tip_height, t);
            for (int c = 0; c < 3; ++c) {
                sum[c] += area * u[c];
            }
        }
        const double n = std::sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]);
        ASSERT_GT(n, 0.0);
        EXPECT_NEAR(voxel.direction.x, sum[0] / n, 1e-6) << "voxel " << index;
        EXPECT_NEAR(voxel.direction.y, sum[1] / n, 1e-6) << "voxel " << index;
        // The hair leans along its curl, more with height (the tangent's slope grows as 2 curl t / tip).
        EXPECT_GT(voxel.direction.x, 0.0f) << "voxel " << index;
        EXPECT_LT(voxel.direction.y, 0.0f) << "voxel " << index;
    }
    EXPECT_GT(covered, 4);
}

// Two straight hairs and one leaning: the direction is the area-weighted mean of the tangents, normalised,
// whatever order the hairs come in.
TEST(VoxelDirection, HairsMixByAreaAndOrderDoesNotMatter) {
    const ps::VoxelizeParams p = grid(4, 1, 1, 1.0f, 1.0f);
    ps::Hair hairs[2] = {tinted_hair(0.32f, 0.57f, 0.04f, 100.0f, 1.0f, 0.0f),
                         tinted_hair(0.40f, 0.64f, 0.06f, 100.0f, 1.0f, 0.0f)};
    hairs[1].curl = ps::vec2(0.0f, 4000.0f); // at the plane z = 0.5, t = 0.005: the axis moves 0.1
    hairs[1].root.y -= 0.1f;                 // so that the disc sits where it did without the curl
    const Bins bins = every_hair_everywhere(16, 2);
    const uint32_t index = 2 * 4 + 1;
    const ps::VoxelizeVoxel voxel =
        ps::voxelize_voxel(hairs, bins.hairs.data(), bins.offsets.data(), p, index);
    const double t = 0.5 / 100.0;
    const double a0 = kPi * std::pow(0.04 * (1.0 - t), 2.0);
    const double a1 = kPi * std::pow(0.06 * (1.0 - t), 2.0);
    const ps::vec3 u1 = ps::voxelize_hair_tangent(hairs[1].curl, 100.0f, float(t)); // (0, 0.4, 1) normalised
    const double sum[3] = {0.0, a1 * u1.y, a0 + a1 * u1.z};
    const double n = std::hypot(sum[1], sum[2]);
    EXPECT_NEAR(voxel.direction.x, 0.0f, 1e-7);
    EXPECT_NEAR(voxel.direction.y, sum[1] / n, 2e-6);
    std::swap(hairs[0], hairs[1]);
    const ps::VoxelizeVoxel swapped =
        ps::voxelize_voxel(hairs, bins.hairs.data(), bins.offsets.data(), p, index);
    EXPECT_NEAR(swapped.direction.y, voxel.direction.y, 1e-7);
    EXPECT_EQ(ps::voxelize_mean_direction(0.0f, ps::vec3(0.1f, 0.0f, 1.0f)), ps::vec2(0.0f));
    EXPECT_EQ(ps::voxelize_mean_direction(0.5f, ps::vec3(0.0f)), ps::vec2(0.0f));
}

// The default config: every covered voxel's direction is a unit vector's (x, y); the default fur's curl
// leans the hairs, more towards their tips; (0, 0) where the density is 0.
TEST(VoxelDirection, DefaultBakeDirectionsLeanWithHeight) {
    const BakeConfig config = pelt::bake::default_config();
    const pelt::bake::VoxelizeOutput out = pelt::bake::voxelize::run_cpu_with_attributes(config);
    ASSERT_EQ(out.direction.size(), 2 * out.density.size());
    const uint64_t layer = uint64_t(config.volume.size[0]) * config.volume.size[1];
    std::vector<double> lean(config.volume.size[2], 0.0);
    std::vector<double> count(config.volume.size[2], 0.0);
    for (size_t v = 0; v < out.density.size(); ++v) {
        const float x = out.direction[2 * v];
        const float y = out.direction[2 * v + 1];
        if (out.density[v] == 0.0f) {
            ASSERT_EQ(x, 0.0f) << v;
            ASSERT_EQ(y, 0.0f) << v;
            continue;
        }
        ASSERT_LE(x * x + y * y, 1.0f + 1e-6f) << v;
        lean[v / layer] += std::sqrt(double(x) * x + double(y) * y);
        count[v / layer] += 1.0;
    }
    const double root = lean[0] / count[0];
    const double mid = lean[config.volume.size[2] / 2] / count[config.volume.size[2] / 2];
    std::printf(
        "[ measured ] default hair direction: mean lean sin(angle from up) level 0 %.4f, level %u %.4f\n",
        root, config.volume.size[2] / 2, mid);
    EXPECT_LT(root, 0.05); // at the root the tangent is vertical (the curl's slope is 0 at t = 0)
    EXPECT_GT(mid, root);
}

// The CPU voxelize stage on the default config: the density is the stage's own; the tint is neutral
// exactly where the density is 0 and inside the ranges the config allows elsewhere; its value grows from
// the roots towards the tips.
TEST(VoxelTint, DefaultBakeTintIsInRange) {
    const BakeConfig config = pelt::bake::default_config();
    const auto& tint = config.hair.tint;
    const pelt::bake::VoxelizeOutput out = pelt::bake::voxelize::run_cpu_with_attributes(config);
    ASSERT_EQ(out.density, pelt::bake::voxelize::run_cpu(config));
    ASSERT_EQ(out.tint.size(), 2 * out.density.size());
    const float lo = (1.0f - tint.value_jitter) * std::min(tint.root_value, tint.tip_value);
    const float hi = (1.0f + tint.value_jitter) * std::max(tint.root_value, tint.tip_value);
    const uint64_t layer = uint64_t(config.volume.size[0]) * config.volume.size[1];
    std::vector<double> level_sum(config.volume.size[2], 0.0);
    std::vector<double> level_count(config.volume.size[2], 0.0);
    size_t covered = 0;
    for (size_t v = 0; v < out.density.size(); ++v) {
        const float value = out.tint[2 * v];
        const float hue = out.tint[2 * v + 1];
        if (out.density[v] == 0.0f) {
            ASSERT_EQ(value, 1.0f) << v;
            ASSERT_EQ(hue, 0.0f) << v;
            continue;
        }
        ++covered;
        ASSERT_GE(value, lo * (1.0f - 1e-6f)) << v;
        ASSERT_LE(value, hi * (1.0f + 1e-6f)) << v;
        ASSERT_LE(std::abs(hue), tint.hue_jitter * (1.0f + 1e-6f)) << v;
        level_sum[v / layer] += value;
        level_count[v / layer] += 1.0;
    }
    EXPECT_GT(covered, out.density.size() / 2);
    // Level 0 touches the roots (value near root_value = 0.75); level 8 (z = 0.25 to 0.28) lies past
    // the undercoat's tips and halfway up the overcoat.
    const double root_mean = level_sum[0] / level_count[0];
    const double mid_mean = level_sum[8] / level_count[8];
    std::printf("[ measured ] default tint: mean value level 0 %.4f, level 8 %.4f\n", root_mean, mid_mean);
    EXPECT_NEAR(root_mean, 0.75, 0.03);
    EXPECT_GT(mid_mean, root_mean + 0.1);
}

// Without jitter and with a flat gradient every hair is (1, 0), and so is every voxel, bit for bit.
TEST(VoxelTint, NeutralConfigGivesExactlyNeutralTint) {
    BakeConfig config = pelt::bake::default_config();
    config.volume.size = {16, 16, 8};
    config.hair.tint = {0.0f, 0.0f, 1.0f, 1.0f};
    const pelt::bake::VoxelizeOutput out = pelt::bake::voxelize::run_cpu_with_attributes(config);
    for (size_t v = 0; v < out.density.size(); ++v) {
        ASSERT_EQ(out.tint[2 * v], 1.0f) << v;
        ASSERT_EQ(out.tint[2 * v + 1], 0.0f) << v;
    }
}

TEST(VoxelTint, ExplicitHairsNeedValidTints) {
    BakeConfig config = pelt::bake::default_config();
    config.volume.size = {4, 4, 2};
    auto hairs = pelt::bake::generate_hairs(config);
    hairs.resize(3);
    hairs[1].value = 0.0f;
    try {
        (void)pelt::bake::voxelize::run_cpu_with_attributes(config, hairs);
        FAIL() << "a hair with value 0 accepted";
    } catch (const pelt::Error& e) {
        EXPECT_NE(std::string(e.what()).find("hair 1"), std::string::npos) << e.what();
    }
    hairs[1].value = 1.0f;
    hairs[2].hue = 0.75f;
    EXPECT_THROW((void)pelt::bake::voxelize::run_cpu_with_attributes(config, hairs), pelt::Error);
}

// A density volume has no hairs: its bake has no tint (neutral; bake_result.h).
TEST(VoxelTint, VolumeBakeHasNeutralTint) {
    BakeConfig config = pelt::bake::default_config();
    config.volume.size = {4, 4, 2};
    config.transfer.directions = 16;
    config.transfer.bands = 2;
    pelt::bake::DensityVolume volume;
    volume.size = config.volume.size;
    volume.density.assign(32, 0.25f);
    const pelt::bake::BakeResult result =
        pelt::bake::bake_volume(config, volume, {.backend = pelt::bake::Backend::cpu});
    EXPECT_FALSE(result.has_tint());
    EXPECT_EQ(result.tint_value(5), 1.0f);
    EXPECT_EQ(result.tint_hue(5), 0.0f);
    // A bake of hairs has one.
    const pelt::bake::BakeResult hairs = pelt::bake::bake(config, {.backend = pelt::bake::Backend::cpu});
    EXPECT_EQ(hairs.tint.size(), 64u);
}

pelt::bake::BakeResult small_bake() {
    BakeConfig config = pelt::bake::default_config();
    config.volume.size = {8, 6, 4};
    config.transfer.directions = 32;
    config.transfer.bands = 3;
    return pelt::bake::bake(config, {.backend = pelt::bake::Backend::cpu});
}

TEST(FurTintTexture, EncodesTheBakeTintAsHalfFloats) {
    const pelt::bake::BakeResult bake = small_bake();
    ASSERT_TRUE(bake.has_tint());
    for (const auto precision : {pelt::engine::Precision::float32, pelt::engine::Precision::float16,
                                 pelt::engine::Precision::unorm8}) {
        const pelt::engine::FurTextures t = pelt::engine::encode_fur_textures(bake, {precision});
        EXPECT_EQ(t.hair.format, VK_FORMAT_R16G16B16A16_SFLOAT);
        EXPECT_EQ(t.hair.layers, 4u);
        EXPECT_EQ(t.hair.texels.size(), bake.config.voxel_count() * 8);
        EXPECT_EQ(t.byte_size(), t.density.texels.size() + t.coefficients.texels.size() +
                                     t.axes.texels.size() + t.hair.texels.size());
        const std::vector<float> decoded = pelt::engine::decode_tint(t);
        ASSERT_EQ(decoded.size(), bake.tint.size());
        for (size_t i = 0; i < decoded.size(); ++i) {
            // Rounded to the nearest half: within half an ulp, 2^-11 relative, or 2^-25 absolute below 2^-14
            // (subnormal halves, small hues).
            ASSERT_NEAR(decoded[i], bake.tint[i], std::abs(bake.tint[i]) * std::ldexp(1.0f, -11) + 3.0e-8f)
                << i;
            ASSERT_EQ(decoded[i], glm::unpackHalf1x16(glm::packHalf1x16(bake.tint[i]))) << i;
        }
        // The hair direction beside it, rounded the same way.
        ASSERT_TRUE(bake.has_direction());
        const std::vector<float> direction = pelt::engine::decode_direction(t);
        ASSERT_EQ(direction.size(), bake.direction.size());
        for (size_t i = 0; i < direction.size(); ++i) {
            ASSERT_EQ(direction[i], glm::unpackHalf1x16(glm::packHalf1x16(bake.direction[i]))) << i;
        }
    }
}

TEST(FurTintTexture, NoTintIsNeutralAndBadTintsAreRefused) {
    pelt::bake::BakeResult bake = small_bake();
    bake.tint.clear();
    bake.direction.clear();
    const pelt::engine::FurTextures t = pelt::engine::encode_fur_textures(bake, {});
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        uint16_t texel[4];
        std::memcpy(texel, &t.hair.texels[v * 8], 8);
        ASSERT_EQ(texel[0], glm::packHalf1x16(1.0f)) << v;
        ASSERT_EQ(texel[1], glm::packHalf1x16(0.0f)) << v;
        ASSERT_EQ(texel[2], glm::packHalf1x16(0.0f)) << v; // straight up
        ASSERT_EQ(texel[3], glm::packHalf1x16(0.0f)) << v;
    }
    bake = small_bake();
    bake.tint[2 * 13] = 1.0e5f; // beyond float16
    try {
        (void)pelt::engine::encode_fur_textures(bake, {});
        FAIL() << "a tint float16 cannot hold accepted";
    } catch (const pelt::Error& e) {
        EXPECT_NE(std::string(e.what()).find("voxel 13 (5, 1, 0)"), std::string::npos) << e.what();
    }
    bake = small_bake();
    bake.tint.pop_back();
    EXPECT_THROW((void)pelt::engine::encode_fur_textures(bake, {}), pelt::Error);
}

} // namespace
