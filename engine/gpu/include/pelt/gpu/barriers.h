#pragma once

#include <vulkan/vulkan.h>

namespace pelt::gpu {

class Buffer;

// Synchronization2 barriers with explicit stages and accesses (never ALL_COMMANDS as a shortcut).
void memory_barrier(VkCommandBuffer cmd, VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                    VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access);

void buffer_barrier(VkCommandBuffer cmd, const Buffer& buffer, VkPipelineStageFlags2 src_stage,
                    VkAccessFlags2 src_access, VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access);

} // namespace pelt::gpu
