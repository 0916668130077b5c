// The reference's light integral as a compute pass (docs/accuracy.md "The light integral on the GPU"):
// ReferenceRenderer's medium and sources uploaded once, its samples sent in dispatches of one workgroup
// each, the pass's flags checked before a result is used.
#include "pelt/engine/reference_gpu.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "common/cxx.h"
#include "pelt/bake/limits.h"
#include "pelt/core/error.h"
#include "pelt/gpu/context.h"
#include "pelt_spirv/reference_light_comp.h"

namespace pelt::engine {

namespace {

template <typename T>
std::span<const std::byte> bytes_of(const std::vector<T>& v) {
    return std::as_bytes(std::span(v));
}

uint32_t surface_kind(ReferenceSurface::Kind kind) {
    switch (kind) {
    case ReferenceSurface::Kind::plane:
        return shader::REFERENCE_PLANE;
    case ReferenceSurface::Kind::sphere:
        return shader::REFERENCE_SPHERE;
    case ReferenceSurface::Kind::torus:
        return shader::REFERENCE_TORUS;
    }
    return shader::REFERENCE_PLANE;
}

shader::ReferenceLightParams make_params(const ReferenceMedium& m) {
    shader::ReferenceLightParams p{};
    p.cell = glm::vec4(glm::vec3(m.cell), float(m.height));
    const ReferenceSurface& s = m.surface;
    switch (s.kind) {
    case ReferenceSurface::Kind::plane:
        p.surface = glm::vec4(s.size, 0.0f, 0.0f, 0.0f);
        break;
    case ReferenceSurface::Kind::sphere:
        p.surface = glm::vec4(s.radius, 0.0f, 0.0f, 0.0f);
        break;
    case ReferenceSurface::Kind::torus:
        p.surface = glm::vec4(s.major_radius, s.minor_radius, 0.0f, 0.0f);
        break;
    }
    p.fur = glm::vec4(float(m.fur_length), float(m.tiling.x), float(m.tiling.y), float(m.extinction));
    p.march = glm::vec4(float(m.step), float(m.nominal_chord), float(m.min_chord), 0.0f);
    // The torus tracer's smallest step: 1e-7 of the fur's length as on the CPU, but at least 8 float ulps
    // of the largest ray parameter a light ray reaches inside the bounding sphere (2 radii), so that a step
    // always moves t.
    const double epsilon = std::max(1e-7 * m.fur_length, 8.0 * 2.0 * m.bound_radius * double(FLT_EPSILON));
    const float limit =
        std::isfinite(m.depth_limit) ? float(m.depth_limit) : std::numeric_limits<float>::infinity();
    p.limits = glm::vec4(limit, float(m.bound_radius), float(epsilon), 0.0f);
    p.size_x = m.size[0];
    p.size_y = m.size[1];
    p.size_z = m.size[2];
    p.kind = surface_kind(s.kind);
    p.bilinear = m.density_filter == DensityFilter::bilinear ? 1u : 0u;
    p.below_open = m.below_open ? 1u : 0u;
    p.empty = m.empty ? 1u : 0u;
    p.top_empty_level = m.top_empty_level;
    p.source_count = uint32_t(m.source_directions.size());
    p.loop_budget = uint32_t(bake::shader_loop_budget);
    return p;
}

std::vector<glm::vec4> make_sources(const ReferenceMedium& m) {
    std::vector<glm::vec4> sources;
    sources.reserve(2 * m.source_directions.size());
    for (size_t i = 0; i < m.source_directions.size(); ++i) {
        sources.emplace_back(glm::vec3(m.source_directions[i]), 0.0f);
        sources.emplace_back(glm::vec3(m.source_power[i]), 0.0f);
    }
    return sources;
}

void check_range(const gpu::Context& ctx, uint64_t bytes, const char* what) {
    const uint64_t range = ctx.properties().limits.maxStorageBufferRange;
    if (bytes > range) {
        throw Error("reference (GPU): the " + std::string(what) + " needs a " + std::to_string(bytes) +
                    "-byte storage buffer; the device allows " + std::to_string(range));
    }
}

constexpr VkDescriptorType kLayout[] = {
    VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
    VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};

} // namespace

ReferenceLightGpu::ReferenceLightGpu(const gpu::Context& ctx, const ReferenceRenderer& renderer)
    : ctx_(ctx), pipeline_(ctx, pelt_spirv_reference_light_comp, kLayout, sizeof(shader::ReferenceLightPush),
                           gpu::Specialization{}, "reference light") {
    const ReferenceMedium m = renderer.medium();
    if (m.light_medium != ReferenceOptions::LightMedium::curved) {
        throw Error(
            "reference (GPU): the light pass integrates the curved medium only; the diagnostic's flat "
            "and baked light media are the CPU's (ReferenceOptions::light_medium)");
    }
    if (!m.mesh_shadows) {
        throw Error("reference (GPU): the light pass follows every light ray across the mesh; the light "
                    "without the mesh's own shadow is the CPU's (ReferenceOptions::mesh_shadows)");
    }
    const std::vector<shader::ReferenceLightParams> params = {make_params(m)};
    const std::vector<glm::vec4> sources = make_sources(m);
    check_range(ctx, sources.size() * sizeof(glm::vec4),
                "light sources"); // the density's view checks its own
    params_ = gpu::create_storage_buffer(ctx, bytes_of(params), "reference params");
    density_ = gpu::create_storage_buffer(ctx, std::as_bytes(m.density), "reference density");
    density_texels_.emplace(ctx, density_, VK_FORMAT_R32_SFLOAT, "reference density texels");
    sources_ = gpu::create_storage_buffer(ctx, bytes_of(sources), "reference sources");
}

void ReferenceLightGpu::evaluate(std::span<const EmissionSample> samples,
                                 std::span<glm::dvec3> incident) const {
    if (incident.size() != samples.size()) {
        throw Error("reference (GPU): " + std::to_string(samples.size()) + " samples but room for " +
                    std::to_string(incident.size()) + " results");
    }
    const uint32_t max_groups_x = ctx_.properties().limits.maxComputeWorkGroupCount[0];
    for (size_t first = 0; first < samples.size(); first += queries_per_submission) {
        const uint32_t count = uint32_t(std::min<size_t>(queries_per_submission, samples.size() - first));
        std::vector<glm::vec4> queries(count);
        for (uint32_t i = 0; i < count; ++i) {
            const EmissionSample& s = samples[first + i];
            queries[i] = glm::vec4(glm::vec3(s.position), s.on_skin ? 1.0f : 0.0f);
        }
        const gpu::Buffer query_buffer =
            gpu::create_storage_buffer(ctx_, bytes_of(queries), "reference queries");
        const gpu::Buffer result_buffer =
            gpu::create_storage_buffer(ctx_, VkDeviceSize(count) * sizeof(glm::vec4), "reference results");
        shader::ReferenceLightPush push{};
        push.first = 0;
        push.count = count;
        push.groups_x = std::min(count, max_groups_x);
        const uint32_t groups_y = (count + push.groups_x - 1) / push.groups_x;
        const gpu::Binding bindings[] = {gpu::Binding::storage(params_),
                                         gpu::Binding::texels(*density_texels_),
                                         gpu::Binding::storage(sources_), gpu::Binding::storage(query_buffer),
                                         gpu::Binding::storage(result_buffer)};
        ctx_.submit_and_wait(
            [&](VkCommandBuffer cmd) { pipeline_.dispatch(cmd, bindings, &push, push.groups_x, groups_y); });
        std::vector<glm::vec4> results(count);
        gpu::read_storage_buffer(ctx_, result_buffer, std::as_writable_bytes(std::span(results)));
        for (uint32_t i = 0; i < count; ++i) {
            const uint32_t flags = uint32_t(results[i].w);
            if (flags != 0) {
                const glm::dvec3 p = samples[first + i].position;
                throw Error(
                    "reference (GPU): sample " + std::to_string(first + i) + " at (" + std::to_string(p.x) +
                    ", " + std::to_string(p.y) + ", " + std::to_string(p.z) + "): " +
                    ((flags & shader::REFERENCE_LOOP_BUDGET_EXCEEDED) != 0
                         ? "a light ray needed more than " + std::to_string(bake::shader_loop_budget) +
                               " loop iterations of one invocation"
                         : std::string("a light ray had more fur intervals than ") +
                               std::to_string(shader::REFERENCE_MAX_INTERVALS)) +
                    "; render this scene with the CPU reference");
            }
            incident[first + i] = glm::dvec3(results[i]);
        }
    }
}

ReferenceImage render_reference_gpu(const gpu::Context& ctx, const ReferenceScene& scene,
                                    const bake::BakeResult& bake, uint32_t width, uint32_t height,
                                    const ReferenceOptions& options) {
    const ReferenceRenderer renderer(scene, bake, options);
    const ReferenceLightGpu light(ctx, renderer);
    return renderer.render(width, height, &light);
}

} // namespace pelt::engine
