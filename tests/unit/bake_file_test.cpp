#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "pelt/bake/bake_file.h"
#include "pelt/core/error.h"

namespace {

namespace fs = std::filesystem;
using pelt::bake::BakeResult;

class BakeFile : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        dir_ = fs::temp_directory_path() /
               ("pelt-bake-file-" + std::string(info->name()) + "-" + std::to_string(stamp));
        fs::create_directories(dir_);
    }
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(dir_, ec);
    }

    std::vector<fs::path> entries() const {
        std::vector<fs::path> names;
        for (const auto& entry : fs::directory_iterator(dir_)) {
            names.push_back(entry.path().filename());
        }
        return names;
    }

    fs::path dir_;
};

// Random values, including negative ones and values that are not short decimals, so that any
// conversion or misplaced channel shows up as a bit difference.
BakeResult random_bake(uint32_t X, uint32_t Y, uint32_t Z, uint32_t bands) {
    BakeResult bake;
    bake.config = pelt::bake::default_config();
    bake.config.volume.size = {X, Y, Z};
    bake.config.transfer.bands = bands;
    const uint64_t voxels = bake.config.voxel_count();
    std::mt19937 rng(42);
    std::uniform_real_distribution<float> value(-2.0f, 2.0f);
    const auto fill = [&](std::vector<float>& values, uint64_t count) {
        values.resize(count);
        for (float& v : values) {
            v = value(rng);
        }
    };
    fill(bake.density, voxels);
    fill(bake.sh, voxels * bake.config.coeff_count());
    fill(bake.lobes, voxels * bake.config.lobe_floats());
    return bake;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

std::string error_of(const std::function<void()>& action) {
    try {
        action();
    } catch (const pelt::Error& error) {
        return error.what();
    }
    ADD_FAILURE() << "no pelt::Error";
    return {};
}

void write_rgb_exr(const fs::path& path, int parts) {
    auto output = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(output);
    std::vector<OIIO::ImageSpec> specs(size_t(parts), OIIO::ImageSpec(4, 2, 3, OIIO::TypeDesc::FLOAT));
    for (int k = 0; k < parts; ++k) {
        specs[size_t(k)].attribute("name", "part" + std::to_string(k));
    }
    ASSERT_TRUE(output->open(path.string(), parts, specs.data())) << output->geterror();
    const std::vector<float> pixels(4 * 2 * 3, 0.5f);
    for (int k = 0; k < parts; ++k) {
        if (k > 0) {
            ASSERT_TRUE(output->open(path.string(), specs[size_t(k)], OIIO::ImageOutput::AppendSubimage));
        }
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << output->geterror();
    }
    ASSERT_TRUE(output->close());
}

TEST_F(BakeFile, RoundTripIsBitIdentical) {
    const BakeResult bake = random_bake(5, 3, 4, 3);
    const fs::path file = dir_ / "fur.exr";
    pelt::bake::write_bake_file(file, bake);
    const BakeResult back = pelt::bake::read_bake_file(file);
    EXPECT_EQ(back.config.volume.size, bake.config.volume.size);
    EXPECT_EQ(back.config.transfer.bands, 3u);
    EXPECT_EQ(pelt::bake::to_json(back.config), pelt::bake::to_json(bake.config));
    EXPECT_TRUE(same_bits(back.density, bake.density));
    EXPECT_TRUE(same_bits(back.sh, bake.sh));
    EXPECT_TRUE(same_bits(back.lobes, bake.lobes));
}

TEST_F(BakeFile, RoundTripOneBandAndOneLevel) {
    const BakeResult bake = random_bake(2, 7, 1, 1);
    const fs::path file = dir_ / "flat.exr";
    pelt::bake::write_bake_file(file, bake);
    const BakeResult back = pelt::bake::read_bake_file(file);
    EXPECT_TRUE(same_bits(back.density, bake.density));
    EXPECT_TRUE(same_bits(back.sh, bake.sh));
    EXPECT_TRUE(same_bits(back.lobes, bake.lobes));
}

// With 25 SH channels OpenEXR's name order (sh.10 before sh.2) differs from ours: only a reader that looks
// channels up by name gets this right.
TEST_F(BakeFile, RoundTripFiveBands) {
    const BakeResult bake = random_bake(3, 2, 2, 5);
    const fs::path file = dir_ / "five.exr";
    pelt::bake::write_bake_file(file, bake);
    const BakeResult back = pelt::bake::read_bake_file(file);
    EXPECT_EQ(back.config.transfer.bands, 5u);
    EXPECT_TRUE(same_bits(back.density, bake.density));
    EXPECT_TRUE(same_bits(back.sh, bake.sh));
    EXPECT_TRUE(same_bits(back.lobes, bake.lobes));
}

TEST_F(BakeFile, PartsAndChannels) {
    const BakeResult bake = random_bake(5, 3, 4, 3);
    const fs::path file = dir_ / "fur.exr";
    pelt::bake::write_bake_file(file, bake);

    auto input = OIIO::ImageInput::open(file.string());
    ASSERT_TRUE(input) << OIIO::geterror();
    EXPECT_STREQ(input->format_name(), "openexr");
    const std::vector<std::string> expected{
        "density", "sh.0",   "sh.1",   "sh.2",   "sh.3",   "sh.4",   "sh.5",   "sh.6",   "sh.7",  "sh.8",
        "zh.0.g",  "zh.1.g", "zh.1.x", "zh.1.y", "zh.1.z", "zh.2.g", "zh.2.x", "zh.2.y", "zh.2.z"};
    int parts = 0;
    while (input->seek_subimage(parts, 0)) {
        const OIIO::ImageSpec& spec = input->spec();
        EXPECT_EQ(spec.width, 5);
        EXPECT_EQ(spec.height, 3);
        EXPECT_EQ(spec.get_string_attribute("name"), "level." + std::to_string(parts));
        EXPECT_EQ(spec.get_int_attribute("pelt:level", -1), parts);
        EXPECT_EQ(spec.get_int_attribute("pelt:format_version", -1), pelt::bake::bake_format_version);
        EXPECT_NE(spec.get_string_attribute("pelt:conventions").find("Condon-Shortley"), std::string::npos);
        EXPECT_EQ(nlohmann::json::parse(spec.get_string_attribute("pelt:config")),
                  pelt::bake::to_json(bake.config));
        EXPECT_EQ(spec.get_string_attribute("compression"), "zip");
        std::vector<std::string> names = spec.channelnames;
        std::vector<std::string> sorted_expected = expected;
        std::sort(names.begin(), names.end());
        std::sort(sorted_expected.begin(), sorted_expected.end());
        EXPECT_EQ(names, sorted_expected);
        for (const OIIO::TypeDesc& format :
             spec.channelformats.empty() ? std::vector<OIIO::TypeDesc>{spec.format} : spec.channelformats) {
            EXPECT_EQ(format, OIIO::TypeDesc::FLOAT);
        }
        ++parts;
    }
    EXPECT_EQ(parts, 4);

    // Voxel (x, y, k) is pixel (x, y) of part k, wherever OpenEXR put the channel.
    const OIIO::ImageSpec& spec = [&]() -> const OIIO::ImageSpec& {
        EXPECT_TRUE(input->seek_subimage(2, 0));
        return input->spec();
    }();
    const int density = spec.channelindex("density");
    const int sh3 = spec.channelindex("sh.3");
    const int z2 = spec.channelindex("zh.2.z");
    ASSERT_GE(density, 0);
    ASSERT_GE(sh3, 0);
    ASSERT_GE(z2, 0);
    std::vector<float> pixels(size_t(5 * 3 * spec.nchannels));
    ASSERT_TRUE(input->read_image(2, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()));
    const size_t pixel = (size_t(1) * 5 + 4) * size_t(spec.nchannels); // x = 4, y = 1
    const size_t voxel = (2 * 3 + 1) * 5 + 4;
    EXPECT_EQ(pixels[pixel + size_t(density)], bake.density[voxel]);
    EXPECT_EQ(pixels[pixel + size_t(sh3)], bake.sh[voxel * 9 + 3]);
    EXPECT_EQ(pixels[pixel + size_t(z2)], bake.lobes[voxel * 9 + 8]);
}

TEST_F(BakeFile, NoTemporaryLeftAfterSuccess) {
    const fs::path file = dir_ / "fur.exr";
    pelt::bake::write_bake_file(file, random_bake(5, 3, 4, 3));
    pelt::bake::write_bake_file(file, random_bake(4, 4, 2, 2)); // replaces the first
    EXPECT_EQ(entries(), std::vector<fs::path>{"fur.exr"});
    EXPECT_EQ(pelt::bake::read_bake_file(file).config.volume.size, (std::array<uint32_t, 3>{4, 4, 2}));
}

TEST_F(BakeFile, MissingDirectoryFails) {
    const fs::path file = dir_ / "absent" / "fur.exr";
    const std::string message = error_of([&] { pelt::bake::write_bake_file(file, random_bake(5, 3, 4, 3)); });
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find((dir_ / "absent").string()), std::string::npos) << message;
    EXPECT_FALSE(fs::exists(dir_ / "absent"));
    EXPECT_TRUE(entries().empty());
}

TEST_F(BakeFile, InconsistentSizesFail) {
    BakeResult bake = random_bake(5, 3, 4, 3);
    bake.sh.pop_back();
    const fs::path file = dir_ / "fur.exr";
    const std::string message = error_of([&] { pelt::bake::write_bake_file(file, bake); });
    EXPECT_NE(message.find("sh"), std::string::npos) << message;
    EXPECT_TRUE(entries().empty());
}

TEST_F(BakeFile, UnwritableTargetLeavesNothing) {
    // A directory in the way makes the final rename fail after the temporary was written.
    const fs::path file = dir_ / "fur.exr";
    fs::create_directory(file);
    fs::create_directory(file / "child");
    EXPECT_THROW(pelt::bake::write_bake_file(file, random_bake(5, 3, 4, 3)), pelt::Error);
    EXPECT_EQ(entries(), std::vector<fs::path>{"fur.exr"});
}

TEST_F(BakeFile, MissingFileFails) {
    const fs::path file = dir_ / "absent.exr";
    const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(error_of([&] { (void)pelt::bake::read_density_volume(file); }).find(file.string()),
              std::string::npos);
}

TEST_F(BakeFile, NotAnExrFails) {
    const fs::path file = dir_ / "notes.exr";
    std::ofstream(file) << "this is not an image\n";
    const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
}

TEST_F(BakeFile, OtherImageFormatFails) {
    const fs::path file = dir_ / "picture.png";
    auto output = OIIO::ImageOutput::create(file.string());
    ASSERT_TRUE(output) << OIIO::geterror();
    ASSERT_TRUE(output->open(file.string(), OIIO::ImageSpec(2, 2, 3, OIIO::TypeDesc::UINT8)));
    const std::vector<unsigned char> pixels(2 * 2 * 3, 128);
    ASSERT_TRUE(output->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
    ASSERT_TRUE(output->close());
    const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    EXPECT_NE(message.find("'" + file.string() + "': not an OpenEXR file"), std::string::npos) << message;
}

TEST_F(BakeFile, ExrWithoutDensityFails) {
    const fs::path file = dir_ / "rgb.exr";
    write_rgb_exr(file, 2);
    const std::string bake_message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    EXPECT_NE(bake_message.find(file.string()), std::string::npos) << bake_message;
    EXPECT_NE(bake_message.find("pelt:format_version"), std::string::npos) << bake_message;
    const std::string volume_message = error_of([&] { (void)pelt::bake::read_density_volume(file); });
    EXPECT_NE(volume_message.find("'" + file.string() + "': part 0 has no 'density' channel (channels: "),
              std::string::npos)
        << volume_message;
    for (const char* channel : {"R", "G", "B"}) {
        EXPECT_NE(volume_message.find(channel), std::string::npos) << volume_message;
    }
}

TEST_F(BakeFile, WrongPartCountFails) {
    const fs::path source = dir_ / "fur.exr";
    pelt::bake::write_bake_file(source, random_bake(5, 3, 4, 3));
    // Rewrite the first three parts only, keeping the attributes, as a truncated bake would look.
    auto input = OIIO::ImageInput::open(source.string());
    ASSERT_TRUE(input);
    std::vector<OIIO::ImageSpec> specs;
    std::vector<std::vector<float>> parts;
    for (int k = 0; k < 3; ++k) {
        ASSERT_TRUE(input->seek_subimage(k, 0));
        specs.push_back(input->spec());
        parts.emplace_back(size_t(5 * 3 * specs.back().nchannels));
        ASSERT_TRUE(
            input->read_image(k, 0, 0, specs.back().nchannels, OIIO::TypeDesc::FLOAT, parts.back().data()));
    }
    input.reset();
    const fs::path file = dir_ / "short.exr";
    auto output = OIIO::ImageOutput::create(file.string());
    ASSERT_TRUE(output->open(file.string(), 3, specs.data()));
    for (int k = 0; k < 3; ++k) {
        if (k > 0) {
            ASSERT_TRUE(output->open(file.string(), specs[size_t(k)], OIIO::ImageOutput::AppendSubimage));
        }
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, parts[size_t(k)].data()));
    }
    ASSERT_TRUE(output->close());
    const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find("3 parts"), std::string::npos) << message;
}

TEST_F(BakeFile, DensityVolumeOfABakeFile) {
    BakeResult bake = random_bake(5, 3, 4, 3);
    for (float& d : bake.density) {
        d = std::abs(d); // a density volume must be >= 0
    }
    const fs::path file = dir_ / "fur.exr";
    pelt::bake::write_bake_file(file, bake);
    const pelt::bake::DensityVolume volume = pelt::bake::read_density_volume(file);
    EXPECT_EQ(volume.size, (std::array<uint32_t, 3>{5, 3, 4}));
    EXPECT_TRUE(same_bits(volume.density, bake.density));
    // A negative density is rejected, naming the file and the voxel.
    bake.density[2] = -1.0f;
    pelt::bake::write_bake_file(file, bake);
    try {
        pelt::bake::read_density_volume(file);
        FAIL() << "expected an error";
    } catch (const pelt::Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(file.string()), std::string::npos) << what;
        EXPECT_NE(what.find("(2, 0, 0)"), std::string::npos) << what;
    }
}

TEST_F(BakeFile, Summary) {
    const fs::path file = dir_ / "fur.exr";
    pelt::bake::write_bake_file(file, random_bake(5, 3, 4, 3));
    const std::string summary = pelt::bake::summarize_bake_file(file);
    EXPECT_NE(summary.find("bands: 3"), std::string::npos) << summary;
    EXPECT_NE(summary.find("5 x 3 x 4"), std::string::npos) << summary;
    EXPECT_NE(summary.find(file.string()), std::string::npos) << summary;
    for (const char* group : {"density", "sh.0", "zh.0.g", "zh.1.g", "zh.2.g", "\"transfer\""}) {
        EXPECT_NE(summary.find(group), std::string::npos) << group << "\n" << summary;
    }
}

} // namespace
