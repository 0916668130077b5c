#pragma once

// Runs a program as a child process for the end-to-end tests (tests/cli, tests/viewer): stdin from
// /dev/null, stdout and stderr each to its own file, a deadline after which the child is killed and the
// test fails, and the exit status, stdout and stderr returned.

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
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

// Runs argv (argv[0] the program's path) with the environment `env` ("NAME=value" entries) in `cwd`.
// `file_size_limit` (bytes) becomes the child's RLIMIT_FSIZE, as `ulimit -f` would set it: a write past it
// fails (EFBIG) or, where the program does not ignore SIGXFSZ, kills it. It applies to the captured
// stdout and stderr files too.
inline Outcome run_child(std::vector<std::string> strings, std::vector<std::string> env,
                         const std::string& cwd, const std::string& out_path, const std::string& err_path,
                         std::chrono::seconds timeout, rlim_t file_size_limit = RLIM_INFINITY) {
    // Everything the child needs is built before fork: between fork and exec only async-signal-safe
    // calls are allowed.
    std::vector<char*> argv;
    for (std::string& s : strings) {
        argv.push_back(s.data());
    }
    argv.push_back(nullptr);
    std::vector<char*> envp;
    for (std::string& s : env) {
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
        if (in < 0 || out < 0 || err < 0 || ::dup2(in, 0) < 0 || ::dup2(out, 1) < 0 || ::dup2(err, 2) < 0 ||
            ::chdir(cwd.c_str()) != 0) {
            ::_exit(126);
        }
        // The child should see only the three standard streams.
        for (const int fd : {in, out, err}) {
            if (fd > 2) {
                ::close(fd);
            }
        }
        if (file_size_limit != RLIM_INFINITY) {
            const struct rlimit limit { file_size_limit, file_size_limit };
            if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) {
                ::_exit(126);
            }
        }
        ::execve(argv[0], argv.data(), envp.data());
        ::_exit(127);
    }

    // A hung child (a GPU that never signals a fence) must fail the test, not stall the suite.
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    int wstatus = 0;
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
            ADD_FAILURE() << strings[0] << " did not finish within " << timeout.count() << " s";
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    Outcome outcome;
    outcome.out = read_text(out_path);
    outcome.err = read_text(err_path);
    if (WIFEXITED(wstatus)) {
        outcome.status = WEXITSTATUS(wstatus);
    } else {
        ADD_FAILURE() << strings[0] << " was killed by signal "
                      << (WIFSIGNALED(wstatus) ? WTERMSIG(wstatus) : 0) << "; stderr:\n"
                      << outcome.err;
    }
    return outcome;
}

} // namespace pelt::test
