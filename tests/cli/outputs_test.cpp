// Outputs that survive failure, end to end (docs/reliability.md "Outputs"): `pelt render -o` and
// `pelt bake -o` under a file-size limit (RLIMIT_FSIZE, as `ulimit -f` sets it: a full disk, simulated)
// exit non-zero naming the output, leave an existing output byte for byte as it was, and leave no
// temporary file in the directory.

#include <sys/resource.h>

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/cli_fixture.h"

namespace pelt::test {
namespace {

namespace fs = std::filesystem;

class OutputsCliTest : public SmallFurCliTest {
protected:
    std::string bytes(const std::string& name) const { return read_text(dir_ / name); }

    // `args` writes `output` in dir_ (a good one first, without the limit), then again under `limit`
    // bytes: a failure naming the output, the good file unchanged, nothing else in dir_.
    void expect_output_survives(const Args& args, const std::string& output, rlim_t limit) {
        const Outcome good = pelt(args);
        ASSERT_EQ(good.status, 0) << good.err;
        const std::string before = bytes(output);
        ASSERT_GT(before.size(), limit) << "the limit must cut the write short";
        const Outcome failed = pelt(args, limit);
        EXPECT_NE(failed.status, 0) << failed.err;
        EXPECT_TRUE(contains(failed.err, "cannot write '" + output + "'")) << failed.err;
        EXPECT_EQ(bytes(output), before) << output << " changed";
        EXPECT_EQ(listing(), std::set<std::string>{output});
    }
};

TEST_F(OutputsCliTest, RenderPngUnderAFileSizeLimitKeepsTheOldPng) {
    expect_output_survives({"render", "--fur", fur(), "--size", "96x72", "-o", "out.png"}, "out.png", 1024);
}

TEST_F(OutputsCliTest, RenderExrUnderAFileSizeLimitKeepsTheOldExr) {
    expect_output_survives({"render", "--fur", fur(), "--size", "96x72", "-o", "out.exr"}, "out.exr", 2048);
}

TEST_F(OutputsCliTest, BakeUnderAFileSizeLimitKeepsTheOldBakeFile) {
    expect_output_survives({"bake", "--backend", "cpu", "--set", "volume.size=[8,8,4]", "--set",
                            "transfer.directions=32", "--set", "zh.candidates=32", "-o", "fur.exr"},
                           "fur.exr", 16384);
}

TEST_F(OutputsCliTest, WithoutALimitTheOutputIsReplaced) {
    const Args args{"render", "--fur", fur(), "--size", "96x72", "-o", "out.png"};
    const Outcome first = pelt(args);
    ASSERT_EQ(first.status, 0) << first.err;
    const Outcome again = pelt(args, 1 << 20);
    EXPECT_EQ(again.status, 0) << again.err;
    EXPECT_EQ(listing(), std::set<std::string>{"out.png"});
}

} // namespace
} // namespace pelt::test
