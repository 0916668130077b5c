// The GPU interface of the shell renderer (shaders/render/shell.vert, shell.frag,
// engine/src/shell_renderer.cpp): the vertex layout, the per-frame uniform block and the push
// constants. The uniform block is all mat4/vec4, so std140 and C++ agree without padding traps (the C++
// side static_asserts the layout in shaders/common/cxx.h).
#ifndef PELT_SHELL_INTERFACE_H
#define PELT_SHELL_INTERFACE_H

#include "direct_light.h"
#include "highlight.h"
#include "sh.h"
#include "skinning.h"

// Specialization constants of both shell shaders (and BANDS of band_table.comp).
PELT_CONST int SHELL_SPEC_PASS = 0;       // constant_id 0: SHELL_PASS_*
PELT_CONST int SHELL_SPEC_AXES = 1;       // constant_id 1: SHELL_AXES_*
PELT_CONST int SHELL_SPEC_BANDS = 2;      // constant_id 2: the fur's bands, 1 .. SH_MAX_BANDS
PELT_CONST int SHELL_SPEC_EVAL = 3;       // constant_id 3: SHELL_EVAL_*
PELT_CONST int SHELL_SPEC_TABLE_FROM = 4; // constant_id 4: under SHELL_EVAL_TABLE, the first band fetched
PELT_CONST int SHELL_SPEC_OPACITY = 5;    // constant_id 5: SHELL_OPACITY_*
// constant_id 6: 1 when a draw of the mesh has a base colour texture (0: the vertex colour alone, no fetch)
PELT_CONST int SHELL_SPEC_TEXTURED = 6;
// constant_id 7: 1 when the fur has a baked tint (0: neutral, no fetch)
PELT_CONST int SHELL_SPEC_TINTED = 7;
// constant_id 8: 1 for the fins' pipeline (shaders/render/fin.vert; the fragments' level and opacity are
// the fin's, shaders/common/fin_interface.h), 0 for the skin's and the shells'
PELT_CONST int SHELL_SPEC_FIN = 8;
// constant_id 9: 1 when the shells and fins add the fibres' highlight from the lights
// (shaders/common/highlight.h; 0: none, no fetch of the hair direction, no math), 2 from the lights and
// the rest of the lighting (engine::Highlight::environment)
PELT_CONST int SHELL_SPEC_HIGHLIGHT = 9;
// constant_id 10: 1 when every shell's slab lies inside one fur level (shell_slabs_in_one_level: n a
// multiple of Z), so the shader has no code for a slab over several levels; 0: it sums the levels a slab
// overlaps (the shell LOD's fewer shells). A branch costs lavapipe both of its sides.
PELT_CONST int SHELL_SPEC_ONE_LEVEL_SLABS = 10;
// constant_id 11: SHELL_DIRECT_FIT when the frame's directional lights are shaded per fragment through the
// transfer's fit where they can arrive (shaders/common/direct_light.h, engine::Frame::direct_lights),
// SHELL_DIRECT_MAP when through the fur's direct-light map (engine::Frame::direct_map), 0: they are part of
// the SH lighting only
PELT_CONST int SHELL_SPEC_DIRECT = 11;
PELT_CONST int SHELL_DIRECT_FIT = 1; // the SH transfer refitted (direct_light.h transfer_fit_toward)
PELT_CONST int SHELL_DIRECT_MAP = 2; // the fur's direct-light map (direct_light.h direct_map_texel)
// constant_id 12: 1 when the shells under a medium opacity sample the fur where the view ray's light through
// their slab comes from (shell_parallax_shift, engine::Frame::parallax), 0: at the shell point
PELT_CONST int SHELL_SPEC_PARALLAX = 12;
// constant_id 13: 1 when the shells under a medium opacity take their slab's optical depth from the density
// averaged along the view ray's path through the slab (shell_slab_taps, engine::Frame::slab_march), 0: from
// the density at the shell point alone
PELT_CONST int SHELL_SPEC_SLAB_MARCH = 13;
// constant_id 14: the fur's bends drawn, 1 or 2 (engine::FurAsset's bends, docs/rendering.md "Bends"): with
// 2 the radiance of both blended by fur_bend_weight at the fragment's curvature.
PELT_CONST int SHELL_SPEC_BENDS = 14;
// constant_id 15: 1 when the direct lights enter the fur through the mesh's open edges (engine::Frame::
// open_edges on a mesh with a boundary, docs/rendering.md "Open edges"), 0: as if the fur went on past them.
PELT_CONST int SHELL_SPEC_OPEN_EDGES = 15;
// constant_id 16: 1 for the shells' far side (engine::Frame::far_crossings, docs/rendering.md "Far
// crossings"): their back faces, drawn outer to inner, each standing for the view ray's crossing of its slab
// on the way out of the fur (shell_far_crossing); 0: the front faces, the way in.
PELT_CONST int SHELL_SPEC_FAR_SIDE = 16;
PELT_CONST int SHELL_PASS_SKIN = 0; // the opaque mesh, PRT-shaded with level 0
PELT_CONST int SHELL_PASS_PRT = 1;  // blended shells, PRT-shaded
PELT_CONST int SHELL_PASS_FILL = 2; // blended shells, density only: the opacity without the lighting
// The floor (docs/rendering.md "Floor"): blended shells, the same geometry, depth test and blending, with a
// constant colour (shaders/render/shell_floor.frag): what the device costs per shell fragment before any
// shading, to state every variant's cost as a ratio to it.
PELT_CONST int SHELL_PASS_FLOOR = 3;
// The floor's premultiplied colour: a quarter-opaque grey.
PELT_CONST float SHELL_FLOOR_ALPHA = 0.25f;
PELT_CONST int SHELL_AXES_UNIT = 0; // axes texture holds xyz unit vectors
PELT_CONST int SHELL_AXES_OCT = 1;  // axes texture holds two octahedral axes per texel (oct_decode)
// How a fragment evaluates band l of the lighting along its lobe's axis (docs/rendering.md "Per-fragment
// cost"): all bands' basis functions and keep band l's; band l's 2l + 1 functions only (shade_prt); or a
// bilinear fetch from the band table, band l of the lighting tabulated over the sphere in an octahedral
// map rebuilt when the lighting changes.
PELT_CONST int SHELL_EVAL_FULL = 0;
PELT_CONST int SHELL_EVAL_BAND = 1;
PELT_CONST int SHELL_EVAL_TABLE = 2;
// A shell's alpha (docs/rendering.md "Shell opacity"): the medium's, 1 - exp(-optical depth of the view
// ray's path through the slab the shell stands for), or the paper's coverage, alpha = density whatever
// the view.
PELT_CONST int SHELL_OPACITY_MEDIUM = 0;
PELT_CONST int SHELL_OPACITY_COVERAGE = 1;
// The medium's through a flat slab whatever the shell's curvature (shell_path_ratio; SHELL_OPACITY_MEDIUM
// bends the slab as the shell is, shell_curved_path_ratio).
PELT_CONST int SHELL_OPACITY_MEDIUM_FLAT = 2;
// ShellPush::surface bits. BARE: a skin without fur above it (a primitive without fur coordinates), lit as
// an unoccluded diffuse surface. TWO_SIDED: the skin's back faces are drawn with the frame turned over.
PELT_CONST uint SHELL_SURFACE_BARE = 1u;
PELT_CONST uint SHELL_SURFACE_TWO_SIDED = 2u;
// The medium opacity's cap on the view path through one slab, in slab thicknesses: a shell seen within
// asin(1/64) = 0.9 degrees of edge-on (or with its interpolated normal turned past the view at a
// silhouette, where the path would be infinite or 0/0) counts 64 thicknesses. At the default fur (one
// slab's optical depth along the normal = density) a slab of density >= 0.07 is then opaque to within
// exp(-64 * 0.07) = 1.1%, so the cap changes only near-empty slabs seen edge-on.
PELT_CONST float SHELL_MAX_PATH_RATIO = 64.0f;
// shell_local_anisotropy's test for a finite stretch (GLSL and C++ share no isinf): no mesh's tile is 1e30
// times narrower or wider than the isotropic one, only a degenerate triangle's quotient (infinite) is.
PELT_CONST float SHELL_MAX_STRETCH = 1.0e30f;
// shell_view_curvature's test for two independent screen axes: det(G) > eps |dp/dx|^2 |dp/dy|^2, eps = 2^-20,
// about eight float roundings of the two products it subtracts (2^-23 each): below it the axes are
// parallel to rounding and the solve would return noise.
PELT_CONST float SHELL_DET_EPSILON = 9.5367431640625e-7f;
// shell_curved_path_ratio's flat limit, a curvature of 2^-40 per slab (a radius of 10^12 slab thicknesses):
// below it the bent and the flat paths agree to float precision (relative difference 1 / (2 R cos^2) <=
// 2^-40 * 64^2 / 2 = 2^-29 within the path cap), and R^2 cos^2 stays far below float's range.
PELT_CONST float SHELL_FLAT_CURVATURE = 9.094947017729282e-13f;

// The band table: SHELL_TABLE_SIZE^2 texels per band l = 1 .. bands-1 (layer l - 1), RGBA32F, texel (i, j)
// holding sum_m Y_lm(d) L_lm at d = oct_decode(band_table_oct(i, j)). Texel centres sit on the square's
// edges (e = -1 and +1 are texel centres), so bilinear lookups never need the octahedral border wrap.
PELT_CONST int SHELL_TABLE_SIZE = 64;
PELT_CONST int SHELL_TABLE_GROUP = 8; // band_table.comp's workgroup: 8 x 8 texels of one layer

// Texel index (i, j) of the band table -> its octahedral coordinate in [-1, 1]^2.
PELT_FN vec2 band_table_oct(vec2 texel, float size) {
    return texel * (2.0f / (size - 1.0f)) - vec2(1.0f);
}

// An octahedral coordinate -> the normalised texture coordinate whose bilinear sample interpolates the
// texels around it: texel centre i sits at (i + 0.5) / size.
PELT_FN vec2 band_table_uv(vec2 e, float size) {
    return (e * 0.5f + vec2(0.5f)) * ((size - 1.0f) / size) + vec2(0.5f / size);
}

// Two vertex streams. Binding 0, the geometry, is SkinVertex (shaders/common/skinning.h, 48 bytes: what
// the skinning pass writes): location 0 position (xyz), 1 normal (xyz), 2 tangent (xyz, w = handedness).
// Binding 1, the surface, never changes with the pose (64 bytes): location 3 the fur's uv, 4 the base
// colour texture's uv, 5 the linear RGBA base colour (material factor times COLOR_0), 6 the grooming
// scales (length, density), each in [0, 1] (engine::apply_groom), 7 the mesh's mean curvature at the
// vertex in object space (engine::fur_vertex_curvatures, of the rest pose for a skinned mesh), which the
// fur's bends are blended by (fur_bend_weight), 8 the vertex's nearest two walls of the mesh's open
// boundary (engine::OpenEdges::nearest, indices into MeshGpu::open_walls; SHELL_NO_WALL: none, and both on
// a closed mesh), 9 its distance to the nearest (engine::OpenEdges::distance, object space; 0 on a closed
// mesh), which the fragments interpolate to skip the walls where no ray reaches them.
struct ShellSurface {
    vec2 uv;
    vec2 color_uv;
    vec4 color;
    vec2 groom;
    float curvature;
    float wall_distance;
    uvec2 walls;
    uvec2 pad;
};
// No wall (engine::kNoWall).
PELT_CONST uint SHELL_NO_WALL = 0xffffffffu;

// Uniform block (binding 0), written by vkCmdUpdateBuffer in the command buffer before each draw.
struct ShellFrame {
    mat4 view_projection;         // world -> Vulkan clip space (y down, depth 0..1)
    mat4 model;                   // object -> world
    mat4 normal_matrix;           // inverse transpose of model's upper 3x3 (in a mat4)
    vec4 albedo;                  // rgb, w unused
    vec4 lighting[SH_MAX_COEFFS]; // RGB SH of the incident radiance, zero past its bands
    // The camera in world space, homogeneous: (position, 1) for a perspective view, (direction towards
    // the camera, 0) for an orthographic one; eye.xyz - eye.w * p points from p towards the camera.
    vec4 eye;
    // s_l of the fur's storage, l = 0 .. 7 in storage_scale[l / 4][l % 4] (engine::FurAsset::
    // coefficient_scales): a fetched g*_l (g*_0 included, the density not) is multiplied by s_l. 8-bit
    // storage holds g*_l / s_l; float storage has s_l = 1, an exact multiplication.
    vec4 storage_scale[SH_MAX_BANDS / 4];
    // eye in object space (the model's inverse applied to it): the fins' silhouettes are found there.
    vec4 eye_object;
    // The fibres' highlight (shaders/common/highlight.h, engine::Highlight): (strength, exponent, light
    // count, 0); per light i < count its unit direction towards the light in world space (w = 0) and its
    // radiance E (rgb, w = 0).
    vec4 highlight;
    vec4 highlight_direction[HIGHLIGHT_MAX_LIGHTS];
    vec4 highlight_radiance[HIGHLIGHT_MAX_LIGHTS];
    // With the environment's highlight (SHELL_SPEC_HIGHLIGHT 2): bands 0 .. HIGHLIGHT_ENVIRONMENT_BANDS - 1
    // of the RGB SH of the lighting less the highlight's lights (engine::Highlight::environment), and
    // k_l(c) of highlight.h for those bands (xyz) at c = j / HIGHLIGHT_KERNEL_STEPS.
    vec4 highlight_environment[HIGHLIGHT_ENVIRONMENT_BANDS * HIGHLIGHT_ENVIRONMENT_BANDS];
    vec4 highlight_kernel[HIGHLIGHT_KERNEL_STEPS + 1];
    // The directional lights shaded per fragment (SHELL_SPEC_DIRECT; engine::Frame::direct_lights, taken out
    // of `lighting` above): (count, the direct-light map's horizon z0, its size M, 0); per light i < count
    // its unit direction towards the light in world space (w = 0) and its power pi E (rgb, w = 0).
    vec4 direct;
    vec4 direct_direction[DIRECT_MAX_LIGHTS];
    vec4 direct_power[DIRECT_MAX_LIGHTS];
    // With two bends (SHELL_SPEC_BENDS 2): (k0, k1, the second bend's direct-light map horizon, 0), the
    // bends' transfer.curvature ascending, and the second bend's s_l as storage_scale holds the first's.
    vec4 bend;
    vec4 bend_storage_scale[SH_MAX_BANDS / 4];
};

// Push constants (both stages).
struct ShellPush {
    uint shells;      // n (the instance count of the shell draw)
    uint levels;      // Z, the fur's level count
    uint bands;       // L, the fur's bands
    float fur_length; // object-space length of the outermost shell's offset
    vec2 tiling;      // fur tiles per unit of uv
    // The fur volume's stretch along the tangent and the bitangent relative to the normal: volume units
    // per world unit along u and v over those along the normal (1, 1: the volume is isotropic in world
    // space; shell_medium_opacity), the mesh's mean (engine::fur_anisotropy). The fragments use their own
    // (shell_local_anisotropy) and fall back on this where the uv map is degenerate.
    vec2 anisotropy;
    float optical_height; // r * height: the fur's optical depth along the normal at density 1
    // Base colour alpha below it discards the fragment, skin and fur (alphaMode MASK); 0 cuts nothing.
    float alpha_cutoff;
    // Per draw (submesh): SHELL_SURFACE_* bits.
    uint surface;
    // fur_length * tile / height: the object-space width of a fur tile whose voxels keep the volume's
    // proportions (shell_local_anisotropy).
    float isotropic_tile;
    // The fin draw's range of the selection list starts here (shaders/render/fin.vert); 0 otherwise.
    uint fin_first_edge;
    uint pad0;
    uint pad1;
    uint pad2;
};

// The fur level shell i of n samples: k = min(Z - 1, floor((i + 0.5) / n * Z)), the level whose slab
// holds the shell's centre height (docs/rendering.md "Shell renderer").
PELT_FN uint shell_level(uint i, uint n, uint levels) {
    return min(levels - 1u, uint(floor((float(i) + 0.5f) / float(n) * float(levels))));
}

// The offset along the normal of shell i of n (instance i of the shell draw): (i + 1) / n of the fur length,
// times the vertex's groomed length scale (engine::apply_groom; 1 without a grooming map). shell.vert and
// shell_floor.vert place the shells with it, so the floor draws exactly the shells' geometry.
PELT_FN float shell_offset(uint i, uint n, float fur_length, float groom_length) {
    return float(i + 1u) / float(n) * fur_length * groom_length;
}

// The fur levels the slab of shell i of n overlaps, [i/n, (i+1)/n) of the fur height against level k's
// [k/Z, (k+1)/Z): k = shell_first_level .. shell_last_level, and the overlap as a fraction of the fur
// height, exact in integers: (min((i+1) Z, (k+1) n) - max(i Z, k n)) / (n Z).
PELT_FN uint shell_first_level(uint i, uint n, uint levels) {
    return (i * levels) / n;
}
PELT_FN uint shell_last_level(uint i, uint n, uint levels) {
    return ((i + 1u) * levels - 1u) / n;
}
PELT_FN float shell_level_overlap(uint k, uint i, uint n, uint levels) {
    const uint top = min((i + 1u) * levels, (k + 1u) * n);
    const uint bottom = max(i * levels, k * n);
    return top > bottom ? float(top - bottom) / (float(n) * float(levels)) : 0.0f;
}

// Whether every slab of n shells lies inside one of Z levels (shell_first_level == shell_last_level for
// every i): exactly when Z divides n. For n < Z every slab is longer than a level; otherwise the level
// boundary 1 / Z falls strictly inside a slab unless n / Z is a whole number.
PELT_FN bool shell_slabs_in_one_level(uint n, uint levels) {
    return n % levels == 0u;
}

// The medium opacity of a shell (SHELL_OPACITY_MEDIUM) whose slab holds the column `column` = sum over the
// levels it overlaps of density_k * overlap_k (shell_level_overlap: a fraction of the fur height; density
// / n for a slab inside one level), seen along `view` (towards the camera, any length > 0) in the tangent
// frame (t, b, n): the view ray's path through the slab is |A view| / |view.z| slab thicknesses, A =
// diag(anisotropy, 1), so its optical depth is column * optical_height times that ratio, the ratio capped
// at SHELL_MAX_PATH_RATIO. The n alphas along a ray then composite to 1 - exp(-optical_height * ratio *
// sum_k density_k / Z), the whole fur's opacity along the view, whatever n (the shell LOD's compensation:
// fewer shells, the same coverage).
PELT_FN float shell_path_ratio(vec3 view, vec2 anisotropy) {
    const float across = abs(view.z);
    const float path = length(vec3(anisotropy.x * view.x, anisotropy.y * view.y, view.z));
    return across * SHELL_MAX_PATH_RATIO > path ? path / across : SHELL_MAX_PATH_RATIO;
}
PELT_FN float shell_medium_opacity(float column, float optical_height, vec3 view, vec2 anisotropy) {
    return 1.0f - exp(-column * optical_height * shell_path_ratio(view, anisotropy));
}

// A vector t written as a dp/dx + b dp/dy in the shell point's screen derivatives, by least squares: (a, b),
// or (0, 0) where the two are parallel (det = 0 within the float rounding of its two products).
PELT_FN vec2 shell_screen_coefficients(vec3 dp_dx, vec3 dp_dy, vec3 t) {
    const float xx = dot(dp_dx, dp_dx);
    const float xy = dot(dp_dx, dp_dy);
    const float yy = dot(dp_dy, dp_dy);
    const float det = xx * yy - xy * xy;
    if (!(det > SHELL_DET_EPSILON * xx * yy)) {
        return vec2(0.0f);
    }
    const float rx = dot(dp_dx, t);
    const float ry = dot(dp_dy, t);
    return vec2((yy * rx - xy * ry) / det, (xx * ry - xy * rx) / det);
}

// The shell's normal curvature along the view's direction across the surface, from the screen
// derivatives of the shell point (dp/dx, dp/dy) and of its unit normal (dn/dx, dn/dy), n the unit normal and
// view towards the camera: the view's tangential part t = view - (view . n) n written as a dp/dx + b dp/dy
// (least squares), the curvature dn(t) . dp(t) / |dp(t)|^2 (positive where convex). 0 where that is not
// defined: screen axes whose derivatives are parallel (det = 0, within the float rounding of its two
// products) or a view along the normal (t = 0); comparisons of finite values only, so that no NaN has to
// survive a compiler's fast-math.
PELT_FN float shell_view_curvature(vec3 dp_dx, vec3 dp_dy, vec3 dn_dx, vec3 dn_dy, vec3 n, vec3 view) {
    const vec2 ab = shell_screen_coefficients(dp_dx, dp_dy, view - dot(view, n) * n);
    const vec3 dp = ab.x * dp_dx + ab.y * dp_dy;
    const vec3 dn = ab.x * dn_dx + ab.y * dn_dy;
    const float dp2 = dot(dp, dp);
    return dp2 > 0.0f ? dot(dn, dp) / dp2 : 0.0f;
}

// The path of a straight ray through a convex slab (docs/rendering.md "Curved slabs"), in slab
// thicknesses: the slab between the spheres of radius R and R - 1 about one centre, the ray crossing the
// outer one at cos(theta) = c on its way in. Where it meets the inner sphere it runs R c - sqrt((R - 1)^2 -
// R^2 (1 - c^2)) inside the slab on the way down; where it passes above the inner sphere it crosses the slab
// and climbs out again through the same outer sphere, the whole chord 2 R c (at most 2 sqrt(2 R - 1), a
// grazing crossing). The shell fragment where the ray enters counts that climb out, the same fur as the way
// down, one continuous chord (its back face, where the ray climbs out, draws nothing: shell_far_crossing). A
// ray that meets the inner sphere and still passes above the skin also crosses the slab again on the far
// side, behind the deeper slabs and lit there; that crossing is not counted here but at the shell's back
// face where the ray leaves the slab (engine::Frame::far_crossings; counted at the entering shell instead,
// in front of the slabs it lies behind, it measured 0.5 dB farther from the reference on the sphere and 3.2
// dB in its silhouette band, docs/accuracy.md "The slab march").
// shell_convex_floor: (R c)^2 - 2 R + 1, the discriminant of the ray's crossing with the inner sphere, >= 0
// where it meets it (shell_far_crossing's test too).
PELT_FN float shell_convex_floor(float radius, float c) {
    const float a = radius * c;
    return a * a - 2.0f * radius + 1.0f;
}
PELT_FN float shell_convex_path(float radius, float c) {
    const float a = radius * c;
    const float disc = shell_convex_floor(radius, c);
    // (2 R - 1) / (a + sqrt(disc)) = a - sqrt(disc) without the cancellation.
    return disc >= 0.0f ? (2.0f * radius - 1.0f) / (a + sqrt(disc)) : 2.0f * a;
}

// The path of a straight ray through a concave slab, in slab thicknesses: the shell is the inner sphere,
// of radius rho, and the slab below it reaches out to the sphere of radius rho + 1 about the same centre
// (the fur grows towards the centre of curvature), the ray crossing the inner sphere at cos(theta) = c on
// its way in, outwards. Leaving the inner sphere outwards, a line cannot meet it again: the ray always
// runs to the outer sphere, sqrt((rho + 1)^2 - rho^2 (1 - c^2)) - rho c = sqrt(2 rho + 1 + (rho c)^2) - rho
// c, written (2 rho + 1) / (sqrt(..) + rho c) against the cancellation: 1 / c for a large rho, 1 for a view
// along the normal and at most sqrt(2 rho + 1) for a grazing one, where the flat slab's path grows without
// bound.
PELT_FN float shell_concave_path(float rho, float c) {
    const float a = rho * c;
    return (2.0f * rho + 1.0f) / (sqrt(2.0f * rho + 1.0f + a * a) + a);
}

// The path through the slab below a shell of `curvature` per slab thickness (the shell's normal curvature
// along the view times the slab's thickness; positive where convex), in slab thicknesses, for a view at
// cos(theta) = c to the normal: shell_convex_path at R = 1 / curvature for a convex shell in
// (SHELL_FLAT_CURVATURE, 1), shell_concave_path at rho = 1 / |curvature| for a concave one in (-1,
// -SHELL_FLAT_CURVATURE), and a negative value otherwise (flat, a shell as tight as its slab, where the slab
// is no sphere shell at all, or NaN): the caller's flat slab, 1 / c. shell_convex_slab: the convex range.
PELT_FN bool shell_convex_slab(float curvature) {
    return curvature > SHELL_FLAT_CURVATURE && curvature < 1.0f;
}
PELT_FN float shell_bent_path(float curvature, float c) {
    if (shell_convex_slab(curvature)) {
        return shell_convex_path(1.0f / curvature, c);
    }
    if (curvature < -SHELL_FLAT_CURVATURE && curvature > -1.0f) {
        return shell_concave_path(-1.0f / curvature, c);
    }
    return -1.0f;
}

// Whether a shell's back face stands for a crossing of its slab on the view ray's way out of the fur
// (docs/rendering.md "Far crossings"). At a back face the ray leaves the slab below the shell upwards; traced
// back towards the camera from there it runs down through the slab at cos(theta) = c to the normal, as a
// front face's ray does. Where that ray met the slab's floor (the shell below) it came from deeper fur and
// this is the slab's far crossing, shell_bent_path long as its near one; where it passed above the floor
// (shell_convex_path's climb out) the slab is the deepest the ray reaches and its whole chord is counted at
// the front face it entered by, so the back face draws nothing. A concave or flat slab's ray always meets
// its floor, as does a convex slab's outside (SHELL_FLAT_CURVATURE, 1).
PELT_FN bool shell_far_crossing(float curvature, float c) {
    return !shell_convex_slab(curvature) || shell_convex_floor(1.0f / curvature, c) >= 0.0f;
}

// shell_path_ratio on a shell of curvature `curvature` per slab thickness: shell_bent_path at cos(theta) =
// |view.z| / |view| instead of the flat slab's 1 / cos(theta), times the volume's metric along the view,
// |A view| / |view|; capped as shell_path_ratio is. The flat formula where shell_bent_path has none.
PELT_FN float shell_curved_path_ratio(vec3 view, vec2 anisotropy, float curvature) {
    const float length_v = length(view);
    const float bent = shell_bent_path(curvature, abs(view.z) / length_v);
    if (!(bent >= 0.0f)) {
        return shell_path_ratio(view, anisotropy);
    }
    const float metric = length(vec3(anisotropy.x * view.x, anisotropy.y * view.y, view.z)) / length_v;
    const float path = bent * metric;
    return path < SHELL_MAX_PATH_RATIO ? path : SHELL_MAX_PATH_RATIO;
}

// Where along a homogeneous path of optical depth `depth` its emission is centred, as a fraction of the
// path: the mean of x weighted by what x in [0, 1] adds through the medium in front of it, integral x depth
// e^(-depth x) dx / integral depth e^(-depth x) dx = 1 / depth - 1 / (e^depth - 1); 1/2 for a clear path,
// 1 / depth for a thick one (where exp overflows to infinity the second term is 0). Below 2, where the two
// terms cancel in float, the series from x / (e^x - 1) = sum B_n x^n / n! (Bernoulli numbers): 1/2 - x/12 +
// x^3/720 - x^5/30240 + x^7/1209600 - x^9/47900160, its first term left out 691 x^11 / (2730 * 12!), under
// 1.1e-6 at x = 2.
PELT_FN float shell_emission_centre(float depth) {
    if (depth < 2.0f) {
        const float x2 = depth * depth;
        return 0.5f -
               depth * (1.0f / 12.0f -
                        x2 * (1.0f / 720.0f -
                              x2 * (1.0f / 30240.0f - x2 * (1.0f / 1209600.0f - x2 * (1.0f / 47900160.0f)))));
    }
    return 1.0f / depth - 1.0f / (exp(depth) - 1.0f);
}

// The shift of a shell fragment's tiled uv to where the view ray's light through the shell's slab comes
// from (docs/rendering.md "Parallax"). A shell sits at the top of its slab and the ray crosses the slab
// from there, down and across; the medium it meets along that path adds to the pixel centred at
// shell_emission_centre(depth) of the path, `depth` the path's optical depth (the middle for a clear one,
// nearer the shell for a dense or long one). In object space, from the shell point, o = -(view / |view|)
// P shell_emission_centre(depth) thickness with P the path in slab thicknesses (1 / cos(theta) on a flat
// slab, shell_bent_path on a convex or concave one of `curvature` per slab thickness, the path the opacity
// counts; capped at SHELL_MAX_PATH_RATIO), theta the view's angle to the unit normal n. Its tangential
// part, written as a dp/dx + b dp/dy by least squares from the screen derivatives of the shell point, is
// a duv/dx + b duv/dy in uv. 0 where that is not defined: a view not above the shell (cos <= 0), screen
// axes whose derivatives are parallel (as shell_view_curvature).
// shell_path_shift: the same shift to the point `fraction` of the way along that path (0 the shell point, 1
// where the ray leaves the slab); shell_parallax_shift is it at shell_emission_centre(depth).
// shell_view_path: that path P in slab thicknesses for a view at cos(theta) = c > 0 to the normal.
PELT_FN float shell_view_path(float curvature, float c) {
    const float bent = shell_bent_path(curvature, c);
    if (bent >= 0.0f) {
        return min(SHELL_MAX_PATH_RATIO, bent);
    }
    return c * SHELL_MAX_PATH_RATIO > 1.0f ? 1.0f / c : SHELL_MAX_PATH_RATIO;
}
PELT_FN vec2 shell_path_shift(vec3 dp_dx, vec3 dp_dy, vec2 duv_dx, vec2 duv_dy, vec3 n, vec3 view,
                              float thickness, float curvature, float fraction) {
    const float length_v = length(view);
    const float c = dot(view, n) / length_v;
    if (!(c > 0.0f)) {
        return vec2(0.0f);
    }
    const float path = shell_view_path(curvature, c);
    const vec3 offset = view * (-path * fraction * thickness / length_v);
    const vec2 ab = shell_screen_coefficients(dp_dx, dp_dy, offset - dot(offset, n) * n);
    return ab.x * duv_dx + ab.y * duv_dy;
}
PELT_FN vec2 shell_parallax_shift(vec3 dp_dx, vec3 dp_dy, vec2 duv_dx, vec2 duv_dy, vec3 n, vec3 view,
                                  float thickness, float curvature, float depth) {
    return shell_path_shift(dp_dx, dp_dy, duv_dx, duv_dy, n, view, thickness, curvature,
                            shell_emission_centre(depth));
}

// The slab march (docs/rendering.md "Slab march", engine::Frame::slab_march): a shell stands for the
// slab below it, and where the view crosses that slab obliquely its path runs across the fur's texels,
// whose density the shell point alone does not see. The slab's column is then the density averaged
// over `taps` bilinear fetches at the midpoints of equal pieces of the path's image in uv (`across`,
// shell_path_shift at fraction 1), tap j at (j + 1/2) / taps of it: the midpoint rule of the path's
// integral, as many taps as the path crosses texels (|across| in texels, `texels` the texture's size per
// unit of tiled uv), at least 1 (the path's midpoint) and at most SHELL_SLAB_MAX_TAPS (a path across more
// texels is sampled more sparsely: on a flat slab one voxel thick, a view within atan(1/8) = 7 degrees of
// edge-on).
PELT_CONST int SHELL_SLAB_MAX_TAPS = 8;
PELT_FN int shell_slab_taps(vec2 across, vec2 texels) {
    const float crossed = length(across * texels);
    // Also 1 for a NaN length (a degenerate fragment's shift).
    return crossed > 1.0f ? min(int(ceil(crossed)), SHELL_SLAB_MAX_TAPS) : 1;
}

// The fur volume's stretch at a fragment (ShellPush::anisotropy's meaning, docs/rendering.md "The fur's
// local metric"): from the object-space derivatives of the shell point (dp/dx, dp/dy) and of the tiled uv
// (duv/dx, duv/dy) along the screen axes, [dp/dx dp/dy] = [dp/du dp/dv] [duv/dx duv/dy] solved for the
// object-space length of a tile along u and v, |dp/du| and |dp/dv|; the stretch is isotropic_tile over
// each. Exact per triangle (both vary linearly across it); `fallback` (the mesh's mean) where the uv
// map is degenerate there (a zero determinant, a zero or non-finite length).
PELT_FN vec2 shell_local_anisotropy(vec3 dp_dx, vec3 dp_dy, vec2 duv_dx, vec2 duv_dy, float isotropic_tile,
                                    vec2 fallback) {
    const float det = duv_dx.x * duv_dy.y - duv_dy.x * duv_dx.y;
    const vec3 dp_du = dp_dx * duv_dy.y - dp_dy * duv_dx.y; // times det
    const vec3 dp_dv = dp_dy * duv_dx.x - dp_dx * duv_dy.x;
    const vec2 stretch = (isotropic_tile * abs(det)) / vec2(length(dp_du), length(dp_dv));
    // Also false for a NaN (0 / 0) and for infinity.
    const bool valid = stretch.x > 0.0f && stretch.x < SHELL_MAX_STRETCH && stretch.y > 0.0f &&
                       stretch.y < SHELL_MAX_STRETCH;
    return valid ? stretch : fallback;
}

// A direction d of the tangent frame (t, b, n) as a direction of the fur volume, at a fragment whose fur is
// stretched by `stretch` (shell_local_anisotropy; ShellPush::anisotropy's meaning): the volume's vector
// diag(stretch, 1) d, normalised (d any length > 0). The bake's transfer and its direct-light map are
// functions of the volume's directions, as the bake traced them; on an isotropic layout (stretch 1) it is
// d / |d| (docs/rendering.md "Direct lights").
PELT_FN vec3 fur_volume_direction(vec3 d, vec2 stretch) {
    return normalize(vec3(stretch.x * d.x, stretch.y * d.y, d.z));
}

// A wall of the mesh's open boundary (docs/rendering.md "Open edges", engine::OpenEdges): the straight side
// from a to b (positions in one space, normals na and nb there) and the plane through it along the surface,
// whose unit outward normal is (b - a) x (na + nb) normalised: (outward, 1), or (0, 0, 0, 0) for a
// degenerate wall. The vertex shaders make it from the drawn pose's ends, so that the walls follow a
// skinned pose.
PELT_FN vec4 shell_wall_outward(vec3 a, vec3 na, vec3 b, vec3 nb) {
    const vec3 across = cross(b - a, na + nb);
    const float across2 = dot(across, across);
    return across2 > 0.0f ? vec4(across * inversesqrt(across2), 1.0f) : vec4(0.0f);
}

// From the point p inside the wall from a along `side` (b - a) with `outward` (shell_wall_outward: w = 0 for
// a degenerate or missing wall), the ray along the direction g (the same space) leaves through it after s
// units of g, where p + s g crosses the segment from its inner side (s >= 0). Returns s, or -1 where the ray
// does not leave through this wall: no wall, p outside its plane, g not heading out, or the crossing past
// either end.
PELT_FN float shell_wall_crossing(vec3 a, vec3 side, vec4 outward, vec3 p, vec3 g) {
    const vec3 n = vec3(outward);
    const float inside = dot(a - p, n); // p's distance inside the plane
    const float heading = dot(g, n);    // how fast the ray heads out
    if (!(outward.w > 0.0f) || !(inside >= 0.0f) || !(heading > 0.0f)) {
        return -1.0f;
    }
    const float s = inside / heading;
    // Where along the side the ray crosses, 0 at a and 1 at b.
    const float along = dot(p + s * g - a, side) / dot(side, side);
    return along >= 0.0f && along <= 1.0f ? s : -1.0f;
}

// The second bend's weight in the blend of a fur's two bends (docs/rendering.md "Bends") at a point whose
// curvature is k (the fur length times the surface's mean curvature there, groomed length included:
// transfer.curvature's measure), for bends baked at k0 < k1: linear in k between them, (k - k0) / (k1 - k0);
// beyond them the nearer bend alone (0 below k0, 1 above k1), since a bend is never extrapolated. A
// non-finite k (a broken vertex stream) weighs the first bend alone.
PELT_FN float fur_bend_weight(float k, float k0, float k1) {
    const float w = (k - k0) / (k1 - k0);
    return w > 0.0f ? (w < 1.0f ? w : 1.0f) : 0.0f;
}

#ifdef __cplusplus
// The layouts as the shaders see them (this header is included by shaders/common/cxx.h).
static_assert(sizeof(ShellSurface) == 64 && offsetof(ShellSurface, color) == 16 &&
              offsetof(ShellSurface, groom) == 32 && offsetof(ShellSurface, curvature) == 40 &&
              offsetof(ShellSurface, wall_distance) == 44 && offsetof(ShellSurface, walls) == 48);
static_assert(SH_MAX_BANDS % 4 == 0);
static_assert(sizeof(ShellFrame) == 2304 && offsetof(ShellFrame, lighting) == 208 &&
              offsetof(ShellFrame, bend) == 2256 && offsetof(ShellFrame, bend_storage_scale) == 2272 &&
              offsetof(ShellFrame, eye) == 1232 && offsetof(ShellFrame, storage_scale) == 1248 &&
              offsetof(ShellFrame, eye_object) == 1280 && offsetof(ShellFrame, highlight) == 1296 &&
              offsetof(ShellFrame, highlight_direction) == 1312 &&
              offsetof(ShellFrame, highlight_radiance) == 1376 &&
              offsetof(ShellFrame, highlight_environment) == 1440 &&
              offsetof(ShellFrame, highlight_kernel) == 1584 && offsetof(ShellFrame, direct) == 2112 &&
              offsetof(ShellFrame, direct_direction) == 2128 && offsetof(ShellFrame, direct_power) == 2192);
// shell.frag holds the environment's k_l in a vec3.
static_assert(HIGHLIGHT_ENVIRONMENT_BANDS == 3);
static_assert(sizeof(ShellPush) == 64 && offsetof(ShellPush, tiling) == 16 &&
              offsetof(ShellPush, anisotropy) == 24 && offsetof(ShellPush, optical_height) == 32 &&
              offsetof(ShellPush, alpha_cutoff) == 36 && offsetof(ShellPush, surface) == 40 &&
              offsetof(ShellPush, fin_first_edge) == 48);
#endif

#endif
