#pragma once

// Directional lights shaded per fragment through the transfer refitted where a light can arrive
// (docs/rendering.md "Direct lights", shaders/common/direct_light.h): the fit's per-level matrices.

#include <array>
#include <cstdint>
#include <vector>

#include <glm/vec4.hpp>

#include <glm/vec2.hpp>

#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"

namespace pelt::engine {

// The rows of one level's fit (shader::DIRECT_FIT_ROWS vec4, layout in shaders/common/direct_light.h).
using DirectLightFit = std::array<glm::vec4, 17>;

// lambda of shaders/common/direct_light.h: the fit's weight on the directions no light arrives from,
// relative to those it does. 1 is the SH transfer itself, 0 the fit over the light's directions alone; 0.1
// measured best of 0, 0.02, 0.05, 0.1, 0.2 and 0.3 against the exact transmittance over the default fur's
// voxels on the plane and the bent sphere (docs/accuracy.md "Direct lights").
inline constexpr float direct_light_off_cap_weight = 0.1f;

// The skin's horizon z0 seen from level `level`'s voxel centres: bake::light_horizon (pelt/bake/direct_map.h,
// its formula there). Throws pelt::Error for a level outside the config's volume.size[2].
float direct_light_horizon(const bake::BakeConfig& config, uint32_t level);

// The fit rows for a fur of `bands` bands (1 .. 8) over the cap of directions whose cosine with the normal is
// above `horizon` (-1 <= horizon < 1), with weight `off_cap_weight` (lambda, 0 .. 1) off it: D of
// shaders/common/direct_light.h (from W's m = 0 block) and the horizon, the rest 0. Throws pelt::Error for
// arguments outside those ranges.
DirectLightFit direct_light_fit(uint32_t bands, float horizon,
                                float off_cap_weight = direct_light_off_cap_weight);

// Every level's rows, level-major (volume.size[2] * shader::DIRECT_FIT_ROWS vec4), for the config's bands and
// each level's horizon: what the shell renderer reads per fragment (FurAsset::direct_fit).
std::vector<glm::vec4> direct_light_fit_table(const bake::BakeConfig& config,
                                              float off_cap_weight = direct_light_off_cap_weight);

// The fur's column per level k: (C(k / Z), C((k + 1) / Z)), C(z) the fraction of the fur's mean optical
// depth along the normal below height z (the tile's mean density per level, summed from the skin up, over
// the whole column's), linear within a level, 0 .. 1; every level (0, 0) for a fur without density. What
// the open edges take the direct lights' transmittance over (shaders/common/direct_light.h
// direct_edge_transmittance; in the fit rows' row DIRECT_COLUMN_ROW, FurAsset::direct_fit). Throws
// pelt::Error when the density's size is not the config's voxel count.
std::vector<glm::vec2> fur_column(const bake::BakeResult& bake);

} // namespace pelt::engine
