// `pelt render --shading reference` end to end (docs/accuracy.md "Reference renderer"): the CPU reference
// writes the same kind of images as the PRT path, over the same background, with the same framing; what it
// cannot render is refused as a usage error before any work.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/cli_fixture.h"
#include "support/png_image.h"

namespace pelt::test {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 32;
constexpr int kHeight = 24;
class RenderReference : public SmallFurCliTest {
protected:
    Args render(const std::string& shading, const std::string& output) {
        return {"render",
                "--mesh",
                "plane",
                "--fur",
                fur(),
                "--size",
                std::to_string(kWidth) + "x" + std::to_string(kHeight),
                "--shading",
                shading,
                "--reference-directions",
                "64",
                "-o",
                output};
    }
};

bool is_background(const Image8& image, int x, int y) {
    for (int c = 0; c < 4; ++c) {
        if (image.at(x, y)[c] != kRenderBackground[c]) {
            return false;
        }
    }
    return true;
}

TEST_F(RenderReference, WritesAPngFramedLikeThePrtRender) {
    const Outcome reference = pelt(render("reference", "reference.png"));
    ASSERT_EQ(reference.status, 0) << reference.err;
    EXPECT_EQ(reference.err, "");
    EXPECT_EQ(reference.out, "");
    const Outcome prt = pelt(render("prt", "prt.png"));
    ASSERT_EQ(prt.status, 0) << prt.err;
    const Image8 a = read_image8(dir_ / "reference.png");
    const Image8 b = read_image8(dir_ / "prt.png");
    ASSERT_EQ(a.width, kWidth);
    ASSERT_EQ(a.height, kHeight);
    // The same camera: the background where the PRT render has it (but at the fur's silhouette, where the
    // reference's volume and the shells' slices differ), and fur inside.
    int both = 0, only_one = 0, covered = 0;
    double sum_a = 0.0, sum_b = 0.0;
    for (int y = 0; y < kHeight; ++y) {
        for (int x = 0; x < kWidth; ++x) {
            const bool ba = is_background(a, x, y);
            const bool bb = is_background(b, x, y);
            both += ba && bb ? 1 : 0;
            only_one += ba != bb ? 1 : 0;
            if (!ba && !bb) {
                ++covered;
                for (int c = 0; c < 3; ++c) {
                    sum_a += a.at(x, y)[c];
                    sum_b += b.at(x, y)[c];
                }
            }
        }
    }
    EXPECT_GT(covered, kWidth * kHeight / 20);
    EXPECT_GT(both, kWidth * kHeight / 2);
    EXPECT_LT(only_one, covered / 4);
    // Roughly as bright: a factor of pi in either would be far outside.
    EXPECT_NEAR(sum_a / sum_b, 1.0, 0.3);
}

TEST_F(RenderReference, ExrAndTimings) {
    Args args = render("reference", "reference.exr");
    args.push_back("--timings");
    const Outcome run = pelt(args);
    ASSERT_EQ(run.status, 0) << run.err;
    const nlohmann::json j = nlohmann::json::parse(run.out);
    EXPECT_EQ(j["shading"], "reference");
    EXPECT_EQ(j["directions"], 64);
    EXPECT_NE(j["device"].get<std::string>().find("cpu"), std::string::npos);
    EXPECT_GT(j["frame_ms"].get<double>(), 0.0);
    auto input = OIIO::ImageInput::open((dir_ / "reference.exr").string());
    ASSERT_TRUE(input) << OIIO::geterror();
    EXPECT_EQ(input->spec().width, kWidth);
    EXPECT_EQ(input->spec().nchannels, 4);
    std::vector<float> pixels(size_t(kWidth) * kHeight * 4);
    ASSERT_TRUE(input->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, pixels.data()));
    for (size_t p = 0; p < pixels.size() / 4; ++p) {
        EXPECT_EQ(pixels[4 * p + 3], 1.0f); // over the opaque background
        EXPECT_TRUE(std::isfinite(pixels[4 * p]) && pixels[4 * p] >= 0.0f);
    }
}

std::vector<float> read_exr(const fs::path& path) {
    auto input = OIIO::ImageInput::open(path.string());
    EXPECT_TRUE(input) << OIIO::geterror();
    std::vector<float> pixels(size_t(kWidth) * kHeight * 4);
    if (input) {
        EXPECT_TRUE(input->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, pixels.data()));
    }
    return pixels;
}

// The light integral on the device (docs/accuracy.md "The light integral on the GPU"), validated: the
// image of the CPU's within float rounding.
TEST_F(RenderReference, GpuBackendRendersTheCpuImage) {
    const Outcome cpu = pelt(render("reference", "cpu.exr"));
    ASSERT_EQ(cpu.status, 0) << cpu.err;
    Args args = render("reference", "gpu.exr");
    args.insert(args.end(), {"--reference-backend", "gpu", "--validate", "--timings"});
    const Outcome gpu = pelt(args);
    ASSERT_EQ(gpu.status, 0) << gpu.err;
    const nlohmann::json j = nlohmann::json::parse(gpu.out);
    EXPECT_EQ(j["backend"], "gpu");
    EXPECT_EQ(j["device"].get<std::string>().find("cpu ("), std::string::npos) << j.dump();
    const std::vector<float> a = read_exr(dir_ / "cpu.exr");
    const std::vector<float> b = read_exr(dir_ / "gpu.exr");
    double worst = 0.0;
    for (size_t i = 0; i < a.size(); ++i) {
        worst = std::max(worst, double(std::abs(a[i] - b[i])) / std::max(1e-3, double(std::abs(a[i]))));
    }
    EXPECT_LT(worst, 2e-3); // half-float steps are 1e-3 relative
}

TEST_F(RenderReference, WhatItCannotRenderIsAUsageError) {
    Args window = render("reference", "x.png");
    window.insert(window.end(), {"--window", "hann"});
    const Outcome w = pelt(window);
    EXPECT_EQ(w.status, 2);
    EXPECT_NE(w.err.find("--window"), std::string::npos) << w.err;
    Args directions = render("reference", "x.png");
    directions.insert(directions.end(), {"--reference-directions", "0"});
    const Outcome d = pelt(directions);
    EXPECT_EQ(d.status, 2);
    EXPECT_NE(d.err.find("--reference-directions"), std::string::npos) << d.err;
    Args backend = render("reference", "x.png");
    backend.insert(backend.end(), {"--reference-backend", "quantum"});
    const Outcome b = pelt(backend);
    EXPECT_EQ(b.status, 2);
    EXPECT_NE(b.err.find("--reference-backend"), std::string::npos) << b.err;
    const fs::path model = fs::path(PELT_SHARED_DIR) / "assets" / "models" / "Fox.glb";
    if (fs::exists(model)) {
        Args gltf = render("reference", "x.png");
        gltf[2] = model.string();
        const Outcome g = pelt(gltf);
        EXPECT_EQ(g.status, 2);
        EXPECT_NE(g.err.find("built-in meshes"), std::string::npos) << g.err;
    }
    EXPECT_FALSE(fs::exists(dir_ / "x.png"));
}

} // namespace
} // namespace pelt::test
