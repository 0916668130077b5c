#version 460
// The fins' selection pass (docs/rendering.md "Fins"): one invocation per edge of a draw tests it against
// the camera with fin_silhouette (shaders/common/fin_interface.h) on the geometry stream as the frame
// draws it (skinned or not), and the silhouette edges are compacted into the draw's range of the selection
// list in edge order, their count into the draw's indirect command. The compaction is deterministic (no
// atomics), so the fins blend in the same order every frame and every run: stage 0 counts each workgroup's
// silhouette edges; stage 1 (after a barrier) sums the counts of the groups before its own for its offset
// and writes its edges there, a scan inside the group placing each one; the last group writes the total.
// CPU twin: engine::silhouette_edges_cpu.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/fin_interface.h"
#include "common/skinning.h"

layout(local_size_x = FIN_GROUP) in;

layout(std430, binding = 0) readonly buffer Edges { FinEdge edges[]; };
layout(std430, binding = 1) readonly buffer Geometry { SkinVertex geometry[]; };
layout(std430, binding = 2) writeonly buffer Selected { uint selected[]; };
// VkDrawIndirectCommand per draw: vertexCount, instanceCount, firstVertex, firstInstance.
layout(std430, binding = 3) buffer Commands { uvec4 commands[]; };
layout(std430, binding = 4) buffer GroupCounts { uint group_counts[]; };
layout(push_constant) uniform Push { FinSelectPush push; };

shared uint scan[FIN_GROUP];
shared uint sums[FIN_GROUP];

void main() {
    const uint lane = gl_LocalInvocationID.x;
    const uint group = gl_WorkGroupID.x;
    const uint i = gl_GlobalInvocationID.x;
    bool silhouette = false;
    if (i < push.edge_count) {
        const uvec4 v = edges[push.first_edge + i].vertices;
        silhouette = fin_silhouette(geometry[v.x].position.xyz, geometry[v.y].position.xyz,
                                    geometry[v.z].position.xyz, geometry[v.w].position.xyz, push.eye);
    }
    // Inclusive scan of the group's flags (Hillis-Steele, log2(FIN_GROUP) steps).
    scan[lane] = silhouette ? 1u : 0u;
    barrier();
    [[unroll]] for (uint offset = 1u; offset < uint(FIN_GROUP); offset *= 2u) {
        const uint sum = scan[lane] + (lane >= offset ? scan[lane - offset] : 0u);
        barrier();
        scan[lane] = sum;
        barrier();
    }
    const uint count = scan[FIN_GROUP - 1];
    if (push.stage == FIN_SELECT_COUNT) {
        if (lane == 0u) {
            group_counts[push.first_group + group] = count;
        }
        return;
    }
    // The groups before this one, summed over the lanes and reduced.
    uint before = 0u;
    for (uint g = lane; g < group; g += uint(FIN_GROUP)) {
        before += group_counts[push.first_group + g];
    }
    sums[lane] = before;
    barrier();
    [[unroll]] for (uint half_width = uint(FIN_GROUP) / 2u; half_width > 0u; half_width /= 2u) {
        if (lane < half_width) {
            sums[lane] += sums[lane + half_width];
        }
        barrier();
    }
    const uint base = sums[0];
    if (silhouette) {
        selected[push.first_edge + base + scan[lane] - 1u] = push.first_edge + i;
    }
    if (group == gl_NumWorkGroups.x - 1u && lane == 0u) {
        commands[push.draw].y = base + count;
    }
}
