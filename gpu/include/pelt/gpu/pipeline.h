#pragma once

// Shader modules, pipeline layouts and pipelines (compute and graphics), every one an Owned handle.
// Pipelines use push descriptors (one set, VK_KHR_push_descriptor) and dynamic rendering.

#include <cstdint>
#include <span>
#include <vector>

#include <vulkan/vulkan.h>

#include "pelt/gpu/handle.h"

namespace pelt::gpu {

class Context;

// Specialization constants, each set by its constant_id (4-byte values: GLSL int, uint or bool).
class Specialization {
public:
    // Sets constant `id` (replacing an earlier value of the same id).
    Specialization& set(uint32_t id, int32_t value);
    Specialization& set(uint32_t id, uint32_t value) { return set(id, int32_t(value)); }

    bool empty() const { return entries_.empty(); }
    // Points into this object: valid while it lives and is not changed. Null when empty.
    const VkSpecializationInfo* info() const;

private:
    std::vector<VkSpecializationMapEntry> entries_;
    std::vector<int32_t> values_;
    mutable VkSpecializationInfo info_{};
};

Owned<VkShaderModule> create_shader_module(const Context& ctx, std::span<const uint32_t> spirv,
                                           const char* name);

// One binding of a push-descriptor set: binding i of the set is bindings[i].
struct DescriptorBinding {
    VkDescriptorType type = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    VkShaderStageFlags stages = VK_SHADER_STAGE_COMPUTE_BIT;
};

// A pipeline layout with one push-descriptor set and, when push_constant_size > 0, one push constant range
// [0, push_constant_size) visible to `push_stages`. Move-only.
class PipelineLayout {
public:
    PipelineLayout() = default;
    PipelineLayout(const Context& ctx, std::span<const DescriptorBinding> bindings,
                   uint32_t push_constant_size, VkShaderStageFlags push_stages, const char* name);

    VkPipelineLayout handle() const { return layout_.get(); }
    VkDescriptorSetLayout set_layout() const { return set_.get(); }
    uint32_t push_constant_size() const { return push_constant_size_; }

private:
    Owned<VkDescriptorSetLayout> set_;
    Owned<VkPipelineLayout> layout_;
    uint32_t push_constant_size_ = 0;
};

Owned<VkPipeline> create_compute_pipeline(const Context& ctx, const PipelineLayout& layout,
                                          std::span<const uint32_t> spirv,
                                          const Specialization& specialization, const char* name);

enum class Blend {
    none,
    premultiplied_over, // dst = src + (1 - src.a) dst, in colour and alpha alike
};

// A graphics pipeline for dynamic rendering into one colour and an optional depth attachment; viewport
// and scissor are dynamic. The defaults: triangle lists, back faces culled with counter-clockwise fronts,
// depth tested (LESS) and written, no blending.
struct GraphicsPipelineDesc {
    const PipelineLayout* layout = nullptr;
    std::span<const uint32_t> vertex_spirv;
    std::span<const uint32_t> fragment_spirv;
    const Specialization* specialization = nullptr; // for both stages; null: none
    std::span<const VkVertexInputBindingDescription> vertex_bindings;
    std::span<const VkVertexInputAttributeDescription> vertex_attributes;
    VkPrimitiveTopology topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkCullModeFlags cull_mode = VK_CULL_MODE_BACK_BIT;
    VkFrontFace front_face = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    bool depth_test = true;
    bool depth_write = true;
    VkCompareOp depth_compare = VK_COMPARE_OP_LESS;
    Blend blend = Blend::none;
    VkFormat color_format = VK_FORMAT_UNDEFINED;
    VkFormat depth_format = VK_FORMAT_UNDEFINED; // UNDEFINED: no depth attachment
    const char* name = "graphics pipeline";
};

Owned<VkPipeline> create_graphics_pipeline(const Context& ctx, const GraphicsPipelineDesc& desc);

} // namespace pelt::gpu
