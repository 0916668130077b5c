#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "pelt/bake/bake_result.h"

namespace pelt::bake {

// The bake file (docs/bake.md "File format"): a multi-part OpenEXR, one part per level z = 0 .. Z-1,
// named "level.<k>", X x Y pixels, float32 channels density, sh.0 .. sh.<L*L-1>, zh.0.g and for
// l = 1 .. L-1 zh.<l>.g, zh.<l>.x, zh.<l>.y, zh.<l>.z, when the bake has a tint tint.value, tint.hue, and
// when it has a hair direction direction.x, direction.y.
// With transfer.direct_map M > 0 parts Z .. 2Z - 1 follow, named "direct.<k>", (X M) x (Y M) pixels, one
// half-float channel T: pixel (x M + a, y M + b) of part Z + k is texel (a, b) of voxel (x, y, k)'s
// direct-light map (pelt/bake/direct_map.h).
// Pixel (x, y) of part k is voxel (x, y, k). String attributes pelt:config (the resolved config, JSON),
// pelt:conventions; int attribute pelt:format_version.
// Version 2 added the tint: the config's hair.tint and the tint channels (optional: a bake without a tint
// has none). Version 1 files, which have neither, are still read (with a neutral tint). Version 3 added the
// hair direction (optional like the tint); files of versions 1 and 2 read with none (straight up). Version 4
// added transfer.direct_map and its parts; files of versions 1 to 3 read with none (direct_map 0).
inline constexpr int bake_format_version = 4;
inline constexpr int bake_format_oldest_readable = 1;

// Writes to a temporary file beside `path` and renames it, so a failure leaves no partial output. An empty
// bake.tint writes no tint channels (the file reads back as neutral); a tint that is not finite, has a
// value <= 0 or |hue| > 0.5 is an error naming the voxel, and nothing is written; so is a hair direction
// that is not the finite x and y of a unit vector. An empty bake.direction writes no direction channels.
void write_bake_file(const std::filesystem::path& path, const BakeResult& bake);

// Reads a bake file written by write_bake_file. Throws pelt::Error naming the file and what is wrong (for
// a tint: the part and the voxel). A file without tint channels (written before they existed, or from a
// density volume) reads with an empty, i.e. neutral, tint; one without direction channels with an empty,
// i.e. straight up, hair direction.
BakeResult read_bake_file(const std::filesystem::path& path);

// The same from a bake file's bytes in memory (a verified cache entry); `name` stands for the file in
// errors and picks the reader by its extension.
BakeResult read_bake_file(std::span<const std::byte> bytes, const std::filesystem::path& name);

// A user's density volume for `pelt bake --volume`: the bake layout's `density` channel, one part per
// level (other channels are ignored). size is {X, Y, Z}.
struct DensityVolume {
    std::array<uint32_t, 3> size{0, 0, 0};
    std::vector<float> density;
};
DensityVolume read_density_volume(const std::filesystem::path& path);

// A human-readable summary for `pelt info`: size, bands, config, per-channel value ranges (the tint's, or
// "tint: none (neutral)").
std::string summarize_bake_file(const std::filesystem::path& path);

} // namespace pelt::bake
