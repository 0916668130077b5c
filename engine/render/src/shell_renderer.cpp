// The shell renderer (docs/rendering.md "Shell renderer"): graphics pipelines with push descriptors and
// dynamic rendering, recorded into the caller's command buffer.
#include "pelt/engine/shell_renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "common/cxx.h"
#include "pelt/engine/camera.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/error.h"
#include "pelt_spirv/band_table_comp.h"
#include "pelt_spirv/shell_frag.h"
#include "pelt_spirv/shell_vert.h"

namespace pelt::engine {

namespace {

// A device-local buffer of `usage` holding `data`, through a staging copy; the barrier at the end makes
// the copy visible to `dst_stage`/`dst_access` of later submissions.
gpu::Buffer upload_buffer(const gpu::Context& ctx, std::span<const std::byte> data, VkBufferUsageFlags usage,
                          VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access, const char* name) {
    gpu::Buffer staging(ctx, data.size(), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, gpu::MemoryUsage::upload, name);
    std::memcpy(staging.mapped(), data.data(), data.size());
    staging.flush();
    gpu::Buffer buffer(ctx, data.size(), usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, gpu::MemoryUsage::device,
                       name);
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        const VkBufferCopy region{0, 0, data.size()};
        vkCmdCopyBuffer(cmd, staging.handle(), buffer.handle(), 1, &region);
        gpu::buffer_barrier(cmd, buffer, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                            dst_stage, dst_access);
    });
    return buffer;
}

// RAII for the shader modules of one pipeline build.
struct ShaderModule {
    VkDevice device;
    VkShaderModule module = VK_NULL_HANDLE;
    ShaderModule(VkDevice d, std::span<const uint32_t> spirv) : device(d) {
        VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
        info.codeSize = spirv.size_bytes();
        info.pCode = spirv.data();
        PELT_VK_CHECK(vkCreateShaderModule(device, &info, nullptr, &module));
    }
    ~ShaderModule() { vkDestroyShaderModule(device, module, nullptr); }
    ShaderModule(const ShaderModule&) = delete;
    ShaderModule& operator=(const ShaderModule&) = delete;
};

int axes_variant(AxisEncoding axes) {
    return axes == AxisEncoding::unit_vector ? shader::SHELL_AXES_UNIT : shader::SHELL_AXES_OCT;
}

} // namespace

glm::mat4 orbit_view_projection(glm::vec3 bounds_min, glm::vec3 bounds_max, float aspect) {
    return view_projection(default_camera(bounds_min, bounds_max), aspect, bounds_min, bounds_max);
}

std::vector<glm::vec4> band_table_cpu(const ShLighting& lighting, uint32_t bands) {
    if (bands < 2 || bands > uint32_t(shader::SH_MAX_BANDS)) {
        throw Error("band_table_cpu: bands must be in [2, 8], got " + std::to_string(bands));
    }
    // The shader's copy of the uniform lighting: zero past the lighting's own bands.
    glm::vec3 coefficients[shader::SH_MAX_COEFFS] = {};
    for (size_t i = 0; i < lighting.coefficients.size() && i < size_t(shader::SH_MAX_COEFFS); ++i) {
        coefficients[i] = lighting.coefficients[i];
    }
    const int size = shader::SHELL_TABLE_SIZE;
    std::vector<glm::vec4> texels(size_t(bands - 1) * size * size);
    for (uint32_t l = 1; l < bands; ++l) {
        for (int y = 0; y < size; ++y) {
            for (int x = 0; x < size; ++x) {
                const glm::vec3 d =
                    shader::oct_decode(shader::band_table_oct(glm::vec2(float(x), float(y)), float(size)));
                texels[(size_t(l - 1) * size + y) * size + x] =
                    glm::vec4(shader::sh_band_dot(int(l), d, coefficients), 0.0f);
            }
        }
    }
    return texels;
}

FurLayout default_fur_layout(const Mesh& mesh, float tile, float height) {
    if (mesh.positions.empty()) {
        throw Error("default_fur_layout: the mesh has no positions");
    }
    if (!(tile > 0.0f && height > 0.0f && std::isfinite(tile) && std::isfinite(height))) {
        throw Error("default_fur_layout: tile and height must be finite and > 0");
    }
    glm::vec3 lo = mesh.positions[0];
    glm::vec3 hi = mesh.positions[0];
    for (const glm::vec3& p : mesh.positions) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    FurLayout layout;
    layout.fur_length = 0.05f * 0.5f * glm::length(hi - lo);
    const float tile_world = layout.fur_length * tile / height;
    const glm::vec2 scale = uv_scale(mesh);
    for (int c = 0; c < 2; ++c) {
        layout.tiling[c] =
            scale[c] > 0.0f && tile_world > 0.0f ? std::max(1.0f, std::round(scale[c] / tile_world)) : 1.0f;
    }
    return layout;
}

glm::vec4 camera_eye(const glm::mat4& view_projection) {
    // The camera centre C is the null vector of the clip transform's x, y and w rows: every point along
    // a ray through C maps to the same (x/w, y/w), and C itself to w = 0. inverse(VP) (0, 0, 1, 0) is
    // that null vector up to scale (its x, y, w rows give 0); for an orthographic view it is the
    // direction of increasing depth, w = 0.
    const glm::dvec4 h = glm::inverse(glm::dmat4(view_projection)) * glm::dvec4(0.0, 0.0, 1.0, 0.0);
    const double scale = glm::length(glm::dvec3(h));
    if (!(scale > 0.0) || !std::isfinite(scale) || !std::isfinite(h.w)) {
        throw Error("camera_eye: the view-projection matrix is singular or not finite");
    }
    // |w| below 1e-12 of |xyz|: a camera farther than 1e12 scene units, orthographic to float precision.
    if (std::abs(h.w) > 1e-12 * scale) {
        return glm::vec4(glm::vec3(glm::dvec3(h) / h.w), 1.0f);
    }
    return glm::vec4(glm::vec3(-glm::dvec3(h) / scale), 0.0f);
}

glm::vec2 fur_anisotropy(glm::vec2 uv_scale, glm::vec2 tiling, float fur_length, float tile, float height) {
    glm::vec2 anisotropy(1.0f);
    // Volume units per world unit: tile * tiling / uv_scale along u and v, height / fur_length along the
    // normal.
    const float normal_rate = height / fur_length;
    for (int c = 0; c < 2; ++c) {
        const float rate = tile * tiling[c] / uv_scale[c];
        if (uv_scale[c] > 0.0f && std::isfinite(rate) && normal_rate > 0.0f && std::isfinite(normal_rate)) {
            anisotropy[c] = rate / normal_rate;
        }
    }
    return anisotropy;
}

float projected_fur_pixels(const glm::mat4& view_projection, const glm::mat4& model, glm::vec3 bounds_min,
                           glm::vec3 bounds_max, float fur_length, VkExtent2D extent) {
    if (extent.width == 0 || extent.height == 0) {
        throw Error("projected_fur_pixels: the viewport extent must be non-zero");
    }
    const glm::dmat4 vp = glm::dmat4(view_projection) * glm::dmat4(model);
    const glm::vec4 eye = camera_eye(view_projection * model); // in object space
    const glm::dvec3 centre = 0.5 * (glm::dvec3(bounds_min) + glm::dvec3(bounds_max));
    // The bounding sphere grows by the fur itself (object units).
    const double radius = 0.5 * glm::length(glm::dvec3(bounds_max) - glm::dvec3(bounds_min)) + fur_length;
    glm::dvec3 toward = eye.w != 0.0f ? glm::dvec3(eye) - centre : glm::dvec3(eye);
    const double distance = glm::length(toward);
    if (eye.w != 0.0f && !(distance > radius)) {
        return std::numeric_limits<float>::infinity();
    }
    toward /= distance;
    const glm::dvec3 nearest = eye.w != 0.0f ? centre + radius * toward : centre;
    // Two directions perpendicular to the view there: the fur's longest on-screen extent lies in their
    // plane (to first order in fur_length / distance).
    const glm::dvec3 helper =
        std::abs(toward.z) < 0.9 ? glm::dvec3(0.0, 0.0, 1.0) : glm::dvec3(1.0, 0.0, 0.0);
    const glm::dvec3 u = glm::normalize(glm::cross(toward, helper));
    const glm::dvec3 v = glm::cross(toward, u);
    const auto pixel = [&](glm::dvec3 p) {
        const glm::dvec4 clip = vp * glm::dvec4(p, 1.0);
        return glm::dvec2(clip.x / clip.w * 0.5 * extent.width, clip.y / clip.w * 0.5 * extent.height);
    };
    const glm::dvec2 at = pixel(nearest);
    const double length = fur_length;
    const double longest = std::max(glm::length(pixel(nearest + length * u) - at),
                                    glm::length(pixel(nearest + length * v) - at));
    return std::isfinite(longest) ? float(longest) : std::numeric_limits<float>::infinity();
}

uint32_t lod_shells(float projected_pixels, uint32_t max_shells, float pixels_per_shell,
                    uint32_t min_shells) {
    if (!(pixels_per_shell > 0.0f) || !std::isfinite(pixels_per_shell)) {
        throw Error("lod_shells: pixels_per_shell must be finite and > 0");
    }
    if (max_shells == 0) {
        return 0;
    }
    const uint32_t floor = std::min(std::max(min_shells, 1u), max_shells);
    if (!(projected_pixels < float(max_shells) * pixels_per_shell)) {
        return max_shells; // also infinite and NaN lengths
    }
    const float wanted = std::ceil(std::max(projected_pixels, 0.0f) / pixels_per_shell);
    return std::max(floor, uint32_t(wanted));
}

ShLighting default_lighting(uint32_t bands) {
    const glm::vec3 direction = glm::normalize(glm::vec3(-0.4f, -0.6f, 0.7f));
    ShLighting lighting = directional_light(direction, glm::vec3(1.0f, 0.96f, 0.9f), bands);
    accumulate(lighting, project_environment_cpu(builtin_sky(), bands));
    return lighting;
}

MeshGpu::MeshGpu(const gpu::Context& ctx, const Mesh& mesh) {
    const size_t n = mesh.positions.size();
    if (n == 0 || mesh.normals.size() != n || mesh.tangents.size() != n || mesh.uvs.size() != n) {
        throw Error("MeshGpu: positions, normals, tangents and uvs must have the same non-zero length (" +
                    std::to_string(n) + ", " + std::to_string(mesh.normals.size()) + ", " +
                    std::to_string(mesh.tangents.size()) + ", " + std::to_string(mesh.uvs.size()) + ")");
    }
    if (mesh.indices.empty() || mesh.indices.size() % 3 != 0) {
        throw Error("MeshGpu: the index count must be a non-zero multiple of 3, got " +
                    std::to_string(mesh.indices.size()));
    }
    for (const uint32_t i : mesh.indices) {
        if (i >= n) {
            throw Error("MeshGpu: index " + std::to_string(i) + " out of range (" + std::to_string(n) +
                        " vertices)");
        }
    }
    const auto finite = [](auto v) {
        for (int c = 0; c < v.length(); ++c) {
            if (!std::isfinite(v[c])) {
                return false;
            }
        }
        return true;
    };
    for (size_t i = 0; i < n; ++i) {
        if (!finite(mesh.positions[i]) || !finite(mesh.normals[i]) || !finite(mesh.tangents[i]) ||
            !finite(mesh.uvs[i])) {
            throw Error("MeshGpu: vertex " + std::to_string(i) +
                        " has a NaN or infinite position, normal, tangent or uv");
        }
    }
    std::vector<shader::ShellVertex> vertices(n);
    bounds_min_ = bounds_max_ = mesh.positions[0];
    for (size_t i = 0; i < n; ++i) {
        vertices[i] = {mesh.positions[i], mesh.normals[i], mesh.tangents[i], mesh.uvs[i]};
        bounds_min_ = glm::min(bounds_min_, mesh.positions[i]);
        bounds_max_ = glm::max(bounds_max_, mesh.positions[i]);
    }
    vertices_ = upload_buffer(ctx, std::as_bytes(std::span(vertices)), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT,
                              VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT,
                              VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT, "mesh vertices");
    indices_ = upload_buffer(ctx, std::as_bytes(std::span(mesh.indices)), VK_BUFFER_USAGE_INDEX_BUFFER_BIT,
                             VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT, VK_ACCESS_2_INDEX_READ_BIT, "mesh indices");
    index_count_ = uint32_t(mesh.indices.size());
    uv_scale_ = engine::uv_scale(mesh);
}

ShellRenderer::ShellRenderer(const gpu::Context& ctx, VkFormat color_format, VkFormat depth_format)
    : ctx_(ctx), color_format_(color_format), depth_format_(depth_format) {
    if (color_format != VK_FORMAT_R8G8B8A8_UNORM && color_format != VK_FORMAT_R16G16B16A16_SFLOAT) {
        throw Error(std::string("ShellRenderer: colour format must be VK_FORMAT_R8G8B8A8_UNORM or "
                                "VK_FORMAT_R16G16B16A16_SFLOAT, got ") +
                    gpu::format_name(color_format));
    }
    if (depth_format != VK_FORMAT_D32_SFLOAT) {
        throw Error(std::string("ShellRenderer: depth format must be VK_FORMAT_D32_SFLOAT, got ") +
                    gpu::format_name(depth_format));
    }
    const VkDevice device = ctx.device();
    const VkShaderStageFlags both = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    const std::array<VkDescriptorSetLayoutBinding, 5> bindings{{
        {0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, both, nullptr},
        {1, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {2, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {3, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
        {4, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr},
    }};
    VkDescriptorSetLayoutCreateInfo set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    set_info.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
    set_info.bindingCount = uint32_t(bindings.size());
    set_info.pBindings = bindings.data();
    PELT_VK_CHECK(vkCreateDescriptorSetLayout(device, &set_info, nullptr, &set_layout_));
    try {
        const VkPushConstantRange range{both, 0, sizeof(shader::ShellPush)};
        VkPipelineLayoutCreateInfo layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        layout_info.setLayoutCount = 1;
        layout_info.pSetLayouts = &set_layout_;
        layout_info.pushConstantRangeCount = 1;
        layout_info.pPushConstantRanges = &range;
        PELT_VK_CHECK(vkCreatePipelineLayout(device, &layout_info, nullptr, &layout_));
        frame_buffer_ = gpu::Buffer(ctx, sizeof(shader::ShellFrame),
                                    VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                    gpu::MemoryUsage::device, "shell frame");

        // The band table: one layer per band l >= 1 of the most bands a fur can have, in GENERAL for
        // both its storage writes and its sampling. Created even when unused: the shader declares it.
        // float32: a bright sun (1e5) would overflow float16, and the table is small (229 KiB at 8 bands).
        constexpr VkFormat table_format = VK_FORMAT_R32G32B32A32_SFLOAT;
        gpu::require_format_features(ctx, table_format,
                                     VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT |
                                         VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT,
                                     "ShellRenderer band table");
        band_table_ = gpu::Image(
            ctx, shader::SHELL_TABLE_SIZE, shader::SHELL_TABLE_SIZE, shader::SH_MAX_BANDS - 1, table_format,
            // TRANSFER_SRC: tests read the table back (band_table()).
            VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
            "band table");
        ctx.submit_and_wait([&](VkCommandBuffer cmd) {
            gpu::image_barrier(cmd, band_table_, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                               VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT |
                                   VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                               VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT | VK_ACCESS_2_SHADER_SAMPLED_READ_BIT,
                               VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL);
        });
        band_table_.set_state(VK_IMAGE_LAYOUT_GENERAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                              VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
        // Texel centres lie on the map's edges, so clamping never reaches past them.
        table_sampler_ = gpu::Sampler(ctx, "band table sampler", VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE);
        const std::array<VkDescriptorSetLayoutBinding, 2> table_bindings{{
            {0, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
            {1, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr},
        }};
        VkDescriptorSetLayoutCreateInfo table_set_info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
        table_set_info.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
        table_set_info.bindingCount = uint32_t(table_bindings.size());
        table_set_info.pBindings = table_bindings.data();
        PELT_VK_CHECK(vkCreateDescriptorSetLayout(device, &table_set_info, nullptr, &table_set_layout_));
        VkPipelineLayoutCreateInfo table_layout_info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        table_layout_info.setLayoutCount = 1;
        table_layout_info.pSetLayouts = &table_set_layout_;
        PELT_VK_CHECK(vkCreatePipelineLayout(device, &table_layout_info, nullptr, &table_layout_));
    } catch (...) {
        vkDestroyPipelineLayout(device, table_layout_, nullptr);
        vkDestroyDescriptorSetLayout(device, table_set_layout_, nullptr);
        vkDestroyPipelineLayout(device, layout_, nullptr);
        vkDestroyDescriptorSetLayout(device, set_layout_, nullptr);
        throw;
    }
}

ShellRenderer::~ShellRenderer() {
    const VkDevice device = ctx_.device();
    for (const auto& [key, pipeline] : pipelines_) {
        vkDestroyPipeline(device, pipeline, nullptr);
    }
    for (const auto& [bands, pipeline] : table_pipelines_) {
        vkDestroyPipeline(device, pipeline, nullptr);
    }
    vkDestroyPipelineLayout(device, table_layout_, nullptr);
    vkDestroyDescriptorSetLayout(device, table_set_layout_, nullptr);
    vkDestroyPipelineLayout(device, layout_, nullptr);
    vkDestroyDescriptorSetLayout(device, set_layout_, nullptr);
}

VkPipeline ShellRenderer::pipeline(const PipelineKey& key) {
    const auto found = pipelines_.find(key);
    if (found != pipelines_.end()) {
        return found->second;
    }
    const VkDevice device = ctx_.device();
    const ShaderModule vert(device, pelt_spirv_shell_vert);
    const ShaderModule frag(device, pelt_spirv_shell_frag);

    const int pass = key.pass;
    const std::array<int32_t, 6> constants{key.pass,       key.axes,       key.bands,
                                           key.evaluation, key.table_from, key.opacity};
    const std::array<VkSpecializationMapEntry, 6> entries{{
        {uint32_t(shader::SHELL_SPEC_PASS), 0, sizeof(int32_t)},
        {uint32_t(shader::SHELL_SPEC_AXES), sizeof(int32_t), sizeof(int32_t)},
        {uint32_t(shader::SHELL_SPEC_BANDS), 2 * sizeof(int32_t), sizeof(int32_t)},
        {uint32_t(shader::SHELL_SPEC_EVAL), 3 * sizeof(int32_t), sizeof(int32_t)},
        {uint32_t(shader::SHELL_SPEC_TABLE_FROM), 4 * sizeof(int32_t), sizeof(int32_t)},
        {uint32_t(shader::SHELL_SPEC_OPACITY), 5 * sizeof(int32_t), sizeof(int32_t)},
    }};
    const VkSpecializationInfo spec{uint32_t(entries.size()), entries.data(), sizeof(constants),
                                    constants.data()};
    std::array<VkPipelineShaderStageCreateInfo, 2> stages{};
    stages[0] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[0].module = vert.module;
    stages[0].pName = "main";
    stages[0].pSpecializationInfo = &spec;
    stages[1] = stages[0];
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[1].module = frag.module;

    const VkVertexInputBindingDescription binding{0, sizeof(shader::ShellVertex),
                                                  VK_VERTEX_INPUT_RATE_VERTEX};
    const std::array<VkVertexInputAttributeDescription, 4> attributes{{
        {0, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(shader::ShellVertex, position))},
        {1, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(shader::ShellVertex, normal))},
        {2, 0, VK_FORMAT_R32G32B32A32_SFLOAT, uint32_t(offsetof(shader::ShellVertex, tangent))},
        {3, 0, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(shader::ShellVertex, uv))},
    }};
    VkPipelineVertexInputStateCreateInfo vertex_input{
        VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vertex_input.vertexBindingDescriptionCount = 1;
    vertex_input.pVertexBindingDescriptions = &binding;
    vertex_input.vertexAttributeDescriptionCount = uint32_t(attributes.size());
    vertex_input.pVertexAttributeDescriptions = attributes.data();

    VkPipelineInputAssemblyStateCreateInfo assembly{
        VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    viewport.viewportCount = 1;
    viewport.scissorCount = 1;

    // Back faces culled for skin and shells: the mesh is closed or seen from its front, and a shell's back
    // faces lie behind the opaque skin. Counter-clockwise fronts, as in the mesh (the projection flips y).
    VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    raster.polygonMode = VK_POLYGON_MODE_FILL;
    raster.cullMode = VK_CULL_MODE_BACK_BIT;
    raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    raster.lineWidth = 1.0f;
    VkPipelineMultisampleStateCreateInfo multisample{
        VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;

    const bool skin = pass == shader::SHELL_PASS_SKIN;
    // The skin writes depth; the shells test against it but do not write, so every shell behind the
    // outer ones still blends (drawn inner to outer: instance order).
    VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    depth.depthTestEnable = VK_TRUE;
    depth.depthWriteEnable = skin ? VK_TRUE : VK_FALSE;
    depth.depthCompareOp = VK_COMPARE_OP_LESS;

    // Premultiplied alpha "over": dst = src + (1 - src.a) dst, in colour and alpha alike.
    VkPipelineColorBlendAttachmentState blend{};
    blend.blendEnable = skin ? VK_FALSE : VK_TRUE;
    blend.srcColorBlendFactor = VK_BLEND_FACTOR_ONE;
    blend.dstColorBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
    blend.colorBlendOp = VK_BLEND_OP_ADD;
    blend.srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
    blend.dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
    blend.alphaBlendOp = VK_BLEND_OP_ADD;
    blend.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                           VK_COLOR_COMPONENT_A_BIT;
    VkPipelineColorBlendStateCreateInfo blend_state{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    blend_state.attachmentCount = 1;
    blend_state.pAttachments = &blend;

    const std::array<VkDynamicState, 2> dynamic_states{VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dynamic.dynamicStateCount = uint32_t(dynamic_states.size());
    dynamic.pDynamicStates = dynamic_states.data();

    VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachmentFormats = &color_format_;
    rendering.depthAttachmentFormat = depth_format_;

    VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    info.pNext = &rendering;
    info.stageCount = uint32_t(stages.size());
    info.pStages = stages.data();
    info.pVertexInputState = &vertex_input;
    info.pInputAssemblyState = &assembly;
    info.pViewportState = &viewport;
    info.pRasterizationState = &raster;
    info.pMultisampleState = &multisample;
    info.pDepthStencilState = &depth;
    info.pColorBlendState = &blend_state;
    info.pDynamicState = &dynamic;
    info.layout = layout_;
    VkPipeline pipeline = VK_NULL_HANDLE;
    PELT_VK_CHECK(vkCreateGraphicsPipelines(device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline));
    const char* evaluations[] = {"full", "band", "table"};
    const std::string name =
        std::string(skin                             ? "skin"
                    : pass == shader::SHELL_PASS_PRT ? "shells prt"
                                                     : "shells fill") +
        (key.axes == shader::SHELL_AXES_OCT ? " (octahedral axes, " : " (unit axes, ") +
        std::to_string(key.bands) + " bands, " + evaluations[key.evaluation] +
        (key.evaluation == shader::SHELL_EVAL_TABLE ? " from band " + std::to_string(key.table_from)
                                                    : std::string()) +
        (skin                                          ? std::string()
         : key.opacity == shader::SHELL_OPACITY_MEDIUM ? ", medium opacity"
                                                       : ", coverage") +
        ")";
    ctx_.set_name(VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline), name.c_str());
    pipelines_.emplace(key, pipeline);
    return pipeline;
}

void ShellRenderer::record_band_table(VkCommandBuffer cmd, const Frame& frame, uint32_t bands) {
    if (frame.evaluation != ShellEvaluation::table || bands < 2) {
        return;
    }
    // The table holds band l of the lighting for l < bands; rebuilt when those coefficients change.
    ShLighting wanted;
    wanted.bands = bands;
    wanted.coefficients.assign(size_t(bands) * bands, glm::vec3(0.0f));
    for (size_t i = 0; i < wanted.coefficients.size() && i < frame.lighting.coefficients.size(); ++i) {
        wanted.coefficients[i] = frame.lighting.coefficients[i];
    }
    if (table_lighting_.bands == wanted.bands && table_lighting_.coefficients == wanted.coefficients) {
        return;
    }
    auto found = table_pipelines_.find(int(bands));
    if (found == table_pipelines_.end()) {
        const ShaderModule comp(ctx_.device(), pelt_spirv_band_table_comp);
        const int32_t constant = int32_t(bands);
        const VkSpecializationMapEntry entry{uint32_t(shader::SHELL_SPEC_BANDS), 0, sizeof(int32_t)};
        const VkSpecializationInfo spec{1, &entry, sizeof(constant), &constant};
        VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
        info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
        info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
        info.stage.module = comp.module;
        info.stage.pName = "main";
        info.stage.pSpecializationInfo = &spec;
        info.layout = table_layout_;
        VkPipeline pipeline = VK_NULL_HANDLE;
        PELT_VK_CHECK(vkCreateComputePipelines(ctx_.device(), VK_NULL_HANDLE, 1, &info, nullptr, &pipeline));
        ctx_.set_name(VK_OBJECT_TYPE_PIPELINE, uint64_t(pipeline),
                      ("band table (" + std::to_string(bands) + " bands)").c_str());
        found = table_pipelines_.emplace(int(bands), pipeline).first;
    }
    // Earlier draws sampled the table (write-after-read), then the fragments read what this writes.
    gpu::image_barrier(cmd, band_table_, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_NONE,
                       VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                       VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_GENERAL);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, found->second);
    const VkDescriptorBufferInfo frame_info{frame_buffer_.handle(), 0, VK_WHOLE_SIZE};
    const VkDescriptorImageInfo table_info{VK_NULL_HANDLE, band_table_.view(), VK_IMAGE_LAYOUT_GENERAL};
    std::array<VkWriteDescriptorSet, 2> writes{};
    writes[0] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[0].dstBinding = 0;
    writes[0].descriptorCount = 1;
    writes[0].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    writes[0].pBufferInfo = &frame_info;
    writes[1] = writes[0];
    writes[1].dstBinding = 1;
    writes[1].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;
    writes[1].pBufferInfo = nullptr;
    writes[1].pImageInfo = &table_info;
    ctx_.cmd_push_descriptor_set(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, table_layout_, 0,
                                 uint32_t(writes.size()), writes.data());
    const uint32_t groups = (uint32_t(shader::SHELL_TABLE_SIZE) + shader::SHELL_TABLE_GROUP - 1) /
                            uint32_t(shader::SHELL_TABLE_GROUP);
    vkCmdDispatch(cmd, groups, groups, bands - 1);
    gpu::image_barrier(cmd, band_table_, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                       VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                       VK_ACCESS_2_SHADER_SAMPLED_READ_BIT, VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_GENERAL);
    table_lighting_ = std::move(wanted);
}

void ShellRenderer::record(VkCommandBuffer cmd, const DrawTarget& target, const MeshGpu& mesh,
                           const FurAsset& fur, const Frame& frame, const PassTimers& timers) {
    const ShLighting& lighting = frame.lighting;
    if (lighting.bands < 1 || lighting.bands > uint32_t(shader::SH_MAX_BANDS) ||
        lighting.coefficients.size() != size_t(lighting.bands) * lighting.bands) {
        throw Error("ShellRenderer::record: lighting must have 1..8 bands and bands^2 coefficients, got " +
                    std::to_string(lighting.bands) + " bands and " +
                    std::to_string(lighting.coefficients.size()) + " coefficients");
    }
    if (target.color == VK_NULL_HANDLE || target.depth == VK_NULL_HANDLE || target.extent.width == 0 ||
        target.extent.height == 0) {
        throw Error("ShellRenderer::record: the target needs colour and depth views and a non-zero extent");
    }
    const int axes = axes_variant(fur.storage().axes);
    const int bands = int(fur.bands());
    const int evaluation = frame.evaluation == ShellEvaluation::full   ? shader::SHELL_EVAL_FULL
                           : frame.evaluation == ShellEvaluation::band ? shader::SHELL_EVAL_BAND
                                                                       : shader::SHELL_EVAL_TABLE;
    // Only the table variant depends on table_from; the others share one pipeline whatever it is.
    const int table_from = evaluation == shader::SHELL_EVAL_TABLE ? int(frame.table_from) : 1;
    // The skin is opaque: one pipeline whatever the shells' opacity.
    const VkPipeline skin_pipeline = pipeline(
        {shader::SHELL_PASS_SKIN, axes, bands, evaluation, table_from, shader::SHELL_OPACITY_MEDIUM});
    const int shell_pass =
        frame.shading == ShellShading::fill ? shader::SHELL_PASS_FILL : shader::SHELL_PASS_PRT;
    const int opacity =
        frame.opacity == ShellOpacity::medium ? shader::SHELL_OPACITY_MEDIUM : shader::SHELL_OPACITY_COVERAGE;
    const VkPipeline shell_pipeline =
        frame.shells > 0 ? pipeline({shell_pass, axes, bands, evaluation, table_from, opacity})
                         : VK_NULL_HANDLE;

    shader::ShellFrame uniforms{};
    uniforms.view_projection = frame.view_projection;
    uniforms.model = frame.model;
    uniforms.normal_matrix = glm::mat4(glm::transpose(glm::inverse(glm::mat3(frame.model))));
    uniforms.albedo = glm::vec4(frame.albedo, 0.0f);
    for (size_t i = 0; i < lighting.coefficients.size(); ++i) {
        uniforms.lighting[i] = glm::vec4(lighting.coefficients[i], 0.0f);
    }
    uniforms.eye = camera_eye(frame.view_projection);
    const std::array<float, fur_max_bands> scales = fur.coefficient_scales();
    for (uint32_t l = 0; l < fur_max_bands; ++l) {
        uniforms.storage_scale[l / 4][l % 4] = scales[l];
    }
    // The previous record's draws read the uniforms (write-after-read: an execution dependency), then
    // this record's draws read the new ones.
    const VkPipelineStageFlags2 shader_stages = VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT |
                                                VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT |
                                                VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
    gpu::buffer_barrier(cmd, frame_buffer_, shader_stages, VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                        VK_ACCESS_2_TRANSFER_WRITE_BIT);
    vkCmdUpdateBuffer(cmd, frame_buffer_.handle(), 0, sizeof(uniforms), &uniforms);
    gpu::buffer_barrier(cmd, frame_buffer_, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                        shader_stages, VK_ACCESS_2_UNIFORM_READ_BIT);
    if (timers.lighting != nullptr) {
        timers.lighting->begin(cmd);
    }
    record_band_table(cmd, frame, uint32_t(bands));
    if (timers.lighting != nullptr) {
        timers.lighting->end(cmd);
    }

    VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    color.imageView = target.color;
    color.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    color.loadOp = target.clear ? VK_ATTACHMENT_LOAD_OP_CLEAR : VK_ATTACHMENT_LOAD_OP_LOAD;
    color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    color.clearValue.color = {
        {target.clear_color.r, target.clear_color.g, target.clear_color.b, target.clear_color.a}};
    VkRenderingAttachmentInfo depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    depth.imageView = target.depth;
    depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
    depth.loadOp = color.loadOp;
    depth.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    depth.clearValue.depthStencil = {1.0f, 0};
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
    rendering.renderArea = {{0, 0}, target.extent};
    rendering.layerCount = 1;
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachments = &color;
    rendering.pDepthAttachment = &depth;
    const VkViewport viewport{0.0f, 0.0f, float(target.extent.width), float(target.extent.height),
                              0.0f, 1.0f};
    const VkRect2D scissor{{0, 0}, target.extent};

    const VkDescriptorBufferInfo frame_info{frame_buffer_.handle(), 0, VK_WHOLE_SIZE};
    const VkSampler sampler = fur.sampler().handle();
    const std::array<VkDescriptorImageInfo, 4> images{{
        {sampler, fur.density().view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
        {sampler, fur.coefficients().view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
        {sampler, fur.axes().view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
        {table_sampler_.handle(), band_table_.view(), VK_IMAGE_LAYOUT_GENERAL},
    }};
    std::array<VkWriteDescriptorSet, 5> writes{};
    for (uint32_t i = 0; i < writes.size(); ++i) {
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstBinding = i;
        writes[i].descriptorCount = 1;
        if (i == 0) {
            writes[i].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
            writes[i].pBufferInfo = &frame_info;
        } else {
            writes[i].descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
            writes[i].pImageInfo = &images[i - 1];
        }
    }
    const auto size = fur.size();
    shader::ShellPush push{};
    push.shells = frame.shells;
    push.levels = size[2];
    push.bands = fur.bands();
    push.fur_length = frame.fur_length;
    push.tiling = frame.tiling;
    push.anisotropy =
        fur_anisotropy(mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    push.optical_height = fur.extinction() * fur.height();
    const VkDeviceSize offset = 0;
    const VkBuffer vertex_buffer = mesh.vertices().handle();
    vkCmdBindVertexBuffers(cmd, 0, 1, &vertex_buffer, &offset);
    vkCmdBindIndexBuffer(cmd, mesh.indices().handle(), 0, VK_INDEX_TYPE_UINT32);

    const auto begin_rendering = [&] {
        vkCmdBeginRendering(cmd, &rendering);
        vkCmdSetViewport(cmd, 0, 1, &viewport);
        vkCmdSetScissor(cmd, 0, 1, &scissor);
    };
    // Push descriptors and push constants are set after each bind: both pipelines share the layout.
    const auto draw = [&](VkPipeline p, uint32_t instances) {
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p);
        ctx_.cmd_push_descriptor_set(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_, 0,
                                     uint32_t(writes.size()), writes.data());
        vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                           sizeof(push), &push);
        vkCmdDrawIndexed(cmd, mesh.index_count(), instances, 0, 0, 0);
    };
    const bool timed = timers.skin != nullptr || timers.shells != nullptr;
    if (timers.skin != nullptr) {
        timers.skin->begin(cmd);
    }
    begin_rendering();
    draw(skin_pipeline, 1);
    if (timed) {
        vkCmdEndRendering(cmd);
        if (timers.skin != nullptr) {
            timers.skin->end(cmd);
        }
        if (timers.shells != nullptr) {
            timers.shells->begin(cmd);
        }
        // The shells' scope loads what the skin's stored: attachment writes before reads and writes.
        const VkPipelineStageFlags2 stages = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT |
                                             VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT |
                                             VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
        gpu::memory_barrier(
            cmd, stages,
            VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, stages,
            VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT |
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);
        color.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
        depth.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
        begin_rendering();
    }
    // Instance i = shell i, in order, so inner shells blend first.
    if (shell_pipeline != VK_NULL_HANDLE) {
        draw(shell_pipeline, frame.shells);
    }
    vkCmdEndRendering(cmd);
    if (timers.shells != nullptr) {
        timers.shells->end(cmd);
    }
}

} // namespace pelt::engine
