#pragma once

#include <optional>

#include "pelt/core/enum_names.h"

#include "pelt/bake/bake_file.h"
#include "pelt/bake/bake_result.h"
#include "pelt/bake/stages.h"

namespace pelt::bake {

enum class Backend { gpu, cpu };
// Their names in `--backend` and in the --timings JSON.
inline constexpr EnumNames<Backend, 2> backend_names{{{Backend::gpu, "gpu"}, {Backend::cpu, "cpu"}}};

struct BakeOptions {
    Backend backend = Backend::gpu;
    const gpu::Context* context = nullptr; // required for Backend::gpu
    // Called with (stage name, finished fraction of the whole bake).
    std::function<void(const char* stage, double fraction)> progress;
};

struct BakeTimings {
    std::optional<StageTiming> voxelize; // absent when the density came from a volume file
    StageTiming transfer;
    StageTiming zh_fit;
    std::optional<StageTiming> direct_map; // absent without a map (transfer.direct_map 0)
};

// Runs voxelize, transfer, zh_fit and (with transfer.direct_map > 0) direct_map for the config.
BakeResult bake(const BakeConfig& config, const BakeOptions& options, BakeTimings* timings = nullptr);

// Runs transfer and zh_fit for a given density volume; config.volume.size must equal volume.size.
BakeResult bake_volume(const BakeConfig& config, const DensityVolume& volume, const BakeOptions& options,
                       BakeTimings* timings = nullptr);

} // namespace pelt::bake
