// Headless rendering (docs/rendering.md "Shell renderer"): the renderer's own attachments, one submit that
// clears and draws, the read-back and a PNG writer.
#include "pelt/engine/offscreen.h"

#include <string>
#include <system_error>

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include "pelt/gpu/barriers.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/error.h"

namespace pelt::engine {

namespace fs = std::filesystem;

OffscreenTarget::OffscreenTarget(const gpu::Context& ctx, uint32_t width, uint32_t height,
                                 VkFormat color_format)
    : color_(ctx, width, height, 1, color_format,
             VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT, "offscreen colour"),
      depth_(ctx, width, height, 1, VK_FORMAT_D32_SFLOAT, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
             "offscreen depth") {}

std::vector<std::byte> render_to_image(const gpu::Context& ctx, ShellRenderer& renderer,
                                       OffscreenTarget& target, const MeshGpu& mesh, const FurAsset& fur,
                                       const Frame& frame, glm::vec4 clear_color) {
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
        gpu::image_barrier(cmd, color, color.last_stage(), VK_ACCESS_2_NONE,
                           VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, color_access,
                           VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
        gpu::image_barrier(cmd, target.depth(), tests, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, tests,
                           depth_access, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL);
        DrawTarget draw;
        draw.color = color.view();
        draw.depth = target.depth().view();
        draw.extent = {target.width(), target.height()};
        draw.clear = true;
        draw.clear_color = clear_color;
        renderer.record(cmd, draw, mesh, fur, frame);
        gpu::image_barrier(cmd, color, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                           VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                           VK_ACCESS_2_TRANSFER_READ_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                           VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    });
    color.set_state(VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_NONE);
    std::vector<std::byte> texels(color.byte_size());
    gpu::read_image(ctx, color, texels);
    return texels;
}

void write_png(const fs::path& path, uint32_t width, uint32_t height, std::span<const std::byte> rgba8) {
    const std::string name = "cannot write \"" + path.string() + "\": ";
    if (rgba8.size() != size_t(width) * height * 4 || width == 0 || height == 0) {
        throw Error(name + std::to_string(rgba8.size()) + " bytes for " + std::to_string(width) + " x " +
                    std::to_string(height) + " RGBA8 pixels");
    }
    // The temporary keeps the .png extension, which is how OpenImageIO picks the writer.
    const fs::path directory = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    const fs::path temporary =
        directory / ("." + path.filename().string() + ".tmp" + std::to_string(getpid()) + ".png");
    std::error_code ec;
    try {
        auto output = OIIO::ImageOutput::create("png");
        if (!output) {
            throw Error("no PNG writer: " + OIIO::geterror());
        }
        const OIIO::ImageSpec spec(int(width), int(height), 4, OIIO::TypeDesc::UINT8);
        if (!output->open(temporary.string(), spec) ||
            !output->write_image(OIIO::TypeDesc::UINT8, rgba8.data()) || !output->close()) {
            throw Error(output->geterror());
        }
        fs::rename(temporary, path);
    } catch (const std::exception& error) {
        fs::remove(temporary, ec);
        throw Error(name + error.what());
    }
}

} // namespace pelt::engine
