#pragma once

#include <cstddef>
#include <span>

#include <vulkan/vulkan.h>

#include "pelt/gpu/handle.h"

namespace pelt::gpu {

class Context;

enum class MemoryUsage {
    device,   // device-local; filled and read through copies
    upload,   // host-visible, written by the host (staging)
    readback, // host-visible, read by the host
};

// A VkBuffer with its own memory allocation; move-only, destroyed exactly once.
class Buffer {
public:
    Buffer() = default;
    Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUsage memory,
           const char* name);

    VkBuffer handle() const { return buffer_.get(); }
    VkDeviceSize size() const { return size_; }
    // Host pointer for upload and readback buffers (persistently mapped); null for device buffers.
    std::byte* mapped() const { return mapped_; }
    // Makes host writes visible to the device / device writes visible to the host for non-coherent memory.
    void flush() const;
    void invalidate() const;

private:
    // Freed after the buffer bound to it is destroyed (members go in reverse order).
    Owned<VkDeviceMemory> memory_;
    Owned<VkBuffer> buffer_;
    VkDeviceSize size_ = 0;
    std::byte* mapped_ = nullptr;
    bool coherent_ = true;
};

// A device-local storage buffer holding `data` (through a staging copy). Empty data gives a 4-byte buffer,
// since Vulkan buffers cannot be empty.
Buffer create_storage_buffer(const Context& ctx, std::span<const std::byte> data, const char* name);
// A device-local storage buffer of `size` bytes (at least 4), contents undefined.
Buffer create_storage_buffer(const Context& ctx, VkDeviceSize size, const char* name);
// Copies a storage buffer written by compute shaders back to the host (waits for the device).
void read_storage_buffer(const Context& ctx, const Buffer& buffer, std::span<std::byte> out);

} // namespace pelt::gpu
