#pragma once

// Whole-file reading and failure-safe writing. Every failure throws pelt::Error naming the file.

#include <cstddef>
#include <cstdint>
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

// Writes `path` so that a failure leaves what was there before (docs/reliability.md "Outputs"):
// write(temporary) fills a temporary beside it (same directory, hidden, unique per process and call, ending
// in path's extension, which is how OpenImageIO picks a writer); the temporary is then flushed to the disk
// (fsync), verify(temporary) checks that it holds what was meant (reading it back; it throws anything when
// not), and only then is it renamed onto `path` and the directory synced (best effort: the file is in place
// by then). Any exception from `write` or `verify`, a failed sync or a failed rename removes the temporary
// and throws pelt::Error "cannot write 'PATH': why". The temporary is registered (temporary_files.h) while
// it exists, so that SIGINT or SIGTERM removes it too. A missing directory is refused before `write` runs.
using FileWriter = std::function<void(const std::filesystem::path& temporary)>;
using FileVerifier = std::function<void(const std::filesystem::path& temporary)>;
void write_atomically(const std::filesystem::path& path, const FileWriter& write, const FileVerifier& verify);

// The same with the weakest verification only: the temporary exists as a regular file. Writers that can
// read back what they wrote use the form above.
void write_atomically(const std::filesystem::path& path, const FileWriter& write);

// Throws pelt::Error naming `path` unless it is a regular file of exactly `bytes` bytes (a verifier for
// writers that know how much they wrote).
void verify_file_size(const std::filesystem::path& path, std::uintmax_t bytes);

// write_atomically with the bytes / the text as the file's contents, verified by the size on disk.
void write_file_bytes(const std::filesystem::path& path, std::span<const std::byte> bytes);
void write_file_text(const std::filesystem::path& path, std::string_view text);

} // namespace pelt
