#version 460
// The shell renderer's fragment shader (docs/rendering.md "Shell renderer"). Skin: opaque, PRT with fur
// level 0's lobes (the light that reaches the skin through the fur above it). Shells: the density of the
// shell's level (summed over the levels its slab spans when there are fewer shells than levels: the shell
// LOD), discarded at 0 before any PRT math, then PRT with that level's lobes (with the LOD, the lobes of
// the level weighted by what each adds to the pixel, docs/rendering.md "Shell LOD"); premultiplied
// output with the shell's opacity as alpha: the medium's along the view through a slab bent as the shell
// is (shell_curved_path_ratio), the same through a flat slab, or the level's coverage (docs/rendering.md
// "Shell opacity"), with a medium's opacity and the parallax the fur read where the view path's light
// through the slab comes from (docs/rendering.md "Parallax"). Fins (fin.vert): the level at the
// fragment's height, the medium's opacity through the fin's strip times its fade (docs/rendering.md
// "Fins"). Shells and fins may add the fibres' highlight, a Kajiya-Kay lobe about the voxel's hair
// direction per light, shadowed by the transfer towards it (docs/rendering.md "Highlights"). Fill: the
// opacity only, the fill-rate floor. The band count, the axis encoding, the evaluation strategy and the
// opacity are specialization constants, so every loop below unrolls to straight-line code for exactly the
// fur's bands (docs/rendering.md "Per-fragment cost").
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/direct_light.h"
#include "common/fin_interface.h"
#include "common/highlight.h"
#include "common/octahedral.h"
#include "common/shading.h"
#include "common/shell_interface.h"
#include "common/tint.h"

layout(constant_id = SHELL_SPEC_PASS) const int PASS = SHELL_PASS_SKIN;
layout(constant_id = SHELL_SPEC_AXES) const int AXES = SHELL_AXES_OCT;
layout(constant_id = SHELL_SPEC_BANDS) const int BANDS = 5;
layout(constant_id = SHELL_SPEC_EVAL) const int EVAL = SHELL_EVAL_BAND;
// Under SHELL_EVAL_TABLE, bands below TABLE_FROM are still evaluated (band 1 is linear in the axis,
// cheaper than a fetch); docs/rendering.md "Per-fragment cost" has the measurements behind the default.
layout(constant_id = SHELL_SPEC_TABLE_FROM) const int TABLE_FROM = 1;
layout(constant_id = SHELL_SPEC_OPACITY) const int OPACITY = SHELL_OPACITY_MEDIUM;
layout(constant_id = SHELL_SPEC_TEXTURED) const int TEXTURED = 1;
layout(constant_id = SHELL_SPEC_TINTED) const int TINTED = 1;
// The fins' pipeline (shaders/render/fin.vert, docs/rendering.md "Fins"): the level from the fragment's
// height on the fin, the opacity through the fin's strip.
layout(constant_id = SHELL_SPEC_FIN) const int FIN = 0;
// The fibres' highlight on the shells and fins (docs/rendering.md "Highlights").
layout(constant_id = SHELL_SPEC_HIGHLIGHT) const int HIGHLIGHT = 0;
// Every slab inside one level (shell_slabs_in_one_level): no code for the shell LOD's thicker slabs.
layout(constant_id = SHELL_SPEC_ONE_LEVEL_SLABS) const int ONE_LEVEL_SLABS = 0;
// The directional lights shaded per fragment (docs/rendering.md "Direct lights").
layout(constant_id = SHELL_SPEC_DIRECT) const int DIRECT = 0;
// The shells' fetches where the view path's light through their slab comes from (docs/rendering.md
// "Parallax").
layout(constant_id = SHELL_SPEC_PARALLAX) const int PARALLAX = 0;
// The shells' column averaged along the view's path through their slab (docs/rendering.md "Slab march").
layout(constant_id = SHELL_SPEC_SLAB_MARCH) const int SLAB_MARCH = 0;
// The fur's bends blended by the fragment's curvature (docs/rendering.md "Bends").
layout(constant_id = SHELL_SPEC_BENDS) const int BENDS = 1;
// The direct lights enter the fur through the mesh's open edges (docs/rendering.md "Open edges").
layout(constant_id = SHELL_SPEC_OPEN_EDGES) const int OPEN_EDGES = 0;
// The shells' back faces, each the view ray's crossing of its slab on the way out (docs/rendering.md "Far
// crossings", shell_far_crossing).
layout(constant_id = SHELL_SPEC_FAR_SIDE) const int FAR_SIDE = 0;

#if SHELL_EARLY_FRAGMENT_TESTS
// The shells and fins write no depth: their depth test runs before the shader (a fragment behind the skin,
// the far side's back faces behind it above all, costs no shading), whatever the discards below. The skin
// writes depth and its alpha cut-off discards: compiled without it.
layout(early_fragment_tests) in;
#endif

layout(location = 0) in vec3 in_normal;
layout(location = 1) in vec4 in_tangent;
layout(location = 2) in vec2 in_uv;
layout(location = 3) flat in uint in_level;
layout(location = 4) in vec3 in_world;
layout(location = 5) flat in uint in_shell;
layout(location = 6) in vec2 in_color_uv;
layout(location = 7) in vec4 in_color;
layout(location = 8) in vec2 in_groom;       // the grooming scales (length, density: the thinning), 0 .. 1
layout(location = 9) in vec2 in_fin;         // fins: (height as a fraction of the fur's, fade)
layout(location = 10) flat in vec4 in_strip; // fins: (the fin plane's normal in world space, width / height)
layout(location = 11) in float in_curvature;  // the mesh's mean curvature, object space (ShellSurface)
layout(location = 12) in vec3 in_object; // the base point on the skin, object space
// The distance to the nearest wall, interpolated: below the fragment's own on a convex boundary (the
// distance is concave there), so no ray reaches a wall from farther than it says.
layout(location = 13) in float in_wall_distance;
// The provoking vertex's two walls of the open boundary, object space in the drawn pose (shell.vert).
layout(location = 14) flat in vec3 in_wall_start[2];
layout(location = 16) flat in vec3 in_wall_side[2];
layout(location = 18) flat in vec4 in_wall_outward[2];

layout(location = 0) out vec4 out_color;

layout(std140, binding = 0) uniform FrameBlock { ShellFrame frame; };
layout(binding = 1) uniform sampler2DArray density_texture;     // (density, g*_0 / s_0)
layout(binding = 2) uniform sampler2DArray coefficient_texture; // g*_l / s_l, four bands per texel
layout(binding = 3) uniform sampler2DArray axis_texture;        // two octahedral axes or one unit vector
layout(binding = 4) uniform sampler2DArray band_table;          // SHELL_EVAL_TABLE only
layout(binding = 6) uniform sampler2DArray hair_texture;        // (tint value, hue, direction x, y) per voxel
// sRGB, layer 0: the draw's material (white without).
layout(binding = 5) uniform sampler2DArray base_color_texture;
layout(binding = 11) uniform sampler2DArray direct_fit_texture; // direct_light.h's rows, texel (row, level)
layout(binding = 12) uniform sampler2DArray direct_map_texture; // engine::FurAsset::direct_map
// The fur's second bend (SHELL_SPEC_BENDS 2; the first bend's textures again with one): its density texture
// for g*_0 (the density is the first's), lobes, direct-light fit rows and map.
layout(binding = 13) uniform sampler2DArray bend_density_texture;
layout(binding = 14) uniform sampler2DArray bend_coefficient_texture;
layout(binding = 15) uniform sampler2DArray bend_axis_texture;
layout(binding = 16) uniform sampler2DArray bend_direct_fit_texture;
layout(binding = 17) uniform sampler2DArray bend_direct_map_texture;
layout(push_constant) uniform Push { ShellPush push; };

// s_l of bend `bend`, the factor of a fetched g*_l (1 for float storage; ShellFrame::storage_scale and
// bend_storage_scale).
float storage_scale(int bend, int l) {
    return bend == 0 ? frame.storage_scale[l / 4][l % 4] : frame.bend_storage_scale[l / 4][l % 4];
}

// The direct-light map's transmittance towards d (tangent frame, d.z above the level's horizon) at the fur
// point uv of level `level`: the four voxels around uv blended with a texture fetch's bilinear weights, as
// the lobes are, each voxel's M x M block read with bilinear filtering at direct_map_texel
// (docs/rendering.md "Direct-light map").
float direct_map_toward(sampler2DArray map, float horizon, vec2 uv, float level, vec3 d) {
    const int m = int(frame.direct.z);
    const vec2 size = vec2(textureSize(density_texture, 0).xy);
    const vec2 texel = direct_map_texel(d, horizon, m);
    const vec2 s = uv * size - 0.5;
    const vec2 base = floor(s);
    const vec2 f = s - base;
    const vec2 extent = size * float(m);
    float t = 0.0;
    [[unroll]] for (int q = 0; q < 4; ++q) {
        const vec2 corner = base + vec2(float(q & 1), float(q >> 1));
        const vec2 voxel = corner - size * floor(corner / size); // wrapped into the tile
        const vec2 w2 = mix(vec2(1.0) - f, f, vec2(float(q & 1), float(q >> 1)));
        const float value = texture(map, vec3((voxel * float(m) + texel) / extent, level)).r;
        t += w2.x * w2.y * value;
    }
    return t;
}

// The open edges (docs/rendering.md "Open edges"): t, a direct light's transmittance towards `light` (unit,
// world space) from the centre of level `level`, taken over the part of the fur's column that the ray from
// the fragment's base point crosses before it leaves through one of its triangle's two walls of the mesh's
// open boundary (shell_wall_crossing, in object space, the walls the vertex shader made), where that is
// below the top (direct_edge_exit); the column from the fit rows' DIRECT_COLUMN_ROW (engine::fur_column: C
// linear within a level).
float through_open_edge(float t, vec3 light, float level) {
    const mat3 to_object = transpose(mat3(frame.normal_matrix));
    const vec3 g = to_object * light;
    const vec3 up = normalize(transpose(mat3(frame.model)) * in_normal);
    const float z = float(push.levels);
    const float z0 = (level + 0.5) / z;
    const float fur = push.fur_length * in_groom.x;
    // Before it tops out, after (1 - z0) L / rise units of g, the ray moves at most |g across the normal|
    // per unit towards a wall: from farther, none is reached (the walls' reads skipped); nor is any by a
    // light at or below the tangent plane (direct_edge_exit).
    const float rise = dot(g, up);
    const float across = length(g - rise * up);
    if (!(rise > 0.0) || !(in_wall_distance * rise < (1.0 - z0) * fur * across)) {
        return t;
    }
    float s = -1.0;
    [[unroll]] for (int w = 0; w < 2; ++w) {
        const float crossing =
            shell_wall_crossing(in_wall_start[w], in_wall_side[w], in_wall_outward[w], in_object, g);
        if (crossing >= 0.0 && (s < 0.0 || crossing < s)) {
            s = crossing;
        }
    }
    const float exit = direct_edge_exit(s, rise, fur, z0);
    if (!(exit < 1.0)) {
        return t;
    }
    const vec4 here = texelFetch(direct_fit_texture, ivec3(DIRECT_COLUMN_ROW, int(level), 0), 0);
    const float k = min(floor(exit * z), z - 1.0);
    const vec4 there = texelFetch(direct_fit_texture, ivec3(DIRECT_COLUMN_ROW, int(k), 0), 0);
    return direct_edge_transmittance(t, 0.5 * (here.z + here.w), mix(there.z, there.w, exit * z - k));
}

// k_l(c), l = 0 .. 2 (HIGHLIGHT_ENVIRONMENT_BANDS), of the environment's highlight (shaders/common/
// highlight.h), from the frame's table: linear in |c| between its samples, (-1)^l for c < 0.
vec3 highlight_kernel(float c) {
    const float f = min(abs(c), 1.0) * float(HIGHLIGHT_KERNEL_STEPS);
    const int j = min(int(f), HIGHLIGHT_KERNEL_STEPS - 1);
    const vec3 k = mix(frame.highlight_kernel[j].xyz, frame.highlight_kernel[j + 1].xyz, f - float(j));
    return c < 0.0 ? vec3(k.x, -k.y, k.z) : k;
}

// Band l of the lighting along the world-space direction `axis` (any length > 0), from the band table.
vec3 band_lookup(int l, vec3 axis) {
    const vec2 uv = band_table_uv(oct_encode(axis), float(SHELL_TABLE_SIZE));
    return texture(band_table, vec3(uv, float(l - 1))).rgb;
}

// One bend's lobes[l - 1] = (g*_l, axis in the tangent frame), l = 1 .. BANDS-1, at (uv, level) (z: the
// level count, the layer groups' stride); the rest zero.
void fetch_lobes(sampler2DArray coefficients, sampler2DArray axes, int bend, vec2 uv, float z, float level,
                 out vec4 lobes[SHADING_MAX_LOBES]) {
    [[unroll]] for (int k = 0; k < SHADING_MAX_LOBES; ++k) {
        lobes[k] = vec4(0.0);
    }
    [[unroll]] for (int q = 0; q < (SHADING_MAX_LOBES + 3) / 4; ++q) {
        if (4 * q + 1 < BANDS) {
            const vec4 g = texture(coefficients, vec3(uv, float(q) * z + level));
            [[unroll]] for (int c = 0; c < 4; ++c) {
                if (4 * q + c < SHADING_MAX_LOBES) {
                    lobes[4 * q + c].x = g[c] * storage_scale(bend, 4 * q + c + 1);
                }
            }
        }
    }
    if (AXES == SHELL_AXES_OCT) {
        [[unroll]] for (int p = 0; p < (SHADING_MAX_LOBES + 1) / 2; ++p) {
            if (2 * p + 1 < BANDS) {
                const vec4 e = texture(axes, vec3(uv, float(p) * z + level));
                lobes[2 * p].yzw = oct_decode(e.xy);
                if (2 * p + 1 < SHADING_MAX_LOBES) {
                    lobes[2 * p + 1].yzw = oct_decode(e.zw);
                }
            }
        }
    } else {
        [[unroll]] for (int k = 0; k < SHADING_MAX_LOBES; ++k) {
            if (k + 1 < BANDS) {
                lobes[k].yzw = texture(axes, vec3(uv, float(k) * z + level)).xyz;
            }
        }
    }
}

void main() {
    // The base colour: the vertex colour (material factor times COLOR_0) times the texture; where an
    // alpha-masked material cuts, neither skin nor fur is drawn. The texture is fetched here only for a
    // masked draw; otherwise after the density's discards, so that only drawn fragments pay for it, with
    // the derivatives taken here, where control flow is still uniform.
    vec4 base = in_color;
    vec2 color_uv_dx = vec2(0.0);
    vec2 color_uv_dy = vec2(0.0);
    bool fetched = TEXTURED == 0;
    if (TEXTURED != 0) {
        color_uv_dx = dFdxFine(in_color_uv);
        color_uv_dy = dFdyFine(in_color_uv);
        if (push.alpha_cutoff > 0.0) {
            base *= textureGrad(base_color_texture, vec3(in_color_uv, 0.0), color_uv_dx, color_uv_dy);
            fetched = true;
        }
    }
    // The fur's local stretch (docs/rendering.md "The fur's local metric") from the screen derivatives of
    // the shell point, taken to object space (the model's inverse 3x3 is the normal matrix transposed), and
    // of the tiled uv, here where control flow is still uniform.
    const mat3 to_object = transpose(mat3(frame.normal_matrix));
    const vec3 dp_dx = to_object * dFdxFine(in_world);
    const vec3 dp_dy = to_object * dFdyFine(in_world);
    const vec2 anisotropy = shell_local_anisotropy(dp_dx, dp_dy, dFdxFine(in_uv), dFdyFine(in_uv),
                                                   push.isotropic_tile, push.anisotropy);
    // A two-sided skin seen from behind is lit as the surface facing the viewer: the frame turned over
    // (normal and bitangent negated, so T, B, N stay right-handed as before).
    const float side = (push.surface & SHELL_SURFACE_TWO_SIDED) != 0u && !gl_FrontFacing ? -1.0 : 1.0;
    const vec3 n = side * normalize(in_normal);
    const vec3 t = normalize(in_tangent.xyz - dot(in_tangent.xyz, n) * n);
    const vec3 b = in_tangent.w * cross(n, t);
    const mat3 tbn = mat3(t, b, n);
    // The shell's curvature along the view (docs/rendering.md "Curved slabs"), in object space (the
    // object's normal is the model's transpose times the world one), and the view ray's path through the
    // slab (shell_curved_path_ratio: flat under medium-flat, whose curvature stays 0), for the shells'
    // medium opacity. The texture coordinates of the shells' fetches, moved to where the view's light
    // through the slab comes from with PARALLAX (docs/rendering.md "Parallax").
    float view_curvature = 0.0;
    float path_ratio = 0.0;
    vec2 uv = in_uv;
    // SLAB_MARCH: the density averaged along the slab's path (negative: not marched, the slab over several
    // levels of the shell LOD) and what its taps left clear, exp(-marched / n * optical_height * path_ratio).
    float marched = -1.0;
    float marched_clear = 1.0;
    const bool medium = OPACITY == SHELL_OPACITY_MEDIUM || OPACITY == SHELL_OPACITY_MEDIUM_FLAT;
    if (PASS != SHELL_PASS_SKIN && FIN == 0 && medium) {
        const vec3 object_normal = transpose(mat3(frame.model)) * in_normal;
        const float normal_length = length(object_normal);
        const vec3 unit_normal = object_normal / normal_length;
        // The direction the slab's path runs in from the shell point, reversed: towards the camera at a
        // front face, where the ray runs down into the slab; away from it at the far side's back face, where
        // the ray leaves the slab upwards and its path, traced back, runs down towards the camera.
        const vec3 toward = FAR_SIDE != 0 ? frame.eye.w * in_world - frame.eye.xyz
                                          : frame.eye.xyz - frame.eye.w * in_world;
        const vec3 object_view = to_object * toward;
        if (OPACITY == SHELL_OPACITY_MEDIUM) {
            view_curvature =
                shell_view_curvature(dp_dx, dp_dy, dFdxFine(object_normal) / normal_length,
                                     dFdyFine(object_normal) / normal_length, unit_normal, object_view);
        }
        // The curvature in units of the slab's thickness (the groomed fur length over n).
        const float curvature = view_curvature * push.fur_length * in_groom.x / float(push.shells);
        const vec3 view = toward * tbn;
        // The far side's back face where the ray climbs out of the deepest slab it reaches: that chord was
        // counted whole at the front face it entered by.
        if (FAR_SIDE != 0 && !shell_far_crossing(curvature, abs(view.z) / length(view))) {
            discard;
        }
        path_ratio = shell_curved_path_ratio(view, anisotropy, curvature);
        const float thickness = push.fur_length * in_groom.x / float(push.shells);
        const vec2 duv_dx = dFdxFine(in_uv);
        const vec2 duv_dy = dFdyFine(in_uv);
        const uint first = shell_first_level(in_shell, push.shells, push.levels);
        const bool one_level =
            ONE_LEVEL_SLABS != 0 || first == shell_last_level(in_shell, push.shells, push.levels);
        if (SLAB_MARCH != 0 && one_level) {
            // The density along the path, from the shell point (shell_slab_taps), fetched at LOD 0 as every
            // fetch here is (the fur's textures have one level), in a loop whose trip count varies between
            // fragments. The fur is then read where the taps' emission is centred (the march's own
            // parallax), each tap's alpha taken through the medium in front of it: the homogeneous path's
            // shell_emission_centre when every tap reads the same density. A slab whose opacity counts the
            // fur deeper along the path but whose light is read at the shell point, at the top, measured
            // brighter than the reference (docs/accuracy.md "The slab march").
            const vec2 across = shell_path_shift(dp_dx, dp_dy, duv_dx, duv_dy, unit_normal, object_view,
                                                 thickness, curvature, 1.0);
            const int taps = shell_slab_taps(across, vec2(textureSize(density_texture, 0).xy));
            const float depth_per_density =
                in_groom.y * push.optical_height * path_ratio / (float(push.shells) * float(taps));
            float sum = 0.0;
            float clear = 1.0;
            float emitted = 0.0;
            float centre = 0.0;
            for (int j = 0; j < taps; ++j) {
                // Front to back along the ray: from the shell point on a front face, from the path's far
                // end (nearest the camera) on the far side.
                const float step = (float(j) + 0.5) / float(taps);
                const float f = FAR_SIDE != 0 ? 1.0 - step : step;
                const vec3 at = vec3(in_uv + across * f, float(in_level));
                const float rho = textureLod(density_texture, at, 0.0).r;
                const float a = clear * (1.0 - exp(-rho * depth_per_density));
                sum += rho;
                emitted += a;
                centre += a * f;
                clear -= a;
            }
            marched = sum / float(taps) * in_groom.y;
            marched_clear = clear;
            if (emitted > 0.0) {
                uv += across * (centre / emitted);
            }
        } else if (PARALLAX != 0) {
            // The path's optical depth from the density at the shell point, as the opacity below takes it
            // (one level: the shell LOD's thicker slabs read their first).
            const float entry = texture(density_texture, vec3(in_uv, float(in_level))).r * in_groom.y;
            const float depth = entry / float(push.shells) * push.optical_height * path_ratio;
            uv += shell_parallax_shift(dp_dx, dp_dy, duv_dx, duv_dy, unit_normal, object_view, thickness,
                                       curvature, max(depth, 0.0));
        }
    }
    if (base.a < push.alpha_cutoff) {
        discard;
    }
    // A fin's fragment samples the level at its height (the shells' rule, shell_level, at that height).
    const float z = float(push.levels);
    const float level = FIN != 0 ? min(z - 1.0, floor(in_fin.x * z)) : float(in_level);
    float lobe_level = level; // the level whose lobes light the fragment
    vec2 density_g0 = texture(density_texture, vec3(uv, level)).rg;
    density_g0.r *= in_groom.y;
    float alpha = 1.0;
    if (PASS != SHELL_PASS_SKIN && FIN != 0) {
        // A fade of 0 (the edge entering or leaving the silhouette, a flat or folded edge) draws nothing.
        if (!(density_g0.r > 0.0) || !(in_fin.y > 0.0)) {
            discard;
        }
        if (OPACITY != SHELL_OPACITY_COVERAGE) {
            const vec3 view = (frame.eye.xyz - frame.eye.w * in_world) * tbn;
            // The mesh's mean stretch: a fin's own screen derivatives span the normal and the edge, not
            // the surface's uv map.
            const float ratio =
                fin_path_ratio(view, normalize(in_strip.xyz) * tbn, push.anisotropy, in_strip.w);
            alpha = fin_medium_opacity(density_g0.r, push.optical_height, ratio, in_fin.y);
        } else {
            alpha = in_fin.y * min(density_g0.r, 1.0);
        }
        if (!(alpha > 0.0)) {
            discard;
        }
    } else if (PASS != SHELL_PASS_SKIN) {
        if (OPACITY != SHELL_OPACITY_COVERAGE) {
            // The density column of the shell's slab (shell_medium_opacity): the fetch above when the slab
            // lies inside one level (n >= Z: n a multiple of Z, or most shells otherwise), else every level
            // it overlaps (n < Z, the shell LOD), so that fewer shells keep the fur's opacity.
            const uint k0 = shell_first_level(in_shell, push.shells, push.levels);
            const uint k1 = shell_last_level(in_shell, push.shells, push.levels);
            if (ONE_LEVEL_SLABS != 0 || k0 == k1) {
                // The slab march's density along the path (its taps composited already), or the fetch's at
                // the shell point.
                const float column = (marched >= 0.0 ? marched : density_g0.r) / float(push.shells);
                // Bilinear filtering of non-negative texels is non-negative; a negative or NaN column is a
                // broken texture and draws nothing.
                if (!(column > 0.0)) {
                    discard;
                }
                alpha = marched >= 0.0 ? 1.0 - marched_clear
                                       : 1.0 - exp(-column * push.optical_height * path_ratio);
            } else {
                // The levels front to back (outer first), compositing their opacities (whose product is
                // shell_medium_opacity of the summed column); the slab is lit with the lobes of the level
                // nearest the mean of the level indices weighted by what each level adds to the pixel (clear
                // above it times its alpha), not with the centre level's.
                const float depth_per_column = push.optical_height * path_ratio;
                float column = 0.0;
                float clear = 1.0;
                float weight = 0.0;
                float weighted_level = 0.0;
                // (The far side's slab is crossed upwards: its inner level first.)
                for (uint q = 0u; q <= k1 - k0; ++q) {
                    const uint k = FAR_SIDE != 0 ? k0 + q : k1 - q;
                    const float c = texture(density_texture, vec3(uv, float(k))).r * in_groom.y *
                                    shell_level_overlap(k, in_shell, push.shells, push.levels);
                    const float transmitted = exp(-c * depth_per_column);
                    const float w = clear * (1.0 - transmitted);
                    column += c;
                    weight += w;
                    weighted_level += w * float(k);
                    clear *= transmitted;
                }
                if (!(column > 0.0)) {
                    discard;
                }
                // A column too thin for any alpha to register (weight 0) keeps the centre level.
                if (weight > 0.0) {
                    lobe_level = floor(weighted_level / weight + 0.5);
                }
                alpha = 1.0 - clear;
            }
        } else {
            if (!(density_g0.r > 0.0)) {
                discard;
            }
            alpha = min(density_g0.r, 1.0);
        }
    }
    if (PASS == SHELL_PASS_FILL) {
        out_color = vec4(alpha);
        return;
    }
    if (!fetched) {
        base *= textureGrad(base_color_texture, vec3(in_color_uv, 0.0), color_uv_dx, color_uv_dy);
    }
    vec3 albedo = frame.albedo.rgb * base.rgb;
    // The hairs' own colour variation (docs/bake.md "Tint") and direction (docs/bake.md "Hair direction") at
    // the level whose lobes light the fragment (level 0 for the skin: the roots' colour); one fetch for both.
    // Bare skin has no hairs.
    const bool hairy = (push.surface & SHELL_SURFACE_BARE) == 0u;
    const bool highlighted = HIGHLIGHT != 0 && PASS != SHELL_PASS_SKIN;
    vec4 hair = vec4(1.0, 0.0, 0.0, 0.0);
    if ((TINTED != 0 || highlighted) && hairy) {
        hair = texture(hair_texture, vec3(uv, lobe_level));
    }
    if (TINTED != 0 && hairy) {
        albedo = fur_tint(albedo, hair.rg);
    }
    vec3 lighting[SH_MAX_COEFFS];
    [[unroll]] for (int j = 0; j < SH_MAX_COEFFS; ++j) {
        lighting[j] = frame.lighting[j].rgb;
    }
    // Bare skin: no fur above, so the clamped cosine about the normal, whatever the fur textures hold.
    const bool bare = PASS == SHELL_PASS_SKIN && (push.surface & SHELL_SURFACE_BARE) != 0u;
    // With two bends, the second's weight at the fragment's curvature (the fur length times the mesh's mean
    // curvature, the groomed length included: transfer.curvature's measure); each bend's radiance is the
    // single bend's, and the fragment's their blend, linear in the curvature (docs/rendering.md "Bends").
    // A fin's curvature is its edge's, interpolated between the two ends.
    const float bend_weight =
        BENDS > 1 ? fur_bend_weight(in_curvature * push.fur_length * in_groom.x, frame.bend.x, frame.bend.y)
                  : 0.0;
    vec3 radiance = vec3(0.0);
    [[unroll]] for (int bend = 0; bend < BENDS; ++bend) {
        const float weight = bend == 0 ? 1.0 - bend_weight : bend_weight;
        if (!(weight > 0.0)) {
            continue;
        }
        // The bend's lobes and g*_0 at the lobes' level (the shell LOD may light the slab with another level
        // than the one fetched).
        vec4 lobes[SHADING_MAX_LOBES];
        float g0;
        if (bend == 0) {
            fetch_lobes(coefficient_texture, axis_texture, 0, uv, z, lobe_level, lobes);
            g0 = lobe_level == level ? density_g0.g : texture(density_texture, vec3(uv, lobe_level)).g;
        } else {
            fetch_lobes(bend_coefficient_texture, bend_axis_texture, 1, uv, z, lobe_level, lobes);
            g0 = texture(bend_density_texture, vec3(uv, lobe_level)).g;
        }
        g0 *= storage_scale(bend, 0);
        if (bare) {
            g0 = clamped_cosine_lobe(0);
            [[unroll]] for (int k = 0; k < SHADING_MAX_LOBES; ++k) {
                lobes[k] = vec4(clamped_cosine_lobe(k + 1), 0.0, 0.0, 1.0);
            }
        }
        vec3 light;
        if (EVAL == SHELL_EVAL_TABLE) {
            vec3 sum = (g0 / sqrt(4.0 * PELT_PI)) * lighting[0];
            [[unroll]] for (int k = 0; k < SHADING_MAX_LOBES; ++k) {
                const int l = k + 1;
                if (l < BANDS) {
                    const vec3 axis = tbn * lobes[k].yzw;
                    const float length2 = dot(axis, axis);
                    if (length2 > 0.0) {
                        sum += lobes[k].x * (l < TABLE_FROM ? sh_band_dot(l, axis / sqrt(length2), lighting)
                                                            : band_lookup(l, axis));
                    }
                }
            }
            light = albedo * max(sum, vec3(0.0));
        } else {
            light = EVAL == SHELL_EVAL_FULL ? shade_prt_full(lobes, g0, tbn, lighting, BANDS, albedo)
                                            : shade_prt(lobes, g0, tbn, lighting, BANDS, albedo);
        }
        if (DIRECT != 0) {
            // The directional lights taken out of the SH lighting, through the transfer refitted over the
            // directions they can arrive from (direct_light.h); bare skin is the clamped cosine itself.
            // The level's fit rows; the map needs only the one holding the level's horizon z0 (after the
            // n x n floats of D).
            const int n = min(BANDS, DIRECT_FIT_BANDS);
            vec4 fit[DIRECT_FIT_ROWS];
            [[unroll]] for (int r = 0; r < DIRECT_FIT_ROWS; ++r) {
                const bool needed = DIRECT == SHELL_DIRECT_MAP ? r == (n * n) / 4 : r < direct_fit_rows(n);
                const ivec3 texel = ivec3(r, int(lobe_level), 0);
                fit[r] = !needed    ? vec4(0.0)
                         : bend == 0 ? texelFetch(direct_fit_texture, texel, 0)
                                     : texelFetch(bend_direct_fit_texture, texel, 0);
            }
            // The fur's stretch at the fragment (a fin's screen derivatives span the normal and the edge, not
            // the surface's uv map: the mesh's mean), which takes a direction in the tangent frame to the
            // volume's.
            const vec2 stretch = FIN != 0 ? push.anisotropy : anisotropy;
            vec3 direct = vec3(0.0);
            [[unroll]] for (int i = 0; i < DIRECT_MAX_LIGHTS; ++i) {
                if (float(i) < frame.direct.x) {
                    const vec3 d = frame.direct_direction[i].xyz * tbn;
                    // The light's direction in the fur volume, which the map and the refit are functions of.
                    const vec3 dv = fur_volume_direction(d, stretch);
                    float t;
                    if (bare) {
                        t = max(d.z, 0.0);
                    } else if (DIRECT == SHELL_DIRECT_MAP) {
                        // The level's own horizon (the fit rows' z0) bounds the map's cap from below.
                        const bool lit = dv.z > fit[(n * n) / 4][(n * n) % 4];
                        if (!lit) {
                            t = 0.0;
                        } else if (bend == 0) {
                            t = direct_map_toward(direct_map_texture, frame.direct.y, uv, lobe_level, dv);
                        } else {
                            t = direct_map_toward(bend_direct_map_texture, frame.bend.z, uv, lobe_level, dv);
                        }
                    } else {
                        t = transfer_fit_toward(lobes, g0, dv, BANDS, fit);
                    }
                    if (OPEN_EDGES != 0 && !bare && t > 0.0) {
                        t = through_open_edge(t, frame.direct_direction[i].xyz, lobe_level);
                    }
                    direct += frame.direct_power[i].rgb * t;
                }
            }
            light += albedo * direct;
        }
        if (highlighted) {
            // The lights' reflection off the fibres, shadowed by the fur's transfer towards each light.
            const vec3 fibre = normalize(tbn * hair_direction(hair.ba));
            const vec3 view = normalize(frame.eye.xyz - frame.eye.w * in_world);
            vec3 reflected = vec3(0.0);
            [[unroll]] for (int i = 0; i < HIGHLIGHT_MAX_LIGHTS; ++i) {
                if (float(i) < frame.highlight.z) {
                    const vec3 to_light = frame.highlight_direction[i].xyz;
                    const float lobe = highlight_lobe(fibre, to_light, view, frame.highlight.y);
                    if (lobe > 0.0) {
                        float shadow = transfer_toward(lobes, g0, to_light * tbn, BANDS);
                        // A light's reflection is shadowed as its light is: through the open edges too.
                        if (OPEN_EDGES != 0 && shadow > 0.0) {
                            shadow = through_open_edge(shadow, to_light, lobe_level);
                        }
                        reflected += frame.highlight_radiance[i].rgb * (lobe * shadow);
                    }
                }
            }
            if (HIGHLIGHT == 2) {
                // The rest of the lighting through its bands 0 .. 2 (highlight.h): strength / pi * T(w) *
                // sum_l k_l(t . v) (band l of it along t), T towards the point of the fibre's mirror cone
                // nearest the normal, where the sky is most open (for a fibre along the normal, any point).
                const vec3 t_local = fibre * tbn;
                const float c = dot(fibre, view);
                const vec3 up = vec3(0.0, 0.0, 1.0) - t_local.z * t_local;
                const vec3 side = abs(t_local.x) < 0.5 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
                const vec3 across = dot(up, up) > 1e-12 ? up : side - dot(side, t_local) * t_local;
                const vec3 toward = -c * t_local + sqrt(max(1.0 - c * c, 0.0)) * normalize(across);
                const int kept = HIGHLIGHT_ENVIRONMENT_BANDS * HIGHLIGHT_ENVIRONMENT_BANDS;
                vec3 environment[SH_MAX_COEFFS];
                [[unroll]] for (int j = 0; j < SH_MAX_COEFFS; ++j) {
                    environment[j] = j < kept ? frame.highlight_environment[min(j, kept - 1)].rgb : vec3(0.0);
                }
                const vec3 kernel = highlight_kernel(c);
                vec3 sum = vec3(0.0);
                [[unroll]] for (int l = 0; l < HIGHLIGHT_ENVIRONMENT_BANDS; ++l) {
                    if (l < BANDS) {
                        sum += kernel[l] * sh_band_dot(l, fibre, environment);
                    }
                }
                reflected += max(sum, vec3(0.0)) * (transfer_toward(lobes, g0, toward, BANDS) / PELT_PI);
            }
            light += frame.highlight.x * reflected;
        }
        radiance += weight * light;
    }
    out_color = vec4(radiance * alpha, alpha);
}
