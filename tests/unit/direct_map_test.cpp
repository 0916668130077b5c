// The direct-light map's layout (shaders/common/direct_light.h direct_map_encode / decode), its config key
// and its parts in the bake file (docs/bake.md "Direct-light map", "File format").
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/bake/direct_map.h"
#include "pelt/core/error.h"
#include "pelt/core/sphere_points.h"

namespace pelt::test {
namespace {

namespace fs = std::filesystem;

TEST(DirectMap, DecodeInvertsEncodeOverTheCap) {
    for (const float z0 : {0.0f, -0.386f, -1.0f}) {
        float worst = 0.0f;
        for (const glm::vec3 d : fibonacci_sphere(4000)) {
            if (!(d.z > z0)) {
                continue;
            }
            const glm::vec2 e = shader::direct_map_encode(d, z0);
            ASSERT_LE(std::abs(e.x), 1.0f + 1e-6f);
            ASSERT_LE(std::abs(e.y), 1.0f + 1e-6f);
            worst = std::max(worst, glm::length(shader::direct_map_decode(e, z0) - d));
        }
        EXPECT_LE(worst, 2e-5f) << "z0 " << z0;
        // The square's centre is the normal; its edges are the horizon.
        EXPECT_NEAR(glm::length(shader::direct_map_decode(glm::vec2(0.0f), z0) - glm::vec3(0, 0, 1)), 0.0f,
                    1e-6f);
        for (const glm::vec2 edge :
             {glm::vec2(1.0f, 0.3f), glm::vec2(-0.2f, -1.0f), glm::vec2(1.0f, -1.0f)}) {
            EXPECT_NEAR(shader::direct_map_decode(edge, z0).z, z0, 1e-5f) << "z0 " << z0;
        }
    }
}

TEST(DirectMap, TexelIsClampedHalfATexelInside) {
    const glm::vec2 centre = shader::direct_map_texel(glm::vec3(0, 0, 1), 0.0f, 8);
    EXPECT_EQ(centre, glm::vec2(4.0f));
    const glm::vec2 grazing = shader::direct_map_texel(glm::normalize(glm::vec3(1.0f, 0.0f, 1e-4f)), 0.0f, 8);
    EXPECT_EQ(grazing.x, 7.5f); // e = (1, 1): the corner, clamped to the last texel centre
    EXPECT_EQ(grazing.y, 7.5f);
}

TEST(DirectMap, DirectionsAreTexelCentresAboveTheMapsHorizon) {
    bake::BakeConfig config = bake::default_config();
    config.transfer.direct_map = 6;
    config.transfer.curvature = 0.3f;
    const std::vector<glm::vec3> directions = bake::direct_map_directions(config);
    ASSERT_EQ(directions.size(), 36u);
    const float z0 = bake::direct_map_horizon(config);
    EXPECT_EQ(z0, bake::light_horizon(config, config.volume.size[2] - 1));
    EXPECT_LT(z0, bake::light_horizon(config, 0)); // the top level sees lowest
    for (size_t n = 0; n < directions.size(); ++n) {
        EXPECT_NEAR(glm::length(directions[n]), 1.0f, 1e-6f);
        EXPECT_GT(directions[n].z, z0);
        const glm::vec2 texel = shader::direct_map_texel(directions[n], z0, 6);
        EXPECT_NEAR(texel.x, float(n % 6) + 0.5f, 1e-4f) << n;
        EXPECT_NEAR(texel.y, float(n / 6) + 0.5f, 1e-4f) << n;
    }
    config.transfer.direct_map = 0;
    EXPECT_TRUE(bake::direct_map_directions(config).empty());
}

TEST(DirectMap, ConfigNamesTheKey) {
    const auto message = [](const std::string& assignment) {
        try {
            const std::vector<std::string> overrides{assignment};
            (void)bake::load_config({}, overrides);
        } catch (const Error& error) {
            return std::string(error.what());
        }
        return std::string("no error");
    };
    EXPECT_EQ(bake::load_config({}, std::vector<std::string>{"transfer.direct_map=16"}).transfer.direct_map,
              16u);
    EXPECT_NE(message("transfer.direct_map=1").find("transfer.direct_map"), std::string::npos);
    EXPECT_NE(message("transfer.direct_map=65").find("transfer.direct_map"), std::string::npos);
    EXPECT_NE(message("transfer.direct_map=-3").find("transfer.direct_map"), std::string::npos);
    // 2^26 texels at most: a 256 x 256 x 64 volume holds 2^22 voxels, so 4 x 4 fits and 8 x 8 does not.
    const std::vector<std::string> big{"volume.size=[256, 256, 64]", "transfer.direct_map=8"};
    EXPECT_THROW((void)bake::load_config({}, big), Error);
    const std::vector<std::string> fits{"volume.size=[256, 256, 64]", "transfer.direct_map=4"};
    EXPECT_EQ(bake::load_config({}, fits).transfer.direct_map, 4u);
    // A level's part is (X M) x (Y M) pixels, at most 4096 a side.
    const std::vector<std::string> wide{"volume.size=[4096, 1, 1]", "transfer.direct_map=2"};
    EXPECT_THROW((void)bake::load_config({}, wide), Error);
}

class DirectMapFile : public ::testing::Test {
protected:
    void SetUp() override {
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        dir_ = fs::temp_directory_path() / ("pelt-direct-map-" + std::to_string(stamp));
        fs::create_directories(dir_);
    }
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }
    fs::path dir_;
};

bake::BakeResult mapped_bake(uint32_t m) {
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.config.volume.size = {5, 3, 4};
    bake.config.transfer.bands = 2;
    bake.config.transfer.direct_map = m;
    const uint64_t voxels = bake.config.voxel_count();
    bake.density.assign(voxels, 0.25f);
    bake.sh.assign(voxels * bake.config.coeff_count(), 0.5f);
    bake.lobes.assign(voxels * bake.config.lobe_floats(), 0.125f);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> value(0.0f, 1.0f);
    bake.direct_map.resize(voxels * m * m);
    for (float& t : bake.direct_map) {
        t = bake::direct_map_round(value(rng));
    }
    return bake;
}

TEST_F(DirectMapFile, RoundTripsBitForBitAsItsOwnParts) {
    const bake::BakeResult bake = mapped_bake(3);
    const fs::path path = dir_ / "mapped.exr";
    bake::write_bake_file(path, bake);
    const bake::BakeResult back = bake::read_bake_file(path);
    EXPECT_EQ(back.config.transfer.direct_map, 3u);
    EXPECT_EQ(back.direct_map, bake.direct_map);
    EXPECT_EQ(back.lobes, bake.lobes);
    // Parts Z .. 2Z - 1 are the maps, (X M) x (Y M) half floats.
    auto input = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(input);
    ASSERT_TRUE(input->seek_subimage(4, 0));
    EXPECT_EQ(input->spec().get_string_attribute("name"), "direct.0");
    EXPECT_EQ(input->spec().width, 15);
    EXPECT_EQ(input->spec().height, 9);
    EXPECT_EQ(input->spec().format, OIIO::TypeDesc::HALF);
}

TEST_F(DirectMapFile, RefusesValuesThatAreNotHalfTransmittances) {
    bake::BakeResult bake = mapped_bake(2);
    bake.direct_map[7] = 1.5f;
    const fs::path path = dir_ / "bad.exr";
    try {
        bake::write_bake_file(path, bake);
        FAIL() << "a transmittance of 1.5 was written";
    } catch (const Error& error) {
        EXPECT_NE(std::string(error.what()).find("direct_map value 7"), std::string::npos) << error.what();
    }
    EXPECT_FALSE(fs::exists(path));
    bake.direct_map[7] = 0.1f + 1e-7f; // not a half float
    EXPECT_THROW(bake::write_bake_file(path, bake), Error);
    bake.direct_map.pop_back();
    EXPECT_THROW(bake::write_bake_file(path, bake), Error);
}

TEST_F(DirectMapFile, ABakeWithoutAMapReadsWithNone) {
    // transfer.direct_map 0: no map parts, and none read back.
    bake::BakeResult bake = mapped_bake(0);
    const fs::path path = dir_ / "plain.exr";
    bake::write_bake_file(path, bake);
    EXPECT_FALSE(bake::read_bake_file(path).has_direct_map());
}

} // namespace
} // namespace pelt::test
