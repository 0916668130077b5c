#pragma once

#include <cstdint>
#include <span>

#include <vulkan/vulkan.h>

namespace pelt::gpu {

class Buffer;
class Context;

// A compute pipeline whose bindings 0 .. n-1 are storage buffers (pushed with VK_KHR_push_descriptor) and
// whose push constant block is `push_constant_size` bytes. specialization[i] is constant_id i (int32).
class ComputePipeline {
public:
    ComputePipeline(const Context& ctx, std::span<const uint32_t> spirv, uint32_t storage_buffer_count,
                    uint32_t push_constant_size, std::span<const int32_t> specialization, const char* name);
    ~ComputePipeline();
    ComputePipeline(const ComputePipeline&) = delete;
    ComputePipeline& operator=(const ComputePipeline&) = delete;

    // Binds the pipeline, pushes buffers[i] as binding i and the push constants, then dispatches
    // group_count_x * group_count_y workgroups.
    void dispatch(VkCommandBuffer cmd, std::span<const Buffer* const> buffers, const void* push_constants,
                  uint32_t group_count_x, uint32_t group_count_y = 1) const;

private:
    const Context& ctx_;
    uint32_t storage_buffer_count_ = 0;
    uint32_t push_constant_size_ = 0;
    VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
    VkPipelineLayout layout_ = VK_NULL_HANDLE;
    VkPipeline pipeline_ = VK_NULL_HANDLE;
};

} // namespace pelt::gpu
