// The reference renderer's per-hair tint (engine/src/reference.cpp, docs/accuracy.md "Reference renderer"):
// the albedo of each emission point is fur_tint(albedo, tint) (shaders/common/tint.h) with the tint of the
// level the density is read from, bilinear in x, y with wrap, and level 0's for the skin. Radiance is
// linear in the albedo per channel, which gives exact answers: a uniform value of 1/2 halves it bit for
// bit, a third of a turn of hue under white light permutes its channels, and a bake without tint renders
// exactly as one with the neutral tint.
#include "pelt/engine/reference.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "support/synthetic_bake.h"

namespace {

using pelt::engine::RaySample;
using pelt::engine::ReferenceImage;
using pelt::engine::ReferenceOptions;
using pelt::engine::ReferenceRenderer;
using pelt::engine::ReferenceScene;

constexpr std::array<uint32_t, 3> kSize = {8, 8, 4};

// A bake of kSize with density `rho` in every voxel of the levels `dense` marks (all by default).
pelt::bake::BakeResult slab_bake(float rho, std::array<bool, 4> dense = {true, true, true, true}) {
    return pelt::test::filled_bake(kSize, 2, [&](uint32_t, uint32_t, uint32_t k, float& density, float*) {
        density = dense[k] ? rho : 0.0f;
    });
}

// `bake` with tint(i, j, k) -> (value, hue) in every voxel.
template <class Tint>
pelt::bake::BakeResult with_tint(pelt::bake::BakeResult bake, Tint tint) {
    const auto [X, Y, Z] = kSize;
    bake.tint.resize(2 * bake.config.voxel_count());
    for (uint32_t k = 0; k < Z; ++k) {
        for (uint32_t j = 0; j < Y; ++j) {
            for (uint32_t i = 0; i < X; ++i) {
                const size_t v = (size_t(k) * Y + j) * X + i;
                const glm::vec2 t = tint(i, j, k);
                bake.tint[2 * v] = t.x;
                bake.tint[2 * v + 1] = t.y;
            }
        }
    }
    return bake;
}

pelt::bake::BakeResult uniform_tint(pelt::bake::BakeResult bake, glm::vec2 t) {
    return with_tint(std::move(bake), [&](uint32_t, uint32_t, uint32_t) { return t; });
}

pelt::engine::EnvironmentMap constant_map(glm::vec3 c) {
    pelt::engine::EnvironmentMap map;
    map.width = 8;
    map.height = 4;
    map.pixels.assign(32, c);
    return map;
}

// A surface with white (grey) light from a sun along `sun` and a constant sky, a coloured albedo and a
// transparent black background (so that an image's rgb is the fur's and the skin's radiance alone), framed
// by a camera looking down at it obliquely.
ReferenceScene scene(const char* mesh) {
    ReferenceScene out;
    out.surface = pelt::engine::reference_surface(mesh);
    out.fur_length = 0.1f;
    out.tiling = glm::vec2(10.0f, 10.0f);
    out.albedo = glm::vec3(0.6f, 0.3f, 0.1f);
    out.lighting.lights.push_back({glm::normalize(glm::vec3(0.3f, -0.2f, 1.0f)), glm::vec3(1.0f)});
    out.lighting.environment = constant_map(glm::vec3(0.25f));
    out.background = glm::vec4(0.0f);
    const float distance = std::string_view(mesh) == "plane" ? 2.2f : 3.0f;
    out.view_projection = glm::perspective(0.9f, 1.0f, 0.1f, 10.0f) *
                          glm::lookAt(distance * glm::normalize(glm::vec3(0.5f, -1.0f, 1.2f)),
                                      glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, 1.0f));
    return out;
}

ReferenceOptions options(uint32_t shells) {
    ReferenceOptions out;
    out.directions = 64;
    out.shells = shells;
    return out;
}

// View rays from above the plane that end on the skin (so that no background is added): straight down and
// oblique, at assorted points.
std::vector<std::array<glm::dvec3, 2>> skin_rays() {
    std::vector<std::array<glm::dvec3, 2>> rays;
    for (const glm::dvec3 d : {glm::dvec3(0, 0, -1), glm::normalize(glm::dvec3(0.5, -0.3, -1)),
                               glm::normalize(glm::dvec3(-2, 1, -0.6))}) {
        for (const glm::dvec3 target : {glm::dvec3(0.013, 0.27, 0), glm::dvec3(-0.41, -0.18, 0)}) {
            rays.push_back({target - 0.5 * d, d});
        }
    }
    return rays;
}

RaySample trace(const ReferenceRenderer& reference, const std::array<glm::dvec3, 2>& ray) {
    return reference.trace(ray[0], ray[1], 0.0, 10.0);
}

TEST(ReferenceTint, HalfValueHalvesTheRadianceExactly) {
    const pelt::bake::BakeResult plain = slab_bake(0.05f);
    const pelt::bake::BakeResult half = uniform_tint(plain, glm::vec2(0.5f, 0.0f));
    for (const uint32_t shells : {0u, 4u, 7u}) {
        // Rays that reach the skin: their radiance is the fur's and the skin's, all of it scaled by 1/2.
        const ReferenceRenderer a(scene("plane"), plain, options(shells));
        const ReferenceRenderer b(scene("plane"), half, options(shells));
        for (const auto& ray : skin_rays()) {
            const RaySample sa = trace(a, ray);
            const RaySample sb = trace(b, ray);
            ASSERT_TRUE(sa.hit_skin);
            EXPECT_GT(sa.radiance.x, 0.0);
            EXPECT_EQ(sb.transmittance, sa.transmittance);
            for (int c = 0; c < 3; ++c) {
                EXPECT_EQ(sb.radiance[c], 0.5 * sa.radiance[c]) << shells << " shells, channel " << c;
            }
        }
        // Whole images over the transparent black background (rgb is the radiance alone), the sphere's
        // silhouette included.
        for (const char* mesh : {"plane", "sphere"}) {
            const ReferenceImage ia =
                pelt::engine::render_reference(scene(mesh), plain, 10, 10, options(shells));
            const ReferenceImage ib =
                pelt::engine::render_reference(scene(mesh), half, 10, 10, options(shells));
            for (size_t p = 0; p < ia.rgba.size(); ++p) {
                ASSERT_EQ(ib.rgba[p], glm::vec4(0.5f * glm::vec3(ia.rgba[p]), ia.rgba[p].a))
                    << mesh << ", " << shells << " shells, pixel " << p;
            }
        }
    }
    // Over an opaque background, radiance minus T times the background halves.
    ReferenceScene opaque = scene("plane");
    opaque.background = glm::vec4(0.2f, 0.3f, 0.4f, 1.0f);
    const ReferenceRenderer a(opaque, plain, options(0));
    const ReferenceRenderer b(opaque, half, options(0));
    const glm::dvec3 o(0.5, 0.0, 0.2);
    const glm::dvec3 d = glm::normalize(glm::dvec3(1.0, 0.1, -0.25)); // leaves through the plane's edge
    const RaySample sa = a.trace(o, d, 0.0, 10.0);
    const RaySample sb = b.trace(o, d, 0.0, 10.0);
    ASSERT_FALSE(sa.hit_skin);
    ASSERT_GT(sa.transmittance, 0.0);
    const glm::dvec3 background(opaque.background);
    for (int c = 0; c < 3; ++c) {
        const double expected = 0.5 * (sa.radiance[c] - sa.transmittance * background[c]);
        EXPECT_NEAR(sb.radiance[c] - sb.transmittance * background[c], expected, 1e-12) << "channel " << c;
    }
}

// Under white light the radiance is the albedo times one factor for all channels, and a third of a turn of
// hue maps the albedo (r, g, b) to (b, r, g): the radiance's channels are permuted. Exactly, the radiance
// scales per channel by fur_tint(albedo, tint) / albedo, fur_tint computed in float as the shader does.
TEST(ReferenceTint, ThirdOfATurnOfHuePermutesTheChannels) {
    const pelt::bake::BakeResult plain = slab_bake(0.05f);
    const glm::vec2 tint(1.0f, 1.0f / 3.0f);
    const pelt::bake::BakeResult turned = uniform_tint(plain, tint);
    const ReferenceScene s = scene("sphere");
    const glm::dvec3 albedo(s.albedo);
    const glm::dvec3 tinted(pelt::shader::fur_tint(s.albedo, tint));
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(tinted[c], albedo[(c + 2) % 3], 1e-6) << "channel " << c;
    }
    for (const uint32_t shells : {0u, 5u}) {
        const ReferenceImage ia = pelt::engine::render_reference(s, plain, 10, 10, options(shells));
        const ReferenceImage ib = pelt::engine::render_reference(s, turned, 10, 10, options(shells));
        size_t lit = 0;
        for (size_t p = 0; p < ia.rgba.size(); ++p) {
            const glm::dvec3 a(ia.rgba[p]);
            const glm::dvec3 b(ib.rgba[p]);
            lit += a.x > 0.0 ? 1 : 0;
            for (int c = 0; c < 3; ++c) {
                const int from = (c + 2) % 3;
                EXPECT_NEAR(b[c], a[from], 2e-6 * a.x)
                    << shells << " shells, pixel " << p << ", channel " << c;
                EXPECT_NEAR(b[c], a[c] / albedo[c] * tinted[c], 1e-6 * std::abs(b[c]))
                    << shells << " shells, pixel " << p << ", channel " << c;
            }
        }
        EXPECT_GT(lit, 20u);
    }
}

// A bake without tint renders bit for bit as the same bake with the neutral tint (1, 0) in every voxel, on
// every surface and in both paths (the reference and the shell diagnostic).
TEST(ReferenceTint, NoTintIsTheNeutralTint) {
    const pelt::bake::BakeResult plain =
        pelt::test::filled_bake(kSize, 2, [](uint32_t i, uint32_t j, uint32_t k, float& density, float*) {
            density = 0.02f * float((i * 7 + j * 3 + k * 5) % 11);
        });
    ASSERT_FALSE(plain.has_tint());
    const pelt::bake::BakeResult neutral = uniform_tint(plain, glm::vec2(1.0f, 0.0f));
    ASSERT_TRUE(neutral.has_tint());
    for (const char* mesh : {"plane", "sphere", "torus"}) {
        for (const uint32_t shells : {0u, 6u}) {
            ReferenceOptions o = options(shells);
            o.directions = 16;
            if (shells > 0 && std::string_view(mesh) == "torus") {
                continue; // the shell diagnostic supports the plane and the sphere
            }
            const ReferenceImage ia = pelt::engine::render_reference(scene(mesh), plain, 6, 6, o);
            const ReferenceImage ib = pelt::engine::render_reference(scene(mesh), neutral, 6, 6, o);
            EXPECT_EQ(ia.rgba, ib.rgba) << mesh << ", " << shells << " shells";
            EXPECT_EQ(ia.covered, ib.covered) << mesh << ", " << shells << " shells";
        }
    }
}

// The tint is read like the density: bilinear in x, y between texel centres, wrapping. A tint value that
// varies over the texels, constant in z, seen along a vertical ray on the plane (x, y constant along it):
// the radiance is the untinted one times the bilinear value at the ray's (x, y), here computed directly.
TEST(ReferenceTint, TintIsSampledBilinearlyWithWrap) {
    const pelt::bake::BakeResult plain = slab_bake(0.05f);
    const auto value = [](uint32_t i, uint32_t j) { return 0.25f + 0.1f * float(i) + 0.05f * float(j); };
    const pelt::bake::BakeResult varying =
        with_tint(plain, [&](uint32_t i, uint32_t j, uint32_t) { return glm::vec2(value(i, j), 0.0f); });
    const uint32_t X = kSize[0];
    const uint32_t Y = kSize[1];
    for (const uint32_t shells : {0u, 4u}) {
        const ReferenceRenderer a(scene("plane"), plain, options(shells));
        const ReferenceRenderer b(scene("plane"), varying, options(shells));
        // Texel-centre coordinates (c = x / cell - 1/2): between the last column and the first (wrapping),
        // inside, on a centre; likewise in y.
        for (const glm::dvec2 c :
             {glm::dvec2(-0.3, 2.6), glm::dvec2(7.2, -0.45), glm::dvec2(3.0, 7.7), glm::dvec2(4.35, 1.0)}) {
            const double tile = plain.config.volume.tile;
            // The volume point (c + 1/2) cell in a tile near the middle of the plane, and its world point:
            // make_plane's u = x / size + 1/2 and the volume x = u tiling tile.
            const glm::dvec2 q = (c + 0.5) * glm::dvec2(tile / X, tile / Y) + glm::dvec2(4.0 * tile);
            const glm::dvec2 uv = q / (10.0 * tile);
            const glm::dvec3 target((uv.x - 0.5) * 2.0, (uv.y - 0.5) * 2.0, 0.0);
            const glm::dvec3 check = a.volume_point(a.shell_point(target));
            ASSERT_NEAR(check.x, q.x, 1e-9);
            ASSERT_NEAR(check.y, q.y, 1e-9);
            const int i0 = int(std::floor(c.x));
            const int j0 = int(std::floor(c.y));
            const double fx = c.x - i0;
            const double fy = c.y - j0;
            const auto at = [&](int i, int j) { return double(value((i + X) % X, (j + Y) % Y)); };
            const double expected = (at(i0, j0) * (1 - fx) + at(i0 + 1, j0) * fx) * (1 - fy) +
                                    (at(i0, j0 + 1) * (1 - fx) + at(i0 + 1, j0 + 1) * fx) * fy;
            const std::array<glm::dvec3, 2> ray = {target + glm::dvec3(0, 0, 0.5), glm::dvec3(0, 0, -1)};
            const RaySample sa = trace(a, ray);
            const RaySample sb = trace(b, ray);
            ASSERT_TRUE(sa.hit_skin);
            for (int ch = 0; ch < 3; ++ch) {
                EXPECT_NEAR(sb.radiance[ch], expected * sa.radiance[ch], 1e-6 * sa.radiance[ch])
                    << shells << " shells, at (" << c.x << ", " << c.y << "), channel " << ch;
            }
        }
    }
}

// The tint's level is the one the density is read from (the chord's emission point's level; the shell's
// shell_level), and level 0's for the skin. Density only in level 2 of 4: with level 0's and level 2's
// values 0 or 1 (levels 1 and 3 hold a value 9 that must never show) the fur's part F and the skin's part
// S of the radiance come apart, F + S is the untinted radiance, and values 1/2 and 1 give F / 2 + S.
TEST(ReferenceTint, TheLevelIsTheDensitysAndTheSkinsIsLevelZero) {
    const pelt::bake::BakeResult plain = slab_bake(0.2f, {false, false, true, false});
    const auto levels = [&](float skin, float fur) {
        return with_tint(plain, [=](uint32_t, uint32_t, uint32_t k) {
            return glm::vec2(k == 0 ? skin : (k == 2 ? fur : 9.0f), 0.0f);
        });
    };
    const pelt::bake::BakeResult fur_only = levels(0.0f, 1.0f);
    const pelt::bake::BakeResult skin_only = levels(1.0f, 0.0f);
    const pelt::bake::BakeResult half_fur = levels(1.0f, 0.5f);
    for (const char* mesh : {"plane", "sphere"}) {
        for (const uint32_t shells : {0u, 4u, 8u, 3u}) {
            const ReferenceScene s = scene(mesh);
            const ReferenceImage image = pelt::engine::render_reference(s, plain, 10, 10, options(shells));
            const ReferenceImage fur = pelt::engine::render_reference(s, fur_only, 10, 10, options(shells));
            const ReferenceImage skin = pelt::engine::render_reference(s, skin_only, 10, 10, options(shells));
            const ReferenceImage half = pelt::engine::render_reference(s, half_fur, 10, 10, options(shells));
            double fur_sum = 0.0;
            double skin_sum = 0.0;
            for (size_t p = 0; p < image.rgba.size(); ++p) {
                for (int c = 0; c < 3; ++c) {
                    const double f = fur.rgba[p][c];
                    const double k = skin.rgba[p][c];
                    fur_sum += f;
                    skin_sum += k;
                    EXPECT_NEAR(f + k, image.rgba[p][c], 1e-6 * image.rgba[p][c])
                        << mesh << ", " << shells << " shells, pixel " << p;
                    EXPECT_NEAR(half.rgba[p][c], 0.5 * f + k, 1e-6 * image.rgba[p][c])
                        << mesh << ", " << shells << " shells, pixel " << p;
                }
            }
            EXPECT_GT(fur_sum, 0.0) << mesh << ", " << shells << " shells";
            EXPECT_GT(skin_sum, 0.0) << mesh << ", " << shells << " shells";
        }
    }
}

TEST(ReferenceTint, RejectsAMalformedTint) {
    pelt::bake::BakeResult bake = uniform_tint(slab_bake(0.1f), glm::vec2(1.0f, 0.0f));
    bake.tint.pop_back();
    EXPECT_THROW({ const ReferenceRenderer reference(scene("plane"), bake); }, pelt::Error);
    bake.tint.push_back(std::nanf(""));
    EXPECT_THROW({ const ReferenceRenderer reference(scene("plane"), bake); }, pelt::Error);
}

} // namespace
