#pragma once

#include <cstdint>

#include <vulkan/vulkan.h>

namespace pelt::gpu {

class Context;

// GPU time of the commands recorded between begin() and end(), accumulated over submissions:
// record begin/end into a command buffer, submit and wait, then collect(). A device without
// timestamps records nothing and reports supported() == false.
class GpuTimer {
public:
    explicit GpuTimer(const Context& ctx);
    ~GpuTimer();
    GpuTimer(const GpuTimer&) = delete;
    GpuTimer& operator=(const GpuTimer&) = delete;

    bool supported() const { return pool_ != VK_NULL_HANDLE; }
    void begin(VkCommandBuffer cmd) const;
    void end(VkCommandBuffer cmd) const;
    // After the submission has completed: adds its interval to the total.
    void collect();
    double total_ms() const { return total_ms_; }
    // The interval of the last collect(), 0 before the first.
    double last_ms() const { return last_ms_; }

private:
    const Context& ctx_;
    VkQueryPool pool_ = VK_NULL_HANDLE;
    double total_ms_ = 0.0;
    double last_ms_ = 0.0;
};

} // namespace pelt::gpu
