// ZH fit: GPU dispatch (shaders/bake/zh_fit.comp) and its CPU twin; the math is shaders/common/zh.h.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>

#include "common/cxx.h"
#include "pelt/bake/sampling.h"
#include "pelt/bake/stages.h"
#include "pelt/core/error.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/buffer_view.h"
#include "pelt/gpu/compute_pipeline.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/timestamps.h"
#include "pelt_spirv/zh_fit_comp.h"
#include "stage_util.h"

namespace pelt::bake::zh_fit {
namespace {

shader::ZhFitParams make_params(const BakeConfig& config) {
    shader::ZhFitParams p{};
    p.candidate_count = config.zh.candidates;
    p.mode = config.zh.mode == ZhMode::refined ? shader::ZH_MODE_REFINED : shader::ZH_MODE_PAPER;
    p.candidate_step = hemisphere_spacing(config.zh.candidates);
    return p;
}

void check_sh(const BakeConfig& config, std::span<const float> sh) {
    if (sh.size() != config.voxel_count() * config.coeff_count()) {
        throw Error("zh_fit: got " + std::to_string(sh.size()) +
                    " SH values, volume.size and transfer.bands need " +
                    std::to_string(config.voxel_count() * config.coeff_count()));
    }
}

std::vector<glm::vec4> candidate_axes(const BakeConfig& config) {
    std::vector<glm::vec4> out;
    for (const glm::vec3& d : fibonacci_hemisphere(config.zh.candidates)) {
        out.emplace_back(d, 0.0f);
    }
    return out;
}

std::vector<float> candidate_basis(const std::vector<glm::vec4>& axes, uint32_t bands) {
    std::vector<glm::vec3> dirs;
    for (const glm::vec4& a : axes) {
        dirs.emplace_back(a);
    }
    return basis_table(dirs, bands);
}

// The voxels to fit: those whose SH is not all zero, in order, plus one all-zero entry at the end whose fit
// stands for every voxel left out (the hidden voxels of the transfer and any voxel that sees nothing), so
// skipping changes no voxel's lobes (docs/bake.md "Skipping hidden voxels").
struct Compaction {
    std::vector<uint32_t> fitted; // voxel indices, the zero entry not included
    std::vector<float> sh;        // (fitted.size() + 1) * coeffs
};

Compaction compact_sh(std::span<const float> sh, uint64_t voxels, uint32_t coeffs) {
    Compaction c;
    for (uint64_t v = 0; v < voxels; ++v) {
        const float* values = &sh[v * coeffs];
        if (std::any_of(values, values + coeffs, [](float x) { return x != 0.0f; })) {
            c.fitted.push_back(uint32_t(v));
            c.sh.insert(c.sh.end(), values, values + coeffs);
        }
    }
    c.sh.resize(c.sh.size() + coeffs, 0.0f);
    return c;
}

// The compacted fit's lobes back into the whole volume.
std::vector<float> scatter(const Compaction& c, const std::vector<float>& compact, uint64_t voxels,
                           uint32_t lobe_floats) {
    std::vector<float> lobes(voxels * lobe_floats);
    const float* zero_fit = &compact[c.fitted.size() * lobe_floats];
    for (uint64_t v = 0; v < voxels; ++v) {
        std::copy_n(zero_fit, lobe_floats, &lobes[v * lobe_floats]);
    }
    for (size_t f = 0; f < c.fitted.size(); ++f) {
        std::copy_n(&compact[f * lobe_floats], lobe_floats, &lobes[uint64_t(c.fitted[f]) * lobe_floats]);
    }
    return lobes;
}

} // namespace

std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, std::span<const float> sh,
                           StageTiming* timing, const ProgressFn& progress) {
    check_sh(config, sh);
    const Stopwatch clock;
    const uint64_t all_voxels = config.voxel_count();
    const Compaction compaction = compact_sh(sh, all_voxels, config.coeff_count());
    const uint64_t voxels = compaction.fitted.size() + 1;
    const std::vector<glm::vec4> axes = candidate_axes(config);
    const std::vector<float> basis = candidate_basis(axes, config.transfer.bands);

    gpu::Buffer sh_buffer =
        gpu::create_storage_buffer(ctx, std::as_bytes(std::span(compaction.sh)), "zh_fit sh");
    gpu::Buffer axis_buffer = gpu::create_storage_buffer(ctx, bytes_of(axes), "zh_fit candidates");
    gpu::Buffer basis_buffer = gpu::create_storage_buffer(ctx, bytes_of(basis), "zh_fit candidate basis");
    gpu::Buffer lobe_buffer =
        gpu::create_storage_buffer(ctx, voxels * config.lobe_floats() * sizeof(float), "zh_fit lobes");
    // The candidate table through a texel view (zh_fit.comp says why).
    const gpu::BufferView basis_texels(ctx, basis_buffer, VK_FORMAT_R32_SFLOAT,
                                       "zh_fit candidate basis texels");
    const VkDescriptorType layout[] = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                       VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                                       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
    // One pipeline per band l >= 1 (constant_id 4; ids 1-3 are unused here). With one band, the band-1
    // pipeline writes band 0 alone.
    std::vector<gpu::ComputePipeline> pipelines;
    for (uint32_t l = 1; l < std::max(2u, config.transfer.bands); ++l) {
        gpu::Specialization specialization;
        specialization.set(shader::BAKE_SPEC_BANDS, config.transfer.bands).set(shader::BAKE_SPEC_BAND, l);
        const std::string name = "zh_fit band " + std::to_string(l);
        pipelines.emplace_back(ctx, pelt_spirv_zh_fit_comp, layout, sizeof(shader::ZhFitParams),
                               specialization, name.c_str());
    }
    gpu::GpuTimer timer(ctx);
    shader::ZhFitParams params = make_params(config);
    const gpu::Binding buffers[] = {gpu::Binding::storage(sh_buffer), gpu::Binding::storage(axis_buffer),
                                    gpu::Binding::texels(basis_texels), gpu::Binding::storage(lobe_buffer)};
    const auto chunks =
        plan_chunks(voxels, shader::ZH_FIT_GROUP_SIZE, ctx.properties().limits.maxComputeWorkGroupCount[0]);
    run_gpu_chunks(ctx, chunks, voxels, timer, progress, [&](VkCommandBuffer cmd, const Chunk& chunk) {
        params.voxel_begin = chunk.begin;
        params.voxel_count = chunk.count;
        for (size_t b = 0; b < pipelines.size(); ++b) {
            if (b > 0) {
                // The bands write disjoint lobe values, but each dispatch binds the whole buffer.
                gpu::pipeline_barrier(cmd,
                                      gpu::buffer_barrier(lobe_buffer, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                          VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                                                          VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                          VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT));
            }
            pipelines[b].dispatch(cmd, buffers, &params,
                                  (chunk.count + shader::ZH_FIT_GROUP_SIZE - 1) / shader::ZH_FIT_GROUP_SIZE);
        }
    });
    std::vector<float> compact(voxels * config.lobe_floats());
    gpu::read_storage_buffer(ctx, lobe_buffer, std::as_writable_bytes(std::span(compact)));
    std::vector<float> lobes = scatter(compaction, compact, all_voxels, config.lobe_floats());
    record_timing(timing, clock, &timer);
    return lobes;
}

std::vector<float> run_cpu(const BakeConfig& config, std::span<const float> sh, StageTiming* timing,
                           const ProgressFn& progress) {
    check_sh(config, sh);
    const Stopwatch clock;
    const uint64_t all_voxels = config.voxel_count();
    const Compaction compaction = compact_sh(sh, all_voxels, config.coeff_count());
    const uint64_t voxels = compaction.fitted.size() + 1;
    const int bands = int(config.transfer.bands);
    const int coeffs = int(config.coeff_count());
    const uint32_t lobe_floats = config.lobe_floats();
    const std::vector<glm::vec4> axes = candidate_axes(config);
    const std::vector<float> basis = candidate_basis(axes, config.transfer.bands);
    const shader::ZhFitParams params = make_params(config);
    std::vector<float> compact(voxels * lobe_floats);
    run_cpu_chunks(plan_chunks(voxels, shader::ZH_FIT_GROUP_SIZE, UINT32_MAX), voxels,
                   shader::ZH_FIT_GROUP_SIZE, progress, [&](uint32_t index) {
                       const float* c = &compaction.sh[size_t(index) * coeffs];
                       float* out = &compact[size_t(index) * lobe_floats];
                       // Same steps as zh_fit.comp.
                       out[0] = std::sqrt(4.0f * std::numbers::pi_v<float>) * c[0];
                       for (int l = 1; l < bands; ++l) {
                           float f[shader::SH_MAX_BAND_WIDTH];
                           for (int k = 0; k < shader::SH_MAX_BAND_WIDTH; ++k) {
                               f[k] = k < 2 * l + 1 ? c[l * l + k] : 0.0f;
                           }
                           const glm::vec4 lobe =
                               shader::zh_fit_band(axes.data(), basis.data(), params, coeffs, l, f);
                           float* o = out + 1 + 4 * (l - 1);
                           o[0] = lobe.w;
                           o[1] = lobe.x;
                           o[2] = lobe.y;
                           o[3] = lobe.z;
                       }
                   });
    std::vector<float> lobes = scatter(compaction, compact, all_voxels, lobe_floats);
    record_timing(timing, clock, nullptr);
    return lobes;
}

} // namespace pelt::bake::zh_fit
