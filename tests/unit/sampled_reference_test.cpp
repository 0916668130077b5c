// A sampled reference (ReferenceOptions::traced, docs/accuracy.md "Sampled references"): the pixels it
// lights are the full render's bit for bit and the rest keep their coverage; compare_with_reference's
// figures are over the lit pixels, equal to the unmasked ones when every covered pixel is lit; pelt-bench's
// block sampler (samples/bench/reference_store.cpp) draws whole blocks of covered pixels, reproducibly,
// and its 95% range holds the full image's PSNR.
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "reference_store.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <glm/gtc/packing.hpp>
#include <glm/vec4.hpp>

#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/mesh.h"

namespace {

using pelt::engine::ReferenceImage;

// The fur ball of reference_test.cpp's RendersAFiniteImageOfTheSphere: the sphere under the default sources,
// a density of five values in a fixed pattern.
struct SphereScene {
    pelt::engine::ReferenceScene scene;
    pelt::bake::BakeResult bake;
};

SphereScene sphere_scene() {
    SphereScene s;
    s.scene.surface = pelt::engine::reference_surface("sphere");
    s.scene.fur_length = 0.05f;
    s.scene.tiling = glm::vec2(40.0f, 20.0f);
    s.scene.lighting = pelt::engine::default_reference_lighting();
    const glm::vec3 lo(-1.0f), hi(1.0f);
    s.scene.view_projection =
        pelt::engine::view_projection(pelt::engine::default_camera(lo, hi), 20.0f / 16.0f, lo, hi);
    s.bake.config = pelt::bake::default_config();
    s.bake.config.volume.size = {8, 8, 4};
    s.bake.density.resize(8 * 8 * 4);
    for (size_t i = 0; i < s.bake.density.size(); ++i) {
        s.bake.density[i] = float((i * 7919) % 5) * 0.1f;
    }
    return s;
}

constexpr uint32_t kWidth = 20;
constexpr uint32_t kHeight = 16;

TEST(SampledReference, LitPixelsAreTheFullRendersBitForBit) {
    const SphereScene s = sphere_scene();
    pelt::engine::ReferenceOptions options;
    options.directions = 64;
    const ReferenceImage full = pelt::engine::render_reference(s.scene, s.bake, kWidth, kHeight, options);
    EXPECT_TRUE(full.traced.empty());
    options.traced.assign(size_t(kWidth) * kHeight, 0);
    for (size_t p = 0; p < options.traced.size(); ++p) {
        options.traced[p] = (p * 2654435761u) % 7 < 3 ? 1 : 0;
    }
    const ReferenceImage sampled = pelt::engine::render_reference(s.scene, s.bake, kWidth, kHeight, options);
    EXPECT_EQ(sampled.traced, options.traced);
    ASSERT_EQ(sampled.covered, full.covered);
    ASSERT_EQ(sampled.skin, full.skin);
    size_t lit = 0;
    size_t unknown = 0;
    for (size_t p = 0; p < full.rgba.size(); ++p) {
        if (options.traced[p] != 0 || full.covered[p] == 0) {
            EXPECT_EQ(sampled.rgba[p], full.rgba[p]) << p;
            EXPECT_TRUE(pelt::engine::reference_pixel_known(sampled, p));
            lit += full.covered[p];
        } else {
            EXPECT_EQ(sampled.rgba[p], glm::vec4(0.0f)) << p;
            EXPECT_FALSE(pelt::engine::reference_pixel_known(sampled, p));
            ++unknown;
        }
    }
    EXPECT_GT(lit, 10u);
    EXPECT_GT(unknown, 10u);
    // Nothing lit: the coverage alone.
    options.traced.assign(size_t(kWidth) * kHeight, 0);
    const ReferenceImage coverage = pelt::engine::render_reference(s.scene, s.bake, kWidth, kHeight, options);
    EXPECT_EQ(coverage.covered, full.covered);
    EXPECT_EQ(coverage.skin, full.skin);
}

TEST(SampledReference, RejectsAMaskOfTheWrongSize) {
    const SphereScene s = sphere_scene();
    pelt::engine::ReferenceOptions options;
    options.directions = 16;
    options.traced.assign(size_t(kWidth) * kHeight - 1, 1);
    try {
        pelt::engine::render_reference(s.scene, s.bake, kWidth, kHeight, options);
        FAIL() << "a mask of the wrong size was accepted";
    } catch (const pelt::Error& e) {
        EXPECT_NE(std::string(e.what()).find("ReferenceOptions::traced"), std::string::npos) << e.what();
    }
}

// A reference of kWidth x kHeight, covered in columns 2 .. 17 (the skin 5 .. 14), radiance 0.25, and an
// image with a linear error growing with the pixel's index on the covered pixels.
ReferenceImage striped_reference() {
    ReferenceImage image;
    image.width = kWidth;
    image.height = kHeight;
    image.rgba.assign(size_t(kWidth) * kHeight, glm::vec4(0.25f, 0.25f, 0.25f, 1.0f));
    image.covered.assign(size_t(kWidth) * kHeight, 0);
    image.skin.assign(size_t(kWidth) * kHeight, 0);
    for (uint32_t y = 0; y < kHeight; ++y) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            image.covered[y * kWidth + x] = x >= 2 && x <= 17;
            image.skin[y * kWidth + x] = x >= 5 && x <= 14;
        }
    }
    return image;
}

std::vector<std::byte> image_with_errors(const ReferenceImage& reference) {
    std::vector<uint16_t> image(4 * size_t(kWidth) * kHeight);
    for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p) {
        const float error = reference.covered[p] != 0 ? 0.002f * float(p % 37) : 0.0f;
        for (int c = 0; c < 3; ++c) {
            image[4 * p + c] = glm::packHalf1x16(reference.rgba[p][c] + error);
        }
        image[4 * p + 3] = glm::packHalf1x16(1.0f);
    }
    const auto bytes = std::as_bytes(std::span(image));
    return {bytes.begin(), bytes.end()};
}

TEST(SampledReference, ComparisonIsOverTheLitPixels) {
    const ReferenceImage reference = striped_reference();
    const std::vector<std::byte> image = image_with_errors(reference);
    const pelt::engine::ImageComparison all = pelt::engine::compare_with_reference(image, reference);
    EXPECT_EQ(all.lit_pixels, all.covered_pixels);
    // Every covered pixel lit (and none of the background): the same figures.
    ReferenceImage lit_covered = reference;
    lit_covered.traced = reference.covered;
    const pelt::engine::ImageComparison same = pelt::engine::compare_with_reference(image, lit_covered);
    EXPECT_NEAR(same.psnr_srgb8_covered, all.psnr_srgb8_covered, 1e-9);
    EXPECT_NEAR(same.psnr_linear_covered, all.psnr_linear_covered, 1e-9);
    EXPECT_NEAR(same.psnr_srgb8, all.psnr_srgb8, 1e-9);
    EXPECT_NEAR(same.psnr_linear, all.psnr_linear, 1e-9);
    EXPECT_EQ(same.psnr_srgb8_silhouette, all.psnr_srgb8_silhouette);
    EXPECT_EQ(same.psnr_srgb8_interior, all.psnr_srgb8_interior);
    EXPECT_NEAR(same.mean_linear, all.mean_linear, 1e-12);
    // Some rows lit (each with the whole image's share of band pixels, so the post-stratified covered
    // figures are those rows' own): the figures of those rows' covered pixels; the whole image's takes
    // their mean error for every covered pixel.
    ReferenceImage sampled = reference;
    sampled.traced.assign(size_t(kWidth) * kHeight, 0);
    ReferenceImage rows = reference; // the lit rows alone, as an image of their own
    rows.height = 0;
    rows.rgba.clear();
    rows.covered.clear();
    rows.skin.clear();
    std::vector<std::byte> row_image;
    for (uint32_t y = 1; y < kHeight; y += 3) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            const size_t p = size_t(y) * kWidth + x;
            sampled.traced[p] = 1;
            rows.rgba.push_back(reference.rgba[p]);
            rows.covered.push_back(reference.covered[p]);
            rows.skin.push_back(reference.skin[p]);
            row_image.insert(row_image.end(), image.begin() + 8 * p, image.begin() + 8 * (p + 1));
        }
        ++rows.height;
    }
    const pelt::engine::ImageComparison part = pelt::engine::compare_with_reference(image, sampled);
    const pelt::engine::ImageComparison alone = pelt::engine::compare_with_reference(row_image, rows);
    EXPECT_EQ(part.covered_pixels, all.covered_pixels);
    EXPECT_EQ(part.lit_pixels, alone.covered_pixels);
    EXPECT_NEAR(part.psnr_srgb8_covered, alone.psnr_srgb8_covered, 1e-9);
    EXPECT_NEAR(part.psnr_linear_covered, alone.psnr_linear_covered, 1e-9);
    EXPECT_NEAR(part.psnr_srgb8_silhouette, alone.psnr_srgb8_silhouette, 1e-9);
    EXPECT_NEAR(part.psnr_srgb8_interior, alone.psnr_srgb8_interior, 1e-9);
    EXPECT_NEAR(part.mean_linear, alone.mean_linear, 1e-12);
    // The background is exact, so the whole image's mean squared error is the covered one's times the
    // covered share.
    const double share = double(all.covered_pixels) / double(kWidth * kHeight);
    EXPECT_NEAR(part.psnr_srgb8, part.psnr_srgb8_covered - 10.0 * std::log10(share), 1e-9);
    EXPECT_NE(part.psnr_srgb8_covered, all.psnr_srgb8_covered);
}

// Lit pixels out of proportion to the band's share: the covered figure weights the band's and the
// interior's mean errors by their shares of the whole image's covered pixels, not by their lit counts.
TEST(SampledReference, CoveredFigureIsPostStratifiedByTheBand) {
    const ReferenceImage reference = striped_reference();
    const std::vector<uint8_t> band =
        pelt::engine::silhouette_band(reference, pelt::engine::silhouette_radius);
    // Errors ten times larger in the band than inside it.
    std::vector<uint16_t> texels(4 * size_t(kWidth) * kHeight);
    for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p) {
        const float error = reference.covered[p] == 0 ? 0.0f : (band[p] != 0 ? 0.1f : 0.01f);
        for (int c = 0; c < 3; ++c) {
            texels[4 * p + c] = glm::packHalf1x16(reference.rgba[p][c] + error);
        }
        texels[4 * p + 3] = glm::packHalf1x16(1.0f);
    }
    const auto bytes = std::as_bytes(std::span(texels));
    const std::vector<std::byte> image(bytes.begin(), bytes.end());
    ReferenceImage sampled = reference;
    sampled.traced.assign(size_t(kWidth) * kHeight, 0);
    for (size_t p = 0; p < sampled.traced.size(); ++p) {
        // Every interior pixel, the band's in rows 0 and 1 only.
        sampled.traced[p] = band[p] == 0 || p / kWidth < 2 ? 1 : 0;
    }
    const std::vector<std::byte> a8 = pelt::engine::encode_srgb8(image, kWidth, kHeight);
    const std::vector<std::byte> b8 =
        pelt::engine::encode_srgb8(pelt::engine::to_rgba16f(reference), kWidth, kHeight);
    double sum[2] = {0.0, 0.0}; // lit band, interior
    double count[2] = {0.0, 0.0};
    double total[2] = {0.0, 0.0}; // covered pixels of the image in the band, out of it
    for (size_t p = 0; p < size_t(kWidth) * kHeight; ++p) {
        if (reference.covered[p] == 0) {
            continue;
        }
        const int set = band[p] != 0 ? 0 : 1;
        total[set] += 1.0;
        if (sampled.traced[p] == 0) {
            continue;
        }
        for (int c = 0; c < 3; ++c) {
            const double d = double(int(a8[4 * p + c]) - int(b8[4 * p + c]));
            sum[set] += d * d;
            count[set] += 1.0;
        }
    }
    const double share = total[0] / (total[0] + total[1]);
    const double mse = share * sum[0] / count[0] + (1.0 - share) * sum[1] / count[1];
    const pelt::engine::ImageComparison c = pelt::engine::compare_with_reference(image, sampled);
    EXPECT_NEAR(c.psnr_srgb8_covered, 10.0 * std::log10(255.0 * 255.0 / mse), 1e-9);
    const double pooled = (sum[0] + sum[1]) / (count[0] + count[1]);
    EXPECT_GT(std::abs(mse - pooled), 0.01 * mse); // the case tells the two apart
    EXPECT_NEAR(c.psnr_srgb8_silhouette, 10.0 * std::log10(255.0 * 255.0 * count[0] / sum[0]), 1e-9);
    EXPECT_NEAR(c.psnr_srgb8_interior, 10.0 * std::log10(255.0 * 255.0 * count[1] / sum[1]), 1e-9);
    // The bench's range is centred on the same estimate.
    const auto range = pelt::bench::sampled_psnr_range(image, sampled, 4);
    ASSERT_TRUE(range.has_value());
    EXPECT_LE(range->low, c.psnr_srgb8_covered);
    EXPECT_GE(range->high, c.psnr_srgb8_covered);
}

TEST(SampledReference, BlocksAreWholeCoveredAndReproducible) {
    const ReferenceImage reference = striped_reference();
    size_t population = 0;
    const std::vector<uint8_t> mask = pelt::bench::sample_blocks(reference, 4, 6, &population);
    // 5 x 4 blocks of 4 x 4; columns 2 .. 17 touch every block column.
    EXPECT_EQ(population, 20u);
    ASSERT_EQ(mask.size(), size_t(kWidth) * kHeight);
    size_t lit = 0;
    for (uint32_t by = 0; by < 4; ++by) {
        for (uint32_t bx = 0; bx < 5; ++bx) {
            const uint8_t first = mask[size_t(4 * by) * kWidth + 4 * bx];
            for (uint32_t p = 0; p < 16; ++p) {
                EXPECT_EQ(mask[size_t(4 * by + p / 4) * kWidth + 4 * bx + p % 4], first) << bx << ", " << by;
            }
            lit += first;
        }
    }
    EXPECT_EQ(lit, 6u);
    EXPECT_EQ(pelt::bench::sample_blocks(reference, 4, 6, nullptr), mask);
    // More than there are: every block holding a covered pixel, none of the others.
    ReferenceImage narrow = reference;
    for (size_t p = 0; p < narrow.covered.size(); ++p) {
        narrow.covered[p] = p % kWidth < 4 ? 1 : 0;
    }
    const std::vector<uint8_t> every = pelt::bench::sample_blocks(narrow, 4, 100, &population);
    EXPECT_EQ(population, 4u);
    for (size_t p = 0; p < every.size(); ++p) {
        EXPECT_EQ(every[p], p % kWidth < 4 ? 1 : 0) << p;
    }
}

TEST(SampledReference, RangeHoldsTheFullImagesPsnr) {
    const ReferenceImage reference = striped_reference();
    const std::vector<std::byte> image = image_with_errors(reference);
    const double full = pelt::engine::compare_with_reference(image, reference).psnr_srgb8_covered;
    EXPECT_FALSE(pelt::bench::sampled_psnr_range(image, reference, 4).has_value());
    ReferenceImage sampled = reference;
    sampled.traced = pelt::bench::sample_blocks(reference, 4, 10, nullptr);
    const auto range = pelt::bench::sampled_psnr_range(image, sampled, 4);
    ASSERT_TRUE(range.has_value());
    const double estimate = pelt::engine::compare_with_reference(image, sampled).psnr_srgb8_covered;
    EXPECT_LT(range->low, estimate);
    EXPECT_GT(range->high, estimate);
    EXPECT_LT(range->low, full);
    EXPECT_GT(range->high, full);
    // Every block drawn: no sampling error is left.
    sampled.traced = pelt::bench::sample_blocks(reference, 4, 20, nullptr);
    const auto exact = pelt::bench::sampled_psnr_range(image, sampled, 4);
    ASSERT_TRUE(exact.has_value());
    EXPECT_NEAR(exact->low, full, 1e-9);
    EXPECT_NEAR(exact->high, full, 1e-9);
}

} // namespace

// The reference cache's key (samples/bench/reference_store.h): the SH and the lobes change it only under the
// baked light media that read them, so a bent bake's baked-SH diagnostic is never the flat one's from the
// cache, while the exact light's renders are shared by every bake of one density.
TEST(ReferenceCacheKey, NamesTheBakedTransferOnlyWhereItIsRead) {
    using Medium = pelt::engine::ReferenceOptions::LightMedium;
    SphereScene s = sphere_scene();
    const size_t voxels = s.bake.density.size();
    s.bake.config.transfer.bands = 2;
    s.bake.sh.assign(voxels * 4, 0.25f);
    s.bake.lobes.assign(voxels * s.bake.config.lobe_floats(), 0.5f);
    pelt::bake::BakeResult other_sh = s.bake;
    other_sh.sh[3] = 0.5f;
    pelt::bake::BakeResult other_lobes = s.bake;
    other_lobes.lobes[1] = 0.25f;
    pelt::bake::BakeResult other_bands = s.bake;
    other_bands.config.transfer.bands = 3;
    const auto key = [&](const pelt::bake::BakeResult& bake, Medium medium) {
        pelt::engine::ReferenceOptions options;
        options.light_medium = medium;
        return pelt::bench::reference_key(s.scene, options, bake, kWidth, kHeight);
    };
    for (const Medium medium : {Medium::curved, Medium::flat}) {
        EXPECT_EQ(key(s.bake, medium), key(other_sh, medium));
        EXPECT_EQ(key(s.bake, medium), key(other_lobes, medium));
        EXPECT_EQ(key(s.bake, medium), key(other_bands, medium));
    }
    for (const Medium medium : {Medium::baked_sh, Medium::baked_sh_horizon}) {
        EXPECT_NE(key(s.bake, medium), key(other_sh, medium));
        EXPECT_EQ(key(s.bake, medium), key(other_lobes, medium));
        EXPECT_NE(key(s.bake, medium), key(other_bands, medium));
    }
    EXPECT_NE(key(s.bake, Medium::baked_lobes), key(other_lobes, Medium::baked_lobes));
    EXPECT_EQ(key(s.bake, Medium::baked_lobes), key(other_sh, Medium::baked_lobes));
    EXPECT_NE(key(s.bake, Medium::baked_lobes), key(other_bands, Medium::baked_lobes));
    // The media differ from each other.
    EXPECT_NE(key(s.bake, Medium::baked_sh), key(s.bake, Medium::baked_lobes));
    // baked_lobes_map reads the lobes and the direct-light map.
    pelt::bake::BakeResult mapped = s.bake;
    mapped.config.transfer.direct_map = 2;
    mapped.direct_map.assign(mapped.config.voxel_count() * 4, 0.5f);
    pelt::bake::BakeResult other_map = mapped;
    other_map.direct_map[3] = 0.25f;
    pelt::bake::BakeResult mapped_lobes = mapped;
    mapped_lobes.lobes[1] = 0.25f;
    EXPECT_NE(key(mapped, Medium::baked_lobes_map), key(other_map, Medium::baked_lobes_map));
    EXPECT_NE(key(mapped, Medium::baked_lobes_map), key(mapped_lobes, Medium::baked_lobes_map));
    EXPECT_NE(key(mapped, Medium::baked_lobes_map), key(mapped, Medium::baked_lobes));
    EXPECT_EQ(key(mapped, Medium::baked_lobes), key(other_map, Medium::baked_lobes));
}
