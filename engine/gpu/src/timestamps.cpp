#include "pelt/gpu/timestamps.h"

#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"

namespace pelt::gpu {

GpuTimer::GpuTimer(const Context& ctx) : ctx_(ctx) {
    if (ctx.timestamp_period_ns() <= 0.0) {
        return;
    }
    VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    info.queryType = VK_QUERY_TYPE_TIMESTAMP;
    info.queryCount = 2;
    PELT_VK_CHECK(vkCreateQueryPool(ctx.device(), &info, nullptr, &pool_));
}

GpuTimer::~GpuTimer() {
    if (pool_) {
        vkDestroyQueryPool(ctx_.device(), pool_, nullptr);
    }
}

void GpuTimer::begin(VkCommandBuffer cmd) const {
    if (!pool_) {
        return;
    }
    vkCmdResetQueryPool(cmd, pool_, 0, 2);
    vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_TOP_OF_PIPE_BIT, pool_, 0);
}

void GpuTimer::end(VkCommandBuffer cmd) const {
    if (!pool_) {
        return;
    }
    vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_BOTTOM_OF_PIPE_BIT, pool_, 1);
}

void GpuTimer::collect() {
    if (!pool_) {
        return;
    }
    uint64_t ticks[2] = {0, 0};
    PELT_VK_CHECK(vkGetQueryPoolResults(ctx_.device(), pool_, 0, 2, sizeof(ticks), ticks, sizeof(uint64_t),
                                        VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    last_ms_ = double(ticks[1] - ticks[0]) * ctx_.timestamp_period_ns() * 1.0e-6;
    total_ms_ += last_ms_;
}

} // namespace pelt::gpu
