// Outputs that survive failure (docs/reliability.md "Outputs"): write_atomically and its writers leave an
// existing file untouched and no temporary behind when a write, its verification or the rename fails, and
// the temporary-file registry's signal handler removes what a signal would have left.

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <glm/gtc/packing.hpp>
#include <gtest/gtest.h>

#include "pelt/bake/bake_file.h"
#include "pelt/core/error.h"
#include "pelt/core/files.h"
#include "pelt/core/temporary_files.h"
#include "pelt/engine/offscreen.h"
#include "support/scratch_dir.h"
#include "support/synthetic_bake.h"

namespace pelt {
namespace {

namespace fs = std::filesystem;
using test::error_of;
using test::ScratchDir;

std::set<std::string> names_in(const fs::path& directory) {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(directory)) {
        names.insert(entry.path().filename().string());
    }
    return names;
}

std::vector<std::byte> bytes_of(const std::string& text) {
    const auto* first = reinterpret_cast<const std::byte*>(text.data());
    return {first, first + text.size()};
}

// Runs `body` in a forked child and returns its wait status; `body` returns the child's exit code.
int in_child(const std::function<int()>& body) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        int code = 100;
        try {
            code = body();
        } catch (...) {
            code = 101;
        }
        ::_exit(code);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    return status;
}

// In a child with the programs' signal setup and a file-size limit of `limit` bytes: 1 when `write` throws
// a pelt::Error naming `path`, 0 when it succeeds, 2 for another error.
int write_under_limit(rlim_t limit, const fs::path& path, const std::function<void()>& write) {
    const int status = in_child([&] {
        install_temporary_file_cleanup();
        const struct rlimit rl { limit, limit };
        ::setrlimit(RLIMIT_FSIZE, &rl);
        try {
            write();
        } catch (const Error& error) {
            return std::string(error.what()).find(quoted(path)) != std::string::npos ? 1 : 2;
        }
        return 0;
    });
    EXPECT_TRUE(WIFEXITED(status)) << "status " << status;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Outputs, WriteFileLeavesOnlyTheFile) {
    ScratchDir dir;
    write_file_text(dir / "a.txt", "hello");
    EXPECT_EQ(read_file_text(dir / "a.txt"), "hello");
    write_file_text(dir / "a.txt", "");
    EXPECT_EQ(read_file_text(dir / "a.txt"), "");
    EXPECT_EQ(names_in(dir.path()), std::set<std::string>{"a.txt"});
    EXPECT_TRUE(registered_temporary_files().empty());
}

TEST(Outputs, InjectedVerificationFailureKeepsTheOldFile) {
    ScratchDir dir;
    const fs::path path = dir / "out.txt";
    write_file_text(path, "good");
    const std::string error = error_of([&] {
        write_atomically(
            path, [](const fs::path& temporary) { write_file_text(temporary, "bad"); },
            [](const fs::path&) { throw Error("injected mismatch"); });
    });
    EXPECT_NE(error.find("cannot write " + quoted(path)), std::string::npos) << error;
    EXPECT_NE(error.find("injected mismatch"), std::string::npos) << error;
    EXPECT_EQ(read_file_text(path), "good");
    EXPECT_EQ(names_in(dir.path()), std::set<std::string>{"out.txt"});
    EXPECT_TRUE(registered_temporary_files().empty());
}

TEST(Outputs, FailedWriterLeavesNoTemporary) {
    ScratchDir dir;
    const fs::path path = dir / "out.bin";
    write_file_text(path, "good");
    const std::string error = error_of([&] {
        write_atomically(path, [](const fs::path& temporary) {
            // The temporary is written, then the writer fails.
            write_file_bytes(temporary, bytes_of("partial"));
            throw Error("disk full");
        });
    });
    EXPECT_NE(error.find(quoted(path)), std::string::npos) << error;
    EXPECT_NE(error.find("disk full"), std::string::npos) << error;
    EXPECT_EQ(read_file_text(path), "good");
    EXPECT_EQ(names_in(dir.path()), std::set<std::string>{"out.bin"});
}

TEST(Outputs, DirectoryThatDisappearsIsAnErrorNamingTheFile) {
    ScratchDir scratch;
    const fs::path dir = scratch / "gone";
    fs::create_directories(dir);
    const fs::path path = dir / "out.txt";
    // After the temporary is written: the sync (or the verification) finds it gone.
    const std::string after = error_of([&] {
        write_atomically(path, [&](const fs::path& temporary) {
            write_file_text(temporary, "text");
            fs::remove_all(dir);
        });
    });
    EXPECT_NE(after.find("cannot write " + quoted(path)), std::string::npos) << after;
    EXPECT_FALSE(fs::exists(dir));
    // Before it is written: the writer cannot create it.
    fs::create_directories(dir);
    const std::string before = error_of([&] {
        write_atomically(
            path,
            [&](const fs::path& temporary) {
                fs::remove_all(dir);
                write_file_bytes(temporary, bytes_of("text"));
            },
            [](const fs::path&) {});
    });
    EXPECT_NE(before.find("cannot write " + quoted(path)), std::string::npos) << before;
    EXPECT_FALSE(fs::exists(dir));
    // Missing from the start: refused before anything is written.
    const std::string missing = error_of([&] { write_file_text(path, "text"); });
    EXPECT_NE(missing.find("does not exist"), std::string::npos) << missing;
    EXPECT_TRUE(registered_temporary_files().empty());
}

TEST(Outputs, VerifyFileSizeNamesTheFile) {
    ScratchDir dir;
    const fs::path path = dir.write("five.txt", "12345");
    EXPECT_NO_THROW(verify_file_size(path, 5));
    const std::string error = error_of([&] { verify_file_size(path, 6); });
    EXPECT_NE(error.find(quoted(path)), std::string::npos) << error;
    EXPECT_NE(error.find("5 bytes on disk, but 6 were written"), std::string::npos) << error;
    EXPECT_NE(error_of([&] { verify_file_size(dir / "absent", 0); }), "(no pelt::Error thrown)");
}

TEST(Outputs, TemporaryIsRegisteredWhileItExists) {
    ScratchDir dir;
    std::vector<fs::path> during;
    fs::path seen;
    write_atomically(dir / "out.txt", [&](const fs::path& temporary) {
        seen = fs::absolute(temporary);
        during = registered_temporary_files();
        write_file_text(temporary, "x");
    });
    EXPECT_EQ(during, std::vector<fs::path>{seen});
    EXPECT_TRUE(registered_temporary_files().empty());
}

TEST(Outputs, RegistryRefusesWhenFull) {
    ScratchDir dir;
    std::vector<std::unique_ptr<TemporaryFileGuard>> guards;
    for (int i = 0; i < max_temporary_files; ++i) {
        guards.push_back(std::make_unique<TemporaryFileGuard>(dir / ("t" + std::to_string(i))));
    }
    const std::string error = error_of([&] { register_temporary_file(dir / "one-more"); });
    EXPECT_NE(error.find("one-more"), std::string::npos) << error;
    guards.clear();
    EXPECT_TRUE(registered_temporary_files().empty());
}

// The handler, in a child that registers a temporary and then receives the signal: the temporary is gone,
// an unregistered file beside it is not, and the child ended by that signal.
void expect_signal_removes_temporary(int signal_number) {
    ScratchDir dir;
    const fs::path temporary = dir.write(".out.png.tmp", "partial");
    const fs::path other = dir.write("other.png", "kept");
    const int status = in_child([&] {
        install_temporary_file_cleanup();
        register_temporary_file(temporary);
        ::raise(signal_number);
        return 3; // not reached: the signal ends the child
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;
    EXPECT_EQ(WTERMSIG(status), signal_number);
    EXPECT_FALSE(fs::exists(temporary));
    EXPECT_TRUE(fs::exists(other));
}

TEST(Outputs, SigtermRemovesRegisteredTemporaries) {
    expect_signal_removes_temporary(SIGTERM);
}

TEST(Outputs, SigintRemovesRegisteredTemporaries) {
    expect_signal_removes_temporary(SIGINT);
}

TEST(Outputs, SigtermMidWriteLeavesNoTemporary) {
    ScratchDir dir;
    const fs::path path = dir.write("out.txt", "good");
    const int status = in_child([&] {
        install_temporary_file_cleanup();
        write_atomically(path, [](const fs::path& temporary) {
            write_file_text(temporary, "partial");
            ::raise(SIGTERM);
        });
        return 3;
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;
    EXPECT_EQ(WTERMSIG(status), SIGTERM);
    EXPECT_EQ(read_file_text(path), "good");
    EXPECT_EQ(names_in(dir.path()), std::set<std::string>{"out.txt"});
}

TEST(Outputs, BytesPastTheFileSizeLimitKeepTheOldFile) {
    ScratchDir dir;
    const fs::path path = dir.write("out.bin", "good");
    const std::vector<std::byte> big(64 * 1024, std::byte{7});
    EXPECT_EQ(write_under_limit(4096, path, [&] { write_file_bytes(path, big); }), 1);
    EXPECT_EQ(read_file_text(path), "good");
    EXPECT_EQ(names_in(dir.path()), std::set<std::string>{"out.bin"});
}

// An image with partial alpha and varied pixels, so that a truncated or altered file cannot read back the
// same.
std::vector<std::byte> test_rgba8(uint32_t width, uint32_t height) {
    std::vector<std::byte> rgba(size_t(width) * height * 4);
    for (size_t i = 0; i < rgba.size(); ++i) {
        rgba[i] = std::byte(uint8_t((i * 2654435761u) >> 13));
    }
    return rgba;
}

TEST(Outputs, PngStoresTheBytesGiven) {
    ScratchDir dir;
    const std::vector<std::byte> rgba = test_rgba8(17, 9);
    engine::write_png(dir / "a.png", 17, 9, rgba);
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto input = OIIO::ImageInput::open((dir / "a.png").string(), &config);
    ASSERT_TRUE(input) << OIIO::geterror();
    std::vector<std::byte> back(rgba.size());
    ASSERT_TRUE(input->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, back.data()));
    EXPECT_EQ(back, rgba);
    EXPECT_EQ(names_in(dir.path()), std::set<std::string>{"a.png"});
}

// Images and bake files under a file-size limit are tested end to end (tests/cli/outputs_test.cpp): a
// forked child of this process cannot use OpenImageIO's writers, whose worker threads it does not have.
TEST(Outputs, ImagesAndBakeFilesReadBackAsWritten) {
    ScratchDir dir;
    const uint32_t w = 64;
    const uint32_t h = 48;
    std::vector<std::byte> half(size_t(w) * h * 8);
    for (size_t i = 0; i < half.size() / 2; ++i) {
        const uint16_t value = glm::packHalf1x16(float(i % 1013) / 97.0f);
        std::memcpy(half.data() + 2 * i, &value, 2);
    }
    engine::write_exr(dir / "out.exr", w, h, half);
    engine::write_png(dir / "out.png", w, h, test_rgba8(w, h));
    bake::BakeResult bake = test::blank_bake({8, 8, 4}, 3, 0.25f);
    for (size_t i = 0; i < bake.sh.size(); ++i) {
        bake.sh[i] = float(i % 977) * 0.001f;
    }
    bake::write_bake_file(dir / "fur.exr", bake);
    EXPECT_EQ(bake::read_bake_file(dir / "fur.exr").sh, bake.sh);
    EXPECT_EQ(names_in(dir.path()), (std::set<std::string>{"fur.exr", "out.exr", "out.png"}));
    EXPECT_NE(error_of([&] {
                  engine::write_png(dir / "absent" / "out.png", w, h, test_rgba8(w, h));
              }).find(quoted(dir / "absent" / "out.png")),
              std::string::npos);
}

} // namespace
} // namespace pelt
