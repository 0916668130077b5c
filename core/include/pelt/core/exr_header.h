#pragma once

// The headers of an OpenEXR file, walked without allocating anything they declare (docs/reliability.md
// "Limits and checks"). OpenEXR 3.1 allocates and zero-fills an attribute's declared size, an offset table
// for the declared chunks and line buffers for the declared width and channels before it finds the file
// shorter than that (2 GB for a 150-byte file), so Pelt's readers check a file here before OpenImageIO
// opens it.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace pelt {

// The most bytes one chunk of an OpenEXR part (a block of scanlines or a tile) may decode to: 64 MiB, an
// RGBA float block of a 16384-pixel wide image in the tallest block any compression uses (DWAB's 256 rows).
inline constexpr uint64_t max_exr_chunk_bytes = uint64_t(1) << 26;

// One part as its header declares it.
struct ExrPartHeader {
    int64_t width = 0; // of the data window
    int64_t height = 0;
    uint32_t channels = 0;
    bool tiled = false;
};

// The parts of the OpenEXR file `bytes`, checked: the magic number and version 2; every attribute name and
// type terminated within 255 characters and every attribute no larger than the bytes after it; each part
// flat (not deep), with a data window of at least one pixel and a channel list of UINT, HALF or FLOAT
// channels; each chunk decoding to at most max_exr_chunk_bytes; and the offset tables (8 bytes a chunk)
// within the file. Throws pelt::Error "<what>: ..." naming the part and attribute at fault.
std::vector<ExrPartHeader> read_exr_headers(std::span<const std::byte> bytes, const std::string& what);

// The same for the file at `path`, reading only its headers.
std::vector<ExrPartHeader> read_exr_headers(const std::filesystem::path& path, const std::string& what);

} // namespace pelt
