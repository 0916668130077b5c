#pragma once

#include <vulkan/vulkan.h>

namespace pelt::gpu {

class Buffer;
class Context;

// A formatted view of a whole buffer, bound as a uniform texel buffer (GLSL samplerBuffer, texelFetch).
// Shaders read scattered elements through it faster than through a storage buffer on some devices
// (docs/bake.md "Performance"). Move-only; the buffer must outlive it.
class BufferView {
public:
    BufferView(const Context& ctx, const Buffer& buffer, VkFormat format, const char* name);
    ~BufferView();
    BufferView(BufferView&& other) noexcept;
    BufferView& operator=(BufferView&& other) noexcept;
    BufferView(const BufferView&) = delete;
    BufferView& operator=(const BufferView&) = delete;

    VkBufferView handle() const { return view_; }

private:
    VkDevice device_ = VK_NULL_HANDLE;
    VkBufferView view_ = VK_NULL_HANDLE;
};

} // namespace pelt::gpu
