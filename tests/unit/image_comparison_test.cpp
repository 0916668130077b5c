// The reference comparison's pixel sets and PSNRs (engine::silhouette_band, engine::compare_with_reference,
// docs/accuracy.md "Three meshes") on a hand-made image with known answers: which covered pixels lie in
// the band along the skin's silhouette and which inside it, and the PSNR of each set from the errors put
// there.
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/gtc/packing.hpp>
#include <glm/vec4.hpp>

namespace {

constexpr uint32_t kWidth = 20;
constexpr uint32_t kHeight = 10;

// Covered: columns 2 .. 17 of every row; the skin: columns 5 .. 14. The skin's edges are the pairs (4, 5)
// and (14, 15), so a band of radius 3 holds columns 1 .. 8 and 11 .. 18 where covered (2 .. 8, 11 .. 17)
// and the interior columns 9 and 10.
pelt::engine::ReferenceImage reference_image(float value) {
    pelt::engine::ReferenceImage image;
    image.width = kWidth;
    image.height = kHeight;
    image.rgba.assign(kWidth * kHeight, glm::vec4(value, value, value, 1.0f));
    image.covered.assign(kWidth * kHeight, 0);
    image.skin.assign(kWidth * kHeight, 0);
    for (uint32_t y = 0; y < kHeight; ++y) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            image.covered[y * kWidth + x] = x >= 2 && x <= 17;
            image.skin[y * kWidth + x] = x >= 5 && x <= 14;
        }
    }
    return image;
}

TEST(ImageComparison, BandAndInteriorOfTheSkinsSilhouette) {
    const pelt::engine::ReferenceImage reference = reference_image(0.25f);
    const std::vector<uint8_t> band = pelt::engine::silhouette_band(reference, 3);
    ASSERT_EQ(band.size(), size_t(kWidth) * kHeight);
    for (uint32_t y = 0; y < kHeight; ++y) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            const bool expected = (x >= 2 && x <= 8) || (x >= 11 && x <= 17);
            EXPECT_EQ(band[y * kWidth + x] != 0, expected) << x << ", " << y;
        }
    }
    // Linear error 0.1 in the band, 0.01 inside it, none on the background (not covered).
    std::vector<uint16_t> image(4 * size_t(kWidth) * kHeight);
    for (uint32_t y = 0; y < kHeight; ++y) {
        for (uint32_t x = 0; x < kWidth; ++x) {
            const size_t p = y * kWidth + x;
            const float error = !reference.covered[p] ? 0.0f : (band[p] ? 0.1f : 0.01f);
            for (int c = 0; c < 3; ++c) {
                image[4 * p + c] = glm::packHalf1x16(0.25f + error);
            }
            image[4 * p + 3] = glm::packHalf1x16(1.0f);
        }
    }
    const pelt::engine::ImageComparison c =
        pelt::engine::compare_with_reference(std::as_bytes(std::span(image)), reference);
    EXPECT_EQ(c.covered_pixels, 16u * kHeight);
    EXPECT_EQ(c.silhouette_pixels, 14u * kHeight);
    EXPECT_EQ(c.interior_pixels, 2u * kHeight);
    // In linear radiance (peak 1) with the half-float rounding of 0.35 and 0.26 (ulp 2^-12 there).
    const double band_error = double(glm::unpackHalf1x16(glm::packHalf1x16(0.35f))) - 0.25;
    EXPECT_NEAR(c.psnr_linear_silhouette, -20.0 * std::log10(band_error), 1e-9);
    // The interior in 8-bit sRGB: the same difference of codes in every pixel.
    const auto code = [](float v) {
        const uint16_t pixel[4] = {glm::packHalf1x16(v), glm::packHalf1x16(v), glm::packHalf1x16(v),
                                   glm::packHalf1x16(1.0f)};
        return int(pelt::engine::encode_srgb8(std::as_bytes(std::span(pixel)), 1, 1)[0]);
    };
    const int steps = code(0.26f) - code(0.25f);
    ASSERT_GT(steps, 0);
    EXPECT_NEAR(c.psnr_srgb8_interior, 20.0 * std::log10(255.0 / steps), 1e-9);
    EXPECT_GT(c.psnr_srgb8_interior, c.psnr_srgb8_silhouette + 10.0);
    // Without a skin mask there is no band and no interior figure.
    pelt::engine::ReferenceImage unmasked = reference;
    unmasked.skin.clear();
    EXPECT_TRUE(pelt::engine::silhouette_band(unmasked, 3).empty());
    const pelt::engine::ImageComparison d =
        pelt::engine::compare_with_reference(std::as_bytes(std::span(image)), unmasked);
    EXPECT_EQ(d.silhouette_pixels, 0u);
    EXPECT_EQ(d.interior_pixels, d.covered_pixels);
}

} // namespace
