#include "pelt/gpu/buffer_view.h"

#include <string>
#include <utility>

#include "pelt/gpu/buffer.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {

BufferView::BufferView(const Context& ctx, const Buffer& buffer, VkFormat format, const char* name)
    : device_(ctx.device()) {
    VkFormatProperties props;
    vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), format, &props);
    if (!(props.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT)) {
        throw Error("vulkan: format " + std::to_string(int(format)) +
                    " is not usable as a uniform texel buffer on " + ctx.device_name());
    }
    VkBufferViewCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
    info.buffer = buffer.handle();
    info.format = format;
    info.offset = 0;
    info.range = VK_WHOLE_SIZE;
    PELT_VK_CHECK(vkCreateBufferView(device_, &info, nullptr, &view_));
    ctx.set_name(VK_OBJECT_TYPE_BUFFER_VIEW, uint64_t(view_), name);
}

BufferView::~BufferView() {
    if (view_) {
        vkDestroyBufferView(device_, view_, nullptr);
    }
}

BufferView::BufferView(BufferView&& other) noexcept
    : device_(std::exchange(other.device_, VK_NULL_HANDLE)),
      view_(std::exchange(other.view_, VK_NULL_HANDLE)) {}

BufferView& BufferView::operator=(BufferView&& other) noexcept {
    if (this != &other) {
        if (view_) {
            vkDestroyBufferView(device_, view_, nullptr);
        }
        device_ = std::exchange(other.device_, VK_NULL_HANDLE);
        view_ = std::exchange(other.view_, VK_NULL_HANDLE);
    }
    return *this;
}

} // namespace pelt::gpu
