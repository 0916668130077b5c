#pragma once

// Scratch space and error messages for tests that write files or expect a pelt::Error.

#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include <unistd.h>

#include <gtest/gtest.h>

#include "pelt/core/error.h"

namespace pelt::test {

// A fresh directory under the system's temporary directory, named after the running test (and the process
// and time, so parallel runs never share one), removed with everything in it at the end of the scope.
class ScratchDir {
public:
    ScratchDir() {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = info ? std::string(info->test_suite_name()) + "-" + info->name() : "test";
        for (char& c : name) {
            c = std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
        }
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        path_ = std::filesystem::temp_directory_path() /
                ("pelt-" + name + "-" + std::to_string(::getpid()) + "-" + std::to_string(stamp));
        std::filesystem::create_directories(path_);
    }
    ~ScratchDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;

    const std::filesystem::path& path() const { return path_; }
    std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
    // Writes `text` to the file `name` in the directory; its path.
    std::filesystem::path write(const std::string& name, const std::string& text) const {
        std::ofstream(path_ / name) << text;
        return path_ / name;
    }

private:
    std::filesystem::path path_;
};

// The message of the pelt::Error that fn() throws, or "(no pelt::Error thrown)", which no expected
// message contains.
template <typename Fn>
std::string error_of(const Fn& fn) {
    try {
        fn();
    } catch (const pelt::Error& e) {
        return e.what();
    }
    return "(no pelt::Error thrown)";
}

} // namespace pelt::test
