#include "pelt/gpu/image.h"

#include <cstring>
#include <string>

#include "pelt/core/error.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {

namespace {

struct FormatInfo {
    VkFormat format;
    const char* name;
    uint32_t texel_size;
};

// The formats Pelt's images use; others are refused by name rather than guessed at.
constexpr FormatInfo format_table[] = {
    {VK_FORMAT_R8_UNORM, "VK_FORMAT_R8_UNORM", 1},
    {VK_FORMAT_R8G8_UNORM, "VK_FORMAT_R8G8_UNORM", 2},
    {VK_FORMAT_R8G8_SNORM, "VK_FORMAT_R8G8_SNORM", 2},
    {VK_FORMAT_R8G8B8A8_UNORM, "VK_FORMAT_R8G8B8A8_UNORM", 4},
    {VK_FORMAT_R8G8B8A8_SNORM, "VK_FORMAT_R8G8B8A8_SNORM", 4},
    {VK_FORMAT_R8G8B8A8_SRGB, "VK_FORMAT_R8G8B8A8_SRGB", 4},
    {VK_FORMAT_B8G8R8A8_UNORM, "VK_FORMAT_B8G8R8A8_UNORM", 4},
    {VK_FORMAT_B8G8R8A8_SRGB, "VK_FORMAT_B8G8R8A8_SRGB", 4},
    {VK_FORMAT_R16_SFLOAT, "VK_FORMAT_R16_SFLOAT", 2},
    {VK_FORMAT_R16G16_UNORM, "VK_FORMAT_R16G16_UNORM", 4},
    {VK_FORMAT_R16G16_SNORM, "VK_FORMAT_R16G16_SNORM", 4},
    {VK_FORMAT_R16G16_SFLOAT, "VK_FORMAT_R16G16_SFLOAT", 4},
    {VK_FORMAT_R16G16B16A16_SNORM, "VK_FORMAT_R16G16B16A16_SNORM", 8},
    {VK_FORMAT_R16G16B16A16_SFLOAT, "VK_FORMAT_R16G16B16A16_SFLOAT", 8},
    {VK_FORMAT_R32_SFLOAT, "VK_FORMAT_R32_SFLOAT", 4},
    {VK_FORMAT_R32_UINT, "VK_FORMAT_R32_UINT", 4},
    {VK_FORMAT_R32G32_SFLOAT, "VK_FORMAT_R32G32_SFLOAT", 8},
    {VK_FORMAT_R32G32_SINT, "VK_FORMAT_R32G32_SINT", 8},
    {VK_FORMAT_R32G32B32A32_SFLOAT, "VK_FORMAT_R32G32B32A32_SFLOAT", 16},
    {VK_FORMAT_D32_SFLOAT, "VK_FORMAT_D32_SFLOAT", 4},
};

const FormatInfo* find_format(VkFormat format) {
    for (const FormatInfo& info : format_table) {
        if (info.format == format) {
            return &info;
        }
    }
    return nullptr;
}

// The optimal-tiling features an image of `usage` needs.
VkFormatFeatureFlags features_for_usage(VkImageUsageFlags usage) {
    VkFormatFeatureFlags features = 0;
    if (usage & VK_IMAGE_USAGE_SAMPLED_BIT) {
        features |= VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT;
    }
    if (usage & VK_IMAGE_USAGE_STORAGE_BIT) {
        features |= VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT;
    }
    if (usage & VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT) {
        features |= VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT;
    }
    if (usage & VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT) {
        features |= VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT;
    }
    if (usage & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) {
        features |= VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
    }
    if (usage & VK_IMAGE_USAGE_TRANSFER_DST_BIT) {
        features |= VK_FORMAT_FEATURE_TRANSFER_DST_BIT;
    }
    return features;
}

std::string feature_names(VkFormatFeatureFlags features) {
    static constexpr std::pair<VkFormatFeatureFlags, const char*> names[] = {
        {VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT, "sampled image"},
        {VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT, "linear filtering"},
        {VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT, "storage image"},
        {VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT, "color attachment"},
        {VK_FORMAT_FEATURE_TRANSFER_SRC_BIT, "transfer source"},
        {VK_FORMAT_FEATURE_TRANSFER_DST_BIT, "transfer destination"},
    };
    std::string text;
    for (const auto& [bit, name] : names) {
        if (features & bit) {
            text += text.empty() ? name : std::string(", ") + name;
        }
    }
    return text.empty() ? "features " + std::to_string(features) : text;
}

// Where and how an image in `layout` is used after upload_image.
struct LayoutUse {
    VkPipelineStageFlags2 stage;
    VkAccessFlags2 access;
};

LayoutUse use_of_layout(VkImageLayout layout, const char* name) {
    switch (layout) {
    case VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL:
        return {VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT | VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    case VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL:
        return {VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT};
    case VK_IMAGE_LAYOUT_GENERAL:
        return {VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT};
    default:
        throw Error(std::string("upload_image: image \"") + name + "\": final layout " +
                    std::to_string(int(layout)) +
                    " is not one of SHADER_READ_ONLY_OPTIMAL, TRANSFER_SRC_OPTIMAL, GENERAL");
    }
}

} // namespace

const char* format_name(VkFormat format) {
    if (const FormatInfo* info = find_format(format)) {
        return info->name;
    }
    thread_local std::string unknown;
    unknown = "VkFormat " + std::to_string(int(format));
    return unknown.c_str();
}

VkImageAspectFlags format_aspect(VkFormat format) {
    return format == VK_FORMAT_D32_SFLOAT ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT;
}

uint32_t format_texel_size(VkFormat format) {
    if (const FormatInfo* info = find_format(format)) {
        return info->texel_size;
    }
    throw Error(std::string("image format ") + format_name(format) + " is not supported by pelt::gpu::Image");
}

void require_format_features(const Context& ctx, VkFormat format, VkFormatFeatureFlags features,
                             const char* what) {
    VkFormatProperties properties;
    vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), format, &properties);
    const VkFormatFeatureFlags missing = features & ~properties.optimalTilingFeatures;
    if (missing) {
        throw Error(std::string(what) + ": format " + format_name(format) + " lacks " +
                    feature_names(missing) + " on " + ctx.device_name());
    }
}

namespace {

// Views exist only for these usages (VUID-VkImageViewCreateInfo-image-04441).
constexpr VkImageUsageFlags viewable_usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_STORAGE_BIT |
                                             VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT |
                                             VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT;

void check_image_size(const Context& ctx, const ImageDesc& desc) {
    const VkPhysicalDeviceLimits& limits = ctx.properties().limits;
    if (desc.width == 0 || desc.height == 0 || desc.layers == 0 || desc.width > limits.maxImageDimension2D ||
        desc.height > limits.maxImageDimension2D || desc.layers > limits.maxImageArrayLayers) {
        throw Error(std::string("image \"") + desc.name + "\": size " + std::to_string(desc.width) + " x " +
                    std::to_string(desc.height) + " x " + std::to_string(desc.layers) +
                    " layers is outside the device's limits: 1 .. " +
                    std::to_string(limits.maxImageDimension2D) +
                    " texels wide and high (maxImageDimension2D), 1 .. " +
                    std::to_string(limits.maxImageArrayLayers) + " layers (maxImageArrayLayers)");
    }
}

} // namespace

uint32_t mip_chain_length(uint32_t width, uint32_t height) {
    uint32_t levels = 1;
    for (uint32_t side = std::max(width, height); side > 1; side /= 2) {
        ++levels;
    }
    return levels;
}

Image::Image(const Context& ctx, const ImageDesc& desc)
    : format_(desc.format), width_(desc.width), height_(desc.height), layers_(desc.layers),
      mip_levels_(desc.mip_levels) {
    if (desc.mip_levels < 1 || desc.mip_levels > mip_chain_length(desc.width, desc.height)) {
        throw Error(std::string("image \"") + desc.name + "\": " + std::to_string(desc.mip_levels) +
                    " mip levels; a " + std::to_string(desc.width) + " x " + std::to_string(desc.height) +
                    " image has 1 .. " + std::to_string(mip_chain_length(desc.width, desc.height)));
    }
    format_texel_size(desc.format); // refuses formats whose byte layout we do not know
    check_image_size(ctx, desc);
    require_format_features(ctx, desc.format, features_for_usage(desc.usage),
                            (std::string("image \"") + desc.name + "\"").c_str());
    if (desc.mip_levels > 1) {
        // upload_image builds the chain by linear blits.
        require_format_features(ctx, desc.format,
                                VK_FORMAT_FEATURE_BLIT_SRC_BIT | VK_FORMAT_FEATURE_BLIT_DST_BIT |
                                    VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT,
                                (std::string("image \"") + desc.name + "\" (mip chain)").c_str());
        if (!(desc.usage & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) ||
            !(desc.usage & VK_IMAGE_USAGE_TRANSFER_DST_BIT)) {
            throw Error(std::string("image \"") + desc.name +
                        "\": a mip chain is built by blits and needs TRANSFER_SRC and TRANSFER_DST usage");
        }
    }
    const VkDevice device = ctx.device();

    VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    info.imageType = VK_IMAGE_TYPE_2D;
    info.format = desc.format;
    info.extent = {desc.width, desc.height, 1};
    info.mipLevels = desc.mip_levels;
    info.arrayLayers = desc.layers;
    info.samples = VK_SAMPLE_COUNT_1_BIT;
    info.tiling = VK_IMAGE_TILING_OPTIMAL;
    info.usage = desc.usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    image_ = create_owned(vkCreateImage, device, info, "vkCreateImage");
    ctx.set_name(image_.get(), desc.name);

    VkMemoryRequirements requirements;
    vkGetImageMemoryRequirements(device, image_.get(), &requirements);
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = requirements.size;
    alloc.memoryTypeIndex =
        desc.require_device_local
            ? ctx.find_memory_type(requirements.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)
            : ctx.find_memory_type(requirements.memoryTypeBits, 0, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    memory_ = create_owned(vkAllocateMemory, device, alloc, "vkAllocateMemory");
    PELT_VK_CHECK(vkBindImageMemory(device, image_.get(), memory_.get(), 0));

    if (desc.usage & viewable_usage) {
        VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        view.image = image_.get();
        view.viewType = VK_IMAGE_VIEW_TYPE_2D_ARRAY;
        view.format = desc.format;
        view.subresourceRange = {format_aspect(desc.format), 0, desc.mip_levels, 0, desc.layers};
        view_ = create_owned(vkCreateImageView, device, view, "vkCreateImageView");
        ctx.set_name(view_.get(), desc.name);
    }
}

namespace {

VkBufferImageCopy whole_image_copy(const Image& image) {
    VkBufferImageCopy region{};
    region.bufferOffset = 0;
    region.bufferRowLength = 0; // tightly packed rows and layers
    region.bufferImageHeight = 0;
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, image.layers()};
    region.imageExtent = {image.width(), image.height(), 1};
    return region;
}

} // namespace

namespace {

// Levels 1.. of `image` (all in TRANSFER_DST_OPTIMAL, level 0 just written), each blitted from the one
// above with a linear filter; every level is left in TRANSFER_DST_OPTIMAL with its writes done by BLIT.
void record_mip_chain(VkCommandBuffer cmd, const Image& image) {
    const VkImageAspectFlags aspect = format_aspect(image.format());
    int32_t width = int32_t(image.width());
    int32_t height = int32_t(image.height());
    for (uint32_t level = 1; level < image.mip_levels(); ++level) {
        const VkImageSubresourceRange source{aspect, level - 1, 1, 0, image.layers()};
        // The level above, written by the copy or the previous blit, becomes the blit's source.
        pipeline_barrier(cmd,
                         image_barrier(image.handle(), source,
                                       VK_PIPELINE_STAGE_2_COPY_BIT | VK_PIPELINE_STAGE_2_BLIT_BIT,
                                       VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_BLIT_BIT,
                                       VK_ACCESS_2_TRANSFER_READ_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                                       VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL));
        const int32_t next_width = std::max(1, width / 2);
        const int32_t next_height = std::max(1, height / 2);
        VkImageBlit blit{};
        blit.srcSubresource = {aspect, level - 1, 0, image.layers()};
        blit.srcOffsets[1] = {width, height, 1};
        blit.dstSubresource = {aspect, level, 0, image.layers()};
        blit.dstOffsets[1] = {next_width, next_height, 1};
        vkCmdBlitImage(cmd, image.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, image.handle(),
                       VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_LINEAR);
        // Back to TRANSFER_DST, so that one final barrier moves every level to the readers' layout.
        pipeline_barrier(cmd, image_barrier(image.handle(), source, VK_PIPELINE_STAGE_2_BLIT_BIT,
                                            VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_BLIT_BIT, VK_ACCESS_2_NONE,
                                            VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                                            VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL));
        width = next_width;
        height = next_height;
    }
}

} // namespace

void upload_image(const Context& ctx, Image& image, std::span<const std::byte> data,
                  VkImageLayout final_layout) {
    if (!image.handle()) {
        throw Error("upload_image: the image is empty");
    }
    const LayoutUse use = use_of_layout(final_layout, "upload");
    if (data.size() != image.byte_size()) {
        throw Error("upload_image: " + std::to_string(data.size()) + " bytes for an image of " +
                    std::to_string(image.byte_size()) + " bytes (" + std::to_string(image.width()) + " x " +
                    std::to_string(image.height()) + " x " + std::to_string(image.layers()) + " " +
                    format_name(image.format()) + ")");
    }
    Buffer staging(ctx, data.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUsage::upload,
                   "staging image upload");
    std::memcpy(staging.mapped(), data.data(), data.size());
    staging.flush();
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        // From UNDEFINED the old contents are discarded, but earlier users of the image (a previous
        // upload, shaders sampling it) must still finish before the transition writes it.
        // The levels below 0 are written by the mip chain's blits.
        const VkPipelineStageFlags2 writers =
            VK_PIPELINE_STAGE_2_COPY_BIT | (image.mip_levels() > 1 ? VK_PIPELINE_STAGE_2_BLIT_BIT : 0);
        pipeline_barrier(cmd, image_barrier(image, image.last_stage(), image.last_access(), writers,
                                            VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                                            VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL));
        const VkBufferImageCopy region = whole_image_copy(image);
        vkCmdCopyBufferToImage(cmd, staging.handle(), image.handle(), VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                               &region);
        record_mip_chain(cmd, image);
        // The readers are recorded in later submissions; this barrier makes the copy visible to them.
        const VkPipelineStageFlags2 written =
            image.mip_levels() > 1 ? VK_PIPELINE_STAGE_2_BLIT_BIT : VK_PIPELINE_STAGE_2_COPY_BIT;
        pipeline_barrier(cmd, image_barrier(image, written, VK_ACCESS_2_TRANSFER_WRITE_BIT, use.stage,
                                            use.access, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, final_layout));
    });
    image.set_state(final_layout, use.stage, use.access);
}

void read_image(const Context& ctx, Image& image, std::span<std::byte> out) {
    if (!image.handle()) {
        throw Error("read_image: the image is empty");
    }
    if (out.size() != image.byte_size()) {
        throw Error("read_image: " + std::to_string(out.size()) + " bytes for an image of " +
                    std::to_string(image.byte_size()) + " bytes");
    }
    if (image.layout() == VK_IMAGE_LAYOUT_UNDEFINED) {
        throw Error("read_image: the image has no contents (never uploaded or written)");
    }
    Buffer staging(ctx, out.size(), VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUsage::readback,
                   "staging image readback");
    const VkImageLayout layout = image.layout();
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        pipeline_barrier(cmd, image_barrier(image, image.last_stage(), image.last_access(),
                                            VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT,
                                            layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL));
        const VkBufferImageCopy region = whole_image_copy(image);
        vkCmdCopyImageToBuffer(cmd, image.handle(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, staging.handle(), 1,
                               &region);
        pipeline_barrier(cmd,
                         buffer_barrier(staging, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                                        VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT));
        // Back to where its users expect it; they wait for the copy's read before writing the layout.
        if (layout != VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL) {
            const LayoutUse use = use_of_layout(layout, "readback");
            pipeline_barrier(cmd,
                             image_barrier(image, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE, use.stage,
                                           use.access, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, layout));
        }
    });
    if (layout == VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL) {
        image.set_state(layout, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE);
    } else {
        image.set_state(layout, use_of_layout(layout, "readback").stage,
                        use_of_layout(layout, "readback").access);
    }
    staging.invalidate();
    std::memcpy(out.data(), staging.mapped(), out.size());
}

Sampler::Sampler(const Context& ctx, const char* name, VkSamplerAddressMode address_mode)
    : Sampler(ctx, SamplerDesc{.address_u = address_mode, .address_v = address_mode, .name = name}) {}

Sampler::Sampler(const Context& ctx, const SamplerDesc& desc) {
    VkSamplerCreateInfo info{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    info.magFilter = desc.magnify;
    info.minFilter = desc.minify;
    info.mipmapMode = desc.mipmaps ? VK_SAMPLER_MIPMAP_MODE_LINEAR : VK_SAMPLER_MIPMAP_MODE_NEAREST;
    // Array layers are not addressed by W.
    info.addressModeU = desc.address_u;
    info.addressModeV = desc.address_v;
    info.addressModeW = desc.address_u;
    info.minLod = 0.0f;
    info.maxLod = desc.mipmaps ? VK_LOD_CLAMP_NONE : 0.0f;
    info.anisotropyEnable = VK_FALSE;
    sampler_ = create_owned(vkCreateSampler, ctx.device(), info, "vkCreateSampler");
    ctx.set_name(sampler_.get(), desc.name);
}

} // namespace pelt::gpu
