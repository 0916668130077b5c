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
PELT_CONST uint TRANSFER_GROUP_SIZE = 64;    // both transfer kernels: 64 invocations
PELT_CONST uint TRANSFER_TRACE_VOXELS = 4;   // voxels per transfer_trace.comp invocation
PELT_CONST uint TRANSFER_PROJECT_VOXELS = 4; // voxels per transfer_project.comp invocation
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
    // 0: one crossing list per direction (the flat slab); 1: one per direction and level (the slab bent by
    // transfer.curvature, whose rays depend on the level they start from; transfer_range_index).
    uint per_level;
};

// Crossing lists (docs/bake.md "Crossing lists"). Seen from a voxel centre, the cells a ray of direction
// d crosses and the path length inside each are the same for every voxel: the lattice is translation-
// invariant, and x and y wrap. One list per direction, built once on the host
// (bake/src/crossings.h), turns each voxel's traversal into a gather and a dot product. The walk reads
// the density tiled 2 x 2 in x and y (the halo volume: 2 size_x by 2 size_y by size_z, voxel (i, j, k)
// at (k * 2 size_y + j) * 2 size_x + i, holding voxel (i mod size_x, j mod size_y, k)), so that a cell
// is the start cell's halo index plus one offset and no step wraps: entry k's offset is dx + dy * 2
// size_x + dz * 4 size_x size_y with dx in [0, size_x), dy in [0, size_y) (the wrapped offsets) and dz
// signed (it changes by one at a time, monotonically); path is the length inside the cell (`length` is
// a GLSL built-in).
struct Crossing {
    int offset;
    float path;
};

// One direction's list: entries [begin, begin + count) of the crossing buffer; a ray from level k walks
// the first exits[exit_begin + reach - 1] of them, where reach = size_z - k levels up (size_x * size_y
// per level) or k + 1 levels down, when reach <= exit_count, else all count. exits[m] is the first
// entry whose |dz| is m + 1. count = 0: the direction reaches the opaque skin (T = 0).
struct CrossingRange {
    uint begin;
    uint count;
    uint exit_begin;
    uint exit_count;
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
