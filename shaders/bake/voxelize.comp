#version 460
// Voxelize: one invocation per voxel; the math is common/voxelize.h, shared with voxelize::run_cpu.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/bake_interface.h"

layout(local_size_x = VOXELIZE_GROUP_SIZE) in;
// The volume size as specialization constants: index arithmetic divides by constants (multiplies).
layout(constant_id = BAKE_SPEC_SIZE_X) const uint SIZE_X = 1;
layout(constant_id = BAKE_SPEC_SIZE_Y) const uint SIZE_Y = 1;
layout(constant_id = BAKE_SPEC_SIZE_Z) const uint SIZE_Z = 1;

// Hairs and bin entries through texel views: the lanes of a SIMD group read the same entry, which a
// storage buffer turns into a per-lane loop on lavapipe and a texel fetch into one gather
// (docs/bake.md "Performance"). A Hair is two RGBA32F texels (bake_interface.h: 32 bytes).
layout(binding = 0) uniform samplerBuffer hair_texels;
layout(binding = 1) uniform usamplerBuffer bin_texels;
layout(std430, binding = 2) readonly buffer BinOffsetBuffer { uint bin_offsets[]; };
layout(std430, binding = 3) writeonly buffer DensityBuffer { float density[]; };
// Per voxel (value, hue), the same index as the density.
layout(std430, binding = 4) writeonly buffer TintBuffer { vec2 tint[]; };
// Per voxel the hair direction (x, y), the same index.
layout(std430, binding = 5) writeonly buffer DirectionBuffer { vec2 direction[]; };

Hair voxelize_fetch_hair(uint i) {
    const vec4 a = texelFetch(hair_texels, int(2u * i));
    const vec4 b = texelFetch(hair_texels, int(2u * i + 1u));
    Hair hair;
    hair.root = a.xy;
    hair.curl = a.zw;
    hair.base_radius = b.x;
    hair.tip_height = b.y;
    hair.value = b.z;
    hair.hue = b.w;
    return hair;
}
#define VOXELIZE_HAIR(i) voxelize_fetch_hair(i)
#define VOXELIZE_BIN_ENTRY(n) texelFetch(bin_texels, int(n)).r

// The shared math reaches the buffers above as globals.
#include "common/voxelize.h"

layout(push_constant) uniform Push { VoxelizeParams params; };

void main() {
    const uint local = gl_GlobalInvocationID.x;
    if (local >= params.voxel_count) {
        return;
    }
    // Invocations run level-fastest (g = column * size_z + k): the lanes of a SIMD group are levels of
    // one voxel column, so they walk the same bin of hairs in step.
    VoxelizeParams p = params;
    p.size_x = SIZE_X;
    p.size_y = SIZE_Y;
    p.size_z = SIZE_Z;
    const uint g = p.voxel_begin + local;
    const uint k = g % SIZE_Z;
    const uint column = g / SIZE_Z;
    const uint index = k * SIZE_X * SIZE_Y + column;
    const VoxelizeVoxel voxel = voxelize_voxel(p, index);
    density[index] = voxel.density;
    tint[index] = voxel.tint;
    direction[index] = voxel.direction;
}
