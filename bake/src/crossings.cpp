// The crossing lists: the direct traversal of shaders/common/transfer.h without the densities.
#include "crossings.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <string>

#include <glm/glm.hpp>

#include "pelt/core/error.h"
#include "pelt/core/parallel.h"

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

// The cells of the straight volume segment a -> b (absolute volume coordinates), in order, with the length
// inside each: calls cell(ix, iy, iz, length) per piece (iz unclamped).
template <class Cell>
void segment_cells(glm::dvec3 a, glm::dvec3 b, glm::dvec3 cell, Cell&& emit) {
    const glm::dvec3 d = b - a;
    const double length = glm::length(d);
    if (!(length > 0.0)) {
        return;
    }
    const glm::dvec3 c = a / cell;
    const glm::dvec3 dc = d / cell;
    int n[3] = {int(std::floor(c.x)), int(std::floor(c.y)), int(std::floor(c.z))};
    double next[3];
    double advance[3];
    int step[3];
    for (int k = 0; k < 3; ++k) {
        step[k] = dc[k] > 0.0 ? 1 : -1;
        advance[k] = dc[k] != 0.0 ? 1.0 / std::abs(dc[k]) : std::numeric_limits<double>::infinity();
        next[k] = dc[k] > 0.0   ? (n[k] + 1 - c[k]) * advance[k]
                  : dc[k] < 0.0 ? (c[k] - n[k]) * advance[k]
                                : std::numeric_limits<double>::infinity();
    }
    double s = 0.0; // fraction of the segment done
    while (s < 1.0) {
        const int k = next[0] <= next[1] && next[0] <= next[2] ? 0 : (next[1] <= next[2] ? 1 : 2);
        const double s_next = std::min(next[k], 1.0);
        emit(n[0], n[1], n[2], (s_next - s) * length);
        s = s_next;
        if (s < 1.0) {
            n[k] += step[k];
            next[k] += advance[k];
        }
    }
}

// One direction's list from one level over the bent slab (build_crossings' curvature), appended.
void add_curved(const shader::TransferParams& p, glm::vec3 direction, uint32_t level, double rho,
                CrossingLists& lists) {
    shader::CrossingRange range{uint32_t(lists.crossings.size()), 0, uint32_t(lists.exits.size()), 0};
    const glm::dvec3 cell(double(p.tile) / p.size_x, double(p.tile) / p.size_y, double(p.height) / p.size_z);
    const double height = p.height;
    const double z0 = (level + 0.5) * cell.z;
    const glm::dvec3 d = glm::normalize(glm::dvec3(direction));
    // Where the straight ray from P0 = (0, 0, rho + z0) meets the spheres of radius rho (the skin) and
    // rho + height (the fur's top): |P0 + t d|^2 = r^2, t^2 + 2 b t + c = 0.
    const double b = (rho + z0) * d.z;
    const double r0 = rho + z0;
    const double skin_disc = b * b - (r0 * r0 - rho * rho);
    const bool hits_skin = d.z < 0.0 && skin_disc > 0.0;
    const double t_skin = hits_skin ? -b - std::sqrt(skin_disc) : 0.0;
    const double outer = rho + height;
    const double t_top = -b + std::sqrt(b * b - (r0 * r0 - outer * outer));
    if (hits_skin && p.below_open == 0u) {
        lists.ranges.push_back(range); // count 0: the ray reaches the opaque skin
        return;
    }
    const double t_end = hits_skin ? t_skin : t_top;
    // Chords of at most an eighth of the smallest cell in volume space: the curve's sagitta over one, about
    // chord^2 / (8 rho), is cell / (512 rho) of a cell (1.1e-5 at the sphere's curvature 0.087 on the
    // default volume, 1.2e-4 at curvature 1).
    const double chord = 0.125 * std::min({cell.x, cell.y, cell.z});
    const glm::dvec3 start(0.5 * cell.x, 0.5 * cell.y, 0.0);
    const int size_x = int(p.size_x);
    const int size_y = int(p.size_y);
    const int halo_row = 2 * size_x;
    const int halo_level = 4 * size_x * size_y;
    double travelled = 0.0; // volume path so far, against max_distance
    bool done = false;
    glm::dvec3 q0 = start + curved_shell_point(d, z0, rho, 0.0);
    double t0 = 0.0;
    int last_cell[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
    while (!done && t0 < t_end) {
        // Steps in t of at most `chord` of volume path (the lateral map stretches by at most rho / rho).
        const double t1 = std::min(t_end, t0 + chord);
        glm::dvec3 q1 = start + curved_shell_point(d, z0, rho, t1);
        q1.z = std::clamp(q1.z, 0.0, height);
        segment_cells(q0, q1, cell, [&](int ix, int iy, int iz, double length) {
            if (done) {
                return;
            }
            const double piece = std::min(length, double(p.max_distance) - travelled);
            const int k = std::clamp(iz, 0, int(p.size_z) - 1);
            if (ix == last_cell[0] && iy == last_cell[1] && k == last_cell[2]) {
                lists.crossings.back().path += float(piece);
            } else {
                if (lists.crossings.size() - range.begin >= p.max_steps) {
                    done = true;
                    return;
                }
                const int x = ((ix % size_x) + size_x) % size_x;
                const int y = ((iy % size_y) + size_y) % size_y;
                lists.crossings.push_back({x + y * halo_row + (k - int(level)) * halo_level, float(piece)});
                last_cell[0] = ix;
                last_cell[1] = iy;
                last_cell[2] = k;
            }
            travelled += piece;
            done = travelled >= double(p.max_distance);
        });
        q0 = q1;
        t0 = t1;
    }
    range.count = uint32_t(lists.crossings.size()) - range.begin;
    lists.ranges.push_back(range);
}

} // namespace

glm::dvec3 curved_shell_point(glm::dvec3 d, double z0, double rho, double t) {
    const glm::dvec3 p(t * d.x, t * d.y, rho + z0 + t * d.z);
    const double horizontal = std::hypot(p.x, p.y);
    const double angle = std::atan2(horizontal, p.z);
    const double lateral = horizontal > 0.0 ? rho * angle / horizontal : 0.0;
    return {p.x * lateral, p.y * lateral, glm::length(p) - rho};
}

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
                              uint64_t max_entries, float curvature) {
    if (!(curvature >= 0.0f && curvature <= 1.0f)) {
        throw Error("transfer: transfer.curvature must be in [0, 1] (fur length / radius), got " +
                    std::to_string(curvature));
    }
    if ((curvature > 0.0f) != (params.per_level != 0u)) {
        throw Error("transfer: per-level crossing lists go with a curvature > 0");
    }
    CrossingLists lists;
    lists.ranges.reserve(directions.size() * (curvature > 0.0f ? params.size_z : 1u));
    const auto too_many = [&] {
        return Error("transfer: the crossing lists of transfer.directions " +
                     std::to_string(directions.size()) + " with transfer.max_distance " +
                     std::to_string(params.max_distance) + " need more than " + std::to_string(max_entries) +
                     " entries (" + std::to_string(max_entries * sizeof(shader::Crossing) >> 20) +
                     " MiB); lower either (docs/bake.md \"Limits\")");
    };
    if (curvature > 0.0f) {
        // Z lists per direction: built in parallel, a block of directions at a time (each into its own
        // lists, appended in order, so the result does not depend on the threads and the memory check
        // comes after each block).
        const double rho = double(params.height) / double(curvature);
        constexpr size_t block = 64;
        for (size_t first = 0; first < directions.size(); first += block) {
            const size_t count = std::min(block, directions.size() - first);
            std::vector<CrossingLists> parts(count);
            pelt::parallel_for(count, 1, [&](size_t begin, size_t end) {
                for (size_t i = begin; i < end; ++i) {
                    for (uint32_t level = 0; level < params.size_z; ++level) {
                        add_curved(params, directions[first + i], level, rho, parts[i]);
                    }
                }
            });
            for (const CrossingLists& part : parts) {
                const uint32_t base = uint32_t(lists.crossings.size());
                for (shader::CrossingRange range : part.ranges) {
                    range.begin += base;
                    range.exit_begin = uint32_t(lists.exits.size());
                    lists.ranges.push_back(range);
                }
                lists.crossings.insert(lists.crossings.end(), part.crossings.begin(), part.crossings.end());
            }
            if (lists.crossings.size() > max_entries) {
                throw too_many();
            }
        }
        return lists;
    }
    for (const glm::vec3& d : directions) {
        add_direction(params, d, lists);
        if (lists.crossings.size() > max_entries) {
            throw too_many();
        }
    }
    return lists;
}

} // namespace pelt::bake
