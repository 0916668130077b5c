#pragma once

#include <vulkan/vulkan.h>

#include "pelt/gpu/handle.h"

namespace pelt::gpu {

class Buffer;
class Context;

// A formatted view of a whole buffer, bound as a uniform texel buffer (GLSL samplerBuffer, texelFetch).
// Shaders read scattered elements through it faster than through a storage buffer on some devices
// (docs/bake.md "Performance"). Move-only; the buffer must outlive it.
class BufferView {
public:
    BufferView(const Context& ctx, const Buffer& buffer, VkFormat format, const char* name);

    VkBufferView handle() const { return view_.get(); }

private:
    Owned<VkBufferView> view_;
};

} // namespace pelt::gpu
