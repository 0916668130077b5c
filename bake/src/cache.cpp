#include "pelt/bake/cache.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <system_error>

#include <unistd.h>

#include "pelt/gpu/error.h"

namespace pelt::bake {
namespace {

namespace fs = std::filesystem;

std::string quoted(const fs::path& path) {
    return "'" + path.string() + "'";
}

// FIPS 180-4 section 4.2.2: the first 32 bits of the fractional parts of the cube roots of the first 64
// primes.
constexpr std::array<uint32_t, 64> round_constants{
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2,
};

// A key names files, so it must be exactly what bake_key makes: no separators, no "..".
void check_key(std::string_view key) {
    const bool hex = std::all_of(key.begin(), key.end(),
                                 [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
    if (key.size() != 64 || !hex) {
        throw Error("bake cache: '" + std::string(key) + "' is not a cache key (64 lowercase hex digits)");
    }
}

// The digest file's one line, in sha256sum's format, so `sha256sum -c KEY.sha256` checks an entry by hand.
std::string digest_line(std::string_view key, std::span<const std::byte> entry) {
    return sha256_hex(entry) + "  " + std::string(key) + ".exr\n";
}

std::span<const std::byte> as_bytes(std::string_view text) {
    return std::as_bytes(std::span(text.data(), text.size()));
}

std::string errno_text() {
    return std::strerror(errno);
}

struct FileCloser {
    void operator()(std::FILE* file) const { std::fclose(file); }
};

} // namespace

Sha256::Sha256()
    : state_{0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19} {
}

void Sha256::compress(const uint8_t* block) {
    std::array<uint32_t, 64> w;
    for (size_t t = 0; t < 16; ++t) {
        w[t] = uint32_t(block[4 * t]) << 24 | uint32_t(block[4 * t + 1]) << 16 |
               uint32_t(block[4 * t + 2]) << 8 | uint32_t(block[4 * t + 3]);
    }
    for (size_t t = 16; t < 64; ++t) {
        const uint32_t s0 = std::rotr(w[t - 15], 7) ^ std::rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
        const uint32_t s1 = std::rotr(w[t - 2], 17) ^ std::rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
        w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    auto [a, b, c, d, e, f, g, h] = state_;
    for (size_t t = 0; t < 64; ++t) {
        const uint32_t t1 = h + (std::rotr(e, 6) ^ std::rotr(e, 11) ^ std::rotr(e, 25)) +
                            ((e & f) ^ (~e & g)) + round_constants[t] + w[t];
        const uint32_t t2 =
            (std::rotr(a, 2) ^ std::rotr(a, 13) ^ std::rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
        h = g;
        g = f;
        f = e;
        e = d + t1;
        d = c;
        c = b;
        b = a;
        a = t1 + t2;
    }
    const std::array<uint32_t, 8> add{a, b, c, d, e, f, g, h};
    for (size_t i = 0; i < 8; ++i) {
        state_[i] += add[i];
    }
}

Sha256& Sha256::update(std::span<const std::byte> bytes) {
    length_ += bytes.size();
    const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
    size_t left = bytes.size();
    while (left > 0) {
        const size_t take = std::min(left, block_.size() - block_used_);
        std::memcpy(block_.data() + block_used_, data, take);
        block_used_ += take;
        data += take;
        left -= take;
        if (block_used_ == block_.size()) {
            compress(block_.data());
            block_used_ = 0;
        }
    }
    return *this;
}

Sha256& Sha256::update(std::string_view text) {
    return update(as_bytes(text));
}

std::string Sha256::hex_digest() {
    // Padding (FIPS 180-4 section 5.1.1): 0x80, zeros up to 56 mod 64, the bit length big-endian.
    const uint64_t bits = length_ * 8;
    std::array<std::byte, 72> padding{};
    padding[0] = std::byte{0x80};
    const size_t zeros = (block_used_ < 56 ? 56 : 120) - block_used_;
    for (size_t i = 0; i < 8; ++i) {
        padding[zeros + i] = std::byte(uint8_t(bits >> (56 - 8 * i)));
    }
    update(std::span(padding.data(), zeros + 8));
    constexpr char digits[] = "0123456789abcdef";
    std::string hex;
    for (const uint32_t word : state_) {
        for (int shift = 28; shift >= 0; shift -= 4) {
            hex += digits[(word >> shift) & 0xf];
        }
    }
    return hex;
}

std::string sha256_hex(std::span<const std::byte> bytes) {
    return Sha256().update(bytes).hex_digest();
}

std::string sha256_hex(std::string_view text) {
    return Sha256().update(text).hex_digest();
}

std::string bake_key(const BakeConfig& config, Backend backend, const DensityVolume* volume) {
    // One field per line; the config's dump has no newline and the volume's bits come last with a length
    // fixed by the size before them, so no two different inputs hash the same text.
    Sha256 hash;
    hash.update(std::string(bake_cache_version) + "\n");
    hash.update("bake-format " + std::to_string(bake_format_version) + "\n");
    hash.update(std::string("backend ") + (backend == Backend::gpu ? "gpu" : "cpu") + "\n");
    // nlohmann::json keeps object keys sorted and to_json writes every key, each float as the shortest
    // decimal that reads back as it: equal configs dump to equal text, different ones to different text.
    hash.update("config " + to_json(config).dump() + "\n");
    if (volume == nullptr) {
        hash.update("volume none\n");
        return hash.hex_digest();
    }
    const auto& s = volume->size;
    hash.update("volume " + std::to_string(s[0]) + " " + std::to_string(s[1]) + " " + std::to_string(s[2]) +
                " " + std::to_string(volume->density.size()) + "\n");
    // The density's float32 bits, little-endian whatever the host.
    std::vector<std::byte> bits;
    bits.reserve(volume->density.size() * 4);
    for (const float d : volume->density) {
        const uint32_t word = std::bit_cast<uint32_t>(d);
        for (int i = 0; i < 4; ++i) {
            bits.push_back(std::byte(uint8_t(word >> (8 * i))));
        }
    }
    hash.update(bits);
    return hash.hex_digest();
}

BakeCache::BakeCache(std::filesystem::path directory) : directory_(std::move(directory)) {
    if (directory_.empty()) {
        throw Error("bake cache: empty directory name");
    }
    std::error_code ec;
    if (fs::exists(directory_, ec) && !fs::is_directory(directory_, ec)) {
        throw Error("bake cache " + quoted(directory_) + " is not a directory");
    }
    fs::create_directories(directory_, ec);
    if (ec || !fs::is_directory(directory_, ec)) {
        throw Error("cannot create bake cache directory " + quoted(directory_) + ": " +
                    (ec ? ec.message() : "it is not a directory"));
    }
}

std::filesystem::path BakeCache::entry_path(std::string_view key) const {
    check_key(key);
    return directory_ / (std::string(key) + ".exr");
}

std::filesystem::path BakeCache::digest_path(std::string_view key) const {
    check_key(key);
    return directory_ / (std::string(key) + ".sha256");
}

CacheLookup BakeCache::lookup(std::string_view key) const {
    const fs::path entry = entry_path(key);
    const fs::path digest = digest_path(key);
    CacheLookup found;
    std::error_code ec;
    if (!fs::exists(entry, ec)) {
        return found;
    }
    const auto corrupt = [&](const std::string& why) {
        found.state = CacheLookup::State::corrupt;
        found.bytes.clear();
        found.problem = "bake cache entry " + quoted(entry) + " is corrupt: " + why;
        return found;
    };
    try {
        found.bytes = read_file_bytes(entry);
    } catch (const Error& error) {
        return corrupt(error.what());
    }
    if (!fs::exists(digest, ec)) {
        return corrupt("its digest " + quoted(digest) + " is missing");
    }
    std::vector<std::byte> recorded;
    try {
        recorded = read_file_bytes(digest);
    } catch (const Error& error) {
        return corrupt(error.what());
    }
    const std::string expected = digest_line(key, found.bytes);
    if (!std::ranges::equal(recorded, as_bytes(expected))) {
        return corrupt("its SHA-256 does not match " + quoted(digest));
    }
    found.state = CacheLookup::State::hit;
    return found;
}

CacheLookup BakeCache::load(std::string_view key, BakeResult& bake) const {
    CacheLookup found = lookup(key);
    if (found.state == CacheLookup::State::hit) {
        try {
            bake = read_bake_file(found.bytes, entry_path(key));
        } catch (const Error& error) {
            found.state = CacheLookup::State::corrupt;
            found.bytes.clear();
            found.problem = "bake cache entry " + quoted(entry_path(key)) + " is corrupt: " + error.what();
        }
    }
    return found;
}

void BakeCache::store(std::string_view key, const BakeResult& bake) const {
    const fs::path entry = entry_path(key);
    write_bake_file(entry, bake);
    write_file_bytes(digest_path(key), as_bytes(digest_line(key, read_file_bytes(entry))));
}

void BakeCache::store(std::string_view key, std::span<const std::byte> bytes) const {
    // The digest goes last: until it is in place, the new entry reads as corrupt, never as a hit.
    write_file_bytes(entry_path(key), bytes);
    write_file_bytes(digest_path(key), as_bytes(digest_line(key, bytes)));
}

std::optional<std::filesystem::path> default_cache_directory() {
    const auto variable = [](const char* name) -> std::optional<fs::path> {
        const char* value = std::getenv(name);
        if (value == nullptr || *value == '\0') {
            return std::nullopt;
        }
        return fs::path(value);
    };
    if (auto dir = variable("PELT_CACHE_DIR")) {
        return dir;
    }
    // The XDG base directory specification ignores a relative XDG_CACHE_HOME.
    if (auto dir = variable("XDG_CACHE_HOME"); dir && dir->is_absolute()) {
        return *dir / "pelt";
    }
    if (auto dir = variable("HOME")) {
        return *dir / ".cache" / "pelt";
    }
    return std::nullopt;
}

std::vector<std::byte> read_file_bytes(const std::filesystem::path& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        throw Error("cannot read " + quoted(path) + ": is a directory");
    }
    const std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
    if (!file) {
        throw Error("cannot read " + quoted(path) + ": " + errno_text());
    }
    std::vector<std::byte> bytes;
    std::array<std::byte, 1 << 16> chunk;
    size_t got = 0;
    while ((got = std::fread(chunk.data(), 1, chunk.size(), file.get())) > 0) {
        bytes.insert(bytes.end(), chunk.begin(), chunk.begin() + std::ptrdiff_t(got));
    }
    if (std::ferror(file.get())) {
        throw Error("cannot read " + quoted(path) + ": " + errno_text());
    }
    return bytes;
}

void write_file_bytes(const std::filesystem::path& path, std::span<const std::byte> bytes) {
    // The counter keeps two writers in one process (threads) off each other's temporary.
    static std::atomic<unsigned> counter{0};
    const fs::path temporary =
        path.parent_path() / (path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                              std::to_string(counter.fetch_add(1)));
    std::error_code ec;
    const auto fail = [&](const std::string& why) {
        fs::remove(temporary, ec);
        throw Error("cannot write " + quoted(path) + ": " + why);
    };
    std::FILE* file = std::fopen(temporary.c_str(), "wb");
    if (file == nullptr) {
        fail(errno_text());
    }
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
    const std::string write_error = written ? "" : errno_text();
    if (std::fclose(file) != 0 && written) {
        fail(errno_text());
    }
    if (!written) {
        fail(write_error);
    }
    fs::rename(temporary, path, ec);
    if (ec) {
        fail(ec.message());
    }
}

} // namespace pelt::bake
