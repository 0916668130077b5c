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
// l = 1 .. L-1 zh.<l>.g, zh.<l>.x, zh.<l>.y, zh.<l>.z. Pixel (x, y) of part k is voxel (x, y, k).
// String attributes pelt:config (the resolved config, JSON), pelt:conventions; int attribute
// pelt:format_version.
inline constexpr int bake_format_version = 1;

// Writes to a temporary file beside `path` and renames it, so a failure leaves no partial output.
void write_bake_file(const std::filesystem::path& path, const BakeResult& bake);

// Reads a bake file written by write_bake_file. Throws pelt::Error naming the file and what is wrong.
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

// A human-readable summary for `pelt info`: size, bands, config, per-channel value ranges.
std::string summarize_bake_file(const std::filesystem::path& path);

} // namespace pelt::bake
