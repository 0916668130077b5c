#pragma once

// Meshes for the shell renderer (docs/meshes.md): glTF loading with generated normals and tangents where
// the file has none, and built-in parametric surfaces whose UVs tile the fur volume. The tangent frame
// is docs/conventions.md "Frames and units": T = dp/du, B = dp/dv orthonormalised, N = normal.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace pelt::engine {

// How many joints may move one vertex: glTF's two influence sets, JOINTS_0/WEIGHTS_0 and JOINTS_1/WEIGHTS_1.
inline constexpr uint32_t kMaxInfluences = 8;

enum class TextureWrap { repeat, clamp_to_edge, mirrored_repeat };
enum class TextureFilter { nearest, linear };

// A decoded image with its sampler. rgba holds sRGB-encoded 8-bit RGBA rows, top row first.
struct Texture {
    std::string name;
    uint32_t width = 0;
    uint32_t height = 0;
    std::vector<uint8_t> rgba;
    TextureWrap wrap_u = TextureWrap::repeat;
    TextureWrap wrap_v = TextureWrap::repeat;
    TextureFilter magnify = TextureFilter::linear;
    TextureFilter minify = TextureFilter::linear;
    bool mipmaps = true; // minification between mip levels (glTF's *_MIPMAP_* filters, or none given)
};

enum class AlphaMode { opaque, mask, blend };

// A glTF material as far as fur uses it (docs/characters.md "Colour"). The base colour factor and the
// vertex colours are folded into Mesh::colors, the texture transform into Mesh::color_uvs; what is left
// is per draw.
struct Material {
    std::string name;
    int32_t base_color_texture = -1; // index into Mesh::textures, -1: none
    AlphaMode alpha_mode = AlphaMode::opaque;
    float alpha_cutoff = 0.5f; // mask: base colour alpha below it cuts (no skin, no fur)
    bool double_sided = false; // the skin is drawn from both sides
};

// A run of triangles drawn with one material: indices [first_index, first_index + index_count).
struct Submesh {
    std::string name;
    uint32_t first_index = 0;
    uint32_t index_count = 0;
    int32_t material = -1; // index into Mesh::materials, -1: white, opaque, one-sided
    bool fur = true;       // false: the skin only (a primitive without TEXCOORD_0)
};

// An indexed triangle list, counter-clockwise seen from the side the normal points to. All per-vertex
// arrays have the same length, except the optional ones, which are empty or of that length.
// tangents[i].xyz is unit and orthogonal to normals[i]; tangents[i].w = +-1 is the handedness, such that
// bitangent = w * cross(normal, tangent.xyz) points along +v.
struct Mesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    std::vector<glm::vec4> tangents;
    std::vector<glm::vec2> uvs; // the fur's coordinates (TEXCOORD_0)
    std::vector<uint32_t> indices;
    // Optional: the linear RGBA base colour (material factor times COLOR_0), empty: white.
    std::vector<glm::vec4> colors;
    // Optional: the base colour texture's coordinates (its texCoord set, KHR_texture_transform applied),
    // empty: uvs.
    std::vector<glm::vec2> color_uvs;
    // Optional: (length scale, density scale) of the fur, each in [0, 1] (pelt/engine/groom.h), empty:
    // (1, 1). The shells are not drawn over triangles whose three vertices have length 0.
    std::vector<glm::vec2> groom;
    // Optional (skinned bind meshes, pelt/engine/model.h): palette indices and weights summing to 1.
    std::vector<std::array<uint32_t, kMaxInfluences>> joints;
    std::vector<std::array<float, kMaxInfluences>> weights;
    // Empty: one submesh of every index, no material.
    std::vector<Submesh> submeshes;
    std::vector<Material> materials;
    std::vector<Texture> textures;
};

// Reads a .gltf or .glb in its rest pose: every TRIANGLES primitive of every node of the default scene
// (scene 0 when none is marked), skinned or moved by the node transforms into world space and merged into
// one mesh (load_model and skin_cpu at rest_pose, pelt/engine/model.h). glTF's +y up becomes Pelt's +z
// up: (x, y, z) -> (x, -z, y), a rotation, applied above the scene's root nodes. POSITION is required;
// NORMAL and TANGENT are generated when absent (docs/meshes.md "Loading"). Throws pelt::Error naming the
// file and the mesh, primitive or accessor at fault.
Mesh load_gltf(const std::filesystem::path& path);

// The world length of one unit of u and of v: |dp/du| and |dp/dv| of each triangle's linear map from uv to
// position, averaged with the triangles' areas as weights (0 when the mesh has no triangle with a
// non-degenerate uv map). Used to tile the fur in square world-space tiles (default_fur_layout).
glm::vec2 uv_scale(const Mesh& mesh);

// The mean curvature H = (k1 + k2) / 2 averaged over the mesh's area (1 / R on a sphere, 1 / (2 r) on a
// torus of tube radius r; positive where convex, as seen from the side the normals point to): the
// discrete integral of H, half the sum over interior edges of length times signed dihedral angle (the
// angle between the two faces' normals, positive where the edge is convex), over the total area. Vertices
// within 1e-5 of the bounding box's diagonal of each other count as one (uv seams duplicate them); boundary
// and non-manifold edges add nothing. 0 for a mesh without triangles (docs/meshes.md "Curvature").
float mean_curvature(const Mesh& mesh);
// The mean curvature at each vertex (the same sign and welding): the discrete integral of H about the
// vertex, half of each interior edge's l beta / 2 at each of its ends, over a third of the area of the faces
// around it (its barycentric area), so that the vertices' values weighted by those areas average to
// mean_curvature. With `radius` > 0 the ratio of those integrals and areas summed over the welded vertices
// within `radius` of the vertex (Euclidean): the curvature at that scale, which on a coarse mesh spreads a
// sharp crease's H over its neighbourhood instead of its one row of vertices (docs/meshes.md "Curvature").
// A vertex on a boundary sees only its interior edges (an open cylinder's rim reads about half its
// curvature); one without a face of non-zero area (and none within the radius) reads 0. A radius below
// 2^-40 of the bounds' diagonal leaves each vertex its own value. Throws pelt::Error for a negative or
// non-finite radius.
std::vector<float> vertex_mean_curvatures(const Mesh& mesh, float radius = 0.0f);

// The mesh's open boundary, where the fur's volume ends and a light can enter it from the side
// (docs/rendering.md "Open edges"). A boundary edge is one face's alone among the welded vertices
// (welded_vertices; faces of zero area do not count); consecutive boundary edges on one straight line (their
// walls, the planes through them along the surface, equal within the welding's step) make one wall, a
// straight side of the boundary. Each vertex names two walls: its nearest, and the nearest other one, so
// that the fragments of a triangle by a corner see both sides. They are found by propagation from the
// boundary along the mesh's edges (a vertex takes a neighbour's walls where they are nearer than its own,
// by the distance to the wall's segment), so that a vertex reaches only the boundary of its own connected
// part.
inline constexpr uint32_t kNoWall = 0xffffffffu;
struct OpenEdges {
    // Each wall's two ends (indices into the mesh's vertices) in its faces' order, counter-clockwise about
    // their normal n, so that (b - a) x n points away from the faces.
    std::vector<std::array<uint32_t, 2>> walls;
    // Per vertex: its nearest wall and the nearest other one (indices into `walls`), kNoWall where none is
    // reached. Empty, like `walls`, for a mesh without boundary edges (closed, or without faces).
    std::vector<std::array<uint32_t, 2>> nearest;
    // Per vertex: its distance to its nearest wall's segment (FLT_MAX where none is reached).
    std::vector<float> distance;
};
OpenEdges open_edges(const Mesh& mesh);

// The welded position of each vertex: vertices within 1e-5 of the bounding box's diagonal of each other
// (positions quantised to that step) get one id, ids numbered 0 .. count - 1 in order of first appearance;
// what mean_curvature and fin_edges (pelt/engine/fins.h) see as one point where uv seams duplicate it.
// Empty for a mesh without positions.
std::vector<uint32_t> welded_vertices(const Mesh& mesh);

// Smooth area-weighted vertex normals from positions and indices; vertices at bitwise equal positions
// share one normal, so shells extruded along it do not crack at the edges of unindexed meshes.
void generate_normals(Mesh& mesh);

// Tangents from the UV parameterisation (per-triangle dp/du, dp/dv accumulated per vertex, Gram-Schmidt
// against the normal, handedness from dp/dv). Needs normals and uvs.
void generate_tangents(Mesh& mesh);

// The xy plane centred on the origin, `size` wide, normal +z, uv = position.xy / size + 0.5,
// subdivisions x subdivisions quads.
Mesh make_plane(float size = 2.0f, uint32_t subdivisions = 8);

// A UV sphere centred on the origin: u = azimuth / 2 pi from +x towards +y (segments columns, the seam
// duplicated at u = 0 and 1), v = 0 at the south pole (-z) to 1 at the north pole (rings rows).
Mesh make_sphere(float radius = 1.0f, uint32_t segments = 64, uint32_t rings = 32);

// A torus around the z axis: u runs once around the major circle (from +x towards +y), v once around the
// tube (starting at the outer equator, going up first), each 0..1; minor_radius < major_radius.
Mesh make_torus(float major_radius = 1.0f, float minor_radius = 0.4f, uint32_t segments = 96,
                uint32_t sides = 48);

// The largest detail of make_builtin: the torus's 96 x 48 grid times its square in vertices, six indices a
// quad, stays well inside the 32-bit index range.
inline constexpr uint32_t max_builtin_detail = 64;

// "plane", "sphere" or "torus" with the defaults above, their subdivisions (segments, rings, sides) times
// `detail` (1 .. max_builtin_detail; the same surface, finer facets: docs/meshes.md "Built-in meshes");
// anything else throws pelt::Error listing them, as does a detail outside that range.
Mesh make_builtin(std::string_view name, uint32_t detail = 1);

// The object-space bounding box of a mesh's positions. Throws pelt::Error for a mesh without positions.
struct Bounds {
    glm::vec3 min{0.0f};
    glm::vec3 max{0.0f};
};
Bounds mesh_bounds(const Mesh& mesh);

} // namespace pelt::engine
