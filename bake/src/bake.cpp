#include "pelt/bake/bake.h"

#include <cmath>
#include <string>

#include "pelt/core/error.h"

namespace pelt::bake {
namespace {

// Share of the bake's time each stage takes at the default config (measured, docs/bake.md): progress
// only needs to be roughly proportional.
constexpr double voxelize_share = 0.05;
constexpr double zh_fit_share = 0.15;
// The direct-light map's share, relative to the transfer's: M * M directions against transfer.directions.
double direct_map_share(const BakeConfig& config, double transfer_share) {
    const double texels = config.direct_map_texels();
    return transfer_share * texels / (texels + config.transfer.directions);
}

ProgressFn stage_progress(const BakeOptions& options, const char* stage, double start, double share) {
    if (!options.progress) {
        return {};
    }
    return [&options, stage, start, share](double fraction) {
        options.progress(stage, start + share * fraction);
    };
}

void check_backend(const BakeOptions& options) {
    if (options.backend == Backend::gpu && !options.context) {
        throw Error("bake: the gpu backend needs a Vulkan context");
    }
}

BakeResult finish(const BakeConfig& config, std::vector<float> density, std::vector<float> tint,
                  std::vector<float> direction, const BakeOptions& options, BakeTimings* timings,
                  double start) {
    BakeResult result;
    result.config = config;
    result.tint = std::move(tint);
    result.direction = std::move(direction);
    StageTiming transfer_timing;
    StageTiming zh_timing;
    StageTiming map_timing;
    const double map_share = direct_map_share(config, 1.0 - start - zh_fit_share);
    const double transfer_share = 1.0 - start - zh_fit_share - map_share;
    const auto transfer_progress = stage_progress(options, "transfer", start, transfer_share);
    const auto zh_progress = stage_progress(options, "zh_fit", start + transfer_share, zh_fit_share);
    const auto map_progress = stage_progress(options, "direct_map", 1.0 - map_share, map_share);
    if (options.backend == Backend::gpu) {
        result.sh = transfer::run_gpu(*options.context, config, density, &transfer_timing, transfer_progress);
        result.lobes = zh_fit::run_gpu(*options.context, config, result.sh, &zh_timing, zh_progress);
        result.direct_map = direct_map::run_gpu(*options.context, config, density, &map_timing, map_progress);
    } else {
        result.sh = transfer::run_cpu(config, density, &transfer_timing, transfer_progress);
        result.lobes = zh_fit::run_cpu(config, result.sh, &zh_timing, zh_progress);
        result.direct_map = direct_map::run_cpu(config, density, &map_timing, map_progress);
    }
    result.density = std::move(density);
    if (timings) {
        timings->transfer = transfer_timing;
        timings->zh_fit = zh_timing;
        timings->direct_map = config.transfer.direct_map > 0 ? std::optional(map_timing) : std::nullopt;
    }
    return result;
}

} // namespace

BakeResult bake(const BakeConfig& config, const BakeOptions& options, BakeTimings* timings) {
    check_backend(options);
    StageTiming voxelize_timing;
    const auto progress = stage_progress(options, "voxelize", 0.0, voxelize_share);
    VoxelizeOutput voxels =
        options.backend == Backend::gpu
            ? voxelize::run_gpu_with_attributes(*options.context, config, &voxelize_timing, progress)
            : voxelize::run_cpu_with_attributes(config, &voxelize_timing, progress);
    if (timings) {
        timings->voxelize = voxelize_timing;
    }
    return finish(config, std::move(voxels.density), std::move(voxels.tint), std::move(voxels.direction),
                  options, timings, voxelize_share);
}

BakeResult bake_volume(const BakeConfig& config, const DensityVolume& volume, const BakeOptions& options,
                       BakeTimings* timings) {
    check_backend(options);
    if (volume.size != config.volume.size) {
        throw Error("bake: the density volume is " + std::to_string(volume.size[0]) + "x" +
                    std::to_string(volume.size[1]) + "x" + std::to_string(volume.size[2]) +
                    " but volume.size is " + std::to_string(config.volume.size[0]) + "x" +
                    std::to_string(config.volume.size[1]) + "x" + std::to_string(config.volume.size[2]));
    }
    for (size_t i = 0; i < volume.density.size(); ++i) {
        const float d = volume.density[i];
        if (!(d >= 0.0f) || !std::isfinite(d)) {
            const size_t x = i % volume.size[0];
            const size_t y = (i / volume.size[0]) % volume.size[1];
            const size_t z = i / (size_t(volume.size[0]) * volume.size[1]);
            throw Error("bake: density at voxel (" + std::to_string(x) + ", " + std::to_string(y) + ", " +
                        std::to_string(z) + ") is " + std::to_string(d) + "; expected a finite value >= 0");
        }
    }
    if (timings) {
        timings->voxelize.reset();
    }
    // No hairs, no tint and no hair direction: neutral and straight up everywhere (bake_result.h).
    return finish(config, volume.density, {}, {}, options, timings, 0.0);
}

} // namespace pelt::bake
