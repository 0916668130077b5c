#include "pelt/core/files.h"

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>

#include <unistd.h>

#include "pelt/core/error.h"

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
    if (std::fwrite(bytes.data(), 1, bytes.size(), file.get()) != bytes.size()) {
        throw Error(errno_text(errno ? errno : EIO));
    }
    if (std::fclose(file.release()) != 0) {
        throw Error(errno_text(errno ? errno : EIO));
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

void write_atomically(const fs::path& path, const std::function<void(const fs::path& temporary)>& write) {
    const fs::path directory = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    std::error_code ec;
    if (!fs::is_directory(directory, ec)) {
        throw Error("cannot write " + quoted(path) + ": directory " + quoted(directory) + " does not exist");
    }
    const fs::path temporary = temporary_beside(path);
    try {
        write(temporary);
        fs::rename(temporary, path);
    } catch (const std::exception& error) {
        fs::remove(temporary, ec);
        throw Error("cannot write " + quoted(path) + ": " + error.what());
    }
}

void write_file_bytes(const fs::path& path, std::span<const std::byte> bytes) {
    write_atomically(path, [&](const fs::path& temporary) { write_with_stdio(temporary, bytes); });
}

void write_file_text(const fs::path& path, std::string_view text) {
    write_file_bytes(path, std::as_bytes(std::span(text.data(), text.size())));
}

} // namespace pelt
