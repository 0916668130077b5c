// Numerical stress of environment maps (engine/src/lighting.cpp load_environment, docs/lighting.md,
// docs/accuracy.md "Numerical stress"): .exr maps written by the test with a NaN, +infinity or -infinity
// pixel (in the first and last pixel and in between, in each channel) are refused with an error naming the
// file and the pixel. Radiance .hdr (RGBE) cannot store a NaN or infinity: what OpenImageIO writes for one
// reads back finite, and loads.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "pelt/core/error.h"
#include "pelt/engine/lighting.h"
#include "stress_support.h"

namespace pelt::test {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 16;
constexpr int kHeight = 8;

void write_map(const fs::path& path, const std::vector<float>& rgb) {
    auto out = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(out) << path;
    const OIIO::ImageSpec spec(kWidth, kHeight, 3, OIIO::TypeDesc::FLOAT);
    ASSERT_TRUE(out->open(path.string(), spec)) << out->geterror();
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, rgb.data())) << out->geterror();
    ASSERT_TRUE(out->close());
}

TEST(StressEnvironment, NonFinitePixelsAreRefusedNamingThePixel) {
    const ScratchDir dir;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    struct Case {
        int x;
        int y;
        int channel;
        float value;
    };
    for (const Case c : {Case{0, 0, 0, inf}, Case{kWidth - 1, kHeight - 1, 2, -inf}, Case{5, 3, 1, nan},
                         Case{9, 6, 0, -nan}}) {
        std::vector<float> rgb(size_t(kWidth) * kHeight * 3, 0.5f);
        rgb[(size_t(c.y) * kWidth + c.x) * 3 + c.channel] = c.value;
        const fs::path file = dir / ("map-" + std::to_string(c.x) + "-" + std::to_string(c.y) + ".exr");
        write_map(file, rgb);
        try {
            (void)engine::load_environment(file);
            ADD_FAILURE() << file << ": no error";
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find(file.string()), std::string::npos) << what;
            const std::string pixel = "pixel (" + std::to_string(c.x) + ", " + std::to_string(c.y) + ")";
            EXPECT_NE(what.find(pixel), std::string::npos) << what;
            EXPECT_NE(what.find("not finite"), std::string::npos) << what;
        }
    }
}

// RGBE holds at most about 1.7e38 and no NaN: whatever OpenImageIO makes of an infinite pixel, the map that
// loads is finite, and so is its SH projection.
TEST(StressEnvironment, HdrCannotCarryNonFinitePixels) {
    const ScratchDir dir;
    std::vector<float> rgb(size_t(kWidth) * kHeight * 3, 0.5f);
    rgb[(size_t(2) * kWidth + 3) * 3] = std::numeric_limits<float>::infinity();
    rgb[(size_t(4) * kWidth + 8) * 3 + 1] = 1e5f;
    const fs::path file = dir / "inf.hdr";
    write_map(file, rgb);
    const engine::EnvironmentMap map = engine::load_environment(file);
    ASSERT_EQ(map.pixels.size(), size_t(kWidth) * kHeight);
    for (const glm::vec3& p : map.pixels) {
        ASSERT_TRUE(std::isfinite(p.r) && std::isfinite(p.g) && std::isfinite(p.b));
    }
    const engine::ShLighting sh = engine::project_environment_cpu(map, 8);
    for (const glm::vec3& c : sh.coefficients) {
        ASSERT_TRUE(std::isfinite(c.r) && std::isfinite(c.g) && std::isfinite(c.b));
    }
    std::printf("an infinite pixel written to .hdr reads back as (%g, %g, %g)\n",
                map.pixels[2 * kWidth + 3].r, map.pixels[2 * kWidth + 3].g, map.pixels[2 * kWidth + 3].b);
}

} // namespace
} // namespace pelt::test
