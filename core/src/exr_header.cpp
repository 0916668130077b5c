// OpenEXR headers walked before OpenEXR reads them (exr_header.h). The layout is OpenEXR's file format
// ("The OpenEXR File Layout"): magic number, version field, one header (or, with the multi-part bit, a list
// of headers ended by an empty one), each a list of attributes (name, type name, int32 size, value) ended by
// an empty name; then the offset tables, one 8-byte offset per chunk.
#include "pelt/core/exr_header.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <optional>
#include <system_error>

#include "pelt/core/error.h"

namespace pelt {
namespace {

constexpr uint8_t kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
constexpr uint32_t kTiledFlag = 0x200;
constexpr uint32_t kLongNamesFlag = 0x400;
constexpr uint32_t kDeepFlag = 0x800;
constexpr uint32_t kMultipartFlag = 0x1000;

// The file's bytes, from memory or read from a stream as the walk needs them.
class Source {
public:
    explicit Source(std::span<const std::byte> bytes) : bytes_(bytes), size_(bytes.size()) {}
    Source(std::ifstream& stream, uint64_t size) : stream_(&stream), size_(size) {}

    uint64_t size() const { return size_; }

    // `n` bytes at `offset`; false when they are not all in the file.
    bool read(uint64_t offset, size_t n, void* out) const {
        if (offset > size_ || n > size_ - offset) {
            return false;
        }
        if (stream_ == nullptr) {
            std::memcpy(out, bytes_.data() + offset, n);
            return true;
        }
        // The walk reads a byte at a time, forwards: through a window of the file.
        if (offset < window_start_ || offset + n > window_start_ + window_.size()) {
            window_.resize(std::min<uint64_t>(std::max<size_t>(n, kWindow), size_ - offset));
            stream_->clear();
            stream_->seekg(std::streamoff(offset));
            stream_->read(reinterpret_cast<char*>(window_.data()), std::streamsize(window_.size()));
            window_start_ = offset;
            if (!*stream_) {
                window_.clear();
                return false;
            }
        }
        std::memcpy(out, window_.data() + (offset - window_start_), n);
        return true;
    }

private:
    static constexpr size_t kWindow = size_t(1) << 16;
    std::span<const std::byte> bytes_;
    std::ifstream* stream_ = nullptr;
    uint64_t size_ = 0;
    mutable std::vector<std::byte> window_;
    mutable uint64_t window_start_ = 0;
};

// What one header declares, as far as the checks need it.
struct PartFacts {
    std::optional<ExrPartHeader> window; // from dataWindow
    bool has_channels = false;
    uint32_t channels = 0;
    uint64_t pixel_bytes = 0;
    int compression = 0;
    bool tiled = false;
    bool deep = false;
    uint32_t tile_width = 0;
    uint32_t tile_height = 0;
    std::optional<int64_t> chunk_count;
};

class Walker {
public:
    Walker(const Source& source, const std::string& what) : source_(source), what_(what) {}

    [[noreturn]] void fail(const std::string& why) const { throw Error(what_ + ": " + why); }

    uint64_t at() const { return at_; }
    uint64_t left() const { return source_.size() - std::min(at_, source_.size()); }

    void bytes(size_t n, void* out, const char* what) {
        if (!source_.read(at_, n, out)) {
            fail(std::string("ends inside ") + what + " at byte " + std::to_string(at_) +
                 "; not an OpenEXR file, or a truncated one");
        }
        at_ += n;
    }

    // A little-endian integer.
    template <typename T>
    T value(const char* what) {
        unsigned char raw[sizeof(T)];
        bytes(sizeof(T), raw, what);
        uint64_t result = 0;
        for (size_t i = sizeof(T); i-- > 0;) {
            result = (result << 8) | raw[i];
        }
        T out;
        std::memcpy(&out, &result, sizeof(T)); // little-endian host: the low bytes
        return out;
    }

    // A NUL-terminated string of at most `max_length` characters.
    std::string text(size_t max_length, const char* what) {
        std::string result;
        for (;;) {
            const char c = char(value<uint8_t>(what));
            if (c == '\0') {
                return result;
            }
            if (result.size() == max_length) {
                fail(std::string(what) + " at byte " + std::to_string(at_ - max_length - 1) +
                     " is longer than " + std::to_string(max_length) + " characters");
            }
            result += c;
        }
    }

    void skip(uint64_t n) { at_ += n; }

private:
    const Source& source_;
    const std::string& what_;
    uint64_t at_ = 0;
};

// The channel list, ending at byte `end`: the count and the sum of the channels' sample sizes (UINT and
// FLOAT 4 bytes, HALF 2).
void read_channels(Walker& in, uint64_t end, size_t max_name, const std::string& part, PartFacts& facts) {
    for (;;) {
        const std::string name = in.text(max_name, "a channel name");
        if (name.empty()) {
            break;
        }
        const int32_t type = in.value<int32_t>("a channel");
        in.skip(4); // pLinear, reserved
        const int32_t x_sampling = in.value<int32_t>("a channel");
        const int32_t y_sampling = in.value<int32_t>("a channel");
        if (type < 0 || type > 2) {
            in.fail(part + " channel '" + name + "' has pixel type " + std::to_string(type) +
                    "; expected 0 (UINT), 1 (HALF) or 2 (FLOAT)");
        }
        if (x_sampling < 1 || y_sampling < 1) {
            in.fail(part + " channel '" + name + "' has sampling " + std::to_string(x_sampling) + " x " +
                    std::to_string(y_sampling) + "; expected at least 1");
        }
        facts.pixel_bytes += type == 1 ? 2 : 4;
        ++facts.channels;
    }
    if (in.at() != end) {
        in.fail(part + " attribute 'channels' ends at byte " + std::to_string(in.at()) +
                ", not where its size says (" + std::to_string(end) + ")");
    }
    facts.has_channels = true;
}

// The sizes inside a string vector (an int32 length before each string) and a preview image (uint32 width
// and height, then 4 bytes a pixel), which OpenEXR allocates as declared: they must add up to the size.
void check_nested_sizes(Walker& in, const std::string& name, const std::string& type, uint64_t size,
                        const std::string& part) {
    const auto bad = [&](const std::string& why) {
        in.fail(part + " attribute '" + name + "' (" + type + ") of " + std::to_string(size) + " bytes " +
                why);
    };
    if (type == "preview") {
        if (size < 8) {
            bad("has no width and height");
        }
        const uint64_t width = in.value<uint32_t>("a preview");
        const uint64_t height = in.value<uint32_t>("a preview");
        const uint64_t pixels = (size - 8) / 4;
        if ((size - 8) % 4 != 0 ||
            (width == 0 ? pixels != 0 : height != pixels / width || pixels % width != 0)) {
            bad("declares a preview of " + std::to_string(width) + " x " + std::to_string(height) +
                " pixels");
        }
        in.skip(size - 8);
        return;
    }
    for (uint64_t read = 0; read < size;) {
        if (size - read < 4) {
            bad("ends inside a string's length");
        }
        const int32_t length = in.value<int32_t>("a string vector");
        read += 4;
        if (length < 0 || uint64_t(length) > size - read) {
            bad("holds a string of " + std::to_string(length) + " bytes, past its end");
        }
        in.skip(uint64_t(length));
        read += uint64_t(length);
    }
}

// The value sizes of OpenEXR's attribute types that it reads as a fixed layout, whatever size the file
// declares: a declared size that differs would set OpenEXR reading elsewhere than this walk (a `box2i`
// declared as 4 bytes made it read 16 and take later bytes for a 1.7 GB attribute). 0 for the others.
uint64_t fixed_size(const std::string& type) {
    static const std::pair<const char*, uint64_t> sizes[] = {
        {"box2i", 16},      {"box2f", 16},   {"chromaticities", 32},
        {"compression", 1}, {"double", 8},   {"envmap", 1},
        {"float", 4},       {"int", 4},      {"keycode", 28},
        {"lineOrder", 1},   {"m33f", 36},    {"m33d", 72},
        {"m44f", 64},       {"m44d", 128},   {"rational", 8},
        {"tiledesc", 9},    {"timecode", 8}, {"v2i", 8},
        {"v2f", 8},         {"v2d", 16},     {"v3i", 12},
        {"v3f", 12},        {"v3d", 24},     {"deepImageState", 1}};
    for (const auto& [name, size] : sizes) {
        if (type == name) {
            return size;
        }
    }
    return 0;
}

// One attribute's value when a check needs it; the others are skipped.
void read_attribute(Walker& in, const std::string& name, const std::string& type, uint64_t size,
                    size_t max_name, const std::string& part, PartFacts& facts) {
    const uint64_t end = in.at() + size;
    const auto expect_size = [&](uint64_t expected) {
        if (size != expected) {
            in.fail(part + " attribute '" + name + "' (" + type + ") has " + std::to_string(size) +
                    " bytes; expected " + std::to_string(expected));
        }
    };
    if (const uint64_t fixed = fixed_size(type); fixed != 0) {
        expect_size(fixed);
    }
    if (name == "dataWindow" && type == "box2i") {
        const int64_t x0 = in.value<int32_t>("dataWindow");
        const int64_t y0 = in.value<int32_t>("dataWindow");
        const int64_t x1 = in.value<int32_t>("dataWindow");
        const int64_t y1 = in.value<int32_t>("dataWindow");
        if (x1 < x0 || y1 < y0) {
            in.fail(part + " has an empty data window (" + std::to_string(x0) + ", " + std::to_string(y0) +
                    ") - (" + std::to_string(x1) + ", " + std::to_string(y1) + ")");
        }
        facts.window = ExrPartHeader{x1 - x0 + 1, y1 - y0 + 1, 0, false};
    } else if (name == "channels" && type == "chlist") {
        read_channels(in, end, max_name, part, facts);
    } else if (name == "compression" && type == "compression") {
        facts.compression = in.value<uint8_t>("compression");
    } else if (name == "tiles" && type == "tiledesc") {
        facts.tile_width = in.value<uint32_t>("tiles");
        facts.tile_height = in.value<uint32_t>("tiles");
    } else if (name == "type" && type == "string") {
        std::string value(std::min<uint64_t>(size, 64), '\0');
        in.bytes(value.size(), value.data(), "type");
        facts.deep = value.rfind("deep", 0) == 0;
        facts.tiled = value == "tiledimage";
    } else if (type == "stringvector" || type == "preview") {
        check_nested_sizes(in, name, type, size, part);
    } else if (name == "chunkCount" && type == "int") {
        facts.chunk_count = in.value<int32_t>("chunkCount");
    }
    in.skip(end - in.at());
}

// The rows of one block of scanlines for OpenEXR's compression numbers (NONE, RLE, ZIPS, ZIP, PIZ, PXR24,
// B44, B44A, DWAA, DWAB); others are OpenEXR's to refuse, counted as the tallest block.
uint64_t block_rows(int compression) {
    constexpr uint64_t rows[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
    return compression >= 0 && compression < 10 ? rows[compression] : 256;
}

// The part's chunks (at least those of its full-resolution level), its one chunk's decoded bytes checked.
uint64_t check_part(Walker& in, const PartFacts& facts, const std::string& part) {
    if (facts.deep) {
        in.fail(part + " is a deep image; Pelt reads flat images only");
    }
    if (!facts.window || !facts.has_channels) {
        in.fail(part + " has no " + std::string(facts.window ? "channels" : "dataWindow") + " attribute");
    }
    const uint64_t width = uint64_t(facts.window->width);
    const uint64_t height = uint64_t(facts.window->height);
    uint64_t chunk_width = width, chunk_rows = block_rows(facts.compression), chunks = 0;
    if (facts.tiled) {
        if (facts.tile_width < 1 || facts.tile_height < 1) {
            in.fail(part + " has tiles of " + std::to_string(facts.tile_width) + " x " +
                    std::to_string(facts.tile_height) + " pixels; expected at least 1 x 1");
        }
        chunk_width = facts.tile_width;
        chunk_rows = facts.tile_height;
        const uint64_t across = (width + chunk_width - 1) / chunk_width;
        const uint64_t down = (height + chunk_rows - 1) / chunk_rows;
        chunks = across > UINT64_MAX / down ? UINT64_MAX : across * down; // saturated, to compare below
    } else {
        chunks = (height + chunk_rows - 1) / chunk_rows;
    }
    // 2^32 x 2^32 x 2^10 x 2^2 fits in 64 bits only when divided first: compare per factor.
    const uint64_t row_bytes = chunk_width * std::max<uint64_t>(facts.pixel_bytes, 1);
    if (chunk_width > max_exr_chunk_bytes || row_bytes > max_exr_chunk_bytes ||
        chunk_rows > max_exr_chunk_bytes / row_bytes) {
        in.fail(part + " has chunks of " + std::to_string(chunk_width) + " x " + std::to_string(chunk_rows) +
                " pixels of " + std::to_string(facts.pixel_bytes) + " bytes (" +
                std::to_string(facts.channels) + " channels); the limit is " +
                std::to_string(max_exr_chunk_bytes) + " bytes a chunk");
    }
    if (facts.chunk_count && (*facts.chunk_count < 0 || uint64_t(*facts.chunk_count) > in.left() / 8)) {
        in.fail(part + " declares " + std::to_string(*facts.chunk_count) + " chunks, but the file has " +
                std::to_string(in.left()) + " bytes after its headers (8 a chunk's offset)");
    }
    return chunks;
}

std::vector<ExrPartHeader> walk(const Source& source, const std::string& what) {
    Walker in(source, what);
    uint8_t magic[4];
    in.bytes(4, magic, "the magic number");
    if (std::memcmp(magic, kMagic, 4) != 0) {
        in.fail("not an OpenEXR file (no OpenEXR magic number)");
    }
    const uint32_t version = in.value<uint32_t>("the version");
    if ((version & 0xff) != 2) {
        in.fail("OpenEXR version " + std::to_string(version & 0xff) + "; expected 2");
    }
    const bool multipart = (version & kMultipartFlag) != 0;
    const size_t max_name = (version & kLongNamesFlag) != 0 ? 255 : 31;
    std::vector<ExrPartHeader> parts;
    std::vector<PartFacts> facts;
    for (;;) {
        const std::string part = "part " + std::to_string(parts.size());
        PartFacts part_facts;
        part_facts.tiled = !multipart && (version & kTiledFlag) != 0;
        part_facts.deep = !multipart && (version & kDeepFlag) != 0;
        std::string name = in.text(max_name, "an attribute name");
        if (multipart && name.empty() && !parts.empty()) {
            break; // the empty header that ends the list
        }
        for (; !name.empty(); name = in.text(max_name, "an attribute name")) {
            const std::string type = in.text(max_name, "an attribute type");
            const int32_t size = in.value<int32_t>("an attribute size");
            if (size < 0 || uint64_t(size) > in.left()) {
                in.fail(part + " attribute '" + name + "' (" + type + ") declares " + std::to_string(size) +
                        " bytes, but " + std::to_string(in.left()) + " follow");
            }
            read_attribute(in, name, type, uint64_t(size), max_name, part, part_facts);
        }
        facts.push_back(part_facts);
        parts.push_back(part_facts.window.value_or(ExrPartHeader{}));
        parts.back().channels = part_facts.channels;
        parts.back().tiled = part_facts.tiled;
        if (!multipart) {
            break;
        }
    }
    uint64_t chunks = 0;
    for (size_t i = 0; i < facts.size(); ++i) {
        const uint64_t part_chunks = check_part(in, facts[i], "part " + std::to_string(i));
        chunks = part_chunks > in.left() / 8 - chunks ? UINT64_MAX : chunks + part_chunks;
        if (chunks > in.left() / 8) {
            in.fail("part " + std::to_string(i) + " has " + std::to_string(part_chunks) +
                    " chunks; with the parts before it, more than the " + std::to_string(in.left()) +
                    " bytes after the headers hold (8 a chunk's offset)");
        }
    }
    return parts;
}

} // namespace

std::vector<ExrPartHeader> read_exr_headers(std::span<const std::byte> bytes, const std::string& what) {
    return walk(Source(bytes), what);
}

std::vector<ExrPartHeader> read_exr_headers(const std::filesystem::path& path, const std::string& what) {
    std::error_code ec;
    const uintmax_t size = std::filesystem::file_size(path, ec);
    std::ifstream stream(path, std::ios::binary);
    if (ec || !stream) {
        throw Error(what + ": cannot be read");
    }
    return walk(Source(stream, size), what);
}

} // namespace pelt
