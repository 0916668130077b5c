#include "pelt/engine/fur_asset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <glm/gtc/packing.hpp>

#include "common/cxx.h"
#include "pelt/bake/bake_file.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/error.h"

namespace pelt::engine {

namespace {

uint32_t axis_bits(AxisEncoding axes) {
    return axes == AxisEncoding::octahedral16 ? 16 : 8;
}

VkFormat scalar_format(Precision precision) {
    return precision == Precision::float32 ? VK_FORMAT_R32_SFLOAT : VK_FORMAT_R16_SFLOAT;
}

VkFormat axis_format(const StorageOptions& storage) {
    switch (storage.axes) {
    case AxisEncoding::unit_vector:
        // RGB formats are rarely sampleable, so xyz pads to RGBA.
        return storage.precision == Precision::float32 ? VK_FORMAT_R32G32B32A32_SFLOAT
                                                       : VK_FORMAT_R16G16B16A16_SFLOAT;
    case AxisEncoding::octahedral16:
        return VK_FORMAT_R16G16_SNORM;
    case AxisEncoding::octahedral8:
        return VK_FORMAT_R8G8_SNORM;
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

uint32_t float_size(Precision precision) {
    return precision == Precision::float32 ? 4 : 2;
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
}

} // namespace

const char* to_string(Precision precision) {
    return precision == Precision::float32 ? "float32" : "float16";
}

const char* to_string(AxisEncoding axes) {
    switch (axes) {
    case AxisEncoding::unit_vector:
        return "unit_vector";
    case AxisEncoding::octahedral16:
        return "octahedral16";
    case AxisEncoding::octahedral8:
        return "octahedral8";
    }
    return "?";
}

FurTextures encode_fur_textures(const bake::BakeResult& bake, const StorageOptions& storage) {
    check_bake(bake);
    const bake::BakeConfig& config = bake.config;
    FurTextures t;
    t.width = config.volume.size[0];
    t.height = config.volume.size[1];
    t.levels = config.volume.size[2];
    t.bands = config.transfer.bands;
    t.storage = storage;
    const uint64_t voxels = config.voxel_count();
    const uint32_t lobe_floats = config.lobe_floats();

    // Voxel (i, j, k) is element (k Y + j) X + i: level-major already, so texel order is voxel order.
    t.density.format = scalar_format(storage.precision);
    t.density.layers = t.levels;
    t.density.texels.reserve(voxels * float_size(storage.precision));
    for (const float value : bake.density) {
        put_float(t.density.texels, value, storage.precision);
    }

    t.coefficients.format = scalar_format(storage.precision);
    t.coefficients.layers = t.levels * t.bands;
    t.coefficients.texels.reserve(voxels * t.bands * float_size(storage.precision));
    for (uint32_t l = 0; l < t.bands; ++l) {
        const uint32_t offset = l == 0 ? 0 : 1 + 4 * (l - 1);
        for (uint64_t v = 0; v < voxels; ++v) {
            put_float(t.coefficients.texels, bake.lobes[v * lobe_floats + offset], storage.precision);
        }
    }

    t.axes.format = axis_format(storage);
    t.axes.layers = std::max(t.levels * (t.bands - 1), 1u);
    const uint32_t axis_texel = gpu::format_texel_size(t.axes.format);
    t.axes.texels.reserve(uint64_t(t.width) * t.height * t.axes.layers * axis_texel);
    if (t.bands == 1) {
        t.axes.texels.resize(uint64_t(t.width) * t.height * axis_texel);
    }
    for (uint32_t l = 1; l < t.bands; ++l) {
        for (uint64_t v = 0; v < voxels; ++v) {
            const float* lobe = &bake.lobes[v * lobe_floats + 1 + 4 * (l - 1)];
            const glm::vec3 axis(lobe[1], lobe[2], lobe[3]);
            if (storage.axes == AxisEncoding::unit_vector) {
                for (int c = 0; c < 3; ++c) {
                    put_float(t.axes.texels, axis[c], storage.precision);
                }
                put_float(t.axes.texels, 0.0f, storage.precision);
            } else {
                put_octahedral(t.axes.texels, axis, axis_bits(storage.axes));
            }
        }
    }
    return t;
}

std::vector<float> decode_density(const FurTextures& t) {
    const Precision precision = t.storage.precision;
    const uint64_t voxels = uint64_t(t.width) * t.height * t.levels;
    std::vector<float> density(voxels);
    for (uint64_t v = 0; v < voxels; ++v) {
        density[v] = get_float(&t.density.texels[v * float_size(precision)], precision);
    }
    return density;
}

std::vector<float> decode_lobes(const FurTextures& t) {
    const Precision precision = t.storage.precision;
    const uint64_t voxels = uint64_t(t.width) * t.height * t.levels;
    const uint32_t lobe_floats = 1 + 4 * (t.bands - 1);
    const uint32_t axis_texel = gpu::format_texel_size(t.axes.format);
    std::vector<float> lobes(voxels * lobe_floats);
    for (uint32_t l = 0; l < t.bands; ++l) {
        const uint32_t offset = l == 0 ? 0 : 1 + 4 * (l - 1);
        for (uint64_t v = 0; v < voxels; ++v) {
            const uint64_t texel = uint64_t(l) * voxels + v;
            lobes[v * lobe_floats + offset] =
                get_float(&t.coefficients.texels[texel * float_size(precision)], precision);
            if (l == 0) {
                continue;
            }
            const std::byte* axis_bytes = &t.axes.texels[((l - 1) * voxels + v) * axis_texel];
            glm::vec3 axis;
            if (t.storage.axes == AxisEncoding::unit_vector) {
                for (int c = 0; c < 3; ++c) {
                    axis[c] = get_float(axis_bytes + c * float_size(precision), precision);
                }
            } else {
                axis = get_octahedral(axis_bytes, axis_bits(t.storage.axes));
            }
            for (int c = 0; c < 3; ++c) {
                lobes[v * lobe_floats + offset + 1 + c] = axis[c];
            }
        }
    }
    return lobes;
}

FurAsset::FurAsset(const gpu::Context& ctx, const bake::BakeResult& bake, const StorageOptions& storage)
    : storage_(storage), bands_(bake.config.transfer.bands), size_(bake.config.volume.size),
      tile_(bake.config.volume.tile), height_(bake.config.volume.height) {
    const FurTextures textures = encode_fur_textures(bake, storage);
    // TRANSFER_SRC lets tests (and tools) read the textures back.
    const VkImageUsageFlags usage =
        VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
    const auto make = [&](const FurTexture& texture, const char* name) {
        // The shells sample between texels; without linear filtering the fur would show its voxels.
        gpu::require_format_features(ctx, texture.format, VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT,
                                     (std::string("FurAsset ") + name).c_str());
        gpu::Image image(ctx, textures.width, textures.height, texture.layers, texture.format, usage, name);
        gpu::upload_image(ctx, image, texture.texels, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
        return image;
    };
    density_ = make(textures.density, "fur density");
    coefficients_ = make(textures.coefficients, "fur lobe coefficients");
    axes_ = make(textures.axes, "fur lobe axes");
    sampler_ = gpu::Sampler(ctx, "fur sampler");
}

FurAsset FurAsset::load(const gpu::Context& ctx, const std::filesystem::path& bake_file,
                        const StorageOptions& storage) {
    return FurAsset(ctx, bake::read_bake_file(bake_file), storage);
}

VkDeviceSize FurAsset::texture_bytes() const {
    return density_.byte_size() + coefficients_.byte_size() + axes_.byte_size();
}

} // namespace pelt::engine
