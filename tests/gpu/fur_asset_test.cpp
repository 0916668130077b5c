// FurAsset on the device: the default bake uploaded with every storage option and read back texture by
// texture; the bits must equal the CPU encoding (encode_fur_textures) exactly, so what decode_lobes
// computes on the CPU is what a shader samples at texel centres. Then images: the shell renderer with
// 8-bit and float16 storage against float32, within bounds derived from the storage's quantization.
// Validation (with synchronization validation) must stay silent through uploads, readbacks and renders.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/packing.hpp>
#include <gtest/gtest.h>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/image.h"
#include "support/render_bench.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

using engine::AxisEncoding;
using engine::Precision;

const bake::BakeResult& default_bake() {
    static const bake::BakeResult result =
        bake::bake(bake::default_config(), {.backend = bake::Backend::cpu});
    return result;
}

std::vector<std::byte> read_back(const gpu::Context& ctx, gpu::Image& image) {
    std::vector<std::byte> bytes(image.byte_size());
    gpu::read_image(ctx, image, bytes);
    return bytes;
}

class FurAssetTest : public VulkanTest {};

TEST_F(FurAssetTest, TexturesReadBackAsTheCpuEncoding) {
    const bake::BakeResult& bake = default_bake();
    for (const Precision precision : {Precision::float32, Precision::float16, Precision::unorm8}) {
        for (const AxisEncoding axes :
             {AxisEncoding::unit_vector, AxisEncoding::octahedral16, AxisEncoding::octahedral8}) {
            SCOPED_TRACE(std::string(to_string(precision)) + " " + to_string(axes));
            const engine::StorageOptions storage{precision, axes};
            engine::FurAsset asset(ctx(), bake, storage);
            const engine::FurTextures expected = engine::encode_fur_textures(bake, storage);

            EXPECT_EQ(asset.bands(), bake.config.transfer.bands);
            EXPECT_EQ(asset.size(), bake.config.volume.size);
            EXPECT_EQ(asset.density().layers(), bake.config.volume.size[2]);
            // 5 bands: g*_1..4 in one RGBA group; 4 axes in 2 octahedral pairs or 4 unit-vector groups.
            EXPECT_EQ(asset.coefficients().layers(), bake.config.volume.size[2]);
            EXPECT_EQ(asset.axes().layers(),
                      bake.config.volume.size[2] * (axes == AxisEncoding::unit_vector ? 4u : 2u));
            EXPECT_EQ(asset.axes().format(), expected.axes.format);
            EXPECT_EQ(asset.hair().layers(), bake.config.volume.size[2]);
            EXPECT_EQ(asset.hair().format(), VK_FORMAT_R16G16B16A16_SFLOAT);
            EXPECT_EQ(asset.hair().width(), bake.config.volume.size[0]);
            EXPECT_EQ(asset.hair().height(), bake.config.volume.size[1]);
            EXPECT_EQ(asset.texture_bytes(), expected.byte_size());
            EXPECT_EQ(asset.coefficient_scales(), expected.coefficient_scales);
            EXPECT_NE(asset.sampler().handle(), VK_NULL_HANDLE);

            // Read twice: the second readback checks the image went back to SHADER_READ_ONLY intact.
            for (int pass = 0; pass < 2; ++pass) {
                EXPECT_EQ(read_back(ctx(), asset.density()), expected.density.texels);
                EXPECT_EQ(read_back(ctx(), asset.coefficients()), expected.coefficients.texels);
                EXPECT_EQ(read_back(ctx(), asset.axes()), expected.axes.texels);
                EXPECT_EQ(read_back(ctx(), asset.hair()), expected.hair.texels);
            }
        }
    }
}

TEST_F(FurAssetTest, Float32UnitVectorsDecodeBitIdentical) {
    const bake::BakeResult& bake = default_bake();
    const engine::StorageOptions storage{Precision::float32, AxisEncoding::unit_vector};
    engine::FurAsset asset(ctx(), bake, storage);
    engine::FurTextures textures = engine::encode_fur_textures(bake, storage);
    textures.density.texels = read_back(ctx(), asset.density());
    textures.coefficients.texels = read_back(ctx(), asset.coefficients());
    textures.axes.texels = read_back(ctx(), asset.axes());
    EXPECT_EQ(engine::decode_density(textures), bake.density);
    EXPECT_EQ(engine::decode_lobes(textures), bake.lobes);
}

// The hair texture as the shader samples it: the bake's tint and hair direction rounded to half floats,
// and (1, 0, 0, 0) in every texel for a bake without either (a density-volume bake, an older bake file).
TEST_F(FurAssetTest, HairReadsBackAsHalfFloatsAndNeutralWithoutTintOrDirection) {
    const bake::BakeResult& bake = default_bake();
    ASSERT_TRUE(bake.has_tint());
    ASSERT_TRUE(bake.has_direction());
    engine::FurAsset asset(ctx(), bake);
    EXPECT_TRUE(asset.tinted());
    EXPECT_TRUE(asset.directed());
    engine::FurTextures textures = engine::encode_fur_textures(bake, {});
    textures.hair.texels = read_back(ctx(), asset.hair());
    const std::vector<float> tint = engine::decode_tint(textures);
    const std::vector<float> direction = engine::decode_direction(textures);
    ASSERT_EQ(tint.size(), bake.tint.size());
    ASSERT_EQ(direction.size(), bake.direction.size());
    for (size_t i = 0; i < tint.size(); ++i) {
        ASSERT_EQ(tint[i], glm::unpackHalf1x16(glm::packHalf1x16(bake.tint[i]))) << i;
        ASSERT_EQ(direction[i], glm::unpackHalf1x16(glm::packHalf1x16(bake.direction[i]))) << i;
    }
    bake::BakeResult neutral = bake;
    neutral.tint.clear();
    neutral.direction.clear();
    engine::FurAsset plain(ctx(), neutral);
    EXPECT_FALSE(plain.tinted());
    EXPECT_FALSE(plain.directed());
    textures.hair.texels = read_back(ctx(), plain.hair());
    const std::vector<float> neutral_tint = engine::decode_tint(textures);
    const std::vector<float> straight = engine::decode_direction(textures);
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        ASSERT_EQ(neutral_tint[2 * v], 1.0f) << v;
        ASSERT_EQ(neutral_tint[2 * v + 1], 0.0f) << v;
        ASSERT_EQ(straight[2 * v], 0.0f) << v;
        ASSERT_EQ(straight[2 * v + 1], 0.0f) << v;
    }
}

TEST_F(FurAssetTest, DefaultStorageSizeIsReported) {
    engine::FurAsset asset(ctx(), default_bake());
    // Per voxel: RG16F (density, g*_0) 4 B + RGBA16F g*_1..4 8 B + two RGBA16_SNORM axis pairs 16 B + RGBA16F
    // hair (tint, direction) 8 B = 36 B, times 32 x 32 x 16 voxels.
    EXPECT_EQ(asset.texture_bytes(), 589824u);
    // The default bake's 32 x 32 direct-light map: 1024 half floats a voxel.
    EXPECT_EQ(asset.direct_map_bytes(), 32u * 32 * 16 * 1024 * 2);
    std::printf("default fur textures: %llu bytes, direct-light map %llu bytes\n",
                static_cast<unsigned long long>(asset.texture_bytes()),
                static_cast<unsigned long long>(asset.direct_map_bytes()));
}

// The direct-light map's texture holds the bake's values (half floats already) at texel (x M + a, y M + b) of
// layer k for map texel (a, b) of voxel (x, y, k).
TEST_F(FurAssetTest, DirectMapReadsBackInItsLayout) {
    const bake::BakeResult& bake = default_bake();
    engine::FurAsset asset(ctx(), bake);
    ASSERT_TRUE(asset.has_direct_map());
    const uint32_t m = asset.direct_map_size();
    const auto [X, Y, Z] = bake.config.volume.size;
    const std::vector<std::byte> bytes = read_back(ctx(), asset.direct_map());
    ASSERT_EQ(bytes.size(), size_t(X) * m * Y * m * Z * 2);
    const auto* texels = reinterpret_cast<const uint16_t*>(bytes.data());
    size_t checked = 0;
    for (uint32_t k = 0; k < Z; k += 5) {
        for (uint32_t j = 0; j < Y; j += 7) {
            for (uint32_t i = 0; i < X; i += 3) {
                for (uint32_t n = 0; n < m * m; n += 37) {
                    const uint32_t a = n % m;
                    const uint32_t b = n / m;
                    const float stored =
                        glm::unpackHalf1x16(texels[(size_t(k) * Y * m + j * m + b) * X * m + i * m + a]);
                    ASSERT_EQ(stored, bake.direct_map[((size_t(k) * Y + j) * X + i) * m * m + n])
                        << "voxel " << i << " " << j << " " << k << " texel " << n;
                    ++checked;
                }
            }
        }
    }
    EXPECT_GT(checked, 1000u);
    // A bake without a map binds a 1 x 1 texel of 0.
    bake::BakeResult without = bake;
    without.direct_map.clear();
    const engine::FurAsset plain(ctx(), without);
    EXPECT_FALSE(plain.has_direct_map());
    EXPECT_EQ(plain.direct_map_bytes(), 0u);
}

// 8-bit storage at the default bake: RG8 (density, g*_0) 2 B + RGBA8 g*_1..4 4 B + the RGBA16F hair 8 B per
// voxel, plus the axes: two RGBA16_SNORM pairs 16 B, two RGBA8_SNORM pairs 8 B or four RGBA8_SNORM unit
// vectors 16 B.
TEST_F(FurAssetTest, EightBitStorageSizeIsReported) {
    const std::pair<AxisEncoding, VkDeviceSize> cases[] = {{AxisEncoding::unit_vector, 491520},
                                                           {AxisEncoding::octahedral16, 491520},
                                                           {AxisEncoding::octahedral8, 360448}};
    for (const auto& [axes, bytes] : cases) {
        const engine::FurAsset asset(ctx(), default_bake(), {Precision::unorm8, axes});
        EXPECT_EQ(asset.texture_bytes(), bytes) << to_string(axes);
        EXPECT_EQ(asset.density().format(), VK_FORMAT_R8G8_UNORM);
        EXPECT_EQ(asset.coefficients().format(), VK_FORMAT_R8G8B8A8_SNORM);
    }
}

// A synthetic 5-band bake (no GPU bake, to keep lavapipe fast), smooth so that linear filtering matters
// little: density in [0.05, 0.95], g*_0 in [0.5, 2.5] and g*_1..4 of amplitudes 0.8, 0.3, 0.12, 0.05, so
// that the 8-bit scales differ from 1 and from each other (a scale missing or misplaced in the shader
// moves the image far past the bounds below); axes tilted up to 60 degrees from the normal.
constexpr uint32_t kBands = 5;
constexpr std::array<float, kBands> kAmplitude = {2.5f, 0.8f, 0.3f, 0.12f, 0.05f};

bake::BakeResult smooth_bake() {
    const float w = 2.0f * 3.14159265f / 16.0f;
    return filled_bake({16, 16, 4}, kBands,
                       [w](uint32_t i, uint32_t j, uint32_t k, float& density, float* lobe) {
                           density = 0.5f + 0.45f * std::sin(w * float(i + 2 * k)) * std::cos(w * float(j));
                           lobe[0] = kAmplitude[0] * (0.6f + 0.4f * std::cos(w * float(i + j + k)));
                           for (uint32_t l = 1; l < kBands; ++l) {
                               float* band = lobe + 1 + 4 * (l - 1);
                               band[0] = kAmplitude[l] * std::sin(w * float(l * i + j) + float(k));
                               const float theta = 1.047f * (0.5f + 0.5f * std::sin(w * float(i + l)));
                               const float phi = w * float(j + 3 * l + k);
                               band[1] = std::sin(theta) * std::cos(phi);
                               band[2] = std::sin(theta) * std::sin(phi);
                               band[3] = std::cos(theta);
                           }
                       });
}

// The bake with the density and g* the storage decodes to (decode_density, decode_lobes) and its own axes
// (re-encoding decoded octahedral axes need not give the same codes): with the same axis encoding, as
// float32 it samples the values the storage itself holds.
bake::BakeResult as_stored(const bake::BakeResult& bake, const engine::StorageOptions& storage) {
    const engine::FurTextures textures = engine::encode_fur_textures(bake, storage);
    const std::vector<float> lobes = engine::decode_lobes(textures);
    const uint32_t stride = bake.config.lobe_floats();
    bake::BakeResult stored = bake;
    stored.density = engine::decode_density(textures);
    for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
        for (uint32_t l = 0; l < bake.config.transfer.bands; ++l) {
            const size_t g = v * stride + (l == 0 ? 0 : 1 + 4 * (l - 1));
            stored.lobes[g] = lobes[g];
        }
    }
    return stored;
}

// Largest |a - b| per RGBA channel of two premultiplied RGBA16F images.
glm::dvec4 max_difference(const std::vector<std::byte>& a, const std::vector<std::byte>& b) {
    EXPECT_EQ(a.size(), b.size());
    glm::dvec4 d(0.0);
    for (size_t i = 0; i + 2 <= std::min(a.size(), b.size()); i += 2) {
        uint16_t ha;
        uint16_t hb;
        std::memcpy(&ha, &a[i], 2);
        std::memcpy(&hb, &b[i], 2);
        const int c = int(i / 2 % 4);
        d[c] = std::max(d[c], std::abs(double(glm::unpackHalf1x16(ha)) - double(glm::unpackHalf1x16(hb))));
    }
    return d;
}

// The bound on |C - C'| per channel of two renders of the same scene whose fetched values differ by at most
// `density_error` (the density) and `error[l]` (g*_l), derived from the shell renderer's composite (coverage
// opacity, premultiplied alpha, skin opaque, at most one fragment of each of the n shells per pixel):
// C_i = a_i r_i + (1 - a_i) C_{i-1}, so the difference obeys
//   |E_i| <= |E_{i-1}| + |dr_i| + |da_i| R,   |E_0| <= |dr_skin|,
// R the largest radiance (every C_i is a convex combination of radiances, so |r_i - C_{i-1}| <= R), and the
// radiance albedo max(0, g*_0 Y00 L00 + sum_l g*_l sum_m Y_lm(axis) L_lm) is 1-Lipschitz through the max,
// |sum_m Y_lm L_lm| <= sqrt((2l + 1) / 4 pi) |L_l| (Cauchy-Schwarz; the band table interpolates values within
// that too). The axes are the same texels in both. Every fetch is bilinear: the same convex combination of
// texels in both, up to the filter weights, which a device quantizes to subTexelPrecisionBits (and may
// quantize differently per format), adding 2^-bits times the largest step between neighbouring texels along u
// and along v. Each image rounds every blend to half float: 2^-11 of R per write, n + 1 writes. Alpha: n
// times the density's error, plus its rounding.
glm::dvec4 image_bound(const engine::Frame& frame, const bake::BakeResult& bake, double density_error,
                       const std::array<double, kBands>& error, uint32_t sub_texel_bits) {
    const auto [X, Y, Z] = bake.config.volume.size;
    const uint32_t stride = bake.config.lobe_floats();
    const auto at = [&](const std::vector<float>& values, uint32_t i, uint32_t j, uint32_t k,
                        uint32_t per_voxel, uint32_t offset) {
        return values[((uint64_t(k) * Y + j % Y) * X + i % X) * per_voxel + offset];
    };
    // The largest step between neighbouring texels (the sampler repeats), along u plus along v.
    const auto steps = [&](const std::vector<float>& values, uint32_t per_voxel, uint32_t offset) {
        double du = 0.0;
        double dv = 0.0;
        for (uint32_t k = 0; k < Z; ++k) {
            for (uint32_t j = 0; j < Y; ++j) {
                for (uint32_t i = 0; i < X; ++i) {
                    const double x = at(values, i, j, k, per_voxel, offset);
                    du = std::max(du, std::abs(at(values, i + 1, j, k, per_voxel, offset) - x));
                    dv = std::max(dv, std::abs(at(values, i, j + 1, k, per_voxel, offset) - x));
                }
            }
        }
        return du + dv;
    };
    const double weight = std::ldexp(1.0, -int(sub_texel_bits));
    const double pi = 3.14159265358979323846;
    const double da = density_error + weight * steps(bake.density, 1, 0);
    glm::dvec3 dr(0.0);
    glm::dvec3 largest(0.0);
    for (uint32_t l = 0; l < kBands; ++l) {
        const uint32_t offset = l == 0 ? 0 : 1 + 4 * (l - 1);
        double g = 0.0;
        for (size_t v = 0; v < bake.config.voxel_count(); ++v) {
            g = std::max(g, double(std::abs(bake.lobes[v * stride + offset])));
        }
        const double dg = error[l] + weight * steps(bake.lobes, stride, offset);
        glm::dvec3 norm(0.0); // |L_l| per channel
        for (uint32_t m = 0; m < 2 * l + 1; ++m) {
            norm += glm::dvec3(frame.lighting.coefficients[l * l + m]) *
                    glm::dvec3(frame.lighting.coefficients[l * l + m]);
        }
        const glm::dvec3 term = std::sqrt((2.0 * l + 1.0) / (4.0 * pi)) * glm::sqrt(norm);
        dr += dg * term;
        largest += (g + dg) * term;
    }
    dr *= glm::dvec3(frame.albedo);
    largest *= glm::dvec3(frame.albedo);
    const double n = frame.shells;
    const double half = std::ldexp(1.0, -11);
    const glm::dvec3 rgb = (n + 1.0) * dr + n * da * largest + (n + 1.0) * 2.0 * half * largest;
    return glm::dvec4(rgb, n * da + (n + 1.0) * 2.0 * half);
}

struct StorageScene {
    static constexpr uint32_t width = 128;
    static constexpr uint32_t height = 96;
    // A plane seen from above: each pixel blends at most one fragment of each shell over the skin.
    engine::Mesh mesh = engine::make_plane(2.0f, 8);
    engine::MeshGpu gpu_mesh;
    engine::Frame frame;
    engine::ShellRenderer renderer;
    engine::OffscreenTarget target;
    explicit StorageScene(const gpu::Context& ctx)
        : gpu_mesh(ctx, mesh), renderer(ctx, VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT),
          target(ctx, width, height, VK_FORMAT_R16G16B16A16_SFLOAT) {
        frame = orbit_frame(gpu_mesh, width, height, kBands, 0.15f, {4.0f, 4.0f});
        // alpha = density: linear in the stored value, so the bound above holds as derived.
        frame.opacity = engine::ShellOpacity::coverage;
    }
    std::vector<std::byte> render(const gpu::Context& ctx, const bake::BakeResult& bake,
                                  const engine::StorageOptions& storage) {
        const engine::FurAsset fur(ctx, bake, storage);
        return engine::render_to_image(ctx, renderer, target, gpu_mesh, fur, frame);
    }
};

void expect_within(const glm::dvec4& difference, const glm::dvec4& bound, const char* what) {
    std::printf("%s: max difference (%.2e, %.2e, %.2e, %.2e), bound (%.2e, %.2e, %.2e, %.2e)\n", what,
                difference.r, difference.g, difference.b, difference.a, bound.r, bound.g, bound.b, bound.a);
    for (int c = 0; c < 4; ++c) {
        EXPECT_LE(difference[c], bound[c]) << what << ", channel " << c;
    }
}

// The 8-bit image against float32 within the bound of the 8-bit quantization (density 1 / 510, g*_0
// s_0 / 510, g*_l s_l / 254); against float32 of the values 8-bit decodes to (decode_lobes) within the bound
// of the filter weights and float rounding alone, so the shader multiplies by exactly the scales the CPU
// decode does; and float16 against float32 within the bound of half rounding (2^-11 of each value).
TEST_F(FurAssetTest, StoragePrecisionsRenderWithinTheirQuantizationBounds) {
    StorageScene scene(ctx());
    const bake::BakeResult bake = smooth_bake();
    const engine::StorageOptions float32{Precision::float32};
    const engine::StorageOptions float16{Precision::float16};
    const engine::StorageOptions unorm8{Precision::unorm8};
    const std::array<float, engine::fur_max_bands> scales =
        engine::encode_fur_textures(bake, unorm8).coefficient_scales;
    const uint32_t bits = ctx().properties().limits.subTexelPrecisionBits;

    const std::vector<std::byte> exact = scene.render(ctx(), bake, float32);
    const std::vector<std::byte> eight = scene.render(ctx(), bake, unorm8);
    const std::vector<std::byte> eight_as_float = scene.render(ctx(), as_stored(bake, unorm8), float32);
    const std::vector<std::byte> half = scene.render(ctx(), bake, float16);

    // The scene has fur to compare: most of the covered pixels are lit.
    size_t lit = 0;
    for (size_t i = 0; i < exact.size(); i += 8) {
        uint16_t red;
        std::memcpy(&red, &exact[i], 2);
        lit += glm::unpackHalf1x16(red) > 0.05f ? 1 : 0;
    }
    EXPECT_GT(lit, size_t(StorageScene::width * StorageScene::height / 10));

    std::array<double, kBands> quantization{};
    std::array<double, kBands> rounding{};
    std::array<double, kBands> half_rounding{};
    for (uint32_t l = 0; l < kBands; ++l) {
        quantization[l] = scales[l] * (l == 0 ? 1.0 / 510.0 : 1.0 / 254.0);
        rounding[l] = scales[l] * 1e-6; // the GPU's conversion to float and the scale's multiplication
        half_rounding[l] = kAmplitude[l] * std::ldexp(1.0, -11);
    }
    std::printf("subTexelPrecisionBits %u; 8-bit scales %.4f %.4f %.4f %.4f %.4f\n", bits, scales[0],
                scales[1], scales[2], scales[3], scales[4]);
    expect_within(max_difference(eight, exact),
                  image_bound(scene.frame, bake, 1.0 / 510.0, quantization, bits), "8-bit vs float32");
    expect_within(max_difference(eight, eight_as_float), image_bound(scene.frame, bake, 1e-6, rounding, bits),
                  "8-bit vs float32 of its decoded values");
    expect_within(max_difference(half, exact),
                  image_bound(scene.frame, bake, std::ldexp(1.0, -11), half_rounding, bits),
                  "float16 vs float32");
}

TEST_F(FurAssetTest, ImageRefusesWrongSizesByName) {
    gpu::Image image(ctx(),
                     {.width = 4, .height = 4, .layers = 2, .format = VK_FORMAT_R32_SFLOAT, .name = "small"});
    const std::vector<std::byte> data(3);
    EXPECT_THROW(gpu::upload_image(ctx(), image, data, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL), Error);
    EXPECT_THROW(gpu::Image(ctx(), {.width = 0,
                                    .height = 4,
                                    .format = VK_FORMAT_R32_SFLOAT,
                                    .usage = VK_IMAGE_USAGE_SAMPLED_BIT,
                                    .name = "empty"}),
                 Error);
    EXPECT_THROW(gpu::format_texel_size(VK_FORMAT_BC1_RGB_UNORM_BLOCK), Error);
}

} // namespace
} // namespace pelt::test
