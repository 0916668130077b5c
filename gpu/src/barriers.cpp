#include "pelt/gpu/barriers.h"

#include "pelt/gpu/buffer.h"
#include "pelt/gpu/image.h"

namespace pelt::gpu {

VkMemoryBarrier2 memory_barrier(VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                                VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access) {
    VkMemoryBarrier2 barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
    barrier.srcStageMask = src_stage;
    barrier.srcAccessMask = src_access;
    barrier.dstStageMask = dst_stage;
    barrier.dstAccessMask = dst_access;
    return barrier;
}

VkBufferMemoryBarrier2 buffer_barrier(const Buffer& buffer, VkPipelineStageFlags2 src_stage,
                                      VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage,
                                      VkAccessFlags2 dst_access) {
    VkBufferMemoryBarrier2 barrier{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER_2};
    barrier.srcStageMask = src_stage;
    barrier.srcAccessMask = src_access;
    barrier.dstStageMask = dst_stage;
    barrier.dstAccessMask = dst_access;
    barrier.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.buffer = buffer.handle();
    barrier.offset = 0;
    barrier.size = VK_WHOLE_SIZE;
    return barrier;
}

VkImageMemoryBarrier2 image_barrier(VkImage image, const VkImageSubresourceRange& range,
                                    VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                                    VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access,
                                    VkImageLayout old_layout, VkImageLayout new_layout) {
    VkImageMemoryBarrier2 barrier{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
    barrier.srcStageMask = src_stage;
    barrier.srcAccessMask = src_access;
    barrier.dstStageMask = dst_stage;
    barrier.dstAccessMask = dst_access;
    barrier.oldLayout = old_layout;
    barrier.newLayout = new_layout;
    barrier.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.image = image;
    barrier.subresourceRange = range;
    return barrier;
}

VkImageMemoryBarrier2 image_barrier(const Image& image, VkPipelineStageFlags2 src_stage,
                                    VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage,
                                    VkAccessFlags2 dst_access, VkImageLayout old_layout,
                                    VkImageLayout new_layout) {
    return image_barrier(image.handle(),
                         {format_aspect(image.format()), 0, image.mip_levels(), 0, image.layers()}, src_stage,
                         src_access, dst_stage, dst_access, old_layout, new_layout);
}

void pipeline_barrier(VkCommandBuffer cmd, const Barriers& barriers) {
    VkDependencyInfo dependency{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
    dependency.memoryBarrierCount = uint32_t(barriers.memory.size());
    dependency.pMemoryBarriers = barriers.memory.data();
    dependency.bufferMemoryBarrierCount = uint32_t(barriers.buffers.size());
    dependency.pBufferMemoryBarriers = barriers.buffers.data();
    dependency.imageMemoryBarrierCount = uint32_t(barriers.images.size());
    dependency.pImageMemoryBarriers = barriers.images.data();
    vkCmdPipelineBarrier2(cmd, &dependency);
}

void pipeline_barrier(VkCommandBuffer cmd, const VkMemoryBarrier2& barrier) {
    pipeline_barrier(cmd, Barriers{.memory = std::span(&barrier, 1)});
}

void pipeline_barrier(VkCommandBuffer cmd, const VkBufferMemoryBarrier2& barrier) {
    pipeline_barrier(cmd, Barriers{.buffers = std::span(&barrier, 1)});
}

void pipeline_barrier(VkCommandBuffer cmd, const VkImageMemoryBarrier2& barrier) {
    pipeline_barrier(cmd, Barriers{.images = std::span(&barrier, 1)});
}

} // namespace pelt::gpu
