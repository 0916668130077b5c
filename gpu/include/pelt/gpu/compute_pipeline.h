#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <vulkan/vulkan.h>

#include "pelt/gpu/handle.h"
#include "pelt/gpu/pipeline.h"

namespace pelt::gpu {

class Buffer;
class BufferView;
class Context;

// One descriptor of a dispatch: a storage buffer or a uniform texel buffer (a formatted view of a buffer).
struct Binding {
    VkDescriptorType type = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    const Buffer* buffer = nullptr;
    const BufferView* view = nullptr;

    static Binding storage(const Buffer& buffer) {
        return {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, &buffer, nullptr};
    }
    static Binding texels(const BufferView& view) {
        return {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, nullptr, &view};
    }
};

// A compute pipeline whose binding i has descriptor type layout[i] (pushed with VK_KHR_push_descriptor)
// and whose push constant block is `push_constant_size` bytes, its constants set by id. Move-only.
class ComputePipeline {
public:
    ComputePipeline(const Context& ctx, std::span<const uint32_t> spirv,
                    std::span<const VkDescriptorType> layout, uint32_t push_constant_size,
                    const Specialization& specialization, const char* name);

    // Binds the pipeline, pushes bindings[i] as binding i and the push constants, then dispatches
    // group_count_x * group_count_y workgroups.
    void dispatch(VkCommandBuffer cmd, std::span<const Binding> bindings, const void* push_constants,
                  uint32_t group_count_x, uint32_t group_count_y = 1) const;

private:
    std::vector<VkDescriptorType> layout_types_;
    PFN_vkCmdPushDescriptorSetKHR push_descriptor_set_ = nullptr;
    PipelineLayout layout_;
    Owned<VkPipeline> pipeline_;
};

} // namespace pelt::gpu
