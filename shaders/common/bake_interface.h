// The GPU interface of the three bake stages: push constants, buffer element layouts and workgroup
// sizes, shared by shaders/bake/*.comp and bake/src/*.cpp. All members are 4-byte scalars or vec2
// (std430 and C++ agree; the C++ side static_asserts sizes and offsets in shaders/common/cxx.h).
#ifndef PELT_BAKE_INTERFACE_H
#define PELT_BAKE_INTERFACE_H

#include "polyglot.h"

// Specialization constant ids of the bake shaders (each shader declares those it uses).
PELT_CONST int BAKE_SPEC_BANDS = 0;  // the transfer's bands L
PELT_CONST int BAKE_SPEC_SIZE_X = 1; // the volume's size in voxels
PELT_CONST int BAKE_SPEC_SIZE_Y = 2;
PELT_CONST int BAKE_SPEC_SIZE_Z = 3;
PELT_CONST int BAKE_SPEC_BAND = 4; // zh_fit.comp: the one band l >= 1 a pipeline fits

PELT_CONST uint VOXELIZE_GROUP_SIZE = 64;
PELT_CONST uint TRANSFER_GROUP_SIZE = 64; // both transfer kernels: 64 voxels of a chunk
PELT_CONST uint ZH_FIT_GROUP_SIZE = 64;

// Voxel v = (i, j, k) is element (k * size_y + j) * size_x + i of every per-voxel buffer: a level k
// is one contiguous size_x * size_y image, row j, column i.

// One hair: a tapered, parabolically curled cylinder standing on the skin (docs/bake.md "Voxelize").
// Its axis at height z in [0, tip_height] is root + curl * (z / tip_height)^2 and its radius there is
// base_radius * (1 - z / tip_height). curl is the tip's horizontal displacement (direction times amount).
// value and hue are the hair's tint (docs/bake.md "Tint"): its brightness factor (times the params'
// root-to-tip gradient) and hue shift in turns.
struct Hair {
    vec2 root;
    vec2 curl;
    float base_radius;
    float tip_height;
    float value;
    float hue;
};

struct VoxelizeParams {
    uint size_x;
    uint size_y;
    uint size_z;
    uint planes;  // horizontal planes per voxel for the box filter
    float tile;   // tile width in x and y
    float height; // volume height (z extent)
    uint hair_count;
    uint voxel_begin; // first voxel of this dispatch
    uint voxel_count; // voxels in this dispatch
    float root_value; // hair.tint: the value factor at a hair's root (z = 0) and at its tip, linear between
    float tip_value;
    uint pad0;
};

struct TransferParams {
    uint size_x;
    uint size_y;
    uint size_z;
    uint direction_count;
    float tile;
    float height;
    float extinction;    // r in T = exp(-r sum rho l), per unit length
    float optical_limit; // stop once r * sum rho l exceeds this (T below min_transmittance): T = 0
    float max_distance;  // stop after this path length; the rest of the path is treated as empty
    uint below_open;     // 0: the skin is opaque (T = 0 for rays heading down); 1: open, as in the paper
    uint voxel_begin;
    uint voxel_count;
    float weight;   // 4 pi / N, the quadrature weight
    uint max_steps; // voxel steps after which a ray stops (transfer_max_steps: never reached first)
    uint batch;     // directions traced by one invocation of transfer_trace.comp
    uint pad0;
};

PELT_CONST uint ZH_MODE_PAPER = 0;
PELT_CONST uint ZH_MODE_REFINED = 1;

struct ZhFitParams {
    uint voxel_begin;
    uint voxel_count;
    uint candidate_count;
    uint mode;            // ZH_MODE_PAPER or ZH_MODE_REFINED
    float candidate_step; // angular spacing of the candidates, radians: the refinement's first step
    uint pad0;
    uint pad1;
    uint pad2;
};

#endif
