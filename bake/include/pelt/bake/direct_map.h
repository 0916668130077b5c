#pragma once

// The direct-light map (docs/bake.md "Direct-light map"): per voxel the transmittance towards an M x M grid
// of directions over the cap a directional light can arrive from, laid out by shaders/common/direct_light.h's
// direct_map_encode. The renderer reads it for its directional lights instead of the SH transfer refitted.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"

namespace pelt::bake {

// The skin's horizon z0 seen from level `level`'s voxel centres: the lowest cosine with the normal at which
// the bake's light rays from there still reach the sky:
//   transfer.below open:  -1 (nothing blocks a ray);
//   the flat slab:         0 (the skin's plane);
//   curvature k > 0:       -sqrt(1 - (rho / (rho + z))^2), rho = height / k the bent slab's skin radius and
//                          z = (level + 1/2) height / Z the centre's height (docs/bake.md "Curvature"): a
//                          straight ray from there misses the skin's sphere exactly when its cosine with
//                          the normal is above that.
// Throws pelt::Error for a level outside the config's volume.size[2].
float light_horizon(const BakeConfig& config, uint32_t level);

// The map's horizon: the top level's light_horizon, the lowest of all levels'.
float direct_map_horizon(const BakeConfig& config);

// The map's M * M directions in the tangent frame, texel (a, b) at index b * M + a (empty without a map).
std::vector<glm::vec3> direct_map_directions(const BakeConfig& config);

// Level `level`'s maps as one (X M) x (Y M) image, row-major: pixel (x M + a, y M + b) is texel (a, b) of
// voxel (x, y, level), the layout of the bake file's direct.<k> parts and of the renderer's texture layers.
// Empty without a map.
std::vector<float> direct_map_level_image(const BakeResult& bake, uint32_t level);

// An M x M grid (texel b * M + a, M >= 2) read at the continuous texel coordinate t as a texture's bilinear
// filter reads it: texel centres at (a + 1/2, b + 1/2), t already within [1/2, M - 1/2] (as
// direct_map_texel clamps it). Any grid whose elements convert to double.
template <typename Grid>
double direct_map_bilinear(const Grid& grid, uint32_t m, glm::vec2 t) {
    const int n = int(m);
    const glm::vec2 s = t - 0.5f;
    const int a = std::min(int(s.x), n - 2);
    const int b = std::min(int(s.y), n - 2);
    const double fa = double(s.x) - a;
    const double fb = double(s.y) - b;
    const auto at = [&](int i, int j) { return double(grid[size_t(j) * m + size_t(i)]); };
    return (1.0 - fb) * ((1.0 - fa) * at(a, b) + fa * at(a + 1, b)) +
           fb * ((1.0 - fa) * at(a, b + 1) + fa * at(a + 1, b + 1));
}

// One voxel's map (`block`, M * M values, texel b * M + a) read towards the unit tangent-frame direction d as
// the renderer's filtered fetch reads it: direct_map_bilinear at direct_map_texel(d, horizon, M) (horizon:
// direct_map_horizon). Whether d is above its level's horizon is the caller's.
double direct_map_lookup(const float* block, uint32_t m, float horizon, glm::vec3 d);

// A map value as the bake stores it: rounded to the nearest half float (the bake file's and the renderer's
// texture format), so the CPU twin, the file and the GPU texture hold the same numbers.
float direct_map_round(float transmittance);

} // namespace pelt::bake
