// Grooming maps (engine/src/groom.cpp): reading with its checks, and the per-vertex bilinear sampling at
// the texture layout's coordinates, repeating past the map's edges.
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "pelt/core/error.h"
#include "pelt/engine/groom.h"
#include "pelt/engine/mesh.h"
#include "support/scratch_dir.h"

namespace pelt::test {
namespace {

std::filesystem::path write_image(const std::filesystem::path& path, int width, int height, int channels,
                                  const std::vector<float>& values) {
    auto out = OIIO::ImageOutput::create(path.string());
    const OIIO::ImageSpec spec(width, height, channels,
                               path.extension() == ".exr" ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
    EXPECT_TRUE(out && out->open(path.string(), spec) &&
                out->write_image(OIIO::TypeDesc::FLOAT, values.data()) && out->close());
    return path;
}

TEST(Groom, ReadsLengthAndDensityFromRedAndGreen) {
    const ScratchDir dir;
    // 2 x 1, RGB: left (0, 1, x), right (1, 0.5, x).
    const engine::GroomMap map =
        engine::load_groom_map(write_image(dir.path() / "g.exr", 2, 1, 3, {0, 1, 7, 1, 0.5f, 7}));
    ASSERT_EQ(map.texels.size(), 2u);
    EXPECT_EQ(map.texels[0], glm::vec2(0, 1));
    EXPECT_EQ(map.texels[1], glm::vec2(1, 0.5f));
    // One channel scales both.
    const engine::GroomMap grey = engine::load_groom_map(write_image(dir.path() / "g.png", 1, 1, 1, {1.0f}));
    EXPECT_EQ(grey.texels[0], glm::vec2(1, 1));
}

TEST(Groom, BadMapsNameTheFileAndTexel) {
    const ScratchDir dir;
    const std::string e = error_of([&] {
        engine::load_groom_map(write_image(dir.path() / "over.exr", 2, 2, 2, {0, 0, 0, 0, 0, 1.5f, 0, 0}));
    });
    EXPECT_NE(e.find("over.exr"), std::string::npos) << e;
    EXPECT_NE(e.find("texel (0, 1)"), std::string::npos) << e;
    EXPECT_NE(e.find("expected both in [0, 1]"), std::string::npos) << e;
    const std::string missing = error_of([&] { engine::load_groom_map(dir.path() / "none.png"); });
    EXPECT_NE(missing.find("none.png': no such file"), std::string::npos) << missing;
}

TEST(Groom, SamplesBilinearlyAtTheTextureLayoutAndRepeats) {
    engine::GroomMap map{2, 1, {{0.0f, 1.0f}, {1.0f, 0.0f}}};
    engine::Mesh mesh;
    // Texel centres at u = 0.25 and 0.75; halfway between them u = 0.5; u = 1.0 lies between the right
    // texel's centre (0.75) and the left one repeated (1.25); color_uvs win over uvs.
    mesh.uvs = {{9, 9}, {9, 9}, {9, 9}, {9, 9}};
    mesh.color_uvs = {{0.25f, 0.5f}, {0.5f, 0.5f}, {1.0f, 0.5f}, {-0.25f, 0.5f}};
    engine::apply_groom(mesh, map);
    ASSERT_EQ(mesh.groom.size(), 4u);
    EXPECT_EQ(mesh.groom[0], glm::vec2(0.0f, 1.0f));
    EXPECT_EQ(mesh.groom[1], glm::vec2(0.5f, 0.5f));
    EXPECT_EQ(mesh.groom[2], glm::vec2(0.5f, 0.5f));
    EXPECT_EQ(mesh.groom[3], glm::vec2(1.0f, 0.0f));
    EXPECT_THROW(engine::apply_groom(mesh, engine::GroomMap{}), Error);
}

} // namespace
} // namespace pelt::test
