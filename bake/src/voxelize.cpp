// Voxelize: GPU dispatch (shaders/bake/voxelize.comp) and its CPU twin; the math is
// shaders/common/voxelize.h.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "common/cxx.h"
#include "pelt/bake/hairs.h"
#include "pelt/bake/limits.h"
#include "pelt/bake/stages.h"
#include "pelt/core/error.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/buffer_view.h"
#include "pelt/gpu/compute_pipeline.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/timestamps.h"
#include "pelt_spirv/voxelize_comp.h"
#include "stage_util.h"

namespace pelt::bake::voxelize {
namespace {

std::vector<shader::Hair> shader_hairs(const BakeConfig& config, std::span<const HairSpec> specs) {
    std::vector<shader::Hair> hairs;
    for (const HairSpec& h : specs) {
        if (!(h.base_radius >= 0.0f && h.base_radius <= 0.5f * config.volume.tile) ||
            !(h.tip_height > 0.0f)) {
            throw Error("voxelize: hair " + std::to_string(hairs.size()) + " has base_radius " +
                        std::to_string(h.base_radius) + " and tip_height " + std::to_string(h.tip_height) +
                        "; expected 0 <= base_radius <= volume.tile / 2 and tip_height > 0");
        }
        if (!(h.value > 0.0f) || !std::isfinite(h.value) || !(std::abs(h.hue) <= 0.5f)) {
            throw Error("voxelize: hair " + std::to_string(hairs.size()) + " has tint value " +
                        std::to_string(h.value) + " and hue " + std::to_string(h.hue) +
                        "; expected a finite value > 0 and |hue| <= 0.5");
        }
        shader::Hair hair{};
        hair.root = h.root;
        hair.curl = h.curl;
        hair.base_radius = h.base_radius;
        hair.tip_height = h.tip_height;
        hair.value = h.value;
        hair.hue = h.hue;
        hairs.push_back(hair);
    }
    return hairs;
}

// Hair images per voxel column (CSR: offsets per column, then entries as voxelize.h encodes them), so a
// voxel visits only the hairs that can reach it, each through the one periodic image that does. A hair's
// footprint is the box around its axis (root to root + curl) widened by its base radius; columns wrap.
struct Bins {
    std::vector<uint32_t> offsets;
    std::vector<uint32_t> hairs;
};

Bins bin_hairs(const BakeConfig& config, const std::vector<shader::Hair>& hairs) {
    const int64_t nx = config.volume.size[0];
    const int64_t ny = config.volume.size[1];
    const double cell_x = double(config.volume.tile) / double(nx);
    const double cell_y = double(config.volume.tile) / double(ny);
    std::vector<std::vector<uint32_t>> columns(size_t(nx * ny));
    for (uint32_t h = 0; h < hairs.size(); ++h) {
        const shader::Hair& hair = hairs[h];
        const double r = hair.base_radius;
        const double x0 = std::min(hair.root.x, hair.root.x + hair.curl.x) - r;
        const double x1 = std::max(hair.root.x, hair.root.x + hair.curl.x) + r;
        const double y0 = std::min(hair.root.y, hair.root.y + hair.curl.y) - r;
        const double y1 = std::max(hair.root.y, hair.root.y + hair.curl.y) + r;
        // One extra column on each side covers rounding at the box edges.
        int64_t i0 = int64_t(std::floor(x0 / cell_x)) - 1;
        int64_t i1 = int64_t(std::floor(x1 / cell_x)) + 1;
        int64_t j0 = int64_t(std::floor(y0 / cell_y)) - 1;
        int64_t j1 = int64_t(std::floor(y1 / cell_y)) + 1;
        // A footprint wider than the tile visits a column once per image that reaches it.
        for (int64_t j = j0; j <= j1; ++j) {
            for (int64_t i = i0; i <= i1; ++i) {
                const int64_t wi = ((i % nx) + nx) % nx;
                const int64_t wj = ((j % ny) + ny) % ny;
                // The image that lands on column (wi, wj) from unwrapped column (i, j).
                const int64_t sx = (wi - i) / nx;
                const int64_t sy = (wj - j) / ny;
                if (sx < -8 || sx > 7 || sy < -8 || sy > 7) {
                    throw Error("voxelize: hair " + std::to_string(h) +
                                " reaches more than 7 tiles from its root " +
                                "(curl too long for volume.tile)");
                }
                const uint32_t entry = (h << 8) | uint32_t(sx + int64_t(shader::VOXELIZE_SHIFT_BIAS)) << 4 |
                                       uint32_t(sy + int64_t(shader::VOXELIZE_SHIFT_BIAS));
                columns[size_t(wj * nx + wi)].push_back(entry);
            }
        }
    }
    // One voxel's invocation loops over planes x (hairs of its column): that must fit the loop budget.
    for (size_t c = 0; c < columns.size(); ++c) {
        const uint64_t iterations = uint64_t(columns[c].size()) * config.volume.planes;
        if (iterations > shader_loop_budget) {
            throw Error("voxelize: voxel column (" + std::to_string(c % size_t(nx)) + ", " +
                        std::to_string(c / size_t(nx)) + ") is reached by " +
                        std::to_string(columns[c].size()) +
                        " hairs; with volume.planes = " + std::to_string(config.volume.planes) +
                        " that is more than the " + std::to_string(shader_loop_budget) +
                        " loop iterations one invocation may run (docs/bake.md \"Limits\"): use fewer or "
                        "thinner hairs, fewer planes or a finer volume.size");
        }
    }
    Bins bins;
    bins.offsets.reserve(columns.size() + 1);
    bins.offsets.push_back(0);
    for (const auto& column : columns) {
        bins.hairs.insert(bins.hairs.end(), column.begin(), column.end());
        bins.offsets.push_back(uint32_t(bins.hairs.size()));
    }
    return bins;
}

shader::VoxelizeParams make_params(const BakeConfig& config, size_t hair_count) {
    shader::VoxelizeParams p{};
    p.size_x = config.volume.size[0];
    p.size_y = config.volume.size[1];
    p.size_z = config.volume.size[2];
    p.planes = config.volume.planes;
    p.tile = config.volume.tile;
    p.height = config.volume.height;
    p.hair_count = uint32_t(hair_count);
    p.root_value = config.hair.tint.root_value;
    p.tip_value = config.hair.tint.tip_value;
    return p;
}

} // namespace

std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, StageTiming* timing,
                           const ProgressFn& progress) {
    return run_gpu_with_attributes(ctx, config, generate_hairs(config), timing, progress).density;
}

std::vector<float> run_cpu(const BakeConfig& config, StageTiming* timing, const ProgressFn& progress) {
    return run_cpu_with_attributes(config, generate_hairs(config), timing, progress).density;
}

std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, std::span<const HairSpec> specs,
                           StageTiming* timing, const ProgressFn& progress) {
    return run_gpu_with_attributes(ctx, config, specs, timing, progress).density;
}

std::vector<float> run_cpu(const BakeConfig& config, std::span<const HairSpec> specs, StageTiming* timing,
                           const ProgressFn& progress) {
    return run_cpu_with_attributes(config, specs, timing, progress).density;
}

VoxelizeOutput run_gpu_with_attributes(const gpu::Context& ctx, const BakeConfig& config, StageTiming* timing,
                                       const ProgressFn& progress) {
    return run_gpu_with_attributes(ctx, config, generate_hairs(config), timing, progress);
}

VoxelizeOutput run_cpu_with_attributes(const BakeConfig& config, StageTiming* timing,
                                       const ProgressFn& progress) {
    return run_cpu_with_attributes(config, generate_hairs(config), timing, progress);
}

VoxelizeOutput run_gpu_with_attributes(const gpu::Context& ctx, const BakeConfig& config,
                                       std::span<const HairSpec> specs, StageTiming* timing,
                                       const ProgressFn& progress) {
    const Stopwatch clock;
    const std::vector<shader::Hair> hairs = shader_hairs(config, specs);
    const Bins bins = bin_hairs(config, hairs);
    const uint64_t voxels = config.voxel_count();
    gpu::Buffer hair_buffer = gpu::create_storage_buffer(ctx, bytes_of(hairs), "voxelize hairs");
    gpu::Buffer bin_hair_buffer = gpu::create_storage_buffer(ctx, bytes_of(bins.hairs), "voxelize bin hairs");
    gpu::Buffer bin_offset_buffer =
        gpu::create_storage_buffer(ctx, bytes_of(bins.offsets), "voxelize bin offsets");
    gpu::Buffer density_buffer = gpu::create_storage_buffer(ctx, voxels * sizeof(float), "voxelize density");
    gpu::Buffer tint_buffer = gpu::create_storage_buffer(ctx, voxels * 2 * sizeof(float), "voxelize tint");
    gpu::Buffer direction_buffer =
        gpu::create_storage_buffer(ctx, voxels * 2 * sizeof(float), "voxelize hair direction");
    gpu::Specialization specialization;
    specialization.set(shader::BAKE_SPEC_SIZE_X, config.volume.size[0])
        .set(shader::BAKE_SPEC_SIZE_Y, config.volume.size[1])
        .set(shader::BAKE_SPEC_SIZE_Z, config.volume.size[2]);
    // Hairs and bin entries through texel views (voxelize.comp says why).
    const gpu::BufferView hair_texels(ctx, hair_buffer, VK_FORMAT_R32G32B32A32_SFLOAT,
                                      "voxelize hair texels");
    const gpu::BufferView bin_texels(ctx, bin_hair_buffer, VK_FORMAT_R32_UINT, "voxelize bin texels");
    const VkDescriptorType layout[] = {
        VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
        VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
        VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
    const gpu::ComputePipeline pipeline(ctx, pelt_spirv_voxelize_comp, layout, sizeof(shader::VoxelizeParams),
                                        specialization, "voxelize");
    gpu::GpuTimer timer(ctx);
    shader::VoxelizeParams params = make_params(config, hairs.size());
    const gpu::Binding buffers[] = {
        gpu::Binding::texels(hair_texels),        gpu::Binding::texels(bin_texels),
        gpu::Binding::storage(bin_offset_buffer), gpu::Binding::storage(density_buffer),
        gpu::Binding::storage(tint_buffer),       gpu::Binding::storage(direction_buffer)};
    const auto chunks =
        plan_chunks(voxels, shader::VOXELIZE_GROUP_SIZE, ctx.properties().limits.maxComputeWorkGroupCount[0]);
    run_gpu_chunks(ctx, chunks, voxels, timer, progress, [&](VkCommandBuffer cmd, const Chunk& chunk) {
        params.voxel_begin = chunk.begin;
        params.voxel_count = chunk.count;
        pipeline.dispatch(cmd, buffers, &params,
                          (chunk.count + shader::VOXELIZE_GROUP_SIZE - 1) / shader::VOXELIZE_GROUP_SIZE);
    });
    VoxelizeOutput output;
    output.density.resize(voxels);
    output.tint.resize(voxels * 2);
    output.direction.resize(voxels * 2);
    gpu::read_storage_buffer(ctx, density_buffer, std::as_writable_bytes(std::span(output.density)));
    gpu::read_storage_buffer(ctx, tint_buffer, std::as_writable_bytes(std::span(output.tint)));
    gpu::read_storage_buffer(ctx, direction_buffer, std::as_writable_bytes(std::span(output.direction)));
    record_timing(timing, clock, &timer);
    return output;
}

VoxelizeOutput run_cpu_with_attributes(const BakeConfig& config, std::span<const HairSpec> specs,
                                       StageTiming* timing, const ProgressFn& progress) {
    const Stopwatch clock;
    const std::vector<shader::Hair> hairs = shader_hairs(config, specs);
    const Bins bins = bin_hairs(config, hairs);
    const uint64_t voxels = config.voxel_count();
    const shader::VoxelizeParams params = make_params(config, hairs.size());
    VoxelizeOutput output;
    output.density.resize(voxels);
    output.tint.resize(voxels * 2);
    output.direction.resize(voxels * 2);
    run_cpu_chunks(plan_chunks(voxels, shader::VOXELIZE_GROUP_SIZE, UINT32_MAX), voxels,
                   shader::VOXELIZE_GROUP_SIZE, progress, [&](uint32_t index) {
                       const shader::VoxelizeVoxel voxel = shader::voxelize_voxel(
                           hairs.data(), bins.hairs.data(), bins.offsets.data(), params, index);
                       output.density[index] = voxel.density;
                       output.tint[2 * size_t(index)] = voxel.tint.x;
                       output.tint[2 * size_t(index) + 1] = voxel.tint.y;
                       output.direction[2 * size_t(index)] = voxel.direction.x;
                       output.direction[2 * size_t(index) + 1] = voxel.direction.y;
                   });
    record_timing(timing, clock, nullptr);
    return output;
}

} // namespace pelt::bake::voxelize
