#include "pelt/engine/fur_layout.h"

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "pelt/core/error.h"

namespace pelt::engine {

FurLayout default_fur_layout(const Mesh& mesh, float tile, float height) {
    if (mesh.positions.empty()) {
        throw Error("default_fur_layout: the mesh has no positions");
    }
    if (!(tile > 0.0f && height > 0.0f && std::isfinite(tile) && std::isfinite(height))) {
        throw Error("default_fur_layout: tile and height must be finite and > 0");
    }
    const Bounds bounds = mesh_bounds(mesh);
    FurLayout layout;
    // 5% of the radius of the bounding box's sphere.
    constexpr float fur_fraction_of_radius = 0.05f;
    layout.fur_length = fur_fraction_of_radius * 0.5f * glm::length(bounds.max - bounds.min);
    const float tile_world = layout.fur_length * tile / height;
    const glm::vec2 scale = uv_scale(mesh);
    for (int c = 0; c < 2; ++c) {
        layout.tiling[c] =
            scale[c] > 0.0f && tile_world > 0.0f ? std::max(1.0f, std::round(scale[c] / tile_world)) : 1.0f;
    }
    return layout;
}

float default_curvature(const Mesh& mesh, float fur_length) {
    const float k = fur_length * mean_curvature(mesh);
    return std::isfinite(k) ? std::clamp(k, 0.0f, 1.0f) : 0.0f;
}

bake::BakeConfig default_fur_config(const Mesh& mesh, std::optional<float> fur_length) {
    bake::BakeConfig config = bake::default_config();
    const float length = fur_length
                             ? *fur_length
                             : default_fur_layout(mesh, config.volume.tile, config.volume.height).fur_length;
    config.transfer.curvature = default_curvature(mesh, length);
    return config;
}

glm::vec2 fur_anisotropy(glm::vec2 uv_scale, glm::vec2 tiling, float fur_length, float tile, float height) {
    glm::vec2 anisotropy(1.0f);
    // Volume units per world unit: tile * tiling / uv_scale along u and v, height / fur_length along the
    // normal.
    const float normal_rate = height / fur_length;
    for (int c = 0; c < 2; ++c) {
        const float rate = tile * tiling[c] / uv_scale[c];
        if (uv_scale[c] > 0.0f && std::isfinite(rate) && normal_rate > 0.0f && std::isfinite(normal_rate)) {
            anisotropy[c] = rate / normal_rate;
        }
    }
    return anisotropy;
}

} // namespace pelt::engine
