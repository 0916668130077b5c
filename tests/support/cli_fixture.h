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
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace pelt::test {

struct Outcome {
    int status = -1;
    std::string out;
    std::string err;
};

inline std::string read_text(const std::filesystem::path& path) {
    std::ifstream stream(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>());
}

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

    // Runs PELT_CLI with `args` in dir_, stdin from /dev/null, stdout and stderr each to its own file.
    Outcome pelt(const std::vector<std::string>& args) {
        const std::string out_path = (root_ / "stdout").string();
        const std::string err_path = (root_ / "stderr").string();
        const std::string cwd = dir_.string();
        std::vector<std::string> strings{PELT_CLI};
        strings.insert(strings.end(), args.begin(), args.end());
        // Everything the child needs is built before fork: between fork and exec only async-signal-safe
        // calls are allowed.
        std::vector<char*> argv;
        for (std::string& s : strings) {
            argv.push_back(s.data());
        }
        argv.push_back(nullptr);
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
        std::vector<char*> envp;
        for (std::string& s : environment) {
            envp.push_back(s.data());
        }
        envp.push_back(nullptr);

        const pid_t pid = ::fork();
        if (pid < 0) {
            ADD_FAILURE() << "fork failed";
            return {};
        }
        if (pid == 0) {
            const int in = ::open("/dev/null", O_RDONLY);
            const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            if (in < 0 || out < 0 || err < 0 || ::dup2(in, 0) < 0 || ::dup2(out, 1) < 0 ||
                ::dup2(err, 2) < 0 || ::chdir(cwd.c_str()) != 0) {
                ::_exit(126);
            }
            // The child should see only the three standard streams.
            for (const int fd : {in, out, err}) {
                if (fd > 2) {
                    ::close(fd);
                }
            }
            ::execve(argv[0], argv.data(), envp.data());
            ::_exit(127);
        }

        // A hung child (a GPU that never signals a fence) must fail this test, not stall the suite.
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
        int wstatus = 0;
        Outcome run;
        while (true) {
            const pid_t done = ::waitpid(pid, &wstatus, WNOHANG);
            if (done == pid) {
                break;
            }
            if (done < 0 && errno == EINTR) {
                continue;
            }
            if (done < 0 || std::chrono::steady_clock::now() > deadline) {
                ::kill(pid, SIGKILL);
                ::waitpid(pid, &wstatus, 0);
                ADD_FAILURE() << "pelt did not finish within 120 s";
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        run.out = read_text(out_path);
        run.err = read_text(err_path);
        if (WIFEXITED(wstatus)) {
            run.status = WEXITSTATUS(wstatus);
        } else {
            ADD_FAILURE() << "pelt was killed by signal " << (WIFSIGNALED(wstatus) ? WTERMSIG(wstatus) : 0)
                          << "; stderr:\n"
                          << run.err;
        }
        return run;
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

} // namespace pelt::test
