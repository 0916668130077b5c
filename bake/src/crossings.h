#pragma once

// Crossing lists of the transfer stage (docs/bake.md "Crossing lists"): for each direction, the cells a
// ray from a voxel centre crosses, as offsets from its start cell, and the path length inside each. The
// lists are the same for every voxel, so they are built once per bake and each voxel's transmittance
// becomes a walk over its direction's list (transfer_walk in shaders/common/transfer.h).

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

#include "common/cxx.h"

namespace pelt::bake {

struct CrossingLists {
    std::vector<shader::Crossing> crossings;   // every direction's entries, one after the other
    std::vector<shader::CrossingRange> ranges; // one per direction
    std::vector<uint32_t> exits;               // per direction: the first entry of each |dz|
};

// The most crossing entries a bake keeps (8 bytes each, 512 MiB). A list is at most transfer_max_steps
// long and ends once the ray has left every level, so only configs far beyond any that bakes in hours
// come near it (the default needs about 0.1 % of it); beyond it, build_crossings throws pelt::Error
// naming transfer.directions and transfer.max_distance, before the memory grows further.
inline constexpr uint64_t max_crossing_entries = uint64_t(1) << 26;

// The density tiled 2 x 2 in x and y, the volume transfer_walk reads (bake_interface.h "Crossing lists").
std::vector<float> halo_density(const shader::TransferParams& params, std::span<const float> density);

// The lists for `directions` under `params` (TransferParams: size, tile, height, max_distance, max_steps,
// below_open). Each entry's length is computed with the same float operations, in the same order, as
// transfer_transmittance's direct traversal, and a list ends where that traversal would stop for the
// start level that goes farthest (it leaves through the top or the bottom from every level, reaches
// max_distance, or takes max_steps steps).
// `max_entries` is the limit (a test lowers it).
//
// With curvature k > 0 (BakeConfig::transfer.curvature, params.per_level = 1) the slab is bent over a sphere
// of radius rho = height / k volume units (docs/bake.md "Curvature"), and a ray's cells depend on the level
// it starts from: one list per direction and level, ranges[n * size_z + level], each ending where that
// level's ray leaves through the top (count 0 where it meets the opaque skin; below open, where it leaves
// through the bottom), reaches max_distance of volume path, or takes max_steps entries.
CrossingLists build_crossings(const shader::TransferParams& params, std::span<const glm::vec3> directions,
                              uint64_t max_entries = max_crossing_entries, float curvature = 0.0f);

// The curved shell space of a level's ray (exposed for tests): the volume point, relative to the start
// voxel's centre at height z0 (volume units above the skin), of the straight ray from there along d
// (unit, in the surface frame: x, y along the tile, z the normal) after a path t, over a sphere of radius
// rho: the height |P| - rho of P = (0, 0, rho + z0) + t d, and the lateral offset rho * angle(P, P0)
// along P's horizontal direction (the sphere's exponential map, as uv runs along a lat-long sphere's
// equator and meridians).
glm::dvec3 curved_shell_point(glm::dvec3 d, double z0, double rho, double t);

} // namespace pelt::bake
