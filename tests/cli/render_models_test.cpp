// Every model in ../shared/assets/models renders with `pelt render`. SimpleSkin.gltf has no TEXCOORD_0: it
// renders as bare skin (no fur, the shells change nothing) with a warning naming the file and the
// primitive; every other model renders with fur.
#include <algorithm>
#include <cctype>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/cli_fixture.h"
#include "support/png_image.h"

namespace pelt::test {
namespace {

namespace fs = std::filesystem;

// The one shared model without TEXCOORD_0.
constexpr const char* kModelWithoutUvs = "SimpleSkin.gltf";

std::vector<fs::path> shared_models(const fs::path& directory) {
    std::vector<fs::path> models;
    for (const auto& entry : fs::recursive_directory_iterator(directory)) {
        std::string extension = entry.path().extension().string();
        std::transform(extension.begin(), extension.end(), extension.begin(),
                       [](unsigned char c) { return char(std::tolower(c)); });
        if (entry.is_regular_file() && (extension == ".gltf" || extension == ".glb")) {
            models.push_back(entry.path());
        }
    }
    std::sort(models.begin(), models.end());
    return models;
}

// Pixels that differ from the top-left corner in any channel. The default camera fits the mesh's bounding
// sphere into 90% of the image height, so a corner shows the background.
size_t differing_from_corner(const Image8& image) {
    size_t count = 0;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            count += std::memcmp(image.at(x, y), image.at(0, 0), size_t(image.channels)) != 0 ? 1 : 0;
        }
    }
    return count;
}

size_t differing_pixels(const Image8& a, const Image8& b) {
    size_t count = 0;
    for (int y = 0; y < std::min(a.height, b.height); ++y) {
        for (int x = 0; x < std::min(a.width, b.width); ++x) {
            count += std::memcmp(a.at(x, y), b.at(x, y), size_t(a.channels)) != 0 ? 1 : 0;
        }
    }
    return count;
}

constexpr int kWidth = 160;
constexpr int kHeight = 120;

class RenderModels : public CliTest {
protected:
    Outcome render(const fs::path& model, const std::string& shells, const std::string& output) {
        return pelt({"render", "--mesh", model.string(), "--size",
                     std::to_string(kWidth) + "x" + std::to_string(kHeight), "--fur", "fur.exr", "--shells",
                     shells, "-o", output});
    }

    // Exit 0, a PNG of the size asked for showing the mesh on the background, changed by the shells.
    void expect_renders(const fs::path& model) {
        const Outcome run = render(model, "16", "out.png");
        ASSERT_EQ(run.status, 0) << run.err;
        const Image8 furry = read_image8(dir_ / "out.png");
        ASSERT_EQ(furry.width, kWidth);
        ASSERT_EQ(furry.height, kHeight);
        const size_t covered = differing_from_corner(furry);
        EXPECT_GT(covered, size_t(kWidth * kHeight / 100));
        EXPECT_LT(covered, size_t(kWidth * kHeight));
        // The fur shows: the same mesh without shells is another image.
        const Outcome skin_run = render(model, "0", "skin.png");
        ASSERT_EQ(skin_run.status, 0) << skin_run.err;
        const Image8 skin = read_image8(dir_ / "skin.png");
        EXPECT_GT(differing_pixels(furry, skin), covered / 10);
    }

    // Exit 0 with a warning naming the file and `missing`; the shells draw nothing over the bare skin.
    void expect_bare_skin_warning(const fs::path& model, const std::string& missing) {
        const Outcome run = render(model, "16", "out.png");
        ASSERT_EQ(run.status, 0) << run.err;
        EXPECT_TRUE(contains(run.err, "warning")) << run.err;
        EXPECT_TRUE(contains(run.err, model.filename().string())) << run.err;
        EXPECT_TRUE(contains(run.err, missing)) << run.err;
        const Outcome skin_run = render(model, "0", "skin.png");
        ASSERT_EQ(skin_run.status, 0) << skin_run.err;
        const Image8 furry = read_image8(dir_ / "out.png");
        EXPECT_GT(differing_from_corner(furry), size_t(kWidth * kHeight / 100));
        EXPECT_EQ(differing_pixels(furry, read_image8(dir_ / "skin.png")), 0u);
    }
};

TEST_F(RenderModels, EveryModelRenders) {
    const fs::path directory = fs::path(PELT_SHARED_DIR) / "assets" / "models";
    if (!fs::is_directory(directory)) {
        GTEST_SKIP() << directory << " is absent";
    }
    const std::vector<fs::path> models = shared_models(directory);
    ASSERT_FALSE(models.empty()) << "no .gltf or .glb under " << directory;

    // A small fur, baked once: the test is about the meshes.
    const Outcome bake = pelt({"bake", "--set", "volume.size=[8,8,4]", "--set", "transfer.directions=32",
                               "--set", "zh.candidates=32", "-o", "fur.exr"});
    ASSERT_EQ(bake.status, 0) << bake.err;

    bool saw_model_without_uvs = false;
    for (const fs::path& model : models) {
        SCOPED_TRACE(fs::relative(model, directory).string());
        if (model.filename() == kModelWithoutUvs) {
            saw_model_without_uvs = true;
            expect_bare_skin_warning(model, "has no TEXCOORD_0: drawn as skin without fur");
        } else {
            expect_renders(model);
        }
        fs::remove(dir_ / "out.png");
        fs::remove(dir_ / "skin.png");
    }
    EXPECT_TRUE(saw_model_without_uvs) << kModelWithoutUvs << " is missing from " << directory;
}

} // namespace
} // namespace pelt::test
