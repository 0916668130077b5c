#pragma once

#include <cstdint>

#include <vulkan/vulkan.h>

#include "pelt/gpu/handle.h"

namespace pelt::gpu {

class Context;

// GPU time of the commands recorded between begin() and end(), accumulated over submissions:
// record begin/end into a command buffer, submit and wait, then collect(). A device without
// timestamps records nothing and reports supported() == false. Move-only.
class GpuTimer {
public:
    explicit GpuTimer(const Context& ctx);

    bool supported() const { return bool(pool_); }
    void begin(VkCommandBuffer cmd) const;
    void end(VkCommandBuffer cmd) const;
    // After the submission has completed: adds its interval to the total.
    void collect();
    double total_ms() const { return total_ms_; }
    // The interval of the last collect(), 0 before the first.
    double last_ms() const { return last_ms_; }

private:
    Owned<VkQueryPool> pool_;
    double period_ns_ = 0.0; // nanoseconds per tick
    double total_ms_ = 0.0;
    double last_ms_ = 0.0;
};

} // namespace pelt::gpu
