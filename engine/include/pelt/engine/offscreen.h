#pragma once

// Headless rendering (docs/rendering.md "Shell renderer"): the renderer's own colour and depth images,
// one call that clears, records the shell renderer and reads the colour back, and a PNG writer.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include <glm/vec4.hpp>
#include <vulkan/vulkan.h>

#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/image.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::engine {

// A W x H colour image (the renderer's colour format, readable back) and a D32_SFLOAT depth image.
// Move-only.
class OffscreenTarget {
public:
    OffscreenTarget(const gpu::Context& ctx, uint32_t width, uint32_t height, VkFormat color_format);

    uint32_t width() const { return color_.width(); }
    uint32_t height() const { return color_.height(); }
    gpu::Image& color() { return color_; }
    gpu::Image& depth() { return depth_; }

private:
    gpu::Image color_;
    gpu::Image depth_;
};

// Clears the target to `clear_color` (premultiplied RGBA), records renderer.record (with `timers`) into
// one command buffer, submits it, waits and collects the timers; the colour is left ready for read_color. The
// renderer's colour format must be the target's.
void render_offscreen(const gpu::Context& ctx, ShellRenderer& renderer, OffscreenTarget& target,
                      const MeshGpu& mesh, const FurAsset& fur, const Frame& frame,
                      glm::vec4 clear_color = glm::vec4(0.0f), const PassTimers& timers = {});
// The colour texels of the last render_offscreen (row-major, top row first, tightly packed in the target's
// format).
std::vector<std::byte> read_color(const gpu::Context& ctx, OffscreenTarget& target);
// render_offscreen, then read_color.
std::vector<std::byte> render_to_image(const gpu::Context& ctx, ShellRenderer& renderer,
                                       OffscreenTarget& target, const MeshGpu& mesh, const FurAsset& fur,
                                       const Frame& frame, glm::vec4 clear_color = glm::vec4(0.0f));

// Premultiplied linear RGBA16F texels (render_to_image of an R16G16B16A16_SFLOAT target) to straight-alpha
// sRGB-encoded RGBA8 (PNG's convention): colour = encode(clamp(rgb / a, 0, 1)) with the exact sRGB curve,
// alpha = a, both rounded to nearest; a pixel of alpha 0 is black. Throws pelt::Error when the size does
// not match.
std::vector<std::byte> encode_srgb8(std::span<const std::byte> rgba16f, uint32_t width, uint32_t height);

// Writes 8-bit RGBA (row-major, top row first, width * height * 4 bytes) as PNG, through a temporary file
// renamed into place (a failure leaves nothing). Throws pelt::Error naming the file.
void write_png(const std::filesystem::path& path, uint32_t width, uint32_t height,
               std::span<const std::byte> rgba8);
// Writes linear premultiplied RGBA16F texels (OpenEXR's convention: linear light, premultiplied alpha) as a
// half-float OpenEXR file, ZIP-compressed, the same way (temporary file, rename).
void write_exr(const std::filesystem::path& path, uint32_t width, uint32_t height,
               std::span<const std::byte> rgba16f);

} // namespace pelt::engine
