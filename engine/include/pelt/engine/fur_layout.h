#pragma once

// Where the fur goes on a mesh: its length along the normal and its tiling over the uv, by default and as
// the shells' anisotropy (docs/rendering.md "Fur layout").

#include <optional>
#include <span>
#include <vector>

#include <glm/vec2.hpp>

#include "pelt/bake/config.h"
#include "pelt/engine/mesh.h"

namespace pelt::engine {

// Where the fur goes on a mesh by default.
struct FurLayout {
    float fur_length = 0.0f; // Frame::fur_length
    glm::vec2 tiling{1.0f};  // Frame::tiling
};

// The default layout for `mesh` and a fur baked `tile` wide and `height` tall (bake config volume.tile,
// volume.height): fur_length = 5% of the radius of the sphere around its bounding box (0.101 on the built-in
// torus), and tiling such that one tile spans fur_length * tile / height in world units along u and v
// (uv_scale), so the baked hairs keep their proportions, rounded to whole tiles (at least 1) so the fur
// meets itself across a closed mesh's uv seam (34 x 12 on the built-in torus). Tiling 1 along a
// direction whose uv scale is 0. Throws pelt::Error for an empty mesh or a non-positive
// tile or height.
FurLayout default_fur_layout(const Mesh& mesh, float tile, float height);

// The default fur length: 5% of the radius of the sphere around the mesh's bounding box (FurLayout's
// fur_length; 0 for a mesh without positions).
float default_fur_length(const Mesh& mesh);

// The mean curvature per vertex that the fur's bends are blended by (ShellSurface::curvature, what
// default_bend_curvatures chooses the bends from): vertex_mean_curvatures at the scale of the mesh's default
// fur length, the neighbourhood whose shape the fur's light sees (docs/rendering.md "Bends").
std::vector<float> fur_vertex_curvatures(const Mesh& mesh);

// The bake's transfer.curvature for fur `fur_length` long on `mesh` (docs/bake.md "Curvature"):
// fur_length times the mesh's mean curvature (mean_curvature), the convex bend of a sphere of the mesh's
// mean radius of curvature; 0 (the flat slab) for a mesh that is flat or concave on average, and at most 1
// (fur as long as the radius), the range transfer.curvature takes.
float default_curvature(const Mesh& mesh, float fur_length);

// The fur of one bend for `mesh` (default_fur_bends bakes it once per bend): bake::default_config()
// with transfer.curvature = default_curvature(mesh, L), L the fur length it is drawn with (`fur_length`, or
// default_fur_layout's for the default volume).
bake::BakeConfig default_fur_config(const Mesh& mesh, std::optional<float> fur_length = std::nullopt);

// The share of the furry area each end of the bends' range leaves out (default_bend_curvatures): the
// range is robust to a few vertices of extreme curvature (a character's claws, creases).
inline constexpr double default_bend_tail = 0.01;
// The least spread of curvatures, relative to the range's top, worth a second bend: a bend 25% off the
// surface's reads 0.47 dB below the exact one on the built-in sphere (docs/accuracy.md "The bent bake's
// curvature, swept"), so a fur whose curvatures lie within +-12.5% of one bend loses about (1/2)^2 of that,
// 0.12 dB, with the one; a second bend would double the bake, the fur's memory and its lobes' fetches.
inline constexpr float default_bend_spread = 0.25f;
// The widest ratio k1 / k0 of two bends whose blend, linear in k, follows the transfer between them: on
// the built-in sphere (k = 0.0867) bends at 0.5 and 1.5 times its k (ratio 3) read 32.96 dB against the
// exact bend's 32.97, and on the torus two bends 3.8 apart read what seven do to 0.01 dB; bends at 0 and
// 2 k lose 0.60 dB, at 0 and 0.5 2.39 dB (docs/accuracy.md "Bends").
inline constexpr float default_bend_ratio = 4.0f;

// The curvatures (transfer.curvature, ascending) to bake the fur `fur_length` long on `mesh` at, for the
// shell renderer's blend of bends (docs/rendering.md "Bends"): per vertex k = groomed length times the
// mean curvature there (fur_vertex_curvatures), weighted by the vertex's share of the area (a third of
// its faces'), ungroomed vertices left out; the range from the default_bend_tail quantile to the 1 -
// default_bend_tail one, each end clamped to [0, 1] (the bake bends convexly only: a concave part takes
// the flat slab). A range wider than default_bend_ratio (a character's, whose fur is long beside its thin
// limbs and whose creases are concave) is narrowed to that ratio about the median, k_med / 2 .. 2 k_med
// (the renderer takes the nearer bend beyond them), or kept to one bend where the median is not convex.
// Two bends, the range's ends, when they differ by more than default_bend_spread of the top; otherwise
// one, default_curvature (the built-in sphere, the plane). `vertex_curvatures`, when given, is
// fur_vertex_curvatures(mesh) computed once by the caller (a host cost that grows with the vertices and
// their neighbours, 2 s at 300 000), which MeshGpu can take too; empty: computed here. Throws pelt::Error
// when it is given with another length than the mesh's vertices.
std::vector<float> default_bend_curvatures(const Mesh& mesh, float fur_length,
                                           std::span<const float> vertex_curvatures = {});

// default_fur_config once per curvature of default_bend_curvatures (the fur length as default_fur_config
// takes it): what `pelt render`, the viewer and pelt-bench bake for `mesh` when no fur is given, and load
// as one engine::FurAsset.
std::vector<bake::BakeConfig> default_fur_bends(const Mesh& mesh,
                                                std::optional<float> fur_length = std::nullopt,
                                                std::span<const float> vertex_curvatures = {});

// ShellPush::anisotropy: the fur volume's rate of volume units per world unit along u and v (tile * tiling
// / uv_scale) over the rate along the normal (height / fur_length); 1 along a direction with uv_scale 0 or
// a non-finite rate. A mesh's uv_scale is a mean (a sphere's u shrinks towards its poles), so the ratio is
// exact on uniformly parameterised meshes (the plane) and a mean elsewhere.
glm::vec2 fur_anisotropy(glm::vec2 uv_scale, glm::vec2 tiling, float fur_length, float tile, float height);

} // namespace pelt::engine
