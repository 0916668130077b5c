#pragma once

// Temporary files that a signal must not leave behind (docs/reliability.md "Outputs"). write_atomically
// registers its temporary while it exists; a program that installs the cleanup handler has every registered
// temporary unlinked when SIGINT, SIGTERM or SIGHUP ends it, after which the signal is raised again with
// its default action (so the exit status still says which signal ended the process).

#include <filesystem>
#include <vector>

namespace pelt {

// How many temporaries may be registered at once (every slot's path is preallocated, so that the signal
// handler only reads memory that exists and calls unlink, which is async-signal-safe).
inline constexpr int max_temporary_files = 64;

// Registers `path` (made absolute, so that a later chdir does not change what is unlinked). Throws
// pelt::Error naming the path when it is longer than PATH_MAX or every slot is taken.
void register_temporary_file(const std::filesystem::path& path);

// Forgets `path` (the same path as registered); nothing happens when it is not registered.
void unregister_temporary_file(const std::filesystem::path& path);

// The registered paths, absolute (for tests and diagnostics; not async-signal-safe).
std::vector<std::filesystem::path> registered_temporary_files();

// Registers a path for the lifetime of the object.
class TemporaryFileGuard {
public:
    explicit TemporaryFileGuard(std::filesystem::path path);
    ~TemporaryFileGuard();
    TemporaryFileGuard(const TemporaryFileGuard&) = delete;
    TemporaryFileGuard& operator=(const TemporaryFileGuard&) = delete;

private:
    std::filesystem::path path_;
};

// Installs the cleanup handler for SIGINT, SIGTERM and SIGHUP (a signal the process inherited as ignored,
// as a shell's background job inherits SIGINT, stays ignored), and ignores SIGXFSZ, so that a write past
// the file-size limit (ulimit -f) fails with EFBIG and is reported, instead of killing the process mid-
// write. Programs call it first thing in main; calling it again changes nothing.
void install_temporary_file_cleanup();

// What the handler does, minus the re-raise: unlinks every registered temporary. Async-signal-safe.
void remove_registered_temporary_files() noexcept;

} // namespace pelt
