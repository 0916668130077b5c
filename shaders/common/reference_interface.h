// The GPU interface of the reference renderer's light pass (shaders/render/reference_light.comp,
// engine/src/reference_gpu.cpp, docs/accuracy.md "The light integral on the GPU"): the scene and medium as
// the pass sees them, the push constants and the workgroup size. vec4s first, then 4-byte scalars, so that
// std430 and C++ agree (static_asserts in shaders/common/cxx.h).
#ifndef PELT_REFERENCE_INTERFACE_H
#define PELT_REFERENCE_INTERFACE_H

// One workgroup per query point; its invocations share the light directions (invocation i takes directions
// i, i + REFERENCE_GROUP_SIZE, ...), so at 1025 sources each runs at most 5 light rays: a bounded share of
// lavapipe's loop budget (bake/include/pelt/bake/limits.h).
PELT_CONST uint REFERENCE_GROUP_SIZE = 256u;
// The fur intervals one light ray can hold. In exact arithmetic at most 4 (a line meets each torus at most
// 4 times: at most 8 boundary points); the float tracer can split an interval where a ray grazes the fur's
// outer surface (its height, computed in float, crosses 1 back and forth), which the default torus showed
// at 48 x 36 pixels with 4. Past this the pass refuses the point.
PELT_CONST uint REFERENCE_MAX_INTERVALS = 16u;

PELT_CONST uint REFERENCE_PLANE = 0u;
PELT_CONST uint REFERENCE_SPHERE = 1u;
PELT_CONST uint REFERENCE_TORUS = 2u;

// Bit flags of a result's w: what made the pass give up on a light ray (the host refuses the image).
PELT_CONST uint REFERENCE_LOOP_BUDGET_EXCEEDED = 1u;
PELT_CONST uint REFERENCE_TOO_MANY_INTERVALS = 2u;

struct ReferenceLightParams {
    vec4 cell;    // xyz: the volume's cell size (tile / size_x, tile / size_y, height / size_z); w: height
    vec4 surface; // plane: (size, 0, 0, 0); sphere: (radius, 0, 0, 0); torus: (major, minor, 0, 0)
    vec4 fur;     // x: fur length (world), yz: tiling, w: transfer.extinction
    vec4 march;   // x: step (voxels per volume axis), y: nominal chord, z: shortest chord (world); w unused
    vec4 limits;  // x: optical-depth cut -ln(min_transmittance) / extinction (volume units, inf for none);
                  // y: the bounding sphere's radius; z: the torus tracer's epsilon (world); w unused
    uint size_x;
    uint size_y;
    uint size_z;
    uint kind;           // REFERENCE_PLANE, REFERENCE_SPHERE or REFERENCE_TORUS
    uint bilinear;       // 1: the shells' bilinear density; 0: the voxel containing the point
    uint below_open;     // transfer.below == open
    uint empty;          // every density 0
    int top_empty_level; // the levels from this one up hold no density
    uint source_count;   // directional lights, then environment directions
    uint loop_budget;    // loop iterations one invocation may run
    uint pad0;
    uint pad1;
};

// Queries first .. first + count - 1 of the query buffer in this dispatch.
struct ReferenceLightPush {
    uint first;
    uint count;
    uint groups_x; // the dispatch's workgroups in x; query = first + group.x + group.y * groups_x
    uint pad0;
};

#endif
