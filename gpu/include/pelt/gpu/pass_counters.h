#pragma once

#include <cstdint>

#include <vulkan/vulkan.h>

#include "pelt/gpu/handle.h"

namespace pelt::gpu {

class Context;

// What the device did for the commands between begin() and end() (docs/rendering.md "Counting the work"):
// pipeline statistics and an occlusion query, summed over every draw in the interval.
struct PassCounts {
    uint64_t input_primitives = 0;     // triangles assembled from the index buffers (all instances)
    uint64_t vertex_invocations = 0;   // vertex shader runs (a cache may reuse vertices)
    uint64_t clipped_primitives = 0;   // triangles out of clipping: those the rasterizer sets up
    uint64_t fragment_invocations = 0; // fragment shader runs as the device counts them (lavapipe: about 3x
                                       // the fragments, docs/rendering.md "Counting the work")
    uint64_t samples_passed = 0;       // samples written: past the fragment shader's discards and the tests
};

// Counts one interval per submission, like GpuTimer: record begin() and end() outside any rendering
// scope, submit and wait, then collect(). Needs the device's pipelineStatisticsQuery feature (and uses
// precise occlusion where occlusionQueryPrecise is there; otherwise samples_passed only tells zero from
// non-zero); without it records nothing and supported() is false. Move-only.
class PassCounters {
public:
    explicit PassCounters(const Context& ctx);

    bool supported() const { return bool(statistics_); }
    // Whether samples_passed is an exact count.
    bool precise() const { return precise_; }
    void begin(VkCommandBuffer cmd) const;
    void end(VkCommandBuffer cmd) const;
    // After the submission has completed: the interval's counts.
    void collect();
    const PassCounts& last() const { return last_; }

private:
    Owned<VkQueryPool> statistics_;
    Owned<VkQueryPool> occlusion_;
    bool precise_ = false;
    PassCounts last_;
};

} // namespace pelt::gpu
