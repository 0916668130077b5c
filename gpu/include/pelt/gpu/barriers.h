#pragma once

#include <span>

#include <vulkan/vulkan.h>

namespace pelt::gpu {

class Buffer;
class Image;

// Synchronization2 barriers with explicit stages and accesses (never ALL_COMMANDS as a shortcut). The
// helpers return the barrier; pipeline_barrier records any number of them in one vkCmdPipelineBarrier2.

VkMemoryBarrier2 memory_barrier(VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                                VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access);

// The whole buffer.
VkBufferMemoryBarrier2 buffer_barrier(const Buffer& buffer, VkPipelineStageFlags2 src_stage,
                                      VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage,
                                      VkAccessFlags2 dst_access);

// All layers of the image's aspect (colour, or depth), also transitioned from old_layout to new_layout
// (UNDEFINED discards the contents). Does not update the image's recorded state (Image::set_state).
VkImageMemoryBarrier2 image_barrier(const Image& image, VkPipelineStageFlags2 src_stage,
                                    VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage,
                                    VkAccessFlags2 dst_access, VkImageLayout old_layout,
                                    VkImageLayout new_layout);
// The same for an image Pelt does not own (a swapchain's), over `range`.
VkImageMemoryBarrier2 image_barrier(VkImage image, const VkImageSubresourceRange& range,
                                    VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                                    VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access,
                                    VkImageLayout old_layout, VkImageLayout new_layout);

struct Barriers {
    std::span<const VkMemoryBarrier2> memory;
    std::span<const VkBufferMemoryBarrier2> buffers;
    std::span<const VkImageMemoryBarrier2> images;
};

// One vkCmdPipelineBarrier2 for all of `barriers`.
void pipeline_barrier(VkCommandBuffer cmd, const Barriers& barriers);
void pipeline_barrier(VkCommandBuffer cmd, const VkMemoryBarrier2& barrier);
void pipeline_barrier(VkCommandBuffer cmd, const VkBufferMemoryBarrier2& barrier);
void pipeline_barrier(VkCommandBuffer cmd, const VkImageMemoryBarrier2& barrier);

} // namespace pelt::gpu
