#pragma once

// Grooming maps (docs/characters.md "Grooming"): where the fur is shorter or thinner, painted as an image
// over the model's texture layout (the base colour texture's coordinates, Mesh::color_uvs), so a face,
// paws or eyes can get short fur or none.

#include <cstdint>
#include <filesystem>
#include <vector>

#include <glm/vec2.hpp>

#include "pelt/engine/mesh.h"

namespace pelt::engine {

// texels[y * width + x] = (length scale, density scale), each in [0, 1], row 0 at the top (v = 0, as glTF
// texture coordinates).
struct GroomMap {
    uint32_t width = 0;
    uint32_t height = 0;
    std::vector<glm::vec2> texels;
};

// The most texels a grooming map may have per side, checked from the image header before its pixels are
// read: 16384 (a 2 GiB float map).
inline constexpr uint32_t kMaxGroomSide = 16384;

// Reads a PNG, EXR or any image OpenImageIO reads: one channel scales both length and density; two or more
// channels give the length in the first (red) and the density in the second (green). Every value must be
// finite and in [0, 1] (8- and 16-bit images are, as normalised integers). Throws pelt::Error naming the
// file and, for a bad value, the texel.
GroomMap load_groom_map(const std::filesystem::path& path);

// Sets mesh.groom: the map sampled bilinearly (repeating, as the texture layout does) at each vertex's
// color_uvs (uvs when it has none). Per vertex: a mark narrower than a triangle blurs over it. Throws
// pelt::Error for an empty map.
void apply_groom(Mesh& mesh, const GroomMap& map);

} // namespace pelt::engine
