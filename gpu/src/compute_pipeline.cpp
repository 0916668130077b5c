#include "pelt/gpu/compute_pipeline.h"

#include <string>
#include <vector>

#include "pelt/gpu/buffer.h"
#include "pelt/gpu/buffer_view.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {

namespace {

std::vector<DescriptorBinding> compute_bindings(std::span<const VkDescriptorType> types) {
    std::vector<DescriptorBinding> bindings;
    for (const VkDescriptorType type : types) {
        bindings.push_back({type, VK_SHADER_STAGE_COMPUTE_BIT});
    }
    return bindings;
}

} // namespace

ComputePipeline::ComputePipeline(const Context& ctx, std::span<const uint32_t> spirv,
                                 std::span<const VkDescriptorType> layout, uint32_t push_constant_size,
                                 const Specialization& specialization, const char* name)
    : layout_types_(layout.begin(), layout.end()), push_descriptor_set_(ctx.cmd_push_descriptor_set),
      layout_(ctx, compute_bindings(layout), push_constant_size, VK_SHADER_STAGE_COMPUTE_BIT, name),
      pipeline_(create_compute_pipeline(ctx, layout_, spirv, specialization, name)) {}

void ComputePipeline::dispatch(VkCommandBuffer cmd, std::span<const Binding> bindings,
                               const void* push_constants, uint32_t group_count_x,
                               uint32_t group_count_y) const {
    if (bindings.size() != layout_types_.size()) {
        throw Error("ComputePipeline::dispatch: expected " + std::to_string(layout_types_.size()) +
                    " bindings, got " + std::to_string(bindings.size()));
    }
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.get());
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
    push_descriptor_set_(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_.handle(), 0, uint32_t(writes.size()),
                         writes.data());
    if (layout_.push_constant_size()) {
        vkCmdPushConstants(cmd, layout_.handle(), VK_SHADER_STAGE_COMPUTE_BIT, 0,
                           layout_.push_constant_size(), push_constants);
    }
    vkCmdDispatch(cmd, group_count_x, group_count_y, 1);
}

} // namespace pelt::gpu
