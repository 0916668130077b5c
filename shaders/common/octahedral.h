// Octahedral encoding of unit vectors (Cigolle et al. 2014, "A Survey of Efficient Representations for
// Independent Unit Vectors"), written once for GLSL and C++ (docs/rendering.md "Fur textures and
// precision"). The lobe axes are stored this way instead of as polar angles, whose resolution collapses
// at the poles (docs/conventions.md "Octahedral encoding").
//
// The sphere is projected onto the octahedron |x| + |y| + |z| = 1 and the lower half is folded over the
// upper one, giving a point of the square [-1, 1]^2. Quantised as SNORM (q / (2^(bits-1) - 1)), 0 and
// +-1 are exact, so the poles (0, 0, 1) -> (0, 0) and (0, 0, -1) -> (+-1, +-1) survive quantisation.
// The fur's axes lie on the upper hemisphere, i.e. inside the diamond |u| + |v| <= 1, where bilinear
// filtering of the encoded coordinates never crosses a fold.
#ifndef PELT_OCTAHEDRAL_H
#define PELT_OCTAHEDRAL_H

#include "polyglot.h"

// +1 or -1, never 0 (GLSL's sign(0) is 0, which would collapse the fold at the axes).
PELT_FN vec2 oct_sign_not_zero(vec2 v) {
    return vec2(v.x >= 0.0f ? 1.0f : -1.0f, v.y >= 0.0f ? 1.0f : -1.0f);
}

// A unit (or any non-zero) vector to [-1, 1]^2.
PELT_FN vec2 oct_encode(vec3 n) {
    const vec2 p = vec2(n.x, n.y) / (abs(n.x) + abs(n.y) + abs(n.z));
    if (n.z >= 0.0f) {
        return p;
    }
    return (vec2(1.0f) - abs(vec2(p.y, p.x))) * oct_sign_not_zero(p);
}

// A point of [-1, 1]^2 back to a unit vector (Rune Stubbe's branch-free unfold).
PELT_FN vec3 oct_decode(vec2 e) {
    vec3 n = vec3(e.x, e.y, 1.0f - abs(e.x) - abs(e.y));
    const float t = clamp(-n.z, 0.0f, 1.0f);
    n.x += n.x >= 0.0f ? -t : t;
    n.y += n.y >= 0.0f ? -t : t;
    return normalize(n);
}

// The SNORM integers (held in floats) nearest to e for `bits` bits per component, as a texture stores them.
// floor(x + 0.5) rather than round(): GLSL leaves round()'s halfway cases to the implementation.
PELT_FN vec2 oct_quantize(vec2 e, int bits) {
    const float scale = float((1 << (bits - 1)) - 1);
    return floor(clamp(e, vec2(-1.0f), vec2(1.0f)) * scale + vec2(0.5f));
}

// What sampling an SNORM texture returns for the integers q (Vulkan's SNORM conversion).
PELT_FN vec2 oct_dequantize(vec2 q, int bits) {
    const float scale = float((1 << (bits - 1)) - 1);
    return max(q / scale, vec2(-1.0f));
}

#endif
