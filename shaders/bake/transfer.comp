#version 460
// SH transfer: one invocation per voxel, looping over the directions. The traversal is
// common/transfer.h, shared with Transfer::run_cpu; the basis values of each direction are tabulated.
#extension GL_GOOGLE_include_directive : require

#include "common/bake_interface.h"

layout(local_size_x = TRANSFER_GROUP_SIZE) in;
layout(constant_id = 0) const int BANDS = 5;
const int COEFFS = BANDS * BANDS;

layout(std430, binding = 0) readonly buffer DensityBuffer { float density[]; };
layout(std430, binding = 1) readonly buffer DirectionBuffer { vec4 directions[]; };
layout(std430, binding = 2) readonly buffer BasisBuffer { float basis[]; };
layout(std430, binding = 3) writeonly buffer ShBuffer { float sh[]; };

// The shared math reaches the buffers above as globals.
#include "common/transfer.h"

layout(push_constant) uniform Push { TransferParams params; };

void main() {
    const uint local = gl_GlobalInvocationID.x;
    if (local >= params.voxel_count) {
        return;
    }
    const uint index = params.voxel_begin + local;
    float c[COEFFS];
    for (int i = 0; i < COEFFS; ++i) {
        c[i] = 0.0;
    }
    for (uint n = 0; n < params.direction_count; ++n) {
        const float t = transfer_transmittance(params, index, directions[n].xyz);
        if (t == 0.0) {
            continue;
        }
        for (int i = 0; i < COEFFS; ++i) {
            c[i] += t * basis[n * COEFFS + i];
        }
    }
    for (int i = 0; i < COEFFS; ++i) {
        sh[index * COEFFS + i] = params.weight * c[i];
    }
}
