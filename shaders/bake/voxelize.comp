#version 460
// Voxelize: one invocation per voxel; the math is common/voxelize.h, shared with Voxelize::run_cpu.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/bake_interface.h"

layout(local_size_x = VOXELIZE_GROUP_SIZE) in;

layout(std430, binding = 0) readonly buffer HairBuffer { Hair hairs[]; };
layout(std430, binding = 1) readonly buffer BinHairBuffer { uint bin_hairs[]; };
layout(std430, binding = 2) readonly buffer BinOffsetBuffer { uint bin_offsets[]; };
layout(std430, binding = 3) writeonly buffer DensityBuffer { float density[]; };

// The shared math reaches the buffers above as globals.
#include "common/voxelize.h"

layout(push_constant) uniform Push { VoxelizeParams params; };

void main() {
    const uint local = gl_GlobalInvocationID.x;
    if (local >= params.voxel_count) {
        return;
    }
    const uint index = params.voxel_begin + local;
    density[index] = voxelize_density(params, index);
}
