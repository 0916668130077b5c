#pragma once

#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>

#include "pelt/bake/config.h"

namespace pelt::bake {

// One generated hair (docs/bake.md "Voxelize"): axis at height z is root + curl (z / tip_height)^2,
// radius base_radius (1 - z / tip_height). Its tint (docs/bake.md "Tint"): value, a brightness factor
// > 0 that the config's root-to-tip gradient multiplies, and hue, a hue shift in turns, |hue| <= 0.5;
// (1, 0) is neutral.
struct HairSpec {
    glm::vec2 root;
    glm::vec2 curl;
    float base_radius;
    float tip_height;
    float value = 1.0f;
    float hue = 0.0f;
};

// The PCG32 stream (Pcg32's second argument) of the hairs' tints, seeded with hair.seed like the
// geometry's stream (PCG32's default stream) but independent of it: "tint" in ASCII. Drawing the tints
// leaves every hair's geometry, hence every density, transfer and lobe, as it was without them.
inline constexpr uint64_t hair_tint_stream = 0x74696e74;

// The config's hairs, coat by coat, from a PCG32 stream seeded with hair.seed: the same seed gives the
// same hairs on every machine and for both backends. The tints come from the hair_tint_stream stream of
// the same seed, two draws per hair in the same order: value = uniform(1 - value_jitter, 1 + value_jitter),
// then hue = uniform(-hue_jitter, hue_jitter).
std::vector<HairSpec> generate_hairs(const BakeConfig& config);

} // namespace pelt::bake
