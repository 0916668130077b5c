#version 460
// SH transfer, pass 1: transmittances, one invocation per (voxel, batch of `batch` directions); the lanes
// of a workgroup are 64 voxels of the chunk tracing the same direction, whose paths are nearly alike. The
// traversal is common/transfer.h, shared with transfer::run_cpu. The batch amortises the per-invocation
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

// The density through a texel view (much faster scattered reads than a storage buffer on lavapipe).
layout(binding = 0) uniform samplerBuffer density_texels;
#define TRANSFER_DENSITY(i) texelFetch(density_texels, int(i)).r
layout(std430, binding = 1) readonly buffer DirectionBuffer { vec4 directions[]; };
// transmittance[n * voxel_count + v] for voxel voxel_indices[voxel_begin + v] and direction n.
layout(std430, binding = 2) writeonly buffer TransmittanceBuffer { float transmittance[]; };
// The voxels traced, ascending (bake/include/pelt/bake/visibility.h): hidden ones are skipped.
layout(std430, binding = 3) readonly buffer IndexBuffer { uint voxel_indices[]; };

#include "common/transfer.h"

layout(push_constant) uniform Push { TransferParams params; };

void main() {
    const uint local = gl_GlobalInvocationID.x;
    if (local >= params.voxel_count) {
        return;
    }
    TransferParams p = params;
    p.size_x = SIZE_X;
    p.size_y = SIZE_Y;
    p.size_z = SIZE_Z;
    const uint voxel = voxel_indices[p.voxel_begin + local];
    const uint first = gl_GlobalInvocationID.y * p.batch;
    const uint last = min(first + p.batch, p.direction_count);
    for (uint n = first; n < last; ++n) {
        transmittance[n * p.voxel_count + local] = transfer_transmittance(p, voxel, directions[n].xyz);
    }
}
