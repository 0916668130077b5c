// Tests of the reference renderer (engine/src/reference.cpp, docs/accuracy.md "Reference renderer")
// on cases with known answers: empty fur under a constant sky, homogeneous slabs lit along the normal and
// viewed along and across it (closed forms), the light march against the bake's exact voxel traversal
// (shaders/common/transfer.h), curved paths on the sphere against an independent quadrature, the map's
// orientation, and degenerate directions.
#include "pelt/engine/reference.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "common/cxx.h"
#include "pelt/bake/config.h"
#include "pelt/bake/sampling.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"

namespace {

using pelt::engine::ReferenceRenderer;
using pelt::engine::ReferenceScene;
using pelt::engine::ReferenceSurface;

constexpr double kPi = 3.14159265358979323846;

pelt::bake::BakeResult uniform_bake(uint32_t x, uint32_t y, uint32_t z, float rho) {
    pelt::bake::BakeResult bake;
    bake.config = pelt::bake::default_config();
    bake.config.volume.size = {x, y, z};
    bake.density.assign(size_t(x) * y * z, rho);
    return bake;
}

pelt::engine::EnvironmentMap constant_map(glm::vec3 c) {
    pelt::engine::EnvironmentMap map;
    map.width = 8;
    map.height = 4;
    map.pixels.assign(32, c);
    return map;
}

// The plane (make_plane: 2 wide) with fur 0.1 long and tiling 10: a tile is 0.2 wide in the world, so with
// the bake's tile 1 and height 0.5 the volume scale is 5 per world unit along u, v and h alike.
ReferenceScene plane_scene() {
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("plane");
    scene.fur_length = 0.1f;
    scene.tiling = glm::vec2(10.0f);
    scene.albedo = glm::vec3(0.5f, 0.25f, 0.125f);
    return scene;
}

// Radiance of a homogeneous slab of optical thickness tau = r rho H (H the volume height), lit by a
// directional light along the normal (a delta of integral pi E), seen along a volume direction with
// mu = cos(angle to the normal): the medium emits albedo pi E e^(-r rho depth) per unit optical depth and
// attenuates both ways, over an opaque skin that sees the light through the whole slab:
//   albedo pi E [ (1 - e^(-tau (1 + mu) / mu)) / (1 + mu) + e^(-tau / mu) e^(-tau) ].
double slab_radiance(double albedo, double e, double tau, double mu) {
    return albedo * kPi * e *
           ((1.0 - std::exp(-tau * (1.0 + mu) / mu)) / (1.0 + mu) + std::exp(-tau / mu - tau));
}

TEST(Reference, ZeroDensitySkinUnderAConstantSkyIsTwoPiAlbedo) {
    const glm::vec3 c(0.3f, 0.6f, 0.9f);
    ReferenceScene scene = plane_scene();
    scene.lighting.environment = constant_map(c);
    const ReferenceRenderer reference(scene, uniform_bake(8, 8, 4, 0.0f));
    // Every ray from a view point above the plane reaches the skin through empty fur; an even number of
    // Fibonacci directions has exactly half with z > 0, so the quadrature of the hemisphere is exact.
    for (const glm::dvec3 d : {glm::dvec3(0, 0, -1), glm::normalize(glm::dvec3(0.5, -0.3, -1)),
                               glm::normalize(glm::dvec3(-2, 1, -0.4))}) {
        const glm::dvec3 o = glm::dvec3(0.1, 0.2, 0.0) - 2.0 * d;
        const pelt::engine::RaySample sample = reference.trace(o, d, 0.0, 10.0);
        ASSERT_TRUE(sample.hit_skin);
        EXPECT_TRUE(sample.covered);
        for (int i = 0; i < 3; ++i) {
            const double expected = double(scene.albedo[i]) * c[i] * 2.0 * kPi;
            EXPECT_NEAR(sample.radiance[i], expected, 1e-6 * expected) << "channel " << i;
        }
    }
}

TEST(Reference, ZeroDensitySkinOfTheSphereSeesItsHemisphere) {
    const glm::vec3 c(1.0f);
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("sphere");
    scene.fur_length = 0.05f;
    scene.tiling = glm::vec2(40.0f, 20.0f);
    scene.albedo = glm::vec3(1.0f);
    scene.lighting.environment = constant_map(c);
    pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, 0.0f);
    const ReferenceRenderer opaque(scene, bake);
    bake.config.transfer.below = pelt::bake::Below::open;
    const ReferenceRenderer open(scene, bake);
    std::mt19937 rng(7);
    std::normal_distribution<double> normal;
    double worst = 0.0;
    for (int i = 0; i < 200; ++i) {
        const glm::dvec3 n = glm::normalize(glm::dvec3(normal(rng), normal(rng), normal(rng)));
        // The count of a 1024-point Fibonacci set in an arbitrary hemisphere is N/2 to within about
        // 1% (measured worst over these normals: printed); at the poles (the plane's normal) it is exact.
        const double error = std::abs(opaque.incident(n, true).x / (2.0 * kPi) - 1.0);
        worst = std::max(worst, error);
        EXPECT_LT(error, 0.015);
        // Open skin: every direction passes (through the empty body), 4 pi exactly.
        EXPECT_NEAR(open.incident(n, true).x, 4.0 * kPi, 1e-9);
    }
    std::printf("Fibonacci hemisphere quadrature at 1024 directions: worst relative error %.2e\n", worst);
    EXPECT_NEAR(opaque.incident(glm::dvec3(0, 0, 1), true).x, 2.0 * kPi, 1e-9);
}

TEST(Reference, HomogeneousSlabSeenAlongTheNormal) {
    double worst = 0.0;
    for (const float rho : {0.02f, 0.1f, 0.3f, 1.0f}) {
        for (const auto filter :
             {pelt::engine::DensityFilter::bilinear, pelt::engine::DensityFilter::nearest}) {
            ReferenceScene scene = plane_scene();
            scene.lighting.lights.push_back({glm::vec3(0.0f, 0.0f, 1.0f), glm::vec3(1.0f, 0.5f, 2.0f)});
            pelt::engine::ReferenceOptions options;
            options.density = filter;
            const pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, rho);
            const ReferenceRenderer reference(scene, bake, options);
            const double tau = double(bake.config.transfer.extinction) * rho * bake.config.volume.height;
            const pelt::engine::RaySample sample =
                reference.trace(glm::dvec3(0.13, -0.07, 1.0), glm::dvec3(0, 0, -1), 0.0, 5.0);
            // The ray reaches the skin unless the slab's transmittance falls below min_transmittance first.
            EXPECT_EQ(sample.hit_skin, std::exp(-tau) >= 1e-6) << "rho " << rho;
            for (int i = 0; i < 3; ++i) {
                const double expected =
                    slab_radiance(scene.albedo[i], scene.lighting.lights[0].radiance[i], tau, 1.0);
                EXPECT_NEAR(sample.radiance[i], expected, 1e-3 * expected)
                    << "rho " << rho << " channel " << i;
                worst = std::max(worst, std::abs(sample.radiance[i] / expected - 1.0));
            }
        }
    }
    std::printf("slab along the normal: worst relative error %.2e\n", worst);
}

TEST(Reference, HomogeneousSlabSeenObliquely) {
    // tiling 10: isotropic volume scale; tiling 20: the volume is stretched twice along u, so the view's
    // angle in the volume (where the optical depth is measured) differs from the world's.
    double worst = 0.0;
    for (const float tiling : {10.0f, 20.0f}) {
        for (const double degrees : {30.0, 60.0, 75.0}) {
            for (const float rho : {0.05f, 0.4f}) {
                ReferenceScene scene = plane_scene();
                scene.tiling = glm::vec2(tiling, 10.0f);
                scene.lighting.lights.push_back({glm::vec3(0.0f, 0.0f, 2.0f), glm::vec3(1.0f)});
                const pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, rho);
                const ReferenceRenderer reference(scene, bake);
                const double a = degrees * kPi / 180.0;
                const glm::dvec3 d(std::sin(a) * 0.8, std::sin(a) * 0.6, -std::cos(a));
                const pelt::engine::RaySample sample =
                    reference.trace(glm::dvec3(0.0) - d * (0.1 / std::cos(a)), d, 0.0, 5.0);
                // Volume scale per world unit: tiling * tile / size along u, v; height / fur_length along h.
                const glm::dvec3 scale(tiling * 1.0 / 2.0, 10.0 * 1.0 / 2.0, 0.5 / 0.1);
                const glm::dvec3 dv = glm::normalize(d * scale);
                const double tau = double(bake.config.transfer.extinction) * rho * bake.config.volume.height;
                EXPECT_EQ(sample.hit_skin, std::exp(tau / dv.z) >= 1e-6);
                const double expected = slab_radiance(scene.albedo.x, 1.0, tau, -dv.z);
                EXPECT_NEAR(sample.radiance.x, expected, 1e-3 * expected)
                    << "tiling " << tiling << ", " << degrees << " degrees, rho " << rho;
                worst = std::max(worst, std::abs(sample.radiance.x / expected - 1.0));
            }
        }
    }
    std::printf("oblique slab: worst relative error %.2e\n", worst);
}

// The shell diagnostic composites n = Z shells like the shell renderer, alpha = rho per shell, each lit at
// its level's voxel centre: a geometric series over the levels, closed form for a homogeneous slab lit
// along the normal.
TEST(Reference, ShellDiagnosticCompositesLikeTheShells) {
    const float rho = 0.3f;
    ReferenceScene scene = plane_scene();
    scene.lighting.lights.push_back({glm::vec3(0.0f, 0.0f, 1.0f), glm::vec3(1.0f)});
    const pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, rho);
    pelt::engine::ReferenceOptions options;
    options.shells = 4;
    const double sigma = double(bake.config.transfer.extinction) * rho;
    const double cell = bake.config.volume.height / 4.0;
    for (const uint32_t n : {4u, 8u, 3u}) {
        options.shells = n;
        const pelt::engine::RaySample sample =
            ReferenceRenderer(scene, bake, options)
                .trace(glm::dvec3(0.21, 0.3, 1.0), glm::dvec3(0, 0, -1), 0.0, 5.0);
        // Shell i of n (outermost first) shows level min(Z - 1, floor((i + 1/2) / n Z)), lit at its centre.
        double expected = 0.0;
        double t = 1.0;
        for (int i = int(n) - 1; i >= 0; --i) {
            const int level = std::min(3, int(std::floor((i + 0.5) / n * 4)));
            expected += t * rho * std::exp(-sigma * (4 - level - 0.5) * cell);
            t *= 1.0 - rho;
        }
        expected += t * std::exp(-sigma * 3.5 * cell); // the skin, lit as level 0's centre
        expected *= scene.albedo.x * kPi;
        EXPECT_TRUE(sample.hit_skin);
        EXPECT_EQ(sample.transmittance, 0.0);
        EXPECT_NEAR(sample.radiance.x, expected, 1e-6 * expected) << n << " shells";
    }
}

// The sphere with fur 0.05 long, tiling 60 x 30, lit from +z: the exact slabs' tests.
ReferenceScene thin_fur_sphere_scene() {
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("sphere");
    scene.fur_length = 0.05f;
    scene.tiling = glm::vec2(60.0f, 30.0f);
    scene.lighting.lights.push_back({glm::vec3(0.0f, 0.0f, 1.0f), glm::vec3(1.0f)});
    return scene;
}

// Two renderers of the plane give the same radiance (to `relative`) along oblique rays that reach the skin.
void expect_same_oblique_plane_rays(const ReferenceRenderer& first, const ReferenceRenderer& second,
                                    double relative) {
    for (const double slope : {0.3, 1.0, 2.5}) {
        const glm::dvec3 o(0.1, 0.2, 0.2);
        const glm::dvec3 d = glm::normalize(glm::dvec3(slope, 0.4 * slope, -1.0));
        const pelt::engine::RaySample a = first.trace(o, d, 0.0, 5.0);
        const pelt::engine::RaySample b = second.trace(o, d, 0.0, 5.0);
        EXPECT_TRUE(a.hit_skin && b.hit_skin);
        EXPECT_NEAR(b.radiance.x, a.radiance.x, relative * a.radiance.x) << "slope " << slope;
    }
}

// The shell diagnostic's exact slabs (ReferenceOptions::shell_slab_path, shell_slab_depth) count each slab
// from the shell where the ray enters it to where it leaves it: the shell below, or back out through the
// shell where the ray passes above that one (the climb out of the deepest slab it reaches); not the far
// side's crossings. So over a sphere of uniform fur, along a ray that passes above the skin with its closest
// approach in slab k, the shells composite to the reference's own transmittance along the ray from where it
// enters the fur to where it leaves slab k again, exp(-r rho L) with L that stretch's volume path, and the
// whole fur's transmittance is lower (the far crossings). The local rate at each shell point, the slab's
// thickness over the ray's rate of descent there, is more than 2% off where the closest approach is at
// 0.45 and 0.8 of the fur (at 0.1 its long grazing paths happen to come within 1.5%). On the plane, where the
// local rate is the exact slab path, the two diagnostics agree.
TEST(Reference, ExactSlabsCompositeThePathToTheDeepestSlabsClimbOut) {
    const ReferenceScene scene = thin_fur_sphere_scene();
    const pelt::bake::BakeResult bake = uniform_bake(16, 16, 8, 0.005f);
    pelt::engine::ReferenceOptions options;
    options.min_transmittance = 0.0f;
    options.light_step = 0.25f;
    const ReferenceRenderer reference(scene, bake, options);
    constexpr uint32_t n = 8;
    options.shells = n;
    options.shell_opacity = pelt::engine::ReferenceOptions::ShellOpacity::medium;
    const ReferenceRenderer local(scene, bake, options);
    options.shell_slab_path = true;
    const ReferenceRenderer path(scene, bake, options);
    options.shell_slab_path = false;
    options.shell_slab_depth = true;
    const ReferenceRenderer depth(scene, bake, options);
    // Rays along +x in the equator's plane whose closest approach is a fraction f of the fur above the skin.
    for (const double f : {0.1, 0.45, 0.8}) {
        const double closest = 1.0 + f * scene.fur_length;
        const glm::dvec3 o(-3.0, closest, 0.0);
        const glm::dvec3 d(1.0, 0.0, 0.0);
        // The deepest slab's top, shell k's sphere, and where the ray leaves it again (x > 0).
        const double top = 1.0 + std::ceil(f * n) / n * scene.fur_length;
        const double t_out = 3.0 + std::sqrt(top * top - closest * closest);
        const pelt::engine::RaySample near = reference.trace(o, d, 0.0, t_out);
        const pelt::engine::RaySample whole = reference.trace(o, d, 0.0, 10.0);
        ASSERT_FALSE(whole.hit_skin);
        ASSERT_GT(near.transmittance, 0.05);
        ASSERT_LT(near.transmittance, 0.95);
        for (const ReferenceRenderer* exact : {&path, &depth}) {
            const pelt::engine::RaySample shells = exact->trace(o, d, 0.0, 10.0);
            EXPECT_FALSE(shells.hit_skin);
            EXPECT_NEAR(shells.transmittance, near.transmittance, 1e-4 * near.transmittance) << "f " << f;
        }
        if (f < 0.8) {
            EXPECT_LT(whole.transmittance, 0.99 * near.transmittance) << "f " << f;
        }
        if (f > 0.3) {
            EXPECT_GT(std::abs(local.trace(o, d, 0.0, 10.0).transmittance - near.transmittance),
                      0.02 * near.transmittance)
                << "f " << f;
        }
    }
    // The plane: oblique rays onto the skin, the same radiance either way.
    const ReferenceScene plane = plane_scene();
    pelt::bake::BakeResult plane_bake = uniform_bake(8, 8, 4, 0.2f);
    pelt::engine::ReferenceOptions plane_options;
    plane_options.shells = 4;
    plane_options.shell_opacity = pelt::engine::ReferenceOptions::ShellOpacity::medium;
    ReferenceScene lit = plane;
    lit.lighting.lights.push_back({glm::normalize(glm::vec3(0.3f, 0.2f, 1.0f)), glm::vec3(1.0f)});
    const ReferenceRenderer plane_local(lit, plane_bake, plane_options);
    plane_options.shell_slab_path = true;
    const ReferenceRenderer plane_path(lit, plane_bake, plane_options);
    expect_same_oblique_plane_rays(plane_local, plane_path, 1e-9);
}

// The diagnostic's slab march (ReferenceOptions::shell_slab_march, the shells' own march on the exact
// geometry). Seen along the plane's normal its path has no image in the level (one tap, at the shell point)
// and it is the default diagnostic's local rate, bit for bit up to rounding, whatever the density. Over
// uniform fur on the plane its path and depth are the exact slab's (to the float rounding of its path) and so
// is its light (the same level, the light the same everywhere in it), obliquely too.
TEST(Reference, SlabMarchIsTheShellPointAlongTheNormalAndTheExactSlabOnUniformFur) {
    ReferenceScene lit = plane_scene();
    lit.lighting.lights.push_back({glm::normalize(glm::vec3(0.3f, 0.2f, 1.0f)), glm::vec3(1.0f)});
    pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, 0.0f);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> density(0.0f, 0.4f);
    for (float& rho : bake.density) {
        rho = density(rng);
    }
    pelt::engine::ReferenceOptions options;
    options.shells = 4;
    options.shell_opacity = pelt::engine::ReferenceOptions::ShellOpacity::medium;
    const ReferenceRenderer local(lit, bake, options);
    options.shell_slab_march = true;
    const ReferenceRenderer march(lit, bake, options);
    for (const glm::dvec3 o : {glm::dvec3(0.1, 0.2, 0.2), glm::dvec3(-0.37, 0.61, 0.3)}) {
        const glm::dvec3 d(0.0, 0.0, -1.0);
        const pelt::engine::RaySample a = local.trace(o, d, 0.0, 5.0);
        const pelt::engine::RaySample b = march.trace(o, d, 0.0, 5.0);
        EXPECT_TRUE(b.hit_skin);
        EXPECT_NEAR(b.radiance.x, a.radiance.x, 1e-9 * a.radiance.x);
    }
    const pelt::bake::BakeResult uniform = uniform_bake(8, 8, 4, 0.2f);
    options.shell_slab_march = false;
    options.shell_slab_depth = true;
    options.shell_parallax = true;
    const ReferenceRenderer exact(lit, uniform, options);
    options.shell_slab_depth = false;
    options.shell_parallax = false;
    options.shell_slab_march = true;
    const ReferenceRenderer uniform_march(lit, uniform, options);
    // The march's path in float, as the shells take it (shell_view_path).
    expect_same_oblique_plane_rays(exact, uniform_march, 1e-7);
}

// On the sphere the march's path is the osculating slab's (shell_bent_path), exact for the concentric
// spheres, and its volume length the local rate times it: over uniform fur, rays that reach the skin and rays
// that climb out keep within 0.2% of the exact slabs' transmittance (1.1e-3 at worst, measured); the march is
// refused beside the exact slabs' options and outside the medium diagnostic.
TEST(Reference, SlabMarchOnTheSphereFollowsTheExactSlabs) {
    const ReferenceScene scene = thin_fur_sphere_scene();
    const pelt::bake::BakeResult bake = uniform_bake(16, 16, 8, 0.005f);
    pelt::engine::ReferenceOptions options;
    options.min_transmittance = 0.0f;
    options.shells = 8;
    options.shell_opacity = pelt::engine::ReferenceOptions::ShellOpacity::medium;
    options.shell_slab_depth = true;
    const ReferenceRenderer exact(scene, bake, options);
    options.shell_slab_depth = false;
    options.shell_slab_march = true;
    const ReferenceRenderer march(scene, bake, options);
    // Rays along +x at height `closest` above the equator's plane (0.1 off it), up to just above the skin.
    for (const double closest : {0.2, 0.6, 0.9, 0.99}) {
        const glm::dvec3 o(-3.0, closest, 0.1);
        const glm::dvec3 d(1.0, 0.0, 0.0);
        const double skin = 3.0 - std::sqrt(1.0 - closest * closest - 0.01);
        const pelt::engine::RaySample a = exact.trace(o, d, 0.0, skin - 1e-9);
        const pelt::engine::RaySample b = march.trace(o, d, 0.0, skin - 1e-9);
        ASSERT_FALSE(a.hit_skin);
        ASSERT_LT(a.transmittance, 0.95);
        EXPECT_NEAR(b.transmittance, a.transmittance, 2e-3 * a.transmittance) << "closest " << closest;
    }
    // Rays that pass above the skin, the closest approach a fraction f of the fur up: the deepest slab's
    // climb out is the osculating slab's chord too.
    for (const double f : {0.1, 0.45, 0.8}) {
        const glm::dvec3 o(-3.0, 1.0 + f * scene.fur_length, 0.0);
        const glm::dvec3 d(1.0, 0.0, 0.0);
        const pelt::engine::RaySample a = exact.trace(o, d, 0.0, 10.0);
        const pelt::engine::RaySample b = march.trace(o, d, 0.0, 10.0);
        ASSERT_FALSE(a.hit_skin);
        EXPECT_NEAR(b.transmittance, a.transmittance, 2e-3 * a.transmittance) << "f " << f;
    }
    options.shell_parallax = true;
    EXPECT_THROW(ReferenceRenderer(scene, bake, options), pelt::Error);
    options.shell_parallax = false;
    options.shell_opacity = pelt::engine::ReferenceOptions::ShellOpacity::coverage;
    EXPECT_THROW(ReferenceRenderer(scene, bake, options), pelt::Error);
}

// A random density volume on the plane with its default layout: the light march from each voxel centre
// must equal the bake's traversal from that voxel (the plane's shell space is affine, both are exact).
TEST(Reference, LightMarchOnThePlaneEqualsTheBakeTraversal) {
    pelt::bake::BakeResult bake = uniform_bake(32, 32, 16, 0.0f);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
    for (float& rho : bake.density) {
        rho = uniform(rng) < 0.6f ? 0.0f : uniform(rng) * 0.5f;
    }
    const auto& config = bake.config;
    const pelt::engine::Mesh plane = pelt::engine::make_plane();
    const pelt::engine::FurLayout layout =
        pelt::engine::default_fur_layout(plane, config.volume.tile, config.volume.height);
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("plane");
    scene.fur_length = layout.fur_length;
    scene.tiling = layout.tiling;
    pelt::engine::ReferenceOptions options;
    options.density = pelt::engine::DensityFilter::nearest;
    options.min_transmittance = 0.0f;
    const ReferenceRenderer reference(scene, bake, options);

    namespace ps = pelt::shader;
    ps::TransferParams p{};
    p.size_x = config.volume.size[0];
    p.size_y = config.volume.size[1];
    p.size_z = config.volume.size[2];
    p.tile = config.volume.tile;
    p.height = config.volume.height;
    p.extinction = config.transfer.extinction;
    p.optical_limit = 3.0e38f;
    p.max_distance = 1.0e3f;
    p.max_steps = 1000000u;
    p.below_open = 0u;
    // World -> volume scale of the default layout (nearly, not exactly, isotropic: 7 and 7.07).
    const glm::dvec3 scale(layout.tiling.x * config.volume.tile / 2.0,
                           layout.tiling.y * config.volume.tile / 2.0,
                           config.volume.height / layout.fur_length);
    const std::vector<glm::vec3> directions = pelt::fibonacci_sphere(200);
    double worst = 0.0;
    int compared = 0;
    std::uniform_int_distribution<uint32_t> pick(0, uint32_t(config.voxel_count() - 1));
    for (int n = 0; n < 60; ++n) {
        const uint32_t index = pick(rng);
        const uint32_t i = index % p.size_x;
        const uint32_t j = (index / p.size_x) % p.size_y;
        const uint32_t k = index / (p.size_x * p.size_y);
        // The voxel's centre in the tile in the middle of the plane (tile 7 of 14).
        const double u = (7.0 + (i + 0.5) / p.size_x) / layout.tiling.x;
        const double v = (7.0 + (j + 0.5) / p.size_y) / layout.tiling.y;
        const glm::dvec3 x = reference.world_point(u, v, (k + 0.5) / p.size_z);
        for (const glm::vec3& w : directions) {
            // Upward directions steep enough to leave through the top within the plane's square.
            if (w.z < 0.3f && w.z >= 0.0f) {
                continue;
            }
            const glm::dvec3 world = glm::normalize(glm::dvec3(w) / scale);
            const double expected = ps::transfer_transmittance(bake.density.data(), p, index, w);
            const double exact = reference.transmittance(x, world);
            const double marched = reference.transmittance_marched(x, world);
            worst = std::max(worst, std::abs(exact - expected));
            // Both are exact; transfer.h accumulates the optical depth in float32 over up to about a hundred
            // voxel steps (rounding ~6e-8 of the sum each), times r = 32: a few 1e-6 at worst in T.
            // Measured: printed below.
            EXPECT_NEAR(exact, expected, 2e-5)
                << "voxel " << index << " direction " << w.x << "," << w.y << "," << w.z;
            EXPECT_NEAR(marched, exact, 1e-9);
            ++compared;
        }
    }
    EXPECT_GT(compared, 5000);
    std::printf("light march vs transfer_transmittance: %d rays, max |dT| %.2e\n", compared, worst);
}

// Radial light rays on the sphere keep (u, v): T = exp(-r rho (1 - h) H) for a homogeneous medium.
// Rays across it curve in the volume: against an independent quadrature of the volume path's length.
TEST(Reference, SpherePathsFollowTheCurvedShellSpace) {
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("sphere");
    scene.fur_length = 0.05f;
    scene.tiling = glm::vec2(60.0f, 30.0f);
    const float rho = 0.05f;
    pelt::bake::BakeResult bake = uniform_bake(16, 16, 8, rho);
    pelt::engine::ReferenceOptions options;
    options.min_transmittance = 0.0f;
    options.light_step = 0.25f;
    const ReferenceRenderer reference(scene, bake, options);
    // The default light chords (1 voxel): their sagitta costs more, within 2e-5 here (measured 7.5e-6).
    options.light_step = pelt::engine::ReferenceOptions{}.light_step;
    const ReferenceRenderer default_chords(scene, bake, options);
    const double r = bake.config.transfer.extinction;
    const double height = bake.config.volume.height;
    for (const double h : {0.0, 0.3, 0.9}) {
        const glm::dvec3 x = reference.world_point(0.3, 0.6, h);
        EXPECT_NEAR(reference.transmittance(x, reference.skin_normal(x), h == 0.0),
                    std::exp(-r * rho * (1.0 - h) * height), 1e-9);
    }
    // From (R, 0, 0) (u = 0, v = 1/2) in the equatorial plane, slightly upward: v stays 1/2, and
    // dq/dt = (tiling.x * tile * dphi/dt / 2 pi, 0, height * d|p|/dt / L).
    const double tile = bake.config.volume.tile;
    for (const double rise : {0.05, 0.2, 1.0}) {
        const glm::dvec3 d = glm::normalize(glm::dvec3(rise, 1.0, 0.0));
        const glm::dvec3 o(1.0, 0.0, 0.0);
        const double outer = 1.0 + scene.fur_length;
        const double t_exit =
            -glm::dot(o, d) + std::sqrt(glm::dot(o, d) * glm::dot(o, d) - 1.0 + outer * outer);
        const int n = 200000;
        double length = 0.0;
        for (int i = 0; i <= n; ++i) {
            const double t = t_exit * i / n;
            const glm::dvec3 p = o + t * d;
            const double radial2 = p.x * p.x + p.y * p.y;
            const double dphi = (p.x * d.y - p.y * d.x) / radial2;
            const double dr = glm::dot(p, d) / glm::length(p);
            const double speed =
                std::hypot(scene.tiling.x * tile * dphi / (2.0 * kPi), height * dr / scene.fur_length);
            length += speed * (i == 0 || i == n ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0));
        }
        length *= t_exit / n / 3.0;
        const double expected = std::exp(-r * rho * length);
        EXPECT_NEAR(reference.transmittance(o, d, true), expected, 2e-6 * expected) << "rise " << rise;
        const double t_default = default_chords.transmittance(o, d, true);
        std::printf("rise %.2f: relative error %.2g (1/4-voxel chords), %.2g (default chords)\n", rise,
                    std::abs(reference.transmittance(o, d, true) / expected - 1.0),
                    std::abs(t_default / expected - 1.0));
        EXPECT_NEAR(t_default, expected, 2e-5 * expected) << "rise " << rise;
    }
}

// Near the sphere's poles every tile's column meets the axis: shell space degenerates, the chords hit
// their floor (ReferenceOptions::step's note) and must still end. The fur pinched there is dense.
TEST(Reference, SpherePolesAreFinite) {
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("sphere");
    scene.fur_length = 0.0866f;
    scene.tiling = glm::vec2(29.0f, 18.0f);
    scene.lighting = pelt::engine::default_reference_lighting();
    pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, 0.0f);
    for (size_t i = 0; i < bake.density.size(); ++i) {
        bake.density[i] = float((i * 7919) % 5) * 0.05f;
    }
    pelt::engine::ReferenceOptions options;
    options.directions = 64;
    const ReferenceRenderer reference(scene, bake, options);
    for (const double v : {0.99, 0.999, 0.99999, 1.0}) {
        for (const double h : {0.0, 0.5, 0.95}) {
            const glm::dvec3 e = reference.incident(reference.world_point(0.3, v, h), h == 0.0);
            EXPECT_TRUE(std::isfinite(e.x) && e.x >= 0.0) << v << " " << h;
        }
        const glm::dvec3 top = reference.world_point(0.3, v, 1.5);
        const pelt::engine::RaySample s = reference.trace(top, -glm::normalize(top), 0.0, 1.0);
        EXPECT_TRUE(s.hit_skin || s.transmittance == 0.0);
        EXPECT_TRUE(std::isfinite(s.radiance.x));
    }
}

TEST(Reference, EnvironmentOrientationAndRotation) {
    // Bright only within 10 degrees of the map's zenith (rows 0 .. 1 of 36).
    pelt::engine::EnvironmentMap cap;
    cap.height = 36;
    cap.width = 72;
    cap.pixels.assign(size_t(72) * 36, glm::vec3(0.0f));
    for (uint32_t x = 0; x < 72; ++x) {
        cap.pixels[x] = cap.pixels[72 + x] = glm::vec3(1.0f);
    }
    const double solid_angle = 2.0 * kPi * (1.0 - std::cos(10.0 * kPi / 180.0));
    ReferenceScene scene = plane_scene();
    scene.lighting.environment = cap;
    pelt::engine::ReferenceOptions options;
    options.directions = 1 << 16;
    const pelt::bake::BakeResult empty = uniform_bake(4, 4, 2, 0.0f);
    const glm::dvec3 skin(0.0);
    EXPECT_NEAR(ReferenceRenderer(scene, empty, options).incident(skin, true).x, solid_angle,
                0.01 * solid_angle);
    // Zenith turned to +y (the horizon): half the cap above the skin's tangent plane; to -z: none.
    scene.lighting.environment_rotation =
        glm::mat3(glm::rotate(glm::mat4(1.0f), -0.5f * float(kPi), glm::vec3(1, 0, 0)));
    EXPECT_NEAR(glm::dvec3(scene.lighting.environment_rotation * glm::vec3(0, 0, 1)).y, 1.0, 1e-6);
    EXPECT_NEAR(ReferenceRenderer(scene, empty, options).incident(skin, true).x, 0.5 * solid_angle,
                0.02 * solid_angle);
    scene.lighting.environment_rotation =
        glm::mat3(glm::rotate(glm::mat4(1.0f), float(kPi), glm::vec3(1, 0, 0)));
    EXPECT_EQ(ReferenceRenderer(scene, empty, options).incident(skin, true).x, 0.0);
}

TEST(Reference, DefaultLightingIsTheProjectionOfTheDefaultSources) {
    const pelt::engine::ReferenceLighting sources = pelt::engine::default_reference_lighting();
    ASSERT_EQ(sources.lights.size(), 1u);
    ASSERT_TRUE(sources.environment.has_value());
    pelt::engine::ShLighting projected =
        pelt::engine::directional_light(sources.lights[0].direction, sources.lights[0].radiance, 5);
    pelt::engine::accumulate(projected, pelt::engine::project_environment_cpu(*sources.environment, 5));
    const pelt::engine::ShLighting builtin = pelt::engine::default_lighting(5);
    ASSERT_EQ(projected.coefficients.size(), builtin.coefficients.size());
    for (size_t i = 0; i < builtin.coefficients.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(projected.coefficients[i][c], builtin.coefficients[i][c], 1e-6) << i;
        }
    }
}

TEST(Reference, DegenerateDirectionsAreFinite) {
    ReferenceScene scene = plane_scene();
    scene.lighting.environment = constant_map(glm::vec3(1.0f));
    scene.lighting.lights.push_back({glm::vec3(1.0f, 0.0f, 0.0f), glm::vec3(1.0f)}); // exactly horizontal
    for (const auto below : {pelt::bake::Below::opaque, pelt::bake::Below::open}) {
        pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, 0.2f);
        bake.config.transfer.below = below;
        const ReferenceRenderer reference(scene, bake);
        const glm::dvec3 fur = reference.world_point(0.5, 0.5, 0.5);
        const glm::dvec3 skin = reference.world_point(0.5, 0.5, 0.0);
        for (const glm::dvec3 w : {glm::dvec3(1, 0, 0), glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1),
                                   glm::dvec3(0, 0, -1), glm::normalize(glm::dvec3(1, 1, 0))}) {
            for (const glm::dvec3 p : {fur, skin}) {
                const double t = reference.transmittance(p, w, p == skin);
                EXPECT_TRUE(std::isfinite(t) && t >= 0.0 && t <= 1.0);
                EXPECT_NEAR(reference.transmittance_marched(p, w, p == skin), t, 1e-9);
            }
        }
        // A skin point sees nothing below its tangent plane when the skin is opaque; horizontal counts.
        if (below == pelt::bake::Below::opaque) {
            EXPECT_EQ(reference.transmittance(skin, glm::dvec3(1, 0, 0), true), 0.0);
            EXPECT_EQ(reference.transmittance(skin, glm::dvec3(0, 0, -1), true), 0.0);
        }
        // A view ray along the fur, horizontal, and one grazing the top.
        for (const glm::dvec3 o :
             {glm::dvec3(-2, 0.1, 0.05), glm::dvec3(-2, 0.1, 0.1), glm::dvec3(-2, 0.1, 0.0)}) {
            const pelt::engine::RaySample s = reference.trace(o, glm::dvec3(1, 0, 0), 0.0, 4.0);
            EXPECT_TRUE(std::isfinite(s.radiance.x) && std::isfinite(s.radiance.y) &&
                        std::isfinite(s.radiance.z));
        }
        const glm::vec3 i = glm::vec3(reference.incident(fur));
        EXPECT_TRUE(std::isfinite(i.x) && i.x > 0.0f);
    }
}

TEST(Reference, TorusSkinInsideTheHoleIsShadowedByTheOtherSide) {
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("torus");
    scene.fur_length = 0.05f;
    scene.tiling = glm::vec2(30.0f, 12.0f);
    scene.lighting.environment = constant_map(glm::vec3(1.0f));
    pelt::engine::ReferenceOptions options;
    options.directions = 256;
    const ReferenceRenderer reference(scene, uniform_bake(8, 8, 4, 0.0f), options);
    // The outer equator (u = 0, v = 0) sees its whole hemisphere; the inner one (v = 1/2) faces the far
    // side of the tube across the hole, which blocks the directions it subtends.
    const double outer = reference.incident(reference.world_point(0.0, 0.0, 0.0), true).x;
    const double inner = reference.incident(reference.world_point(0.0, 0.5, 0.0), true).x;
    EXPECT_NEAR(outer, 2.0 * kPi, 0.02 * 2.0 * kPi);
    EXPECT_LT(inner, 0.9 * outer);
    EXPECT_GT(inner, 0.3 * outer);
    // Without the mesh's own shadow (ReferenceOptions::mesh_shadows) a light ray ends where it leaves the
    // fur around its start: the far side no longer blocks the inner equator, whose own concave ring still
    // does where the rays along it run into the skin beside it (7/8 of the hemisphere's light remain at
    // these 256 directions); the outer one is unchanged.
    pelt::engine::ReferenceOptions local = options;
    local.mesh_shadows = false;
    const ReferenceRenderer unshadowed(scene, uniform_bake(8, 8, 4, 0.0f), local);
    const double inner_local = unshadowed.incident(unshadowed.world_point(0.0, 0.5, 0.0), true).x;
    EXPECT_GT(inner_local, inner + 0.1 * outer);
    EXPECT_LT(inner_local, outer);
    EXPECT_EQ(unshadowed.incident(unshadowed.world_point(0.0, 0.0, 0.0), true).x, outer);
    // (u, v, h) -> world -> (u, v, h) round trip.
    for (const double u : {0.1, 0.7}) {
        for (const double v : {0.05, 0.4, 0.9}) {
            const pelt::engine::ShellPoint s = reference.shell_point(reference.world_point(u, v, 0.6));
            EXPECT_NEAR(s.u, u, 1e-12);
            EXPECT_NEAR(s.v, v, 1e-12);
            EXPECT_NEAR(s.h, 0.6, 1e-9);
        }
    }
}

TEST(Reference, RendersAFiniteImageOfTheSphere) {
    ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface("sphere");
    scene.fur_length = 0.05f;
    scene.tiling = glm::vec2(40.0f, 20.0f);
    scene.lighting = pelt::engine::default_reference_lighting();
    const pelt::engine::Mesh sphere = pelt::engine::make_sphere();
    const glm::vec3 lo(-1.0f), hi(1.0f);
    scene.view_projection =
        pelt::engine::view_projection(pelt::engine::default_camera(lo, hi), 16.0f / 12.0f, lo, hi);
    pelt::bake::BakeResult bake = uniform_bake(8, 8, 4, 0.0f);
    for (size_t i = 0; i < bake.density.size(); ++i) {
        bake.density[i] = float((i * 7919) % 5) * 0.1f;
    }
    pelt::engine::ReferenceOptions options;
    options.directions = 64;
    const pelt::engine::ReferenceImage image = pelt::engine::render_reference(scene, bake, 16, 12, options);
    ASSERT_EQ(image.rgba.size(), 16u * 12u);
    size_t covered = 0;
    for (size_t i = 0; i < image.rgba.size(); ++i) {
        const glm::vec4 c = image.rgba[i];
        EXPECT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b)) << i;
        EXPECT_EQ(c.a, 1.0f);
        covered += image.covered[i];
        if (!image.covered[i]) {
            EXPECT_EQ(c.r, scene.background.r);
        }
    }
    // The sphere's bounding box's sphere (radius sqrt 3) fills 90% of the image height, the fur ball about
    // 16% of the image.
    EXPECT_GT(covered, 16u * 12u / 10u);
    EXPECT_LT(covered, 16u * 12u);
}

TEST(Reference, RejectsMeshesWithoutAClosedForm) {
    try {
        (void)pelt::engine::reference_surface("fox.glb");
        FAIL() << "no error";
    } catch (const pelt::Error& e) {
        EXPECT_NE(std::string(e.what()).find("fox.glb"), std::string::npos) << e.what();
    }
    ReferenceScene scene = plane_scene();
    scene.fur_length = 0.0f;
    EXPECT_THROW(ReferenceRenderer(scene, uniform_bake(4, 4, 2, 0.0f)), pelt::Error);
    pelt::bake::BakeResult bad = uniform_bake(4, 4, 2, 0.0f);
    bad.density.pop_back();
    EXPECT_THROW(ReferenceRenderer(plane_scene(), bad), pelt::Error);
}

} // namespace
