#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <span>
#include <vector>

#include "pelt/bake/stages.h"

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
std::span<const std::byte> bytes_of(std::span<const T> values) {
    return std::as_bytes(values);
}

template <typename T>
std::span<const std::byte> bytes_of(const std::vector<T>& values) {
    return std::as_bytes(std::span<const T>(values));
}

} // namespace pelt::bake
