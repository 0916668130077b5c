#include "pelt/bake/cache.h"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <system_error>

#include "pelt/core/error.h"

namespace pelt::bake {
namespace {

namespace fs = std::filesystem;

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

} // namespace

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

} // namespace pelt::bake
