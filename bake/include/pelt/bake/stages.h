#pragma once

#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "pelt/bake/config.h"
#include "pelt/bake/hairs.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::bake {

// Wall-clock time of a stage (inputs up, pipeline, dispatches, results down) and, on the GPU backend
// with timestamps, the GPU time of its dispatches.
struct StageTiming {
    double wall_ms = 0.0;
    std::optional<double> gpu_ms;
};

// Called with the finished fraction of the stage (0..1] after each chunk of work.
using ProgressFn = std::function<void(double fraction)>;

// The three bake stages. Each has a GPU implementation (shaders/bake/<stage>.comp) and a multi-threaded
// CPU twin running the same math (shaders/common/<stage>.h) on the same inputs; docs/bake.md has the
// equations. Voxel layout and lobe layout: bake_result.h.
// What voxelize produces: per voxel the density, the tint, (value, hue) interleaved, and the hair
// direction, (x, y) interleaved (2 floats per voxel each, layout in bake_result.h).
struct VoxelizeOutput {
    std::vector<float> density;
    std::vector<float> tint;
    std::vector<float> direction;
};

namespace voxelize {
// Density per voxel from the config's hairs (generate_hairs in hairs.h).
std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, StageTiming* timing = nullptr,
                           const ProgressFn& progress = {});
std::vector<float> run_cpu(const BakeConfig& config, StageTiming* timing = nullptr,
                           const ProgressFn& progress = {});
// The same for hairs given explicitly (config.hair.seed and coats are ignored; radii must stay below
// volume.tile / 2, values > 0, |hue| <= 0.5; config.hair.tint's root-to-tip gradient still applies).
std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, std::span<const HairSpec> hairs,
                           StageTiming* timing = nullptr, const ProgressFn& progress = {});
std::vector<float> run_cpu(const BakeConfig& config, std::span<const HairSpec> hairs,
                           StageTiming* timing = nullptr, const ProgressFn& progress = {});
// Density, tint and hair direction from the same pass (the density is the one run_gpu / run_cpu return).
VoxelizeOutput run_gpu_with_attributes(const gpu::Context& ctx, const BakeConfig& config,
                                       StageTiming* timing = nullptr, const ProgressFn& progress = {});
VoxelizeOutput run_cpu_with_attributes(const BakeConfig& config, StageTiming* timing = nullptr,
                                       const ProgressFn& progress = {});
VoxelizeOutput run_gpu_with_attributes(const gpu::Context& ctx, const BakeConfig& config,
                                       std::span<const HairSpec> hairs, StageTiming* timing = nullptr,
                                       const ProgressFn& progress = {});
VoxelizeOutput run_cpu_with_attributes(const BakeConfig& config, std::span<const HairSpec> hairs,
                                       StageTiming* timing = nullptr, const ProgressFn& progress = {});
} // namespace voxelize

namespace transfer {
// config.coeff_count() SH coefficients of the transmittance per voxel.
std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, std::span<const float> density,
                           StageTiming* timing = nullptr, const ProgressFn& progress = {});
std::vector<float> run_cpu(const BakeConfig& config, std::span<const float> density,
                           StageTiming* timing = nullptr, const ProgressFn& progress = {});
} // namespace transfer

namespace direct_map {
// config.direct_map_texels() transmittances per voxel (voxel-major, texel order of direct_map_directions),
// each rounded by direct_map_round; voxels no shell fetch sees (transfer.skip_hidden) hold 0. Empty
// without a map (transfer.direct_map 0).
std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, std::span<const float> density,
                           StageTiming* timing = nullptr, const ProgressFn& progress = {});
std::vector<float> run_cpu(const BakeConfig& config, std::span<const float> density,
                           StageTiming* timing = nullptr, const ProgressFn& progress = {});
} // namespace direct_map

namespace zh_fit {
// config.lobe_floats() lobe values per voxel.
std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, std::span<const float> sh,
                           StageTiming* timing = nullptr, const ProgressFn& progress = {});
std::vector<float> run_cpu(const BakeConfig& config, std::span<const float> sh, StageTiming* timing = nullptr,
                           const ProgressFn& progress = {});
} // namespace zh_fit

} // namespace pelt::bake
