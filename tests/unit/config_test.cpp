#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "support/scratch_dir.h"

namespace {

using nlohmann::json;
using pelt::bake::BakeConfig;
using pelt::bake::CoatConfig;
namespace fs = std::filesystem;

// The message of the pelt::Error that parse_config throws; fails the test when it does not throw.
std::string parse_error(const json& doc) {
    try {
        (void)pelt::bake::parse_config(doc);
    } catch (const pelt::Error& error) {
        return error.what();
    } catch (const std::exception& error) {
        ADD_FAILURE() << "parse_config threw something other than pelt::Error: " << error.what();
        return {};
    }
    ADD_FAILURE() << "parse_config accepted " << doc.dump();
    return {};
}

std::string override_error(json doc, const std::string& assignment) {
    try {
        pelt::bake::apply_override(doc, assignment);
    } catch (const pelt::Error& error) {
        return error.what();
    }
    ADD_FAILURE() << "apply_override accepted '" << assignment << "'";
    return {};
}

void expect_same_coat(const CoatConfig& a, const CoatConfig& b) {
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.count, b.count);
    EXPECT_EQ(a.radius, b.radius);
    EXPECT_EQ(a.length, b.length);
    EXPECT_EQ(a.curl, b.curl);
}

void expect_same(const BakeConfig& a, const BakeConfig& b) {
    EXPECT_EQ(a.volume.size, b.volume.size);
    EXPECT_EQ(a.volume.tile, b.volume.tile);
    EXPECT_EQ(a.volume.height, b.volume.height);
    EXPECT_EQ(a.volume.planes, b.volume.planes);
    EXPECT_EQ(a.hair.seed, b.hair.seed);
    EXPECT_EQ(a.hair.tint.value_jitter, b.hair.tint.value_jitter);
    EXPECT_EQ(a.hair.tint.hue_jitter, b.hair.tint.hue_jitter);
    EXPECT_EQ(a.hair.tint.root_value, b.hair.tint.root_value);
    EXPECT_EQ(a.hair.tint.tip_value, b.hair.tint.tip_value);
    ASSERT_EQ(a.hair.coats.size(), b.hair.coats.size());
    for (size_t i = 0; i < a.hair.coats.size(); ++i) {
        expect_same_coat(a.hair.coats[i], b.hair.coats[i]);
    }
    EXPECT_EQ(a.transfer.bands, b.transfer.bands);
    EXPECT_EQ(a.transfer.directions, b.transfer.directions);
    EXPECT_EQ(a.transfer.sampling, b.transfer.sampling);
    EXPECT_EQ(a.transfer.seed, b.transfer.seed);
    EXPECT_EQ(a.transfer.extinction, b.transfer.extinction);
    EXPECT_EQ(a.transfer.below, b.transfer.below);
    EXPECT_EQ(a.transfer.min_transmittance, b.transfer.min_transmittance);
    EXPECT_EQ(a.transfer.max_distance, b.transfer.max_distance);
    EXPECT_EQ(a.zh.mode, b.zh.mode);
    EXPECT_EQ(a.zh.candidates, b.zh.candidates);
}

using pelt::test::ScratchDir;

TEST(Config, Defaults) {
    const BakeConfig config = pelt::bake::default_config();
    EXPECT_EQ(config.volume.size, (std::array<uint32_t, 3>{32, 32, 16}));
    EXPECT_EQ(config.volume.tile, 1.0f);
    EXPECT_EQ(config.volume.height, 0.5f);
    EXPECT_EQ(config.volume.planes, 4u);
    EXPECT_EQ(config.hair.seed, 1u);
    ASSERT_EQ(config.hair.coats.size(), 2u);
    const CoatConfig& under = config.hair.coats[0];
    EXPECT_EQ(under.name, "undercoat");
    EXPECT_EQ(under.count, 1500u);
    EXPECT_EQ(under.radius, (std::array<float, 2>{0.004f, 0.008f}));
    EXPECT_EQ(under.length, (std::array<float, 2>{0.15f, 0.25f}));
    EXPECT_EQ(under.curl, (std::array<float, 2>{0.0f, 0.03f}));
    const CoatConfig& over = config.hair.coats[1];
    EXPECT_EQ(over.name, "overcoat");
    EXPECT_EQ(over.count, 200u);
    EXPECT_EQ(over.radius, (std::array<float, 2>{0.010f, 0.020f}));
    EXPECT_EQ(over.length, (std::array<float, 2>{0.35f, 0.5f}));
    EXPECT_EQ(over.curl, (std::array<float, 2>{0.02f, 0.08f}));
    EXPECT_EQ(config.hair.tint.value_jitter, 0.15f);
    EXPECT_EQ(config.hair.tint.hue_jitter, 0.02f);
    EXPECT_EQ(config.hair.tint.root_value, 0.75f);
    EXPECT_EQ(config.hair.tint.tip_value, 1.1f);
    EXPECT_EQ(config.transfer.bands, 5u);
    EXPECT_EQ(config.transfer.directions, 512u);
    EXPECT_EQ(config.transfer.sampling, pelt::bake::Sampling::fibonacci);
    EXPECT_EQ(config.transfer.below, pelt::bake::Below::opaque);
    EXPECT_EQ(config.zh.mode, pelt::bake::ZhMode::refined);
    EXPECT_EQ(config.zh.candidates, 512u);
}

TEST(Config, EmptyJsonGivesDefaults) {
    expect_same(pelt::bake::parse_config(json::object()), pelt::bake::default_config());
}

TEST(Config, ToJsonHasEveryKey) {
    const json doc = pelt::bake::to_json(pelt::bake::default_config());
    EXPECT_EQ(doc["volume"]["size"], json::array({32, 32, 16}));
    EXPECT_EQ(doc["transfer"]["sampling"], "fibonacci");
    EXPECT_EQ(doc["transfer"]["below"], "opaque");
    EXPECT_EQ(doc["zh"]["mode"], "refined");
    EXPECT_EQ(doc["hair"]["coats"].size(), 2u);
    EXPECT_EQ(doc["hair"]["coats"][1]["name"], "overcoat");
    for (const char* key : {"tile", "height", "planes"}) {
        EXPECT_TRUE(doc["volume"].contains(key)) << key;
    }
    for (const char* key :
         {"bands", "directions", "seed", "extinction", "min_transmittance", "max_distance"}) {
        EXPECT_TRUE(doc["transfer"].contains(key)) << key;
    }
    EXPECT_TRUE(doc["zh"].contains("candidates"));
    EXPECT_TRUE(doc["hair"].contains("seed"));
    EXPECT_EQ(
        doc["hair"]["tint"],
        json::parse(R"({"value_jitter": 0.15, "hue_jitter": 0.02, "root_value": 0.75, "tip_value": 1.1})"));
    // Floats come out as their short decimal form, not as widened doubles.
    EXPECT_NE(doc.dump().find("0.004,"), std::string::npos) << doc.dump();
}

TEST(Config, RoundTripDefaults) {
    const BakeConfig config = pelt::bake::default_config();
    expect_same(pelt::bake::parse_config(pelt::bake::to_json(config)), config);
}

TEST(Config, RoundTripThroughText) {
    BakeConfig config = pelt::bake::default_config();
    config.volume.size = {7, 9, 3};
    config.volume.tile = 0.7f;
    config.volume.height = 0.3333333f;
    config.volume.planes = 64;
    config.hair.seed = 18446744073709551615ull;
    config.hair.coats[0].radius = {0.1f / 3.0f, 0.2f / 3.0f};
    config.hair.coats[1].length = {0.1f, 0.3333333f};
    config.hair.coats[1].curl = {1.0e-7f, 3.1415927f};
    config.hair.tint = {0.99999994f, 0.5f, 0.001f, 1000.0f};
    config.transfer.bands = 8;
    config.transfer.directions = 32768;
    config.transfer.sampling = pelt::bake::Sampling::random;
    config.transfer.seed = 0;
    config.transfer.extinction = 123.456789f;
    config.transfer.below = pelt::bake::Below::open;
    config.transfer.min_transmittance = 0.0f;
    config.transfer.max_distance = 1234.5678f;
    config.zh.mode = pelt::bake::ZhMode::paper;
    config.zh.candidates = 1;
    const std::string text = pelt::bake::to_json(config).dump();
    expect_same(pelt::bake::parse_config(json::parse(text)), config);
}

TEST(Config, RoundTripRandomFloats) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int trial = 0; trial < 200; ++trial) {
        BakeConfig config = pelt::bake::default_config();
        config.volume.tile = 0.5f + unit(rng);
        config.volume.height = 0.6f + unit(rng);
        config.transfer.extinction = 100.0f * unit(rng);
        config.transfer.min_transmittance = 0.9f * unit(rng);
        config.transfer.max_distance = 0.01f + 50.0f * unit(rng);
        for (CoatConfig& coat : config.hair.coats) {
            const float r = 0.2f * unit(rng);
            coat.radius = {r, r + 0.02f * unit(rng)};
            const float l = 0.01f + 0.3f * unit(rng);
            coat.length = {l, l + 0.2f * unit(rng)};
            coat.curl = {unit(rng), 1.0f + unit(rng)};
        }
        config.hair.tint = {0.99f * unit(rng), 0.5f * unit(rng), 0.01f + 3.0f * unit(rng), 0.01f + unit(rng)};
        expect_same(pelt::bake::parse_config(json::parse(pelt::bake::to_json(config).dump())), config);
    }
}

TEST(Config, PartialJsonKeepsOtherDefaults) {
    const BakeConfig config =
        pelt::bake::parse_config(json::parse(R"({"transfer": {"bands": 3}, "volume": {"size": [8, 4, 2]}})"));
    EXPECT_EQ(config.transfer.bands, 3u);
    EXPECT_EQ(config.volume.size, (std::array<uint32_t, 3>{8, 4, 2}));
    EXPECT_EQ(config.transfer.directions, 512u);
    EXPECT_EQ(config.hair.coats.size(), 2u);
}

TEST(Config, CoatsReplaceTheDefaultList) {
    const BakeConfig config = pelt::bake::parse_config(json::parse(R"({"hair": {"coats": [
        {"name": "only", "count": 10, "radius": [0.01, 0.02], "length": [0.1, 0.2]}]}})"));
    ASSERT_EQ(config.hair.coats.size(), 1u);
    EXPECT_EQ(config.hair.coats[0].name, "only");
    EXPECT_EQ(config.hair.coats[0].count, 10u);
    EXPECT_EQ(config.hair.coats[0].curl, (std::array<float, 2>{0.0f, 0.0f}));
}

TEST(Config, UnknownKeys) {
    EXPECT_NE(parse_error(json::parse(R"({"foo": 1})")).find("unknown key 'foo'"), std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"foo": 1}})")).find("unknown key 'transfer.foo'"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"hair": {"coats": [{"count": 1, "colour": 2}]}})"))
                  .find("unknown key 'hair.coats[0].colour'"),
              std::string::npos);
}

TEST(Config, WrongTypes) {
    const std::string for_string = parse_error(json::parse(R"({"transfer": {"bands": "5"}})"));
    EXPECT_NE(for_string.find("transfer.bands"), std::string::npos) << for_string;
    EXPECT_NE(for_string.find("\"5\""), std::string::npos) << for_string;
    EXPECT_NE(parse_error(json::parse(R"({"volume": 3})")).find("config: volume: expected an object"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"volume": {"tile": "wide"}})")).find("volume.tile"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"hair": {"coats": {"count": 1}}})")).find("hair.coats"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"hair": {"coats": [{"name": 3}]}})")).find("hair.coats[0].name"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"zh": {"candidates": true}})")).find("zh.candidates"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse("[1, 2]")).find("top level"), std::string::npos);
}

TEST(Config, NonIntegerForIntegerKey) {
    const std::string message = parse_error(json::parse(R"({"volume": {"planes": 2.5}})"));
    EXPECT_NE(message.find("volume.planes"), std::string::npos) << message;
    EXPECT_NE(message.find("integer"), std::string::npos) << message;
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"bands": 2.0}})")).find("transfer.bands"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"hair": {"seed": 1.5}})")).find("hair.seed"), std::string::npos);
}

TEST(Config, BandsOutOfRange) {
    EXPECT_EQ(parse_error(json::parse(R"({"transfer": {"bands": 9}})")),
              "config: transfer.bands: expected an integer in [1, 8], got 9");
    EXPECT_EQ(parse_error(json::parse(R"({"transfer": {"bands": 0}})")),
              "config: transfer.bands: expected an integer in [1, 8], got 0");
}

TEST(Config, NegativeValues) {
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"directions": -4}})")).find("transfer.directions"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"seed": -1}})")).find("transfer.seed"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"extinction": -1}})")).find("transfer.extinction"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"hair": {"coats": [{"count": -1}]}})")).find("hair.coats[0].count"),
              std::string::npos);
}

TEST(Config, VolumeSize) {
    for (const char* bad : {R"([0, 32, 16])", R"([32, -1, 16])", R"([32, 32])", R"([32, 32, 16, 1])",
                            R"([4097, 1, 1])", R"([4096, 4096, 16])", R"(32)", R"([32, 32, 16.0])"}) {
        const std::string message = parse_error(json{{"volume", {{"size", json::parse(bad)}}}});
        EXPECT_NE(message.find("config: volume.size: expected"), std::string::npos) << bad << ": " << message;
    }
    // The largest size needs a shorter max_distance to keep one ray within the shader loop budget, and no
    // direct-light map (the default's 32 x 32 directions a voxel are far beyond the map's texel limit).
    const BakeConfig config = pelt::bake::parse_config(json::parse(
        R"({"volume": {"size": [4096, 4096, 8]}, "transfer": {"max_distance": 4, "direct_map": 0}})"));
    EXPECT_EQ(config.volume.size[2], 8u);
    EXPECT_NE(
        parse_error(json::parse(R"({"volume": {"size": [4096, 4096, 8]}})")).find("transfer.max_distance"),
        std::string::npos);
}

TEST(Config, FloatRanges) {
    EXPECT_NE(parse_error(json::parse(R"({"volume": {"tile": 0}})")).find("volume.tile"), std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"volume": {"height": -0.5}})")).find("volume.height"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"volume": {"tile": 1e39}})")).find("volume.tile"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"min_transmittance": 1}})")).find("min_transmittance"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"max_distance": 0}})")).find("max_distance"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"max_distance": 2e6}})")).find("max_distance"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"volume": {"planes": 65}})")).find("volume.planes"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"zh": {"candidates": 0}})")).find("zh.candidates"),
              std::string::npos);
}

TEST(Config, RadiusAgainstTile) {
    const json doc = json::parse(R"({"hair": {"coats": [
        {"name": "a", "count": 1, "radius": [0.01, 0.02], "length": [0.1, 0.2]},
        {"name": "b", "count": 1, "radius": [0.2, 0.1], "length": [0.1, 0.2]}]}})");
    EXPECT_EQ(parse_error(doc), "config: hair.coats[1].radius: expected [min, max] with 0 <= min <= max <= "
                                "volume.tile / 2 = 0.5, got [0.2, 0.1]");
    // The default coats must fit a tile the user shrank: cross-field checks see the resolved values.
    const std::string shrunk = parse_error(json::parse(R"({"volume": {"tile": 0.01}})"));
    EXPECT_NE(shrunk.find("hair.coats[0].radius"), std::string::npos) << shrunk;
    EXPECT_NE(shrunk.find("= 0.005"), std::string::npos) << shrunk;
}

TEST(Config, LengthAgainstHeight) {
    const std::string message = parse_error(json::parse(R"({"volume": {"height": 0.4}})"));
    EXPECT_NE(message.find("hair.coats[1].length"), std::string::npos) << message;
    EXPECT_NE(message.find("volume.height = 0.4"), std::string::npos) << message;
    const std::string zero = parse_error(json::parse(R"({"hair": {"coats": [{"radius": [0, 0]}]}})"));
    EXPECT_NE(zero.find("hair.coats[0].length"), std::string::npos) << zero;
}

TEST(Config, CurlAndRanges) {
    EXPECT_NE(parse_error(json::parse(R"({"hair": {"coats": [{"length": [0.1, 0.2], "curl": [0.2, 0.1]}]}})"))
                  .find("hair.coats[0].curl"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"hair": {"coats": [{"length": [0.1, 0.2, 0.3]}]}})"))
                  .find("hair.coats[0].length"),
              std::string::npos);
}

TEST(Config, TotalHairs) {
    const std::string message = parse_error(json::parse(R"({"hair": {"coats": [
        {"count": 1000000, "length": [0.1, 0.2]}, {"count": 1, "length": [0.1, 0.2]}]}})"));
    EXPECT_NE(message.find("config: hair.coats: expected at most 1000000"), std::string::npos) << message;
    EXPECT_NE(
        parse_error(json::parse(R"({"hair": {"coats": [{"count": 1000001}]}})")).find("hair.coats[0].count"),
        std::string::npos);
}

TEST(Config, BadEnumStrings) {
    const std::string message = parse_error(json::parse(R"({"transfer": {"sampling": "sobol"}})"));
    EXPECT_EQ(message, "config: transfer.sampling: expected one of \"fibonacci\", \"random\", got \"sobol\"");
    EXPECT_NE(parse_error(json::parse(R"({"transfer": {"below": "closed"}})")).find("transfer.below"),
              std::string::npos);
    EXPECT_NE(parse_error(json::parse(R"({"zh": {"mode": 1}})")).find("zh.mode"), std::string::npos);
}

TEST(Config, HairTint) {
    const BakeConfig config = pelt::bake::parse_config(
        json::parse(R"({"hair": {"tint": {"value_jitter": 0, "root_value": 1, "tip_value": 1}}})"));
    EXPECT_EQ(config.hair.tint.value_jitter, 0.0f);
    EXPECT_EQ(config.hair.tint.hue_jitter, 0.02f); // the others keep their defaults
    EXPECT_EQ(config.hair.tint.root_value, 1.0f);
    EXPECT_EQ(config.hair.coats.size(), 2u);
    // The edges of the ranges are accepted.
    (void)pelt::bake::parse_config(json::parse(
        R"({"hair": {"tint": {"value_jitter": 0.999, "hue_jitter": 0.5, "root_value": 0.001, "tip_value": 1000}}})"));
    EXPECT_EQ(parse_error(json::parse(R"({"hair": {"tint": {"value_jitter": 1}}})")),
              "config: hair.tint.value_jitter: expected a number in [0, 1), got 1");
    EXPECT_EQ(parse_error(json::parse(R"({"hair": {"tint": {"value_jitter": -0.1}}})")),
              "config: hair.tint.value_jitter: expected a number in [0, 1), got -0.1");
    EXPECT_EQ(parse_error(json::parse(R"({"hair": {"tint": {"hue_jitter": 0.6}}})")),
              "config: hair.tint.hue_jitter: expected a number of turns in [0, 0.5], got 0.6");
    EXPECT_EQ(parse_error(json::parse(R"({"hair": {"tint": {"root_value": 0}}})")),
              "config: hair.tint.root_value: expected a number in [0.001, 1000], got 0");
    EXPECT_EQ(parse_error(json::parse(R"({"hair": {"tint": {"tip_value": 1001}}})")),
              "config: hair.tint.tip_value: expected a number in [0.001, 1000], got 1001");
    EXPECT_EQ(parse_error(json::parse(R"({"hair": {"tint": {"tip_value": "bright"}}})")),
              "config: hair.tint.tip_value: expected a number in [0.001, 1000], got \"bright\"");
    EXPECT_NE(
        parse_error(json::parse(R"({"hair": {"tint": {"saturation": 1}}})"))
            .find("unknown key 'hair.tint.saturation' (known keys: value_jitter, hue_jitter, root_value, "
                  "tip_value)"),
        std::string::npos);
    EXPECT_NE(
        parse_error(json::parse(R"({"hair": {"tint": 1}})")).find("config: hair.tint: expected an object"),
        std::string::npos);
    // --set reaches it without a config file.
    const std::vector<std::string> overrides{"hair.tint.hue_jitter=0.1"};
    EXPECT_EQ(pelt::bake::load_config({}, overrides).hair.tint.hue_jitter, 0.1f);
}

TEST(Override, Number) {
    json doc = json::object();
    pelt::bake::apply_override(doc, "transfer.bands=3");
    EXPECT_EQ(doc, json::parse(R"({"transfer": {"bands": 3}})"));
    pelt::bake::apply_override(doc, "transfer.extinction=1.5");
    EXPECT_EQ(doc["transfer"]["extinction"], 1.5);
    pelt::bake::apply_override(doc, "transfer.bands=4");
    EXPECT_EQ(doc["transfer"]["bands"], 4);
}

TEST(Override, StringFallback) {
    json doc = json::object();
    pelt::bake::apply_override(doc, "transfer.sampling=random");
    EXPECT_EQ(doc["transfer"]["sampling"], "random");
    pelt::bake::apply_override(doc, "hair.coats=oops");
    EXPECT_EQ(doc["hair"]["coats"], "oops");
    pelt::bake::apply_override(doc, "zh.mode=\"paper\"");
    EXPECT_EQ(doc["zh"]["mode"], "paper");
    pelt::bake::apply_override(doc, "a.b=x=y");
    EXPECT_EQ(doc["a"]["b"], "x=y");
}

TEST(Override, ArrayValue) {
    json doc = json::object();
    pelt::bake::apply_override(doc, "volume.size=[64,64,8]");
    EXPECT_EQ(doc["volume"]["size"], json::array({64, 64, 8}));
    EXPECT_EQ(pelt::bake::parse_config(doc).volume.size, (std::array<uint32_t, 3>{64, 64, 8}));
}

TEST(Override, ArrayIndex) {
    json doc = pelt::bake::to_json(pelt::bake::default_config());
    pelt::bake::apply_override(doc, "hair.coats.1.count=50");
    EXPECT_EQ(doc["hair"]["coats"][1]["count"], 50);
    pelt::bake::apply_override(doc, "volume.size.2=4");
    EXPECT_EQ(pelt::bake::parse_config(doc).volume.size[2], 4u);
    const std::string message = override_error(doc, "hair.coats.2.count=50");
    EXPECT_NE(message.find("hair.coats.2.count=50"), std::string::npos) << message;
    EXPECT_NE(message.find("out of range"), std::string::npos) << message;
    EXPECT_NE(override_error(doc, "hair.coats.first.count=1").find("not an index"), std::string::npos);
}

TEST(Override, BadAssignments) {
    const json doc = json::parse(R"({"volume": {"tile": 1}})");
    EXPECT_NE(override_error(doc, "transfer.bands").find("'transfer.bands'"), std::string::npos);
    EXPECT_NE(override_error(doc, "=3").find("'=3'"), std::string::npos);
    EXPECT_NE(override_error(doc, "a..b=3").find("'a..b=3'"), std::string::npos);
    const std::string crossing = override_error(doc, "volume.tile.x=2");
    EXPECT_NE(crossing.find("'volume.tile.x=2'"), std::string::npos) << crossing;
    EXPECT_NE(crossing.find("volume.tile"), std::string::npos) << crossing;
}

TEST(LoadConfig, NoFile) {
    expect_same(pelt::bake::load_config({}, {}), pelt::bake::default_config());
    const std::vector<std::string> overrides{"transfer.bands=2", "hair.coats.1.count=50", "zh.mode=paper"};
    const BakeConfig config = pelt::bake::load_config({}, overrides);
    EXPECT_EQ(config.transfer.bands, 2u);
    ASSERT_EQ(config.hair.coats.size(), 2u);
    EXPECT_EQ(config.hair.coats[1].count, 50u);
    EXPECT_EQ(config.hair.coats[0].count, 1500u);
    EXPECT_EQ(config.zh.mode, pelt::bake::ZhMode::paper);
}

TEST(LoadConfig, FileThenOverridesInOrder) {
    const ScratchDir dir;
    const fs::path file = dir.path() / "bake.json";
    std::ofstream(file) << R"({"transfer": {"bands": 3, "directions": 64}})";
    const std::vector<std::string> overrides{"transfer.bands=6", "transfer.bands=7"};
    const BakeConfig config = pelt::bake::load_config(file, overrides);
    EXPECT_EQ(config.transfer.bands, 7u);
    EXPECT_EQ(config.transfer.directions, 64u);
}

TEST(LoadConfig, MissingFile) {
    const ScratchDir dir;
    const fs::path file = dir.path() / "absent.json";
    try {
        (void)pelt::bake::load_config(file, {});
        FAIL() << "no error";
    } catch (const pelt::Error& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find("cannot read '" + file.string() + "'"), std::string::npos) << message;
    }
}

TEST(LoadConfig, Directory) {
    const ScratchDir dir;
    EXPECT_THROW((void)pelt::bake::load_config(dir.path(), {}), pelt::Error);
}

TEST(LoadConfig, BrokenJson) {
    const ScratchDir dir;
    const fs::path file = dir.path() / "broken.json";
    std::ofstream(file) << "{\n  \"transfer\": {\n    \"bands\": 3,\n  }\n}\n";
    try {
        (void)pelt::bake::load_config(file, {});
        FAIL() << "no error";
    } catch (const pelt::Error& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find("'" + file.string() + "'"), std::string::npos) << message;
        EXPECT_NE(message.find("invalid JSON at line 4, column 3"), std::string::npos) << message;
        EXPECT_EQ(message.find("json.exception"), std::string::npos) << message;
    }
}

TEST(LoadConfig, SchemaErrorAfterOverride) {
    const std::vector<std::string> overrides{"transfer.bands=9"};
    EXPECT_THROW((void)pelt::bake::load_config({}, overrides), pelt::Error);
}

} // namespace
