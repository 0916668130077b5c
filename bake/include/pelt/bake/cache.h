#pragma once

// The bake cache (docs/bake.md "Bake cache"): bake files kept under a key that is the SHA-256 of
// everything a bake's bytes depend on, each beside a digest of its own bytes, so that a hit costs no GPU
// work and a damaged entry is found and rebuilt rather than used.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/core/files.h"
#include "pelt/core/hash.h"

namespace pelt::bake {

// The first line the key hashes. Bump it when a change makes a bake write different bytes for the same
// config, backend and volume (a new stage, a fixed formula): old entries then stop matching.
inline constexpr std::string_view bake_cache_version = "pelt-bake-cache 3";

// The cache key of a bake: the hex SHA-256 of bake_cache_version, bake_format_version, the backend, the
// canonical JSON of the resolved config and, for `--volume` bakes, the volume's size and density bits
// (docs/bake.md "Bake cache" lists the exact bytes). The volume's file name is not part of it.
std::string bake_key(const BakeConfig& config, Backend backend, const DensityVolume* volume = nullptr);

// What a lookup found.
struct CacheLookup {
    enum class State { hit, missing, corrupt };
    State state = State::missing;
    std::vector<std::byte> bytes; // on a hit: the entry's bytes, verified against its digest
    std::string problem;          // when corrupt: what is wrong, naming the entry
};

// A cache directory: entry DIR/<key>.exr, digest DIR/<key>.sha256 (one sha256sum line for the entry).
class BakeCache {
public:
    // Creates the directory when it is missing. Throws pelt::Error naming it when it is not usable.
    explicit BakeCache(std::filesystem::path directory);

    const std::filesystem::path& directory() const { return directory_; }
    std::filesystem::path entry_path(std::string_view key) const;
    std::filesystem::path digest_path(std::string_view key) const;

    // Reads the entry and its digest; a digest that is missing, unreadable or does not match the entry's
    // bytes makes the entry corrupt. No entry: missing. Throws only for a key that is not a key.
    CacheLookup lookup(std::string_view key) const;

    // lookup(), then a hit's bytes read as a bake file into `bake`; an entry that does not read as one is
    // corrupt too.
    CacheLookup load(std::string_view key, BakeResult& bake) const;

    // Writes the entry, then its digest, each to a temporary renamed into place (so a reader sees either
    // a whole file or none, and an entry whose digest is not yet written is not a hit). Replaces an
    // existing entry. Throws pelt::Error naming the file on failure.
    void store(std::string_view key, std::span<const std::byte> bytes) const;
    // Writes the bake as the entry (write_bake_file), then the digest of the bytes written.
    void store(std::string_view key, const BakeResult& bake) const;

private:
    std::filesystem::path directory_;
};

// Where `pelt render` keeps its cache: $PELT_CACHE_DIR, else $XDG_CACHE_HOME/pelt, else
// $HOME/.cache/pelt, the first of them set and not empty; nullopt when none is.
std::optional<std::filesystem::path> default_cache_directory();

} // namespace pelt::bake
