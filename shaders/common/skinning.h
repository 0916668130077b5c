// Linear blend skinning of one vertex (docs/characters.md "Skinning"), written once for
// shaders/render/skin.comp and its CPU twin engine::skin_cpu; and the GPU layouts of the skinning pass.
#ifndef PELT_SKINNING_H
#define PELT_SKINNING_H

#include "polyglot.h"

PELT_CONST int SKIN_GROUP = 64;         // skin.comp's workgroup: vertices per group
PELT_CONST int SKIN_MAX_INFLUENCES = 8; // two glTF influence sets
PELT_CONST int SKIN_MAX_JOINTS = 1024;  // palette entries: 1024 mat4 = 64 KiB, vkCmdUpdateBuffer's limit

// One vertex of the shell renderer's geometry stream and of the skinning pass's input and output
// (std430; vertex binding 0 reads xyz of position and normal and xyzw of tangent): position.w and
// normal.w unused, tangent.w the handedness +-1.
struct SkinVertex {
    vec4 position;
    vec4 normal;
    vec4 tangent;
};

// The influences of one vertex: eight 16-bit palette indices, two per uint (low half first), and their
// weights, summing to 1.
struct SkinInfluence {
    uvec4 joints;
    vec4 weights0;
    vec4 weights1;
};

struct SkinParams {
    uint vertex_count;
    uint pad0;
    uint pad1;
    uint pad2;
};

// The matrix of cofactors of m's upper 3x3, det(m) m^-T: the inverse transpose up to a factor, without a
// division, so a normal maps through it even where m is singular (to zero there).
PELT_FN mat3 skin_cofactor(mat3 m) {
    return mat3(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]));
}

// The palette index of influence k (0 .. 7).
PELT_FN uint skin_joint(uvec4 packed_joints, int k) {
    const uint word = packed_joints[k / 2];
    return (k % 2) == 0 ? (word & 0xffffu) : (word >> 16u);
}

// A unit vector orthogonal to the unit vector n (Duff et al., "Building an Orthonormal Basis,
// Revisited", JCGT 2017), for a skinned tangent that the blend turned onto the normal.
PELT_FN vec3 skin_any_orthogonal(vec3 n) {
    const float s = n.z >= 0.0f ? 1.0f : -1.0f;
    const float a = -1.0f / (s + n.z);
    const float b = n.x * n.y * a;
    return vec3(1.0f + s * n.x * n.x * a, s * b, -s * n.x);
}

// The vertex `v` moved by the blended matrix m = sum_k w_k palette[j_k]: the position by m; the normal by
// sign(det) times the cofactor matrix (the inverse transpose's direction), normalised (+z where m
// collapses it: such a vertex bounds no area); the tangent by m, made orthogonal to the new normal and
// normalised (any orthogonal unit vector where nothing is left across the normal); the handedness negated
// where m mirrors (det < 0), as the index order of a mirrored rigid part is (docs/characters.md).
PELT_FN SkinVertex skin_vertex(SkinVertex v, mat4 m) {
    const mat3 linear = mat3(m);
    const mat3 cof = skin_cofactor(linear);
    const float det = dot(linear[0], cof[0]);
    const float handed = det < 0.0f ? -1.0f : 1.0f;
    SkinVertex o;
    o.position = vec4(vec3(m * vec4(vec3(v.position), 1.0f)), 1.0f);
    const vec3 n = handed * (cof * vec3(v.normal));
    const float n_length = length(n);
    const vec3 unit_n = n_length > 0.0f ? n / n_length : vec3(0.0f, 0.0f, 1.0f);
    o.normal = vec4(unit_n, 0.0f);
    const vec3 t = linear * vec3(v.tangent);
    const vec3 across = t - unit_n * dot(unit_n, t);
    const float t_length = length(across);
    // Below a millionth of the tangent's own length the direction is rounding noise.
    const vec3 unit_t = t_length > 1e-6f * length(t) ? across / t_length : skin_any_orthogonal(unit_n);
    o.tangent = vec4(unit_t, handed * (v.tangent.w < 0.0f ? -1.0f : 1.0f));
    return o;
}

#endif
