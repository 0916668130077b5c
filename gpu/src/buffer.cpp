#include "pelt/gpu/buffer.h"

#include <algorithm>
#include <cstring>

#include "pelt/gpu/barriers.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {

Buffer::Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUsage memory,
               const char* name)
    : size_(size) {
    const VkDevice device = ctx.device();
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = size;
    info.usage = usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    buffer_ = create_owned(vkCreateBuffer, device, info, "vkCreateBuffer");
    ctx.set_name(buffer_.get(), name);

    VkMemoryRequirements requirements;
    vkGetBufferMemoryRequirements(device, buffer_.get(), &requirements);
    VkMemoryPropertyFlags required = 0;
    VkMemoryPropertyFlags preferred = 0;
    switch (memory) {
    case MemoryUsage::device:
        required = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
        break;
    case MemoryUsage::upload:
        required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
        preferred = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
        break;
    case MemoryUsage::readback:
        required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
        preferred = VK_MEMORY_PROPERTY_HOST_CACHED_BIT;
        break;
    }
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = requirements.size;
    alloc.memoryTypeIndex = ctx.find_memory_type(requirements.memoryTypeBits, required, preferred);
    memory_ = create_owned(vkAllocateMemory, device, alloc, "vkAllocateMemory");
    PELT_VK_CHECK(vkBindBufferMemory(device, buffer_.get(), memory_.get(), 0));
    if (memory != MemoryUsage::device) {
        void* pointer = nullptr;
        PELT_VK_CHECK(vkMapMemory(device, memory_.get(), 0, VK_WHOLE_SIZE, 0, &pointer));
        mapped_ = static_cast<std::byte*>(pointer);
    }
    VkPhysicalDeviceMemoryProperties props;
    vkGetPhysicalDeviceMemoryProperties(ctx.physical_device(), &props);
    coherent_ = props.memoryTypes[alloc.memoryTypeIndex].propertyFlags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
}

void Buffer::flush() const {
    if (coherent_ || !memory_) {
        return;
    }
    VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
    range.memory = memory_.get();
    range.size = VK_WHOLE_SIZE;
    PELT_VK_CHECK(vkFlushMappedMemoryRanges(memory_.parent(), 1, &range));
}

void Buffer::invalidate() const {
    if (coherent_ || !memory_) {
        return;
    }
    VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE};
    range.memory = memory_.get();
    range.size = VK_WHOLE_SIZE;
    PELT_VK_CHECK(vkInvalidateMappedMemoryRanges(memory_.parent(), 1, &range));
}

namespace {
// Storage buffers can also be read through a texel view (buffer_view.h).
constexpr VkBufferUsageFlags storage_usage =
    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
    VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
} // namespace

Buffer create_storage_buffer(const Context& ctx, VkDeviceSize size, const char* name) {
    return Buffer(ctx, std::max<VkDeviceSize>(size, 4), storage_usage, MemoryUsage::device, name);
}

Buffer create_storage_buffer(const Context& ctx, std::span<const std::byte> data, const char* name) {
    Buffer buffer = create_storage_buffer(ctx, data.size(), name);
    if (data.empty()) {
        return buffer;
    }
    Buffer staging(ctx, data.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUsage::upload, "staging upload");
    std::memcpy(staging.mapped(), data.data(), data.size());
    staging.flush();
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        const VkBufferCopy region{0, 0, data.size()};
        vkCmdCopyBuffer(cmd, staging.handle(), buffer.handle(), 1, &region);
        // The shaders that read it are recorded in later submissions; the submission order plus this
        // barrier make the copy visible to them.
        pipeline_barrier(
            cmd, buffer_barrier(buffer, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                                VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_READ_BIT));
    });
    return buffer;
}

void read_storage_buffer(const Context& ctx, const Buffer& buffer, std::span<std::byte> out) {
    if (out.empty()) {
        return;
    }
    Buffer staging(ctx, out.size(), VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUsage::readback,
                   "staging readback");
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        pipeline_barrier(cmd, buffer_barrier(buffer, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                             VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                                             VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT));
        const VkBufferCopy region{0, 0, out.size()};
        vkCmdCopyBuffer(cmd, buffer.handle(), staging.handle(), 1, &region);
        pipeline_barrier(cmd,
                         buffer_barrier(staging, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                                        VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT));
    });
    staging.invalidate();
    std::memcpy(out.data(), staging.mapped(), out.size());
}

} // namespace pelt::gpu
