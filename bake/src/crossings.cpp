// The crossing lists: the direct traversal of shaders/common/transfer.h without the densities.
#include "crossings.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "pelt/core/error.h"

namespace pelt::bake {
namespace {

// One direction's walk, appended to `lists`; mirrors transfer_transmittance step for step.
void add_direction(const shader::TransferParams& p, glm::vec3 d, CrossingLists& lists) {
    shader::CrossingRange range{uint32_t(lists.crossings.size()), 0, uint32_t(lists.exits.size()), 0};
    if (d.z < 0.0f && p.below_open == 0u) {
        lists.ranges.push_back(range); // count 0: every downward ray reaches the opaque skin
        return;
    }
    const glm::vec3 cell(p.tile / float(p.size_x), p.tile / float(p.size_y), p.height / float(p.size_z));
    const glm::vec3 ad = glm::abs(d);
    const glm::vec3 delta(ad.x > 0.0f ? cell.x / ad.x : shader::TRANSFER_NEVER,
                          ad.y > 0.0f ? cell.y / ad.y : shader::TRANSFER_NEVER,
                          ad.z > 0.0f ? cell.z / ad.z : shader::TRANSFER_NEVER);
    const int step_x = d.x > 0.0f ? 1 : -1;
    const int step_y = d.y > 0.0f ? 1 : -1;
    const int step_z = d.z > 0.0f ? 1 : -1;
    const int size_x = int(p.size_x);
    const int size_y = int(p.size_y);
    const int size_z = int(p.size_z);
    const int halo_row = 2 * size_x;
    const int halo_level = 4 * size_x * size_y;
    glm::vec3 crossings(0.0f);
    float t = 0.0f;
    int x = 0; // offsets from the start cell, x and y reduced to [0, size)
    int y = 0;
    int z = 0; // signed
    for (uint32_t steps = 1;; ++steps) {
        const glm::vec3 t_cross = (crossings + 0.5f) * delta;
        const float t_face = std::min(t_cross.x, std::min(t_cross.y, t_cross.z));
        const bool on_x = t_cross.x == t_face;
        const bool on_y = !on_x && t_cross.y == t_face;
        const float t_next = std::min(t_face, p.max_distance);
        lists.crossings.push_back({x + y * halo_row + z * halo_level, t_next - t});
        t = t_next;
        if (on_x) {
            x = (x + step_x + size_x) % size_x;
            crossings.x += 1.0f;
        } else if (on_y) {
            y = (y + step_y + size_y) % size_y;
            crossings.y += 1.0f;
        } else {
            z += step_z;
            crossings.z += 1.0f;
            // The entries before this one are what a ray walks that leaves after |dz| levels.
            lists.exits.push_back(uint32_t(lists.crossings.size()) - range.begin);
        }
        if (t_face >= p.max_distance || std::abs(z) >= size_z || steps >= p.max_steps) {
            break;
        }
    }
    range.count = uint32_t(lists.crossings.size()) - range.begin;
    range.exit_count = uint32_t(lists.exits.size()) - range.exit_begin;
    lists.ranges.push_back(range);
}

} // namespace

std::vector<float> halo_density(const shader::TransferParams& params, std::span<const float> density) {
    const size_t nx = params.size_x;
    const size_t ny = params.size_y;
    const size_t nz = params.size_z;
    std::vector<float> halo(4 * nx * ny * nz);
    for (size_t k = 0; k < nz; ++k) {
        for (size_t j = 0; j < 2 * ny; ++j) {
            const float* source = &density[(k * ny + j % ny) * nx];
            float* row = &halo[(k * 2 * ny + j) * 2 * nx];
            std::copy_n(source, nx, row);
            std::copy_n(source, nx, row + nx);
        }
    }
    return halo;
}

CrossingLists build_crossings(const shader::TransferParams& params, std::span<const glm::vec3> directions,
                              uint64_t max_entries) {
    CrossingLists lists;
    lists.ranges.reserve(directions.size());
    for (const glm::vec3& d : directions) {
        add_direction(params, d, lists);
        if (lists.crossings.size() > max_entries) {
            throw Error("transfer: the crossing lists of transfer.directions " +
                        std::to_string(directions.size()) + " with transfer.max_distance " +
                        std::to_string(params.max_distance) + " need more than " +
                        std::to_string(max_entries) + " entries (" +
                        std::to_string(max_entries * sizeof(shader::Crossing) >> 20) +
                        " MiB); lower either (docs/bake.md \"Limits\")");
        }
    }
    return lists;
}

} // namespace pelt::bake
