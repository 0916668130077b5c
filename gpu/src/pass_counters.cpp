#include "pelt/gpu/pass_counters.h"

#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {
namespace {

// In the order vkGetQueryPoolResults returns them: by increasing bit.
constexpr VkQueryPipelineStatisticFlags statistic_bits =
    VK_QUERY_PIPELINE_STATISTIC_INPUT_ASSEMBLY_PRIMITIVES_BIT |
    VK_QUERY_PIPELINE_STATISTIC_VERTEX_SHADER_INVOCATIONS_BIT |
    VK_QUERY_PIPELINE_STATISTIC_CLIPPING_PRIMITIVES_BIT |
    VK_QUERY_PIPELINE_STATISTIC_FRAGMENT_SHADER_INVOCATIONS_BIT;
constexpr uint32_t statistic_count = 4;

} // namespace

PassCounters::PassCounters(const Context& ctx) : precise_(ctx.occlusion_query_precise()) {
    if (!ctx.pipeline_statistics_query()) {
        return;
    }
    VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    info.queryType = VK_QUERY_TYPE_PIPELINE_STATISTICS;
    info.queryCount = 1;
    info.pipelineStatistics = statistic_bits;
    statistics_ = create_owned(vkCreateQueryPool, ctx.device(), info, "vkCreateQueryPool");
    info.queryType = VK_QUERY_TYPE_OCCLUSION;
    info.pipelineStatistics = 0;
    occlusion_ = create_owned(vkCreateQueryPool, ctx.device(), info, "vkCreateQueryPool");
    ctx.set_name(statistics_.get(), "pass counters: pipeline statistics");
    ctx.set_name(occlusion_.get(), "pass counters: occlusion");
}

void PassCounters::begin(VkCommandBuffer cmd) const {
    if (!statistics_) {
        return;
    }
    vkCmdResetQueryPool(cmd, statistics_.get(), 0, 1);
    vkCmdResetQueryPool(cmd, occlusion_.get(), 0, 1);
    vkCmdBeginQuery(cmd, statistics_.get(), 0, 0);
    vkCmdBeginQuery(cmd, occlusion_.get(), 0, precise_ ? VK_QUERY_CONTROL_PRECISE_BIT : 0);
}

void PassCounters::end(VkCommandBuffer cmd) const {
    if (!statistics_) {
        return;
    }
    vkCmdEndQuery(cmd, occlusion_.get(), 0);
    vkCmdEndQuery(cmd, statistics_.get(), 0);
}

void PassCounters::collect() {
    if (!statistics_) {
        return;
    }
    uint64_t values[statistic_count] = {};
    PELT_VK_CHECK(vkGetQueryPoolResults(statistics_.parent(), statistics_.get(), 0, 1, sizeof(values), values,
                                        sizeof(values), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    uint64_t samples = 0;
    PELT_VK_CHECK(vkGetQueryPoolResults(occlusion_.parent(), occlusion_.get(), 0, 1, sizeof(samples),
                                        &samples, sizeof(samples),
                                        VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    last_ = {values[0], values[1], values[2], values[3], samples};
}

} // namespace pelt::gpu
