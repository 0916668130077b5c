// Numerical stress of the reference renderer (engine/src/reference.cpp, docs/accuracy.md
// "Numerical stress"): the bake stress test's densities (0, 1e-30, 1, 1e6, uniform and every other voxel
// empty) and extinctions (0 and 1e6, with the default 32 between), under a sun of 1e5 and light exactly on
// the poles and axes and grazing the skin, on the plane and the sphere. Single rays (transmittance,
// incident, trace) at points from the skin to above the fur, and one 16 x 12 image per surface: every value
// finite, transmittances in [0, 1], and the cases with a closed form (no medium, an opaque one) equal to it.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/reference.h"

namespace pelt::test {
namespace {

using engine::ReferenceRenderer;
using engine::ReferenceScene;

// 8 x 8 x 4 voxels of density rho, or rho in every other voxel (a density step at every face).
bake::BakeResult stress_bake(float rho, bool alternate, float extinction, bake::Below below) {
    bake::BakeResult bake;
    bake.config = bake::default_config();
    bake.config.volume.size = {8, 8, 4};
    bake.config.transfer.extinction = extinction;
    bake.config.transfer.below = below;
    bake.density.assign(bake.config.voxel_count(), rho);
    if (alternate) {
        for (size_t v = 0; v < bake.density.size(); v += 2) {
            bake.density[v] = 0.0f;
        }
    }
    return bake;
}

// Exactly on the poles and axes, a hair off the tangent plane either way, and grazing.
std::vector<glm::dvec3> stress_directions() {
    return {{0, 0, 1},    {0, 0, -1},        {1, 0, 0},         {-1, 0, 0},
            {0, 1, 0},    {0, -1, 0},        {1, 0, 1e-7},      {1, 0, -1e-7},
            {0, 1, 1e-7}, {1e-7, 0, 1},      {1e-7, 1e-7, -1},  {0.6, 0.8, 0.0},
            {1, 1, 1e-3}, {-0.0, -0.0, 1.0}, {0.0, -0.0, -1.0}, {0.3, -0.4, 0.866}};
}

// A sun of 1e5 from every stress direction (each its own light) under a sky with a 1e5 pixel.
engine::ReferenceLighting stress_lighting() {
    engine::ReferenceLighting lighting;
    for (const glm::dvec3 d : stress_directions()) {
        lighting.lights.push_back({glm::vec3(d), glm::vec3(1e5f)});
    }
    lighting.environment = engine::builtin_sky(32);
    lighting.environment->pixels[3 * 32 + 7] = glm::vec3(1e5f);
    return lighting;
}

ReferenceScene stress_scene(const char* surface) {
    ReferenceScene scene;
    scene.surface = engine::reference_surface(surface);
    if (scene.surface.kind == engine::ReferenceSurface::Kind::plane) {
        scene.fur_length = 0.1f;
        scene.tiling = glm::vec2(10.0f);
    } else {
        scene.fur_length = 0.05f;
        scene.tiling = glm::vec2(40.0f, 20.0f);
    }
    scene.lighting = stress_lighting();
    return scene;
}

bool finite(glm::dvec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// Single rays at points from the skin to above the fur, at the plane's edges and the sphere's seam and
// poles: transmittance towards every stress direction, the incident light, and view rays into the surface
// (along the normal and oblique) and tangent to it through the fur's top, its middle and the skin. `clear`:
// no medium anywhere; `opaque`: none of it lets light through.
void check_rays(const ReferenceRenderer& reference, bool closed, bool clear, bool opaque) {
    for (const double u : {0.0, 0.37}) {
        for (const double v : {0.0, 0.5, 1.0}) {
            // The plane's square ends at u = 0 and v = 0, 1: a ray from its edge may leave the fur at once.
            const bool interior = u > 0.0 && v > 0.0 && v < 1.0;
            for (const double h : {0.0, 0.5, 1.0, 1.5}) {
                const glm::dvec3 p = reference.world_point(u, v, h);
                const glm::dvec3 n = reference.skin_normal(p);
                for (const glm::dvec3 d : stress_directions()) {
                    const glm::dvec3 w = glm::normalize(d);
                    const double t = reference.transmittance(p, w, h == 0.0);
                    ASSERT_TRUE(std::isfinite(t) && t >= 0.0 && t <= 1.0)
                        << t << " at (" << u << ", " << v << ", " << h << ") towards (" << w.x << ", " << w.y
                        << ", " << w.z << ")";
                    // Above the fur nothing attenuates a ray leaving the surface.
                    if (h == 1.5 && glm::dot(w, n) > 0.1) {
                        EXPECT_EQ(t, 1.0) << u << " " << v << " " << w.z;
                    }
                    // From the fur's middle out through its top: all of the light or none.
                    if (h == 0.5 && glm::dot(w, n) > 0.5 && (interior || closed)) {
                        if (clear) {
                            EXPECT_EQ(t, 1.0) << u << " " << v;
                        }
                        if (opaque) {
                            EXPECT_EQ(t, 0.0) << u << " " << v;
                        }
                    }
                }
                const glm::dvec3 e = reference.incident(p, h == 0.0);
                ASSERT_TRUE(finite(e) && e.x >= 0.0 && e.y >= 0.0 && e.z >= 0.0)
                    << e.x << " at (" << u << ", " << v << ", " << h << ")";
            }
            const glm::dvec3 above = reference.world_point(u, v, 2.0);
            const glm::dvec3 n = reference.skin_normal(above);
            const glm::dvec3 tangent = glm::normalize(
                glm::cross(n, std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0)));
            std::vector<std::array<glm::dvec3, 2>> rays{{above, -n}, {above, glm::normalize(-n + tangent)}};
            for (const double h : {1.0, 0.5, 0.0}) {
                rays.push_back({reference.world_point(u, v, h) - 0.2 * tangent, tangent});
            }
            for (const auto& [origin, direction] : rays) {
                const engine::RaySample s = reference.trace(origin, direction, 0.0, 0.4);
                ASSERT_TRUE(finite(s.radiance) && s.radiance.x >= 0.0 && s.radiance.y >= 0.0 &&
                            s.radiance.z >= 0.0)
                    << s.radiance.x << " at (" << u << ", " << v << ")";
                ASSERT_TRUE(std::isfinite(s.transmittance) && s.transmittance >= 0.0 &&
                            s.transmittance <= 1.0)
                    << s.transmittance;
            }
        }
    }
}

TEST(StressReference, ExtremeDensitiesExtinctionsAndLightsStayFinite) {
    engine::ReferenceOptions options;
    options.directions = 16;
    for (const char* surface : {"plane", "sphere"}) {
        const ReferenceScene scene = stress_scene(surface);
        const bool closed = scene.surface.kind != engine::ReferenceSurface::Kind::plane;
        for (const bake::Below below : {bake::Below::opaque, bake::Below::open}) {
            for (const float extinction : {0.0f, 32.0f, 1e6f}) {
                for (const float rho : {0.0f, 1e-30f, 1.0f, 1e6f}) {
                    for (const bool alternate : {false, true}) {
                        SCOPED_TRACE(std::string(surface) +
                                     (below == bake::Below::open ? " open" : " opaque") + " extinction " +
                                     std::to_string(extinction) + " density " + std::to_string(rho) +
                                     (alternate ? " alternating" : " uniform"));
                        const ReferenceRenderer reference(
                            scene, stress_bake(rho, alternate, extinction, below), options);
                        // No medium: r rho = 0, or so small (3.2e-23 per unit at most) that exp(-r rho l)
                        // rounds to 1 in double. An opaque one: r rho >= 1e6 per unit, at least e^-250000
                        // from the fur's middle out through its top.
                        const double optical = double(extinction) * rho;
                        check_rays(reference, closed, optical < 1e-20, !alternate && optical >= 1e6);
                    }
                }
            }
        }
    }
}

// One small image per surface of the hardest medium (uniform 1e6 density at extinction 1e6), of density 1
// and of the lightest (1e-30), under the 1e5 suns: finite, opaque (the background is), some pixels covered.
TEST(StressReference, SmallImagesUnderTheStressLightsAreFinite) {
    engine::ReferenceOptions options;
    options.directions = 64;
    constexpr uint32_t width = 16;
    constexpr uint32_t height = 12;
    for (const char* surface : {"plane", "sphere"}) {
        ReferenceScene scene = stress_scene(surface);
        const glm::vec3 lo(-1.0f, -1.0f,
                           scene.surface.kind == engine::ReferenceSurface::Kind::plane ? 0.0f : -1.0f);
        const glm::vec3 hi(1.0f);
        scene.view_projection =
            engine::view_projection(engine::default_camera(lo, hi), float(width) / float(height), lo, hi);
        for (const float rho : {1e-30f, 1.0f, 1e6f}) {
            SCOPED_TRACE(std::string(surface) + " density " + std::to_string(rho));
            const engine::ReferenceImage image = engine::render_reference(
                scene, stress_bake(rho, false, 1e6f, bake::Below::opaque), width, height, options);
            ASSERT_EQ(image.rgba.size(), size_t(width) * height);
            size_t covered = 0;
            for (size_t i = 0; i < image.rgba.size(); ++i) {
                const glm::vec4 c = image.rgba[i];
                ASSERT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b) && c.r >= 0.0f)
                    << "pixel " << i << ": " << c.r << ", " << c.g << ", " << c.b;
                EXPECT_EQ(c.a, 1.0f) << i;
                covered += image.covered[i];
            }
            EXPECT_GT(covered, size_t(0));
        }
    }
}

// Lights the reference cannot use are refused by name: a zero, NaN or infinite direction, a non-finite
// radiance.
TEST(StressReference, DegenerateLightsAreRefused) {
    const float nan = std::nanf("");
    const float inf = INFINITY;
    for (const engine::DirectionalSource light :
         {engine::DirectionalSource{glm::vec3(0.0f), glm::vec3(1.0f)},
          engine::DirectionalSource{glm::vec3(nan, 0.0f, 1.0f), glm::vec3(1.0f)},
          engine::DirectionalSource{glm::vec3(0.0f, inf, 0.0f), glm::vec3(1.0f)},
          engine::DirectionalSource{glm::vec3(0.0f, 0.0f, 1.0f), glm::vec3(inf)},
          engine::DirectionalSource{glm::vec3(0.0f, 0.0f, 1.0f), glm::vec3(nan)}}) {
        ReferenceScene scene = stress_scene("plane");
        scene.lighting.lights = {light};
        try {
            const ReferenceRenderer reference(scene, stress_bake(1.0f, false, 32.0f, bake::Below::opaque));
            ADD_FAILURE() << "no error for (" << light.direction.x << ", " << light.direction.y << ", "
                          << light.direction.z << ") radiance " << light.radiance.x;
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("directional light"), std::string::npos) << e.what();
        }
    }
}

} // namespace
} // namespace pelt::test
