// The limits of docs/reliability.md "Limits and checks" as the library applies them: JSON depth and size
// (config files, --set values, a bake file's pelt:config), bake-file voxel values, environment-map sizes,
// and projections that overflow.
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <glm/glm.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/lighting.h"
#include "support/hostile_inputs.h"
#include "support/scratch_dir.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using pelt::bake::max_json_bytes;
using pelt::bake::max_json_depth;
using pelt::test::nested_json;

// The message of the pelt::Error that `action` throws; fails the test when it throws none.
std::string error_of(const std::function<void()>& action) {
    try {
        action();
    } catch (const pelt::Error& error) {
        return error.what();
    }
    ADD_FAILURE() << "expected a pelt::Error";
    return {};
}

void expect_contains(const std::string& text, const std::string& part) {
    EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

TEST(JsonLimits, DepthUpToTheLimitParses) {
    const json doc = pelt::bake::parse_json_input(nested_json(max_json_depth), "test");
    EXPECT_TRUE(doc.is_array());
    // Brackets inside strings (escaped quotes too) are text, not nesting.
    const std::string text = "{\"a\": \"" + std::string(1000, '[') + "\\\"" + std::string(1000, '{') + "\"}";
    EXPECT_TRUE(pelt::bake::parse_json_input(text, "test").is_object());
}

TEST(JsonLimits, DeeperIsRefusedWithTheLimit) {
    for (const size_t levels : {max_json_depth + 1, size_t(100000)}) {
        const std::string message =
            error_of([&] { (void)pelt::bake::parse_json_input(nested_json(levels), "'deep.json'"); });
        expect_contains(message, "'deep.json': JSON nested more than 64 levels deep at line 1, column 65");
        EXPECT_LT(message.size(), 200u);
    }
}

TEST(JsonLimits, LargerThanTheLimitIsRefused) {
    const std::string text = "[" + std::string(max_json_bytes, ' ') + "]";
    expect_contains(error_of([&] { (void)pelt::bake::parse_json_input(text, "big"); }),
                    "big: " + std::to_string(max_json_bytes + 2) + " bytes; the limit is " +
                        std::to_string(max_json_bytes));
}

TEST(JsonLimits, DeepConfigFileIsRefusedNamingIt) {
    const pelt::test::ScratchDir dir;
    const fs::path file = dir.write("deep.json", "{\"volume\": " + nested_json(100000) + "}");
    const std::string message = error_of([&] { (void)pelt::bake::load_config(file, {}); });
    expect_contains(message, "config: '" + file.string() + "': JSON nested more than 64 levels");
}

TEST(JsonLimits, DeepSetValueOrPathIsRefusedNamingTheKey) {
    const std::vector<std::string> value{"transfer.bands=" + nested_json(100000)};
    std::string message = error_of([&] { (void)pelt::bake::load_config({}, value); });
    expect_contains(message, "bad assignment 'transfer.bands=[[[");
    expect_contains(message, "the limit is 64 levels");
    EXPECT_LT(message.size(), 300u);
    // The path's parts are levels too: a.a.a... builds one object per part.
    std::string path = "transfer.bands";
    for (int i = 0; i < 100000; ++i) {
        path += ".a";
    }
    message = error_of([&] { (void)pelt::bake::load_config({}, std::vector<std::string>{path + "=1"}); });
    expect_contains(message, "a path of 100002 parts; the limit is 64 levels");
    // The path and the value together: 62 parts plus 3 levels of value is 65.
    std::string sum = "hair";
    for (int i = 0; i < 61; ++i) {
        sum += ".a";
    }
    message =
        error_of([&] { (void)pelt::bake::load_config({}, std::vector<std::string>{sum + "=[[[1]]]"}); });
    expect_contains(message, "nests more than 64 levels deep");
}

// A document built in code has no parse step to stop it: the error message's dump must stay bounded.
TEST(JsonLimits, ErrorOfADeepDocumentBuiltInCodeIsBounded) {
    json deep = 0;
    for (int i = 0; i < 100000; ++i) {
        json wrapper = json::array();
        wrapper.push_back(std::move(deep));
        deep = std::move(wrapper);
    }
    json doc = json::object();
    doc["volume"] = std::move(deep);
    const std::string message = error_of([&] { (void)pelt::bake::parse_config(doc); });
    expect_contains(message, "config: volume: expected an object, got [[[[[[[[[...]]]]]]]]");
}

TEST(JsonLimits, DeepPeltConfigAttributeIsRefused) {
    const pelt::test::ScratchDir dir;
    const fs::path file = dir / "deep.exr";
    pelt::test::write_bake_with_config(file, "{\"volume\": " + nested_json(100000) + "}");
    const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    expect_contains(message, ": pelt:config: JSON nested more than 64 levels deep");
    expect_contains(message, file.string());
}

TEST(BakeFileValues, NonFiniteOrNegativeDensityIsNamed) {
    const pelt::test::ScratchDir dir;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    for (const float density : {nan, inf, -1.0f}) {
        const fs::path file = dir / "bad.exr";
        pelt::test::write_bake_with_density(file, density);
        const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
        expect_contains(message, "part 1 (level.1), voxel (1, 2, 1) has density");
        expect_contains(message, "expected a finite value >= 0");
        expect_contains(message, file.string());
        EXPECT_THROW((void)pelt::bake::summarize_bake_file(file), pelt::Error);
    }
}

TEST(BakeFileValues, NonFiniteShIsNamed) {
    const pelt::test::ScratchDir dir;
    const fs::path file = dir / "bad.exr";
    const fs::path good = dir / "good.exr";
    pelt::bake::write_bake_file(good, pelt::test::blank_bake({4, 4, 2}, 2, 0.5f));
    pelt::test::edit_bake_file(good, file, 0, "sh.3", 0, std::numeric_limits<float>::infinity());
    const std::string message = error_of([&] { (void)pelt::bake::read_bake_file(file); });
    expect_contains(message, "part 0 (level.0), voxel (0, 0, 0) has ");
    expect_contains(message, "sh.3 inf; expected a finite value");
}

TEST(BakeFileValues, DensityVolumeLargerThanTheVolumeLimitIsRefused) {
    const pelt::test::ScratchDir dir;
    const fs::path file = dir / "wide.exr";
    auto output = OIIO::ImageOutput::create(file.string());
    ASSERT_TRUE(output);
    OIIO::ImageSpec spec(int(pelt::bake::max_volume_axis) + 1, 1, 1, OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"density"};
    ASSERT_TRUE(output->open(file.string(), spec)) << output->geterror();
    const std::vector<float> zeros(size_t(spec.width), 0.0f);
    ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, zeros.data())) << output->geterror();
    ASSERT_TRUE(output->close());
    expect_contains(
        error_of([&] { (void)pelt::bake::read_density_volume(file); }),
        "a density volume of 4097 x 1 x 1 voxels; the limit is 4096 an axis and 134217728 in all");
}

TEST(EnvironmentLimits, HugeHeaderIsRefusedBeforeAllocating) {
    const pelt::test::ScratchDir dir;
    const fs::path big = dir / "big.hdr";
    pelt::test::write_hdr(big, 40000, 20000, {{1, 2, 3, 128}});
    expect_contains(error_of([&] { (void)pelt::engine::load_environment(big); }),
                    "40000x20000 pixels; the limit is 16384x8192");
    // Near INT_MAX: 2 * height overflows an int; the check is in 64 bits.
    const fs::path wide = dir / "wide.hdr";
    pelt::test::write_hdr(wide, 2147483647, 1073741824, {{1, 2, 3, 128}});
    const std::string message = error_of([&] { (void)pelt::engine::load_environment(wide); });
    expect_contains(message, "environment map '" + wide.string() + "'");
}

TEST(EnvironmentLimits, HeaderLargerThanTheFileIsRefused) {
    const pelt::test::ScratchDir dir;
    const fs::path file = dir / "short.hdr";
    pelt::test::write_hdr(file, 16384, 8192, {{1, 2, 3, 128}});
    expect_contains(error_of([&] { (void)pelt::engine::load_environment(file); }),
                    "its header declares 16384x8192 pixels, but the file has only");
}

TEST(EnvironmentLimits, OverflowingProjectionIsRefusedNamingTheMap) {
    pelt::engine::EnvironmentMap map;
    map.width = 16;
    map.height = 8;
    map.pixels.assign(16 * 8, glm::vec3(3.4e38f));
    map.name = "bright.exr";
    expect_contains(error_of([&] { (void)pelt::engine::project_environment_cpu(map, 3); }),
                    "project_environment_cpu: 'bright.exr' projects to a non-finite SH coefficient 0");
}

TEST(EnvironmentLimits, RgbeExponent255LoadsButDoesNotProject) {
    const pelt::test::ScratchDir dir;
    const fs::path file = dir / "e255.hdr";
    pelt::test::write_hdr_exponent_255(file);
    const pelt::engine::EnvironmentMap map = pelt::engine::load_environment(file);
    ASSERT_EQ(map.width, 4u);
    EXPECT_TRUE(std::isfinite(map.pixels[0].r));
    EXPECT_GT(map.pixels[0].r, 1.0e38f);
    expect_contains(error_of([&] { (void)pelt::engine::project_environment_cpu(map, 2); }),
                    "'" + file.string() + "' projects to a non-finite SH coefficient");
}

} // namespace
