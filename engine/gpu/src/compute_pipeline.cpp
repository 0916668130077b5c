#include "pelt/gpu/compute_pipeline.h"

#include <string>
#include <vector>

#include "pelt/gpu/buffer.h"
#include "pelt/gpu/buffer_view.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {

ComputePipeline::ComputePipeline(const Context& ctx, std::span<const uint32_t> spirv,
                                 std::span<const VkDescriptorType> layout, uint32_t push_constant_size,
                                 std::span<const int32_t> specialization, const char* name)
    : ctx_(ctx), layout_types_(layout.begin(), layout.end()), push_constant_size_(push_constant_size) {
    const VkDevice device = ctx.device();
    std::vector<VkDescriptorSetLayoutBinding> bindings(layout.size());
    for (uint32_t i = 0; i < layout.size(); ++i) {
        bindings[i] = {i, layout[i], 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    }
    VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    set_info.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
    set_info.bindingCount = uint32_t(bindings.size());
    set_info.pBindings = bindings.data();

    VkShaderModule module = VK_NULL_HANDLE;
    try {
        PELT_VK_CHECK(vkCreateDescriptorSetLayout(device, &set_info, nullptr, &set_layout_));

        const VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_constant_size};
        VkPipelineLayoutCreateInfo layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        layout_info.setLayoutCount = 1;
        layout_info.pSetLayouts = &set_layout_;
        layout_info.pushConstantRangeCount = push_constant_size ? 1 : 0;
        layout_info.pPushConstantRanges = &range;
        PELT_VK_CHECK(vkCreatePipelineLayout(device, &layout_info, nullptr, &layout_));

        VkShaderModuleCreateInfo module_info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
        module_info.codeSize = spirv.size_bytes();
        module_info.pCode = spirv.data();
        PELT_VK_CHECK(vkCreateShaderModule(device, &module_info, nullptr, &module));

        std::vector<VkSpecializationMapEntry> entries(specialization.size());
        for (uint32_t i = 0; i < entries.size(); ++i) {
            entries[i] = {i, uint32_t(i * sizeof(int32_t)), sizeof(int32_t)};
        }
        VkSpecializationInfo spec{};
        spec.mapEntryCount = uint32_t(entries.size());
        spec.pMapEntries = entries.data();
        spec.dataSize = specialization.size_bytes();
        spec.pData = specialization.data();

        VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
        info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
        info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
        info.stage.module = module;
        info.stage.pName = "main";
        info.stage.pSpecializationInfo = specialization.empty() ? nullptr : &spec;
        info.layout = layout_;
        PELT_VK_CHECK(vkCreateComputePipelines(device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline_));
        ctx.set_name(VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline_), name);
    } catch (...) {
        vkDestroyShaderModule(device, module, nullptr);
        vkDestroyPipeline(device, pipeline_, nullptr);
        vkDestroyPipelineLayout(device, layout_, nullptr);
        vkDestroyDescriptorSetLayout(device, set_layout_, nullptr);
        throw;
    }
    vkDestroyShaderModule(device, module, nullptr);
}

ComputePipeline::~ComputePipeline() {
    const VkDevice device = ctx_.device();
    vkDestroyPipeline(device, pipeline_, nullptr);
    vkDestroyPipelineLayout(device, layout_, nullptr);
    vkDestroyDescriptorSetLayout(device, set_layout_, nullptr);
}

void ComputePipeline::dispatch(VkCommandBuffer cmd, std::span<const Binding> bindings,
                               const void* push_constants, uint32_t group_count_x,
                               uint32_t group_count_y) const {
    if (bindings.size() != layout_types_.size()) {
        throw Error("ComputePipeline::dispatch: expected " + std::to_string(layout_types_.size()) +
                    " bindings, got " + std::to_string(bindings.size()));
    }
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
    std::vector<VkDescriptorBufferInfo> infos(bindings.size());
    std::vector<VkBufferView> views(bindings.size());
    std::vector<VkWriteDescriptorSet> writes(bindings.size());
    for (uint32_t i = 0; i < bindings.size(); ++i) {
        if (bindings[i].type != layout_types_[i]) {
            throw Error("ComputePipeline::dispatch: binding " + std::to_string(i) +
                        " has the wrong descriptor type");
        }
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstBinding = i;
        writes[i].descriptorCount = 1;
        writes[i].descriptorType = bindings[i].type;
        if (bindings[i].type == VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER) {
            views[i] = bindings[i].view->handle();
            writes[i].pTexelBufferView = &views[i];
        } else {
            infos[i] = {bindings[i].buffer->handle(), 0, VK_WHOLE_SIZE};
            writes[i].pBufferInfo = &infos[i];
        }
    }
    ctx_.cmd_push_descriptor_set(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, uint32_t(writes.size()),
                                 writes.data());
    if (push_constant_size_) {
        vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_constant_size_, push_constants);
    }
    vkCmdDispatch(cmd, group_count_x, group_count_y, 1);
}

} // namespace pelt::gpu
