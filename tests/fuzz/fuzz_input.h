#pragma once

// What the fuzz targets share (docs/reliability.md "Fuzzing"): the loaders read paths, so each input is
// written to a file in a directory of this process's own, which is removed when the process exits.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include <unistd.h>

namespace pelt::fuzz {

// The directory of this process under the temporary directory ($TMPDIR, else /tmp), made on first use.
inline const std::filesystem::path& scratch_directory() {
    static const std::filesystem::path directory = [] {
        const std::filesystem::path path =
            std::filesystem::temp_directory_path() / ("pelt-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(path);
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(scratch_directory(), ec);
        });
        return path;
    }();
    return directory;
}

// `size` bytes at `data` as the file `name` of the scratch directory (the same path every call); its path.
// A failed write is the harness's failure, not the loader's: it aborts.
inline std::filesystem::path input_file(const std::string& name, const uint8_t* data, size_t size) {
    const std::filesystem::path path = scratch_directory() / name;
    std::FILE* file = std::fopen(path.c_str(), "wb");
    if (file == nullptr || (size > 0 && std::fwrite(data, 1, size, file) != size) || std::fclose(file) != 0) {
        std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
        std::abort();
    }
    return path;
}

// Stops the run when a property every accepted input must have does not hold: a finding, like a crash.
inline void require(bool holds, const char* what) {
    if (!holds) {
        std::fprintf(stderr, "fuzz: property violated: %s\n", what);
        std::abort();
    }
}

} // namespace pelt::fuzz
