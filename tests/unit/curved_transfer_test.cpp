// The curved transfer (BakeConfig::transfer.curvature, docs/bake.md "Curvature"): the per-level crossing
// lists of a slab bent over a sphere against an independent quadrature of the curved volume path, the
// rays that meet the skin or pass over it, and the bake's walk against the reference renderer's exact
// light on the sphere (an independent implementation of the same shell space).
#include "crossings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include <glm/glm.hpp>

#include "pelt/bake/config.h"
#include "pelt/bake/limits.h"
#include "pelt/core/error.h"
#include "pelt/engine/reference.h"
#include "support/synthetic_bake.h"

namespace {

namespace pb = pelt::bake;
namespace ps = pelt::shader;

constexpr double kPi = 3.14159265358979323846;

ps::TransferParams curved_params(uint32_t nx, uint32_t ny, uint32_t nz, float tile, float height) {
    ps::TransferParams p{};
    p.size_x = nx;
    p.size_y = ny;
    p.size_z = nz;
    p.tile = tile;
    p.height = height;
    p.extinction = 32.0f;
    p.optical_limit = 3.0e38f;
    p.max_distance = 8.0f;
    p.per_level = 1u;
    pb::BakeConfig config;
    config.volume.size = {nx, ny, nz};
    config.volume.tile = tile;
    config.volume.height = height;
    config.transfer.max_distance = p.max_distance;
    p.max_steps = uint32_t(pb::transfer_max_steps(config));
    return p;
}

// The volume path of the curve from height z0 along d until it leaves [0, height], by Simpson's rule on
// |dq/dt| from central differences of curved_shell_point; negative when it meets the skin first.
double quadrature_path(glm::dvec3 d, double z0, double rho, double height) {
    const double b = (rho + z0) * d.z;
    const double r0 = rho + z0;
    const double skin = b * b - (r0 * r0 - rho * rho);
    if (d.z < 0.0 && skin > 0.0) {
        return -1.0;
    }
    const double outer = rho + height;
    const double t_end = -b + std::sqrt(b * b - (r0 * r0 - outer * outer));
    const int n = 20000;
    double sum = 0.0;
    for (int i = 0; i <= n; ++i) {
        const double t = t_end * i / n;
        const double h = 1e-6 * t_end;
        const glm::dvec3 a = pb::curved_shell_point(d, z0, rho, std::max(0.0, t - h));
        const glm::dvec3 c = pb::curved_shell_point(d, z0, rho, std::min(t_end, t + h));
        const double speed = glm::length(c - a) / (std::min(t_end, t + h) - std::max(0.0, t - h));
        sum += speed * (i == 0 || i == n ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0));
    }
    return sum * t_end / n / 3.0;
}

// Each level's list adds up to the curved path's length (a homogeneous medium sees exp(-r rho path)); a
// ray aimed below the tangent plane passes over the skin from high enough up and meets it from low down,
// where the list is empty (T = 0 over the opaque skin); along the normal the path is the flat one.
TEST(CurvedTransfer, ListsFollowTheBentSlab) {
    const ps::TransferParams p = curved_params(16, 16, 8, 1.0f, 0.5f);
    const float curvature = 0.1f; // rho = height / 0.1 = 5 volume units
    const double rho = p.height / curvature;
    const std::vector<glm::vec3> directions = {glm::vec3(0, 0, 1), glm::normalize(glm::vec3(1, 0.3f, 0.5f)),
                                               glm::normalize(glm::vec3(-0.2f, 1, 0.1f)),
                                               glm::normalize(glm::vec3(1, 0, -0.05f)),
                                               glm::normalize(glm::vec3(0.3f, -1, -0.4f))};
    const pb::CrossingLists lists = pb::build_crossings(p, directions, pb::max_crossing_entries, curvature);
    ASSERT_EQ(lists.ranges.size(), directions.size() * p.size_z);
    int over_the_skin = 0;
    int into_the_skin = 0;
    double worst = 0.0;
    for (size_t n = 0; n < directions.size(); ++n) {
        for (uint32_t k = 0; k < p.size_z; ++k) {
            const ps::CrossingRange r = lists.ranges[n * p.size_z + k];
            const double z0 = (k + 0.5) * p.height / p.size_z;
            const double expected = quadrature_path(glm::dvec3(directions[n]), z0, rho, p.height);
            double sum = 0.0;
            for (uint32_t e = 0; e < r.count; ++e) {
                sum += lists.crossings[r.begin + e].path;
            }
            if (expected < 0.0) {
                EXPECT_EQ(r.count, 0u) << "direction " << n << " level " << k;
                ++into_the_skin;
                continue;
            }
            over_the_skin += directions[n].z < 0.0f ? 1 : 0;
            worst = std::max(worst, std::abs(sum - expected) / expected);
            EXPECT_NEAR(sum, expected, 1e-5 * expected + 1e-6) << "direction " << n << " level " << k;
        }
    }
    // Straight up from level k: exactly height - z0.
    for (uint32_t k = 0; k < p.size_z; ++k) {
        const ps::CrossingRange r = lists.ranges[k];
        double sum = 0.0;
        for (uint32_t e = 0; e < r.count; ++e) {
            sum += lists.crossings[r.begin + e].path;
        }
        EXPECT_NEAR(sum, p.height - (k + 0.5) * p.height / p.size_z, 1e-6);
    }
    EXPECT_GT(over_the_skin, 0);
    EXPECT_GT(into_the_skin, 0);
    std::printf("curved lists against the quadrature: worst relative path error %.2e\n", worst);
    // A curvature outside [0, 1] is refused by name.
    EXPECT_THROW(pb::build_crossings(p, directions, pb::max_crossing_entries, 1.5f), pelt::Error);
}

// The bake's walk over a curved list against the reference renderer's exact light ray on the sphere
// (nearest density: the bake's medium): radius 1, fur L = pi H / 32 long, tiled so that the volume is
// isotropic at the equator (tiling.x tile = 2 pi H / L = 64, tiling.y tile = pi H / L = 32), so the bent
// slab of curvature L / R is that sphere's shell space there. Rays in the planes of the equator and of the
// meridian follow the sphere's coordinate lines, where its uv map is the exponential map: the two agree to
// float rounding and the reference's quarter-voxel chords (measured 3.8e-5 at most).
TEST(CurvedTransfer, WalkMatchesTheReferenceOnTheSphere) {
    const uint32_t nx = 16, ny = 16, nz = 8;
    pelt::bake::BakeResult bake = pelt::test::blank_bake({nx, ny, nz}, 3);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float& rho : bake.density) {
        rho = u(rng) < 0.5f ? 0.0f : 0.2f * u(rng);
    }
    const float tile = bake.config.volume.tile;
    const float height = bake.config.volume.height;
    // pi H / 32: the tiling is then 64 x 32 whole tiles and a tile's corner sits on the equator.
    const float fur_length = float(kPi * height / 32.0);
    pelt::engine::ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("sphere");
    scene.fur_length = fur_length;
    scene.tiling =
        glm::vec2(float(2.0 * kPi * height / (fur_length * tile)), float(kPi * height / (fur_length * tile)));
    pelt::engine::ReferenceOptions options;
    options.density = pelt::engine::DensityFilter::nearest;
    options.min_transmittance = 0.0f;
    options.light_step = 0.25f;
    const pelt::engine::ReferenceRenderer reference(scene, bake, options);

    ps::TransferParams p = curved_params(nx, ny, nz, tile, height);
    p.extinction = bake.config.transfer.extinction;
    const float curvature = fur_length / 1.0f;
    std::vector<glm::vec3> directions;
    for (int a = -8; a <= 8; ++a) {
        const float c = std::cos(float(a) * 0.19f);
        const float s = std::sin(float(a) * 0.19f);
        directions.push_back(glm::vec3(c, 0.0f, s));  // east and up or down
        directions.push_back(glm::vec3(-c, 0.0f, s)); // west
        directions.push_back(glm::vec3(0.0f, c, s));  // north
        directions.push_back(glm::vec3(0.0f, -c, s)); // south
    }
    const pb::CrossingLists lists = pb::build_crossings(p, directions, pb::max_crossing_entries, curvature);
    const std::vector<float> halo = pb::halo_density(p, bake.density);
    // Voxels of the first row of the tile whose corner is at v = 1/2 (the equator), ten tiles east of the
    // uv seam (the fractional tiling's seam is out of every ray's reach): voxel (i, 0, k)'s centre.
    double worst = 0.0;
    int compared = 0;
    for (uint32_t k = 0; k < nz; k += 3) {
        for (uint32_t j = 0; j < 1; ++j) {
            for (uint32_t i = 0; i < nx; i += 3) {
                const uint32_t index = (k * ny + j) * nx + i;
                const double uu = (10.0 + (i + 0.5) / nx) / scene.tiling.x;
                const double vv = (16.0 + (j + 0.5) / ny) / scene.tiling.y;
                const glm::dvec3 x = reference.world_point(uu, vv, (k + 0.5) / nz);
                const glm::dvec3 n = reference.skin_normal(x);
                const glm::dvec3 east = glm::normalize(glm::cross(glm::dvec3(0, 0, 1), n));
                const glm::dvec3 north = glm::cross(n, east);
                for (size_t d = 0; d < directions.size(); ++d) {
                    const glm::dvec3 w = double(directions[d].x) * east + double(directions[d].y) * north +
                                         double(directions[d].z) * n;
                    const double expected = reference.transmittance(x, w);
                    const ps::CrossingRange r = lists.ranges[ps::transfer_range_index(p, uint32_t(d), index)];
                    const double got =
                        ps::transfer_walk(halo.data(), lists.crossings.data(), lists.exits.data(), p, r,
                                          directions[d].z > 0.0f, index);
                    worst = std::max(worst, std::abs(got - expected));
                    EXPECT_NEAR(got, expected, 2e-4) << "voxel " << index << " direction " << d;
                    compared += expected > 0.0 && expected < 1.0 ? 1 : 0;
                }
            }
        }
    }
    EXPECT_GT(compared, 100);
    std::printf("curved walk vs the reference's sphere: %d partial rays, max |dT| %.2e\n", compared, worst);
}

} // namespace
