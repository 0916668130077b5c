#pragma once

// Pixel i of a tightly packed RGBA16F image (what engine::render_to_image returns for that format).

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include <glm/gtc/packing.hpp>
#include <glm/vec4.hpp>

namespace pelt::test {

inline glm::vec4 texel(const std::vector<std::byte>& image, size_t i) {
    uint16_t h[4];
    std::memcpy(h, &image[8 * i], 8);
    return {glm::unpackHalf1x16(h[0]), glm::unpackHalf1x16(h[1]), glm::unpackHalf1x16(h[2]),
            glm::unpackHalf1x16(h[3])};
}

} // namespace pelt::test
