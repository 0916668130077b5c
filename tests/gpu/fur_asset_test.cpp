// FurAsset on the device: the default bake uploaded with every storage option and read back texture by
// texture; the bits must equal the CPU encoding (encode_fur_textures) exactly, so what decode_lobes
// computes on the CPU is what a shader samples at texel centres. Validation (with synchronization
// validation) must stay silent through uploads and readbacks.
#include <cstddef>
#include <vector>

#include <gtest/gtest.h>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/gpu/error.h"
#include "pelt/gpu/image.h"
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
    for (const Precision precision : {Precision::float32, Precision::float16}) {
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
            EXPECT_EQ(asset.texture_bytes(), expected.byte_size());
            EXPECT_NE(asset.sampler().handle(), VK_NULL_HANDLE);

            // Read twice: the second readback checks the image went back to SHADER_READ_ONLY intact.
            for (int pass = 0; pass < 2; ++pass) {
                EXPECT_EQ(read_back(ctx(), asset.density()), expected.density.texels);
                EXPECT_EQ(read_back(ctx(), asset.coefficients()), expected.coefficients.texels);
                EXPECT_EQ(read_back(ctx(), asset.axes()), expected.axes.texels);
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

TEST_F(FurAssetTest, DefaultStorageSizeIsReported) {
    engine::FurAsset asset(ctx(), default_bake());
    // Per voxel: RG16F (density, g*_0) 4 B + RGBA16F g*_1..4 8 B + two RGBA16_SNORM axis pairs 16 B = 28 B,
    // times 32 x 32 x 16 voxels.
    EXPECT_EQ(asset.texture_bytes(), 458752u);
    std::printf("default fur textures: %llu bytes\n", static_cast<unsigned long long>(asset.texture_bytes()));
}

TEST_F(FurAssetTest, ImageRefusesWrongSizesByName) {
    gpu::Image image(ctx(), 4, 4, 2, VK_FORMAT_R32_SFLOAT,
                     VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT, "small");
    const std::vector<std::byte> data(3);
    EXPECT_THROW(gpu::upload_image(ctx(), image, data, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL), Error);
    EXPECT_THROW(gpu::Image(ctx(), 0, 4, 1, VK_FORMAT_R32_SFLOAT, VK_IMAGE_USAGE_SAMPLED_BIT, "empty"),
                 Error);
    EXPECT_THROW(gpu::format_texel_size(VK_FORMAT_BC1_RGB_UNORM_BLOCK), Error);
}

} // namespace
} // namespace pelt::test
