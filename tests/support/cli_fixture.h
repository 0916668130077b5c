#pragma once

// The end-to-end tests of the `pelt` command line (tests/cli): a fixture that gives each test a fresh work
// directory and runs the real binary (PELT_CLI) in it as a child process, capturing its exit status,
// stdout and stderr. The child gets this process's environment with env_ laid over it; env_ starts with a
// bake cache of the test's own (PELT_CACHE_DIR), so that no test reads or fills the user's.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "support/child_process.h"

namespace pelt::test {

using Args = std::vector<std::string>;

// The argument lists in order, one after the other.
inline Args cat(std::initializer_list<Args> parts) {
    Args all;
    for (const Args& part : parts) {
        all.insert(all.end(), part.begin(), part.end());
    }
    return all;
}

inline bool contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

// The background of `pelt render` (samples/cli/main.cpp), linear (0.02, 0.02, 0.025) with alpha 1, encoded
// to 8-bit sRGB.
constexpr uint8_t kRenderBackground[4] = {39, 39, 44, 255};

class CliTest : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = std::string(info->test_suite_name()) + "-" + info->name();
        for (char& c : name) {
            c = std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
        }
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        root_ = std::filesystem::temp_directory_path() /
                ("pelt-cli-" + name + "-" + std::to_string(::getpid()) + "-" + std::to_string(stamp));
        // The captured streams live beside the work directory, so that the work directory holds exactly
        // what the CLI wrote and what the test put there.
        dir_ = root_ / "work";
        std::filesystem::create_directories(dir_);
        env_["PELT_CACHE_DIR"] = (root_ / "cache").string();
    }

    void TearDown() override {
        std::error_code ec;
        std::filesystem::remove_all(root_, ec);
    }

    // Runs PELT_CLI with `args` in dir_, stdin from /dev/null, stdout and stderr each to its own file. The
    // time limit only catches a hung child: lavapipe compiles the full-basis shell pipeline (--evaluation
    // full, every loop unrolled) in 55-90 s on the 2-core machine when other tests share it.
    // With `file_size_limit`, the child may write files of at most that many bytes (RLIMIT_FSIZE; the
    // captured streams too).
    Outcome pelt(const std::vector<std::string>& args, rlim_t file_size_limit = RLIM_INFINITY) {
        const std::string out_path = (root_ / "stdout").string();
        const std::string err_path = (root_ / "stderr").string();
        const std::string cwd = dir_.string();
        std::vector<std::string> strings{PELT_CLI};
        strings.insert(strings.end(), args.begin(), args.end());
        std::vector<std::string> environment;
        for (char** variable = environ; *variable != nullptr; ++variable) {
            const std::string entry = *variable;
            if (env_.count(entry.substr(0, entry.find('='))) == 0) {
                environment.push_back(entry);
            }
        }
        for (const auto& [name, value] : env_) {
            environment.push_back(name + "=" + value);
        }
        return run_child(std::move(strings), std::move(environment), cwd, out_path, err_path,
                         std::chrono::seconds(300), file_size_limit);
    }

    // The names in dir_ (and, recursively, below it).
    std::set<std::string> listing() const {
        std::set<std::string> names;
        for (const auto& entry : std::filesystem::recursive_directory_iterator(dir_)) {
            names.insert(std::filesystem::relative(entry.path(), dir_).string());
        }
        return names;
    }

    std::filesystem::path root_;
    std::filesystem::path dir_;
    std::map<std::string, std::string> env_; // set for the child, replacing inherited values
};

// A CliTest with a small fur (8 x 8 x 4 voxels, 32 directions, 32 candidates; docs/bake.md) baked once per
// process on the CPU twin (the tests using it are about the render) into a directory of its own, outside
// dir_, so that a test's listing() holds only what the command under test wrote.
class SmallFurCliTest : public CliTest {
protected:
    static void TearDownTestSuite() {
        std::error_code ec;
        if (!fur_directory_.empty()) {
            std::filesystem::remove_all(fur_directory_, ec);
        }
        fur_directory_.clear();
    }

    std::string fur() {
        if (fur_directory_.empty()) {
            const std::filesystem::path directory =
                root_.parent_path() / (root_.filename().string() + "-fur");
            std::filesystem::create_directories(directory);
            const Outcome bake = pelt({"bake", "--backend", "cpu", "--set", "volume.size=[8,8,4]", "--set",
                                       "transfer.directions=32", "--set", "zh.candidates=32", "-o",
                                       (directory / "fur.exr").string()});
            EXPECT_EQ(bake.status, 0) << bake.err;
            fur_directory_ = directory;
        }
        return (fur_directory_ / "fur.exr").string();
    }

private:
    static inline std::filesystem::path fur_directory_;
};

} // namespace pelt::test
