#pragma once

#include <vulkan/vulkan.h>

namespace pelt::gpu {

class Buffer;
class Image;

// Synchronization2 barriers with explicit stages and accesses (never ALL_COMMANDS as a shortcut).
void memory_barrier(VkCommandBuffer cmd, VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                    VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access);

void buffer_barrier(VkCommandBuffer cmd, const Buffer& buffer, VkPipelineStageFlags2 src_stage,
                    VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access);

// Also transitions all layers of the image's aspect (colour, or depth) from old_layout to new_layout
// (UNDEFINED discards the contents). Does not update the image's recorded state (Image::set_state).
void image_barrier(VkCommandBuffer cmd, const Image& image, VkPipelineStageFlags2 src_stage,
                   VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access,
                   VkImageLayout old_layout, VkImageLayout new_layout);

} // namespace pelt::gpu
