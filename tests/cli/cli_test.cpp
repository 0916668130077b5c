// End-to-end tests of the `pelt` command line: each runs the real binary (PELT_CLI) as a child process in
// a fresh directory and checks its exit status, its stdout and stderr, and what it left on disk.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "support/cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using pelt::bake::BakeResult;
using pelt::test::Args;
using pelt::test::cat;
using pelt::test::contains;
using pelt::test::Outcome;
using pelt::test::read_text;

// The exit statuses of samples/cli/main.cpp.
constexpr int exit_error = 1;
constexpr int exit_usage = 2;

// A bake this small takes well under a second even on a software Vulkan device, so the suite stays fast
// on a shared 2-core machine.
Args small() {
    return {"--set", "volume.size=[8,8,4]", "--set", "transfer.directions=32", "--set", "zh.candidates=32"};
}

void write_text(const fs::path& path, const std::string& text) {
    std::ofstream stream(path, std::ios::binary);
    stream << text;
}

// A plain EXR with `parts` parts of 4 x 4 pixels; `names` are its channels, `value(c, k, i)` the value of
// channel c at pixel i of part k.
void write_exr(const fs::path& path, int parts, const std::vector<std::string>& names,
               const std::function<float(size_t, int, size_t)>& value) {
    constexpr int side = 4;
    auto output = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(output) << OIIO::geterror();
    std::vector<OIIO::ImageSpec> specs;
    for (int k = 0; k < parts; ++k) {
        OIIO::ImageSpec spec(side, side, int(names.size()), OIIO::TypeDesc::FLOAT);
        spec.channelnames = names;
        spec.attribute("name", "part" + std::to_string(k));
        specs.push_back(spec);
    }
    ASSERT_TRUE(output->open(path.string(), parts, specs.data())) << output->geterror();
    for (int k = 0; k < parts; ++k) {
        if (k > 0) {
            ASSERT_TRUE(output->open(path.string(), specs[size_t(k)], OIIO::ImageOutput::AppendSubimage))
                << output->geterror();
        }
        std::vector<float> pixels;
        for (size_t i = 0; i < size_t(side * side); ++i) {
            for (size_t c = 0; c < names.size(); ++c) {
                pixels.push_back(value(c, k, i));
            }
        }
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << output->geterror();
    }
    ASSERT_TRUE(output->close()) << output->geterror();
}

// sqrt(sum (a - b)^2 / sum b^2): a scale-free distance. Against an all-zero reference it falls back to the
// absolute RMS, so that a zero reference cannot hide a non-zero result.
double relative_rms(const std::vector<float>& actual, const std::vector<float>& expected) {
    EXPECT_EQ(actual.size(), expected.size());
    double diff = 0.0;
    double norm = 0.0;
    for (size_t i = 0; i < std::min(actual.size(), expected.size()); ++i) {
        diff += (double(actual[i]) - expected[i]) * (double(actual[i]) - expected[i]);
        norm += double(expected[i]) * expected[i];
    }
    const size_t count = std::max<size_t>(expected.size(), 1);
    return norm > 0.0 ? std::sqrt(diff / norm) : std::sqrt(diff / double(count));
}

class Cli : public pelt::test::CliTest {
protected:
    // A failing command must change nothing on disk: no output, no temporary, no directory created.
    void expect_failure(const Args& args, int status, const std::vector<std::string>& culprits) {
        const std::set<std::string> before = listing();
        const Outcome run = pelt(args);
        EXPECT_EQ(run.status, status) << "stderr:\n" << run.err;
        for (const std::string& culprit : culprits) {
            EXPECT_TRUE(contains(run.err, culprit)) << "stderr does not name '" << culprit << "':\n"
                                                    << run.err;
        }
        // Errors go to stderr only: a script reading --timings JSON from stdout must not get half a line.
        EXPECT_EQ(run.out, "");
        EXPECT_EQ(listing(), before);
    }

    // A successful bake: exit 0, nothing from the validation layer, and exactly the output added.
    Outcome expect_bake(const Args& args, const std::string& output) {
        const std::set<std::string> before = listing();
        Outcome run = pelt(cat({{"bake"}, args, {"-o", output}}));
        EXPECT_EQ(run.status, 0) << "stderr:\n" << run.err;
        // Validation messages are printed as "pelt: ..." lines; on success the CLI prints nothing else.
        EXPECT_FALSE(contains(run.err, "pelt:")) << run.err;
        std::set<std::string> expected = before;
        expected.insert(output);
        EXPECT_EQ(listing(), expected);
        return run;
    }

    BakeResult read(const std::string& name) { return pelt::bake::read_bake_file(dir_ / name); }
};

// The --timings document: one JSON object on one line, with every stage that ran.
json parse_timings(const std::string& out) {
    EXPECT_FALSE(out.empty());
    EXPECT_EQ(out.find('\n'), out.size() - 1) << "expected exactly one line:\n" << out;
    try {
        return json::parse(out);
    } catch (const json::exception& error) {
        ADD_FAILURE() << "stdout is not JSON (" << error.what() << "):\n" << out;
        return json::object();
    }
}

void expect_stage(const json& stages, const std::string& name, bool gpu_time) {
    SCOPED_TRACE("stage " + name);
    ASSERT_TRUE(stages.contains(name)) << stages.dump();
    const json& stage = stages[name];
    ASSERT_TRUE(stage.is_object());
    ASSERT_TRUE(stage.contains("wall_ms") && stage["wall_ms"].is_number()) << stage.dump();
    EXPECT_GE(stage["wall_ms"].get<double>(), 0.0);
    if (gpu_time) {
        ASSERT_TRUE(stage.contains("gpu_ms") && stage["gpu_ms"].is_number()) << stage.dump();
        EXPECT_GE(stage["gpu_ms"].get<double>(), 0.0);
    } else {
        EXPECT_FALSE(stage.contains("gpu_ms")) << stage.dump();
    }
}

TEST_F(Cli, GpuBakeWithTimingsThenInfo) {
    const Outcome run = expect_bake(cat({{"--validate", "--timings"}, small()}), "out.exr");
    const json timings = parse_timings(run.out);
    ASSERT_TRUE(timings.is_object());
    ASSERT_TRUE(timings.contains("device"));
    EXPECT_TRUE(timings["device"].is_string());
    EXPECT_EQ(timings.value("backend", ""), "gpu");
    ASSERT_TRUE(timings.contains("stages"));
    for (const char* stage : {"voxelize", "transfer", "zh_fit"}) {
        expect_stage(timings["stages"], stage, true);
    }

    const Outcome info = pelt({"info", "out.exr"});
    EXPECT_EQ(info.status, 0) << info.err;
    EXPECT_TRUE(contains(info.out, "8 x 8 x 4")) << info.out;
    EXPECT_EQ(info.err, "");
}

TEST_F(Cli, CpuBakeHasNoGpuTimes) {
    const Outcome run = expect_bake(cat({{"--backend", "cpu", "--timings"}, small()}), "out.exr");
    const json timings = parse_timings(run.out);
    ASSERT_TRUE(timings.is_object());
    EXPECT_TRUE(timings.contains("device") && timings["device"].is_string()) << timings.dump();
    EXPECT_EQ(timings.value("backend", ""), "cpu");
    ASSERT_TRUE(timings.contains("stages"));
    for (const char* stage : {"voxelize", "transfer", "zh_fit"}) {
        expect_stage(timings["stages"], stage, false);
    }
}

// Without --timings stdout stays empty, so that the CLI composes in scripts.
TEST_F(Cli, BakeWithoutTimingsPrintsNothing) {
    const Outcome run = expect_bake(cat({{"--backend", "cpu"}, small()}), "out.exr");
    EXPECT_EQ(run.out, "");
    EXPECT_EQ(run.err, "");
}

// 4 x 4 x 4 puts about a thousand hairs in each voxel column: the heavy per-voxel loop that a software
// Vulkan device cut short (llvmpipe stops any invocation after 65535 loop iterations in all).
TEST_F(Cli, BackendsAgreeOnDensity) {
    for (const std::string size : {"8,8,4", "4,4,4"}) {
        SCOPED_TRACE("volume.size=[" + size + "]");
        const Args sets = cat({small(), {"--set", "volume.size=[" + size + "]"}});
        const std::string gpu_file = "gpu-" + size + ".exr";
        const std::string cpu_file = "cpu-" + size + ".exr";
        expect_bake(cat({{"--validate"}, sets}), gpu_file);
        expect_bake(cat({{"--backend", "cpu"}, sets}), cpu_file);
        const BakeResult gpu = read(gpu_file);
        const BakeResult cpu = read(cpu_file);
        EXPECT_EQ(gpu.config.volume.size, cpu.config.volume.size);
        ASSERT_EQ(gpu.density.size(), gpu.config.voxel_count());
        EXPECT_LE(relative_rms(gpu.density, cpu.density), 1e-5);
        // The default fur must put some hair in the tile, or the comparison above proves nothing.
        EXPECT_GT(*std::max_element(cpu.density.begin(), cpu.density.end()), 0.0f);
    }
}

// The CLI's config plumbing is the same for both backends, so these bakes use the faster CPU twin.
TEST_F(Cli, ConfigFileThenSetOverrides) {
    // The file's directions must lose to the later --set in small().
    write_text(dir_ / "fur.json", R"({"transfer": {"bands": 3, "directions": 64}})");
    expect_bake(cat({{"fur.json", "--backend", "cpu"}, small()}), "out.exr");
    const BakeResult bake = read("out.exr");
    EXPECT_EQ(bake.config.transfer.bands, 3u);
    EXPECT_EQ(bake.config.transfer.directions, 32u);
    EXPECT_EQ(bake.sh.size(), bake.config.voxel_count() * 9);
}

TEST_F(Cli, SetIndexesIntoTheDefaultCoats) {
    expect_bake(cat({{"--backend", "cpu"}, small(), {"--set", "hair.coats.1.count=7"}}), "out.exr");
    const pelt::bake::BakeConfig config = read("out.exr").config;
    const pelt::bake::BakeConfig defaults = pelt::bake::default_config();
    ASSERT_EQ(config.hair.coats.size(), defaults.hair.coats.size());
    EXPECT_EQ(config.hair.coats[1].count, 7u);
    // Only the one key changed: the rest of coat 1 and all of coat 0 keep their defaults.
    EXPECT_EQ(config.hair.coats[1].name, defaults.hair.coats[1].name);
    EXPECT_EQ(config.hair.coats[1].radius, defaults.hair.coats[1].radius);
    EXPECT_EQ(config.hair.coats[0].count, defaults.hair.coats[0].count);
}

TEST_F(Cli, SetEqualsFormIsAccepted) {
    expect_bake(cat({{"--backend", "cpu"}, small(), {"--set=transfer.bands=2"}}), "out.exr");
    EXPECT_EQ(read("out.exr").config.transfer.bands, 2u);
}

TEST_F(Cli, VolumeRebakesTheSameDensity) {
    expect_bake(cat({{"--validate"}, small()}), "first.exr");
    // The volume's own size must win over a volume.size given on the command line.
    const Outcome run = expect_bake(cat({{"--validate", "--timings", "--volume", "first.exr"},
                                         small(),
                                         {"--set", "volume.size=[2,2,2]"}}),
                                    "second.exr");
    // No voxelize stage ran, so none is timed.
    const json timings = parse_timings(run.out);
    ASSERT_TRUE(timings.contains("stages"));
    EXPECT_FALSE(timings["stages"].contains("voxelize")) << timings.dump();
    expect_stage(timings["stages"], "transfer", true);
    expect_stage(timings["stages"], "zh_fit", true);

    const BakeResult first = read("first.exr");
    const BakeResult second = read("second.exr");
    EXPECT_EQ(second.config.volume.size, first.config.volume.size);
    // The file stores float32, so the density comes back bit for bit.
    EXPECT_EQ(second.density, first.density);
    EXPECT_LE(relative_rms(second.sh, first.sh), 1e-5);
}

// A user's volume: any EXR with a 'density' channel per part, other channels ignored. 'density' is not
// the first channel here, so a reader that took channel 0 would read R.
TEST_F(Cli, VolumeFromAPlainExr) {
    const auto value = [](size_t c, int k, size_t i) {
        return c == 0 ? 9.0f : 0.25f * float(k) + 0.01f * float(i);
    };
    write_exr(dir_ / "user.exr", 2, {"R", "density"}, value);
    ASSERT_FALSE(HasFatalFailure());
    expect_bake(cat({{"--validate", "--volume", "user.exr"}, small()}), "out.exr");
    const BakeResult bake = read("out.exr");
    EXPECT_EQ(bake.config.volume.size, (std::array<uint32_t, 3>{4, 4, 2}));
    ASSERT_EQ(bake.density.size(), 4u * 4u * 2u);
    for (size_t v = 0; v < bake.density.size(); ++v) {
        EXPECT_EQ(bake.density[v], value(1, int(v / 16), v % 16)) << "voxel " << v;
    }
}

// One bad invocation: the arguments after `pelt`, the exit status, what stderr must name, and the files
// to create first.
struct BadCase {
    std::string name;
    Args args;
    int status;
    std::vector<std::string> culprits;
    std::function<void(const fs::path&)> prepare;
};

void PrintTo(const BadCase& bad, std::ostream* os) {
    *os << bad.name;
}

std::vector<BadCase> bad_cases() {
    const auto bake = [](Args args) {
        return cat({{"bake", "--backend", "cpu"}, small(), args, {"-o", "out.exr"}});
    };
    const auto set = [&](const std::string& assignment) { return bake({"--set", assignment}); };
    const auto no_density = [](const fs::path& dir) {
        write_exr(dir / "rgb.exr", 1, {"R", "G", "B"}, [](size_t, int, size_t) { return 0.5f; });
    };
    // One bad voxel, (1, 2, 1), in an otherwise valid two-level volume.
    const auto bad_voxel = [](float bad) {
        return [bad](const fs::path& dir) {
            write_exr(dir / "bad.exr", 2, {"density"},
                      [bad](size_t, int k, size_t i) { return k == 1 && i == 2 * 4 + 1 ? bad : 0.1f; });
        };
    };
    return {
        {"BrokenJsonFile",
         bake({"broken.json"}),
         exit_error,
         {"broken.json", "line 3"},
         [](const fs::path& dir) {
             write_text(dir / "broken.json", "{\n  \"transfer\": {\n    \"bands\": 3,,\n");
         }},
        {"MissingConfigFile", bake({"nowhere/fur.json"}), exit_error, {"nowhere/fur.json"}, {}},
        {"UnknownKey", set("transfer.foo=1"), exit_error, {"transfer.foo"}, {}},
        {"UnknownKeyInFile",
         bake({"typo.json"}),
         exit_error,
         {"zh.candidate"},
         [](const fs::path& dir) { write_text(dir / "typo.json", R"({"zh": {"candidate": 8}})"); }},
        {"ZeroSize", set("volume.size=[0,8,4]"), exit_error, {"volume.size"}, {}},
        {"NegativeSize", set("volume.size=[-1,8,4]"), exit_error, {"volume.size"}, {}},
        {"TwoAxisSize", set("volume.size=[8,8]"), exit_error, {"volume.size"}, {}},
        {"ZeroBands", set("transfer.bands=0"), exit_error, {"transfer.bands"}, {}},
        {"NineBands", set("transfer.bands=9"), exit_error, {"transfer.bands"}, {}},
        {"NegativeDirections", set("transfer.directions=-5"), exit_error, {"transfer.directions"}, {}},
        {"FractionalDirections", set("transfer.directions=1.5"), exit_error, {"transfer.directions"}, {}},
        {"CoatIndexOutOfRange", set("hair.coats.5.count=7"), exit_error, {"hair.coats.5.count"}, {}},
        {"SetWithoutEquals", set("transfer.bands"), exit_error, {"transfer.bands"}, {}},
        {"MissingOutput", cat({{"bake"}, small()}), exit_usage, {"-o"}, {}},
        {"OutputWithoutValue", cat({{"bake"}, small(), {"-o"}}), exit_usage, {"-o"}, {}},
        {"UnknownOption", bake({"--frobnicate"}), exit_usage, {"--frobnicate"}, {}},
        // A value that looks like an option is refused, in either spelling (samples/common/options.h).
        {"ValueThatIsAnOption",
         bake({"--volume", "--validate"}),
         exit_usage,
         {"--volume", "'--validate'"},
         {}},
        {"EqualsValueThatIsAnOption",
         bake({"--volume=--validate"}),
         exit_usage,
         {"--volume", "'--validate'"},
         {}},
        {"FlagWithAValue", bake({"--timings=yes"}), exit_usage, {"--timings"}, {}},
        {"TwoConfigFiles", bake({"a.json", "b.json"}), exit_usage, {"a.json", "b.json"}, {}},
        {"UnknownBackend",
         cat({{"bake", "--backend", "foo"}, small(), {"-o", "out.exr"}}),
         exit_usage,
         {"foo", "gpu", "cpu"},
         {}},
        {"MissingVolume", bake({"--volume", "missing.exr"}), exit_error, {"missing.exr"}, {}},
        {"VolumeWithoutDensity",
         bake({"--volume", "rgb.exr"}),
         exit_error,
         {"rgb.exr", "density"},
         no_density},
        {"VolumeWithNegativeDensity",
         bake({"--volume", "bad.exr"}),
         exit_error,
         {"density", "(1, 2, 1)"},
         bad_voxel(-1.0f)},
        {"VolumeWithNanDensity",
         bake({"--volume", "bad.exr"}),
         exit_error,
         {"density", "(1, 2, 1)"},
         bad_voxel(std::numeric_limits<float>::quiet_NaN())},
        {"VolumeNotAnExr",
         bake({"--volume", "notes.txt"}),
         exit_error,
         {"notes.txt"},
         [](const fs::path& dir) { write_text(dir / "notes.txt", "not an image\n"); }},
        {"InfoWithoutFile", {"info"}, exit_usage, {"info"}, {}},
        {"InfoMissingFile", {"info", "missing.exr"}, exit_error, {"missing.exr"}, {}},
        {"InfoOfNonBakeFile", {"info", "rgb.exr"}, exit_error, {"rgb.exr"}, no_density},
    };
}

class CliBadInput : public Cli, public ::testing::WithParamInterface<BadCase> {};

TEST_P(CliBadInput, FailsNamingTheCulpritAndWritesNothing) {
    const BadCase& bad = GetParam();
    if (bad.prepare) {
        bad.prepare(dir_);
        ASSERT_FALSE(HasFatalFailure());
    }
    expect_failure(bad.args, bad.status, bad.culprits);
}

INSTANTIATE_TEST_SUITE_P(Cli, CliBadInput, ::testing::ValuesIn(bad_cases()),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return info.param.name; });

TEST_F(Cli, OutputIntoMissingDirectory) {
    expect_failure(cat({{"bake", "--backend", "cpu"}, small(), {"-o", "nodir/out.exr"}}), exit_error,
                   {"nodir/out.exr", "does not exist"});
}

// The rename onto a directory fails after the temporary was written: it must be removed again.
TEST_F(Cli, OutputOntoADirectory) {
    fs::create_directory(dir_ / "taken");
    expect_failure(cat({{"bake", "--backend", "cpu"}, small(), {"-o", "taken"}}), exit_error, {"taken"});
}

// A failed bake must leave an earlier output in place, not truncate or delete it.
TEST_F(Cli, FailureKeepsAnExistingOutput) {
    write_text(dir_ / "out.exr", "previous");
    expect_failure(
        cat({{"bake", "--backend", "cpu"}, small(), {"--set", "transfer.bands=0", "-o", "out.exr"}}),
        exit_error, {"transfer.bands"});
    EXPECT_EQ(read_text(dir_ / "out.exr"), "previous");
}

// Disabled: a config file whose top level is not an object gets a message that names neither the file nor
// the problem once a --set is applied ("'' is an array and 'volume' is not an index"). Enable with the fix.
TEST_F(Cli, ConfigFileThatIsNotAnObjectNamesTheFile) {
    write_text(dir_ / "list.json", "[1]");
    expect_failure(cat({{"bake", "list.json", "--backend", "cpu"}, small(), {"-o", "out.exr"}}), exit_error,
                   {"list.json", "object"});
}

TEST_F(Cli, Help) {
    for (const Args& args : {Args{"--help"}, Args{"-h"}, Args{"help"}, Args{"bake", "--help"}}) {
        SCOPED_TRACE(args[0] + (args.size() > 1 ? " " + args[1] : ""));
        const Outcome run = pelt(args);
        EXPECT_EQ(run.status, 0);
        EXPECT_TRUE(contains(run.out, "usage")) << run.out;
        EXPECT_EQ(run.err, "");
    }
}

TEST_F(Cli, NoArgumentsIsAUsageError) {
    const Outcome run = pelt({});
    EXPECT_EQ(run.status, exit_usage);
    EXPECT_TRUE(contains(run.err, "usage")) << run.err;
    EXPECT_EQ(run.out, "");
}

TEST_F(Cli, UnknownCommandIsAUsageError) {
    const Outcome run = pelt({"frobnicate"});
    EXPECT_EQ(run.status, exit_usage);
    EXPECT_TRUE(contains(run.err, "frobnicate")) << run.err;
    EXPECT_EQ(run.out, "");
}

} // namespace

namespace {

// On a terminal a bake longer than a second shows a progress bar on stderr. `script` (util-linux) runs the
// CLI on a pseudo-terminal; off a terminal (every other test here) stderr stays empty. The bake is sized to
// take about three seconds on the 2-core machine's CPU backend: 64 x 64 x 16 with a 16 x 16 direct-light
// map took 2.9 s (the default 32 x 32 map 10.5 s, no map 1.03 s, too near the second for a quiet machine).
TEST_F(Cli, ProgressBarOnATerminal) {
    if (std::system("command -v script > /dev/null 2>&1") != 0) {
        GTEST_SKIP() << "script (util-linux) is not installed";
    }
    const std::string command = "cd '" + dir_.string() + "' && script -qec \"'" + std::string(PELT_CLI) +
                                "' bake --backend cpu --set volume.size=[64,64,16] --set "
                                "transfer.direct_map=16 -o out.exr\" /dev/null > tty.log 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << read_text(dir_ / "tty.log");
    const std::string log = read_text(dir_ / "tty.log");
    EXPECT_TRUE(contains(log, "] 100%")) << log;
    // The bar names the stage it is in; which stages it reaches depends on the machine's speed (the bar
    // shows after a second, which a quiet machine spends in the first stages).
    EXPECT_TRUE(contains(log, "transfer") || contains(log, "zh_fit") || contains(log, "direct_map")) << log;
    EXPECT_TRUE(fs::exists(dir_ / "out.exr"));
}

} // namespace

namespace {

// `pelt sh` on a constant map: the DC coefficient is c sqrt(4 pi), the rest ~0; both backends agree and
// bad bands are rejected.
TEST_F(Cli, ShOfAConstantMap) {
    // Pixel-centre sampling leaves ~1e-4 of the DC in the other coefficients at this size.
    constexpr int width = 256;
    constexpr int height = 128;
    const float color[3] = {2.0f, 3.0f, 4.0f};
    {
        auto output = OIIO::ImageOutput::create((dir_ / "sky.exr").string());
        ASSERT_TRUE(output);
        OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::FLOAT);
        ASSERT_TRUE(output->open((dir_ / "sky.exr").string(), spec));
        std::vector<float> pixels;
        for (int i = 0; i < width * height; ++i) {
            pixels.insert(pixels.end(), color, color + 3);
        }
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, pixels.data()));
        ASSERT_TRUE(output->close());
    }
    std::vector<json> results;
    for (const char* backend : {"cpu", "gpu"}) {
        Args args{"sh", "sky.exr", "--bands", "3", "--backend", backend};
        if (std::string(backend) == "gpu") {
            args.push_back("--validate");
        }
        const Outcome run = pelt(args);
        ASSERT_EQ(run.status, 0) << run.err;
        EXPECT_EQ(run.err, "");
        const json j = json::parse(run.out);
        EXPECT_EQ(j.value("bands", 0), 3);
        ASSERT_EQ(j["coefficients"].size(), 9u);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(j["coefficients"][0][c].get<double>(), color[c] * std::sqrt(4.0 * M_PI),
                        1e-4 * color[c]);
            for (int i = 1; i < 9; ++i) {
                EXPECT_NEAR(j["coefficients"][i][c].get<double>(), 0.0, 1e-3 * color[c])
                    << "coefficient " << i;
            }
        }
        results.push_back(j);
    }
    for (int i = 0; i < 9; ++i) {
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(results[0]["coefficients"][i][c].get<double>(),
                        results[1]["coefficients"][i][c].get<double>(), 1e-5 * color[c]);
        }
    }
    const Outcome bad = pelt({"sh", "sky.exr", "--bands", "9"});
    EXPECT_NE(bad.status, 0);
    EXPECT_TRUE(contains(bad.err, "bands")) << bad.err;
}

} // namespace

namespace {

// `pelt render` end to end: a small validated render writes a PNG of the requested size; bad input fails
// naming the culprit and writes nothing.
TEST_F(Cli, RenderWritesAPng) {
    const Outcome ok = pelt({"render", "--validate", "--size", "96x64", "--shells", "4", "-o", "torus.png"});
    ASSERT_EQ(ok.status, 0) << ok.err;
    EXPECT_EQ(ok.err, "");
    auto input = OIIO::ImageInput::open((dir_ / "torus.png").string());
    ASSERT_TRUE(input) << OIIO::geterror();
    EXPECT_EQ(input->spec().width, 96);
    EXPECT_EQ(input->spec().height, 64);
    input->close();
}

TEST_F(Cli, RenderBadInputWritesNothing) {
    const std::vector<std::pair<Args, std::string>> cases = {
        {{"render", "--size", "0x10", "-o", "x.png"}, "--size"},
        {{"render", "--mesh", "nothere.gltf", "-o", "x.png"}, "nothere.gltf"},
        {{"render", "--shading", "wireframe", "-o", "x.png"}, "--shading"},
        {{"render", "--frobnicate", "-o", "x.png"}, "--frobnicate"},
    };
    for (const auto& [args, culprit] : cases) {
        const Outcome run = pelt(args);
        EXPECT_NE(run.status, 0) << args[1];
        EXPECT_TRUE(contains(run.err, culprit)) << run.err;
        EXPECT_FALSE(fs::exists(dir_ / "x.png"));
    }
}

} // namespace
