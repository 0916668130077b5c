#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include <vulkan/vulkan.h>

#include "pelt/gpu/handle.h"

namespace pelt::gpu {

class Context;

// The format's name ("VK_FORMAT_R16G16_SNORM") for messages; "VkFormat <n>" for formats Pelt never uses.
const char* format_name(VkFormat format);
// The aspect of a format Pelt's images use: depth for D32_SFLOAT, else colour.
VkImageAspectFlags format_aspect(VkFormat format);
// Bytes per texel of the uncompressed formats Pelt uses; throws pelt::Error naming any other format.
uint32_t format_texel_size(VkFormat format);
// Throws pelt::Error naming the format, `what` and the missing features when the device's optimal tiling
// lacks any of `features` for `format`.
void require_format_features(const Context& ctx, VkFormat format, VkFormatFeatureFlags features,
                             const char* what);

// The levels of a full mip chain down to 1 x 1: floor(log2(max(width, height))) + 1.
uint32_t mip_chain_length(uint32_t width, uint32_t height);

// What an Image is; the defaults make a one-layer sampled RGBA8 texture filled by upload_image.
struct ImageDesc {
    uint32_t width = 1;
    uint32_t height = 1;
    uint32_t layers = 1;
    // 1, or up to mip_chain_length(width, height): upload_image fills level 0 and builds the others from it.
    uint32_t mip_levels = 1;
    VkFormat format = VK_FORMAT_R8G8B8A8_UNORM;
    VkImageUsageFlags usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
    // Memory outside the device's local heap is accepted when the device has none for the image (the
    // viewer's transfer-only images on some drivers); otherwise device-local is required.
    bool require_device_local = true;
    const char* name = "image";
};

// A 2D array image (one mip level) with its own memory and, when its usage allows views (sampled,
// storage or attachment), a 2D-array view of all layers; move-only, destroyed exactly once. It remembers
// the layout and the last stages/accesses that used it, so that upload_image and read_image can place the
// barriers that order them after earlier work.
class Image {
public:
    Image() = default;
    // Throws pelt::Error naming desc.name and the format when the size is outside the device's limits or
    // the format does not support the usage.
    Image(const Context& ctx, const ImageDesc& desc);

    VkImage handle() const { return image_.get(); }
    VkImageView view() const { return view_.get(); }
    VkFormat format() const { return format_; }
    uint32_t width() const { return width_; }
    uint32_t height() const { return height_; }
    uint32_t layers() const { return layers_; }
    uint32_t mip_levels() const { return mip_levels_; }
    VkExtent2D extent() const { return {width_, height_}; }
    // Tightly packed texel bytes of all layers of level 0 (what upload_image takes and read_image returns).
    VkDeviceSize byte_size() const {
        return VkDeviceSize(width_) * height_ * layers_ * format_texel_size(format_);
    }

    VkImageLayout layout() const { return layout_; }
    // Records that the commands just recorded left the image in `layout`, last used by `stage`/`access`.
    void set_state(VkImageLayout layout, VkPipelineStageFlags2 stage, VkAccessFlags2 access) {
        layout_ = layout;
        stage_ = stage;
        access_ = access;
    }
    VkPipelineStageFlags2 last_stage() const { return stage_; }
    VkAccessFlags2 last_access() const { return access_; }

private:
    // Declared in creation order: destroyed view first, memory last.
    Owned<VkDeviceMemory> memory_;
    Owned<VkImage> image_;
    Owned<VkImageView> view_;
    VkFormat format_ = VK_FORMAT_UNDEFINED;
    uint32_t width_ = 0;
    uint32_t height_ = 0;
    uint32_t layers_ = 0;
    uint32_t mip_levels_ = 1;
    VkImageLayout layout_ = VK_IMAGE_LAYOUT_UNDEFINED;
    VkPipelineStageFlags2 stage_ = VK_PIPELINE_STAGE_2_NONE;
    VkAccessFlags2 access_ = VK_ACCESS_2_NONE;
};

// Fills every layer of `image` with `data` (layer-major, tightly packed, image.byte_size() bytes) through a
// staging buffer, builds its further mip levels by linear blits each from the one above (sRGB formats are
// filtered in linear light, as vkCmdBlitImage does for them; the image needs TRANSFER_SRC usage and a
// format that blits with linear filtering), and leaves it in `final_layout`: SHADER_READ_ONLY_OPTIMAL
// (visible to fragment and compute shader sampling), TRANSFER_SRC_OPTIMAL or GENERAL (compute storage
// access). Waits for the device. The old contents are discarded. Throws pelt::Error naming the image for a
// wrong size or another layout.
void upload_image(const Context& ctx, Image& image, std::span<const std::byte> data,
                  VkImageLayout final_layout);

// Copies every layer back to the host (layer-major, tightly packed; out.size() == image.byte_size()),
// ordered after the image's last recorded use, and returns the image to its layout. Waits for the device.
// The image needs VK_IMAGE_USAGE_TRANSFER_SRC_BIT.
void read_image(const Context& ctx, Image& image, std::span<std::byte> out);

// A sampler's filters and addressing; the defaults: linear, one mip level, repeat (the fur tile).
struct SamplerDesc {
    VkFilter magnify = VK_FILTER_LINEAR;
    VkFilter minify = VK_FILTER_LINEAR;
    bool mipmaps = false; // trilinear over every mip level (else level 0 only)
    VkSamplerAddressMode address_u = VK_SAMPLER_ADDRESS_MODE_REPEAT;
    VkSamplerAddressMode address_v = VK_SAMPLER_ADDRESS_MODE_REPEAT;
    const char* name = "sampler";
};

// A sampler with a single mip level, linear filtering and repeat addressing by default (the fur tile) or
// another mode. Move-only.
class Sampler {
public:
    Sampler() = default;
    Sampler(const Context& ctx, const SamplerDesc& desc);
    // Linear filtering, no mipmaps; REPEAT suits the fur tile, which repeats over the surface.
    Sampler(const Context& ctx, const char* name,
            VkSamplerAddressMode address_mode = VK_SAMPLER_ADDRESS_MODE_REPEAT);

    VkSampler handle() const { return sampler_.get(); }

private:
    Owned<VkSampler> sampler_;
};

} // namespace pelt::gpu
