#include "pelt/core/temporary_files.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstring>

#include <signal.h>
#include <unistd.h>

#include "pelt/core/error.h"
#include "pelt/core/files.h"

namespace pelt {
namespace {

namespace fs = std::filesystem;

// A slot's life: free -> filling (register copies the path) -> active -> free (unregister), or active ->
// removing (the handler claimed it). Only an active slot's path is read by the handler, and only a slot
// the registering thread has claimed is written, so the two never touch the same bytes at once.
enum SlotState : int { free_slot = 0, filling = 1, active = 2, removing = 3 };

struct Slot {
    std::atomic<int> state{free_slot};
    std::array<char, PATH_MAX> path{};
};

static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");

std::array<Slot, max_temporary_files> slots;

constexpr std::array<int, 3> cleanup_signals{SIGINT, SIGTERM, SIGHUP};

void on_signal(int signal_number) {
    const int saved_errno = errno;
    remove_registered_temporary_files();
    errno = saved_errno;
    // SA_RESETHAND put back the default action and SA_NODEFER leaves the signal unblocked, so this ends
    // the process the way the signal would have without the handler.
    ::raise(signal_number);
}

} // namespace

void register_temporary_file(const fs::path& path) {
    const std::string absolute = fs::absolute(path).string();
    if (absolute.size() + 1 > PATH_MAX) {
        throw Error("cannot register temporary file " + quoted(path) + ": its path is longer than PATH_MAX");
    }
    for (Slot& slot : slots) {
        int expected = free_slot;
        if (slot.state.compare_exchange_strong(expected, filling)) {
            std::memcpy(slot.path.data(), absolute.c_str(), absolute.size() + 1);
            slot.state.store(active);
            return;
        }
    }
    throw Error("cannot register temporary file " + quoted(path) + ": " +
                std::to_string(max_temporary_files) + " temporary files are registered already");
}

void unregister_temporary_file(const fs::path& path) {
    const std::string absolute = fs::absolute(path).string();
    for (Slot& slot : slots) {
        if (slot.state.load() == active && absolute == slot.path.data()) {
            int expected = active;
            slot.state.compare_exchange_strong(expected, free_slot);
            return;
        }
    }
}

std::vector<fs::path> registered_temporary_files() {
    std::vector<fs::path> paths;
    for (const Slot& slot : slots) {
        if (slot.state.load() == active) {
            paths.emplace_back(slot.path.data());
        }
    }
    return paths;
}

TemporaryFileGuard::TemporaryFileGuard(fs::path path) : path_(std::move(path)) {
    register_temporary_file(path_);
}

TemporaryFileGuard::~TemporaryFileGuard() {
    unregister_temporary_file(path_);
}

void remove_registered_temporary_files() noexcept {
    for (Slot& slot : slots) {
        int expected = active;
        if (slot.state.compare_exchange_strong(expected, removing)) {
            ::unlink(slot.path.data());
            slot.state.store(free_slot);
        }
    }
}

void install_temporary_file_cleanup() {
    for (const int signal_number : cleanup_signals) {
        struct sigaction previous {};
        if (::sigaction(signal_number, nullptr, &previous) == 0 && previous.sa_handler == SIG_IGN) {
            continue;
        }
        struct sigaction action {};
        action.sa_handler = &on_signal;
        sigemptyset(&action.sa_mask);
        action.sa_flags = SA_RESETHAND | SA_NODEFER;
        ::sigaction(signal_number, &action, nullptr);
    }
    struct sigaction ignore {};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    ::sigaction(SIGXFSZ, &ignore, nullptr);
}

} // namespace pelt
