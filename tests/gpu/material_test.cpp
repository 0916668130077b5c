// What a glTF material and a grooming map do to the image (docs/characters.md "Colour", "Grooming"), on
// meshes the tests build themselves: the base colour colours skin and fur, an alpha mask cuts both, a
// double-sided skin shows from behind, a primitive without TEXCOORD_0 is bare skin, and a grooming map of
// length 0 (or density 0) leaves exactly the skin.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pelt/engine/camera.h"
#include "pelt/engine/groom.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/model.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "support/character_model.h"
#include "support/render_bench.h"
#include "support/scratch_dir.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kSize = 64;
constexpr uint32_t kBands = 3;

class MaterialTest : public VulkanTest {
protected:
    struct Image {
        std::vector<std::byte> rgba;
        size_t covered() const {
            size_t n = 0;
            for (size_t i = 3; i < rgba.size(); i += 4) {
                n += rgba[i] != std::byte{0} ? 1 : 0;
            }
            return n;
        }
        // The mean of channel c over covered pixels.
        double mean(int c) const {
            double sum = 0.0;
            size_t n = 0;
            for (size_t i = 0; i + 3 < rgba.size(); i += 4) {
                if (rgba[i + 3] != std::byte{0}) {
                    sum += double(rgba[i + size_t(c)]);
                    ++n;
                }
            }
            return n ? sum / double(n) : 0.0;
        }
    };

    // Renders `mesh` with a strand fur (density 1 on a third of the texels) from the orbit camera, or from
    // the given view-projection.
    Image render(const engine::Mesh& mesh, uint32_t shells = 8, const glm::mat4* view_projection = nullptr) {
        const engine::FurAsset fur(
            ctx(),
            filled_bake({8, 8, 4}, kBands, [](uint32_t i, uint32_t j, uint32_t, float& d, float* lobe) {
                d = (i + 2 * j) % 3 == 0 ? 1.0f : 0.0f;
                lobe[0] = 1.0f;
            }));
        engine::MeshGpu gpu_mesh(ctx(), mesh);
        engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
        engine::OffscreenTarget target(ctx(), kSize, kSize, VK_FORMAT_R8G8B8A8_UNORM);
        engine::Frame frame = orbit_frame(gpu_mesh, kSize, kSize, kBands, 0.1f, {4.0f, 4.0f}, shells);
        if (view_projection != nullptr) {
            frame.view_projection = *view_projection;
        }
        frame.albedo = engine::albedo_for(mesh);
        return {engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame)};
    }
};

engine::Mesh tube(const CharacterOptions& options) {
    const ScratchDir dir;
    return engine::load_gltf(write_character(dir.path() / "tube.gltf", options));
}

TEST_F(MaterialTest, BaseColourFactorColoursTheFur) {
    CharacterOptions red;
    red.skinned = false;
    red.base_color_factor = {1.0f, 0.1f, 0.1f, 1.0f};
    CharacterOptions blue = red;
    blue.base_color_factor = {0.1f, 0.1f, 1.0f, 1.0f};
    const Image r = render(tube(red));
    const Image b = render(tube(blue));
    ASSERT_GT(r.covered(), size_t(kSize * kSize / 20));
    EXPECT_GT(r.mean(0), 2.0 * r.mean(2)) << "a red factor draws red";
    EXPECT_GT(b.mean(2), 2.0 * b.mean(0)) << "a blue factor draws blue";
}

TEST_F(MaterialTest, AlphaMaskCutsSkinAndFur) {
    CharacterOptions options;
    options.skinned = false;
    engine::Mesh mesh = tube(options);
    const Image whole = render(mesh);
    // The checker's alpha is 1; a factor alpha of 0.2 under a cut-off of 0.5 cuts everything, 0.8 nothing.
    mesh.materials[0].alpha_mode = engine::AlphaMode::mask;
    for (glm::vec4& c : mesh.colors) {
        c.a = 0.2f;
    }
    EXPECT_EQ(render(mesh).covered(), 0u);
    for (size_t i = 0; i < mesh.colors.size(); ++i) {
        mesh.colors[i].a = mesh.uvs[i].y < 0.5f ? 0.2f : 0.8f; // the lower half cut
    }
    const size_t half = render(mesh).covered();
    EXPECT_GT(half, whole.covered() / 4);
    EXPECT_LT(half, whole.covered() * 3 / 4);
}

TEST_F(MaterialTest, DoubleSidedSkinShowsFromBehind) {
    engine::Mesh plane = engine::make_plane(1.0f, 2);
    plane.materials.push_back({});
    plane.submeshes.push_back({"plane", 0, uint32_t(plane.indices.size()), 0, true});
    // Looking at the plane from below (-z): its front faces point away.
    engine::Camera camera;
    camera.eye = {0.5f, -1.5f, -1.5f};
    camera.target = {0.0f, 0.0f, 0.0f};
    const glm::mat4 below =
        engine::view_projection(camera, 1.0f, glm::vec3(-0.5f, -0.5f, -0.1f), glm::vec3(0.5f, 0.5f, 0.1f));
    EXPECT_EQ(render(plane, 0, &below).covered(), 0u);
    plane.materials[0].double_sided = true;
    EXPECT_GT(render(plane, 0, &below).covered(), size_t(kSize * kSize / 10));
}

TEST_F(MaterialTest, PrimitiveWithoutTexcoordsIsBareSkin) {
    const ScratchDir dir;
    GltfBuilder b;
    const TubeGeometry g = make_tube({});
    b.add_node(
        {{"mesh", b.add_mesh({{"attributes",
                               {{"POSITION", b.add_vec3(g.positions)}, {"NORMAL", b.add_vec3(g.normals)}}},
                              {"indices", b.add_indices(g.indices)}},
                             "bare")}});
    const engine::Model model = engine::load_model(b.write_gltf(dir.path() / "bare.gltf"));
    const engine::Mesh mesh =
        engine::skin_cpu(model.mesh, engine::joint_palette(model, engine::rest_pose(model)));
    engine::MeshGpu gpu_mesh(ctx(), mesh);
    ASSERT_EQ(gpu_mesh.draws().size(), 1u);
    EXPECT_EQ(gpu_mesh.draws()[0].fur_index_count, 0u) << "no shells over a bare primitive";
    // Shells asked for or not: the same image, the skin lit as a plain diffuse surface.
    const Image with = render(mesh, 8);
    const Image without = render(mesh, 0);
    EXPECT_EQ(with.rgba, without.rgba);
    EXPECT_GT(with.covered(), size_t(kSize * kSize / 20));
    EXPECT_GT(with.mean(0), 10.0) << "lit, not black";
}

TEST_F(MaterialTest, GroomingMapOfZeroLengthOrDensityLeavesTheSkin) {
    CharacterOptions options;
    options.skinned = false;
    engine::Mesh mesh = tube(options);
    const Image skin = render(mesh, 0);
    const Image fur = render(mesh, 8);
    ASSERT_NE(skin.rgba, fur.rgba) << "the fur must change the image for the comparison to mean something";

    engine::apply_groom(mesh, engine::GroomMap{1, 1, {{0.0f, 1.0f}}});
    EXPECT_EQ(engine::MeshGpu(ctx(), mesh).draws()[0].fur_index_count, 0u)
        << "no shell triangles at length 0";
    EXPECT_EQ(render(mesh, 8).rgba, skin.rgba);

    engine::apply_groom(mesh, engine::GroomMap{1, 1, {{1.0f, 0.0f}}});
    EXPECT_EQ(render(mesh, 8).rgba, skin.rgba) << "density 0: the shells discard every fragment";

    // Half the layout groomed away: half the shell triangles are left.
    // (rows 4 .. 7 of 8, v in [0.5, 1], length 0: the rings between v = 4/7 and 6/7 sample only those).
    engine::GroomMap lower_half{1, 8, std::vector<glm::vec2>(8, glm::vec2(1.0f))};
    for (int y = 4; y < 8; ++y) {
        lower_half.texels[size_t(y)] = glm::vec2(0.0f, 1.0f);
    }
    engine::apply_groom(mesh, lower_half);
    const engine::MeshGpu half(ctx(), mesh);
    EXPECT_GT(half.draws()[0].fur_index_count, 0u);
    EXPECT_LT(half.draws()[0].fur_index_count, half.draws()[0].index_count);
}

// A 256 x 256 texture of random black and white texels on a plane seen small (about six texels a pixel):
// with the mip chain (glTF's default minification, LINEAR_MIPMAP_LINEAR) every pixel averages many texels
// to a near-even grey; sampling level 0 alone picks a few, so pixels scatter between dark and light.
TEST_F(MaterialTest, MipmappedTexturesAverageWhatTheyMinify) {
    engine::Mesh plane = engine::make_plane(1.0f, 2);
    engine::Texture stripes;
    stripes.width = stripes.height = 256;
    uint32_t state = 12345u;
    for (uint32_t i = 0; i < 256u * 256u; ++i) {
        state = state * 1664525u + 1013904223u; // Numerical Recipes' LCG: any fixed noise does
        const uint8_t v = (state >> 31) != 0 ? 255 : 0;
        stripes.rgba.insert(stripes.rgba.end(), {v, v, v, 255});
    }
    plane.textures.push_back(stripes);
    plane.materials.push_back({"stripes", 0});
    plane.submeshes.push_back({"plane", 0, uint32_t(plane.indices.size()), 0, true});
    // A bright base colour (the test's fur lights the skin dimly): the texture's contrast is then many
    // 8-bit steps.
    plane.colors.assign(plane.positions.size(), glm::vec4(8.0f, 8.0f, 8.0f, 1.0f));
    const auto spread = [&](bool mipmaps) {
        plane.textures[0].mipmaps = mipmaps;
        const Image image = render(plane, 0);
        // The spread of the red channel over the covered pixels.
        const double mean = image.mean(0);
        double sum = 0.0;
        size_t n = 0;
        for (size_t p = 0; p + 3 < image.rgba.size(); p += 4) {
            if (image.rgba[p + 3] != std::byte{0}) {
                const double d = double(image.rgba[p]) - mean;
                sum += d * d;
                ++n;
            }
        }
        EXPECT_GT(n, size_t(kSize * kSize / 10));
        return std::sqrt(sum / double(n));
    };
    const double mipmapped = spread(true);
    const double aliased = spread(false);
    EXPECT_LT(mipmapped, 0.25 * aliased)
        << "standard deviation " << mipmapped << " with mips, " << aliased << " without";
}

} // namespace
} // namespace pelt::test
