#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "pelt/core/enum_names.h"

namespace pelt::bake {

// One coat of hair (paper 3.1): `count` hairs per tile with base radius, tip height and curl (the tip's
// horizontal displacement) drawn uniformly from [min, max]. Lengths are in tile units, like the volume.
struct CoatConfig {
    std::string name;
    uint32_t count = 0;
    std::array<float, 2> radius{0.0f, 0.0f};
    std::array<float, 2> length{0.0f, 0.0f};
    std::array<float, 2> curl{0.0f, 0.0f};
};

enum class Sampling { fibonacci, random };
enum class Below { opaque, open };
enum class ZhMode { paper, refined };

// Their names in config files (transfer.sampling, transfer.below, zh.mode).
inline constexpr EnumNames<Sampling, 2> sampling_names{
    {{Sampling::fibonacci, "fibonacci"}, {Sampling::random, "random"}}};
inline constexpr EnumNames<Below, 2> below_names{{{Below::opaque, "opaque"}, {Below::open, "open"}}};
inline constexpr EnumNames<ZhMode, 2> zh_mode_names{{{ZhMode::paper, "paper"}, {ZhMode::refined, "refined"}}};

// The resolved bake configuration. The defaults (docs/bake.md "Config reference") are the paper's setup:
// a 32x32 tile, 16 levels, 5 bands, an undercoat and an overcoat.
struct BakeConfig {
    struct Volume {
        std::array<uint32_t, 3> size{32, 32, 16}; // X, Y, Z voxels; z = 0 at the skin
        float tile = 1.0f;                        // tile width in x and y
        float height = 0.5f;                      // fur height (z extent)
        uint32_t planes = 4;                      // box-filter planes per voxel
    } volume;
    struct Hair {
        uint64_t seed = 1;
        std::vector<CoatConfig> coats; // default_config() fills undercoat and overcoat
        // Per-hair colour variation (docs/bake.md "Tint"): each hair's value (brightness) factor is
        // uniform in [1 - value_jitter, 1 + value_jitter] and its hue shift uniform in [-hue_jitter,
        // +hue_jitter] turns, drawn from a PCG32 stream of its own (seed hair.seed, stream hair_tint_stream
        // in hairs.h), so the tint never changes the hairs' geometry; the value is also multiplied by
        // root_value + (tip_value - root_value) z / tip_height along the hair.
        struct Tint {
            float value_jitter = 0.15f; // [0, 1)
            float hue_jitter = 0.02f;   // [0, 0.5] turns
            float root_value = 0.75f;   // [0.001, 1000]
            float tip_value = 1.1f;     // [0.001, 1000]
        } tint;
    } hair;
    struct Transfer {
        uint32_t bands = 5;        // L, 1..8: L*L coefficients
        uint32_t directions = 512; // N
        Sampling sampling = Sampling::fibonacci;
        uint64_t seed = 1;        // for sampling = random
        float extinction = 32.0f; // r, per unit length
        Below below = Below::opaque;
        float min_transmittance = 1.0e-4f; // 0 disables the early stop
        float max_distance = 8.0f;         // path length cap, tile units
        // The surface the fur grows on, as its curvature times the fur's length, L / R: 0 bakes the paper's
        // flat slab; k in (0, 1] bends the slab over a sphere of radius L / k (convex), each level's rays
        // following the curved shell space (docs/bake.md "Curvature").
        float curvature = 0.0f;
        bool skip_hidden = true; // no transfer for voxels no shell fetch sees (visibility.h)
        // The direct-light map's size M (docs/bake.md "Direct-light map"): per voxel the transmittance
        // towards M x M directions of the cap a light can arrive from, for the renderer's directional
        // lights; 0 bakes none (the renderer then refits the SH transfer for them). 32: measured closest to
        // the reference of 16 and 32 on the plane, the sphere and the torus (docs/accuracy.md "The
        // direct-light map"); 16 bakes in half the time for up to 0.4 dB less.
        uint32_t direct_map = 32;
    } transfer;
    struct Zh {
        ZhMode mode = ZhMode::refined;
        uint32_t candidates = 512; // K, on the hemisphere
    } zh;

    uint64_t voxel_count() const { return uint64_t(volume.size[0]) * volume.size[1] * volume.size[2]; }
    uint32_t coeff_count() const { return transfer.bands * transfer.bands; }
    uint32_t lobe_floats() const { return 1 + 4 * (transfer.bands - 1); }
    // The direct-light map's texels per voxel, M * M (0 without a map).
    uint32_t direct_map_texels() const { return transfer.direct_map * transfer.direct_map; }
};

// The largest bake volume (volume.size, and a `pelt bake --volume` file, checked before its voxels are
// allocated): 4096 voxels an axis and 2^27 voxels (512 MiB of float density) in all.
inline constexpr uint64_t max_volume_axis = 4096;
inline constexpr uint64_t max_volume_voxels = uint64_t(1) << 27;
// The largest direct-light map (transfer.direct_map): 64 x 64 directions a voxel, 2^26 texels in all (128
// MiB of half floats, 256 MiB while the bake holds them as floats).
inline constexpr uint32_t max_direct_map = 64;
inline constexpr uint64_t max_direct_map_texels = uint64_t(1) << 26;

// Limits on JSON read from input (config files, `--set` values, a bake file's pelt:config attribute;
// docs/reliability.md "Limits and checks"). A real config is under 2 KB and 4 levels deep
// (hair.coats[i].radius); the limits are far above that, yet keep every walk over a document shallow and
// its size bounded before anything recurses over it or copies it.
inline constexpr size_t max_json_depth = 64;              // nested arrays and objects
inline constexpr size_t max_json_bytes = size_t(1) << 24; // 16 MiB of text

// Parses JSON text from input named `source` ("'CONFIG.json'", "--set 'hair.seed'", "pelt:config") after
// checking its size against max_json_bytes and its nesting against max_json_depth. The depth is found by
// an iterative scan before parsing, so no input reaches a recursive walk. Throws pelt::Error starting
// with `source` for too much text, too deep a nesting (with line and column) or invalid JSON (likewise).
nlohmann::json parse_json_input(std::string_view text, const std::string& source);

// The built-in default (what `pelt bake` uses without a config file).
BakeConfig default_config();

// Strict parse of a (possibly partial) nested JSON config on top of the defaults. Throws pelt::Error
// naming the dotted key for an unknown key, a wrong type or an out-of-range value.
BakeConfig parse_config(const nlohmann::json& json);

// The full resolved config as nested JSON (every key present); parse_config(to_json(c)) == c.
nlohmann::json to_json(const BakeConfig& config);

// Applies one `--set` assignment "dotted.path=value" to a JSON document: the value is parsed as JSON
// when it parses, else taken as a string; numeric path parts index arrays (hair.coats.1.count=50).
// Throws pelt::Error naming the assignment when it has no '=', the path crosses a non-object, or the
// assignment is longer than max_json_bytes or nests deeper than max_json_depth (path parts plus the
// value's own levels).
void apply_override(nlohmann::json& json, std::string_view assignment);

// Reads CONFIG.json (empty path: none), applies the overrides in order, then parse_config. Errors name
// the file (missing, unreadable, larger than max_json_bytes, deeper than max_json_depth, broken JSON
// with line and column).
BakeConfig load_config(const std::filesystem::path& file, std::span<const std::string> overrides);

} // namespace pelt::bake
