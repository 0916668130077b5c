#pragma once

// A mesh on the GPU for the shell renderer (docs/rendering.md "Shell renderer", docs/characters.md): two
// vertex streams (the geometry, which the skinning pass rewrites for a skinned mesh, and the surface),
// the indices, the submeshes with their materials' base colour textures; and the skinning pass.

#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <vulkan/vulkan.h>

#include "pelt/engine/mesh.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/image.h"
#include "pelt/gpu/pipeline.h"
#include "pelt/gpu/timestamps.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::engine {

// One draw of the mesh: a submesh with what its material asks of the shell renderer.
struct MeshDraw {
    uint32_t first_index = 0;
    uint32_t index_count = 0;
    bool fur = true;           // shells drawn over it
    bool double_sided = false; // the skin drawn from both sides
    float alpha_cutoff = 0.0f; // base colour alpha below it cuts skin and fur (0: nothing is cut)
    uint32_t texture = 0;      // index into MeshGpu's textures (0: the white texture)
    // The shells' triangles: those of the submesh with fur over them (a vertex of groomed length > 0).
    uint32_t fur_first_index = 0;
    uint32_t fur_index_count = 0;
    // The fins' edges of the shell triangles (fin_edges, pelt/engine/fins.h): this range of
    // MeshGpu::fin_edges and of the selection list.
    uint32_t fin_first_edge = 0;
    uint32_t fin_edge_count = 0;
    // The selection pass's workgroups for those edges (one per shader::FIN_GROUP), from this one on in
    // MeshGpu::fin_group_counts.
    uint32_t fin_first_group = 0;
    uint32_t fin_group_count = 0;
};

// Move-only. A mesh with joints (Mesh::joints, a bind mesh from load_model) is skinned: its geometry
// stream is what Skinner::record last wrote, the rest pose until then.
class MeshGpu {
public:
    // A skinned mesh needs its rest pose's palette (joint_palette of rest_pose): its bounds and uv scale
    // are the rest pose's, so that the camera, the shell LOD and the fur's proportions do not depend on
    // the bind space's units, and do not change from frame to frame. Throws pelt::Error when the mesh's
    // arrays differ in length, it has no triangles, an index is out of range, a vertex holds a NaN or
    // infinity (naming the vertex), a submesh or material reaches past its arrays, a skinned mesh names a
    // joint past SKIN_MAX_JOINTS or comes without its rest palette. `vertex_curvatures`, when given, is
    // fur_vertex_curvatures of the rest pose (pelt/engine/fur_layout.h), computed once by a caller that
    // also chose the fur's bends from it; empty: computed here (a mismatched length throws, naming it).
    MeshGpu(const gpu::Context& ctx, const Mesh& mesh, std::span<const glm::mat4> rest_palette = {},
            std::span<const float> vertex_curvatures = {});

    // What the shell renderer binds: the geometry stream (shaders/common/skinning.h SkinVertex) and the
    // surface stream (shaders/common/shell_interface.h ShellSurface).
    const gpu::Buffer& geometry() const { return skinned() ? posed_ : geometry_; }
    const gpu::Buffer& surface() const { return surface_; }
    const gpu::Buffer& indices() const { return indices_; }
    uint32_t index_count() const { return index_count_; }
    uint32_t vertex_count() const { return vertex_count_; }
    std::span<const MeshDraw> draws() const { return draws_; }
    // Whether a draw has a base colour texture (the others sample the white one, or none at all).
    bool textured() const {
        for (const MeshDraw& d : draws_) {
            if (d.texture != 0) {
                return true;
            }
        }
        return false;
    }
    const gpu::Image& texture(uint32_t i) const { return textures_.at(i); }
    const gpu::Sampler& texture_sampler(uint32_t i) const { return samplers_.at(i); }
    // The object-space bounding box of the positions (of the rest pose for a skinned mesh).
    glm::vec3 bounds_min() const { return bounds_min_; }
    glm::vec3 bounds_max() const { return bounds_max_; }
    // uv_scale(mesh) (pelt/engine/mesh.h): the mean world length of a unit of u and of v.
    glm::vec2 uv_scale() const { return uv_scale_; }
    // Whether the mesh has an open boundary (open_edges, pelt/engine/mesh.h), whose walls the direct lights
    // may enter the fur through (docs/rendering.md "Open edges"), and the walls' ends (OpenEdges::walls as
    // uvec2, indices into the geometry stream; one unused entry for a closed mesh), a storage buffer.
    bool open_edges() const { return open_edges_; }
    const gpu::Buffer& open_walls() const { return open_walls_; }

    // The fins (docs/rendering.md "Fins"): every furry draw's edges (shaders/common/fin_interface.h
    // FinEdge), the selection list the selection pass writes (an edge index per slot, each draw's
    // selected edges at the start of its range) and one VkDrawIndirectCommand per draw (MeshGpu::draws'
    // order), its instanceCount the draw's selected edges. Storage buffers; the list and the commands
    // are rewritten by every ShellRenderer::record with fins and can be read back (TRANSFER_SRC).
    const gpu::Buffer& fin_edges() const { return fin_edges_; }
    const gpu::Buffer& fin_selected() const { return fin_selected_; }
    const gpu::Buffer& fin_commands() const { return fin_commands_; }
    // The selection pass's scratch: a count per workgroup of shader::FIN_GROUP edges, the draws' groups
    // one after the other (fin_select.comp).
    const gpu::Buffer& fin_group_counts() const { return fin_group_counts_; }
    uint32_t fin_edge_count() const { return fin_edge_count_; }

    bool skinned() const { return joint_count_ > 0; }
    // The palette size the mesh's joints index (1 + the largest joint index), 0 when not skinned.
    uint32_t joint_count() const { return joint_count_; }

private:
    friend class Skinner;
    // The draws of the mesh's submeshes; appends each furry draw's shell triangles to `indices`.
    void make_draws(const Mesh& mesh, std::vector<uint32_t>& indices);
    // The white texture and the mesh's base colour textures with their samplers.
    void make_textures(const gpu::Context& ctx, const Mesh& mesh);
    // The open boundary's walls' buffer (open_walls).
    void make_open_walls(const gpu::Context& ctx, const OpenEdges& open);
    // The fins' edges of each furry draw and their buffers.
    void make_fins(const gpu::Context& ctx, const Mesh& mesh, const std::vector<uint32_t>& indices);
    gpu::Buffer geometry_; // the mesh as given (bind space when skinned)
    gpu::Buffer surface_;
    gpu::Buffer indices_;
    gpu::Buffer influences_;           // skinned: SkinInfluence per vertex
    gpu::Buffer palette_;              // skinned: mat4 per joint, written by Skinner::record
    gpu::Buffer posed_;                // skinned: the geometry stream, written by Skinner::record
    std::vector<gpu::Image> textures_; // [0]: white
    std::vector<gpu::Sampler> samplers_;
    std::vector<MeshDraw> draws_;
    gpu::Buffer fin_edges_;
    gpu::Buffer open_walls_;
    gpu::Buffer fin_selected_;
    gpu::Buffer fin_commands_;
    gpu::Buffer fin_group_counts_;
    uint32_t fin_edge_count_ = 0;
    uint32_t index_count_ = 0;
    uint32_t vertex_count_ = 0;
    uint32_t joint_count_ = 0;
    glm::vec3 bounds_min_{0.0f};
    glm::vec3 bounds_max_{0.0f};
    glm::vec2 uv_scale_{0.0f};
    bool open_edges_ = false;
};

// The skinning pass (shaders/render/skin.comp): a compute dispatch that skins a MeshGpu's bind geometry by
// a joint palette into its geometry stream. Move-only; the context must outlive it.
class Skinner {
public:
    explicit Skinner(const gpu::Context& ctx);

    // Records, into `cmd` (outside any rendering): the palette's upload (vkCmdUpdateBuffer), the
    // dispatch, and the barrier that makes the new geometry visible to vertex input. Earlier draws that
    // read the geometry and earlier dispatches are ordered before it. palette.size() must be at least
    // mesh.joint_count(); throws pelt::Error otherwise or for a mesh that is not skinned. With a timer,
    // the dispatch is bracketed by its timestamps.
    void record(VkCommandBuffer cmd, MeshGpu& mesh, std::span<const glm::mat4> palette,
                gpu::GpuTimer* timer = nullptr);

private:
    const gpu::Context* ctx_;
    gpu::PipelineLayout layout_;
    gpu::Owned<VkPipeline> pipeline_;
};

} // namespace pelt::engine
