#include "pelt/engine/fur_layout.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "pelt/core/error.h"

namespace pelt::engine {

float default_fur_length(const Mesh& mesh) {
    if (mesh.positions.empty()) {
        return 0.0f;
    }
    const Bounds bounds = mesh_bounds(mesh);
    // 5% of the radius of the bounding box's sphere.
    constexpr float fur_fraction_of_radius = 0.05f;
    return fur_fraction_of_radius * 0.5f * glm::length(bounds.max - bounds.min);
}

std::vector<float> fur_vertex_curvatures(const Mesh& mesh) {
    return vertex_mean_curvatures(mesh, default_fur_length(mesh));
}

FurLayout default_fur_layout(const Mesh& mesh, float tile, float height) {
    if (mesh.positions.empty()) {
        throw Error("default_fur_layout: the mesh has no positions");
    }
    if (!(tile > 0.0f && height > 0.0f && std::isfinite(tile) && std::isfinite(height))) {
        throw Error("default_fur_layout: tile and height must be finite and > 0");
    }
    FurLayout layout;
    layout.fur_length = default_fur_length(mesh);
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

std::vector<float> default_bend_curvatures(const Mesh& mesh, float fur_length,
                                           std::span<const float> vertex_curvatures) {
    const float single = default_curvature(mesh, fur_length);
    if (!vertex_curvatures.empty() && vertex_curvatures.size() != mesh.positions.size()) {
        throw Error("default_bend_curvatures: " + std::to_string(vertex_curvatures.size()) +
                    " vertex curvatures for a mesh of " + std::to_string(mesh.positions.size()) +
                    " vertices");
    }
    const std::vector<float> computed =
        vertex_curvatures.empty() ? fur_vertex_curvatures(mesh) : std::vector<float>{};
    const std::span<const float> h =
        vertex_curvatures.empty() ? std::span<const float>(computed) : vertex_curvatures;
    // Each vertex's k = groomed length times H, weighted by a third of its faces' areas; ungroomed
    // vertices (length scale 0) carry no fur.
    std::vector<std::pair<float, double>> weighted;
    std::vector<double> area(mesh.positions.size(), 0.0);
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const uint32_t v[3] = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
        if (v[0] >= area.size() || v[1] >= area.size() || v[2] >= area.size()) {
            continue;
        }
        const glm::dvec3 p0(mesh.positions[v[0]]);
        const double third = glm::length(glm::cross(glm::dvec3(mesh.positions[v[1]]) - p0,
                                                    glm::dvec3(mesh.positions[v[2]]) - p0)) /
                             6.0;
        for (const uint32_t i : v) {
            area[i] += third;
        }
    }
    double total = 0.0;
    for (size_t i = 0; i < area.size(); ++i) {
        const float length = fur_length * (mesh.groom.empty() ? 1.0f : mesh.groom[i].x);
        const float k = length * h[i];
        if (area[i] > 0.0 && length > 0.0f && std::isfinite(k)) {
            weighted.emplace_back(k, area[i]);
            total += area[i];
        }
    }
    if (!(total > 0.0)) {
        return {single};
    }
    std::sort(weighted.begin(), weighted.end());
    // The k below which `fraction` of the furry area lies.
    const auto quantile = [&](double fraction) {
        double below = 0.0;
        for (const auto& [k, a] : weighted) {
            below += a;
            if (below >= fraction * total) {
                return k;
            }
        }
        return weighted.back().first;
    };
    float low = std::clamp(quantile(default_bend_tail), 0.0f, 1.0f);
    float high = std::clamp(quantile(1.0 - default_bend_tail), 0.0f, 1.0f);
    if (!(high <= default_bend_ratio * low)) {
        // Too wide a range for the blend, linear in k, to follow: the ratio's span about the median (in
        // the geometric sense), inside the range; a median of 0 or below keeps the one bend.
        const float median = std::clamp(quantile(0.5), 0.0f, 1.0f);
        if (!(median > 0.0f)) {
            return {single};
        }
        const float half_span = std::sqrt(default_bend_ratio);
        low = std::max(low, median / half_span);
        high = std::min(high, median * half_span);
    }
    if (!(high - low > default_bend_spread * high)) {
        return {single};
    }
    return {low, high};
}

std::vector<bake::BakeConfig> default_fur_bends(const Mesh& mesh, std::optional<float> fur_length,
                                                std::span<const float> vertex_curvatures) {
    const bake::BakeConfig single = default_fur_config(mesh, fur_length);
    const float length = fur_length
                             ? *fur_length
                             : default_fur_layout(mesh, single.volume.tile, single.volume.height).fur_length;
    std::vector<bake::BakeConfig> bends;
    for (const float k : default_bend_curvatures(mesh, length, vertex_curvatures)) {
        bends.push_back(single);
        bends.back().transfer.curvature = k;
    }
    return bends;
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
