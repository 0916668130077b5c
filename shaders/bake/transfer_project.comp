#version 460
// SH transfer, pass 2: c_i = 4 pi / N sum_n T(w_n) Y_i(w_n) per voxel, TRANSFER_PROJECT_VOXELS voxels per
// invocation, with the basis values of each direction tabulated (basis[n * COEFFS + i]). Same order of
// operations as transfer::run_cpu. The SH is
// written in the order of the traced voxels (voxel_begin + local); the host scatters it.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/bake_interface.h"

layout(local_size_x = TRANSFER_GROUP_SIZE) in;
layout(constant_id = BAKE_SPEC_BANDS) const int BANDS = 5;
const int COEFFS = BANDS * BANDS;

layout(std430, binding = 0) readonly buffer TransmittanceBuffer { float transmittance[]; };
layout(std430, binding = 1) readonly buffer BasisBuffer { float basis[]; };
layout(std430, binding = 2) writeonly buffer ShBuffer { float sh[]; };

layout(push_constant) uniform Push { TransferParams params; };

void main() {
    const uint first_local = gl_GlobalInvocationID.x * TRANSFER_PROJECT_VOXELS;
    if (first_local >= params.voxel_count) {
        return;
    }
    // The invocation's voxels: a basis value read once serves all of them (on lavapipe a storage-buffer
    // read is a loop over the lanes). Past the chunk's end the last voxel is repeated, not written.
    uint local[TRANSFER_PROJECT_VOXELS];
    [[unroll]] for (uint q = 0u; q < TRANSFER_PROJECT_VOXELS; ++q) {
        local[q] = min(first_local + q, params.voxel_count - 1u);
    }
    float c[TRANSFER_PROJECT_VOXELS][COEFFS];
    [[unroll]] for (uint q = 0u; q < TRANSFER_PROJECT_VOXELS; ++q) {
        [[unroll]] for (int i = 0; i < COEFFS; ++i) {
            c[q][i] = 0.0;
        }
    }
    // The only counted loop: N <= 32768 iterations (the coefficient loops are unrolled). Adding t x Y
    // with t = 0 leaves a sum unchanged, so the voxels need not skip together the way the CPU twin does.
    for (uint n = 0; n < params.direction_count; ++n) {
        float t[TRANSFER_PROJECT_VOXELS];
        bool any = false;
        [[unroll]] for (uint q = 0u; q < TRANSFER_PROJECT_VOXELS; ++q) {
            t[q] = transmittance[n * params.voxel_count + local[q]];
            any = any || t[q] != 0.0;
        }
        if (!any) {
            continue;
        }
        [[unroll]] for (int i = 0; i < COEFFS; ++i) {
            const float y = basis[n * COEFFS + i];
            [[unroll]] for (uint q = 0u; q < TRANSFER_PROJECT_VOXELS; ++q) {
                c[q][i] += t[q] * y;
            }
        }
    }
    [[unroll]] for (uint q = 0u; q < TRANSFER_PROJECT_VOXELS; ++q) {
        if (first_local + q < params.voxel_count) {
            const uint index = params.voxel_begin + first_local + q;
            [[unroll]] for (int i = 0; i < COEFFS; ++i) {
                sh[index * COEFFS + i] = params.weight * c[q][i];
            }
        }
    }
}
