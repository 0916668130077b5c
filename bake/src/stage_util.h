#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

#include "pelt/bake/stages.h"
#include "pelt/core/parallel.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/timestamps.h"

namespace pelt::bake {

class Stopwatch {
public:
    Stopwatch() : start_(std::chrono::steady_clock::now()) {}
    double elapsed_ms() const {
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
    }

private:
    std::chrono::steady_clock::time_point start_;
};

// Voxel ranges processed one submission (GPU) or one parallel batch (CPU) at a time, so that progress can
// be reported and no dispatch exceeds the device's workgroup count limit. Both backends use the same plan.
struct Chunk {
    uint32_t begin;
    uint32_t count;
};

inline std::vector<Chunk> plan_chunks(uint64_t voxel_count, uint32_t group_size, uint32_t max_groups,
                                      uint64_t max_chunk = UINT64_MAX) {
    // About 32 chunks for a large bake, none smaller than 4096 voxels (fewer submissions for small ones).
    constexpr uint64_t min_chunk = 4096;
    constexpr uint64_t target_chunks = 32;
    uint64_t chunk = std::max(min_chunk, (voxel_count + target_chunks - 1) / target_chunks);
    chunk = (chunk + group_size - 1) / group_size * group_size;
    chunk = std::min<uint64_t>(chunk, uint64_t(max_groups) * group_size);
    chunk = std::max<uint64_t>(group_size, std::min(chunk, max_chunk / group_size * group_size));
    std::vector<Chunk> chunks;
    for (uint64_t begin = 0; begin < voxel_count; begin += chunk) {
        chunks.push_back({uint32_t(begin), uint32_t(std::min(chunk, voxel_count - begin))});
    }
    return chunks;
}

template <typename T>
std::span<const std::byte> bytes_of(const std::vector<T>& values) {
    return std::as_bytes(std::span<const T>(values));
}

// The GPU side of a stage: for each chunk, record(cmd, chunk) between the timer's marks, submit, wait,
// then report progress.
template <typename Record>
void run_gpu_chunks(const gpu::Context& ctx, const std::vector<Chunk>& chunks, uint64_t voxels,
                    gpu::GpuTimer& timer, const ProgressFn& progress, const Record& record) {
    for (const Chunk& chunk : chunks) {
        ctx.submit_and_wait([&](VkCommandBuffer cmd) {
            timer.begin(cmd);
            record(cmd, chunk);
            timer.end(cmd);
        });
        timer.collect();
        if (progress) {
            progress(double(chunk.begin + chunk.count) / double(voxels));
        }
    }
}

// The CPU twin's side: voxel(index) for every voxel of each chunk on all threads, then progress.
template <typename Voxel>
void run_cpu_chunks(const std::vector<Chunk>& chunks, uint64_t voxels, uint32_t grain,
                    const ProgressFn& progress, const Voxel& voxel) {
    for (const Chunk& chunk : chunks) {
        parallel_for(chunk.count, grain, [&](size_t begin, size_t end) {
            for (size_t i = begin; i < end; ++i) {
                voxel(chunk.begin + uint32_t(i));
            }
        });
        if (progress) {
            progress(double(chunk.begin + chunk.count) / double(voxels));
        }
    }
}

inline void record_timing(StageTiming* timing, const Stopwatch& clock, const gpu::GpuTimer* timer) {
    if (timing) {
        timing->wall_ms = clock.elapsed_ms();
        timing->gpu_ms = timer && timer->supported() ? std::optional(timer->total_ms()) : std::nullopt;
    }
}

} // namespace pelt::bake
