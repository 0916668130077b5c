#version 460
// ZH fit: one invocation per (voxel, band l >= 1); the lanes of a workgroup are 64 voxels of the chunk
// with the same band. The math is common/zh.h, shared with zh_fit::run_cpu; the candidates' basis
// values are tabulated (candidate_basis[k * COEFFS + i]).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/bake_interface.h"

layout(local_size_x = ZH_FIT_GROUP_SIZE) in;
layout(constant_id = 0) const int BANDS = 5;
const int COEFFS = BANDS * BANDS;
const int LOBE_FLOATS = 1 + 4 * (BANDS - 1);

layout(std430, binding = 0) readonly buffer ShBuffer { float sh[]; };
layout(std430, binding = 1) readonly buffer CandidateBuffer { vec4 candidates[]; };
layout(std430, binding = 2) readonly buffer CandidateBasisBuffer { float candidate_basis[]; };
layout(std430, binding = 3) writeonly buffer LobeBuffer { float lobes[]; };

// The shared math reaches the buffers above as globals.
#include "common/zh.h"

layout(push_constant) uniform Push { ZhFitParams params; };

void main() {
    const uint local = gl_GlobalInvocationID.x;
    const int l = int(gl_GlobalInvocationID.y) + 1;
    if (local >= params.voxel_count) {
        return;
    }
    const uint index = params.voxel_begin + local;
    if (l == 1) {
        lobes[index * LOBE_FLOATS] = sqrt(4.0 * PELT_PI) * sh[index * COEFFS];
    }
    if (l >= BANDS) {
        return; // BANDS = 1: the dispatch's one row writes band 0 only
    }
    float f[SH_MAX_BAND_WIDTH];
    [[unroll]] for (int k = 0; k < SH_MAX_BAND_WIDTH; ++k) {
        f[k] = k < 2 * l + 1 ? sh[index * COEFFS + l * l + k] : 0.0;
    }
    const vec4 lobe = zh_fit_band(params, COEFFS, l, f);
    const uint o = index * LOBE_FLOATS + 1 + 4 * (l - 1);
    lobes[o] = lobe.w;
    lobes[o + 1] = lobe.x;
    lobes[o + 2] = lobe.y;
    lobes[o + 3] = lobe.z;
}
