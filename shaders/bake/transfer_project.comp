#version 460
// SH transfer, pass 2: c_i = 4 pi / N sum_n T(w_n) Y_i(w_n) per voxel, with the basis values of each
// direction tabulated (basis[n * COEFFS + i]). Same order of operations as transfer::run_cpu. The SH is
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
    const uint local = gl_GlobalInvocationID.x;
    if (local >= params.voxel_count) {
        return;
    }
    float c[COEFFS];
    [[unroll]] for (int i = 0; i < COEFFS; ++i) {
        c[i] = 0.0;
    }
    // The only counted loop: N <= 32768 iterations (the coefficient loops are unrolled).
    for (uint n = 0; n < params.direction_count; ++n) {
        const float t = transmittance[n * params.voxel_count + local];
        if (t == 0.0) {
            continue;
        }
        [[unroll]] for (int i = 0; i < COEFFS; ++i) {
            c[i] += t * basis[n * COEFFS + i];
        }
    }
    const uint index = params.voxel_begin + local;
    [[unroll]] for (int i = 0; i < COEFFS; ++i) {
        sh[index * COEFFS + i] = params.weight * c[i];
    }
}
