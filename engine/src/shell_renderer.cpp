// The shell renderer (docs/rendering.md "Shell renderer"): graphics pipelines with push descriptors and
// dynamic rendering, recorded into the caller's command buffer.
#include "pelt/engine/shell_renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/check.h"
#include "pelt/gpu/context.h"
#include "pelt_spirv/band_table_comp.h"
#include "pelt_spirv/fin_select_comp.h"
#include "pelt_spirv/fin_vert.h"
#include "pelt_spirv/shell_blend_frag.h"
#include "pelt_spirv/shell_floor_frag.h"
#include "pelt_spirv/shell_floor_vert.h"
#include "pelt_spirv/shell_frag.h"
#include "pelt_spirv/shell_vert.h"

namespace pelt::engine {

namespace {

int axes_variant(AxisEncoding axes) {
    return axes == AxisEncoding::unit_vector ? shader::SHELL_AXES_UNIT : shader::SHELL_AXES_OCT;
}

} // namespace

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

std::vector<uint32_t> fins_drawn(const gpu::Context& ctx, const MeshGpu& mesh) {
    const VkDeviceSize bytes = VkDeviceSize(mesh.draws().size()) * sizeof(VkDrawIndirectCommand);
    gpu::Buffer readback(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, gpu::MemoryUsage::readback,
                         "fin commands readback");
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        gpu::pipeline_barrier(
            cmd, gpu::buffer_barrier(mesh.fin_commands(), VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                     VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                                     VK_ACCESS_2_TRANSFER_READ_BIT));
        const VkBufferCopy region{0, 0, bytes};
        vkCmdCopyBuffer(cmd, mesh.fin_commands().handle(), readback.handle(), 1, &region);
        gpu::pipeline_barrier(
            cmd, gpu::buffer_barrier(readback, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                                     VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT));
    });
    readback.invalidate();
    std::vector<VkDrawIndirectCommand> commands(mesh.draws().size());
    std::memcpy(commands.data(), readback.mapped(), bytes);
    std::vector<uint32_t> counts;
    for (const VkDrawIndirectCommand& c : commands) {
        counts.push_back(c.instanceCount);
    }
    return counts;
}

ShellRenderer::ShellRenderer(const gpu::Context& ctx, VkFormat color_format, VkFormat depth_format)
    : ctx_(&ctx), color_format_(color_format), depth_format_(depth_format) {
    if (color_format != VK_FORMAT_R8G8B8A8_UNORM && color_format != VK_FORMAT_R16G16B16A16_SFLOAT) {
        throw Error(std::string("ShellRenderer: colour format must be VK_FORMAT_R8G8B8A8_UNORM or "
                                "VK_FORMAT_R16G16B16A16_SFLOAT, got ") +
                    gpu::format_name(color_format));
    }
    if (depth_format != VK_FORMAT_D32_SFLOAT) {
        throw Error(std::string("ShellRenderer: depth format must be VK_FORMAT_D32_SFLOAT, got ") +
                    gpu::format_name(depth_format));
    }
    const VkShaderStageFlags both = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    constexpr VkDescriptorType sampled = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
    constexpr VkDescriptorType storage = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    const std::array<gpu::DescriptorBinding, 19> bindings{{
        {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, both}, // the frame's uniforms
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // density
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // lobe coefficients
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // lobe axes
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // band table
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the draw's base colour texture
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the hairs' tint
        {storage, VK_SHADER_STAGE_VERTEX_BIT},     // fins: the edges
        {storage, VK_SHADER_STAGE_VERTEX_BIT},     // fins, and the open edges' walls: the geometry stream
        {storage, VK_SHADER_STAGE_VERTEX_BIT},     // fins: the surface stream
        {storage, VK_SHADER_STAGE_VERTEX_BIT},     // fins: the selection list
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the direct lights' fit rows per level
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the direct-light map
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the second bend's density (its g*_0)
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the second bend's lobe coefficients
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the second bend's lobe axes
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the second bend's direct-light fit rows
        {sampled, VK_SHADER_STAGE_FRAGMENT_BIT},   // the second bend's direct-light map
        {storage, VK_SHADER_STAGE_VERTEX_BIT},     // the open edges: the walls' ends
    }};
    layout_ = gpu::PipelineLayout(ctx, bindings, sizeof(shader::ShellPush), both, "shells");
    // The fins' selection: edges, geometry, selection list, draw commands, group counts.
    const std::array<VkDescriptorType, 5> fin_layout{storage, storage, storage, storage, storage};
    fin_select_.emplace(ctx, pelt_spirv_fin_select_comp, fin_layout, uint32_t(sizeof(shader::FinSelectPush)),
                        gpu::Specialization{}, "fin selection");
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
    band_table_ = gpu::Image(ctx, {.width = uint32_t(shader::SHELL_TABLE_SIZE),
                                   .height = uint32_t(shader::SHELL_TABLE_SIZE),
                                   .layers = uint32_t(shader::SH_MAX_BANDS - 1),
                                   .format = table_format,
                                   // TRANSFER_SRC: tests read the table back (band_table()).
                                   .usage = VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_SAMPLED_BIT |
                                            VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                                   .name = "band table"});
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        gpu::pipeline_barrier(cmd, gpu::image_barrier(band_table_, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                                                      VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT |
                                                          VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                                                      VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT |
                                                          VK_ACCESS_2_SHADER_SAMPLED_READ_BIT,
                                                      VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL));
    });
    band_table_.set_state(VK_IMAGE_LAYOUT_GENERAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                          VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    // Texel centres lie on the map's edges, so clamping never reaches past them.
    table_sampler_ = gpu::Sampler(ctx, "band table sampler", VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE);
    const std::array<gpu::DescriptorBinding, 2> table_bindings{{
        {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, VK_SHADER_STAGE_COMPUTE_BIT},
        {VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, VK_SHADER_STAGE_COMPUTE_BIT},
    }};
    table_layout_ = gpu::PipelineLayout(ctx, table_bindings, 0, VK_SHADER_STAGE_COMPUTE_BIT, "band table");
}

namespace {

std::string pipeline_name(int pass, int axes, int bands, int evaluation, int table_from, int opacity) {
    const char* evaluations[] = {"full", "band", "table"};
    const bool skin = pass == shader::SHELL_PASS_SKIN;
    return std::string(skin                              ? "skin"
                       : pass == shader::SHELL_PASS_PRT  ? "shells prt"
                       : pass == shader::SHELL_PASS_FILL ? "shells fill"
                                                         : "shells floor") +
           (axes == shader::SHELL_AXES_OCT ? " (octahedral axes, " : " (unit axes, ") +
           std::to_string(bands) + " bands, " + evaluations[evaluation] +
           (evaluation == shader::SHELL_EVAL_TABLE ? " from band " + std::to_string(table_from)
                                                   : std::string()) +
           (skin                                           ? std::string()
            : opacity == shader::SHELL_OPACITY_MEDIUM      ? ", medium opacity"
            : opacity == shader::SHELL_OPACITY_MEDIUM_FLAT ? ", medium opacity, flat slabs"
                                                           : ", coverage") +
           ")";
}

// The rendering scope of a DrawTarget: its colour and depth attachments, cleared or loaded.
struct TargetAttachments {
    VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    VkRenderingAttachmentInfo depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};

    explicit TargetAttachments(const DrawTarget& target) {
        color.imageView = target.color;
        color.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        color.loadOp = target.clear ? VK_ATTACHMENT_LOAD_OP_CLEAR : VK_ATTACHMENT_LOAD_OP_LOAD;
        color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        color.clearValue.color = {
            {target.clear_color.r, target.clear_color.g, target.clear_color.b, target.clear_color.a}};
        depth.imageView = target.depth;
        depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        depth.loadOp = color.loadOp;
        depth.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        depth.clearValue.depthStencil = {1.0f, 0};
        rendering.renderArea = {{0, 0}, target.extent};
        rendering.layerCount = 1;
        rendering.colorAttachmentCount = 1;
        rendering.pColorAttachments = &color;
        rendering.pDepthAttachment = &depth;
    }
    // Points into itself.
    TargetAttachments(const TargetAttachments&) = delete;
    TargetAttachments& operator=(const TargetAttachments&) = delete;
};

// The push descriptors of the shell layout's bindings: the frame's uniforms, the fur's textures, the band
// table, the draw's base colour texture (images[4], set per draw), the fins' buffers, the direct lights'
// fit rows (images[6], binding 11), the direct-light map (images[7], binding 12) and the second bend's
// density, lobes, fit rows and map (images[8 .. 12], bindings 13 .. 17: the first bend's again for a fur
// of one bend), the open boundary's walls (binding 18).
struct ShellDescriptors {
    VkDescriptorBufferInfo frame_info;
    std::array<VkDescriptorImageInfo, 13> images;
    std::array<VkDescriptorBufferInfo, 4> fin_buffers;
    VkDescriptorBufferInfo walls_info;
    std::array<VkWriteDescriptorSet, 19> writes{};

    ShellDescriptors(const gpu::Buffer& frame, const FurAsset& fur, const gpu::Sampler& table_sampler,
                     const gpu::Image& table, const MeshGpu& mesh)
        : frame_info{frame.handle(), 0, VK_WHOLE_SIZE}, fin_buffers{{
                                                            {mesh.fin_edges().handle(), 0, VK_WHOLE_SIZE},
                                                            {mesh.geometry().handle(), 0, VK_WHOLE_SIZE},
                                                            {mesh.surface().handle(), 0, VK_WHOLE_SIZE},
                                                            {mesh.fin_selected().handle(), 0, VK_WHOLE_SIZE},
                                                        }},
          walls_info{mesh.open_walls().handle(), 0, VK_WHOLE_SIZE} {
        const VkSampler sampler = fur.sampler().handle();
        const auto read = [&](const gpu::Image& image) {
            return VkDescriptorImageInfo{sampler, image.view(), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        };
        const uint32_t bent = fur.bend_count() - 1;
        images = {{
            read(fur.density()),
            read(fur.coefficients()),
            read(fur.axes()),
            {table_sampler.handle(), table.view(), VK_IMAGE_LAYOUT_GENERAL},
            {}, // per draw
            read(fur.hair()),
            read(fur.direct_fit()),
            read(fur.direct_map()),
            read(fur.density(bent)),
            read(fur.coefficients(bent)),
            read(fur.axes(bent)),
            read(fur.direct_fit(bent)),
            read(fur.direct_map(bent)),
        }};
        for (uint32_t i = 0; i < writes.size(); ++i) {
            writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
            writes[i].dstBinding = i;
            writes[i].descriptorCount = 1;
            if (i == 0) {
                writes[i].descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
                writes[i].pBufferInfo = &frame_info;
            } else if (i >= 7 && i < 11) {
                writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
                writes[i].pBufferInfo = &fin_buffers[i - 7];
            } else if (i == 18) {
                writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
                writes[i].pBufferInfo = &walls_info;
            } else {
                // Bindings 1 .. 6, then 11 .. 17 (the direct lights' fit and map, the second bend's).
                writes[i].descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
                writes[i].pImageInfo = &images[i >= 11 ? i - 5 : i - 1];
            }
        }
    }
    // Points into itself.
    ShellDescriptors(const ShellDescriptors&) = delete;
    ShellDescriptors& operator=(const ShellDescriptors&) = delete;
};

static_assert(highlight_max_lights == size_t(shader::HIGHLIGHT_MAX_LIGHTS));

// Whether the frame's shells and fins add the highlight: on, with lights or the environment's part, and lit
// by PRT.
bool highlight_on(const Frame& frame) {
    return frame.highlight.strength > 0.0f &&
           (!frame.highlight.lights.empty() || frame.highlight.environment) &&
           frame.shading == ShellShading::prt;
}

// Directional lights as Highlight::lights and Frame::direct_lights state them, else pelt::Error naming
// `field`.
void check_lights(const std::vector<DirectionalSource>& lights, size_t most, const std::string& field) {
    const auto fail = [&](const std::string& what) { throw Error("ShellRenderer::record: " + field + what); };
    if (lights.size() > most) {
        fail(" has " + std::to_string(lights.size()) + " lights; at most " + std::to_string(most));
    }
    for (size_t i = 0; i < lights.size(); ++i) {
        const DirectionalSource& light = lights[i];
        const float length = glm::length(light.direction);
        if (!std::isfinite(length) || !(length > 0.0f)) {
            fail(" light " + std::to_string(i) + " needs a finite non-zero direction");
        }
        const glm::vec3 e = light.radiance;
        if (!std::isfinite(e.r + e.g + e.b) || !(e.r >= 0.0f && e.g >= 0.0f && e.b >= 0.0f)) {
            fail(" light " + std::to_string(i) + " needs a finite radiance >= 0");
        }
    }
}

static_assert(direct_max_lights == size_t(shader::DIRECT_MAX_LIGHTS));

// Whether the frame's direct lights are shaded per fragment: there are some, and PRT lights the fur.
bool direct_on(const Frame& frame) {
    return !frame.direct_lights.empty() && frame.shading == ShellShading::prt;
}

// SHELL_SPEC_DIRECT: 0 without direct lights, SHELL_DIRECT_MAP where the fur's direct-light map serves
// them, else SHELL_DIRECT_FIT.
int direct_variant(const Frame& frame, const FurAsset& fur) {
    if (!direct_on(frame)) {
        return 0;
    }
    return frame.direct_map && fur.has_direct_map() ? shader::SHELL_DIRECT_MAP : shader::SHELL_DIRECT_FIT;
}

// The lighting the SH product shades: Frame::lighting, less the SH of the direct lights when they are
// shaded per fragment.
ShLighting sh_lighting(const Frame& frame) {
    return direct_on(frame) ? without_lights(frame.lighting, frame.direct_lights) : frame.lighting;
}

// The highlight's parameters as Highlight states them, else pelt::Error naming the field.
void check_highlight(const Highlight& h) {
    const auto fail = [](const std::string& what) {
        throw Error("ShellRenderer::record: highlight " + what);
    };
    if (!std::isfinite(h.strength) || !(h.strength >= 0.0f)) {
        fail("strength must be finite and >= 0, got " + std::to_string(h.strength));
    }
    if (!std::isfinite(h.exponent) || !(h.exponent > 0.0f)) {
        fail("exponent must be finite and > 0, got " + std::to_string(h.exponent));
    }
    check_lights(h.lights, highlight_max_lights, "highlight");
}

// The push constants shared by every draw of a record (the per-draw fields are set at each draw).
shader::ShellPush shell_push(const MeshGpu& mesh, const FurAsset& fur, const Frame& frame) {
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
    push.isotropic_tile = frame.fur_length * fur.tile() / fur.height();
    return push;
}

// Between the skin's rendering scope and the shells' when the two are timed apart: the shells' scope loads
// what the skin's stored, attachment writes before reads and writes.
void skin_to_shells_barrier(VkCommandBuffer cmd) {
    const VkPipelineStageFlags2 stages = VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT |
                                         VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT |
                                         VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
    gpu::pipeline_barrier(cmd, gpu::memory_barrier(stages,
                                                   VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT |
                                                       VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                                                   stages,
                                                   VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT |
                                                       VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT |
                                                       VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                                                       VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT));
}

} // namespace

std::array<float, 8> highlight_kernel(float cos_view, float exponent) {
    if (!(cos_view >= -1.0f && cos_view <= 1.0f)) {
        throw Error("highlight_kernel: cos_view must be in [-1, 1], got " + std::to_string(cos_view));
    }
    if (!std::isfinite(exponent) || !(exponent > 0.0f)) {
        throw Error("highlight_kernel: exponent must be finite and > 0, got " + std::to_string(exponent));
    }
    // The lobe is about pi / sqrt(p) wide in theta: 64 steps across it, at least 8192 over [0, pi].
    const double pi = std::numbers::pi;
    const size_t steps = std::max<size_t>(8192, size_t(std::ceil(64.0 * std::sqrt(double(exponent)))));
    const double c = cos_view;
    const double s = std::sqrt(std::max(1.0 - c * c, 0.0));
    const double dtheta = pi / double(steps);
    std::array<double, 8> sum{};
    for (size_t i = 0; i < steps; ++i) {
        const double theta = (double(i) + 0.5) * dtheta;
        const double x = std::cos(theta);
        const double lobe = std::sqrt(std::max(1.0 - x * x, 0.0)) * s - x * c;
        if (!(lobe > 0.0)) {
            continue;
        }
        const double w = std::pow(lobe, double(exponent)) * std::sin(theta) * dtheta;
        double p0 = 1.0; // P_{l-1}, Bonnet's recursion
        double p1 = x;   // P_l
        sum[0] += w;
        for (int l = 1; l < 8; ++l) {
            sum[size_t(l)] += w * p1;
            const double p2 = (double(2 * l + 1) * x * p1 - double(l) * p0) / double(l + 1);
            p0 = p1;
            p1 = p2;
        }
    }
    std::array<float, 8> k{};
    for (size_t l = 0; l < 8; ++l) {
        k[l] = float(2.0 * pi * sum[l]);
    }
    return k;
}

VkPipeline ShellRenderer::pipeline(const PipelineKey& key) {
    const auto found = pipelines_.find(key);
    if (found != pipelines_.end()) {
        return found->second.get();
    }
    gpu::Specialization constants;
    constants.set(shader::SHELL_SPEC_PASS, key.pass)
        .set(shader::SHELL_SPEC_AXES, key.axes)
        .set(shader::SHELL_SPEC_BANDS, key.bands)
        .set(shader::SHELL_SPEC_EVAL, key.evaluation)
        .set(shader::SHELL_SPEC_TABLE_FROM, key.table_from)
        .set(shader::SHELL_SPEC_OPACITY, key.opacity)
        .set(shader::SHELL_SPEC_TEXTURED, key.textured)
        .set(shader::SHELL_SPEC_TINTED, key.tinted)
        .set(shader::SHELL_SPEC_FIN, key.fin ? 1 : 0)
        .set(shader::SHELL_SPEC_HIGHLIGHT, key.highlight)
        .set(shader::SHELL_SPEC_ONE_LEVEL_SLABS, key.one_level_slabs)
        .set(shader::SHELL_SPEC_DIRECT, key.direct)
        .set(shader::SHELL_SPEC_PARALLAX, key.parallax)
        .set(shader::SHELL_SPEC_SLAB_MARCH, key.slab_march)
        .set(shader::SHELL_SPEC_BENDS, key.bends)
        .set(shader::SHELL_SPEC_OPEN_EDGES, key.open_edges)
        .set(shader::SHELL_SPEC_FAR_SIDE, key.far_side);
    const std::array<VkVertexInputBindingDescription, 2> bindings{{
        {0, sizeof(shader::SkinVertex), VK_VERTEX_INPUT_RATE_VERTEX},
        {1, sizeof(shader::ShellSurface), VK_VERTEX_INPUT_RATE_VERTEX},
    }};
    const std::array<VkVertexInputAttributeDescription, 10> attributes{{
        {0, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(shader::SkinVertex, position))},
        {1, 0, VK_FORMAT_R32G32B32_SFLOAT, uint32_t(offsetof(shader::SkinVertex, normal))},
        {2, 0, VK_FORMAT_R32G32B32A32_SFLOAT, uint32_t(offsetof(shader::SkinVertex, tangent))},
        {3, 1, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(shader::ShellSurface, uv))},
        {4, 1, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(shader::ShellSurface, color_uv))},
        {5, 1, VK_FORMAT_R32G32B32A32_SFLOAT, uint32_t(offsetof(shader::ShellSurface, color))},
        {6, 1, VK_FORMAT_R32G32_SFLOAT, uint32_t(offsetof(shader::ShellSurface, groom))},
        {7, 1, VK_FORMAT_R32_SFLOAT, uint32_t(offsetof(shader::ShellSurface, curvature))},
        {8, 1, VK_FORMAT_R32G32_UINT, uint32_t(offsetof(shader::ShellSurface, walls))},
        {9, 1, VK_FORMAT_R32_SFLOAT, uint32_t(offsetof(shader::ShellSurface, wall_distance))},
    }};
    const bool skin = key.pass == shader::SHELL_PASS_SKIN;
    const std::string name =
        pipeline_name(key.pass, key.axes, key.bands, key.evaluation, key.table_from, key.opacity) +
        (key.two_sided ? " two-sided" : "") + (key.fin ? " fins" : "") + (key.parallax ? " parallax" : "") +
        (key.slab_march ? " slab-march" : "") + (key.bends > 1 ? " two bends" : "") +
        (key.open_edges != 0 ? " open edges" : "") + (key.far_side != 0 ? " far side" : "");
    gpu::GraphicsPipelineDesc desc;
    desc.layout = &layout_;
    desc.vertex_spirv = key.fin ? std::span<const uint32_t>(pelt_spirv_fin_vert)
                        : key.pass == shader::SHELL_PASS_FLOOR
                            ? std::span<const uint32_t>(pelt_spirv_shell_floor_vert)
                            : std::span<const uint32_t>(pelt_spirv_shell_vert);
    // The skin writes depth and may discard (an alpha cut-off): its depth test after the shader. The
    // shells and fins write none: before it (shell_blend, shell.frag with SHELL_EARLY_FRAGMENT_TESTS).
    desc.fragment_spirv =
        key.pass == shader::SHELL_PASS_FLOOR  ? std::span<const uint32_t>(pelt_spirv_shell_floor_frag)
        : key.pass == shader::SHELL_PASS_SKIN ? std::span<const uint32_t>(pelt_spirv_shell_frag)
                                              : std::span<const uint32_t>(pelt_spirv_shell_blend_frag);
    desc.specialization = &constants;
    desc.vertex_bindings = bindings;
    // The floor's vertex shader reads the position, the normal and the groomed length only.
    const std::array<VkVertexInputAttributeDescription, 3> floor_attributes{attributes[0], attributes[1],
                                                                            attributes[6]};
    const bool floor = key.pass == shader::SHELL_PASS_FLOOR;
    desc.vertex_attributes = floor ? std::span<const VkVertexInputAttributeDescription>(floor_attributes)
                                   : std::span<const VkVertexInputAttributeDescription>(attributes);
    if (key.fin) {
        // The fins read their vertices from storage buffers (fin.vert).
        desc.vertex_bindings = {};
        desc.vertex_attributes = {};
    }
    // Back faces culled for skin and shells: the mesh is closed or seen from its front, and a shell's back
    // faces lie behind the opaque skin. Counter-clockwise fronts, as in the mesh (the projection flips y).
    // A double-sided material's skin is drawn from both sides (its fur grows on the front side only).
    // A fin is seen from either side.
    // The shells' far side is their back faces alone (docs/rendering.md "Far crossings").
    desc.cull_mode = key.two_sided || key.fin ? VK_CULL_MODE_NONE
                     : key.far_side != 0      ? VK_CULL_MODE_FRONT_BIT
                                              : VK_CULL_MODE_BACK_BIT;
    desc.front_face = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    // The skin writes depth; the shells test against it but do not write, so every shell behind the
    // outer ones still blends (drawn inner to outer: instance order), premultiplied "over".
    desc.depth_write = skin;
    desc.blend = skin ? gpu::Blend::none : gpu::Blend::premultiplied_over;
    desc.color_format = color_format_;
    desc.depth_format = depth_format_;
    desc.name = name.c_str();
    return pipelines_.emplace(key, gpu::create_graphics_pipeline(*ctx_, desc)).first->second.get();
}

void ShellRenderer::record_band_table(VkCommandBuffer cmd, const Frame& frame, const ShLighting& lighting,
                                      uint32_t bands) {
    if (frame.evaluation != ShellEvaluation::table || bands < 2) {
        return;
    }
    // The table holds band l of the lighting for l < bands; rebuilt when those coefficients change.
    ShLighting wanted;
    wanted.bands = bands;
    wanted.coefficients.assign(size_t(bands) * bands, glm::vec3(0.0f));
    for (size_t i = 0; i < wanted.coefficients.size() && i < lighting.coefficients.size(); ++i) {
        wanted.coefficients[i] = lighting.coefficients[i];
    }
    if (table_lighting_.bands == wanted.bands && table_lighting_.coefficients == wanted.coefficients) {
        return;
    }
    auto found = table_pipelines_.find(int(bands));
    if (found == table_pipelines_.end()) {
        gpu::Specialization constants;
        constants.set(shader::SHELL_SPEC_BANDS, bands);
        const std::string name = "band table (" + std::to_string(bands) + " bands)";
        found = table_pipelines_
                    .emplace(int(bands),
                             gpu::create_compute_pipeline(*ctx_, table_layout_, pelt_spirv_band_table_comp,
                                                          constants, name.c_str()))
                    .first;
    }
    // Earlier draws sampled the table (write-after-read), then the fragments read what this writes.
    gpu::pipeline_barrier(cmd, gpu::image_barrier(band_table_, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                                                  VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                  VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                                                  VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_GENERAL));
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, found->second.get());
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
    ctx_->cmd_push_descriptor_set(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, table_layout_.handle(), 0,
                                  uint32_t(writes.size()), writes.data());
    const uint32_t groups = (uint32_t(shader::SHELL_TABLE_SIZE) + shader::SHELL_TABLE_GROUP - 1) /
                            uint32_t(shader::SHELL_TABLE_GROUP);
    vkCmdDispatch(cmd, groups, groups, bands - 1);
    gpu::pipeline_barrier(cmd, gpu::image_barrier(band_table_, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                  VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                                                  VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                                                  VK_ACCESS_2_SHADER_SAMPLED_READ_BIT,
                                                  VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_GENERAL));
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
    const int textured = mesh.textured() ? 1 : 0;
    const int tinted = fur.tinted() ? 1 : 0;
    check_lights(frame.direct_lights, direct_max_lights, "direct_lights");
    const int direct = direct_variant(frame, fur);
    PipelineKey skin_key{shader::SHELL_PASS_SKIN,      axes,  bands,    evaluation, table_from,
                         shader::SHELL_OPACITY_MEDIUM, false, textured, tinted};
    skin_key.direct = direct;
    skin_key.bends = int(fur.bend_count());
    skin_key.open_edges = direct != 0 && frame.open_edges && mesh.open_edges() ? 1 : 0;
    PipelineKey two_sided_key = skin_key;
    two_sided_key.two_sided = true;
    const bool any_two_sided = std::any_of(mesh.draws().begin(), mesh.draws().end(),
                                           [](const MeshDraw& d) { return d.double_sided; });
    const SkinPipelines skin_pipelines{pipeline(skin_key),
                                       any_two_sided ? pipeline(two_sided_key) : VK_NULL_HANDLE};
    const int shell_pass = frame.shading == ShellShading::fill    ? shader::SHELL_PASS_FILL
                           : frame.shading == ShellShading::floor ? shader::SHELL_PASS_FLOOR
                                                                  : shader::SHELL_PASS_PRT;
    const int opacity = frame.opacity == ShellOpacity::medium        ? shader::SHELL_OPACITY_MEDIUM
                        : frame.opacity == ShellOpacity::medium_flat ? shader::SHELL_OPACITY_MEDIUM_FLAT
                                                                     : shader::SHELL_OPACITY_COVERAGE;
    check_highlight(frame.highlight);
    const int highlight = !highlight_on(frame) ? 0 : frame.highlight.environment ? 2 : 1;
    PipelineKey shell_key{shell_pass, axes,     bands,  evaluation, table_from, opacity,
                          false,      textured, tinted, false,      highlight};
    shell_key.direct = direct;
    shell_key.bends = int(fur.bend_count());
    // The shells' lights, direct or the highlight's, enter through the open edges.
    shell_key.open_edges = (direct != 0 || highlight != 0) && frame.open_edges && mesh.open_edges() ? 1 : 0;
    // The slab march reads the fur where its taps' emission is centred: its own parallax.
    shell_key.slab_march = frame.slab_march && opacity != shader::SHELL_OPACITY_COVERAGE ? 1 : 0;
    shell_key.parallax =
        frame.parallax && shell_key.slab_march == 0 && opacity != shader::SHELL_OPACITY_COVERAGE ? 1 : 0;
    shell_key.one_level_slabs =
        frame.shells > 0 && shader::shell_slabs_in_one_level(frame.shells, fur.size()[2]) ? 1 : 0;
    const VkPipeline shell_pipeline = frame.shells > 0 ? pipeline(shell_key) : VK_NULL_HANDLE;
    const bool fins =
        frame.fins && frame.shells > 0 && frame.shading != ShellShading::floor && mesh.fin_edge_count() > 0;
    PipelineKey fin_key = shell_key;
    fin_key.fin = true;
    // A fin's fragment takes its level from its height, never a shell's slab: one fin pipeline whatever
    // the shell count.
    fin_key.one_level_slabs = 0;
    fin_key.parallax = 0; // a fin reads the level at its height, along no slab
    fin_key.slab_march = 0;
    const VkPipeline fin_pipeline = fins ? pipeline(fin_key) : VK_NULL_HANDLE;
    // The far crossings: the shells' back faces, under the curved medium opacity whose slab paths they
    // complete (and under the floor, which then draws the same geometry).
    PipelineKey far_key = shell_key;
    far_key.far_side = 1;
    const VkPipeline far_pipeline = far_crossings_drawn(frame) ? pipeline(far_key) : VK_NULL_HANDLE;

    // What the SH product shades, once for the uniforms and the band table.
    const ShLighting sh = sh_lighting(frame);
    record_uniforms(cmd, frame, sh, fur);
    if (timers.lighting != nullptr) {
        timers.lighting->begin(cmd);
    }
    record_band_table(cmd, frame, sh, uint32_t(bands));
    if (timers.lighting != nullptr) {
        timers.lighting->end(cmd);
    }
    if (fins) {
        record_fin_selection(cmd, mesh, frame);
    }
    record_passes(cmd, target, mesh, fur, frame, skin_pipelines, {shell_pipeline, fin_pipeline, far_pipeline},
                  timers);
}

void ShellRenderer::record_fin_selection(VkCommandBuffer cmd, const MeshGpu& mesh, const Frame& frame) {
    const VkPipelineStageFlags2 compute = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
    const VkPipelineStageFlags2 readers =
        VK_PIPELINE_STAGE_2_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT;
    const VkAccessFlags2 read = VK_ACCESS_2_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_READ_BIT;
    const VkAccessFlags2 write = VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT;
    // The previous record's fin draws read the commands and the list, its second stage the group counts
    // (write-after-read); then the commands are reset to (6 vertices, 0 instances) per draw.
    const std::array<VkBufferMemoryBarrier2, 3> before{
        gpu::buffer_barrier(mesh.fin_commands(), readers | compute, VK_ACCESS_2_NONE,
                            VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT),
        gpu::buffer_barrier(mesh.fin_selected(), readers, VK_ACCESS_2_NONE, compute, write),
        gpu::buffer_barrier(mesh.fin_group_counts(), compute, VK_ACCESS_2_NONE, compute, write),
    };
    gpu::pipeline_barrier(cmd, gpu::Barriers{.buffers = before});
    const std::vector<VkDrawIndirectCommand> reset(
        mesh.draws().size(), VkDrawIndirectCommand{uint32_t(shader::FIN_VERTICES), 0, 0, 0});
    vkCmdUpdateBuffer(cmd, mesh.fin_commands().handle(), 0, reset.size() * sizeof(VkDrawIndirectCommand),
                      reset.data());
    gpu::pipeline_barrier(cmd, gpu::buffer_barrier(mesh.fin_commands(), VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                                                   VK_ACCESS_2_TRANSFER_WRITE_BIT, compute, write));
    const std::array<gpu::Binding, 5> bindings{
        gpu::Binding::storage(mesh.fin_edges()),        gpu::Binding::storage(mesh.geometry()),
        gpu::Binding::storage(mesh.fin_selected()),     gpu::Binding::storage(mesh.fin_commands()),
        gpu::Binding::storage(mesh.fin_group_counts()),
    };
    const glm::vec4 eye = glm::inverse(frame.model) * camera_eye(frame.view_projection);
    // Both stages over every draw with edges, a barrier on the group counts between them.
    for (const uint32_t stage : {shader::FIN_SELECT_COUNT, shader::FIN_SELECT_WRITE}) {
        for (size_t i = 0; i < mesh.draws().size(); ++i) {
            const MeshDraw& d = mesh.draws()[i];
            if (d.fin_group_count == 0) {
                continue;
            }
            const shader::FinSelectPush push{
                eye, d.fin_first_edge, d.fin_edge_count, uint32_t(i), stage, d.fin_first_group, 0, 0, 0};
            fin_select_->dispatch(cmd, bindings, &push, d.fin_group_count);
        }
        if (stage == shader::FIN_SELECT_COUNT) {
            gpu::pipeline_barrier(cmd, gpu::buffer_barrier(mesh.fin_group_counts(), compute, write, compute,
                                                           VK_ACCESS_2_SHADER_STORAGE_READ_BIT));
        }
    }
    const std::array<VkBufferMemoryBarrier2, 2> after{
        gpu::buffer_barrier(mesh.fin_commands(), compute, write, readers, read),
        gpu::buffer_barrier(mesh.fin_selected(), compute, write, readers, read),
    };
    gpu::pipeline_barrier(cmd, gpu::Barriers{.buffers = after});
}

void ShellRenderer::record_uniforms(VkCommandBuffer cmd, const Frame& frame, const ShLighting& lighting,
                                    const FurAsset& fur) {
    shader::ShellFrame uniforms{};
    uniforms.view_projection = frame.view_projection;
    uniforms.model = frame.model;
    uniforms.normal_matrix = glm::mat4(glm::transpose(glm::inverse(glm::mat3(frame.model))));
    uniforms.albedo = glm::vec4(frame.albedo, 0.0f);
    for (size_t i = 0; i < lighting.coefficients.size(); ++i) {
        uniforms.lighting[i] = glm::vec4(lighting.coefficients[i], 0.0f);
    }
    if (direct_on(frame)) {
        uniforms.direct = glm::vec4(float(frame.direct_lights.size()), fur.direct_map_horizon(),
                                    float(fur.direct_map_size()), 0.0f);
        for (size_t i = 0; i < frame.direct_lights.size(); ++i) {
            const DirectionalSource& light = frame.direct_lights[i];
            uniforms.direct_direction[i] = glm::vec4(glm::normalize(light.direction), 0.0f);
            uniforms.direct_power[i] = glm::vec4(std::numbers::pi_v<float> * light.radiance, 0.0f);
        }
    }
    uniforms.eye = camera_eye(frame.view_projection);
    uniforms.eye_object = glm::inverse(frame.model) * uniforms.eye;
    if (highlight_on(frame)) {
        const Highlight& h = frame.highlight;
        uniforms.highlight = glm::vec4(h.strength, h.exponent, float(h.lights.size()), 0.0f);
        for (size_t i = 0; i < h.lights.size(); ++i) {
            uniforms.highlight_direction[i] = glm::vec4(glm::normalize(h.lights[i].direction), 0.0f);
            uniforms.highlight_radiance[i] = glm::vec4(h.lights[i].radiance, 0.0f);
        }
        if (h.environment) {
            const ShLighting rest = without_lights(frame.lighting, h.lights);
            constexpr size_t kept =
                size_t(shader::HIGHLIGHT_ENVIRONMENT_BANDS * shader::HIGHLIGHT_ENVIRONMENT_BANDS);
            for (size_t i = 0; i < std::min(rest.coefficients.size(), kept); ++i) {
                uniforms.highlight_environment[i] = glm::vec4(rest.coefficients[i], 0.0f);
            }
            static_assert(std::tuple_size_v<decltype(kernel_)> == size_t(shader::HIGHLIGHT_KERNEL_STEPS) + 1);
            if (kernel_exponent_ != h.exponent) {
                for (int j = 0; j <= shader::HIGHLIGHT_KERNEL_STEPS; ++j) {
                    kernel_[size_t(j)] =
                        highlight_kernel(float(j) / float(shader::HIGHLIGHT_KERNEL_STEPS), h.exponent);
                }
                kernel_exponent_ = h.exponent;
            }
            for (int j = 0; j <= shader::HIGHLIGHT_KERNEL_STEPS; ++j) {
                for (int l = 0; l < shader::HIGHLIGHT_ENVIRONMENT_BANDS; ++l) {
                    uniforms.highlight_kernel[j][l] = kernel_[size_t(j)][size_t(l)];
                }
            }
        }
    }
    const uint32_t bent = fur.bend_count() - 1;
    const std::array<float, fur_max_bands> scales = fur.coefficient_scales();
    const std::array<float, fur_max_bands> bent_scales = fur.coefficient_scales(bent);
    for (uint32_t l = 0; l < fur_max_bands; ++l) {
        uniforms.storage_scale[l / 4][l % 4] = scales[l];
        uniforms.bend_storage_scale[l / 4][l % 4] = bent_scales[l];
    }
    uniforms.bend =
        glm::vec4(fur.bend_curvature(0), fur.bend_curvature(bent), fur.direct_map_horizon(bent), 0.0f);
    // The previous record's draws read the uniforms (write-after-read: an execution dependency), then
    // this record's draws read the new ones.
    const VkPipelineStageFlags2 shader_stages = VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT |
                                                VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT |
                                                VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
    gpu::pipeline_barrier(cmd, gpu::buffer_barrier(frame_buffer_, shader_stages, VK_ACCESS_2_NONE,
                                                   VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                                                   VK_ACCESS_2_TRANSFER_WRITE_BIT));
    vkCmdUpdateBuffer(cmd, frame_buffer_.handle(), 0, sizeof(uniforms), &uniforms);
    gpu::pipeline_barrier(cmd, gpu::buffer_barrier(frame_buffer_, VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                                                   VK_ACCESS_2_TRANSFER_WRITE_BIT, shader_stages,
                                                   VK_ACCESS_2_UNIFORM_READ_BIT));
}

void ShellRenderer::record_passes(VkCommandBuffer cmd, const DrawTarget& target, const MeshGpu& mesh,
                                  const FurAsset& fur, const Frame& frame, const SkinPipelines& skin,
                                  const ShellPipelines& shells, const PassTimers& timers) {
    TargetAttachments attachments(target);
    VkRenderingAttachmentInfo& color = attachments.color;
    VkRenderingAttachmentInfo& depth = attachments.depth;
    const VkRenderingInfo& rendering = attachments.rendering;
    const VkViewport viewport{0.0f, 0.0f, float(target.extent.width), float(target.extent.height),
                              0.0f, 1.0f};
    const VkRect2D scissor{{0, 0}, target.extent};

    ShellDescriptors descriptors(frame_buffer_, fur, table_sampler_, band_table_, mesh);
    std::array<VkDescriptorImageInfo, 13>& images = descriptors.images;
    const std::array<VkWriteDescriptorSet, 19>& writes = descriptors.writes;
    shader::ShellPush push = shell_push(mesh, fur, frame);
    const std::array<VkDeviceSize, 2> offsets{0, 0};
    const std::array<VkBuffer, 2> vertex_buffers{mesh.geometry().handle(), mesh.surface().handle()};
    vkCmdBindVertexBuffers(cmd, 0, 2, vertex_buffers.data(), offsets.data());
    vkCmdBindIndexBuffer(cmd, mesh.indices().handle(), 0, VK_INDEX_TYPE_UINT32);

    const auto begin_rendering = [&] {
        vkCmdBeginRendering(cmd, &rendering);
        vkCmdSetViewport(cmd, 0, 1, &viewport);
        vkCmdSetScissor(cmd, 0, 1, &scissor);
    };
    // Push descriptors and push constants are set per draw (its base colour texture, cut-off and
    // surface bits); every pipeline shares the layout.
    const auto bind = [&](VkPipeline p, const MeshDraw& d) {
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, p);
        images[4] = {mesh.texture_sampler(d.texture).handle(), mesh.texture(d.texture).view(),
                     VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
        ctx_->cmd_push_descriptor_set(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_.handle(), 0,
                                      uint32_t(writes.size()), writes.data());
        push.alpha_cutoff = d.alpha_cutoff;
        push.surface = (d.fur ? 0u : shader::SHELL_SURFACE_BARE) |
                       (d.double_sided ? shader::SHELL_SURFACE_TWO_SIDED : 0u);
    };
    const auto draw = [&](VkPipeline p, const MeshDraw& d, uint32_t instances, uint32_t first_index,
                          uint32_t index_count) {
        bind(p, d);
        vkCmdPushConstants(cmd, layout_.handle(), VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT,
                           0, sizeof(push), &push);
        vkCmdDrawIndexed(cmd, index_count, instances, first_index, 0, 0);
    };
    const bool timed = timers.skin != nullptr || timers.shells != nullptr || timers.skin_counts != nullptr ||
                       timers.shell_counts != nullptr;
    if (timers.skin != nullptr) {
        timers.skin->begin(cmd);
    }
    if (timers.skin_counts != nullptr) {
        timers.skin_counts->begin(cmd);
    }
    begin_rendering();
    for (const MeshDraw& d : mesh.draws()) {
        draw(d.double_sided ? skin.two_sided : skin.one_sided, d, 1, d.first_index, d.index_count);
    }
    if (timed) {
        vkCmdEndRendering(cmd);
        if (timers.skin_counts != nullptr) {
            timers.skin_counts->end(cmd);
        }
        if (timers.skin != nullptr) {
            timers.skin->end(cmd);
        }
        if (timers.shells != nullptr) {
            timers.shells->begin(cmd);
        }
        if (timers.shell_counts != nullptr) {
            timers.shell_counts->begin(cmd);
        }
        skin_to_shells_barrier(cmd);
        color.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
        depth.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
        begin_rendering();
    }
    // Per draw, its fins first, one instance per selected edge (the selection pass's count), then its
    // shells, instance i = shell i, in order, so inner shells blend first: the depth order along the rays
    // that meet a fin, whose front-facing shell fragments lie between the eye and the fin at the skin's
    // silhouette (docs/rendering.md "Fins").
    // With the far crossings, before both the draw's far side, outer shell first (shell.vert): the ray's way
    // out of the fur lies behind the fin at the silhouette and behind its way in (the depth order along a
    // ray through the fringe; drawn over them instead, the dark far fur covered the lit near fur).
    if (shells.shells != VK_NULL_HANDLE) {
        for (size_t i = 0; i < mesh.draws().size(); ++i) {
            const MeshDraw& d = mesh.draws()[i];
            if (!d.fur || d.fur_index_count == 0) {
                continue;
            }
            if (shells.far_side != VK_NULL_HANDLE) {
                draw(shells.far_side, d, frame.shells, d.fur_first_index, d.fur_index_count);
            }
            if (shells.fins != VK_NULL_HANDLE && d.fin_edge_count > 0) {
                bind(shells.fins, d);
                push.fin_first_edge = d.fin_first_edge;
                vkCmdPushConstants(cmd, layout_.handle(),
                                   VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(push),
                                   &push);
                vkCmdDrawIndirect(cmd, mesh.fin_commands().handle(), i * sizeof(VkDrawIndirectCommand), 1,
                                  sizeof(VkDrawIndirectCommand));
                push.fin_first_edge = 0;
            }
            draw(shells.shells, d, frame.shells, d.fur_first_index, d.fur_index_count);
        }
    }
    vkCmdEndRendering(cmd);
    if (timers.shell_counts != nullptr) {
        timers.shell_counts->end(cmd);
    }
    if (timers.shells != nullptr) {
        timers.shells->end(cmd);
    }
}

} // namespace pelt::engine
