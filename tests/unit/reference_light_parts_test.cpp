// Tests of the reference's light variants that take PRT's SH lighting apart (docs/accuracy.md "The SH
// lighting's parts"): the flat light media against the curved one and against closed forms, the diagnostic's
// light at voxel centres and its skin lit at the skin.
#include "pelt/engine/reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

#include <glm/glm.hpp>

#include "common/cxx.h"
#include "pelt/bake/config.h"
#include "pelt/bake/sampling.h"
#include "pelt/core/error.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "support/synthetic_bake.h"

namespace {

using pelt::engine::ReferenceOptions;
using pelt::engine::ReferenceRenderer;
using pelt::engine::ReferenceScene;

constexpr double kPi = 3.14159265358979323846;

// The default config's bands at `size` voxels, every density rho (support/synthetic_bake.h).
pelt::bake::BakeResult uniform_bake(uint32_t x, uint32_t y, uint32_t z, float rho) {
    return pelt::test::blank_bake({x, y, z}, pelt::bake::default_config().transfer.bands, rho);
}

pelt::bake::BakeResult random_bake(uint32_t seed) {
    pelt::bake::BakeResult bake = uniform_bake(32, 32, 16, 0.0f);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    for (float& rho : bake.density) {
        rho = uniform(rng) < 0.6f ? 0.0f : uniform(rng) * 0.5f;
    }
    return bake;
}

// The plane with its default layout for the default bake's volume.
ReferenceScene default_plane(const pelt::bake::BakeResult& bake) {
    const pelt::engine::FurLayout layout = pelt::engine::default_fur_layout(
        pelt::engine::make_plane(), bake.config.volume.tile, bake.config.volume.height);
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("plane");
    scene.fur_length = layout.fur_length;
    scene.tiling = layout.tiling;
    return scene;
}

// The plane's shell space is affine: its flat medium is the curved one, so away from the square's edges
// every light ray's transmittance is the same number by both paths, and the orthonormal frame (a rotation
// and a scale of the direction) gives the same ray on this nearly isotropic layout up to its anisotropy.
TEST(ReferenceLightParts, FlatLightOnThePlaneIsTheCurvedOne) {
    const pelt::bake::BakeResult bake = random_bake(5);
    const ReferenceScene scene = default_plane(bake);
    ReferenceOptions options;
    options.min_transmittance = 0.0f;
    const ReferenceRenderer curved(scene, bake, options);
    options.light_medium = ReferenceOptions::LightMedium::flat;
    const ReferenceRenderer flat(scene, bake, options);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> centre(0.45, 0.55);
    std::uniform_real_distribution<double> height(0.0, 1.0);
    const std::vector<glm::vec3> directions = pelt::fibonacci_sphere(200);
    double worst = 0.0;
    int open = 0;
    for (int n = 0; n < 40; ++n) {
        const glm::dvec3 x = curved.world_point(centre(rng), centre(rng), height(rng));
        const glm::dmat3 frame = flat.flat_frame(x);
        const glm::dvec3 q = curved.volume_point(curved.shell_point(x));
        for (const glm::vec3& w : directions) {
            if (w.z < 0.3f) {
                continue; // steep enough to leave through the top well inside the square
            }
            const double expected = curved.transmittance(x, glm::dvec3(w));
            const double got = flat.flat_transmittance(q, frame * glm::dvec3(w));
            worst = std::max(worst, std::abs(got - expected));
            open += expected > 0.0;
        }
    }
    EXPECT_LT(worst, 1e-9);
    EXPECT_GT(open, 1000);
    // A downward ray meets the skin.
    const glm::dvec3 x = curved.world_point(0.5, 0.5, 0.5);
    EXPECT_EQ(flat.flat_transmittance(curved.volume_point(curved.shell_point(x)),
                                      flat.flat_frame(x) * glm::dvec3(0.3, 0.0, -1.0)),
              0.0);
    // The curved medium's frame is the identity: incident() uses the world ray.
    EXPECT_EQ(curved.flat_frame(x), glm::dmat3(1.0));
}

// On the sphere in a homogeneous medium the flat slab has a closed form: a volume direction d (J w) from
// height z crosses (H - z) |d| / d_z of medium. The curved medium's oblique rays leave the fur sooner (the
// fur curves away under them), so they see more light; along the normal both are the same.
TEST(ReferenceLightParts, FlatLightOnTheSphereIsTheSlab) {
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("sphere");
    scene.fur_length = 0.0866f;
    scene.tiling = glm::vec2(29.0f, 18.0f);
    const float rho = 0.05f;
    const pelt::bake::BakeResult bake = uniform_bake(16, 16, 8, rho);
    ReferenceOptions options;
    options.min_transmittance = 0.0f;
    const ReferenceRenderer curved(scene, bake, options);
    options.light_medium = ReferenceOptions::LightMedium::flat;
    const ReferenceRenderer flat(scene, bake, options);
    options.light_medium = ReferenceOptions::LightMedium::flat_orthonormal;
    const ReferenceRenderer orthonormal(scene, bake, options);
    const double r = bake.config.transfer.extinction;
    const double big_h = bake.config.volume.height;
    for (const double v : {0.5, 0.7, 0.9}) {
        for (const double h : {0.1, 0.5, 0.9}) {
            const glm::dvec3 x = curved.world_point(0.3, v, h);
            const glm::dvec3 q = curved.volume_point(curved.shell_point(x));
            const glm::dvec3 n = curved.skin_normal(x);
            const double radial = std::exp(-r * rho * (1.0 - h) * big_h);
            EXPECT_NEAR(flat.flat_transmittance(q, flat.flat_frame(x) * n), radial, 1e-9 * radial);
            EXPECT_NEAR(orthonormal.flat_transmittance(q, orthonormal.flat_frame(x) * n), radial,
                        1e-9 * radial);
            EXPECT_NEAR(curved.transmittance(x, n), radial, 1e-9 * radial);
            // An oblique direction, 20 degrees above the tangent plane towards the east (u).
            const glm::dvec3 east = glm::normalize(glm::cross(glm::dvec3(0.0, 0.0, 1.0), n));
            const glm::dvec3 w = glm::normalize(east + std::tan(20.0 * kPi / 180.0) * n);
            const glm::dvec3 d = flat.flat_frame(x) * w;
            const double slab = std::exp(-r * rho * (big_h - q.z) * glm::length(d) / d.z);
            EXPECT_NEAR(flat.flat_transmittance(q, d), slab, 1e-9 * slab) << v << " " << h;
            // The orthonormal frame's direction: (w.T, w.B, w.N) = (cos 20, 0, sin 20).
            const glm::dvec3 e = orthonormal.flat_frame(x) * w;
            EXPECT_NEAR(e.x, std::cos(20.0 * kPi / 180.0), 1e-6);
            EXPECT_NEAR(e.y, 0.0, 1e-6);
            EXPECT_NEAR(e.z, std::sin(20.0 * kPi / 180.0), 1e-6);
            // Less fur above to curve away, the less the difference (printed).
            const double through_curved = curved.transmittance(x, w);
            std::printf("v %.1f h %.1f: curved / flat %.4f\n", v, h, through_curved / slab);
            EXPECT_GT(through_curved, (h <= 0.5 ? 1.01 : 1.001) * slab) << v << " " << h;
        }
    }
    // The poles: no frame.
    EXPECT_THROW(flat.flat_frame(glm::dvec3(0.0, 0.0, 1.05)), pelt::Error);
}

// The diagnostic's light at voxel centres: each shell's one sample becomes up to four at its level's
// voxel centres, with the bilinear weights of a texture fetch summing to the shell's weight; where the
// density does not vary across a level (so neither does the light, away from the plane's edges) the pixel
// is the same as with the light at the shell point.
TEST(ReferenceLightParts, DiagnosticLightAtVoxelCentres) {
    pelt::bake::BakeResult bake = uniform_bake(32, 32, 16, 0.0f);
    for (size_t i = 0; i < bake.density.size(); ++i) {
        bake.density[i] = 0.02f * float(1 + i / (32 * 32) % 5); // per level only
    }
    ReferenceScene scene = default_plane(bake);
    scene.lighting.lights.push_back({glm::normalize(glm::vec3(0.3f, 0.2f, 1.0f)), glm::vec3(1.0f)});
    ReferenceOptions options;
    options.shells = 16;
    const ReferenceRenderer point(scene, bake, options);
    options.shell_light_point = ReferenceOptions::ShellLightPoint::voxel_centres;
    const ReferenceRenderer centres(scene, bake, options);
    const glm::dvec3 origin(0.0123, -0.0171, 1.0);
    const glm::dvec3 direction = glm::normalize(glm::dvec3(0.2, 0.1, -1.0));
    std::vector<pelt::engine::EmissionSample> at_point;
    std::vector<pelt::engine::EmissionSample> at_centres;
    point.trace_emission(origin, direction, 0.0, 5.0, at_point);
    centres.trace_emission(origin, direction, 0.0, 5.0, at_centres);
    ASSERT_EQ(at_point.size(), 17u); // 16 shells and the skin
    EXPECT_EQ(at_centres.size(), 4 * at_point.size());
    glm::dvec3 sum_point(0.0), sum_centres(0.0);
    const glm::dvec3 cell(bake.config.volume.tile / 32.0, bake.config.volume.tile / 32.0,
                          bake.config.volume.height / 16.0);
    for (const auto& s : at_point) {
        sum_point += s.weight;
    }
    for (const auto& s : at_centres) {
        sum_centres += s.weight;
        const glm::dvec3 c = point.volume_point(point.shell_point(s.position)) / cell - 0.5;
        EXPECT_NEAR(c.x, std::round(c.x), 1e-6);
        EXPECT_NEAR(c.y, std::round(c.y), 1e-6);
        EXPECT_NEAR(c.z, std::round(c.z), 1e-6);
    }
    EXPECT_NEAR(sum_centres.x, sum_point.x, 1e-12);
    const double expected = point.trace(origin, direction, 0.0, 5.0).radiance.x;
    EXPECT_NEAR(centres.trace(origin, direction, 0.0, 5.0).radiance.x, expected, 1e-9 * expected);
    // With the density varying across each level, the light does too, and the two differ.
    const pelt::bake::BakeResult varied = random_bake(2);
    options.shell_light_point = ReferenceOptions::ShellLightPoint::shell;
    const double varied_point =
        ReferenceRenderer(scene, varied, options).trace(origin, direction, 0.0, 5.0).radiance.x;
    options.shell_light_point = ReferenceOptions::ShellLightPoint::voxel_centres;
    const double varied_centres =
        ReferenceRenderer(scene, varied, options).trace(origin, direction, 0.0, 5.0).radiance.x;
    EXPECT_GT(std::abs(varied_centres - varied_point), 1e-4 * varied_point);
}

// The diagnostic's sun through the bake's direct-light map (baked_lobes_map): a map linear in the square
// coordinate e, which the bilinear read between texel centres reproduces exactly, so the light a point
// receives from one directional light is pi E (0.45 + 0.3 e.x - 0.2 e.y) with e of the light's direction in
// the flat medium's frame; nothing from below the level's horizon; and a bake without a map is refused.
TEST(ReferenceLightParts, DiagnosticSunThroughTheDirectLightMap) {
    pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, 0.1f);
    const uint32_t m = 6;
    bake.config.transfer.direct_map = m;
    bake.direct_map.resize(bake.config.voxel_count() * m * m);
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        for (uint32_t n = 0; n < m * m; ++n) {
            const glm::vec2 e = 2.0f * (glm::vec2(float(n % m), float(n / m)) + 0.5f) / float(m) - 1.0f;
            bake.direct_map[v * m * m + n] = 0.45f + 0.3f * e.x - 0.2f * e.y;
        }
    }
    ReferenceScene scene = default_plane(bake);
    const glm::vec3 sun = glm::normalize(glm::vec3(0.3f, -0.4f, 0.8f));
    scene.lighting.lights.push_back({sun, glm::vec3(2.0f)});
    ReferenceOptions options;
    options.light_medium = ReferenceOptions::LightMedium::baked_lobes_map;
    const ReferenceRenderer reference(scene, bake, options);
    const glm::dvec3 p(0.113, -0.271, 0.5 * double(scene.fur_length)); // halfway up the fur
    const glm::dvec3 d = glm::normalize(reference.flat_frame(p) * glm::dvec3(sun));
    ASSERT_GT(d.z, 0.1);
    const glm::vec2 e = pelt::shader::direct_map_encode(glm::vec3(d), 0.0f);
    const double expected = kPi * 2.0 * (0.45 + 0.3 * double(e.x) - 0.2 * double(e.y));
    EXPECT_NEAR(reference.incident(p, false).x, expected, 1e-5 * expected);
    // A sun below the skin's plane: nothing.
    ReferenceScene below = scene;
    below.lighting.lights[0].direction = glm::normalize(glm::vec3(0.3f, -0.4f, -0.2f));
    EXPECT_EQ(ReferenceRenderer(below, bake, options).incident(p, false).x, 0.0);
    bake.direct_map.clear();
    EXPECT_THROW(ReferenceRenderer(scene, bake, options), pelt::Error);
}

// The diagnostic's skin lit at the skin: a homogeneous slab lit along the normal, the skin's light through
// the whole slab (e^-tau) instead of from level 0's centre (e^(-tau (Z - 1/2) / Z)).
TEST(ReferenceLightParts, DiagnosticSkinLitAtTheSkin) {
    const float rho = 0.3f;
    pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, rho);
    ReferenceScene scene = default_plane(bake);
    scene.albedo = glm::vec3(0.5f);
    scene.lighting.lights.push_back({glm::vec3(0.0f, 0.0f, 1.0f), glm::vec3(1.0f)});
    ReferenceOptions options;
    options.shells = 4;
    const glm::dvec3 origin(0.021, 0.03, 1.0);
    const glm::dvec3 down(0.0, 0.0, -1.0);
    const double level0 = ReferenceRenderer(scene, bake, options).trace(origin, down, 0.0, 5.0).radiance.x;
    options.skin_own_light = true;
    const double own = ReferenceRenderer(scene, bake, options).trace(origin, down, 0.0, 5.0).radiance.x;
    const double tau = double(bake.config.transfer.extinction) * rho * bake.config.volume.height;
    const double skin_share = std::pow(1.0 - rho, 4.0) * 0.5 * kPi; // the shells' transmittance, albedo, pi E
    EXPECT_NEAR(level0 - own, skin_share * (std::exp(-tau * 3.5 / 4.0) - std::exp(-tau)), 1e-9);
}

// A diagnostic image of the sphere, seen from the side (orthographic along +x), in the flat medium.
TEST(ReferenceLightParts, FlatMediumImageIsFinite) {
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("sphere");
    scene.fur_length = 0.0866f;
    scene.tiling = glm::vec2(29.0f, 18.0f);
    scene.lighting = pelt::engine::default_reference_lighting();
    // Columns: world x -> depth, y -> clip x, z -> clip y.
    scene.view_projection = glm::mat4(0.0f, 0.0f, 0.1f, 0.0f, 0.5f, 0.0f, 0.0f, 0.0f, 0.0f, 0.5f, 0.0f, 0.0f,
                                      0.0f, 0.0f, 0.5f, 1.0f);
    ReferenceOptions options;
    options.directions = 64;
    options.shells = 8;
    options.light_medium = ReferenceOptions::LightMedium::flat_orthonormal;
    const pelt::engine::ReferenceImage image =
        ReferenceRenderer(scene, random_bake(4), options).render(12, 12);
    int covered = 0;
    for (size_t i = 0; i < image.rgba.size(); ++i) {
        EXPECT_TRUE(std::isfinite(image.rgba[i].x) && image.rgba[i].x >= 0.0f);
        covered += image.covered[i];
    }
    EXPECT_GT(covered, 20);
}

} // namespace
