#include "pelt/gpu/buffer_view.h"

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
    VkBufferViewCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
    info.buffer = buffer.handle();
    info.format = format;
    info.offset = 0;
    info.range = VK_WHOLE_SIZE;
    view_ = create_owned(vkCreateBufferView, ctx.device(), info, "vkCreateBufferView");
    ctx.set_name(view_.get(), name);
}

} // namespace pelt::gpu
