// SH transfer: GPU dispatch (shaders/bake/transfer_trace.comp, transfer_project.comp) and its CPU twin;
// the traversal is shaders/common/transfer.h.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

#include <glm/gtc/packing.hpp>

#include "common/cxx.h"
#include "crossings.h"
#include "pelt/bake/direct_map.h"
#include "pelt/bake/limits.h"
#include "pelt/bake/sampling.h"
#include "pelt/bake/stages.h"
#include "pelt/bake/visibility.h"
#include "pelt/core/error.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/buffer_view.h"
#include "pelt/gpu/compute_pipeline.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/timestamps.h"
#include "pelt_spirv/transfer_project_comp.h"
#include "pelt_spirv/transfer_trace_comp.h"
#include "stage_util.h"

namespace pelt::bake::transfer {
// The helpers below are shared with the direct-light map's stage at the end of this file.
namespace {

shader::TransferParams make_params(const BakeConfig& config) {
    const auto& t = config.transfer;
    shader::TransferParams p{};
    p.size_x = config.volume.size[0];
    p.size_y = config.volume.size[1];
    p.size_z = config.volume.size[2];
    p.direction_count = t.directions;
    p.tile = config.volume.tile;
    p.height = config.volume.height;
    p.extinction = t.extinction;
    // T < min_transmittance  <=>  r * sum rho l > -ln(min_transmittance)
    p.optical_limit = t.min_transmittance > 0.0f ? -std::log(t.min_transmittance) : shader::TRANSFER_NEVER;
    p.max_distance = t.max_distance;
    p.below_open = t.below == Below::open ? 1u : 0u;
    p.weight = float(4.0 * std::numbers::pi / t.directions);
    const uint64_t steps = transfer_max_steps(config);
    if (steps > shader_loop_budget) {
        throw Error("transfer: transfer.max_distance " + std::to_string(t.max_distance) + " allows " +
                    std::to_string(steps) + " voxel steps per ray; at most " +
                    std::to_string(shader_loop_budget) + " are supported (docs/bake.md \"Limits\")");
    }
    p.max_steps = uint32_t(steps);
    // Directions per trace invocation: up to 32, as many as the loop budget allows (a curved slab's
    // invocation walks its TRANSFER_TRACE_VOXELS voxels' lists one after the other).
    p.per_level = t.curvature > 0.0f ? 1u : 0u;
    const uint64_t walks = p.per_level != 0u ? shader::TRANSFER_TRACE_VOXELS : 1u;
    p.batch = uint32_t(std::clamp<uint64_t>(shader_loop_budget / (walks * steps + 1), 1, 32));
    return p;
}

// Transmittance buffer of one chunk: chunk voxels x N floats, at most 32 MiB.
constexpr uint64_t max_transmittance_floats = uint64_t(8) << 20;

void check_density(const BakeConfig& config, std::span<const float> density) {
    if (density.size() != config.voxel_count()) {
        throw Error("transfer: density has " + std::to_string(density.size()) +
                    " voxels, volume.size needs " + std::to_string(config.voxel_count()));
    }
}

// The traced voxels' SH (in the order of `visible`) into the whole volume, zero for the hidden voxels.
std::vector<float> scatter(const std::vector<float>& compact, const std::vector<uint32_t>& visible,
                           uint64_t voxels, uint32_t coeffs) {
    if (visible.size() == voxels) {
        return compact;
    }
    std::vector<float> sh(voxels * coeffs, 0.0f);
    for (size_t v = 0; v < visible.size(); ++v) {
        std::copy_n(&compact[v * coeffs], coeffs, &sh[uint64_t(visible[v]) * coeffs]);
    }
    return sh;
}

std::vector<glm::vec4> padded(const std::vector<glm::vec3>& directions) {
    std::vector<glm::vec4> out;
    out.reserve(directions.size());
    for (const glm::vec3& d : directions) {
        out.emplace_back(d, 0.0f);
    }
    return out;
}

// The most voxels any of `chunks` holds.
uint64_t largest(const std::vector<Chunk>& chunks) {
    uint64_t most = 0;
    for (const Chunk& chunk : chunks) {
        most = std::max<uint64_t>(most, chunk.count);
    }
    return most;
}

std::string named(const char* stage, const char* what) {
    return std::string(stage) + " " + what;
}

// transfer_trace.comp's inputs on the GPU for one direction set and its pipeline: the density halo, the
// directions, the traced voxels, the crossing lists and a transmittance buffer of `transmittance_floats`
// (the trace's output, chunk voxels x directions). `stage` prefixes the objects' debug names.
struct TraceResources {
    gpu::Buffer density;
    gpu::Buffer directions;
    gpu::Buffer transmittance;
    gpu::Buffer voxels;
    gpu::Buffer crossings;
    gpu::Buffer ranges;
    gpu::Buffer exits;
    // The density is read through a texel view: scattered reads (one voxel per lane) are several times
    // faster that way than from a storage buffer on lavapipe (docs/bake.md "Performance").
    gpu::BufferView density_texels;
    gpu::BufferView crossing_texels;
    gpu::BufferView exit_texels;
    gpu::ComputePipeline pipeline;

    TraceResources(const gpu::Context& ctx, const BakeConfig& config, const shader::TransferParams& params,
                   std::span<const float> density_volume, const std::vector<glm::vec3>& direction_set,
                   const std::vector<uint32_t>& visible, CrossingLists& lists, uint64_t transmittance_floats,
                   const char* stage)
        : density(gpu::create_storage_buffer(ctx, bytes_of(halo_density(params, density_volume)),
                                             named(stage, "density halo").c_str())),
          directions(gpu::create_storage_buffer(ctx, bytes_of(padded(direction_set)),
                                                named(stage, "directions").c_str())),
          transmittance(gpu::create_storage_buffer(ctx, transmittance_floats * sizeof(float),
                                                   named(stage, "transmittance").c_str())),
          voxels(gpu::create_storage_buffer(ctx, std::as_bytes(std::span(visible)),
                                            named(stage, "voxels").c_str())),
          crossings(
              gpu::create_storage_buffer(ctx, bytes_of(lists.crossings), named(stage, "crossings").c_str())),
          ranges(gpu::create_storage_buffer(ctx, bytes_of(lists.ranges),
                                            named(stage, "crossing ranges").c_str())),
          exits(gpu::create_storage_buffer(ctx, bytes_of(non_empty(lists.exits)),
                                           named(stage, "crossing exits").c_str())),
          density_texels(ctx, density, VK_FORMAT_R32_SFLOAT, named(stage, "density texels").c_str()),
          crossing_texels(ctx, crossings, VK_FORMAT_R32G32_SINT, named(stage, "crossing texels").c_str()),
          exit_texels(ctx, exits, VK_FORMAT_R32_UINT, named(stage, "crossing exit texels").c_str()),
          pipeline(ctx, pelt_spirv_transfer_trace_comp, layout, sizeof(shader::TransferParams),
                   specialization(config), named(stage, "trace").c_str()) {}

    std::array<gpu::Binding, 7> bindings() const {
        return {gpu::Binding::texels(density_texels),  gpu::Binding::storage(directions),
                gpu::Binding::storage(transmittance),  gpu::Binding::storage(voxels),
                gpu::Binding::texels(crossing_texels), gpu::Binding::storage(ranges),
                gpu::Binding::texels(exit_texels)};
    }

    // Records the trace of `chunk` (params.voxel_begin / voxel_count set to it) over every direction.
    void dispatch(VkCommandBuffer cmd, const shader::TransferParams& params) const {
        const uint32_t trace_voxels = shader::TRANSFER_GROUP_SIZE * shader::TRANSFER_TRACE_VOXELS;
        const auto b = bindings();
        pipeline.dispatch(cmd, b, &params, (params.voxel_count + trace_voxels - 1) / trace_voxels,
                          (params.direction_count + params.batch - 1) / params.batch);
    }

    static constexpr VkDescriptorType layout[] = {
        VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
        VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
        VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
        VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER};

    static gpu::Specialization specialization(const BakeConfig& config) {
        gpu::Specialization constants;
        constants.set(shader::BAKE_SPEC_BANDS, config.transfer.bands)
            .set(shader::BAKE_SPEC_SIZE_X, config.volume.size[0])
            .set(shader::BAKE_SPEC_SIZE_Y, config.volume.size[1])
            .set(shader::BAKE_SPEC_SIZE_Z, config.volume.size[2]);
        return constants;
    }

    // A buffer cannot be empty; no range reads a placeholder entry.
    static const std::vector<uint32_t>& non_empty(std::vector<uint32_t>& exits) {
        if (exits.empty()) {
            exits.push_back(0);
        }
        return exits;
    }
};

} // namespace

std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, std::span<const float> density,
                           StageTiming* timing, const ProgressFn& progress) {
    check_density(config, density);
    const Stopwatch clock;
    const uint32_t coeffs = config.coeff_count();
    const uint64_t voxels = config.voxel_count();
    const std::vector<uint32_t> visible = visible_voxels(config, density);
    const uint64_t traced = visible.size();
    const std::vector<glm::vec3> directions = transfer_directions(config);
    const std::vector<float> basis = basis_table(directions, config.transfer.bands);
    shader::TransferParams params = make_params(config);
    CrossingLists lists =
        build_crossings(params, directions, max_crossing_entries, config.transfer.curvature);

    const uint32_t n_directions = config.transfer.directions;
    const auto chunks =
        plan_chunks(traced, shader::TRANSFER_GROUP_SIZE, ctx.properties().limits.maxComputeWorkGroupCount[0],
                    max_transmittance_floats / n_directions);
    const uint64_t largest_chunk = largest(chunks);
    const TraceResources trace(ctx, config, params, density, directions, visible, lists,
                               largest_chunk * n_directions, "transfer");
    gpu::Buffer basis_buffer = gpu::create_storage_buffer(ctx, bytes_of(basis), "transfer basis");
    gpu::Buffer sh_buffer = gpu::create_storage_buffer(ctx, traced * coeffs * sizeof(float), "transfer sh");
    const VkDescriptorType project_layout[] = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                               VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                               VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
    const gpu::ComputePipeline project(ctx, pelt_spirv_transfer_project_comp, project_layout,
                                       sizeof(shader::TransferParams), TraceResources::specialization(config),
                                       "transfer project");
    gpu::GpuTimer timer(ctx);
    const gpu::Binding project_bindings[] = {gpu::Binding::storage(trace.transmittance),
                                             gpu::Binding::storage(basis_buffer),
                                             gpu::Binding::storage(sh_buffer)};
    run_gpu_chunks(ctx, chunks, traced, timer, progress, [&](VkCommandBuffer cmd, const Chunk& chunk) {
        params.voxel_begin = chunk.begin;
        params.voxel_count = chunk.count;
        trace.dispatch(cmd, params);
        gpu::pipeline_barrier(cmd,
                              gpu::buffer_barrier(trace.transmittance, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                  VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                                                  VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                  VK_ACCESS_2_SHADER_STORAGE_READ_BIT));
        const uint32_t project_voxels = shader::TRANSFER_GROUP_SIZE * shader::TRANSFER_PROJECT_VOXELS;
        project.dispatch(cmd, project_bindings, &params, (chunk.count + project_voxels - 1) / project_voxels);
        // The next chunk's trace overwrites the transmittance this projection reads.
        gpu::pipeline_barrier(cmd,
                              gpu::buffer_barrier(trace.transmittance, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                  VK_ACCESS_2_SHADER_STORAGE_READ_BIT,
                                                  VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                  VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT));
    });
    std::vector<float> compact(traced * coeffs);
    gpu::read_storage_buffer(ctx, sh_buffer, std::as_writable_bytes(std::span(compact)));
    std::vector<float> sh = scatter(compact, visible, voxels, coeffs);
    record_timing(timing, clock, &timer);
    return sh;
}

std::vector<float> run_cpu(const BakeConfig& config, std::span<const float> density, StageTiming* timing,
                           const ProgressFn& progress) {
    check_density(config, density);
    const Stopwatch clock;
    const uint32_t coeffs = config.coeff_count();
    const uint64_t voxels = config.voxel_count();
    const std::vector<glm::vec3> directions = transfer_directions(config);
    const std::vector<float> basis = basis_table(directions, config.transfer.bands);
    const shader::TransferParams params = make_params(config);
    const CrossingLists lists =
        build_crossings(params, directions, max_crossing_entries, config.transfer.curvature);
    const std::vector<float> halo = halo_density(params, density);
    const std::vector<uint32_t> visible = visible_voxels(config, density);
    const uint64_t traced = visible.size();
    std::vector<float> compact(traced * coeffs);
    const auto chunks = plan_chunks(traced, shader::TRANSFER_GROUP_SIZE, UINT32_MAX,
                                    max_transmittance_floats / params.direction_count);
    run_cpu_chunks(chunks, traced, shader::TRANSFER_GROUP_SIZE, progress, [&](uint32_t slot) {
        const uint32_t index = visible[slot];
        // transfer_trace.comp then transfer_project.comp, in the same order of operations.
        float c[shader::SH_MAX_COEFFS];
        std::fill(c, c + coeffs, 0.0f);
        for (uint32_t n = 0; n < params.direction_count; ++n) {
            const float t = shader::transfer_walk(
                halo.data(), lists.crossings.data(), lists.exits.data(), params,
                lists.ranges[shader::transfer_range_index(params, n, index)], directions[n].z > 0.0f, index);
            if (t == 0.0f) {
                continue;
            }
            const float* y = &basis[size_t(n) * coeffs];
            for (uint32_t i = 0; i < coeffs; ++i) {
                c[i] += t * y[i];
            }
        }
        for (uint32_t i = 0; i < coeffs; ++i) {
            compact[size_t(slot) * coeffs + i] = params.weight * c[i];
        }
    });
    std::vector<float> sh = scatter(compact, visible, voxels, coeffs);
    record_timing(timing, clock, nullptr);
    return sh;
}

} // namespace pelt::bake::transfer

namespace pelt::bake {

float light_horizon(const BakeConfig& config, uint32_t level) {
    const uint32_t levels = config.volume.size[2];
    if (level >= levels) {
        throw Error("light_horizon: level " + std::to_string(level) + " outside the fur's " +
                    std::to_string(levels) + " levels");
    }
    if (config.transfer.below == Below::open) {
        return -1.0f;
    }
    const double k = config.transfer.curvature;
    if (!(k > 0.0)) {
        return 0.0f;
    }
    // rho / (rho + z) with rho = H / k and z = (level + 1/2) H / Z: 1 / (1 + k (level + 1/2) / Z).
    const double ratio = 1.0 / (1.0 + k * (double(level) + 0.5) / double(levels));
    return float(-std::sqrt(1.0 - ratio * ratio));
}

float direct_map_horizon(const BakeConfig& config) {
    return light_horizon(config, config.volume.size[2] - 1);
}

std::vector<glm::vec3> direct_map_directions(const BakeConfig& config) {
    const uint32_t m = config.transfer.direct_map;
    const float z0 = direct_map_horizon(config);
    std::vector<glm::vec3> directions;
    directions.reserve(size_t(m) * m);
    for (uint32_t b = 0; b < m; ++b) {
        for (uint32_t a = 0; a < m; ++a) {
            const glm::vec2 e = 2.0f * (glm::vec2(float(a), float(b)) + 0.5f) / float(m) - 1.0f;
            directions.push_back(shader::direct_map_decode(e, z0));
        }
    }
    return directions;
}

std::vector<float> direct_map_level_image(const BakeResult& bake, uint32_t level) {
    const uint32_t m = bake.has_direct_map() ? bake.config.transfer.direct_map : 0;
    const auto [X, Y, Z] = bake.config.volume.size;
    std::vector<float> image(size_t(X) * m * size_t(Y) * m);
    for (uint32_t j = 0; j < Y && m > 0; ++j) {
        for (uint32_t i = 0; i < X; ++i) {
            const float* map = bake.direct_map.data() + ((uint64_t(level) * Y + j) * X + i) * m * m;
            for (uint32_t b = 0; b < m; ++b) {
                std::copy_n(map + b * m, m, image.data() + (size_t(j) * m + b) * X * m + size_t(i) * m);
            }
        }
    }
    return image;
}

double direct_map_lookup(const float* block, uint32_t m, float horizon, glm::vec3 d) {
    return direct_map_bilinear(block, m, shader::direct_map_texel(d, horizon, int(m)));
}

float direct_map_round(float transmittance) {
    return glm::unpackHalf1x16(glm::packHalf1x16(transmittance));
}

} // namespace pelt::bake

namespace pelt::bake::direct_map {
namespace {

using transfer::check_density;
using transfer::largest;
using transfer::make_params;
using transfer::TraceResources;

// The map's chunk of transmittance read back at a time: at most 2 MiB, so that the host holds little beside
// the map itself while it bakes (an 8 MiB chunk buffer, freed and allocated again at every re-bake, raised
// the viewer's resting RSS in 8 MiB steps: docs/reliability.md "Soak").
constexpr uint64_t max_chunk_floats = uint64_t(1) << 19;

// parse_config checks the map's size; a config built in code is checked here, before anything is allocated.
void check_map_size(const BakeConfig& config) {
    const uint64_t texels = config.voxel_count() * config.direct_map_texels();
    if (config.transfer.direct_map == 1 || config.transfer.direct_map > max_direct_map ||
        texels > max_direct_map_texels) {
        throw Error("direct_map: transfer.direct_map " + std::to_string(config.transfer.direct_map) +
                    " for " + std::to_string(config.voxel_count()) + " voxels; expected 0 or 2 .. " +
                    std::to_string(max_direct_map) + " and at most " + std::to_string(max_direct_map_texels) +
                    " texels in all");
    }
}

shader::TransferParams map_params(const BakeConfig& config) {
    shader::TransferParams p = make_params(config);
    p.direction_count = config.direct_map_texels();
    p.weight = 1.0f; // not projected
    return p;
}

} // namespace

std::vector<float> run_gpu(const gpu::Context& ctx, const BakeConfig& config, std::span<const float> density,
                           StageTiming* timing, const ProgressFn& progress) {
    check_density(config, density);
    check_map_size(config);
    const uint32_t texels = config.direct_map_texels();
    if (texels == 0) {
        return {};
    }
    const Stopwatch clock;
    const std::vector<uint32_t> visible = visible_voxels(config, density);
    const uint64_t traced = visible.size();
    const std::vector<glm::vec3> directions = direct_map_directions(config);
    shader::TransferParams params = map_params(config);
    CrossingLists lists =
        build_crossings(params, directions, max_crossing_entries, config.transfer.curvature);
    const auto chunks =
        plan_chunks(traced, shader::TRANSFER_GROUP_SIZE, ctx.properties().limits.maxComputeWorkGroupCount[0],
                    max_chunk_floats / texels);
    const uint64_t largest_chunk = largest(chunks);
    const TraceResources trace(ctx, config, params, density, directions, visible, lists,
                               largest_chunk * texels, "direct map");
    gpu::GpuTimer timer(ctx);
    std::vector<float> map(config.voxel_count() * texels, 0.0f);
    std::vector<float> chunk_values(largest_chunk * texels);
    for (const Chunk& chunk : chunks) {
        params.voxel_begin = chunk.begin;
        params.voxel_count = chunk.count;
        ctx.submit_and_wait([&](VkCommandBuffer cmd) {
            timer.begin(cmd);
            trace.dispatch(cmd, params);
            timer.end(cmd);
        });
        timer.collect();
        // The trace writes direction-major within the chunk: value n * count + slot.
        const std::span<float> values(chunk_values.data(), size_t(chunk.count) * texels);
        gpu::read_storage_buffer(ctx, trace.transmittance, std::as_writable_bytes(values));
        for (uint32_t slot = 0; slot < chunk.count; ++slot) {
            float* out = &map[uint64_t(visible[chunk.begin + slot]) * texels];
            for (uint32_t n = 0; n < texels; ++n) {
                out[n] = direct_map_round(values[size_t(n) * chunk.count + slot]);
            }
        }
        if (progress) {
            progress(double(chunk.begin + chunk.count) / double(traced));
        }
    }
    record_timing(timing, clock, &timer);
    return map;
}

std::vector<float> run_cpu(const BakeConfig& config, std::span<const float> density, StageTiming* timing,
                           const ProgressFn& progress) {
    check_density(config, density);
    check_map_size(config);
    const uint32_t texels = config.direct_map_texels();
    if (texels == 0) {
        return {};
    }
    const Stopwatch clock;
    const std::vector<glm::vec3> directions = direct_map_directions(config);
    const shader::TransferParams params = map_params(config);
    const CrossingLists lists =
        build_crossings(params, directions, max_crossing_entries, config.transfer.curvature);
    const std::vector<float> halo = halo_density(params, density);
    const std::vector<uint32_t> visible = visible_voxels(config, density);
    const uint64_t traced = visible.size();
    std::vector<float> map(config.voxel_count() * texels, 0.0f);
    const auto chunks =
        plan_chunks(traced, shader::TRANSFER_GROUP_SIZE, UINT32_MAX, max_chunk_floats / texels);
    run_cpu_chunks(chunks, traced, shader::TRANSFER_GROUP_SIZE, progress, [&](uint32_t slot) {
        const uint32_t index = visible[slot];
        float* out = &map[uint64_t(index) * texels];
        for (uint32_t n = 0; n < texels; ++n) {
            out[n] = direct_map_round(shader::transfer_walk(
                halo.data(), lists.crossings.data(), lists.exits.data(), params,
                lists.ranges[shader::transfer_range_index(params, n, index)], directions[n].z > 0.0f, index));
        }
    });
    record_timing(timing, clock, nullptr);
    return map;
}

} // namespace pelt::bake::direct_map
