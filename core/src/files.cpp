#include "pelt/core/files.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

#include "pelt/core/error.h"
#include "pelt/core/temporary_files.h"

namespace pelt {
namespace {

namespace fs = std::filesystem;

struct FileCloser {
    void operator()(std::FILE* file) const { std::fclose(file); }
};

std::string errno_text(int error) {
    return std::generic_category().message(error);
}

// Appends the whole file to `out` (a byte or char container).
template <typename Container>
void read_into(const fs::path& path, Container& out) {
    errno = 0;
    const std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
    if (!file) {
        throw Error("cannot read " + quoted(path) + ": " + errno_text(errno));
    }
    std::array<char, 1 << 16> chunk;
    size_t got = 0;
    while ((got = std::fread(chunk.data(), 1, chunk.size(), file.get())) > 0) {
        const auto* first = reinterpret_cast<const typename Container::value_type*>(chunk.data());
        out.insert(out.end(), first, first + got);
    }
    if (std::ferror(file.get())) {
        // Opening a directory succeeds on Linux; reading it is what fails (EISDIR).
        throw Error("cannot read " + quoted(path) + ": " + errno_text(errno ? errno : EIO));
    }
}

fs::path temporary_beside(const fs::path& path) {
    // The counter keeps two writers in one process (threads) off each other's temporary.
    static std::atomic<unsigned> counter{0};
    const std::string name = "." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                             std::to_string(counter.fetch_add(1)) + path.extension().string();
    return path.parent_path() / name;
}

void write_with_stdio(const fs::path& temporary, std::span<const std::byte> bytes) {
    errno = 0;
    std::unique_ptr<std::FILE, FileCloser> file(std::fopen(temporary.c_str(), "wb"));
    if (!file) {
        throw Error(errno_text(errno));
    }
    if (std::fwrite(bytes.data(), 1, bytes.size(), file.get()) != bytes.size() ||
        std::fflush(file.get()) != 0) {
        throw Error(errno_text(errno ? errno : EIO));
    }
    if (std::fclose(file.release()) != 0) {
        throw Error(errno_text(errno ? errno : EIO));
    }
}

// fsync of a file or directory. A file system that cannot sync (EINVAL) has nothing to sync.
void sync_path(const fs::path& path, int flags) {
    const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
    if (fd < 0) {
        throw Error("cannot open " + quoted(path) + " to sync it: " + errno_text(errno));
    }
    const int synced = ::fsync(fd);
    const int sync_error = errno;
    if (::close(fd) != 0 && synced == 0) {
        throw Error("cannot sync " + quoted(path) + ": " + errno_text(errno));
    }
    if (synced != 0 && sync_error != EINVAL) {
        throw Error("cannot sync " + quoted(path) + ": " + errno_text(sync_error));
    }
}

void verify_regular_file(const fs::path& temporary) {
    std::error_code ec;
    if (!fs::is_regular_file(temporary, ec)) {
        throw Error(quoted(temporary) + " was not written");
    }
}

} // namespace

std::string quoted(const fs::path& path) {
    return "'" + path.string() + "'";
}

std::vector<std::byte> read_file_bytes(const fs::path& path) {
    std::vector<std::byte> bytes;
    read_into(path, bytes);
    return bytes;
}

std::string read_file_text(const fs::path& path) {
    std::string text;
    read_into(path, text);
    return text;
}

void write_atomically(const fs::path& path, const FileWriter& write, const FileVerifier& verify) {
    const fs::path directory = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    std::error_code ec;
    if (!fs::is_directory(directory, ec)) {
        throw Error("cannot write " + quoted(path) + ": directory " + quoted(directory) + " does not exist");
    }
    const fs::path temporary = temporary_beside(path);
    // Registered before it exists and forgotten only after it is renamed or removed, so that a signal at
    // any point in between finds it.
    const TemporaryFileGuard registered(temporary);
    try {
        write(temporary);
        sync_path(temporary, O_RDONLY);
        verify(temporary);
        fs::rename(temporary, path);
    } catch (const std::exception& error) {
        fs::remove(temporary, ec);
        throw Error("cannot write " + quoted(path) + ": " + error.what());
    } catch (...) {
        fs::remove(temporary, ec);
        throw;
    }
    try {
        sync_path(directory, O_RDONLY | O_DIRECTORY);
    } catch (const Error&) {
        // Best effort: the new file is in place; only how soon the rename reaches the disk is in doubt.
    }
}

void write_atomically(const fs::path& path, const FileWriter& write) {
    write_atomically(path, write, verify_regular_file);
}

void verify_file_size(const fs::path& path, std::uintmax_t bytes) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
        throw Error(quoted(path) + " is not a regular file");
    }
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) {
        throw Error("cannot read the size of " + quoted(path) + ": " + ec.message());
    }
    if (size != bytes) {
        throw Error(quoted(path) + " holds " + std::to_string(size) + " bytes on disk, but " +
                    std::to_string(bytes) + " were written");
    }
}

void write_file_bytes(const fs::path& path, std::span<const std::byte> bytes) {
    write_atomically(
        path, [&](const fs::path& temporary) { write_with_stdio(temporary, bytes); },
        [&](const fs::path& temporary) { verify_file_size(temporary, bytes.size()); });
}

void write_file_text(const fs::path& path, std::string_view text) {
    write_file_bytes(path, std::as_bytes(std::span(text.data(), text.size())));
}

} // namespace pelt
