#include "presenter.h"

#include <algorithm>
#include <array>
#include <iostream>
#include <span>
#include <string>
#include <utility>

#include "pelt/core/error.h"
#include "pelt/engine/offscreen.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/image.h"

namespace pelt::viewer {
namespace {

// The blit's target format for a swapchain format: the format itself when it is sRGB, its sRGB twin (same
// channel order, so a copy moves the bytes unchanged) when it is UNORM; UNDEFINED for anything else.
VkFormat srgb_twin(VkFormat format) {
    switch (format) {
    case VK_FORMAT_B8G8R8A8_SRGB:
    case VK_FORMAT_B8G8R8A8_UNORM:
        return VK_FORMAT_B8G8R8A8_SRGB;
    case VK_FORMAT_R8G8B8A8_SRGB:
    case VK_FORMAT_R8G8B8A8_UNORM:
        return VK_FORMAT_R8G8B8A8_SRGB;
    case VK_FORMAT_A8B8G8R8_SRGB_PACK32:
    case VK_FORMAT_A8B8G8R8_UNORM_PACK32:
        return VK_FORMAT_A8B8G8R8_SRGB_PACK32;
    default:
        return VK_FORMAT_UNDEFINED;
    }
}

// Blue first in memory: the read-back swaps bytes 0 and 2 to give RGBA.
bool blue_first(VkFormat format) {
    return format == VK_FORMAT_B8G8R8A8_SRGB || format == VK_FORMAT_B8G8R8A8_UNORM;
}

const char* swapchain_format_name(VkFormat format) {
    switch (format) {
    case VK_FORMAT_B8G8R8A8_SRGB:
        return "B8G8R8A8_SRGB";
    case VK_FORMAT_B8G8R8A8_UNORM:
        return "B8G8R8A8_UNORM";
    case VK_FORMAT_R8G8B8A8_SRGB:
        return "R8G8B8A8_SRGB";
    case VK_FORMAT_R8G8B8A8_UNORM:
        return "R8G8B8A8_UNORM";
    case VK_FORMAT_A8B8G8R8_SRGB_PACK32:
        return "A8B8G8R8_SRGB_PACK32";
    case VK_FORMAT_A8B8G8R8_UNORM_PACK32:
        return "A8B8G8R8_UNORM_PACK32";
    default:
        return "another format";
    }
}

bool has_features(const gpu::Context& ctx, VkFormat format, VkFormatFeatureFlags features) {
    VkFormatProperties properties;
    vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), format, &properties);
    return (properties.optimalTilingFeatures & features) == features;
}

// The surface format: sRGB formats first (the blit encodes), then UNORM ones (through the sRGB twin),
// each only when the device can blit (and, for UNORM, copy) into it.
VkSurfaceFormatKHR choose_format(const gpu::Context& ctx, VkSurfaceKHR surface, bool force_unorm) {
    uint32_t count = 0;
    PELT_VK_CHECK(vkGetPhysicalDeviceSurfaceFormatsKHR(ctx.physical_device(), surface, &count, nullptr));
    std::vector<VkSurfaceFormatKHR> formats(count);
    PELT_VK_CHECK(
        vkGetPhysicalDeviceSurfaceFormatsKHR(ctx.physical_device(), surface, &count, formats.data()));
    if (count == 1 && formats[0].format == VK_FORMAT_UNDEFINED) {
        // The surface takes any format.
        return {force_unorm ? VK_FORMAT_B8G8R8A8_UNORM : VK_FORMAT_B8G8R8A8_SRGB, formats[0].colorSpace};
    }
    constexpr std::array srgb{VK_FORMAT_B8G8R8A8_SRGB, VK_FORMAT_R8G8B8A8_SRGB,
                              VK_FORMAT_A8B8G8R8_SRGB_PACK32};
    constexpr std::array unorm{VK_FORMAT_B8G8R8A8_UNORM, VK_FORMAT_R8G8B8A8_UNORM,
                               VK_FORMAT_A8B8G8R8_UNORM_PACK32};
    auto find = [&](VkFormat wanted, VkFormatFeatureFlags features) -> const VkSurfaceFormatKHR* {
        for (const VkSurfaceFormatKHR& f : formats) {
            if (f.format == wanted && f.colorSpace == VK_COLOR_SPACE_SRGB_NONLINEAR_KHR &&
                has_features(ctx, srgb_twin(wanted), features)) {
                return &f;
            }
        }
        return nullptr;
    };
    if (!force_unorm) {
        for (VkFormat f : srgb) {
            if (const VkSurfaceFormatKHR* found = find(f, VK_FORMAT_FEATURE_BLIT_DST_BIT)) {
                return *found;
            }
        }
    }
    for (VkFormat f : unorm) {
        if (const VkSurfaceFormatKHR* found =
                find(f, VK_FORMAT_FEATURE_BLIT_DST_BIT | VK_FORMAT_FEATURE_TRANSFER_SRC_BIT)) {
            return *found;
        }
    }
    std::string offered;
    for (const VkSurfaceFormatKHR& f : formats) {
        offered += (offered.empty() ? "" : ", ") + std::to_string(int(f.format));
    }
    throw Error("the window surface offers no 8-bit RGBA or BGRA format in the sRGB colour space that " +
                ctx.device_name() + " can blit into (VkFormat values offered: " + offered + ")");
}

// A colour barrier on a swapchain image or the encode image (one layer, one level).
void barrier(VkCommandBuffer cmd, VkImage image, VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
             VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access, VkImageLayout old_layout,
             VkImageLayout new_layout) {
    constexpr VkImageSubresourceRange color_range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    gpu::pipeline_barrier(cmd, gpu::image_barrier(image, color_range, src_stage, src_access, dst_stage,
                                                  dst_access, old_layout, new_layout));
}

constexpr VkImageSubresourceLayers color_layer{VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};

// Every stage that touches a swapchain image in a frame: the present's semaphore is signalled after them.
constexpr VkPipelineStageFlags2 present_stages = VK_PIPELINE_STAGE_2_BLIT_BIT | VK_PIPELINE_STAGE_2_COPY_BIT;

} // namespace

Presenter::Presenter(const gpu::Context& ctx, VkSurfaceKHR surface, VkExtent2D extent,
                     const PresenterOptions& options)
    : ctx_(ctx), surface_(surface), options_(options) {
    VkBool32 supported = VK_FALSE;
    PELT_VK_CHECK(
        vkGetPhysicalDeviceSurfaceSupportKHR(ctx.physical_device(), ctx.queue_family(), surface, &supported));
    if (!supported) {
        throw Error("queue family " + std::to_string(ctx.queue_family()) + " of " + ctx.device_name() +
                    " cannot present to the window");
    }
    const VkSurfaceFormatKHR format = choose_format(ctx, surface, options.force_unorm);
    format_ = format.format;
    color_space_ = format.colorSpace;
    encode_format_ = srgb_twin(format_);
    if (encode_format_ != format_) {
        std::cerr << "pelt-viewer: the swapchain is " << swapchain_format_name(format_) << " (no sRGB format"
                  << (options.force_unorm ? " requested" : " offered") << "): the blit encodes sRGB into a "
                  << swapchain_format_name(encode_format_) << " image, copied into the swapchain image\n";
    }
    // RGBA16F is what the renderer draws; the blit reads it.
    gpu::require_format_features(ctx, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_FEATURE_BLIT_SRC_BIT,
                                 "the viewer's blit source");

    VkCommandPoolCreateInfo pool_info{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pool_info.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pool_info.queueFamilyIndex = ctx.queue_family();
    pool_ = gpu::create_owned(vkCreateCommandPool, ctx.device(), pool_info, "vkCreateCommandPool");
    slots_.resize(std::max(options.frames_in_flight, 1u));
    for (FrameSlot& slot : slots_) {
        VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
        alloc.commandPool = pool_.get();
        alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        alloc.commandBufferCount = 1;
        PELT_VK_CHECK(vkAllocateCommandBuffers(ctx.device(), &alloc, &slot.cmd));
        VkFenceCreateInfo fence_info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
        fence_info.flags = VK_FENCE_CREATE_SIGNALED_BIT; // the first wait returns at once
        slot.done = gpu::create_owned(vkCreateFence, ctx.device(), fence_info, "vkCreateFence");
        const VkSemaphoreCreateInfo semaphore_info{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
        slot.acquired =
            gpu::create_owned(vkCreateSemaphore, ctx.device(), semaphore_info, "vkCreateSemaphore");
        ctx.set_name(slot.acquired.get(), "viewer image acquired");
    }
    create_swapchain(extent);
}

Presenter::~Presenter() {
    vkDeviceWaitIdle(ctx_.device());
}

void Presenter::create_swapchain(VkExtent2D extent) {
    VkSurfaceCapabilitiesKHR caps;
    PELT_VK_CHECK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(ctx_.physical_device(), surface_, &caps));
    if (caps.currentExtent.width != UINT32_MAX) {
        extent = caps.currentExtent;
    } else {
        extent.width = std::clamp(extent.width, caps.minImageExtent.width, caps.maxImageExtent.width);
        extent.height = std::clamp(extent.height, caps.minImageExtent.height, caps.maxImageExtent.height);
    }
    if (extent.width == 0 || extent.height == 0) {
        throw Error("the window has no area to present to (0 x 0)");
    }
    if (!(caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT)) {
        throw Error("the window surface's images cannot be transfer destinations on " + ctx_.device_name() +
                    "; the viewer blits into them");
    }
    readable_ =
        (caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_SRC_BIT) != 0 && !options_.force_unreadable;

    VkSwapchainCreateInfoKHR info{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
    info.surface = surface_;
    info.minImageCount = caps.minImageCount + 1;
    if (caps.maxImageCount != 0) {
        info.minImageCount = std::min(info.minImageCount, caps.maxImageCount);
    }
    info.imageFormat = format_;
    info.imageColorSpace = color_space_;
    info.imageExtent = extent;
    info.imageArrayLayers = 1;
    info.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | (readable_ ? VK_IMAGE_USAGE_TRANSFER_SRC_BIT : 0);
    info.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
    info.preTransform = caps.currentTransform;
    info.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
    for (const VkCompositeAlphaFlagBitsKHR mode :
         {VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR, VK_COMPOSITE_ALPHA_INHERIT_BIT_KHR,
          VK_COMPOSITE_ALPHA_PRE_MULTIPLIED_BIT_KHR, VK_COMPOSITE_ALPHA_POST_MULTIPLIED_BIT_KHR}) {
        if (caps.supportedCompositeAlpha & mode) {
            info.compositeAlpha = mode;
            break;
        }
    }
    // FIFO: always available, and it does not render frames nobody sees.
    info.presentMode = VK_PRESENT_MODE_FIFO_KHR;
    info.clipped = VK_TRUE;
    info.oldSwapchain = swapchain_.get();
    // Assigning destroys the old swapchain once the new one exists.
    swapchain_ = gpu::create_owned(vkCreateSwapchainKHR, ctx_.device(), info, "vkCreateSwapchainKHR");
    extent_ = extent;
    ctx_.set_name(swapchain_.get(), "viewer swapchain");

    uint32_t count = 0;
    PELT_VK_CHECK(vkGetSwapchainImagesKHR(ctx_.device(), swapchain_.get(), &count, nullptr));
    images_.resize(count);
    PELT_VK_CHECK(vkGetSwapchainImagesKHR(ctx_.device(), swapchain_.get(), &count, images_.data()));
    // The render-finished semaphores are kept across recreation: every present waited on its semaphore
    // (even a present that returned OUT_OF_DATE), so each is unsignalled and free for reuse.
    while (rendered_.size() < count) {
        const VkSemaphoreCreateInfo semaphore_info{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
        rendered_.push_back(
            gpu::create_owned(vkCreateSemaphore, ctx_.device(), semaphore_info, "vkCreateSemaphore"));
        ctx_.set_name(rendered_.back().get(), "viewer image rendered");
    }
    encode_image_ =
        encode_format_ != format_
            ? gpu::Image(ctx_, {.width = extent_.width,
                                .height = extent_.height,
                                .format = encode_format_,
                                .usage = VK_IMAGE_USAGE_TRANSFER_DST_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                .require_device_local = false,
                                .name = "viewer sRGB encode"})
            : gpu::Image();
}

void Presenter::recreate(VkExtent2D extent) {
    wait_idle();
    create_swapchain(extent);
}

void Presenter::wait_idle() const {
    PELT_VK_CHECK(vkDeviceWaitIdle(ctx_.device()));
}

void Presenter::record_present_copy(VkCommandBuffer cmd, gpu::Image& source, VkImage image,
                                    Capture* capture) {
    constexpr VkPipelineStageFlags2 blit = VK_PIPELINE_STAGE_2_BLIT_BIT;
    constexpr VkPipelineStageFlags2 copy = VK_PIPELINE_STAGE_2_COPY_BIT;
    constexpr VkAccessFlags2 read = VK_ACCESS_2_TRANSFER_READ_BIT;
    constexpr VkAccessFlags2 write = VK_ACCESS_2_TRANSFER_WRITE_BIT;
    const bool native = srgb();
    const bool capture_image = capture && readable_;
    const bool capture_source = capture && !readable_;

    // The renderer's image: colour attachment -> blit source (and copy source for a fallback capture).
    const VkPipelineStageFlags2 source_stages = blit | (capture_source ? copy : 0);
    gpu::pipeline_barrier(cmd, gpu::image_barrier(source, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                                  VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, source_stages, read,
                                                  VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                                                  VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL));
    source.set_state(VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, source_stages, VK_ACCESS_2_NONE);

    // The blit's target is overwritten whole: its old contents are discarded (UNDEFINED). A swapchain
    // image is available once the acquire semaphore, waited for at the blit (or copy) stage, signals; the
    // encode image once the previous frame's copy out of it finished.
    const VkImage blit_target = native ? image : encode_image_.handle();
    barrier(cmd, blit_target, native ? blit : copy, VK_ACCESS_2_NONE, blit, write, VK_IMAGE_LAYOUT_UNDEFINED,
            VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
    VkImageBlit2 region{VK_STRUCTURE_TYPE_IMAGE_BLIT_2};
    region.srcSubresource = color_layer;
    region.srcOffsets[1] = {int32_t(source.width()), int32_t(source.height()), 1};
    region.dstSubresource = color_layer;
    region.dstOffsets[1] = {int32_t(extent_.width), int32_t(extent_.height), 1};
    VkBlitImageInfo2 blit_info{VK_STRUCTURE_TYPE_BLIT_IMAGE_INFO_2};
    blit_info.srcImage = source.handle();
    blit_info.srcImageLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    blit_info.dstImage = blit_target;
    blit_info.dstImageLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
    blit_info.regionCount = 1;
    blit_info.pRegions = &region;
    blit_info.filter = VK_FILTER_NEAREST;
    vkCmdBlitImage2(cmd, &blit_info);

    VkPipelineStageFlags2 wrote = blit;
    if (!native) {
        // The sRGB-encoded bytes move into the UNORM swapchain image unchanged.
        barrier(cmd, blit_target, blit, write, copy, read, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
        barrier(cmd, image, copy, VK_ACCESS_2_NONE, copy, write, VK_IMAGE_LAYOUT_UNDEFINED,
                VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL);
        VkImageCopy2 copy_region{VK_STRUCTURE_TYPE_IMAGE_COPY_2};
        copy_region.srcSubresource = color_layer;
        copy_region.dstSubresource = color_layer;
        copy_region.extent = {extent_.width, extent_.height, 1};
        VkCopyImageInfo2 copy_info{VK_STRUCTURE_TYPE_COPY_IMAGE_INFO_2};
        copy_info.srcImage = blit_target;
        copy_info.srcImageLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
        copy_info.dstImage = image;
        copy_info.dstImageLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
        copy_info.regionCount = 1;
        copy_info.pRegions = &copy_region;
        vkCmdCopyImage2(cmd, &copy_info);
        wrote = copy;
    }

    if (capture) {
        const VkDeviceSize bytes = VkDeviceSize(extent_.width) * extent_.height * (capture_image ? 4 : 8);
        if (readback_.size() < bytes) {
            readback_ = gpu::Buffer(ctx_, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, gpu::MemoryUsage::readback,
                                    "viewer screenshot");
        }
    }
    VkBufferImageCopy2 to_buffer{VK_STRUCTURE_TYPE_BUFFER_IMAGE_COPY_2};
    to_buffer.imageSubresource = color_layer;
    to_buffer.imageExtent = {extent_.width, extent_.height, 1};
    VkCopyImageToBufferInfo2 to_buffer_info{VK_STRUCTURE_TYPE_COPY_IMAGE_TO_BUFFER_INFO_2};
    to_buffer_info.srcImageLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    to_buffer_info.dstBuffer = readback_.handle();
    to_buffer_info.regionCount = 1;
    to_buffer_info.pRegions = &to_buffer;

    if (capture_image) {
        // The screenshot is the presented image itself, read before it goes to the presentation engine.
        barrier(cmd, image, wrote, write, copy, read, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
        to_buffer_info.srcImage = image;
        vkCmdCopyImageToBuffer2(cmd, &to_buffer_info);
        barrier(cmd, image, copy, VK_ACCESS_2_NONE, present_stages, VK_ACCESS_2_NONE,
                VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
    } else {
        // Presentation reads through the semaphore signalled after present_stages, which this chains to.
        barrier(cmd, image, wrote, write, present_stages, VK_ACCESS_2_NONE,
                VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR);
    }
    if (capture_source) {
        to_buffer_info.srcImage = source.handle();
        vkCmdCopyImageToBuffer2(cmd, &to_buffer_info);
    }
    if (capture) {
        gpu::pipeline_barrier(cmd, gpu::buffer_barrier(readback_, copy, write, VK_PIPELINE_STAGE_2_HOST_BIT,
                                                       VK_ACCESS_2_HOST_READ_BIT));
    }
}

Presenter::FrameResult Presenter::draw(const std::function<void(VkCommandBuffer)>& render, gpu::Image& source,
                                       Capture* capture) {
    if (source.width() != extent_.width || source.height() != extent_.height) {
        throw Error("Presenter::draw: the source is " + std::to_string(source.width()) + " x " +
                    std::to_string(source.height()) + ", the swapchain " + std::to_string(extent_.width) +
                    " x " + std::to_string(extent_.height));
    }
    const VkDevice device = ctx_.device();
    FrameSlot& slot = slots_[next_slot_];
    // The slot's previous submission must have finished before its command buffer and semaphore are reused.
    PELT_VK_CHECK(vkWaitForFences(device, 1, slot.done.address(), VK_TRUE, UINT64_MAX));

    uint32_t index = 0;
    const VkResult acquired = vkAcquireNextImageKHR(device, swapchain_.get(), UINT64_MAX, slot.acquired.get(),
                                                    VK_NULL_HANDLE, &index);
    if (acquired == VK_ERROR_OUT_OF_DATE_KHR) {
        return {Status::out_of_date, false};
    }
    FrameResult result;
    result.suboptimal = acquired == VK_SUBOPTIMAL_KHR;
    if (!result.suboptimal) {
        PELT_VK_CHECK(acquired);
    }
    // Reset only now: after an early return above the fence must stay signalled for the next wait.
    PELT_VK_CHECK(vkResetFences(device, 1, slot.done.address()));
    PELT_VK_CHECK(vkResetCommandBuffer(slot.cmd, 0));
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    PELT_VK_CHECK(vkBeginCommandBuffer(slot.cmd, &begin));
    render(slot.cmd);
    record_present_copy(slot.cmd, source, images_[index], capture);
    PELT_VK_CHECK(vkEndCommandBuffer(slot.cmd));

    // The rendering does not wait for the image; only the first command that writes it does.
    VkSemaphoreSubmitInfo wait{VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO};
    wait.semaphore = slot.acquired.get();
    wait.stageMask = srgb() ? VK_PIPELINE_STAGE_2_BLIT_BIT : VK_PIPELINE_STAGE_2_COPY_BIT;
    VkSemaphoreSubmitInfo signal{VK_STRUCTURE_TYPE_SEMAPHORE_SUBMIT_INFO};
    signal.semaphore = rendered_[index].get();
    signal.stageMask = present_stages;
    VkCommandBufferSubmitInfo cmd_info{VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO};
    cmd_info.commandBuffer = slot.cmd;
    VkSubmitInfo2 submit{VK_STRUCTURE_TYPE_SUBMIT_INFO_2};
    submit.waitSemaphoreInfoCount = 1;
    submit.pWaitSemaphoreInfos = &wait;
    submit.commandBufferInfoCount = 1;
    submit.pCommandBufferInfos = &cmd_info;
    submit.signalSemaphoreInfoCount = 1;
    submit.pSignalSemaphoreInfos = &signal;
    PELT_VK_CHECK(vkQueueSubmit2(ctx_.queue(), 1, &submit, slot.done.get()));
    next_slot_ = (next_slot_ + 1) % uint32_t(slots_.size());

    VkPresentInfoKHR present{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
    present.waitSemaphoreCount = 1;
    present.pWaitSemaphores = rendered_[index].address();
    present.swapchainCount = 1;
    present.pSwapchains = swapchain_.address();
    present.pImageIndices = &index;
    const VkResult presented = vkQueuePresentKHR(ctx_.queue(), &present);
    if (presented == VK_ERROR_OUT_OF_DATE_KHR || presented == VK_SUBOPTIMAL_KHR) {
        result.suboptimal = true;
    } else {
        PELT_VK_CHECK(presented);
    }

    if (capture) {
        PELT_VK_CHECK(vkWaitForFences(device, 1, slot.done.address(), VK_TRUE, UINT64_MAX));
        readback_.invalidate();
        const size_t pixels = size_t(extent_.width) * extent_.height;
        capture->width = extent_.width;
        capture->height = extent_.height;
        capture->from_swapchain = readable_;
        if (readable_) {
            capture->rgba8.assign(readback_.mapped(), readback_.mapped() + pixels * 4);
            if (blue_first(format_)) {
                for (size_t p = 0; p < pixels; ++p) {
                    std::swap(capture->rgba8[4 * p], capture->rgba8[4 * p + 2]);
                }
            }
        } else {
            capture->rgba8 = engine::encode_srgb8(std::span<const std::byte>(readback_.mapped(), pixels * 8),
                                                  extent_.width, extent_.height);
        }
    }
    return result;
}

} // namespace pelt::viewer
