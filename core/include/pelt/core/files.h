#pragma once

// Whole-file reading and failure-safe writing. Every failure throws pelt::Error naming the file.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace pelt {

// The path in single quotes, as every Pelt message names a file.
std::string quoted(const std::filesystem::path& path);

// A whole file's bytes / text.
std::vector<std::byte> read_file_bytes(const std::filesystem::path& path);
std::string read_file_text(const std::filesystem::path& path);

// Writes `path` so that a failure leaves what was there before: write(temporary) fills a temporary beside
// it (same directory, hidden, unique per process and call, ending in path's extension, which is how
// OpenImageIO picks a writer), which is then renamed onto `path`. Any exception from `write` or a failed
// rename removes the temporary and throws pelt::Error "cannot write 'PATH': why". A missing directory is
// refused before `write` runs.
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& temporary)>& write);

// write_atomically with the bytes / the text as the file's contents.
void write_file_bytes(const std::filesystem::path& path, std::span<const std::byte> bytes);
void write_file_text(const std::filesystem::path& path, std::string_view text);

} // namespace pelt
