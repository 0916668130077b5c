// Headless rendering (docs/rendering.md "Shell renderer"): the renderer's own attachments, one submit that
// clears and draws, the read-back and a PNG writer.
#include "pelt/engine/offscreen.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <system_error>

#include <OpenImageIO/imageio.h>
#include <glm/gtc/packing.hpp>

#include "pelt/core/error.h"
#include "pelt/core/files.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::engine {

namespace fs = std::filesystem;

OffscreenTarget::OffscreenTarget(const gpu::Context& ctx, uint32_t width, uint32_t height,
                                 VkFormat color_format)
    : color_(ctx, {.width = width,
                   .height = height,
                   .format = color_format,
                   .usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                   .name = "offscreen colour"}),
      depth_(ctx, {.width = width,
                   .height = height,
                   .format = VK_FORMAT_D32_SFLOAT,
                   .usage = VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                   .name = "offscreen depth"}) {}

void render_offscreen(const gpu::Context& ctx, ShellRenderer& renderer, OffscreenTarget& target,
                      const MeshGpu& mesh, const FurAsset& fur, const Frame& frame, glm::vec4 clear_color,
                      const PassTimers& timers) {
    gpu::Image& color = target.color();
    if (renderer.color_format() != color.format()) {
        throw Error(std::string("render_to_image: the renderer draws ") +
                    gpu::format_name(renderer.color_format()) + " but the target holds " +
                    gpu::format_name(color.format()));
    }
    const VkPipelineStageFlags2 tests =
        VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
    const VkAccessFlags2 depth_access =
        VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    const VkAccessFlags2 color_access =
        VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT;
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        // Both attachments are cleared, so their old contents are discarded (UNDEFINED); the barriers
        // order this frame after the previous frame's depth writes and colour read-back.
        const VkImageMemoryBarrier2 attachments[] = {
            gpu::image_barrier(color, color.last_stage(), VK_ACCESS_2_NONE,
                               VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, color_access,
                               VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL),
            gpu::image_barrier(target.depth(), tests, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, tests,
                               depth_access, VK_IMAGE_LAYOUT_UNDEFINED,
                               VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL),
        };
        gpu::pipeline_barrier(cmd, gpu::Barriers{.images = attachments});
        DrawTarget draw;
        draw.color = color.view();
        draw.depth = target.depth().view();
        draw.extent = {target.width(), target.height()};
        draw.clear = true;
        draw.clear_color = clear_color;
        renderer.record(cmd, draw, mesh, fur, frame, timers);
        gpu::pipeline_barrier(
            cmd, gpu::image_barrier(color, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                    VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                                    VK_ACCESS_2_TRANSFER_READ_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                                    VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL));
    });
    color.set_state(VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE);
    if (timers.skin != nullptr) {
        timers.skin->collect();
    }
    if (timers.shells != nullptr) {
        timers.shells->collect();
    }
    if (timers.lighting != nullptr) {
        timers.lighting->collect();
    }
    if (timers.skin_counts != nullptr) {
        timers.skin_counts->collect();
    }
    if (timers.shell_counts != nullptr) {
        timers.shell_counts->collect();
    }
}

std::vector<std::byte> read_color(const gpu::Context& ctx, OffscreenTarget& target) {
    std::vector<std::byte> texels(target.color().byte_size());
    gpu::read_image(ctx, target.color(), texels);
    return texels;
}

std::vector<std::byte> render_to_image(const gpu::Context& ctx, ShellRenderer& renderer,
                                       OffscreenTarget& target, const MeshGpu& mesh, const FurAsset& fur,
                                       const Frame& frame, glm::vec4 clear_color) {
    render_offscreen(ctx, renderer, target, mesh, fur, frame, clear_color);
    return read_color(ctx, target);
}

namespace {

uint8_t encode_srgb(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
    return uint8_t(std::lround(s * 255.0f));
}

} // namespace

std::vector<std::byte> encode_srgb8(std::span<const std::byte> rgba16f, uint32_t width, uint32_t height) {
    const size_t pixels = size_t(width) * height;
    if (rgba16f.size() != pixels * 4 * sizeof(uint16_t)) {
        throw Error("encode_srgb8: " + std::to_string(rgba16f.size()) + " bytes for " +
                    std::to_string(width) + " x " + std::to_string(height) + " RGBA16F pixels (expected " +
                    std::to_string(pixels * 8) + ")");
    }
    std::vector<std::byte> rgba8(pixels * 4);
    for (size_t p = 0; p < pixels; ++p) {
        uint16_t halves[4];
        std::memcpy(halves, rgba16f.data() + p * sizeof(halves), sizeof(halves));
        const float a = std::clamp(glm::unpackHalf1x16(halves[3]), 0.0f, 1.0f);
        for (int c = 0; c < 3; ++c) {
            const float v = glm::unpackHalf1x16(halves[c]);
            rgba8[4 * p + c] = std::byte{encode_srgb(a > 0.0f ? v / a : 0.0f)};
        }
        rgba8[4 * p + 3] = std::byte{uint8_t(std::lround(a * 255.0f))};
    }
    return rgba8;
}

namespace {

// Reads the temporary back and checks that it holds exactly `pixels` as `spec` describes them: OpenImageIO's
// PNG writer reports no failed write (a full disk), so an image is trusted only once it reads back.
// UnassociatedAlpha: the PNG reader would otherwise multiply colour by alpha.
void verify_image(const fs::path& temporary, const OIIO::ImageSpec& spec, OIIO::TypeDesc type,
                  const void* pixels) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto input = OIIO::ImageInput::open(temporary.string(), &config);
    if (!input) {
        throw Error("it does not read back: " + OIIO::geterror());
    }
    const OIIO::ImageSpec& back = input->spec();
    if (back.width != spec.width || back.height != spec.height || back.nchannels != spec.nchannels) {
        throw Error("it reads back as " + std::to_string(back.width) + " x " + std::to_string(back.height) +
                    " with " + std::to_string(back.nchannels) + " channels, not " +
                    std::to_string(spec.width) + " x " + std::to_string(spec.height) + " with " +
                    std::to_string(spec.nchannels));
    }
    const size_t bytes = spec.image_bytes();
    std::vector<std::byte> read(bytes);
    if (!input->read_image(0, 0, 0, spec.nchannels, type, read.data())) {
        throw Error("it does not read back: " + input->geterror());
    }
    input->close();
    if (std::memcmp(read.data(), pixels, bytes) != 0) {
        throw Error("its pixels read back differently from what was written");
    }
}

// Writes one image through OpenImageIO's `format` writer, failure-safe (write_atomically) and verified.
void write_image(const fs::path& path, const char* format, const OIIO::ImageSpec& spec, OIIO::TypeDesc type,
                 const void* pixels) {
    const auto write = [&](const fs::path& temporary) {
        auto output = OIIO::ImageOutput::create(format);
        if (!output) {
            throw Error(std::string("no ") + format + " writer: " + OIIO::geterror());
        }
        if (!output->open(temporary.string(), spec) || !output->write_image(type, pixels) ||
            !output->close()) {
            const std::string why = output->geterror();
            throw Error(why.empty() ? "unknown OpenImageIO error" : why);
        }
    };
    write_atomically(path, write,
                     [&](const fs::path& temporary) { verify_image(temporary, spec, type, pixels); });
}

} // namespace

void write_png(const fs::path& path, uint32_t width, uint32_t height, std::span<const std::byte> rgba8) {
    if (rgba8.size() != size_t(width) * height * 4 || width == 0 || height == 0) {
        throw Error("cannot write " + quoted(path) + ": " + std::to_string(rgba8.size()) + " bytes for " +
                    std::to_string(width) + " x " + std::to_string(height) + " RGBA8 pixels");
    }
    OIIO::ImageSpec spec(int(width), int(height), 4, OIIO::TypeDesc::UINT8);
    // The bytes are straight alpha already (PNG's convention): stored as given, not divided by alpha again.
    spec.attribute("oiio:UnassociatedAlpha", 1);
    write_image(path, "png", spec, OIIO::TypeDesc::UINT8, rgba8.data());
}

void write_exr(const fs::path& path, uint32_t width, uint32_t height, std::span<const std::byte> rgba16f) {
    if (rgba16f.size() != size_t(width) * height * 8 || width == 0 || height == 0) {
        throw Error("cannot write " + quoted(path) + ": " + std::to_string(rgba16f.size()) + " bytes for " +
                    std::to_string(width) + " x " + std::to_string(height) + " RGBA16F pixels");
    }
    OIIO::ImageSpec spec(int(width), int(height), 4, OIIO::TypeDesc::HALF);
    spec.attribute("compression", "zip");
    write_image(path, "exr", spec, OIIO::TypeDesc::HALF, rgba16f.data());
}

} // namespace pelt::engine
