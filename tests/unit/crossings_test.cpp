// The transfer's crossing lists (bake/src/crossings.h) against the direct traversal they replace
// (transfer_transmittance in shaders/common/transfer.h): the walk over a direction's list must give the
// same transmittance bit for bit, for every voxel and level, with wrapping, open and opaque bottoms,
// max_distance and max_steps cuts and the blocked limit.
#include "crossings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "pelt/bake/limits.h"
#include "pelt/bake/sampling.h"
#include "pelt/core/error.h"
#include "support/directions.h"

namespace {

namespace pb = pelt::bake;
namespace ps = pelt::shader;

struct Case {
    uint32_t nx, ny, nz;
    float tile, height, extinction, max_distance, optical_limit;
    uint32_t below_open;
    uint32_t max_steps; // 0: transfer_max_steps
};

ps::TransferParams params_of(const Case& c) {
    ps::TransferParams p{};
    p.size_x = c.nx;
    p.size_y = c.ny;
    p.size_z = c.nz;
    p.tile = c.tile;
    p.height = c.height;
    p.extinction = c.extinction;
    p.max_distance = c.max_distance;
    p.optical_limit = c.optical_limit;
    p.below_open = c.below_open;
    pb::BakeConfig config;
    config.volume.size = {c.nx, c.ny, c.nz};
    config.volume.tile = c.tile;
    config.volume.height = c.height;
    config.transfer.max_distance = c.max_distance;
    p.max_steps = c.max_steps != 0 ? c.max_steps : uint32_t(pb::transfer_max_steps(config));
    return p;
}

// Every voxel of the volume in every direction: the walk equals the traversal exactly. Returns how many
// of the compared transmittances were neither 0 nor 1 (so that a test sees it compared real sums).
int expect_walk_equals_traversal(const Case& c, const std::vector<glm::vec3>& directions, uint32_t seed) {
    const ps::TransferParams p = params_of(c);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> density(size_t(c.nx) * c.ny * c.nz);
    for (float& rho : density) {
        rho = u(rng) < 0.4f ? 0.0f : 2.0f * u(rng);
    }
    const pb::CrossingLists lists = pb::build_crossings(p, directions);
    const std::vector<float> halo = pb::halo_density(p, density);
    int partial = 0;
    for (size_t n = 0; n < directions.size(); ++n) {
        const glm::vec3 d = directions[n];
        for (uint32_t index = 0; index < density.size(); ++index) {
            const float direct = ps::transfer_transmittance(density.data(), p, index, d);
            const float walked = ps::transfer_walk(halo.data(), lists.crossings.data(), lists.exits.data(), p,
                                                   lists.ranges[n], d.z > 0.0f, index);
            EXPECT_EQ(walked, direct) << "voxel " << index << ", direction " << n << " (" << d.x << ", "
                                      << d.y << ", " << d.z << ")";
            partial += direct > 0.0f && direct < 1.0f ? 1 : 0;
            if (walked != direct) {
                return partial; // one report per case is enough
            }
        }
    }
    return partial;
}

std::vector<glm::vec3> random_directions(uint32_t count, uint32_t seed) {
    std::mt19937 rng(seed);
    std::vector<glm::vec3> out;
    for (uint32_t n = 0; n < count; ++n) {
        out.push_back(pelt::test::sphere::to_float(pelt::test::sphere::random_unit(rng)));
    }
    // The axis-aligned and exactly horizontal directions, where faces tie or are never crossed.
    for (const glm::vec3 d : {glm::vec3(0, 0, 1), glm::vec3(0, 0, -1), glm::vec3(1, 0, 0),
                              glm::vec3(0, -1, 0), glm::normalize(glm::vec3(1, 1, 0)),
                              glm::normalize(glm::vec3(1, 1, 1)), glm::normalize(glm::vec3(-3, 4, 0.001f))}) {
        out.push_back(d);
    }
    return out;
}

TEST(CrossingLists, WalkEqualsTheDirectTraversal) {
    const std::vector<glm::vec3> directions = random_directions(200, 7);
    const Case cases[] = {
        {6, 5, 4, 1.0f, 0.5f, 3.0f, 8.0f, 3.0e38f, 0u, 0u},  // opaque bottom, long wrapping rays
        {6, 5, 4, 1.0f, 0.5f, 3.0f, 8.0f, 3.0e38f, 1u, 0u},  // open bottom
        {7, 3, 9, 0.8f, 1.3f, 1.0f, 0.37f, 3.0e38f, 1u, 0u}, // a max_distance cut inside the volume
        {5, 5, 6, 1.0f, 0.5f, 8.0f, 8.0f, 2.5f, 0u, 0u},     // the blocked limit
        {4, 6, 8, 1.0f, 1.0f, 0.5f, 8.0f, 3.0e38f, 1u, 5u},  // max_steps shorter than the rays
        {1, 1, 3, 1.0f, 0.5f, 2.0f, 4.0f, 3.0e38f, 0u, 0u},  // one column
        {16, 16, 8, 1.0f, 0.5f, 32.0f, 8.0f, 9.21f, 0u, 0u}, // the default's extinction and limit
    };
    int partial = 0;
    for (size_t i = 0; i < std::size(cases); ++i) {
        SCOPED_TRACE("case " + std::to_string(i));
        partial += expect_walk_equals_traversal(cases[i], directions, uint32_t(100 + i));
    }
    EXPECT_GT(partial, 10000); // most comparisons are of real, partial transmittances
}

TEST(CrossingLists, DefaultDirectionsOnTheDefaultVolume) {
    pb::BakeConfig config = pb::default_config();
    config.volume.size = {32, 32, 16};
    const std::vector<glm::vec3> directions = pb::transfer_directions(config);
    const Case c{32,
                 32,
                 16,
                 config.volume.tile,
                 config.volume.height,
                 config.transfer.extinction,
                 config.transfer.max_distance,
                 -std::log(config.transfer.min_transmittance),
                 0u,
                 0u};
    const ps::TransferParams p = params_of(c);
    const pb::CrossingLists all = pb::build_crossings(p, directions);
    std::printf("[ measured ] default bake: %zu crossing entries, %zu exits for %zu directions\n",
                all.crossings.size(), all.exits.size(), directions.size());
    EXPECT_LT(all.crossings.size(), pb::max_crossing_entries / 100);
    // Every 8th direction: the whole set takes a few seconds here.
    std::vector<glm::vec3> some;
    for (size_t n = 0; n < directions.size(); n += 8) {
        some.push_back(directions[n]);
    }
    EXPECT_GT(expect_walk_equals_traversal(c, some, 3), 0);
}

TEST(CrossingLists, ListsEndWhereTheLongestWalkEnds) {
    // Straight up from level k walks size_z - k cells; the list is the walk from level 0 with one exit
    // per level crossed.
    const Case c{4, 4, 5, 1.0f, 1.0f, 1.0f, 8.0f, 3.0e38f, 0u, 0u};
    const ps::TransferParams p = params_of(c);
    const std::vector<glm::vec3> directions = {glm::vec3(0, 0, 1), glm::vec3(0, 0, -1)};
    const pb::CrossingLists lists = pb::build_crossings(p, directions);
    ASSERT_EQ(lists.ranges.size(), 2u);
    EXPECT_EQ(lists.ranges[0].count, 5u);
    EXPECT_EQ(lists.ranges[0].exit_count, 5u);
    for (uint32_t m = 0; m < 5; ++m) {
        EXPECT_EQ(lists.exits[lists.ranges[0].exit_begin + m], m + 1);
        EXPECT_EQ(lists.crossings[lists.ranges[0].begin + m].offset, int(m * 4 * 4 * 4)); // halo levels
    }
    EXPECT_FLOAT_EQ(lists.crossings[0].path, 0.1f); // half the start cell (height 1 / 5 levels)
    EXPECT_EQ(lists.ranges[1].count, 0u);           // downward onto the opaque skin: no list
}

TEST(CrossingLists, TooManyEntriesAreRefusedNamingTheSettings) {
    const Case c{8, 8, 8, 1.0f, 0.5f, 1.0f, 8.0f, 3.0e38f, 0u, 0u};
    const std::vector<glm::vec3> directions = random_directions(50, 9);
    try {
        pb::build_crossings(params_of(c), directions, 1000);
        FAIL() << "no error";
    } catch (const pelt::Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("transfer.directions 57"), std::string::npos) << what;
        EXPECT_NE(what.find("transfer.max_distance"), std::string::npos) << what;
        EXPECT_NE(what.find("1000 entries"), std::string::npos) << what;
    }
}

TEST(CrossingLists, HaloVolumeTilesTheDensityTwiceInXAndY) {
    const Case c{3, 2, 2, 1.0f, 1.0f, 1.0f, 1.0f, 3.0e38f, 0u, 0u};
    std::vector<float> density(12);
    for (size_t i = 0; i < density.size(); ++i) {
        density[i] = float(i);
    }
    const std::vector<float> halo = pb::halo_density(params_of(c), density);
    ASSERT_EQ(halo.size(), 48u);
    for (uint32_t k = 0; k < 2; ++k) {
        for (uint32_t j = 0; j < 4; ++j) {
            for (uint32_t i = 0; i < 6; ++i) {
                EXPECT_EQ(halo[(k * 4 + j) * 6 + i], density[(k * 2 + j % 2) * 3 + i % 3]);
            }
        }
    }
}

} // namespace
