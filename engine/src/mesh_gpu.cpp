// Meshes on the GPU and the skinning pass (docs/characters.md "Skinning").
#include "pelt/engine/mesh_gpu.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "pelt/engine/fins.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/model.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/context.h"
#include "pelt_spirv/skin_comp.h"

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
        gpu::pipeline_barrier(cmd,
                              gpu::buffer_barrier(buffer, VK_PIPELINE_STAGE_2_COPY_BIT,
                                                  VK_ACCESS_2_TRANSFER_WRITE_BIT, dst_stage, dst_access));
    });
    return buffer;
}

template <typename T>
std::span<const std::byte> bytes(const std::vector<T>& v) {
    return std::as_bytes(std::span(v));
}

void check_mesh(const Mesh& mesh) {
    const size_t n = mesh.positions.size();
    if (n == 0 || mesh.normals.size() != n || mesh.tangents.size() != n || mesh.uvs.size() != n) {
        throw Error("MeshGpu: positions, normals, tangents and uvs must have the same non-zero length (" +
                    std::to_string(n) + ", " + std::to_string(mesh.normals.size()) + ", " +
                    std::to_string(mesh.tangents.size()) + ", " + std::to_string(mesh.uvs.size()) + ")");
    }
    const auto optional = [n](size_t size, const char* what) {
        if (size != 0 && size != n) {
            throw Error(std::string("MeshGpu: ") + what + " has " + std::to_string(size) +
                        " elements; expected none or one per vertex (" + std::to_string(n) + ")");
        }
    };
    optional(mesh.colors.size(), "colors");
    optional(mesh.color_uvs.size(), "color_uvs");
    optional(mesh.groom.size(), "groom");
    for (const glm::vec2 g : mesh.groom) {
        if (!(g.x >= 0.0f && g.x <= 1.0f && g.y >= 0.0f && g.y <= 1.0f)) {
            throw Error("MeshGpu: a grooming scale (" + std::to_string(g.x) + ", " + std::to_string(g.y) +
                        ") is outside [0, 1]");
        }
    }
    optional(mesh.joints.size(), "joints");
    if (mesh.weights.size() != mesh.joints.size()) {
        throw Error("MeshGpu: weights must have one element per joints element");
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
            !finite(mesh.uvs[i]) || (!mesh.colors.empty() && !finite(mesh.colors[i])) ||
            (!mesh.color_uvs.empty() && !finite(mesh.color_uvs[i]))) {
            throw Error("MeshGpu: vertex " + std::to_string(i) +
                        " has a NaN or infinite position, normal, tangent, uv or colour");
        }
    }
    for (const Submesh& s : mesh.submeshes) {
        if (uint64_t(s.first_index) + s.index_count > mesh.indices.size() || s.index_count % 3 != 0 ||
            s.material >= int32_t(mesh.materials.size())) {
            throw Error("MeshGpu: submesh '" + s.name + "' reaches past the indices or the materials");
        }
    }
    for (const Material& m : mesh.materials) {
        if (m.base_color_texture >= int32_t(mesh.textures.size())) {
            throw Error("MeshGpu: material '" + m.name + "' names texture " +
                        std::to_string(m.base_color_texture) + " of " + std::to_string(mesh.textures.size()));
        }
    }
}

VkSamplerAddressMode address_mode(TextureWrap wrap) {
    switch (wrap) {
    case TextureWrap::clamp_to_edge:
        return VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    case TextureWrap::mirrored_repeat:
        return VK_SAMPLER_ADDRESS_MODE_MIRRORED_REPEAT;
    case TextureWrap::repeat:
        break;
    }
    return VK_SAMPLER_ADDRESS_MODE_REPEAT;
}

VkFilter filter(TextureFilter f) {
    return f == TextureFilter::nearest ? VK_FILTER_NEAREST : VK_FILTER_LINEAR;
}

} // namespace

MeshGpu::MeshGpu(const gpu::Context& ctx, const Mesh& mesh, std::span<const glm::mat4> rest_palette,
                 std::span<const float> vertex_curvatures) {
    check_mesh(mesh);
    const size_t n = mesh.positions.size();
    vertex_count_ = uint32_t(n);
    const bool skin = !mesh.joints.empty();
    if (skin && rest_palette.empty()) {
        throw Error("MeshGpu: a skinned mesh needs its rest pose's joint palette");
    }
    // The rest pose: what is drawn until the first skinning pass, and the bounds and uv scale.
    const Mesh rest = skin ? skin_cpu(mesh, rest_palette) : Mesh{};
    const Mesh& shape = skin ? rest : mesh;
    std::vector<shader::SkinVertex> geometry(n);
    std::vector<shader::SkinVertex> rest_geometry(skin ? n : 0);
    std::vector<shader::ShellSurface> surface(n);
    // The curvature the fur's bends are blended by, of the pose the fur is first drawn in.
    if (!vertex_curvatures.empty() && vertex_curvatures.size() != n) {
        throw Error("MeshGpu: " + std::to_string(vertex_curvatures.size()) + " vertex curvatures for " +
                    std::to_string(n) + " vertices");
    }
    const std::vector<float> computed =
        vertex_curvatures.empty() ? fur_vertex_curvatures(shape) : std::vector<float>{};
    const std::span<const float> curvature =
        vertex_curvatures.empty() ? std::span<const float>(computed) : vertex_curvatures;
    // The way to the open boundary, which the direct lights may enter the fur through, of the same pose.
    const OpenEdges open = engine::open_edges(shape);
    open_edges_ = !open.walls.empty();
    bounds_min_ = bounds_max_ = shape.positions[0];
    for (size_t i = 0; i < n; ++i) {
        geometry[i] = {glm::vec4(mesh.positions[i], 1.0f), glm::vec4(mesh.normals[i], 0.0f),
                       mesh.tangents[i]};
        if (skin) {
            rest_geometry[i] = {glm::vec4(rest.positions[i], 1.0f), glm::vec4(rest.normals[i], 0.0f),
                                rest.tangents[i]};
        }
        surface[i] = {mesh.uvs[i],
                      mesh.color_uvs.empty() ? mesh.uvs[i] : mesh.color_uvs[i],
                      mesh.colors.empty() ? glm::vec4(1.0f) : mesh.colors[i],
                      mesh.groom.empty() ? glm::vec2(1.0f) : mesh.groom[i],
                      curvature[i],
                      open.distance.empty() ? 0.0f : open.distance[i],
                      open.nearest.empty() ? glm::uvec2(kNoWall)
                                           : glm::uvec2(open.nearest[i][0], open.nearest[i][1]),
                      glm::uvec2(0u)};
        bounds_min_ = glm::min(bounds_min_, shape.positions[i]);
        bounds_max_ = glm::max(bounds_max_, shape.positions[i]);
    }
    const VkPipelineStageFlags2 vertex_input = VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT;
    const VkAccessFlags2 attribute_read = VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT;
    // Storage too: the fins' passes and the open edges' walls read the geometry and the surface as buffers.
    const VkPipelineStageFlags2 storage_stages =
        VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT;
    const VkAccessFlags2 storage_read = VK_ACCESS_2_SHADER_STORAGE_READ_BIT;
    geometry_ =
        upload_buffer(ctx, bytes(geometry),
                      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | (skin ? 0 : VK_BUFFER_USAGE_VERTEX_BUFFER_BIT),
                      skin ? VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT : vertex_input | storage_stages,
                      skin ? storage_read : attribute_read | storage_read, "mesh geometry");
    surface_ = upload_buffer(
        ctx, bytes(surface), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
        vertex_input | VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT, attribute_read | storage_read, "mesh surface");
    // The draws, and with a grooming map, after the mesh's indices, each furry draw's triangles that have
    // fur: those with a vertex of groomed length > 0.
    std::vector<uint32_t> indices = mesh.indices;
    make_draws(mesh, indices);
    indices_ = upload_buffer(ctx, bytes(indices), VK_BUFFER_USAGE_INDEX_BUFFER_BIT,
                             VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT, VK_ACCESS_2_INDEX_READ_BIT, "mesh indices");
    index_count_ = uint32_t(mesh.indices.size());
    uv_scale_ = engine::uv_scale(shape);
    make_open_walls(ctx, open);
    make_fins(ctx, mesh, indices);

    if (skin) {
        std::vector<shader::SkinInfluence> influences(n);
        for (size_t i = 0; i < n; ++i) {
            for (uint32_t k = 0; k < kMaxInfluences; ++k) {
                const uint32_t j = mesh.joints[i][k];
                if (j >= uint32_t(shader::SKIN_MAX_JOINTS)) {
                    throw Error("MeshGpu: vertex " + std::to_string(i) + " names joint " + std::to_string(j) +
                                "; at most " + std::to_string(shader::SKIN_MAX_JOINTS) +
                                " joints are supported");
                }
                joint_count_ = std::max(joint_count_, j + 1);
                influences[i].joints[k / 2] |= j << (16 * (k % 2));
                (k < 4 ? influences[i].weights0[k] : influences[i].weights1[k - 4]) = mesh.weights[i][k];
            }
        }
        influences_ = upload_buffer(ctx, bytes(influences), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                                    VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                    VK_ACCESS_2_SHADER_STORAGE_READ_BIT, "mesh influences");
        palette_ = gpu::Buffer(ctx, VkDeviceSize(joint_count_) * sizeof(glm::mat4),
                               VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                               gpu::MemoryUsage::device, "joint palette");
        posed_ =
            upload_buffer(ctx, bytes(rest_geometry),
                          VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT |
                              VK_BUFFER_USAGE_TRANSFER_SRC_BIT /* tests read it back */,
                          vertex_input | storage_stages, attribute_read | storage_read, "posed geometry");
    }

    make_textures(ctx, mesh);
}

void MeshGpu::make_textures(const gpu::Context& ctx, const Mesh& mesh) {
    // Texture 0 is white: the base colour of draws without a texture.
    const auto add_texture = [&](uint32_t width, uint32_t height, std::span<const uint8_t> rgba,
                                 const gpu::SamplerDesc& sampler, const std::string& name) {
        gpu::Image image(ctx, {.width = width,
                               .height = height,
                               .mip_levels = sampler.mipmaps ? gpu::mip_chain_length(width, height) : 1,
                               .format = VK_FORMAT_R8G8B8A8_SRGB,
                               .usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT |
                                        VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                               .name = name.c_str()});
        gpu::upload_image(ctx, image, std::as_bytes(rgba), VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL);
        textures_.push_back(std::move(image));
        samplers_.emplace_back(ctx, sampler);
    };
    const std::array<uint8_t, 4> white{255, 255, 255, 255};
    add_texture(1, 1, white, {.name = "white texture sampler"}, "white texture");
    for (const Texture& t : mesh.textures) {
        if (t.rgba.size() != size_t(t.width) * t.height * 4 || t.width == 0 || t.height == 0) {
            throw Error("MeshGpu: texture '" + t.name + "' has " + std::to_string(t.rgba.size()) +
                        " bytes for " + std::to_string(t.width) + "x" + std::to_string(t.height) +
                        " RGBA8 texels");
        }
        // The full mip chain, blitted from level 0 in linear light, when the sampler minifies between
        // levels (glTF's *_MIPMAP_* filters, or none given).
        add_texture(t.width, t.height, t.rgba,
                    {.magnify = filter(t.magnify),
                     .minify = filter(t.minify),
                     .mipmaps = t.mipmaps,
                     .address_u = address_mode(t.wrap_u),
                     .address_v = address_mode(t.wrap_v),
                     .name = "base colour sampler"},
                    "base colour '" + t.name + "'");
    }
}

void MeshGpu::make_draws(const Mesh& mesh, std::vector<uint32_t>& indices) {
    std::vector<Submesh> submeshes = mesh.submeshes;
    if (submeshes.empty()) {
        submeshes.push_back({"", 0, uint32_t(mesh.indices.size()), -1, true});
    }
    for (const Submesh& s : submeshes) {
        MeshDraw draw{s.first_index, s.index_count, s.fur};
        if (s.material >= 0) {
            const Material& m = mesh.materials[size_t(s.material)];
            draw.double_sided = m.double_sided;
            draw.alpha_cutoff = m.alpha_mode == AlphaMode::mask ? m.alpha_cutoff : 0.0f;
            draw.texture = m.base_color_texture >= 0 ? uint32_t(m.base_color_texture) + 1 : 0;
        }
        if (mesh.groom.empty()) {
            // Every triangle has fur: the shells draw the submesh's own indices.
            draw.fur_first_index = draw.first_index;
            draw.fur_index_count = draw.fur ? draw.index_count : 0;
            if (draw.index_count > 0) {
                draws_.push_back(draw);
            }
            continue;
        }
        draw.fur_first_index = uint32_t(indices.size());
        if (draw.fur) {
            for (uint32_t t = s.first_index; t < s.first_index + s.index_count; t += 3) {
                const auto has_length = [&](uint32_t k) { return mesh.groom[mesh.indices[t + k]].x > 0.0f; };
                if (has_length(0) || has_length(1) || has_length(2)) {
                    indices.insert(indices.end(),
                                   {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]});
                }
            }
        }
        draw.fur_index_count = uint32_t(indices.size()) - draw.fur_first_index;
        if (draw.index_count > 0) {
            draws_.push_back(draw);
        }
    }
}

void MeshGpu::make_open_walls(const gpu::Context& ctx, const OpenEdges& open) {
    // The walls' ends; one unused entry for a closed mesh, so that the binding always has a buffer.
    std::vector<glm::uvec2> walls;
    for (const std::array<uint32_t, 2>& w : open.walls) {
        walls.emplace_back(w[0], w[1]);
    }
    if (walls.empty()) {
        walls.emplace_back(0u, 0u);
    }
    open_walls_ = upload_buffer(ctx, bytes(walls), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                                VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_READ_BIT,
                                "open walls");
}

void MeshGpu::make_fins(const gpu::Context& ctx, const Mesh& mesh, const std::vector<uint32_t>& indices) {
    std::vector<shader::FinEdge> edges;
    uint32_t groups = 0;
    for (MeshDraw& d : draws_) {
        d.fin_first_edge = uint32_t(edges.size());
        if (d.fur && d.fur_index_count > 0) {
            const std::span<const uint32_t> triangles(indices.data() + d.fur_first_index, d.fur_index_count);
            for (const FinEdge& e : engine::fin_edges(mesh, triangles)) {
                edges.push_back(
                    {glm::uvec4(e.a, e.b, e.own, e.across), glm::vec4(e.width, 0.0f, 0.0f, 0.0f)});
            }
        }
        d.fin_edge_count = uint32_t(edges.size()) - d.fin_first_edge;
        d.fin_first_group = groups;
        d.fin_group_count =
            (d.fin_edge_count + uint32_t(shader::FIN_GROUP) - 1) / uint32_t(shader::FIN_GROUP);
        groups += d.fin_group_count;
    }
    fin_edge_count_ = uint32_t(edges.size());
    // One element at least: a buffer cannot be empty (a mesh without fur draws no fins).
    if (edges.empty()) {
        edges.push_back({glm::uvec4(0u), glm::vec4(0.0f)});
    }
    const VkPipelineStageFlags2 stages =
        VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT;
    fin_edges_ = upload_buffer(ctx, bytes(edges), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, stages,
                               VK_ACCESS_2_SHADER_STORAGE_READ_BIT, "fin edges");
    fin_selected_ = gpu::Buffer(ctx, VkDeviceSize(edges.size()) * sizeof(uint32_t),
                                VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                gpu::MemoryUsage::device, "fin selection");
    fin_group_counts_ =
        gpu::Buffer(ctx, VkDeviceSize(std::max(groups, 1u)) * sizeof(uint32_t),
                    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, gpu::MemoryUsage::device, "fin group counts");
    fin_commands_ = gpu::Buffer(ctx, VkDeviceSize(draws_.size()) * sizeof(VkDrawIndirectCommand),
                                VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT |
                                    VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
                                gpu::MemoryUsage::device, "fin draw commands");
}

Skinner::Skinner(const gpu::Context& ctx) : ctx_(&ctx) {
    const std::array<gpu::DescriptorBinding, 4> bindings{{
        {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_COMPUTE_BIT}, // bind vertices
        {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_COMPUTE_BIT}, // influences
        {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_COMPUTE_BIT}, // palette
        {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_COMPUTE_BIT}, // posed vertices
    }};
    layout_ = gpu::PipelineLayout(ctx, bindings, sizeof(shader::SkinParams), VK_SHADER_STAGE_COMPUTE_BIT,
                                  "skinning");
    pipeline_ =
        gpu::create_compute_pipeline(ctx, layout_, pelt_spirv_skin_comp, gpu::Specialization{}, "skinning");
}

void Skinner::record(VkCommandBuffer cmd, MeshGpu& mesh, std::span<const glm::mat4> palette,
                     gpu::GpuTimer* timer) {
    if (!mesh.skinned()) {
        throw Error("Skinner::record: the mesh has no joints");
    }
    if (palette.size() < mesh.joint_count()) {
        throw Error("Skinner::record: the mesh's joints index " + std::to_string(mesh.joint_count()) +
                    " palette entries; the palette has " + std::to_string(palette.size()));
    }
    const VkDeviceSize palette_bytes = VkDeviceSize(mesh.joint_count()) * sizeof(glm::mat4);
    const VkPipelineStageFlags2 compute = VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT;
    const VkPipelineStageFlags2 vertex_input = VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT;
    // The fins' passes and the open edges' walls read the posed geometry as a storage buffer
    // (ShellRenderer::record).
    const VkPipelineStageFlags2 readers = compute | VK_PIPELINE_STAGE_2_VERTEX_SHADER_BIT;
    // Write-after-read on the palette (the previous dispatch) and on the posed vertices (the previous
    // draws), then the palette's upload before this dispatch reads it.
    gpu::pipeline_barrier(cmd, gpu::buffer_barrier(mesh.palette_, compute, VK_ACCESS_2_NONE,
                                                   VK_PIPELINE_STAGE_2_TRANSFER_BIT,
                                                   VK_ACCESS_2_TRANSFER_WRITE_BIT));
    vkCmdUpdateBuffer(cmd, mesh.palette_.handle(), 0, palette_bytes, palette.data());
    const std::array<VkBufferMemoryBarrier2, 2> before{
        gpu::buffer_barrier(mesh.palette_, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                            compute, VK_ACCESS_2_SHADER_STORAGE_READ_BIT),
        gpu::buffer_barrier(mesh.posed_, vertex_input | readers, VK_ACCESS_2_NONE, compute,
                            VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT),
    };
    gpu::pipeline_barrier(cmd, gpu::Barriers{.buffers = before});
    if (timer != nullptr) {
        timer->begin(cmd);
    }
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.get());
    const std::array<VkDescriptorBufferInfo, 4> infos{{
        {mesh.geometry_.handle(), 0, VK_WHOLE_SIZE},
        {mesh.influences_.handle(), 0, VK_WHOLE_SIZE},
        {mesh.palette_.handle(), 0, VK_WHOLE_SIZE},
        {mesh.posed_.handle(), 0, VK_WHOLE_SIZE},
    }};
    std::array<VkWriteDescriptorSet, 4> writes{};
    for (uint32_t i = 0; i < writes.size(); ++i) {
        writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[i].dstBinding = i;
        writes[i].descriptorCount = 1;
        writes[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        writes[i].pBufferInfo = &infos[i];
    }
    ctx_->cmd_push_descriptor_set(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_.handle(), 0,
                                  uint32_t(writes.size()), writes.data());
    const shader::SkinParams params{mesh.vertex_count(), 0, 0, 0};
    vkCmdPushConstants(cmd, layout_.handle(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(params), &params);
    vkCmdDispatch(
        cmd, (mesh.vertex_count() + uint32_t(shader::SKIN_GROUP) - 1) / uint32_t(shader::SKIN_GROUP), 1, 1);
    if (timer != nullptr) {
        timer->end(cmd);
    }
    gpu::pipeline_barrier(cmd, gpu::buffer_barrier(mesh.posed_, compute, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                                                   vertex_input | readers,
                                                   VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT |
                                                       VK_ACCESS_2_SHADER_STORAGE_READ_BIT));
}

} // namespace pelt::engine
