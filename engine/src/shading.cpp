// The shading probe (docs/rendering.md "Shading function"): shaders/render/shading_probe.comp on the GPU
// and its CPU twin below, both running shade_probe_case (shaders/common/shading_interface.h) on the same
// packed cases, so the two see bit-identical inputs.
#include "pelt/engine/shading.h"

#include <string>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "pelt/core/parallel.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/compute_pipeline.h"
#include "pelt/gpu/context.h"
#include "pelt_spirv/shading_probe_comp.h"

namespace pelt::engine {

static_assert(shading_max_lobes == uint32_t(shader::SHADING_MAX_LOBES));

namespace {

void check_bands(uint32_t bands, const std::string& what) {
    if (bands < 1 || bands > uint32_t(shader::SH_MAX_BANDS)) {
        throw Error(what + ": bands must be in [1, " + std::to_string(shader::SH_MAX_BANDS) + "], got " +
                    std::to_string(bands));
    }
}

// All SH_MAX_COEFFS coefficients, zero past the lighting's bands (the shader reads a fixed-size array).
std::vector<glm::vec4> pack_lighting(const ShLighting& lighting, const char* where) {
    check_bands(lighting.bands, std::string(where) + ": lighting");
    if (lighting.coefficients.size() != size_t(lighting.bands) * lighting.bands) {
        throw Error(std::string(where) + ": lighting has " + std::to_string(lighting.coefficients.size()) +
                    " coefficients, bands = " + std::to_string(lighting.bands) + " needs " +
                    std::to_string(lighting.bands * lighting.bands));
    }
    std::vector<glm::vec4> out(shader::SH_MAX_COEFFS, glm::vec4(0.0f));
    for (size_t i = 0; i < lighting.coefficients.size(); ++i) {
        out[i] = glm::vec4(lighting.coefficients[i], 0.0f);
    }
    return out;
}

std::vector<shader::ShadingProbeCase> pack_cases(std::span<const ShadingCase> cases, const char* where) {
    std::vector<shader::ShadingProbeCase> out(cases.size());
    for (size_t i = 0; i < cases.size(); ++i) {
        const ShadingCase& c = cases[i];
        check_bands(c.bands, std::string(where) + ": case " + std::to_string(i));
        shader::ShadingProbeCase& p = out[i];
        for (uint32_t k = 0; k < shading_max_lobes; ++k) {
            p.lobes[k] = c.lobes[k];
        }
        p.tangent = glm::vec4(c.tbn[0], 0.0f);
        p.bitangent = glm::vec4(c.tbn[1], 0.0f);
        p.normal = glm::vec4(c.tbn[2], 0.0f);
        p.albedo = glm::vec4(c.albedo, 0.0f);
        p.g0 = c.g0;
        p.bands = c.bands;
        p.pad0 = 0;
        p.pad1 = 0;
    }
    return out;
}

} // namespace

std::vector<glm::vec3> shade_probe_gpu(const gpu::Context& ctx, std::span<const ShadingCase> cases,
                                       const ShLighting& lighting) {
    const std::vector<glm::vec4> light = pack_lighting(lighting, "shade_probe_gpu");
    const std::vector<shader::ShadingProbeCase> packed = pack_cases(cases, "shade_probe_gpu");
    if (cases.empty()) {
        return {};
    }
    const VkPhysicalDeviceLimits& limits = ctx.properties().limits;
    const uint64_t case_bytes = uint64_t(packed.size()) * sizeof(shader::ShadingProbeCase);
    if (case_bytes > limits.maxStorageBufferRange) {
        throw Error("shade_probe_gpu: " + std::to_string(cases.size()) + " cases need a " +
                    std::to_string(case_bytes) + "-byte storage buffer; the device allows " +
                    std::to_string(limits.maxStorageBufferRange));
    }
    const uint32_t count = uint32_t(cases.size());
    const uint32_t groups = (count + shader::SHADING_GROUP_SIZE - 1) / shader::SHADING_GROUP_SIZE;
    if (cases.size() > UINT32_MAX || groups > limits.maxComputeWorkGroupCount[0]) {
        throw Error("shade_probe_gpu: " + std::to_string(cases.size()) + " cases need " +
                    std::to_string(groups) + " workgroups; the device allows " +
                    std::to_string(limits.maxComputeWorkGroupCount[0]));
    }
    const gpu::Buffer case_buffer =
        gpu::create_storage_buffer(ctx, std::as_bytes(std::span(packed)), "shading cases");
    const gpu::Buffer lighting_buffer =
        gpu::create_storage_buffer(ctx, std::as_bytes(std::span(light)), "shading lighting");
    const gpu::Buffer radiance_buffer =
        gpu::create_storage_buffer(ctx, uint64_t(count) * sizeof(glm::vec4), "shading radiance");
    const VkDescriptorType layout[] = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
    const gpu::ComputePipeline probe(ctx, pelt_spirv_shading_probe_comp, layout,
                                     sizeof(shader::ShadingProbeParams), gpu::Specialization{},
                                     "shading probe");
    const gpu::Binding bindings[] = {gpu::Binding::storage(case_buffer),
                                     gpu::Binding::storage(lighting_buffer),
                                     gpu::Binding::storage(radiance_buffer)};
    const shader::ShadingProbeParams params{count, 0, 0, 0};
    ctx.submit_and_wait([&](VkCommandBuffer cmd) { probe.dispatch(cmd, bindings, &params, groups); });
    std::vector<glm::vec4> radiance(count);
    gpu::read_storage_buffer(ctx, radiance_buffer, std::as_writable_bytes(std::span(radiance)));
    std::vector<glm::vec3> out(count);
    for (uint32_t i = 0; i < count; ++i) {
        out[i] = glm::vec3(radiance[i]);
    }
    return out;
}

std::vector<glm::vec3> shade_probe_cpu(std::span<const ShadingCase> cases, const ShLighting& lighting) {
    const std::vector<glm::vec4> light = pack_lighting(lighting, "shade_probe_cpu");
    const std::vector<shader::ShadingProbeCase> packed = pack_cases(cases, "shade_probe_cpu");
    glm::vec3 l[shader::SH_MAX_COEFFS];
    for (int i = 0; i < shader::SH_MAX_COEFFS; ++i) {
        l[i] = glm::vec3(light[size_t(i)]);
    }
    std::vector<glm::vec3> out(packed.size());
    // shading_probe.comp, invocation i.
    pelt::parallel_for(packed.size(), 256, [&](size_t first, size_t last) {
        for (size_t i = first; i < last; ++i) {
            out[i] = shader::shade_probe_case(packed[i], l);
        }
    });
    return out;
}

} // namespace pelt::engine
