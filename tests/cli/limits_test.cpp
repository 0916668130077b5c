// The limits and checks of docs/reliability.md "Limits and checks" end to end: hostile configs, bake files
// and environment maps get exit status 1 and one clear error naming the input and the limit, and leave
// nothing behind.
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/cli_fixture.h"
#include "support/hostile_inputs.h"

namespace {

using pelt::test::Args;
using pelt::test::contains;
using pelt::test::nested_json;
using pelt::test::Outcome;

// The exit status of samples/cli/main.cpp for an error in the input.
constexpr int exit_error = 1;

class CliLimits : public pelt::test::CliTest {
protected:
    // Exit 1, one error line naming every culprit, nothing on stdout, nothing added to or removed from the
    // work directory.
    void expect_refused(const Args& args, const std::vector<std::string>& culprits) {
        const std::set<std::string> before = listing();
        const Outcome run = pelt(args);
        EXPECT_EQ(run.status, exit_error) << "stderr:\n" << run.err;
        EXPECT_TRUE(contains(run.err, "pelt: error: ")) << run.err;
        for (const std::string& culprit : culprits) {
            EXPECT_TRUE(contains(run.err, culprit)) << "stderr does not name '" << culprit << "':\n"
                                                    << run.err;
        }
        EXPECT_LT(run.err.size(), 1000u) << "the error quotes too much of the input";
        EXPECT_EQ(run.out, "");
        EXPECT_EQ(listing(), before);
    }
};

TEST_F(CliLimits, BakeRefusesADeepConfigFile) {
    pelt::test::write_bytes(dir_ / "deep.json", "{\"hair\": " + nested_json(100000) + "}");
    expect_refused({"bake", "deep.json", "--backend", "cpu", "-o", "out.exr"},
                   {"config: 'deep.json': JSON nested more than 64 levels deep at line 1, column 73",
                    "the limit is 64 levels"});
}

// 50 000 levels: one argument may hold at most 128 KiB (Linux's MAX_ARG_STRLEN).
TEST_F(CliLimits, BakeRefusesADeepSetValue) {
    expect_refused(
        {"bake", "--backend", "cpu", "--set", "transfer.bands=" + nested_json(50000), "-o", "out.exr"},
        {"bad assignment 'transfer.bands=[[[", "the limit is 64 levels"});
}

TEST_F(CliLimits, InfoRefusesADeepConfigAttribute) {
    pelt::test::write_bake_with_config(dir_ / "deep.exr", "{\"zh\": " + nested_json(100000) + "}");
    expect_refused({"info", "deep.exr"}, {"deep.exr", "pelt:config: JSON nested more than 64 levels deep"});
}

TEST_F(CliLimits, InfoRefusesANanDensity) {
    pelt::test::write_bake_with_density(dir_ / "nan.exr", std::numeric_limits<float>::quiet_NaN());
    expect_refused({"info", "nan.exr"}, {"nan.exr", "part 1 (level.1), voxel (1, 2, 1) has density",
                                         "expected a finite value >= 0"});
}

TEST_F(CliLimits, RenderRefusesANegativeDensity) {
    pelt::test::write_bake_with_density(dir_ / "negative.exr", -2.0f);
    expect_refused({"render", "--fur", "negative.exr", "-o", "out.png"},
                   {"negative.exr", "voxel (1, 2, 1) has density -2"});
}

TEST_F(CliLimits, ShRefusesAHugeHeaderAtOnce) {
    pelt::test::write_hdr(dir_ / "big.hdr", 40000, 20000, {{1, 2, 3, 128}});
    expect_refused({"sh", "big.hdr", "--backend", "cpu"},
                   {"environment map 'big.hdr'", "40000x20000 pixels; the limit is 16384x8192"});
    pelt::test::write_hdr(dir_ / "wide.hdr", 2147483647, 1073741824, {{1, 2, 3, 128}});
    expect_refused({"sh", "wide.hdr", "--backend", "cpu"}, {"2147483647x1073741824"});
    pelt::test::write_hdr(dir_ / "short.hdr", 16384, 8192, {{1, 2, 3, 128}});
    expect_refused({"sh", "short.hdr", "--backend", "cpu"}, {"but the file has only"});
}

// Both projections: the GPU's partial sums overflow like the CPU's.
TEST_F(CliLimits, ShRefusesAnEnvironmentThatOverflowsTheProjection) {
    pelt::test::write_hdr_exponent_255(dir_ / "e255.hdr");
    for (const std::string backend : {"cpu", "gpu"}) {
        expect_refused(
            {"sh", "e255.hdr", "--backend", backend},
            {"project_environment_" + backend + ": 'e255.hdr' projects to a non-finite SH coefficient"});
    }
}

} // namespace
