#include "pelt/engine/fur_asset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <span>
#include <sstream>
#include <string>
#include <utility>

#include <glm/gtc/packing.hpp>

#include "common/cxx.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/bake/direct_map.h"
#include "pelt/core/error.h"
#include "pelt/gpu/context.h"

namespace pelt::engine {

static_assert(fur_max_bands == uint32_t(shader::SH_MAX_BANDS));

namespace {

uint32_t axis_bits(AxisEncoding axes) {
    return axes == AxisEncoding::octahedral16 ? 16 : 8;
}

// (density, g*_0): both non-negative, so 8-bit storage spends its codes on [0, 1] (UNORM).
VkFormat pair_format(Precision precision) {
    switch (precision) {
    case Precision::float32:
        return VK_FORMAT_R32G32_SFLOAT;
    case Precision::float16:
        return VK_FORMAT_R16G16_SFLOAT;
    case Precision::unorm8:
        return VK_FORMAT_R8G8_UNORM;
    }
    return VK_FORMAT_UNDEFINED;
}

// g*_l for l >= 1 and unit-vector axes: signed (SNORM in 8 bits).
VkFormat quad_format(Precision precision) {
    switch (precision) {
    case Precision::float32:
        return VK_FORMAT_R32G32B32A32_SFLOAT;
    case Precision::float16:
        return VK_FORMAT_R16G16B16A16_SFLOAT;
    case Precision::unorm8:
        return VK_FORMAT_R8G8B8A8_SNORM;
    }
    return VK_FORMAT_UNDEFINED;
}

VkFormat axis_format(const StorageOptions& storage) {
    switch (storage.axes) {
    case AxisEncoding::unit_vector:
        // RGB formats are rarely sampleable, so xyz pads to RGBA.
        return quad_format(storage.precision);
    case AxisEncoding::octahedral16:
        return VK_FORMAT_R16G16B16A16_SNORM;
    case AxisEncoding::octahedral8:
        return VK_FORMAT_R8G8B8A8_SNORM;
    }
    return VK_FORMAT_UNDEFINED;
}

// Appends one float in the texture's precision: float32 bit for bit, float16 rounded to nearest
// (glm::packHalf1x16, the conversion GLSL's packHalf2x16 performs).
void put_float(std::vector<std::byte>& out, float value, Precision precision) {
    if (precision == Precision::float32) {
        const auto* bytes = reinterpret_cast<const std::byte*>(&value);
        out.insert(out.end(), bytes, bytes + sizeof(float));
    } else {
        const uint16_t half = glm::packHalf1x16(value);
        const auto* bytes = reinterpret_cast<const std::byte*>(&half);
        out.insert(out.end(), bytes, bytes + sizeof(uint16_t));
    }
}

float get_float(const std::byte* texel, Precision precision) {
    if (precision == Precision::float32) {
        float value;
        std::memcpy(&value, texel, sizeof(float));
        return value;
    }
    uint16_t half;
    std::memcpy(&half, texel, sizeof(uint16_t));
    return glm::unpackHalf1x16(half);
}

uint32_t channel_size(Precision precision) {
    switch (precision) {
    case Precision::float32:
        return 4;
    case Precision::float16:
        return 2;
    case Precision::unorm8:
        return 1;
    }
    return 0;
}

// How an 8-bit channel holds its value: UNORM for the non-negative (density, g*_0), SNORM for the rest.
enum class Range { unsigned_unit, signed_unit };

// Appends value / scale in the texture's precision. Float storage ignores the scale (it is 1); 8-bit
// storage rounds to the nearest code (in double, so the rounding is the only error): UNORM c = round(255 x),
// SNORM c = round(127 x), x = value / scale in [0, 1] or [-1, 1] (encode_fur_textures checked it).
void put_channel(std::vector<std::byte>& out, float value, Precision precision, float scale, Range range) {
    if (precision != Precision::unorm8) {
        put_float(out, value, precision);
        return;
    }
    const double x = double(value) / double(scale);
    if (range == Range::unsigned_unit) {
        out.push_back(std::byte(uint8_t(std::lround(x * 255.0))));
    } else {
        out.push_back(std::byte(uint8_t(int8_t(std::lround(x * 127.0)))));
    }
}

// What a shader computes from a channel: the format's conversion to float (Vulkan: UNORM c / 255, SNORM
// max(c / 127, -1)), then times the scale, both in float.
float get_channel(const std::byte* texel, Precision precision, float scale, Range range) {
    if (precision != Precision::unorm8) {
        return get_float(texel, precision) * scale;
    }
    const uint8_t code = std::to_integer<uint8_t>(*texel);
    const float x =
        range == Range::unsigned_unit ? float(code) / 255.0f : std::max(float(int8_t(code)) / 127.0f, -1.0f);
    return x * scale;
}

std::string format_value(float value) {
    std::ostringstream text;
    text.precision(9); // every float reads back as itself
    text << value;
    return text.str();
}

// "voxel v (i, j, k)": the index and the texel (i, j) of level k.
std::string voxel_name(const bake::BakeConfig& config, uint64_t v) {
    const uint64_t x = config.volume.size[0];
    const uint64_t y = config.volume.size[1];
    return "voxel " + std::to_string(v) + " (" + std::to_string(v % x) + ", " + std::to_string(v / x % y) +
           ", " + std::to_string(v / (x * y)) + ")";
}

// 8-bit storage holds the density as a coverage in [0, 1], g*_0 / s_0 in [0, 1] and the unit axes' xyz in
// [-1, 1]; anything else is refused, naming the voxel and the value, rather than clamped.
void check_unorm8(const bake::BakeResult& bake, const StorageOptions& storage) {
    const bake::BakeConfig& config = bake.config;
    const uint32_t stride = config.lobe_floats();
    const auto refuse = [&](uint64_t v, const std::string& what, float value, const std::string& why) {
        throw Error("FurAsset: " + what + " value " + format_value(value) + " of " + voxel_name(config, v) +
                    " " + why + "; use Precision::float16 or float32");
    };
    for (uint64_t v = 0; v < config.voxel_count(); ++v) {
        const float density = bake.density[v];
        if (!(density >= 0.0f && density <= 1.0f)) {
            refuse(v, "density", density, "is outside [0, 1], which 8-bit storage (RG8_UNORM) holds");
        }
        const float* lobe = &bake.lobes[v * stride];
        if (!(lobe[0] >= 0.0f) || !std::isfinite(lobe[0])) {
            refuse(v, "g*_0", lobe[0],
                   "is negative or not finite, which 8-bit storage (RG8_UNORM) cannot hold");
        }
        for (uint32_t l = 1; l < config.transfer.bands; ++l) {
            const float* band = lobe + 1 + 4 * (l - 1);
            if (!std::isfinite(band[0])) {
                refuse(v, "g*_" + std::to_string(l), band[0], "is not finite");
            }
            // A unit axis's components round to codes within +-127; one that would not is no unit axis.
            for (int c = 1; c <= 3 && storage.axes == AxisEncoding::unit_vector; ++c) {
                if (!(std::abs(band[c]) < 1.0f + 1.0f / 254.0f)) {
                    refuse(v, "lobe " + std::to_string(l) + " axis", band[c],
                           "is not a unit vector's component, which 8-bit storage (RGBA8_SNORM) holds");
                }
            }
        }
    }
}

void put_octahedral(std::vector<std::byte>& out, glm::vec3 axis, uint32_t bits) {
    const glm::vec2 q = shader::oct_quantize(shader::oct_encode(axis), int(bits));
    if (bits == 16) {
        const int16_t packed[2] = {int16_t(q.x), int16_t(q.y)};
        const auto* bytes = reinterpret_cast<const std::byte*>(packed);
        out.insert(out.end(), bytes, bytes + sizeof(packed));
    } else {
        const int8_t packed[2] = {int8_t(q.x), int8_t(q.y)};
        const auto* bytes = reinterpret_cast<const std::byte*>(packed);
        out.insert(out.end(), bytes, bytes + sizeof(packed));
    }
}

glm::vec3 get_octahedral(const std::byte* texel, uint32_t bits) {
    glm::vec2 q;
    if (bits == 16) {
        int16_t packed[2];
        std::memcpy(packed, texel, sizeof(packed));
        q = glm::vec2(packed[0], packed[1]);
    } else {
        int8_t packed[2];
        std::memcpy(packed, texel, sizeof(packed));
        q = glm::vec2(packed[0], packed[1]);
    }
    return shader::oct_decode(shader::oct_dequantize(q, int(bits)));
}

void check_bake(const bake::BakeResult& bake) {
    const bake::BakeConfig& config = bake.config;
    const uint64_t voxels = config.voxel_count();
    if (voxels == 0 || config.transfer.bands < 1 || config.transfer.bands > uint32_t(shader::SH_MAX_BANDS)) {
        throw Error("FurAsset: bake config has " + std::to_string(voxels) + " voxels and " +
                    std::to_string(config.transfer.bands) + " bands (expected > 0 voxels, 1 .. 8 bands)");
    }
    if (bake.density.size() != voxels) {
        throw Error("FurAsset: bake density has " + std::to_string(bake.density.size()) +
                    " values, expected " + std::to_string(voxels));
    }
    if (bake.lobes.size() != voxels * config.lobe_floats()) {
        throw Error("FurAsset: bake lobes has " + std::to_string(bake.lobes.size()) + " values, expected " +
                    std::to_string(voxels * config.lobe_floats()));
    }
    if (bake.has_tint() && bake.tint.size() != voxels * 2) {
        throw Error("FurAsset: bake tint has " + std::to_string(bake.tint.size()) + " values, expected " +
                    std::to_string(voxels * 2) + " (or none)");
    }
    if (bake.has_direction() && bake.direction.size() != voxels * 2) {
        throw Error("FurAsset: bake hair direction has " + std::to_string(bake.direction.size()) +
                    " values, expected " + std::to_string(voxels * 2) + " (or none)");
    }
}

// The hair texture: RGBA16_SFLOAT (value, hue, x, y) in voxel order, (1, 0) without a tint, (0, 0) without
// a hair direction. A value that float16 does not hold (or a tint that is no tint, or a direction that is
// no unit vector's (x, y), bake_result.h) is refused, naming the voxel.
FurTexture encode_hair(const bake::BakeResult& bake) {
    FurTexture hair;
    hair.format = VK_FORMAT_R16G16B16A16_SFLOAT;
    hair.layers = bake.config.volume.size[2];
    const uint64_t voxels = bake.config.voxel_count();
    hair.texels.reserve(voxels * 4 * sizeof(uint16_t));
    for (uint64_t v = 0; v < voxels; ++v) {
        const float value = bake.tint_value(v);
        const float hue = bake.tint_hue(v);
        if (!(value > 0.0f && value <= 65504.0f) || !(std::abs(hue) <= 0.5f)) {
            throw Error("FurAsset: tint (" + format_value(value) + ", " + format_value(hue) + ") of " +
                        voxel_name(bake.config, v) +
                        " is not a tint float16 holds (expected 0 < value <= 65504, |hue| <= 0.5)");
        }
        const float x = bake.direction_x(v);
        const float y = bake.direction_y(v);
        if (!bake::is_hair_direction(x, y)) {
            throw Error("FurAsset: hair direction (" + format_value(x) + ", " + format_value(y) + ") of " +
                        voxel_name(bake.config, v) +
                        " is not a unit vector's (x, y) (expected x^2 + y^2 <= 1)");
        }
        put_float(hair.texels, value, Precision::float16);
        put_float(hair.texels, hue, Precision::float16);
        put_float(hair.texels, x, Precision::float16);
        put_float(hair.texels, y, Precision::float16);
    }
    return hair;
}

} // namespace

// The tables' names are string literals, so their data() is null-terminated.
const char* to_string(Precision precision) {
    return enum_to_name(precision_names, precision).data();
}

const char* to_string(AxisEncoding axes) {
    return enum_to_name(axis_encoding_names, axes).data();
}

uint32_t FurTextures::coefficient_groups() const {
    return std::max((bands + 2) / 4, 1u); // ceil((bands - 1) / 4), at least one
}

uint32_t FurTextures::axis_groups() const {
    const uint32_t lobes = bands - 1;
    const uint32_t per_texel = storage.axes == AxisEncoding::unit_vector ? 1 : 2;
    return std::max((lobes + per_texel - 1) / per_texel, 1u);
}

FurTextures encode_fur_textures(const bake::BakeResult& bake, const StorageOptions& storage) {
    check_bake(bake);
    if (storage.precision == Precision::float16) {
        // float16's largest finite value; a larger one would be stored as infinity, and nothing is clamped.
        constexpr float half_max = 65504.0f;
        const auto check = [&](const std::vector<float>& values, const char* what, uint32_t per_voxel) {
            for (size_t i = 0; i < values.size(); ++i) {
                if (!(std::abs(values[i]) <= half_max)) {
                    throw Error(std::string("FurAsset: ") + what + " value " + std::to_string(values[i]) +
                                " of voxel " + std::to_string(i / per_voxel) +
                                " does not fit float16 storage (|x| <= 65504); use Precision::float32");
                }
            }
        };
        check(bake.density, "density", 1);
        check(bake.lobes, "lobe", bake.config.lobe_floats());
    } else if (storage.precision == Precision::unorm8) {
        check_unorm8(bake, storage);
    }
    const bake::BakeConfig& config = bake.config;
    FurTextures t;
    t.width = config.volume.size[0];
    t.height = config.volume.size[1];
    t.levels = config.volume.size[2];
    t.bands = config.transfer.bands;
    t.storage = storage;
    const uint64_t voxels = config.voxel_count();
    const uint32_t lobe_floats = config.lobe_floats();
    const Precision precision = storage.precision;
    // g*_l of voxel v, 0 past the last band (padding of the last group).
    const auto g = [&](uint64_t v, uint32_t l) {
        return l < t.bands ? bake.lobes[v * lobe_floats + (l == 0 ? 0 : 1 + 4 * (l - 1))] : 0.0f;
    };
    if (precision == Precision::unorm8) {
        // s_l = max |g*_l|, so the largest value takes the format's largest code.
        for (uint32_t l = 0; l < t.bands; ++l) {
            float largest = 0.0f;
            for (uint64_t v = 0; v < voxels; ++v) {
                largest = std::max(largest, std::abs(g(v, l)));
            }
            t.coefficient_scales[l] = largest > 0.0f ? largest : 1.0f;
        }
    }
    const auto scale = [&](uint32_t l) { return l < fur_max_bands ? t.coefficient_scales[l] : 1.0f; };
    const auto axis = [&](uint64_t v, uint32_t l) {
        if (l >= t.bands) {
            return glm::vec3(0.0f, 0.0f, 1.0f); // padding: any unit axis, its g* is 0
        }
        const float* lobe = &bake.lobes[v * lobe_floats + 1 + 4 * (l - 1)];
        return glm::vec3(lobe[1], lobe[2], lobe[3]);
    };

    // Voxel (i, j, k) is element (k Y + j) X + i: level-major already, so texel order is voxel order
    // within a group of Z layers.
    t.density.format = pair_format(precision);
    t.density.layers = t.levels;
    t.density.texels.reserve(voxels * 2 * channel_size(precision));
    for (uint64_t v = 0; v < voxels; ++v) {
        put_channel(t.density.texels, bake.density[v], precision, 1.0f, Range::unsigned_unit);
        put_channel(t.density.texels, g(v, 0), precision, scale(0), Range::unsigned_unit);
    }

    t.coefficients.format = quad_format(precision);
    t.coefficients.layers = t.levels * t.coefficient_groups();
    t.coefficients.texels.reserve(voxels * t.coefficient_groups() * 4 * channel_size(precision));
    for (uint32_t q = 0; q < t.coefficient_groups(); ++q) {
        for (uint64_t v = 0; v < voxels; ++v) {
            for (uint32_t c = 0; c < 4; ++c) {
                const uint32_t l = 1 + 4 * q + c;
                put_channel(t.coefficients.texels, g(v, l), precision, scale(l), Range::signed_unit);
            }
        }
    }

    t.axes.format = axis_format(storage);
    t.axes.layers = t.levels * t.axis_groups();
    t.axes.texels.reserve(voxels * t.axis_groups() * gpu::format_texel_size(t.axes.format));
    for (uint32_t p = 0; p < t.axis_groups(); ++p) {
        for (uint64_t v = 0; v < voxels; ++v) {
            if (storage.axes == AxisEncoding::unit_vector) {
                const glm::vec3 a = axis(v, 1 + p);
                for (int c = 0; c < 3; ++c) {
                    put_channel(t.axes.texels, a[c], precision, 1.0f, Range::signed_unit);
                }
                put_channel(t.axes.texels, 0.0f, precision, 1.0f, Range::signed_unit);
            } else {
                put_octahedral(t.axes.texels, axis(v, 1 + 2 * p), axis_bits(storage.axes));
                put_octahedral(t.axes.texels, axis(v, 2 + 2 * p), axis_bits(storage.axes));
            }
        }
    }
    t.hair = encode_hair(bake);
    return t;
}

std::vector<float> decode_density(const FurTextures& t) {
    const Precision precision = t.storage.precision;
    const uint64_t voxels = uint64_t(t.width) * t.height * t.levels;
    std::vector<float> density(voxels);
    for (uint64_t v = 0; v < voxels; ++v) {
        density[v] = get_channel(&t.density.texels[v * 2 * channel_size(precision)], precision, 1.0f,
                                 Range::unsigned_unit);
    }
    return density;
}

std::vector<float> decode_lobes(const FurTextures& t) {
    const Precision precision = t.storage.precision;
    const uint32_t size = channel_size(precision);
    const uint64_t voxels = uint64_t(t.width) * t.height * t.levels;
    const uint32_t lobe_floats = 1 + 4 * (t.bands - 1);
    const uint32_t axis_texel = gpu::format_texel_size(t.axes.format);
    const uint32_t oct_bytes = axis_texel / 2; // one encoded axis: half an RGBA SNORM texel
    std::vector<float> lobes(voxels * lobe_floats);
    for (uint64_t v = 0; v < voxels; ++v) {
        float* lobe = &lobes[v * lobe_floats];
        lobe[0] = get_channel(&t.density.texels[(v * 2 + 1) * size], precision, t.coefficient_scales[0],
                              Range::unsigned_unit);
        for (uint32_t l = 1; l < t.bands; ++l) {
            const uint32_t q = (l - 1) / 4;
            const uint32_t c = (l - 1) % 4;
            float* band = lobe + 1 + 4 * (l - 1);
            band[0] = get_channel(&t.coefficients.texels[((q * voxels + v) * 4 + c) * size], precision,
                                  t.coefficient_scales[l], Range::signed_unit);
            glm::vec3 axis;
            if (t.storage.axes == AxisEncoding::unit_vector) {
                const std::byte* texel = &t.axes.texels[((l - 1) * voxels + v) * axis_texel];
                for (int k = 0; k < 3; ++k) {
                    axis[k] = get_channel(texel + k * size, precision, 1.0f, Range::signed_unit);
                }
            } else {
                const uint32_t p = (l - 1) / 2;
                const std::byte* texel =
                    &t.axes.texels[(p * voxels + v) * axis_texel + ((l - 1) % 2) * oct_bytes];
                axis = get_octahedral(texel, axis_bits(t.storage.axes));
            }
            for (int k = 0; k < 3; ++k) {
                band[1 + k] = axis[k];
            }
        }
    }
    return lobes;
}

namespace {

// Channels first and first + 1 of every voxel's hair texel, as float.
std::vector<float> decode_hair_pair(const FurTextures& t, uint32_t first) {
    const uint64_t voxels = uint64_t(t.width) * t.height * t.levels;
    std::vector<float> values(voxels * 2);
    for (uint64_t v = 0; v < voxels; ++v) {
        for (uint32_t c = 0; c < 2; ++c) {
            values[2 * v + c] =
                get_float(&t.hair.texels[(4 * v + first + c) * sizeof(uint16_t)], Precision::float16);
        }
    }
    return values;
}

} // namespace

std::vector<float> decode_tint(const FurTextures& t) {
    return decode_hair_pair(t, 0);
}

std::vector<float> decode_direction(const FurTextures& t) {
    return decode_hair_pair(t, 2);
}

FurAsset::FurAsset(const gpu::Context& ctx, const bake::BakeResult& bake, const StorageOptions& storage,
                   float direct_off_cap_weight)
    : FurAsset(ctx, std::span<const bake::BakeResult>(&bake, 1), storage, direct_off_cap_weight) {}

FurAsset::FurAsset(const gpu::Context& ctx, std::span<const bake::BakeResult> bends,
                   const StorageOptions& storage, float direct_off_cap_weight)
    : storage_(storage) {
    if (bends.empty() || bends.size() > fur_max_bends) {
        throw Error("FurAsset: expected 1 to " + std::to_string(fur_max_bends) + " bends, got " +
                    std::to_string(bends.size()));
    }
    const bake::BakeResult& first = bends.front();
    bands_ = first.config.transfer.bands;
    size_ = first.config.volume.size;
    tile_ = first.config.volume.tile;
    height_ = first.config.volume.height;
    extinction_ = first.config.transfer.extinction;
    tinted_ = first.has_tint();
    directed_ = first.has_direction();
    for (size_t b = 1; b < bends.size(); ++b) {
        const bake::BakeResult& bend = bends[b];
        const std::string name = "FurAsset: bend " + std::to_string(b);
        const float previous = bends[b - 1].config.transfer.curvature;
        if (!(bend.config.transfer.curvature > previous)) {
            throw Error(name + " has transfer.curvature " + std::to_string(bend.config.transfer.curvature) +
                        "; the bends' curvatures must ascend (bend " + std::to_string(b - 1) + " has " +
                        std::to_string(previous) + ")");
        }
        bake::BakeConfig same = bend.config;
        same.transfer.curvature = first.config.transfer.curvature;
        if (bake::to_json(same) != bake::to_json(first.config)) {
            throw Error(name + "'s config differs from bend 0's in more than transfer.curvature");
        }
        if (bend.density != first.density || bend.tint != first.tint || bend.direction != first.direction) {
            throw Error(name + "'s " +
                        std::string(bend.density != first.density ? "density"
                                    : bend.tint != first.tint     ? "tint"
                                                                  : "hair direction") +
                        " differs from bend 0's: the bends must share one voxelization");
        }
    }
    for (size_t b = 0; b < bends.size(); ++b) {
        upload_bend(ctx, bends[b], storage, direct_off_cap_weight, b == 0);
    }
    sampler_ = gpu::Sampler(ctx, "fur sampler");
}

void FurAsset::upload_bend(const gpu::Context& ctx, const bake::BakeResult& bake,
                           const StorageOptions& storage, float direct_off_cap_weight, bool first) {
    const FurTextures textures = encode_fur_textures(bake, storage);
    Bend& bend = bends_.emplace_back();
    bend.curvature = bake.config.transfer.curvature;
    bend.coefficient_scales = textures.coefficient_scales;
    // TRANSFER_SRC lets tests (and tools) read the textures back.
    const VkImageUsageFlags usage =
        VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
    const auto make = [&](const FurTexture& texture, const char* name) {
        // The shells sample between texels; without linear filtering the fur would show its voxels.
        gpu::require_format_features(ctx, texture.format, VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT,
                                     (std::string("FurAsset ") + name).c_str());
        gpu::Image image(ctx, {.width = textures.width,
                               .height = textures.height,
                               .layers = texture.layers,
                               .format = texture.format,
                               .usage = usage,
                               .name = name});
        gpu::upload_image(ctx, image, texture.texels, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
        return image;
    };
    bend.density = make(textures.density, "fur density");
    bend.coefficients = make(textures.coefficients, "fur lobe coefficients");
    bend.axes = make(textures.axes, "fur lobe axes");
    if (first) {
        hair_ = make(textures.hair, "fur hair");
    }
    std::vector<glm::vec4> fit = direct_light_fit_table(bake.config, direct_off_cap_weight);
    // The column the open edges read beside each level's fit (shaders/common/direct_light.h).
    const std::vector<glm::vec2> column = fur_column(bake);
    for (size_t k = 0; k < column.size(); ++k) {
        glm::vec4& row = fit[k * std::tuple_size_v<DirectLightFit> + size_t(shader::DIRECT_COLUMN_ROW)];
        row.z = column[k].x;
        row.w = column[k].y;
    }
    bend.direct_fit = gpu::Image(ctx, {.width = uint32_t(std::tuple_size_v<DirectLightFit>),
                                       .height = bake.config.volume.size[2],
                                       .format = VK_FORMAT_R32G32B32A32_SFLOAT,
                                       .usage = usage,
                                       .name = "fur direct-light fit"});
    gpu::upload_image(ctx, bend.direct_fit, std::as_bytes(std::span(fit)),
                      VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    upload_direct_map(ctx, bake, usage, bend);
}

const FurAsset::Bend& FurAsset::at(uint32_t bend) const {
    if (bend >= bends_.size()) {
        throw Error("FurAsset: bend " + std::to_string(bend) + " of " + std::to_string(bends_.size()));
    }
    return bends_[bend];
}

FurAsset::Bend& FurAsset::at(uint32_t bend) {
    return const_cast<Bend&>(std::as_const(*this).at(bend));
}

void FurAsset::upload_direct_map(const gpu::Context& ctx, const bake::BakeResult& bake,
                                 VkImageUsageFlags usage, Bend& bend) {
    const bake::BakeConfig& config = bake.config;
    const uint32_t m = bake.has_direct_map() ? config.transfer.direct_map : 0;
    if (m > 0 && bake.direct_map.size() != config.voxel_count() * config.direct_map_texels()) {
        throw Error("FurAsset: direct_map has " + std::to_string(bake.direct_map.size()) +
                    " values, expected " + std::to_string(config.voxel_count() * config.direct_map_texels()) +
                    " for the config");
    }
    const auto [X, Y, Z] = config.volume.size;
    const uint32_t width = m > 0 ? X * m : 1;
    const uint32_t height = m > 0 ? Y * m : 1;
    const uint32_t layers = m > 0 ? Z : 1;
    const VkPhysicalDeviceLimits& limits = ctx.properties().limits;
    if (width > limits.maxImageDimension2D || height > limits.maxImageDimension2D ||
        layers > limits.maxImageArrayLayers) {
        throw Error("FurAsset: the direct-light map needs a " + std::to_string(width) + " x " +
                    std::to_string(height) + " x " + std::to_string(layers) +
                    " image array; the device's limits are " + std::to_string(limits.maxImageDimension2D) +
                    " a side and " + std::to_string(limits.maxImageArrayLayers) +
                    " layers (a smaller transfer.direct_map fits)");
    }
    gpu::require_format_features(ctx, VK_FORMAT_R16_SFLOAT, VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT,
                                 "FurAsset direct-light map");
    std::vector<uint16_t> texels(size_t(width) * height * layers, 0);
    for (uint32_t k = 0; k < Z && m > 0; ++k) {
        const std::vector<float> level = bake::direct_map_level_image(bake, k);
        std::transform(level.begin(), level.end(), texels.begin() + ptrdiff_t(size_t(k) * width * height),
                       [](float t) { return uint16_t(glm::packHalf1x16(t)); });
    }
    bend.direct_map = gpu::Image(ctx, {.width = width,
                                       .height = height,
                                       .layers = layers,
                                       .format = VK_FORMAT_R16_SFLOAT,
                                       .usage = usage,
                                       .name = "fur direct-light map"});
    gpu::upload_image(ctx, bend.direct_map, std::as_bytes(std::span(texels)),
                      VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
    direct_map_size_ = m;
    bend.direct_map_horizon = m > 0 ? bake::direct_map_horizon(config) : 0.0f;
}

FurAsset FurAsset::load(const gpu::Context& ctx, const std::filesystem::path& bake_file,
                        const StorageOptions& storage) {
    return FurAsset(ctx, bake::read_bake_file(bake_file), storage);
}

VkDeviceSize FurAsset::texture_bytes() const {
    VkDeviceSize bytes = hair_.byte_size();
    for (const Bend& bend : bends_) {
        bytes += bend.density.byte_size() + bend.coefficients.byte_size() + bend.axes.byte_size();
    }
    return bytes;
}

VkDeviceSize FurAsset::direct_map_bytes() const {
    VkDeviceSize bytes = 0;
    for (const Bend& bend : bends_) {
        bytes += has_direct_map() ? bend.direct_map.byte_size() : 0;
    }
    return bytes;
}

} // namespace pelt::engine
