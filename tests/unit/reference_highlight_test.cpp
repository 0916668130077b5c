// The reference renderer's fibre highlight (engine/src/reference.cpp, docs/accuracy.md "Reference
// renderer", shaders/common/highlight.h): each fur sample's fibre is the bake's hair direction taken to world
// space by the exact shell map; its highlight integral is (1 / pi) sum over the sources of their power times
// T S, which for a single directional light is the diffuse integral times S / pi exactly; the skin gets
// none; strength 0 renders bit for bit as before the highlight existed; and a light integral that cannot
// integrate it (one overriding only the diffuse evaluate) is refused.
#include "pelt/engine/reference.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "support/synthetic_bake.h"

namespace {

using pelt::engine::EmissionSample;
using pelt::engine::ReferenceOptions;
using pelt::engine::ReferenceRenderer;
using pelt::engine::ReferenceScene;

constexpr std::array<uint32_t, 3> kSize = {8, 8, 4};
constexpr double kPi = 3.14159265358979323846;

// A uniform slab of density 0.05 whose hairs lean along (x, y) = (0.6, -0.3) in every voxel.
pelt::bake::BakeResult leaning_slab() {
    pelt::bake::BakeResult bake =
        pelt::test::filled_bake(kSize, 2, [](uint32_t, uint32_t, uint32_t, float& d, float*) { d = 0.05f; });
    bake.direction.resize(2 * bake.config.voxel_count());
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        bake.direction[2 * v] = 0.6f;
        bake.direction[2 * v + 1] = -0.3f;
    }
    return bake;
}

// The plane under one directional light, no sky, a black background, seen obliquely.
ReferenceScene lit_plane(float strength) {
    ReferenceScene out;
    out.surface = pelt::engine::reference_surface("plane");
    out.fur_length = 0.1f;
    out.tiling = glm::vec2(10.0f, 10.0f);
    out.albedo = glm::vec3(0.5f);
    out.lighting.lights.push_back(
        {glm::normalize(glm::vec3(-0.7f, 0.2f, 0.4f)), glm::vec3(1.0f, 0.9f, 0.8f)});
    out.background = glm::vec4(0.0f);
    out.view_projection = glm::perspective(0.9f, 1.0f, 0.1f, 10.0f) *
                          glm::lookAt(2.2f * glm::normalize(glm::vec3(0.5f, -1.0f, 1.2f)), glm::vec3(0.0f),
                                      glm::vec3(0.0f, 0.0f, 1.0f));
    out.highlight_strength = strength;
    out.highlight_exponent = 12.0f;
    return out;
}

ReferenceOptions few_directions() {
    ReferenceOptions out;
    out.directions = 64;
    return out;
}

std::vector<EmissionSample> samples_of(const ReferenceRenderer& r, glm::dvec3 origin, glm::dvec3 direction) {
    std::vector<EmissionSample> samples;
    (void)r.trace_emission(origin, direction, 0.0, 10.0, samples);
    return samples;
}

TEST(ReferenceHighlight, FibreIsTheHairDirectionThroughTheShellMap) {
    const ReferenceScene scene = lit_plane(0.7f);
    const pelt::bake::BakeResult bake = leaning_slab();
    const ReferenceRenderer r(scene, bake, few_directions());
    const glm::dvec3 d = glm::normalize(glm::dvec3(0.3, 0.4, -1.0));
    const std::vector<EmissionSample> samples = samples_of(r, glm::dvec3(0.1, -0.2, 0.0) - 0.5 * d, d);
    ASSERT_GT(samples.size(), 4u);
    // On the plane the map is linear: world = (u s, v s, h L) - (s / 2, s / 2, 0) with volume x = u tiling.x
    // tile, z = h height, so a volume vector (x, y, z) is the world vector (x s / (tiling.x tile), y s /
    // (tiling.y tile), z L / height).
    const auto& volume = bake.config.volume;
    const glm::dvec3 t(0.6, -0.3, std::sqrt(1.0 - 0.36 - 0.09));
    const glm::dvec3 world = glm::normalize(
        t * glm::dvec3(2.0 / (10.0 * volume.tile), 2.0 / (10.0 * volume.tile), 0.1 / volume.height));
    size_t fur = 0;
    for (const EmissionSample& s : samples) {
        if (s.on_skin) {
            EXPECT_EQ(s.highlight, 0.0) << "the skin has no fibres";
            continue;
        }
        ++fur;
        EXPECT_GT(s.highlight, 0.0);
        // The highlight's weight is the sample's share of the pixel times the strength: the diffuse weight's
        // share without the albedo (0.5 here).
        EXPECT_NEAR(s.highlight, double(0.7f) * s.weight.x / 0.5, 1e-15);
        for (int c = 0; c < 3; ++c) {
            EXPECT_NEAR(s.fibre[c], world[c], 1e-7) << "component " << c; // central differences, exact here
            EXPECT_NEAR(s.view[c], -d[c], 1e-15);
        }
    }
    EXPECT_GT(fur, 3u);
}

// One directional light and no sky: the highlight integral is E T S = (pi E T) S / pi, the diffuse integral
// times S / pi, with S computed here in double from the formula.
TEST(ReferenceHighlight, SingleLightIntegralIsTheDiffuseOneTimesTheLobe) {
    const ReferenceScene scene = lit_plane(1.0f);
    const ReferenceRenderer r(scene, leaning_slab(), few_directions());
    const glm::dvec3 l = glm::normalize(glm::dvec3(scene.lighting.lights[0].direction));
    const glm::dvec3 fibre = glm::normalize(glm::dvec3(0.8, -0.1, 0.5));
    for (const glm::dvec3 view :
         {glm::normalize(glm::dvec3(0.6, 0.1, 0.75)), glm::normalize(glm::dvec3(-0.2, 0.9, 0.4)),
          glm::normalize(glm::dvec3(0.9, -0.3, 0.3))}) {
        for (const glm::dvec3 p : {glm::dvec3(0.1, 0.2, 0.02), glm::dvec3(-0.3, 0.05, 0.07)}) {
            glm::dvec3 highlight(0.0);
            const glm::dvec3 diffuse = r.incident(p, false, fibre, view, highlight);
            const double tl = glm::dot(fibre, l);
            const double tv = glm::dot(fibre, view);
            const double c = std::sqrt(1.0 - tl * tl) * std::sqrt(1.0 - tv * tv) - tl * tv;
            const double lobe = c > 0.0 ? std::pow(c, 12.0) : 0.0;
            ASSERT_GT(diffuse.x, 0.0);
            for (int k = 0; k < 3; ++k) {
                EXPECT_NEAR(highlight[k], diffuse[k] * lobe / kPi, 1e-12 * diffuse[k]) << "channel " << k;
            }
            // And the plain overload returns the same diffuse light.
            EXPECT_EQ(r.incident(p, false), diffuse);
        }
    }
}

TEST(ReferenceHighlight, StrengthZeroRendersAsBeforeAndTheHighlightAddsLight) {
    const pelt::bake::BakeResult bake = leaning_slab();
    const auto render = [&](float strength) {
        return ReferenceRenderer(lit_plane(strength), bake, few_directions()).render(12, 9);
    };
    ReferenceScene without = lit_plane(0.0f);
    without.highlight_exponent = 48.0f; // ignored at strength 0
    pelt::bake::BakeResult undirected = bake;
    undirected.direction.clear();
    const auto plain = ReferenceRenderer(without, undirected, few_directions()).render(12, 9);
    const auto off = render(0.0f);
    const auto on = render(2.0f);
    double added = 0.0;
    for (size_t i = 0; i < off.rgba.size(); ++i) {
        for (int c = 0; c < 4; ++c) {
            ASSERT_EQ(off.rgba[i][c], plain.rgba[i][c]) << "pixel " << i; // bit for bit
        }
        for (int c = 0; c < 3; ++c) {
            ASSERT_GE(on.rgba[i][c], off.rgba[i][c]) << "pixel " << i;
            added += on.rgba[i][c] - off.rgba[i][c];
        }
        EXPECT_EQ(on.rgba[i].a, off.rgba[i].a);
    }
    EXPECT_GT(added, 1e-3);
}

// A light integral that integrates only the diffuse light (the GPU's, for instance).
class DiffuseOnly final : public pelt::engine::IncidentLight {
public:
    explicit DiffuseOnly(const ReferenceRenderer& r) : r_(r) {}
    using IncidentLight::evaluate;
    void evaluate(std::span<const EmissionSample> samples, std::span<glm::dvec3> incident) const override {
        for (size_t i = 0; i < samples.size(); ++i) {
            incident[i] = r_.incident(samples[i].position, samples[i].on_skin);
        }
    }

private:
    const ReferenceRenderer& r_;
};

TEST(ReferenceHighlight, LightIntegralsWithoutTheHighlightAreRefused) {
    const pelt::bake::BakeResult bake = leaning_slab();
    const ReferenceRenderer lit(lit_plane(1.0f), bake, few_directions());
    const DiffuseOnly diffuse(lit);
    try {
        (void)lit.render(6, 4, &diffuse);
        FAIL() << "a highlight rendered by a light integral without one";
    } catch (const pelt::Error& e) {
        EXPECT_NE(std::string(e.what()).find("highlight"), std::string::npos) << e.what();
    }
    // Without the highlight the same integral renders as the renderer's own.
    const ReferenceRenderer plain(lit_plane(0.0f), bake, few_directions());
    const DiffuseOnly plain_diffuse(plain);
    EXPECT_EQ(plain.render(6, 4, &plain_diffuse).rgba, plain.render(6, 4).rgba);
}

TEST(ReferenceHighlight, BadParametersAreRefused) {
    const pelt::bake::BakeResult bake = leaning_slab();
    ReferenceScene scene = lit_plane(-1.0f);
    EXPECT_THROW(ReferenceRenderer(scene, bake, few_directions()), pelt::Error);
    scene = lit_plane(1.0f);
    scene.highlight_exponent = 0.0f;
    EXPECT_THROW(ReferenceRenderer(scene, bake, few_directions()), pelt::Error);
    ReferenceOptions diagnostic = few_directions();
    diagnostic.shells = 4;
    EXPECT_THROW(ReferenceRenderer(lit_plane(1.0f), bake, diagnostic), pelt::Error);
    pelt::bake::BakeResult bad = bake;
    bad.direction[5] = 1.5f; // |(x, y)| > 1
    EXPECT_THROW(ReferenceRenderer(lit_plane(1.0f), bad, few_directions()), pelt::Error);
    bad.direction.pop_back();
    EXPECT_THROW(ReferenceRenderer(lit_plane(1.0f), bad, few_directions()), pelt::Error);
}

} // namespace
