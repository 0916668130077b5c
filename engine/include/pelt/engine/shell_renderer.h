#pragma once

// The headless-first shell renderer (docs/rendering.md "Shell renderer"): the skin (the mesh, opaque),
// n shells (one instanced draw, premultiplied alpha, inner to outer) and the fins at the silhouette edges
// (selected on the GPU each frame, one indirect draw; docs/rendering.md "Fins"), shaded per fragment with
// the fur's PRT lobes (shaders/render/shell.vert, fin.vert, shell.frag, fin_select.comp). It records into
// the caller's command buffer and attachments, so a host engine embeds it as one more pass.

#include <array>
#include <compare>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>
#include <vulkan/vulkan.h>

#include "pelt/core/enum_names.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/compute_pipeline.h"
#include "pelt/gpu/image.h"
#include "pelt/gpu/pass_counters.h"
#include "pelt/gpu/pipeline.h"
#include "pelt/gpu/timestamps.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::engine {

// Where to draw: the caller's attachments, colour in COLOR_ATTACHMENT_OPTIMAL and depth in
// DEPTH_ATTACHMENT_OPTIMAL when record() runs (they stay there). With `clear`, both are cleared at the
// start of rendering (depth to 1); otherwise their contents are kept (several meshes into one target).
struct DrawTarget {
    VkImageView color = VK_NULL_HANDLE;
    VkImageView depth = VK_NULL_HANDLE;
    VkExtent2D extent{0, 0};
    bool clear = false;
    glm::vec4 clear_color{0.0f}; // premultiplied RGBA
};

enum class ShellShading {
    prt,  // shade_prt with the shell level's lobes (shaders/common/shading.h)
    fill, // the shell's opacity only, as premultiplied grey: the opacity without the lighting
    // A constant premultiplied colour over the same shells, depth test and blending (no texture, no
    // arithmetic): the floor every other variant's cost is a ratio to (docs/rendering.md "Floor").
    floor,
};

// How a fragment evaluates each lobe's band of the lighting (docs/rendering.md "Per-fragment cost", with the
// measured times and errors). All three compute the same sum; table approximates it.
enum class ShellEvaluation {
    full,  // every band's basis functions per lobe, band l's kept (the baseline)
    band,  // band l's 2l + 1 basis functions only (shade_prt, shaders/common/shading.h)
    table, // a bilinear fetch per lobe from the band table, rebuilt when the lighting changes
};

// A shell's alpha (docs/rendering.md "Shell opacity").
enum class ShellOpacity {
    // The medium's: 1 - exp(-r rho l) with l the view ray's volume path through the slab of height / n the
    // shell stands for (shaders/common/shell_interface.h shell_medium_opacity). The fur's opacity along
    // the view is then the bake's medium's whatever the view and the shell count n. The slab is bent as the
    // shell is along the view (shell_curved_path_ratio, docs/rendering.md "Curved slabs"), so that a grazing
    // view near a shell's own silhouette counts the path a curved slab has, not a flat one's.
    medium,
    // The paper's: alpha = min(density, 1), the level's coverage, whatever the view and n (n shells per Z
    // levels composite Z / n times the fur's coverage, docs/rendering.md).
    coverage,
    // medium through a flat slab whatever the shell's curvature (shell_path_ratio): the formula before the
    // curved slabs, kept to measure them against.
    medium_flat,
};

// Their names in `pelt render` (--shading, --evaluation, --opacity, the --timings JSON) and pelt-bench.
inline constexpr EnumNames<ShellShading, 3> shell_shading_names{
    {{ShellShading::prt, "prt"}, {ShellShading::fill, "fill"}, {ShellShading::floor, "floor"}}};
inline constexpr EnumNames<ShellEvaluation, 3> shell_evaluation_names{
    {{ShellEvaluation::full, "full"}, {ShellEvaluation::band, "band"}, {ShellEvaluation::table, "table"}}};
inline constexpr EnumNames<ShellOpacity, 3> shell_opacity_names{{{ShellOpacity::medium, "medium"},
                                                                 {ShellOpacity::coverage, "coverage"},
                                                                 {ShellOpacity::medium_flat, "medium-flat"}}};

// The most lights a Highlight reflects (shaders/common/highlight.h HIGHLIGHT_MAX_LIGHTS).
inline constexpr size_t highlight_max_lights = 4;

// The hair fibres' highlight (docs/rendering.md "Highlights", shaders/common/highlight.h): Kajiya and Kay's
// lobe about each voxel's hair direction (docs/bake.md "Hair direction"), for each light, shadowed by the
// fur's transfer towards it; added to the shells' and fins' radiance (not the skin's) under
// ShellShading::prt. Off unless strength > 0 and there is a light.
struct Highlight {
    // The highlight's peak radiance relative to what a white Lambertian surface facing the light reflects
    // (finite, >= 0; 0: off).
    float strength = 0.0f;
    // The lobe's exponent (finite, > 0): larger is a narrower, sharper highlight.
    float exponent = 48.0f;
    // The lights it reflects (directions towards the light, finite and non-zero; radiance finite, >= 0), at
    // most highlight_max_lights: the scene's directional lights, and an environment's
    // dominant_light (lighting.h) to stand for it.
    std::vector<DirectionalSource> lights;
    // Also reflect the rest of the lighting: bands 0 .. 2 of Frame::lighting less the SH of `lights` (each a
    // delta of integral pi E, directional_light), through the lobe's zonal kernel (highlight_kernel;
    // shaders/common/highlight.h), shadowed by the transfer towards the mirror cone's point nearest the
    // normal. The lights must be part of Frame::lighting for the rest to be the environment's (a sky, a map
    // less its dominant light); with it on, `lights` may be empty. Off by default: it moved the error
    // against the reference by under 0.1 dB for +13 % of the highlight's shell pass (docs/accuracy.md
    // "With the fibres' highlight").
    bool environment = false;
};

// k_l(c), l = 0 .. 7, of the environment's highlight (shaders/common/highlight.h) for c = cos_view (the
// fibre's cosine with the view, -1 .. 1) and the lobe's exponent: 2 pi times the integral over x = cos(theta)
// of S_c(x) P_l(x), midpoint rule in theta with at least 8192 steps and 64 per lobe width (pi / sqrt(p)).
// Throws pelt::Error for a cos_view outside [-1, 1] or an exponent not finite and > 0.
std::array<float, 8> highlight_kernel(float cos_view, float exponent);

// One draw's parameters; the defaults in one place.
struct Frame {
    glm::mat4 view_projection{1.0f}; // world -> Vulkan clip space (y down, depth 0..1)
    glm::mat4 model{1.0f};           // object -> world
    ShLighting lighting;             // 1..8 bands; uploaded by record() (vkCmdUpdateBuffer)
    // Reflectance rho / pi of a white base colour (docs/rendering.md); the mesh's base colour multiplies
    // it (scene_defaults.h albedo_for: white for a glTF model, whose materials carry its colours).
    glm::vec3 albedo = default_albedo();
    uint32_t shells = 16;    // n; 0 draws the skin alone
    float fur_length = 0.1f; // object-space offset of the outermost shell
    glm::vec2 tiling{1.0f};  // fur tiles per unit of uv
    ShellShading shading = ShellShading::prt;
    // The default is on the measured fronts of time against error (docs/accuracy.md "f. Per-fragment
    // evaluation", docs/rendering.md "Measured"): the table for bands 2 and up, band 1 evaluated.
    ShellEvaluation evaluation = ShellEvaluation::table;
    // Under ShellEvaluation::table, bands 1 .. table_from-1 are still evaluated (band, not fetched).
    uint32_t table_from = 2;
    // The default, medium, is the one measured closest to the reference renderer (docs/accuracy.md).
    ShellOpacity opacity = ShellOpacity::medium;
    // Fins at the silhouette edges (docs/rendering.md "Fins"), drawn before each draw's shells with the
    // shells' shading and opacity rule; not with ShellShading::floor (the floor is the shells' alone) or
    // without shells. On: measured closer to the reference on the torus and the sphere, the same on the
    // plane, for about 4% of the paper's frame, before the far crossings; with them 0.05 and 0.01 dB farther
    // (docs/accuracy.md "Three meshes at 1024 x 768", docs/rendering.md "Fins").
    bool fins = true;
    // Under a medium opacity, each shell reads the fur (density, lobes, tint, hair direction) where the view
    // ray's light through its slab comes from instead of at the shell point, the top of the slab
    // (docs/rendering.md "Parallax"). Off by default: at 1024 x 768 it measured closer to the reference per
    // covered pixel on the plane and the sphere and farther on the torus, whose silhouette band it costs 2.4
    // dB (docs/accuracy.md "Three meshes at 1024 x 768"). The fins and the skin are unchanged. Only without
    // `slab_march`, which reads the fur where its own taps' light comes from.
    bool parallax = false;
    // Under a medium opacity, each shell's column is the fur's density averaged along the view ray's path
    // through its slab (up to shader::SHELL_SLAB_MAX_TAPS bilinear fetches, one per texel the path crosses)
    // instead of the density at the shell point alone, and the shell reads the rest of the fur (lobes,
    // tint, hair direction) where the taps' emission is centred, which replaces `parallax` (docs/rendering.md
    // "Slab march"). Shells inside one level only: the shell LOD's slabs over several levels read their
    // levels at the shell point, and the fins and the skin are unchanged. On: at 1024 x 768 about 1 dB
    // closer to the reference per covered pixel on the plane, the sphere and the torus, for about a fifth
    // of the paper's shell pass on lavapipe (docs/accuracy.md "The slab march").
    bool slab_march = true;
    Highlight highlight;
    // Directional lights that are part of `lighting` (each a delta of integral pi E, as directional_light
    // projects it with LightNormalization::exact) and that the skin, the shells and the fins shade per
    // fragment instead (docs/rendering.md "Direct lights", shaders/common/direct_light.h): their SH is taken
    // out of the lighting, and each adds albedo pi E f(w), f the voxel's transfer refitted over the
    // directions a light can arrive from, where the SH product would read the truncated transfer T~(w) at
    // one point. At most direct_max_lights (directions finite and non-zero, radiance finite and >= 0);
    // empty: the paper's SH lighting alone. Under ShellShading::prt only.
    std::vector<DirectionalSource> direct_lights;
    // The direct lights read the fur's direct-light map (the bake's transfer.direct_map: the transmittance
    // towards a grid of directions per voxel, interpolated between them) where the fur has one, instead
    // of the SH transfer refitted (docs/rendering.md "Direct-light map"). A fur without a map ignores it.
    bool direct_map = true;
    // On a mesh with an open boundary (MeshGpu::open_edges), the direct lights (and the highlight's lights'
    // shadow) enter the fur through the boundary's side where their ray from the fragment leaves there
    // below the fur's top: the transmittance towards the light, map, refit or SH transfer, taken over the
    // part of the fur's column the ray crosses before it leaves (docs/rendering.md "Open edges"). Off: as if
    // the fur went on past the edges, as the tiled bake assumes. A closed mesh ignores it.
    bool open_edges = true;
    // Under the medium opacity (ShellOpacity::medium), the shells' back faces are drawn too, before the front
    // faces and outer to inner, each standing for the view ray's crossing of its slab on the way out of the
    // fur (docs/rendering.md "Far crossings"): where a ray passes through the fur without meeting the skin
    // (the fringe beyond a silhouette, the rim of a hole) its way out is fur as much as its way in. Off (the
    // default): the front faces alone, which count the way in and the deepest slab's climb out. On, the
    // fringe's optical depth is the medium's (62% of it off) and the sphere and the torus read 0.33 and
    // 0.10 dB closer to the reference, for +20% of the paper's shell pass and +34% of the Fox's on lavapipe
    // (docs/accuracy.md "Far crossings"): not the default's trade there.
    bool far_crossings = false;
};

// Whether a record of `frame` draws the shells' far crossings (Frame::far_crossings under the medium opacity,
// with shells): what `pelt render --timings` reports as "far_crossings".
inline bool far_crossings_drawn(const Frame& frame) {
    return frame.far_crossings && frame.shells > 0 && frame.opacity == ShellOpacity::medium;
}

// The most lights Frame::direct_lights takes (shaders/common/direct_light.h DIRECT_MAX_LIGHTS).
inline constexpr size_t direct_max_lights = 4;

// What band_table.comp writes for `lighting` truncated to `bands` (its CPU twin, in float): layer-major,
// SHELL_TABLE_SIZE x SHELL_TABLE_SIZE texels (row-major) per band l = 1 .. bands-1, each (sum_m Y_lm(d)
// L_lm, 0) at the texel's direction d (shaders/common/shell_interface.h). Throws pelt::Error for bands
// outside 2 .. 8.
std::vector<glm::vec4> band_table_cpu(const ShLighting& lighting, uint32_t bands);

// The fins the last ShellRenderer::record with fins drew over each of the mesh's draws (MeshGpu::draws'
// order; the selection pass's counts, read back after a barrier; for tools and tests). Waits for the
// queue; the record's command buffer must have completed.
std::vector<uint32_t> fins_drawn(const gpu::Context& ctx, const MeshGpu& mesh);

// Optional GPU timing of record()'s two passes. With either timer set, record() splits its rendering in
// two (the skin, then the shells loading the skin's attachments) and brackets each with the timer's
// timestamps: a binning rasterizer such as lavapipe runs a whole rendering scope at once, so timestamps
// inside one scope would not separate the passes. Collect the timers after the submission completes.
struct PassTimers {
    gpu::GpuTimer* skin = nullptr;
    gpu::GpuTimer* shells = nullptr;
    // Brackets the lighting's work before the rendering: the band table's rebuild when the lighting
    // changed, nothing otherwise (an interval of about 0): what rebuilding only on a change saves.
    gpu::GpuTimer* lighting = nullptr;
    // Count the skin's and the shells' work (gpu::PassCounters) over the same two scopes.
    gpu::PassCounters* skin_counts = nullptr;
    gpu::PassCounters* shell_counts = nullptr;
};

class ShellRenderer {
public:
    // color_format: VK_FORMAT_R8G8B8A8_UNORM or VK_FORMAT_R16G16B16A16_SFLOAT; depth_format:
    // VK_FORMAT_D32_SFLOAT. Throws pelt::Error for another format. Pipelines are built on first use.
    // Move-only; the context must outlive it.
    ShellRenderer(const gpu::Context& ctx, VkFormat color_format, VkFormat depth_format);

    // Records, into `cmd` (outside any rendering): the upload of the frame's uniforms, then one
    // vkCmdBeginRendering into the target with the skin and, when frame.shells > 0, the shells, per draw
    // of the mesh (MeshGpu::draws: the skin of every draw, then the shells of those with fur). The fur's
    // textures must be in SHADER_READ_ONLY_OPTIMAL (as FurAsset leaves them). Successive records into
    // one command buffer (or into command buffers submitted in order) are ordered by barriers on the
    // renderer's uniform buffer; the buffers must outlive the command buffer's execution.
    void record(VkCommandBuffer cmd, const DrawTarget& target, const MeshGpu& mesh, const FurAsset& fur,
                const Frame& frame, const PassTimers& timers = {});

    VkFormat color_format() const { return color_format_; }
    // The band table (for tests and tools): RGBA32F, SHELL_TABLE_SIZE^2 texels per layer, layer l - 1 for
    // band l, in GENERAL layout; holds the lighting of the last record() that used it.
    gpu::Image& band_table() { return band_table_; }
    VkFormat depth_format() const { return depth_format_; }

private:
    // The specialization constants of one shell pipeline (shaders/common/shell_interface.h SHELL_SPEC_*).
    struct PipelineKey {
        int pass;
        int axes;
        int bands;
        int evaluation;
        int table_from;
        int opacity;
        bool two_sided;          // the skin's back faces drawn (a double-sided material)
        int textured;            // SHELL_SPEC_TEXTURED: a draw of the mesh has a base colour texture
        int tinted;              // SHELL_SPEC_TINTED: the fur has a baked tint
        bool fin = false;        // SHELL_SPEC_FIN: the fins' pipeline (shaders/render/fin.vert)
        int highlight = 0;       // SHELL_SPEC_HIGHLIGHT: the shells and fins add the fibres' highlight
        int one_level_slabs = 0; // SHELL_SPEC_ONE_LEVEL_SLABS: every shell's slab inside one level
        int direct = 0;          // SHELL_SPEC_DIRECT: the frame's direct lights shaded per fragment
        int parallax = 0;        // SHELL_SPEC_PARALLAX: the shells read the fur where their light comes from
        int slab_march = 0;      // SHELL_SPEC_SLAB_MARCH: the shells' column averaged along their slab's path
        int bends = 1;           // SHELL_SPEC_BENDS: the fur's bends blended by the fragment's curvature
        int open_edges = 0;      // SHELL_SPEC_OPEN_EDGES: the direct lights enter through the open edges
        int far_side = 0;        // SHELL_SPEC_FAR_SIDE: the shells' back faces (Frame::far_crossings)
        auto operator<=>(const PipelineKey&) const = default;
    };
    VkPipeline pipeline(const PipelineKey& key);
    // Records the band table's rebuild when `frame` needs the table and `lighting` (what the SH product
    // shades: the frame's, less its direct lights) differs from the table's (after the uniform upload,
    // before rendering).
    void record_band_table(VkCommandBuffer cmd, const Frame& frame, const ShLighting& lighting,
                           uint32_t bands);
    // The fins' selection pass over every furry draw's edges (fin_select.comp), ordered after the previous
    // record's fin draws and before this one's.
    void record_fin_selection(VkCommandBuffer cmd, const MeshGpu& mesh, const Frame& frame);
    // The uniform block's update with `lighting` as the SH lighting, ordered after the previous record's
    // reads and before this one's.
    void record_uniforms(VkCommandBuffer cmd, const Frame& frame, const ShLighting& lighting,
                         const FurAsset& fur);
    struct SkinPipelines {
        VkPipeline one_sided;
        VkPipeline two_sided; // null when no draw is double-sided
    };
    // The skin, then per draw its fins, its shells and their far side (in two rendering scopes when timed).
    struct ShellPipelines {
        VkPipeline shells;   // null without shells
        VkPipeline fins;     // null without fins
        VkPipeline far_side; // null without the far crossings
    };
    void record_passes(VkCommandBuffer cmd, const DrawTarget& target, const MeshGpu& mesh,
                       const FurAsset& fur, const Frame& frame, const SkinPipelines& skin,
                       const ShellPipelines& shells, const PassTimers& timers);

    const gpu::Context* ctx_;
    VkFormat color_format_;
    VkFormat depth_format_;
    gpu::PipelineLayout layout_;
    std::map<PipelineKey, gpu::Owned<VkPipeline>> pipelines_;
    // The environment highlight's kernel table (highlight_kernel at c = j / HIGHLIGHT_KERNEL_STEPS) and the
    // exponent it was computed for (0: none yet), recomputed only when the exponent changes.
    float kernel_exponent_ = 0.0f;
    std::array<std::array<float, 8>, 33> kernel_{};
    gpu::Buffer frame_buffer_; // ShellFrame (uniform)
    // The band table (shaders/common/shell_interface.h), in GENERAL layout from construction on, its
    // compute pipelines by band count, and the lighting it holds (bands 0: never built).
    gpu::Image band_table_;
    gpu::Sampler table_sampler_;
    gpu::PipelineLayout table_layout_;
    std::map<int, gpu::Owned<VkPipeline>> table_pipelines_;
    ShLighting table_lighting_;
    std::optional<gpu::ComputePipeline> fin_select_; // shaders/render/fin_select.comp
};

} // namespace pelt::engine
