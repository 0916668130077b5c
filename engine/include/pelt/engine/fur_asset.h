#pragma once

// A baked fur volume as GPU textures (docs/rendering.md "Fur textures and precision"): what the shell
// shader samples. One array layer per level z = 0 (skin) .. Z-1, each X x Y texels, in four 2D array
// textures packed so that a fragment needs few fetches (each filtered fetch costs about the same whatever
// its channel count on a software rasterizer; docs/rendering.md "Per-fragment cost"):
//   density       RG (float32, float16 or 8-bit: RG8_UNORM), Z layers: layer k = (density, g*_0) of level
//                 k. The fill pass reads it too, so the fill-rate floor pays the same first fetch.
//   coefficients  RGBA (float32, float16 or 8-bit: RGBA8_SNORM), Z * G layers, G = max(1, ceil((bands - 1)
//                 / 4)): layer q Z + k holds g*_l for l = 4q + 1 .. 4q + 4 of level k (0 past the last band).
//   axes          the unit axes of the lobes l = 1 .. bands-1, either as unit vectors (RGBA float32/float16/
//                 RGBA8_SNORM, xyz, w = 0; one lobe per layer group: layer (l - 1) Z + k) or octahedrally
//                 encoded (shaders/common/octahedral.h: RGBA16_SNORM or RGBA8_SNORM, two lobes per texel:
//                 layer p Z + k holds lobe 2p + 1 in RG and lobe 2p + 2 in BA; decode with oct_decode).
//                 Padding past the last band is the axis +z. At least one layer group (a single band has
//                 none).
//   hair          RGBA16_SFLOAT whatever the storage options, Z layers: layer k = (value, hue, x, y) of level
//                 k: the per-hair colour variation (docs/bake.md "Tint"; apply with fur_tint in
//                 shaders/common/tint.h), (1, 0), neutral, for a bake without tint; and the hair direction's
//                 x and y (docs/bake.md "Hair direction"; to a unit vector with hair_direction in
//                 shaders/common/highlight.h), (0, 0), straight up, for a bake without one.
// 8-bit storage holds g*_l / s_l (per-band scales s_l, FurTextures::coefficient_scales); the shader
// multiplies by s_l after the fetch (ShellFrame::storage_scale). The density is stored as is.
// A lobe's SH coefficients are g*_l Y_lm(axis), as in bake::BakeResult and shaders/common/shading.h.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include <vulkan/vulkan.h>

#include "pelt/bake/bake_result.h"
#include "pelt/core/enum_names.h"
#include "pelt/engine/direct_light.h"
#include "pelt/gpu/image.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::engine {

// unorm8: the density and g*_0 / s_0 in RG8_UNORM, g*_l / s_l in RGBA8_SNORM (to_string: "8-bit").
enum class Precision { float32, float16, unorm8 };
enum class AxisEncoding { unit_vector, octahedral16, octahedral8 };

// Their names in `pelt render --storage/--axes`, its --timings JSON and pelt-bench's tables.
inline constexpr EnumNames<Precision, 3> precision_names{
    {{Precision::float32, "float32"}, {Precision::float16, "float16"}, {Precision::unorm8, "8-bit"}}};
inline constexpr EnumNames<AxisEncoding, 3> axis_encoding_names{{{AxisEncoding::unit_vector, "unit"},
                                                                 {AxisEncoding::octahedral16, "oct16"},
                                                                 {AxisEncoding::octahedral8, "oct8"}}};

const char* to_string(Precision precision);
const char* to_string(AxisEncoding axes);

// How the fur's textures store their values. The defaults are the smallest storage whose band-4 lobe error
// stays under 1e-3 of the lobe's magnitude on the default bake (measured by tests/unit/fur_storage_test.cpp,
// table in docs/rendering.md "Fur textures and precision").
struct StorageOptions {
    Precision precision = Precision::float16; // density, g* and unit-vector axes (unorm8: RGBA8_SNORM)
    AxisEncoding axes = AxisEncoding::octahedral16;
};

// One texture's contents as uploaded: layer-major, tightly packed texels of `format`.
struct FurTexture {
    VkFormat format = VK_FORMAT_UNDEFINED;
    uint32_t layers = 0;
    std::vector<std::byte> texels;
};

// The most bands a fur can have: the length of the scale arrays; equals shader::SH_MAX_BANDS.
inline constexpr uint32_t fur_max_bands = 8;

// The CPU side of the encoding: the exact bits the GPU textures hold.
struct FurTextures {
    uint32_t width = 0;  // X
    uint32_t height = 0; // Y
    uint32_t levels = 0; // Z
    uint32_t bands = 0;  // L
    StorageOptions storage;
    FurTexture density;
    FurTexture coefficients;
    FurTexture axes;
    FurTexture hair; // RGBA16_SFLOAT (tint value, hue, direction x, y), `levels` layers
    // s_l, l = 0 .. 7: what a fetched g*_l is multiplied by. 8-bit storage: the largest |g*_l| over the
    // voxels (1 where all are 0 and past the last band), so the codes span the format's range; float
    // storage: 1 (exact, so the float path reads the texel as is).
    std::array<float, fur_max_bands> coefficient_scales{1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f};
    // Layer groups (of Z layers each) of the coefficient and axis textures.
    uint32_t coefficient_groups() const;
    uint32_t axis_groups() const;
    std::size_t byte_size() const {
        return density.texels.size() + coefficients.texels.size() + axes.texels.size() + hair.texels.size();
    }
};

// Throws pelt::Error naming the field when the bake's arrays do not match its config; with float16
// storage when a value does not fit float16 (|x| > 65504, or not finite), naming the voxel; with 8-bit
// storage when a density is outside [0, 1], a g*_0 is negative or a value is not finite, naming the voxel
// and the value (nothing is clamped); when the bake's tint has a value that float16 does not hold, or its
// hair direction is not a unit vector's (x, y), naming the voxel. 8-bit codes are rounded to nearest: a
// decoded g*_l is within s_l / 254 of the bake's (SNORM step s_l / 127), g*_0 within s_0 / 510 and the
// density within 1 / 510 (UNORM step 1 / 255), up to float rounding (docs/rendering.md "Fur textures and
// precision").
FurTextures encode_fur_textures(const bake::BakeResult& bake, const StorageOptions& storage);
// What a shader reads back from the textures (nearest texel), on the CPU: the density per voxel and the
// lobes in bake::BakeResult's layout (g*_0, then (g*_l, x, y, z) for l = 1 .. L-1, axes decoded to unit
// vectors exactly as the shaders decode them). 8-bit codes decode as Vulkan's conversions do (UNORM c /
// 255, SNORM max(c / 127, -1), in float), then times s_l, as the shader multiplies them.
std::vector<float> decode_density(const FurTextures& textures);
std::vector<float> decode_lobes(const FurTextures& textures);
// The tint per voxel as the shader reads it (float16 values): (value, hue), 2 floats per voxel.
std::vector<float> decode_tint(const FurTextures& textures);
// The hair direction per voxel as the shader reads it (float16 values): (x, y), 2 floats per voxel.
std::vector<float> decode_direction(const FurTextures& textures);

// The most bends a fur asset holds (FurAsset's bends): the shell renderer blends two per fragment.
inline constexpr uint32_t fur_max_bends = 2;

// The fur's textures on the GPU, with a repeating linear sampler. Move-only (it owns images).
//
// Bends (docs/rendering.md "Bends"): the same fur baked at up to fur_max_bends curvatures
// (transfer.curvature, docs/bake.md "Curvature"), ascending. The shell renderer blends the radiance of two
// per fragment by the surface's own mean curvature (fur_bend_weight in shaders/common/shell_interface.h).
// Each bend has its own density texture (whose g*_0 channel differs; the density is the same), lobe
// coefficients and axes, direct-light fit rows and map; the hair texture is shared. The accessors with a
// `bend` argument take 0 .. bend_count() - 1 (0 by default: a one-bend asset is what it always was).
class FurAsset {
public:
    // Throws pelt::Error for a malformed bake (encode_fur_textures) or a device lacking sampling with
    // linear filtering for one of the formats (naming the format; float16 storage is the usual way out).
    // `direct_off_cap_weight` is the directional lights' fit weight (direct_light_fit_table; the default
    // is the measured one, other values are for measuring it).
    FurAsset(const gpu::Context& ctx, const bake::BakeResult& bake, const StorageOptions& storage = {},
             float direct_off_cap_weight = direct_light_off_cap_weight);
    // One fur at 1 .. fur_max_bends curvatures. Throws pelt::Error, naming the bend and the field, unless
    // the bakes' configs agree in everything but transfer.curvature, which must ascend strictly, and their
    // densities, tints and hair directions are the same (one voxelization).
    FurAsset(const gpu::Context& ctx, std::span<const bake::BakeResult> bends,
             const StorageOptions& storage = {}, float direct_off_cap_weight = direct_light_off_cap_weight);
    // Reads a bake file (bake::read_bake_file) and uploads it.
    static FurAsset load(const gpu::Context& ctx, const std::filesystem::path& bake_file,
                         const StorageOptions& storage = {});

    uint32_t bend_count() const { return uint32_t(bends_.size()); }
    // The bend's transfer.curvature: the fur length times the mean curvature it was baked for.
    float bend_curvature(uint32_t bend) const { return at(bend).curvature; }

    const gpu::Image& density(uint32_t bend = 0) const { return at(bend).density; }
    // The directional lights' fit rows per level (direct_light_fit_table, pelt/engine/direct_light.h): 3 x Z
    // texels of RGBA32F, texel (row, level), read with texelFetch.
    const gpu::Image& direct_fit(uint32_t bend = 0) const { return at(bend).direct_fit; }
    // The direct-light map (bake::BakeResult::direct_map): R16_SFLOAT, Z layers of (X M) x (Y M) texels,
    // texel (x M + a, y M + b) of layer k = map texel (a, b) of voxel (x, y, k), as the bake file's parts
    // (bake_file.h); a 1 x 1 texel of 0 when the bake has none (has_direct_map false).
    const gpu::Image& direct_map(uint32_t bend = 0) const { return at(bend).direct_map; }
    bool has_direct_map() const { return direct_map_size_ > 0; }
    uint32_t direct_map_size() const { return direct_map_size_; } // M, 0 without a map
    // bake::direct_map_horizon of the bend's config, 0 without a map.
    float direct_map_horizon(uint32_t bend = 0) const { return at(bend).direct_map_horizon; }
    const gpu::Image& coefficients(uint32_t bend = 0) const { return at(bend).coefficients; }
    const gpu::Image& axes(uint32_t bend = 0) const { return at(bend).axes; }
    // (tint value, hue, direction x, y) per texel, RGBA16_SFLOAT, one layer per level (FurTextures::hair):
    // multiply the fur's base colour with fur_tint (shaders/common/tint.h); the highlight's fibres run
    // along hair_direction (shaders/common/highlight.h).
    const gpu::Image& hair() const { return hair_; }
    // Whether the bake has a tint (hair()'s tint is neutral, (1, 0), otherwise and the shader skips it).
    bool tinted() const { return tinted_; }
    // Whether the bake has a hair direction (hair()'s is straight up, (0, 0), otherwise).
    bool directed() const { return directed_; }
    // Images are non-const for gpu::read_image, which records their state.
    gpu::Image& density(uint32_t bend = 0) { return at(bend).density; }
    gpu::Image& coefficients(uint32_t bend = 0) { return at(bend).coefficients; }
    gpu::Image& axes(uint32_t bend = 0) { return at(bend).axes; }
    gpu::Image& hair() { return hair_; }
    gpu::Image& direct_fit(uint32_t bend = 0) { return at(bend).direct_fit; }
    gpu::Image& direct_map(uint32_t bend = 0) { return at(bend).direct_map; }
    const gpu::Sampler& sampler() const { return sampler_; }

    StorageOptions storage() const { return storage_; }
    // FurTextures::coefficient_scales of the bend: s_l, the factor of a fetched g*_l (ShellFrame::
    // storage_scale).
    std::array<float, fur_max_bands> coefficient_scales(uint32_t bend = 0) const {
        return at(bend).coefficient_scales;
    }
    uint32_t bands() const { return bands_; }
    std::array<uint32_t, 3> size() const { return size_; } // X, Y, Z
    float tile() const { return tile_; }
    float height() const { return height_; }
    float extinction() const { return extinction_; } // bake config transfer.extinction, r per tile unit
    // Bytes of all textures' texels, every bend's (what the GPU stores, without alignment padding;
    // FurTextures).
    VkDeviceSize texture_bytes() const;
    // Bytes of the direct-light maps' texels, every bend's, 0 without one (M * M half floats a voxel).
    VkDeviceSize direct_map_bytes() const;

private:
    struct Bend {
        float curvature = 0.0f;
        std::array<float, fur_max_bands> coefficient_scales{};
        float direct_map_horizon = 0.0f;
        gpu::Image density;
        gpu::Image coefficients;
        gpu::Image axes;
        gpu::Image direct_fit;
        gpu::Image direct_map;
    };
    // Throws pelt::Error for a bend past the last.
    const Bend& at(uint32_t bend) const;
    Bend& at(uint32_t bend);
    void upload_bend(const gpu::Context& ctx, const bake::BakeResult& bake, const StorageOptions& storage,
                     float direct_off_cap_weight, bool first);
    void upload_direct_map(const gpu::Context& ctx, const bake::BakeResult& bake, VkImageUsageFlags usage,
                           Bend& bend);

    StorageOptions storage_;
    uint32_t bands_ = 0;
    std::array<uint32_t, 3> size_{0, 0, 0};
    float tile_ = 0.0f;
    float height_ = 0.0f;
    float extinction_ = 0.0f;
    bool tinted_ = false;
    bool directed_ = false;
    uint32_t direct_map_size_ = 0;
    std::vector<Bend> bends_;
    gpu::Image hair_;
    gpu::Sampler sampler_;
};

} // namespace pelt::engine
