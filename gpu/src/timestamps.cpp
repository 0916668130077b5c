#include "pelt/gpu/timestamps.h"

#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {

GpuTimer::GpuTimer(const Context& ctx) : period_ns_(ctx.timestamp_period_ns()) {
    if (period_ns_ <= 0.0) {
        return;
    }
    VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    info.queryCount = 2;
    pool_ = create_owned(vkCreateQueryPool, ctx.device(), info, "vkCreateQueryPool");
}

void GpuTimer::begin(VkCommandBuffer cmd) const {
    if (!pool_) {
        return;
    }
    vkCmdResetQueryPool(cmd, pool_.get(), 0, 2);
    vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_TOP_OF_PIPE_BIT, pool_.get(), 0);
}

void GpuTimer::end(VkCommandBuffer cmd) const {
    if (!pool_) {
        return;
    }
    vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_BOTTOM_OF_PIPE_BIT, pool_.get(), 1);
}

void GpuTimer::collect() {
    if (!pool_) {
        return;
    }
    uint64_t ticks[2] = {0, 0};
    PELT_VK_CHECK(vkGetQueryPoolResults(pool_.parent(), pool_.get(), 0, 2, sizeof(ticks), ticks,
                                        sizeof(uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    constexpr double ms_per_ns = 1.0e-6;
    last_ms_ = double(ticks[1] - ticks[0]) * period_ns_ * ms_per_ns;
    total_ms_ += last_ms_;
}

} // namespace pelt::gpu
