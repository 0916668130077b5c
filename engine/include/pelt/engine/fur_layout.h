#pragma once

// Where the fur goes on a mesh: its length along the normal and its tiling over the uv, by default and as
// the shells' anisotropy (docs/rendering.md "Fur layout").

#include <optional>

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

// The bake's transfer.curvature for fur `fur_length` long on `mesh` (docs/bake.md "Curvature"):
// fur_length times the mesh's mean curvature (mean_curvature), the convex bend of a sphere of the mesh's
// mean radius of curvature; 0 (the flat slab) for a mesh that is flat or concave on average, and at most 1
// (fur as long as the radius), the range transfer.curvature takes.
float default_curvature(const Mesh& mesh, float fur_length);

// The fur `pelt render`, the viewer and pelt-bench bake for `mesh` when none is given: bake::default_config()
// with transfer.curvature = default_curvature(mesh, L), L the fur length it is drawn with (`fur_length`, or
// default_fur_layout's for the default volume).
bake::BakeConfig default_fur_config(const Mesh& mesh, std::optional<float> fur_length = std::nullopt);

// ShellPush::anisotropy: the fur volume's rate of volume units per world unit along u and v (tile * tiling
// / uv_scale) over the rate along the normal (height / fur_length); 1 along a direction with uv_scale 0 or
// a non-finite rate. A mesh's uv_scale is a mean (a sphere's u shrinks towards its poles), so the ratio is
// exact on uniformly parameterised meshes (the plane) and a mean elsewhere.
glm::vec2 fur_anisotropy(glm::vec2 uv_scale, glm::vec2 tiling, float fur_length, float tile, float height);

} // namespace pelt::engine
