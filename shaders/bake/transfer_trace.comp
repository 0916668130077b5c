#version 460
// SH transfer, pass 1: transmittances, one invocation per (TRANSFER_TRACE_VOXELS voxels, batch of `batch`
// directions); the lanes of a workgroup are consecutive voxels of the chunk walking the same direction's
// crossing list (bake_interface.h; on a curved slab the list of the voxels' level, and four voxels on two
// levels walk theirs one after the other), and each invocation fetches an entry once for its four voxels (on
// lavapipe every texel fetch is a call, and the entry fetch was half the cost of a step). The walk's
// pieces are common/transfer.h, shared with transfer::run_cpu's one-voxel transfer_walk. The batch amortises the per-invocation
// cost (on lavapipe about as much as a short ray) and is sized so that batch x max_steps stays inside the
// shader loop budget (bake/include/pelt/bake/limits.h).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/bake_interface.h"

layout(local_size_x = TRANSFER_GROUP_SIZE) in;
// The volume size as specialization constants too: the voxel index arithmetic then divides by constants,
// which compiles to multiplies (a vector integer division costs about as much as a whole ray step).
layout(constant_id = BAKE_SPEC_SIZE_X) const uint SIZE_X = 1;
layout(constant_id = BAKE_SPEC_SIZE_Y) const uint SIZE_Y = 1;
layout(constant_id = BAKE_SPEC_SIZE_Z) const uint SIZE_Z = 1;

// The density (the halo volume of bake_interface.h "Crossing lists") through a texel view (much faster scattered reads than a storage buffer on lavapipe).
layout(binding = 0) uniform samplerBuffer density_texels;
#define TRANSFER_DENSITY(i) texelFetch(density_texels, int(i)).r
layout(std430, binding = 1) readonly buffer DirectionBuffer { vec4 directions[]; };
// transmittance[n * voxel_count + v] for voxel voxel_indices[voxel_begin + v] and direction n.
layout(std430, binding = 2) writeonly buffer TransmittanceBuffer { float transmittance[]; };
// The voxels traced, ascending (bake/include/pelt/bake/visibility.h): hidden ones are skipped.
layout(std430, binding = 3) readonly buffer IndexBuffer { uint voxel_indices[]; };
// The crossing lists (bake_interface.h) through texel views too: entries as RG32I (the path length's
// bits in y), exits as R32UI.
layout(binding = 4) uniform isamplerBuffer crossing_texels;
layout(std430, binding = 5) readonly buffer RangeBuffer { CrossingRange crossing_ranges[]; };
layout(binding = 6) uniform usamplerBuffer exit_texels;
Crossing fetch_crossing(uint i) {
    const ivec2 c = texelFetch(crossing_texels, int(i)).xy;
    return Crossing(c.x, intBitsToFloat(c.y));
}
#define TRANSFER_CROSSING(i) fetch_crossing(i)
#define TRANSFER_EXIT(i) texelFetch(exit_texels, int(i)).r

#include "common/transfer.h"

layout(push_constant) uniform Push { TransferParams params; };

void main() {
    const uint first_local = gl_GlobalInvocationID.x * TRANSFER_TRACE_VOXELS;
    if (first_local >= params.voxel_count) {
        return;
    }
    TransferParams p = params;
    p.size_x = SIZE_X;
    p.size_y = SIZE_Y;
    p.size_z = SIZE_Z;
    // The invocation's voxels (the last one repeated past the chunk's end; those copies are not written).
    uint voxel[TRANSFER_TRACE_VOXELS];
    int start[TRANSFER_TRACE_VOXELS];
    [[unroll]] for (uint q = 0u; q < TRANSFER_TRACE_VOXELS; ++q) {
        voxel[q] = voxel_indices[p.voxel_begin + min(first_local + q, p.voxel_count - 1u)];
        start[q] = transfer_walk_start(p, voxel[q]);
    }
    const uint first = gl_GlobalInvocationID.y * p.batch;
    const uint last = min(first + p.batch, p.direction_count);
    for (uint n = first; n < last; ++n) {
        // The voxels' lists: the direction's (flat slab), or each voxel's level's (curved), usually one
        // list for all four (a level holds size_x * size_y consecutive voxels).
        uint list[TRANSFER_TRACE_VOXELS];
        [[unroll]] for (uint q = 0u; q < TRANSFER_TRACE_VOXELS; ++q) {
            list[q] = transfer_range_index(p, n, voxel[q]);
        }
        bool one_list = true;
        [[unroll]] for (uint q = 1u; q < TRANSFER_TRACE_VOXELS; ++q) {
            one_list = one_list && list[q] == list[0];
        }
        const bool upward = directions[n].z > 0.0;
        if (!one_list) {
            // Voxels on two levels of a curved slab: each walks its own list (transfer_walk, the CPU twin's
            // one-voxel walk).
            [[unroll]] for (uint q = 0u; q < TRANSFER_TRACE_VOXELS; ++q) {
                if (first_local + q < p.voxel_count) {
                    transmittance[n * p.voxel_count + first_local + q] =
                        transfer_walk(p, crossing_ranges[list[q]], upward, voxel[q]);
                }
            }
            continue;
        }
        const CrossingRange r = crossing_ranges[list[0]];
        uint count[TRANSFER_TRACE_VOXELS];
        uint longest = 0u;
        [[unroll]] for (uint q = 0u; q < TRANSFER_TRACE_VOXELS; ++q) {
            count[q] = transfer_walk_count(p, r, upward, voxel[q]);
            longest = max(longest, count[q]);
        }
        // transfer_walk for each voxel, sharing the entry fetches: a voxel whose walk has ended adds
        // 0 x its own start density, which leaves its sum unchanged.
        float optical[TRANSFER_TRACE_VOXELS];
        [[unroll]] for (uint q = 0u; q < TRANSFER_TRACE_VOXELS; ++q) {
            optical[q] = 0.0;
        }
        for (uint e = 0u; e < longest; ++e) {
            const Crossing c = TRANSFER_CROSSING(r.begin + e);
            [[unroll]] for (uint q = 0u; q < TRANSFER_TRACE_VOXELS; ++q) {
                const bool on = e < count[q];
                optical[q] += TRANSFER_DENSITY(uint(on ? start[q] + c.offset : start[q])) * (on ? c.path : 0.0);
            }
        }
        [[unroll]] for (uint q = 0u; q < TRANSFER_TRACE_VOXELS; ++q) {
            if (first_local + q < p.voxel_count) {
                transmittance[n * p.voxel_count + first_local + q] = transfer_walk_result(p, r, optical[q]);
            }
        }
    }
}
