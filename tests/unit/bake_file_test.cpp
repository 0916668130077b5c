#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "pelt/bake/bake_file.h"
#include "pelt/core/error.h"
#include "support/hostile_inputs.h"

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

// Random values, including negative ones (but not for the density, which the reader requires >= 0) and
// values that are not short decimals, so that any conversion or misplaced channel shows up as a bit
// difference.
BakeResult random_bake(uint32_t X, uint32_t Y, uint32_t Z, uint32_t bands) {
    BakeResult bake;
    bake.config = pelt::bake::default_config();
    bake.config.volume.size = {X, Y, Z};
    bake.config.transfer.direct_map = 0; // no map (the direct-light map's own tests: direct_map_test.cpp)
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
    for (float& density : bake.density) {
        density = std::fabs(density);
    }
    fill(bake.sh, voxels * bake.config.coeff_count());
    fill(bake.lobes, voxels * bake.config.lobe_floats());
    return bake;
}

// A random tint within its ranges (value > 0, |hue| <= 0.5), the edges included.
BakeResult tinted_bake(uint32_t X, uint32_t Y, uint32_t Z, uint32_t bands) {
    BakeResult bake = random_bake(X, Y, Z, bands);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> value(0.01f, 3.0f);
    std::uniform_real_distribution<float> hue(-0.5f, 0.5f);
    bake.tint.resize(bake.config.voxel_count() * 2);
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        bake.tint[2 * v] = value(rng);
        bake.tint[2 * v + 1] = hue(rng);
    }
    bake.tint[1] = 0.5f;
    bake.tint[3] = -0.5f;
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

TEST_F(BakeFile, TintRoundTripIsBitIdentical) {
    const BakeResult bake = tinted_bake(5, 3, 4, 3);
    const fs::path file = dir_ / "fur.exr";
    pelt::bake::write_bake_file(file, bake);
    const BakeResult back = pelt::bake::read_bake_file(file);
    EXPECT_TRUE(back.has_tint());
    EXPECT_TRUE(same_bits(back.tint, bake.tint));
    EXPECT_TRUE(same_bits(back.density, bake.density));
    EXPECT_TRUE(same_bits(back.lobes, bake.lobes));

    // Voxel (x, y, k) is pixel (x, y) of part k, tint.value and tint.hue among the level's channels.
    auto input = OIIO::ImageInput::open(file.string());
    ASSERT_TRUE(input);
    ASSERT_TRUE(input->seek_subimage(2, 0));
    const OIIO::ImageSpec spec = input->spec();
    EXPECT_EQ(spec.nchannels, 19 + 2);
    const int value = spec.channelindex("tint.value");
    const int hue = spec.channelindex("tint.hue");
    ASSERT_GE(value, 0);
    ASSERT_GE(hue, 0);
    std::vector<float> pixels(size_t(5 * 3 * spec.nchannels));
    ASSERT_TRUE(input->read_image(2, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()));
    const size_t pixel = (size_t(1) * 5 + 4) * size_t(spec.nchannels); // x = 4, y = 1
    const size_t voxel = (2 * 3 + 1) * 5 + 4;
    EXPECT_EQ(pixels[pixel + size_t(value)], bake.tint[2 * voxel]);
    EXPECT_EQ(pixels[pixel + size_t(hue)], bake.tint[2 * voxel + 1]);
}

// Files without the tint channels (written before they existed, or from a density volume) read as neutral.
TEST_F(BakeFile, FileWithoutTintReadsNeutral) {
    const BakeResult bake = random_bake(5, 3, 4, 3);
    const fs::path file = dir_ / "old.exr";
    pelt::bake::write_bake_file(file, bake);
    const BakeResult back = pelt::bake::read_bake_file(file);
    EXPECT_FALSE(back.has_tint());
    EXPECT_EQ(back.tint_value(7), 1.0f);
    EXPECT_EQ(back.tint_hue(7), 0.0f);
    const std::string summary = pelt::bake::summarize_bake_file(file);
    EXPECT_NE(summary.find("tint: none (neutral)"), std::string::npos) << summary;
}

TEST_F(BakeFile, SummaryPrintsTheTintRanges) {
    const fs::path file = dir_ / "fur.exr";
    pelt::bake::write_bake_file(file, tinted_bake(5, 3, 4, 3));
    const std::string summary = pelt::bake::summarize_bake_file(file);
    EXPECT_EQ(summary.find("tint: none"), std::string::npos) << summary;
    EXPECT_NE(summary.find("tint:\n  tint.value min "), std::string::npos) << summary;
    EXPECT_NE(summary.find("  tint.hue   min -0.5 "), std::string::npos) << summary;
}

TEST_F(BakeFile, InvalidTintIsNotWritten) {
    const fs::path file = dir_ / "fur.exr";
    const auto expect_refused = [&](size_t index, float bad, const std::string& what) {
        BakeResult bake = tinted_bake(5, 3, 4, 3);
        bake.tint[index] = bad;
        const std::string message = error_of([&] { pelt::bake::write_bake_file(file, bake); });
        EXPECT_NE(message.find(file.string()), std::string::npos) << message;
        EXPECT_NE(message.find("voxel (4, 1, 2)"), std::string::npos) << message;
        EXPECT_NE(message.find(what), std::string::npos) << message;
        EXPECT_TRUE(entries().empty());
    };
    const size_t voxel = (2 * 3 + 1) * 5 + 4;
    expect_refused(2 * voxel, 0.0f, "tint value");
    expect_refused(2 * voxel, std::numeric_limits<float>::infinity(), "tint value");
    expect_refused(2 * voxel + 1, 0.5000001f, "tint hue");
    expect_refused(2 * voxel + 1, std::nanf(""), "tint hue");
    BakeResult bake = tinted_bake(5, 3, 4, 3);
    bake.tint.pop_back();
    EXPECT_NE(error_of([&] { pelt::bake::write_bake_file(file, bake); }).find("tint has"), std::string::npos);
}

// Rewrites every part of `source` into `target` through `edit` (part, its spec and its interleaved pixels).
void rewrite(const fs::path& source, const fs::path& target,
             const std::function<void(int, OIIO::ImageSpec&, std::vector<float>&)>& edit) {
    auto input = OIIO::ImageInput::open(source.string());
    ASSERT_TRUE(input);
    std::vector<OIIO::ImageSpec> specs;
    std::vector<std::vector<float>> parts;
    while (input->seek_subimage(int(specs.size()), 0)) {
        specs.push_back(input->spec());
        const OIIO::ImageSpec& spec = specs.back();
        parts.emplace_back(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
        ASSERT_TRUE(input->read_image(int(parts.size()) - 1, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT,
                                      parts.back().data()));
    }
    input.reset();
    for (size_t k = 0; k < specs.size(); ++k) {
        edit(int(k), specs[k], parts[k]);
    }
    auto output = OIIO::ImageOutput::create(target.string());
    ASSERT_TRUE(output->open(target.string(), int(specs.size()), specs.data()));
    for (size_t k = 0; k < specs.size(); ++k) {
        if (k > 0) {
            ASSERT_TRUE(output->open(target.string(), specs[k], OIIO::ImageOutput::AppendSubimage));
        }
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, parts[k].data()));
    }
    ASSERT_TRUE(output->close());
}

// Removes channel `name` from a part.
void drop_channel(OIIO::ImageSpec& spec, std::vector<float>& pixels, const std::string& name) {
    const int c = spec.channelindex(name);
    ASSERT_GE(c, 0) << name;
    const size_t n = size_t(spec.nchannels);
    std::vector<float> kept;
    for (size_t i = 0; i < pixels.size(); ++i) {
        if (i % n != size_t(c)) {
            kept.push_back(pixels[i]);
        }
    }
    pixels = kept;
    spec.channelnames.erase(spec.channelnames.begin() + c);
    if (!spec.channelformats.empty()) {
        spec.channelformats.erase(spec.channelformats.begin() + c);
    }
    spec.nchannels -= 1;
}

TEST_F(BakeFile, InvalidTintIsRejectedOnReadNamingPartAndVoxel) {
    const fs::path source = dir_ / "fur.exr";
    pelt::bake::write_bake_file(source, tinted_bake(5, 3, 4, 3));
    const fs::path file = dir_ / "edited.exr";
    const auto expect_rejected = [&](const char* channel, float bad, const std::string& what) {
        rewrite(source, file, [&](int part, OIIO::ImageSpec& spec, std::vector<float>& pixels) {
            if (part == 2) {
                pixels[(size_t(1) * 5 + 4) * size_t(spec.nchannels) + size_t(spec.channelindex(channel))] =
                    bad;
            }
        });
        const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
        EXPECT_NE(message.find("'" + file.string() + "': part 2 (level.2), voxel (4, 1, 2) has " + what),
                  std::string::npos)
            << message;
    };
    expect_rejected("tint.value", -1.0f, "tint value");
    expect_rejected("tint.value", 0.0f, "tint value");
    expect_rejected("tint.value", std::nanf(""), "tint value");
    expect_rejected("tint.hue", 0.75f, "tint hue");
    expect_rejected("tint.hue", -std::numeric_limits<float>::infinity(), "tint hue");

    // One tint channel without the other, and parts that disagree.
    rewrite(source, file, [](int part, OIIO::ImageSpec& spec, std::vector<float>& pixels) {
        if (part == 1) {
            drop_channel(spec, pixels, "tint.hue");
        }
    });
    std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    EXPECT_NE(message.find("part 1 has no 'tint.hue' channel"), std::string::npos) << message;
    rewrite(source, file, [](int part, OIIO::ImageSpec& spec, std::vector<float>& pixels) {
        if (part == 3) {
            drop_channel(spec, pixels, "tint.hue");
            drop_channel(spec, pixels, "tint.value");
        }
    });
    message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    EXPECT_NE(message.find("part 3 has no tint channels (tint.value, tint.hue) but part 0 has"),
              std::string::npos)
        << message;
    // Without them in every part: neutral.
    rewrite(source, file, [](int, OIIO::ImageSpec& spec, std::vector<float>& pixels) {
        drop_channel(spec, pixels, "tint.hue");
        drop_channel(spec, pixels, "tint.value");
    });
    EXPECT_FALSE(pelt::bake::read_bake_file(file).has_tint());
}

// A file as a build before the tint wrote it: format version 1, no hair.tint in the config, no tint
// channels. It reads (with the default hair.tint in its resolved config) and its tint is neutral; a
// version this build does not know is refused.
TEST_F(BakeFile, VersionOneFilesReadWithNeutralTint) {
    const BakeResult bake = tinted_bake(5, 3, 4, 3);
    const fs::path source = dir_ / "fur.exr";
    pelt::bake::write_bake_file(source, bake);
    nlohmann::json old_config = pelt::bake::to_json(bake.config);
    old_config["hair"].erase("tint");
    const fs::path file = dir_ / "version1.exr";
    rewrite(source, file, [&](int, OIIO::ImageSpec& spec, std::vector<float>& pixels) {
        drop_channel(spec, pixels, "tint.hue");
        drop_channel(spec, pixels, "tint.value");
        spec.attribute("pelt:format_version", 1);
        spec.attribute("pelt:config", old_config.dump());
    });
    const BakeResult back = pelt::bake::read_bake_file(file);
    EXPECT_FALSE(back.has_tint());
    EXPECT_TRUE(same_bits(back.density, bake.density));
    EXPECT_TRUE(same_bits(back.lobes, bake.lobes));
    const std::string summary = pelt::bake::summarize_bake_file(file);
    EXPECT_NE(summary.find("format version: 1\n"), std::string::npos) << summary;
    EXPECT_NE(summary.find("tint: none (neutral)"), std::string::npos) << summary;
    EXPECT_NE(pelt::bake::summarize_bake_file(source).find("format version: 4\n"), std::string::npos);
    // Written before the direct-light map: none, whatever the config's default (32) says.
    EXPECT_FALSE(back.has_direct_map());
    EXPECT_EQ(back.config.transfer.direct_map, 0u);

    rewrite(source, file, [](int, OIIO::ImageSpec& spec, std::vector<float>&) {
        spec.attribute("pelt:format_version", pelt::bake::bake_format_version + 1);
    });
    const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    EXPECT_NE(message.find("unsupported bake format version 5 (this build reads versions 1 to 4)"),
              std::string::npos)
        << message;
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
    // A negative density is rejected, naming the file and the voxel (the writer refuses to write one, so
    // the file is edited).
    const fs::path negative = dir_ / "negative.exr";
    pelt::test::edit_bake_file(file, negative, 0, "density", 2, -1.0f);
    try {
        pelt::bake::read_density_volume(negative);
        FAIL() << "expected an error";
    } catch (const pelt::Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(negative.string()), std::string::npos) << what;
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

// A random hair direction per voxel: (x, y) of a unit vector pointing up, the rim x^2 + y^2 = 1 included.
BakeResult directed_bake(uint32_t X, uint32_t Y, uint32_t Z, uint32_t bands) {
    BakeResult bake = tinted_bake(X, Y, Z, bands);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> angle(0.0f, 6.2831853f);
    std::uniform_real_distribution<float> lean(0.0f, 1.0f);
    bake.direction.resize(bake.config.voxel_count() * 2);
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        const float r = lean(rng);
        const float a = angle(rng);
        bake.direction[2 * v] = r * std::cos(a);
        bake.direction[2 * v + 1] = r * std::sin(a);
    }
    bake.direction[0] = 1.0f; // lying flat along +x
    bake.direction[1] = 0.0f;
    return bake;
}

TEST_F(BakeFile, HairDirectionRoundTripIsBitIdentical) {
    const BakeResult bake = directed_bake(5, 3, 4, 3);
    const fs::path file = dir_ / "fur.exr";
    pelt::bake::write_bake_file(file, bake);
    const BakeResult back = pelt::bake::read_bake_file(file);
    EXPECT_TRUE(back.has_direction());
    EXPECT_TRUE(same_bits(back.direction, bake.direction));
    EXPECT_TRUE(same_bits(back.tint, bake.tint));
    EXPECT_TRUE(same_bits(back.lobes, bake.lobes));
    auto input = OIIO::ImageInput::open(file.string());
    ASSERT_TRUE(input);
    ASSERT_TRUE(input->seek_subimage(2, 0));
    const OIIO::ImageSpec spec = input->spec();
    EXPECT_EQ(spec.nchannels, 19 + 2 + 2);
    EXPECT_EQ(spec.get_int_attribute("pelt:format_version", -1), 4);
    const int x = spec.channelindex("direction.x");
    const int y = spec.channelindex("direction.y");
    ASSERT_GE(x, 0);
    ASSERT_GE(y, 0);
    std::vector<float> pixels(size_t(5 * 3 * spec.nchannels));
    ASSERT_TRUE(input->read_image(2, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()));
    const size_t pixel = (size_t(1) * 5 + 4) * size_t(spec.nchannels); // x = 4, y = 1
    const size_t voxel = (2 * 3 + 1) * 5 + 4;
    EXPECT_EQ(pixels[pixel + size_t(x)], bake.direction[2 * voxel]);
    EXPECT_EQ(pixels[pixel + size_t(y)], bake.direction[2 * voxel + 1]);
    const std::string summary = pelt::bake::summarize_bake_file(file);
    EXPECT_NE(summary.find("hair direction:\n  direction.x min "), std::string::npos) << summary;
}

// A file without the direction channels (versions 1 and 2, a density volume's bake) reads straight up.
TEST_F(BakeFile, FileWithoutHairDirectionReadsStraightUp) {
    const fs::path source = dir_ / "fur.exr";
    pelt::bake::write_bake_file(source, directed_bake(5, 3, 4, 3));
    const fs::path file = dir_ / "version2.exr";
    rewrite(source, file, [&](int, OIIO::ImageSpec& spec, std::vector<float>& pixels) {
        drop_channel(spec, pixels, "direction.x");
        drop_channel(spec, pixels, "direction.y");
        spec.attribute("pelt:format_version", 2);
    });
    const BakeResult back = pelt::bake::read_bake_file(file);
    EXPECT_FALSE(back.has_direction());
    EXPECT_TRUE(back.has_tint());
    EXPECT_EQ(back.direction_x(7), 0.0f);
    EXPECT_EQ(back.direction_y(7), 0.0f);
    const std::string summary = pelt::bake::summarize_bake_file(file);
    EXPECT_NE(summary.find("hair direction: none (straight up)"), std::string::npos) << summary;
    EXPECT_NE(summary.find("format version: 2"), std::string::npos) << summary;
}

TEST_F(BakeFile, InvalidHairDirectionIsRefusedOnWriteAndRead) {
    const fs::path file = dir_ / "fur.exr";
    const size_t voxel = (2 * 3 + 1) * 5 + 4;
    for (const auto& [x, y] :
         {std::pair{0.8f, 0.61f}, std::pair{1.001f, 0.0f}, std::pair{std::nanf(""), 0.0f},
          std::pair{0.0f, -std::numeric_limits<float>::infinity()}}) {
        BakeResult bake = directed_bake(5, 3, 4, 3);
        bake.direction[2 * voxel] = x;
        bake.direction[2 * voxel + 1] = y;
        const std::string message = error_of([&] { pelt::bake::write_bake_file(file, bake); });
        EXPECT_NE(message.find("voxel (4, 1, 2) has hair direction"), std::string::npos) << message;
        EXPECT_TRUE(entries().empty());
    }
    BakeResult short_bake = directed_bake(5, 3, 4, 3);
    short_bake.direction.pop_back();
    EXPECT_NE(error_of([&] { pelt::bake::write_bake_file(file, short_bake); }).find("hair direction has"),
              std::string::npos);

    const fs::path source = dir_ / "good.exr";
    pelt::bake::write_bake_file(source, directed_bake(5, 3, 4, 3));
    const fs::path edited = dir_ / "edited.exr";
    rewrite(source, edited, [&](int part, OIIO::ImageSpec& spec, std::vector<float>& pixels) {
        if (part == 2) {
            pixels[(size_t(1) * 5 + 4) * size_t(spec.nchannels) + size_t(spec.channelindex("direction.y"))] =
                1.5f;
        }
    });
    std::string message = error_of([&] { (void)pelt::bake::read_bake_file(edited); });
    EXPECT_NE(message.find("'" + edited.string() + "': part 2 (level.2), voxel (4, 1, 2) has hair direction"),
              std::string::npos)
        << message;
    rewrite(source, edited, [](int part, OIIO::ImageSpec& spec, std::vector<float>& pixels) {
        if (part == 3) {
            drop_channel(spec, pixels, "direction.x");
            drop_channel(spec, pixels, "direction.y");
        }
    });
    message = error_of([&] { (void)pelt::bake::read_bake_file(edited); });
    EXPECT_NE(message.find("part 3 has no hair direction channels (direction.x, direction.y) but part 0 has"),
              std::string::npos)
        << message;
}

} // namespace
