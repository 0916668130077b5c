#pragma once

// The swapchain side of pelt-viewer (docs/viewer.md "Presenting"): a swapchain on the window's surface,
// frames in flight (each with its command buffer, fence and acquire semaphore), one render-finished
// semaphore per swapchain image, and per frame the blit of the renderer's half-float image into the
// acquired swapchain image, which the blit encodes to sRGB. The read-back of a presented image (the
// screenshot) rides along in the same command buffer.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <vulkan/vulkan.h>

#include "pelt/gpu/buffer.h"
#include "pelt/gpu/handle.h"
#include "pelt/gpu/image.h"

namespace pelt::gpu {
class Context;
class Image;
} // namespace pelt::gpu

namespace pelt::viewer {

struct PresenterOptions {
    uint32_t frames_in_flight = 2;
    // Pick a UNORM swapchain format even when an sRGB one is offered: exercises the path for surfaces
    // without sRGB formats (the blit encodes into an sRGB image, which is copied bit for bit).
    bool force_unorm = false;
    // Create the swapchain without TRANSFER_SRC usage even when it is supported: exercises the screenshot's
    // fallback to the offscreen image.
    bool force_unreadable = false;
};

// What a capture returned: straight 8-bit RGBA, top row first, and where it came from.
struct Capture {
    uint32_t width = 0;
    uint32_t height = 0;
    std::vector<std::byte> rgba8;
    bool from_swapchain = true; // false: the offscreen image, encoded on the host (no TRANSFER_SRC)
};

class Presenter {
public:
    // Creates the swapchain for `extent` (the window's framebuffer size). Throws pelt::Error when the
    // surface offers no 8-bit RGBA/BGRA format, no transfer-destination usage, or the queue cannot present.
    Presenter(const gpu::Context& ctx, VkSurfaceKHR surface, VkExtent2D extent,
              const PresenterOptions& options = {});
    // Waits for the device, then the members destroy their objects.
    ~Presenter();
    Presenter(const Presenter&) = delete;
    Presenter& operator=(const Presenter&) = delete;

    // Recreates the swapchain for a new framebuffer size (waits for the device first). The extent may
    // differ from the request when the surface dictates its own; read extent() afterwards.
    void recreate(VkExtent2D extent);

    VkExtent2D extent() const { return extent_; }
    VkFormat format() const { return format_; }
    // True when the swapchain format itself is sRGB; false on the UNORM path.
    bool srgb() const { return encode_format_ == format_; }
    // True when the swapchain images can be read back (TRANSFER_SRC usage).
    bool readable() const { return readable_; }

    enum class Status {
        presented,   // the frame is on its way to the screen
        out_of_date, // nothing was drawn; recreate() and try again
    };
    struct FrameResult {
        Status status = Status::presented;
        bool suboptimal = false; // presented, but recreate() before the next frame
    };

    // One frame: waits for the frame slot, acquires an image, records `render(cmd)` (which must leave
    // `source`, of extent(), in COLOR_ATTACHMENT_OPTIMAL after colour-attachment writes, and may start from
    // the state source.last_stage() records), blits `source` into the image and presents it. With `capture`,
    // the presented image is read back in the same submission and *capture filled once it completed.
    FrameResult draw(const std::function<void(VkCommandBuffer)>& render, gpu::Image& source,
                     Capture* capture = nullptr);

    // Waits until every submitted frame completed.
    void wait_idle() const;

private:
    struct FrameSlot {
        VkCommandBuffer cmd = VK_NULL_HANDLE; // freed with the pool
        gpu::Owned<VkFence> done;
        gpu::Owned<VkSemaphore> acquired;
    };

    void create_swapchain(VkExtent2D extent);
    void record_present_copy(VkCommandBuffer cmd, gpu::Image& source, VkImage image, Capture* capture);

    const gpu::Context& ctx_;
    VkSurfaceKHR surface_;
    PresenterOptions options_;
    gpu::Owned<VkSwapchainKHR> swapchain_;
    VkFormat format_ = VK_FORMAT_UNDEFINED;
    VkFormat encode_format_ = VK_FORMAT_UNDEFINED; // what the blit writes: format_ or its sRGB twin
    VkColorSpaceKHR color_space_ = VK_COLOR_SPACE_SRGB_NONLINEAR_KHR;
    VkExtent2D extent_{0, 0};
    bool readable_ = false;
    std::vector<VkImage> images_;                   // the swapchain's
    std::vector<gpu::Owned<VkSemaphore>> rendered_; // one per swapchain image: present waits on it
    gpu::Image encode_image_;                       // UNORM path only
    gpu::Owned<VkCommandPool> pool_;                // before the slots, whose command buffers it frees
    std::vector<FrameSlot> slots_;
    uint32_t next_slot_ = 0;
    gpu::Buffer readback_;
};

} // namespace pelt::viewer
