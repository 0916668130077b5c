// pelt-bench's skip case (docs/performance.md "Skipping hidden voxels"): the transfer and ZH fit of a
// sparse fur, baked with and without skipping the voxels no shell fetch can see, interleaved, on the GPU
// and the CPU twin; the visible voxels' results are compared bit for bit.
#include "skip_case.h"
#include "bench_util.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "pelt/bake/config.h"
#include "pelt/bake/stages.h"
#include "pelt/bake/visibility.h"
#include "pelt/gpu/context.h"

namespace pelt::bench {

namespace {} // namespace

std::string run_skip_case(uint32_t rounds) {
    const auto ctx = gpu::Context::create();
    std::ostringstream md;
    md << "Device: " << ctx->device_name()
       << "; CPU twin on all cores. Transfer and ZH fit wall ms, median of " << rounds
       << " interleaved rounds; the density is voxelized once.\n\n";
    md << "| fur | voxels with hair | visible | backend | transfer full | transfer skip | skip / full | "
          "zh_fit full | zh_fit skip | visible voxels identical |\n";
    md << "|---|---:|---:|---|---:|---:|---:|---:|---:|---|\n";
    struct Fur {
        std::string name;
        bake::BakeConfig config;
    };
    std::vector<Fur> furs;
    furs.push_back({"default (1500 + 200 hairs)", bake::default_config()});
    bake::BakeConfig sparse = bake::default_config();
    sparse.hair.coats.resize(1);
    sparse.hair.coats[0].name = "sparse";
    sparse.hair.coats[0].count = 12;
    sparse.hair.coats[0].radius = {0.01f, 0.02f};
    sparse.hair.coats[0].length = {0.35f, 0.5f};
    sparse.hair.coats[0].curl = {0.02f, 0.08f};
    furs.push_back({"sparse (12 hairs)", sparse});
    sparse.hair.coats[0].count = 60;
    furs.push_back({"sparse (60 hairs)", sparse});
    for (Fur& fur : furs) {
        bake::BakeConfig full = fur.config;
        full.transfer.skip_hidden = false;
        bake::BakeConfig skip = fur.config;
        skip.transfer.skip_hidden = true;
        const std::vector<float> density = bake::voxelize::run_cpu(full);
        const size_t haired =
            size_t(std::count_if(density.begin(), density.end(), [](float d) { return d > 0.0f; }));
        const std::vector<uint32_t> visible = bake::visible_voxels(skip, density);
        const double voxels = double(full.voxel_count());
        for (const bool gpu : {true, false}) {
            std::vector<double> t_full, t_skip, z_full, z_skip;
            std::vector<float> sh_full, sh_skip, lobes_full, lobes_skip;
            for (uint32_t r = 0; r < rounds; ++r) {
                for (const bool skipping : {false, true}) {
                    const bake::BakeConfig& c = skipping ? skip : full;
                    bake::StageTiming transfer_time;
                    bake::StageTiming fit_time;
                    std::vector<float> sh = gpu ? bake::transfer::run_gpu(*ctx, c, density, &transfer_time)
                                                : bake::transfer::run_cpu(c, density, &transfer_time);
                    std::vector<float> lobes = gpu ? bake::zh_fit::run_gpu(*ctx, c, sh, &fit_time)
                                                   : bake::zh_fit::run_cpu(c, sh, &fit_time);
                    (skipping ? t_skip : t_full).push_back(transfer_time.wall_ms);
                    (skipping ? z_skip : z_full).push_back(fit_time.wall_ms);
                    (skipping ? sh_skip : sh_full) = std::move(sh);
                    (skipping ? lobes_skip : lobes_full) = std::move(lobes);
                }
            }
            bool identical = true;
            const uint32_t coeffs = full.coeff_count();
            const uint32_t lobe_floats = full.lobe_floats();
            for (const uint32_t v : visible) {
                identical = identical &&
                            std::equal(&sh_full[uint64_t(v) * coeffs], &sh_full[uint64_t(v + 1) * coeffs],
                                       &sh_skip[uint64_t(v) * coeffs]) &&
                            std::equal(&lobes_full[uint64_t(v) * lobe_floats],
                                       &lobes_full[uint64_t(v + 1) * lobe_floats],
                                       &lobes_skip[uint64_t(v) * lobe_floats]);
            }
            md << "| " << fur.name << " | " << fixed(100.0 * double(haired) / voxels, 1) << "% | "
               << fixed(100.0 * double(visible.size()) / voxels, 1) << "% | " << (gpu ? "GPU" : "CPU")
               << " | " << fixed(median(t_full), 1) << " | " << fixed(median(t_skip), 1) << " | "
               << fixed(median(t_skip) / median(t_full), 2) << "x | " << fixed(median(z_full), 1) << " | "
               << fixed(median(z_skip), 1) << " | " << (identical ? "yes" : "NO") << " |\n";
        }
    }
    return md.str();
}

} // namespace pelt::bench
