#version 460
// ZH fit: one invocation per voxel for the pipeline's band l >= 1; the lanes of a workgroup are 64 voxels
// of the chunk. The math is common/zh.h, shared with zh_fit::run_cpu; the candidates' basis
// values are tabulated (candidate_basis[k * COEFFS + i]).
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/bake_interface.h"

layout(local_size_x = ZH_FIT_GROUP_SIZE) in;
layout(constant_id = BAKE_SPEC_BANDS) const int BANDS = 5;
// The band this pipeline fits: a specialization constant, so the band's loops fold to their exact trip
// counts (no masked-off work for m > l, and a small shader that compiles fast). One pipeline per band.
layout(constant_id = BAKE_SPEC_BAND) const int BAND = 1;
const int COEFFS = BANDS * BANDS;
const int LOBE_FLOATS = 1 + 4 * (BANDS - 1);

layout(std430, binding = 0) readonly buffer ShBuffer { float sh[]; };
layout(std430, binding = 1) readonly buffer CandidateBuffer { vec4 candidates[]; };
// Through a texel view: every lane reads the same candidate, which a storage buffer turns into a
// per-lane loop on lavapipe and a texel fetch into one gather (docs/bake.md "Performance").
layout(binding = 2) uniform samplerBuffer candidate_basis_texels;
#define ZH_CANDIDATE_BASIS(i) texelFetch(candidate_basis_texels, int(i)).r
layout(std430, binding = 3) writeonly buffer LobeBuffer { float lobes[]; };

// The shared math reaches the buffers above as globals.
#include "common/zh.h"

layout(push_constant) uniform Push { ZhFitParams params; };

void main() {
    const uint local = gl_GlobalInvocationID.x;
    const int l = BAND;
    if (local >= params.voxel_count) {
        return;
    }
    const uint index = params.voxel_begin + local;
    if (l == 1) {
        lobes[index * LOBE_FLOATS] = sqrt(4.0 * PELT_PI) * sh[index * COEFFS];
    }
    if (l >= BANDS) {
        return; // BANDS = 1: the one pipeline writes band 0 only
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
