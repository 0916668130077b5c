// SH transfer (paper 3.2, docs/bake.md "Transfer"): the transmittance from a voxel centre along a
// direction, T = exp(-r * sum_k rho_k l_k), by exact voxel traversal (Amanatides & Woo) with x and y
// wrapping, until the ray leaves through the top (z >= height).
#ifndef PELT_TRANSFER_H
#define PELT_TRANSFER_H

#include "bake_interface.h"

// How the traversal reads the density of voxel i: a shader may define it (to read a texel buffer, say)
// before including this header; by default the `density` buffer.
#ifndef TRANSFER_DENSITY
#define TRANSFER_DENSITY(i) density[i]
#endif
// Likewise how transfer_walk reads crossing entry i and exit i: by default the `crossings` and
// `crossing_exits` buffers.
#ifndef TRANSFER_CROSSING
#define TRANSFER_CROSSING(i) crossings[i]
#endif
#ifndef TRANSFER_EXIT
#define TRANSFER_EXIT(i) crossing_exits[i]
#endif

// A direction component this small is treated as parallel to the cell faces: its boundary distance is
// taken as this value, which is beyond any max_distance the config accepts.
PELT_CONST float TRANSFER_NEVER = 3.0e38f;

PELT_FN float transfer_transmittance(PELT_BUFFER_ARG(float, density) TransferParams p, uint index, vec3 d) {
    if (d.z < 0.0f && p.below_open == 0u) {
        return 0.0f; // every downward ray reaches the opaque skin
    }
    const ivec3 size = ivec3(int(p.size_x), int(p.size_y), int(p.size_z));
    ivec3 v =
        ivec3(int(index % p.size_x), int((index / p.size_x) % p.size_y), int(index / (p.size_x * p.size_y)));
    const vec3 cell = vec3(p.tile / float(p.size_x), p.tile / float(p.size_y), p.height / float(p.size_z));
    // Path length per cell crossed on each axis; the ray starts at the cell centre, so the n-th crossing
    // of axis a happens at t = (n + 1/2) * delta_a. Counting crossings keeps t exact to rounding instead
    // of accumulating it.
    const vec3 ad = abs(d);
    const vec3 delta =
        vec3(ad.x > 0.0f ? cell.x / ad.x : TRANSFER_NEVER, ad.y > 0.0f ? cell.y / ad.y : TRANSFER_NEVER,
             ad.z > 0.0f ? cell.z / ad.z : TRANSFER_NEVER);
    const ivec3 step = ivec3(d.x > 0.0f ? 1 : -1, d.y > 0.0f ? 1 : -1, d.z > 0.0f ? 1 : -1);
    vec3 crossings = vec3(0.0f);
    float t = 0.0f;
    float optical = 0.0f; // sum rho_k l_k
    // The body is branch-free apart from the exit: SIMD devices that run every branch under a mask
    // (lavapipe) pay only for what a step needs.
    // The voxel's linear index moves with v: +-1 per x step, +-size_x per y step, +-size_x * size_y per z
    // step, and -+size_x (or size_x * size_y) when x (or y) wraps; no multiply in the loop.
    const int row = size.x;
    const int level = size.x * size.y;
    int voxel = int(index);
    bool blocked = false;
    uint steps = 0u;
    for (;;) {
        const vec3 t_cross = (crossings + 0.5f) * delta;
        const float t_face = min(t_cross.x, min(t_cross.y, t_cross.z));
        // The axis crossed: the first (x, y, z) whose face is nearest.
        const bool on_x = t_cross.x == t_face;
        const bool on_y = !on_x && t_cross.y == t_face;
        const bool on_z = !on_x && !on_y;
        const float t_next = min(t_face, p.max_distance);
        optical += TRANSFER_DENSITY(uint(voxel)) * (t_next - t);
        t = t_next;
        blocked = p.extinction * optical > p.optical_limit; // below min_transmittance: counted as blocked
        const int dx = on_x ? step.x : 0;
        const int dy = on_y ? step.y : 0;
        const int dz = on_z ? step.z : 0;
        v += ivec3(dx, dy, dz);
        voxel += dx + dy * row + dz * level;
        crossings += vec3(on_x ? 1.0f : 0.0f, on_y ? 1.0f : 0.0f, on_z ? 1.0f : 0.0f);
        const int wrap_x = v.x < 0 ? 1 : (v.x >= size.x ? -1 : 0);
        const int wrap_y = v.y < 0 ? 1 : (v.y >= size.y ? -1 : 0);
        v.x += wrap_x * size.x;
        v.y += wrap_y * size.y;
        voxel += wrap_x * row + wrap_y * level;
        ++steps;
        // One exit (each break costs a mask update on SIMD devices that run every branch under a mask,
        // like lavapipe): blocked; capped at max_distance (the rest of the path counts as empty); out
        // through the top (or the bottom, when below_open); or max_steps, which bounds the loop (the
        // config keeps max_distance within it, so it never cuts a ray short) and keeps the invocation
        // inside the shader loop budget (bake/include/pelt/bake/limits.h).
        if (blocked || t_face >= p.max_distance || v.z >= size.z || v.z < 0 || steps >= p.max_steps) {
            break;
        }
    }
    if (blocked) {
        return 0.0f;
    }
    return exp(-p.extinction * optical);
}

// The crossing-list walk (CrossingRange in bake_interface.h) over the halo volume `density` (2 size_x by
// 2 size_y by size_z) adds the same lengths in the same order as transfer_transmittance, so the two agree
// to rounding (and bit for bit where both run on one CPU). It has no early stop once the path is
// blocked: the answer is the same (the optical depth only grows), and on lavapipe and on the CPU the
// test in the loop cost more than the steps it saved (docs/bake.md "Crossing lists"). Its pieces:

// Which crossing range voxel `index` walks for direction n: the direction's, or with per-level lists
// (a curved slab) the direction's at the voxel's level.
PELT_FN uint transfer_range_index(TransferParams p, uint n, uint index) {
    return p.per_level != 0u ? n * p.size_z + index / (p.size_x * p.size_y) : n;
}

// The halo-volume index of voxel `index`'s cell, where its walk starts.
PELT_FN int transfer_walk_start(TransferParams p, uint index) {
    const uint level = p.size_x * p.size_y;
    const uint k = index / level;
    const uint in_level = index - k * level;
    const uint j = in_level / p.size_x;
    const uint i = in_level - j * p.size_x;
    return int((k * 2u * p.size_y + j) * 2u * p.size_x + i);
}

// How many of direction r's entries voxel `index`'s walk takes: all, or those before it leaves through
// the top (`upward`, d.z > 0) or the bottom.
PELT_FN uint transfer_walk_count(PELT_BUFFER_ARG(uint, crossing_exits) TransferParams p, CrossingRange r,
                                 bool upward, uint index) {
    const uint k = index / (p.size_x * p.size_y);
    const uint reach = upward ? p.size_z - k : k + 1u;
    return reach <= r.exit_count ? TRANSFER_EXIT(r.exit_begin + reach - 1u) : r.count;
}

// T from the walk's optical depth sum rho l: 0 where the direction reaches the opaque skin (an empty
// list) or the path is blocked (T below min_transmittance), as in transfer_transmittance.
PELT_FN float transfer_walk_result(TransferParams p, CrossingRange r, float optical) {
    if (r.count == 0u || p.extinction * optical > p.optical_limit) {
        return 0.0f;
    }
    return exp(-p.extinction * optical);
}

// One voxel's walk (the CPU twin; transfer_trace.comp walks four voxels at once, each in this order).
PELT_FN float transfer_walk(PELT_BUFFER_ARG(float, density) PELT_BUFFER_ARG(Crossing, crossings)
                                PELT_BUFFER_ARG(uint, crossing_exits) TransferParams p,
                            CrossingRange r, bool upward, uint index) {
    const int start = transfer_walk_start(p, index);
    const uint count = transfer_walk_count(PELT_BUFFER_PASS(crossing_exits) p, r, upward, index);
    float optical = 0.0f;
    // At most max_steps iterations (transfer_max_steps), the direct traversal's loop budget.
    for (uint n = 0u; n < count; ++n) {
        const Crossing c = TRANSFER_CROSSING(r.begin + n);
        optical += TRANSFER_DENSITY(uint(start + c.offset)) * c.path;
    }
    return transfer_walk_result(p, r, optical);
}

#endif
