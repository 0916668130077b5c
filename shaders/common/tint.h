// The per-hair colour variation baked into the fur (docs/bake.md "Tint"), applied to the fur's base colour:
// written once for GLSL (the shell shader) and C++ (tests, CPU references).
//
// A voxel's tint is (value, hue): a brightness factor value > 0 and a hue shift in turns, |hue| <= 0.5,
// neutral (1, 0). The hue shift rotates the linear RGB colour c about the grey axis k = (1, 1, 1) / sqrt(3)
// by theta = 2 pi hue (Rodrigues' rotation formula):
//   c' = c cos(theta) + (k x c) sin(theta) + k (k . c) (1 - cos(theta))
// where k x c = (b - g, r - b, g - r) / sqrt(3) and k (k . c) = m (1, 1, 1), m = (r + g + b) / 3 the grey
// part of c. A positive hue turns red towards green and green towards blue (a third of a turn maps
// (r, g, b) to (b, r, g)). The rotation keeps the grey part m (so the channel sum r + g + b, and greys
// themselves, are unchanged) and the distance from the grey axis (the chroma); it is the identity at
// hue 0 and at a whole turn.
#ifndef PELT_TINT_H
#define PELT_TINT_H

#include "polyglot.h"

// The rotation alone, without clamping: c' above for theta = 2 pi hue.
PELT_FN vec3 fur_hue_rotate(vec3 c, float hue) {
    const float theta = 2.0f * PELT_PI * hue;
    const float cos_t = cos(theta);
    const float sin_t = sin(theta);
    const float grey = (c.r + c.g + c.b) / 3.0f;
    const vec3 cross_k = vec3(c.b - c.g, c.r - c.b, c.g - c.r) / sqrt(3.0f);
    return c * cos_t + cross_k * sin_t + vec3(grey * (1.0f - cos_t));
}

// The tinted base colour: the hue rotation of `albedo` by tint.y turns, times the value tint.x.
// The rotation can go negative: it keeps a colour's grey part m and its distance rho from the grey axis,
// and a channel reaches m - rho sqrt(2/3) at some angle, below 0 for saturated colours (pure red rotated
// by a sixth of a turn is (2/3, 2/3, -1/3)). So the result is clamped at 0 per channel, which changes
// nothing for the colours whose rotation stays non-negative (all of them at hue 0, and every colour with
// rho sqrt(2/3) <= m at any hue), and tint.x > 0 keeps the sign.
PELT_FN vec3 fur_tint(vec3 albedo, vec2 tint) {
    return max(fur_hue_rotate(albedo, tint.y) * tint.x, vec3(0.0f));
}

#endif
