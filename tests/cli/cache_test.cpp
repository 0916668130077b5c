// The bake cache end to end (docs/bake.md "Bake cache"): `pelt bake --cache DIR` misses, then hits with
// the same bytes and without a Vulkan device; a damaged entry is reported, rebuilt and never used; `pelt
// render` keeps its default fur in $PELT_CACHE_DIR.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pelt/bake/bake_file.h"
#include "pelt/bake/cache.h"
#include "pelt/bake/config.h"
#include "support/cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using pelt::bake::Backend;
using pelt::test::Args;
using pelt::test::cat;
using pelt::test::contains;
using pelt::test::Outcome;
using pelt::test::read_text;

const std::vector<std::string> small_overrides{"volume.size=[8,8,4]", "transfer.directions=32",
                                               "zh.candidates=32"};

Args small() {
    Args args;
    for (const std::string& assignment : small_overrides) {
        args.insert(args.end(), {"--set", assignment});
    }
    return args;
}

json timings_of(const Outcome& run) {
    try {
        return json::parse(run.out);
    } catch (const json::exception& error) {
        ADD_FAILURE() << "stdout is not JSON (" << error.what() << "):\n" << run.out;
        return json::object();
    }
}

void expect_same_bake(const fs::path& actual, const fs::path& expected) {
    const pelt::bake::BakeResult a = pelt::bake::read_bake_file(actual);
    const pelt::bake::BakeResult b = pelt::bake::read_bake_file(expected);
    EXPECT_EQ(pelt::bake::to_json(a.config), pelt::bake::to_json(b.config));
    EXPECT_EQ(a.density, b.density);
    EXPECT_EQ(a.sh, b.sh);
    EXPECT_EQ(a.lobes, b.lobes);
}

class CacheCli : public pelt::test::CliTest {
protected:
    // The key the CLI must use for the small config: the documented one, computed by the library.
    std::string small_key(Backend backend) const {
        return pelt::bake::bake_key(pelt::bake::load_config("", small_overrides), backend);
    }

    Outcome bake(const std::string& backend, const std::string& output, const Args& extra = {}) {
        return pelt(cat({{"bake", "--backend", backend},
                         small(),
                         extra,
                         {"--cache", "cache", "--timings", "-o", output}}));
    }
};

TEST_F(CacheCli, MissThenHitWritesTheSameBytes) {
    const Outcome miss = bake("gpu", "first.exr");
    ASSERT_EQ(miss.status, 0) << miss.err;
    EXPECT_EQ(miss.err, "");
    const json first = timings_of(miss);
    EXPECT_EQ(first.value("cache", ""), "miss") << miss.out;
    EXPECT_TRUE(first["stages"].contains("transfer")) << miss.out;

    const std::string key = small_key(Backend::gpu);
    const fs::path entry = dir_ / "cache" / (key + ".exr");
    ASSERT_TRUE(fs::is_regular_file(entry));
    EXPECT_EQ(read_text(entry), read_text(dir_ / "first.exr"));
    EXPECT_EQ(read_text(dir_ / "cache" / (key + ".sha256")),
              pelt::sha256_hex(read_text(entry)) + "  " + key + ".exr\n");

    const Outcome hit = bake("gpu", "second.exr");
    ASSERT_EQ(hit.status, 0) << hit.err;
    EXPECT_EQ(hit.err, "");
    const json second = timings_of(hit);
    EXPECT_EQ(second.value("cache", ""), "hit") << hit.out;
    EXPECT_EQ(second["backend"], "gpu");
    EXPECT_EQ(second["stages"], json::object()) << hit.out;
    EXPECT_EQ(read_text(dir_ / "second.exr"), read_text(dir_ / "first.exr"));

    // The other backend's results are not bit-identical, so it has an entry of its own.
    const Outcome cpu = bake("cpu", "cpu.exr");
    ASSERT_EQ(cpu.status, 0) << cpu.err;
    EXPECT_EQ(timings_of(cpu).value("cache", ""), "miss") << cpu.out;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "cache" / (small_key(Backend::cpu) + ".exr")));
    EXPECT_EQ(timings_of(bake("cpu", "cpu2.exr")).value("cache", ""), "hit");
    // Another config is another entry.
    EXPECT_EQ(timings_of(bake("gpu", "other.exr", {"--set", "hair.seed=5"})).value("cache", ""), "miss");

    // Without --cache the document has no "cache" field.
    const Outcome plain =
        pelt(cat({{"bake", "--backend", "cpu"}, small(), {"--timings", "-o", "plain.exr"}}));
    ASSERT_EQ(plain.status, 0) << plain.err;
    EXPECT_FALSE(timings_of(plain).contains("cache")) << plain.out;
}

// PELT_DEVICE names no device, so creating the Vulkan context fails: the miss cannot run, the hit does.
TEST_F(CacheCli, AHitCreatesNoVulkanContext) {
    ASSERT_EQ(bake("gpu", "first.exr").status, 0);
    env_["PELT_DEVICE"] = "no-such-device";
    const Outcome hit = bake("gpu", "second.exr");
    ASSERT_EQ(hit.status, 0) << hit.err;
    EXPECT_EQ(timings_of(hit).value("cache", ""), "hit") << hit.out;
    EXPECT_EQ(read_text(dir_ / "second.exr"), read_text(dir_ / "first.exr"));

    const Outcome miss = bake("gpu", "third.exr", {"--set", "hair.seed=5"});
    EXPECT_EQ(miss.status, 1) << miss.out;
    EXPECT_TRUE(contains(miss.err, "no-such-device")) << miss.err;
    EXPECT_FALSE(fs::exists(dir_ / "third.exr"));
}

TEST_F(CacheCli, ACorruptEntryIsRebuiltNotUsed) {
    ASSERT_EQ(bake("gpu", "first.exr").status, 0);
    const fs::path entry = dir_ / "cache" / (small_key(Backend::gpu) + ".exr");
    std::string bytes = read_text(entry);
    ASSERT_GT(bytes.size(), 2000u);
    bytes[bytes.size() / 2] = char(bytes[bytes.size() / 2] ^ 0x10);
    std::ofstream(entry, std::ios::binary | std::ios::trunc) << bytes;

    const Outcome rebuilt = bake("gpu", "second.exr");
    ASSERT_EQ(rebuilt.status, 0) << rebuilt.err;
    EXPECT_EQ(timings_of(rebuilt).value("cache", ""), "miss") << rebuilt.out;
    EXPECT_TRUE(contains(rebuilt.err, "warning")) << rebuilt.err;
    EXPECT_TRUE(contains(rebuilt.err, "'" + fs::relative(entry, dir_).string() + "'")) << rebuilt.err;
    EXPECT_EQ(std::count(rebuilt.err.begin(), rebuilt.err.end(), '\n'), 1) << rebuilt.err;
    EXPECT_NE(read_text(dir_ / "second.exr"), bytes);
    // A fresh bake's values (the bytes differ in the file's write time, capDate).
    expect_same_bake(dir_ / "second.exr", dir_ / "first.exr");

    // Repaired: the entry holds the new output and the next run hits it.
    EXPECT_EQ(read_text(entry), read_text(dir_ / "second.exr"));
    const Outcome hit = bake("gpu", "third.exr");
    EXPECT_EQ(timings_of(hit).value("cache", ""), "hit") << hit.out;
    EXPECT_EQ(hit.err, "");
    EXPECT_EQ(read_text(dir_ / "third.exr"), read_text(dir_ / "second.exr"));

    // A missing digest is a damaged entry too.
    fs::remove(dir_ / "cache" / (small_key(Backend::gpu) + ".sha256"));
    const Outcome undigested = bake("gpu", "fourth.exr");
    EXPECT_EQ(timings_of(undigested).value("cache", ""), "miss") << undigested.out;
    EXPECT_TRUE(contains(undigested.err, "digest")) << undigested.err;
}

// The key holds the volume's densities, not its file name.
TEST_F(CacheCli, VolumeBakesKeyOnTheDensities) {
    ASSERT_EQ(pelt(cat({{"bake", "--backend", "cpu"}, small(), {"-o", "v1.exr"}})).status, 0);
    fs::copy_file(dir_ / "v1.exr", dir_ / "v2.exr");
    const Outcome miss = pelt(
        {"bake", "--backend", "cpu", "--volume", "v1.exr", "--cache", "cache", "--timings", "-o", "a.exr"});
    ASSERT_EQ(miss.status, 0) << miss.err;
    EXPECT_EQ(timings_of(miss).value("cache", ""), "miss");
    const Outcome hit = pelt(
        {"bake", "--backend", "cpu", "--volume", "v2.exr", "--cache", "cache", "--timings", "-o", "b.exr"});
    ASSERT_EQ(hit.status, 0) << hit.err;
    EXPECT_EQ(timings_of(hit).value("cache", ""), "hit");
    EXPECT_EQ(read_text(dir_ / "b.exr"), read_text(dir_ / "a.exr"));
}

TEST_F(CacheCli, ACacheThatIsAFileIsAnError) {
    std::ofstream(dir_ / "cache") << "not a directory";
    const Outcome run = bake("cpu", "out.exr");
    EXPECT_EQ(run.status, 1);
    EXPECT_TRUE(contains(run.err, "cache")) << run.err;
    EXPECT_TRUE(contains(run.err, "not a directory")) << run.err;
    EXPECT_EQ(run.out, "");
    EXPECT_FALSE(fs::exists(dir_ / "out.exr"));

    const Outcome nested =
        pelt(cat({{"bake", "--backend", "cpu"}, small(), {"--cache", "new/cache", "-o", "x.exr"}}));
    ASSERT_EQ(nested.status, 0) << nested.err;
    EXPECT_TRUE(fs::is_directory(dir_ / "new" / "cache"));
}

class RenderCacheCli : public pelt::test::CliTest {
protected:
    Outcome render(const std::string& output, const Args& extra = {}) {
        return pelt(cat({{"render", "--size", "48x32", "--shells", "2", "--frames", "1", "--timings"},
                         extra,
                         {"-o", output}}));
    }

    // The default config bent as `pelt render` bakes it for the torus (docs/bake.md "Curvature"), with the
    // curvature its --timings reported.
    fs::path entry(float curvature) const {
        pelt::bake::BakeConfig config = pelt::bake::default_config();
        config.transfer.curvature = curvature;
        return dir_ / "cache" / (pelt::bake::bake_key(config, Backend::gpu) + ".exr");
    }
};

TEST_F(RenderCacheCli, TheDefaultFurIsBakedOnceAndReused) {
    env_["PELT_CACHE_DIR"] = (dir_ / "cache").string();
    const Outcome miss = render("first.png");
    ASSERT_EQ(miss.status, 0) << miss.err;
    EXPECT_EQ(miss.err, "");
    EXPECT_EQ(timings_of(miss).value("cache", ""), "miss") << miss.out;
    // Two bends (docs/rendering.md "Bends"): the fur length (5% of the bounding sphere's radius, 0.101) times
    // the torus's mean curvature at its inner equator, (1 / r - 1 / (R - r)) / 2, and at its outer one,
    // (1 / r + 1 / (R + r)) / 2, to the quantiles' 1% of the area; one cache entry each.
    const nlohmann::json bends = timings_of(miss).value("fur_bends", nlohmann::json::array());
    ASSERT_EQ(bends.size(), 2u) << miss.out;
    EXPECT_NEAR(bends[0].get<float>(), 0.101f * 0.5f * (1.0f / 0.4f - 1.0f / 0.6f), 0.003f) << miss.out;
    EXPECT_NEAR(bends[1].get<float>(), 0.101f * 0.5f * (1.0f / 0.4f + 1.0f / 1.4f), 0.003f) << miss.out;
    std::vector<fs::file_time_type> written;
    for (const nlohmann::json& curvature : bends) {
        ASSERT_TRUE(fs::is_regular_file(entry(curvature.get<float>()))) << curvature;
        written.push_back(fs::last_write_time(entry(curvature.get<float>())));
    }

    const Outcome hit = render("second.png");
    ASSERT_EQ(hit.status, 0) << hit.err;
    EXPECT_EQ(hit.err, "");
    EXPECT_EQ(timings_of(hit).value("cache", ""), "hit") << hit.out;
    for (size_t b = 0; b < bends.size(); ++b) {
        EXPECT_EQ(fs::last_write_time(entry(bends[b].get<float>())), written[b]);
    }
    // The cached fur holds the bake's exact values, so the image is the same.
    EXPECT_EQ(read_text(dir_ / "second.png"), read_text(dir_ / "first.png"));

    // --no-cache neither reads nor writes it.
    fs::remove_all(dir_ / "cache");
    const Outcome uncached = render("third.png", {"--no-cache"});
    ASSERT_EQ(uncached.status, 0) << uncached.err;
    EXPECT_FALSE(timings_of(uncached).contains("cache")) << uncached.out;
    EXPECT_FALSE(fs::exists(dir_ / "cache"));
    EXPECT_EQ(read_text(dir_ / "third.png"), read_text(dir_ / "first.png"));
}

// An unusable cache costs the render its reuse, not its image.
TEST_F(RenderCacheCli, AnUnusableCacheIsSkippedWithANote) {
    std::ofstream(dir_ / "blocked") << "a file";
    env_["PELT_CACHE_DIR"] = (dir_ / "blocked").string();
    const Outcome run = render("out.png");
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(fs::is_regular_file(dir_ / "out.png"));
    EXPECT_FALSE(timings_of(run).contains("cache")) << run.out;
    EXPECT_TRUE(contains(run.err, "blocked")) << run.err;
    EXPECT_TRUE(contains(run.err, "note")) << run.err;
}

} // namespace
