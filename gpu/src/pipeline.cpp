#include "pelt/gpu/pipeline.h"

#include <algorithm>
#include <array>

#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {

Specialization& Specialization::set(uint32_t id, int32_t value) {
    const auto same = std::ranges::find(entries_, id, &VkSpecializationMapEntry::constantID);
    if (same != entries_.end()) {
        values_[size_t(same - entries_.begin())] = value;
        return *this;
    }
    entries_.push_back({id, uint32_t(values_.size() * sizeof(int32_t)), sizeof(int32_t)});
    values_.push_back(value);
    return *this;
}

const VkSpecializationInfo* Specialization::info() const {
    if (entries_.empty()) {
        return nullptr;
    }
    info_ = {uint32_t(entries_.size()), entries_.data(), values_.size() * sizeof(int32_t), values_.data()};
    return &info_;
}

Owned<VkShaderModule> create_shader_module(const Context& ctx, std::span<const uint32_t> spirv,
                                           const char* name) {
    VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    info.codeSize = spirv.size_bytes();
    info.pCode = spirv.data();
    Owned<VkShaderModule> module =
        create_owned(vkCreateShaderModule, ctx.device(), info, "vkCreateShaderModule");
    ctx.set_name(module.get(), name);
    return module;
}

PipelineLayout::PipelineLayout(const Context& ctx, std::span<const DescriptorBinding> bindings,
                               uint32_t push_constant_size, VkShaderStageFlags push_stages, const char* name)
    : push_constant_size_(push_constant_size) {
    std::vector<VkDescriptorSetLayoutBinding> set_bindings(bindings.size());
    for (uint32_t i = 0; i < bindings.size(); ++i) {
        set_bindings[i] = {i, bindings[i].type, 1, bindings[i].stages, nullptr};
    }
    VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    set_info.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
    set_info.bindingCount = uint32_t(set_bindings.size());
    set_info.pBindings = set_bindings.data();
    set_ = create_owned(vkCreateDescriptorSetLayout, ctx.device(), set_info, "vkCreateDescriptorSetLayout");
    ctx.set_name(set_.get(), name);

    const VkPushConstantRange range{push_stages, 0, push_constant_size};
    VkPipelineLayoutCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    info.setLayoutCount = 1;
    info.pSetLayouts = set_.address();
    info.pushConstantRangeCount = push_constant_size ? 1 : 0;
    info.pPushConstantRanges = &range;
    layout_ = create_owned(vkCreatePipelineLayout, ctx.device(), info, "vkCreatePipelineLayout");
    ctx.set_name(layout_.get(), name);
}

Owned<VkPipeline> create_compute_pipeline(const Context& ctx, const PipelineLayout& layout,
                                          std::span<const uint32_t> spirv,
                                          const Specialization& specialization, const char* name) {
    const Owned<VkShaderModule> module = create_shader_module(ctx, spirv, name);
    VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    info.stage.module = module.get();
    info.stage.pName = "main";
    info.stage.pSpecializationInfo = specialization.info();
    info.layout = layout.handle();
    VkPipeline pipeline = VK_NULL_HANDLE;
    PELT_VK_CHECK(vkCreateComputePipelines(ctx.device(), VK_NULL_HANDLE, 1, &info, nullptr, &pipeline));
    Owned<VkPipeline> owned(ctx.device(), pipeline);
    ctx.set_name(pipeline, name);
    return owned;
}

namespace {

VkPipelineColorBlendAttachmentState blend_attachment(Blend blend) {
    VkPipelineColorBlendAttachmentState state{};
    state.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                           VK_COLOR_COMPONENT_A_BIT;
    if (blend == Blend::premultiplied_over) {
        state.blendEnable = VK_TRUE;
        state.srcColorBlendFactor = VK_BLEND_FACTOR_ONE;
        state.dstColorBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
        state.colorBlendOp = VK_BLEND_OP_ADD;
        state.srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
        state.dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
        state.alphaBlendOp = VK_BLEND_OP_ADD;
    }
    return state;
}

} // namespace

Owned<VkPipeline> create_graphics_pipeline(const Context& ctx, const GraphicsPipelineDesc& desc) {
    if (desc.layout == nullptr) {
        throw Error(std::string("graphics pipeline \"") + desc.name + "\": no pipeline layout");
    }
    const Owned<VkShaderModule> vertex = create_shader_module(ctx, desc.vertex_spirv, desc.name);
    const Owned<VkShaderModule> fragment = create_shader_module(ctx, desc.fragment_spirv, desc.name);
    const VkSpecializationInfo* specialization = desc.specialization ? desc.specialization->info() : nullptr;
    std::array<VkPipelineShaderStageCreateInfo, 2> stages{};
    stages[0] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[0].module = vertex.get();
    stages[0].pName = "main";
    stages[0].pSpecializationInfo = specialization;
    stages[1] = stages[0];
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[1].module = fragment.get();

    VkPipelineVertexInputStateCreateInfo vertex_input{
        VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vertex_input.vertexBindingDescriptionCount = uint32_t(desc.vertex_bindings.size());
    vertex_input.pVertexBindingDescriptions = desc.vertex_bindings.data();
    vertex_input.vertexAttributeDescriptionCount = uint32_t(desc.vertex_attributes.size());
    vertex_input.pVertexAttributeDescriptions = desc.vertex_attributes.data();
    VkPipelineInputAssemblyStateCreateInfo assembly{
        VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    assembly.topology = desc.topology;
    VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    viewport.viewportCount = 1;
    viewport.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    raster.polygonMode = VK_POLYGON_MODE_FILL;
    raster.cullMode = desc.cull_mode;
    raster.frontFace = desc.front_face;
    raster.lineWidth = 1.0f;
    VkPipelineMultisampleStateCreateInfo multisample{
        VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    depth.depthTestEnable = desc.depth_test ? VK_TRUE : VK_FALSE;
    depth.depthWriteEnable = desc.depth_write ? VK_TRUE : VK_FALSE;
    depth.depthCompareOp = desc.depth_compare;
    const VkPipelineColorBlendAttachmentState blend = blend_attachment(desc.blend);
    VkPipelineColorBlendStateCreateInfo blend_state{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    blend_state.attachmentCount = 1;
    blend_state.pAttachments = &blend;
    const std::array<VkDynamicState, 2> dynamic_states{VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dynamic.dynamicStateCount = uint32_t(dynamic_states.size());
    dynamic.pDynamicStates = dynamic_states.data();
    VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachmentFormats = &desc.color_format;
    rendering.depthAttachmentFormat = desc.depth_format;

    VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    info.pNext = &rendering;
    info.stageCount = uint32_t(stages.size());
    info.pStages = stages.data();
    info.pVertexInputState = &vertex_input;
    info.pInputAssemblyState = &assembly;
    info.pViewportState = &viewport;
    info.pRasterizationState = &raster;
    info.pMultisampleState = &multisample;
    info.pDepthStencilState = &depth;
    info.pColorBlendState = &blend_state;
    info.pDynamicState = &dynamic;
    info.layout = desc.layout->handle();
    VkPipeline pipeline = VK_NULL_HANDLE;
    PELT_VK_CHECK(vkCreateGraphicsPipelines(ctx.device(), VK_NULL_HANDLE, 1, &info, nullptr, &pipeline));
    Owned<VkPipeline> owned(ctx.device(), pipeline);
    ctx.set_name(pipeline, desc.name);
    return owned;
}

} // namespace pelt::gpu
