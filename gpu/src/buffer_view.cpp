#include "pelt/gpu/buffer_view.h"

#include <cstdint>
#include <string>

#include "pelt/gpu/buffer.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/image.h"

namespace pelt::gpu {

BufferView::BufferView(const Context& ctx, const Buffer& buffer, VkFormat format, const char* name) {
    VkFormatProperties props;
    vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), format, &props);
    if (!(props.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT)) {
        throw Error(std::string("vulkan: format ") + format_name(format) +
                    " is not usable as a uniform texel buffer on " + ctx.device_name());
    }
    // The view covers the whole buffer: its texel count must be within the device's limit.
    const uint64_t texels = buffer.size() / format_texel_size(format);
    const uint64_t limit = ctx.properties().limits.maxTexelBufferElements;
    if (texels > limit) {
        throw Error(std::string("vulkan: ") + name + " needs " + std::to_string(texels) + " texels of " +
                    format_name(format) + "; " + ctx.device_name() + " allows at most " +
                    std::to_string(limit) + " in a texel buffer (maxTexelBufferElements)");
    }
    VkBufferViewCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
    info.buffer = buffer.handle();
    info.format = format;
    info.offset = 0;
    info.range = VK_WHOLE_SIZE;
    view_ = create_owned(vkCreateBufferView, ctx.device(), info, "vkCreateBufferView");
    ctx.set_name(view_.get(), name);
}

} // namespace pelt::gpu
