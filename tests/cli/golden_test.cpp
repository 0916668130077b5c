// Golden images of `pelt render` (docs/rendering.md "Shell renderer"): the default scene (the torus with the
// default fur baked on the fly, 1024 x 768) and, when ../shared/assets has it, Fox.glb with the same default
// fur at 512 x 384. The tolerance is filament's renderdiff's: at most 0.1% of the pixels may have a channel
// differing by more than 5/255. Regenerate the goldens with scripts/update-goldens.sh after
// an intended change of the image, and look at them before committing.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/cli_fixture.h"
#include "support/png_image.h"

namespace pelt::test {
namespace {

namespace fs = std::filesystem;

constexpr int kChannelTolerance = 5;          // of 255
constexpr double kMaxFailingFraction = 0.001; // of all pixels
constexpr const char* kAllowedFailing = "0.1% of the pixels";

struct Comparison {
    size_t failing = 0; // pixels with a channel differing by more than kChannelTolerance
    int max_difference = 0;
    int max_x = 0;
    int max_y = 0;
    Image8 diff; // |actual - golden| x 16, alpha opaque
};

Comparison compare(const Image8& actual, const Image8& golden) {
    Comparison c;
    c.diff.width = actual.width;
    c.diff.height = actual.height;
    c.diff.channels = 4;
    c.diff.pixels.assign(size_t(actual.width) * actual.height * 4, 0);
    for (int y = 0; y < actual.height; ++y) {
        for (int x = 0; x < actual.width; ++x) {
            int worst = 0;
            uint8_t* out = c.diff.pixels.data() + (size_t(y) * actual.width + x) * 4;
            for (int ch = 0; ch < actual.channels; ++ch) {
                const int d = std::abs(int(actual.at(x, y)[ch]) - int(golden.at(x, y)[ch]));
                worst = std::max(worst, d);
                if (ch < 3) {
                    out[ch] = uint8_t(std::min(255, 16 * d));
                }
            }
            out[3] = 255;
            c.failing += worst > kChannelTolerance ? 1 : 0;
            if (worst > c.max_difference) {
                c.max_difference = worst;
                c.max_x = x;
                c.max_y = y;
            }
        }
    }
    return c;
}

class Golden : public CliTest {
protected:
    // Compares dir_/`output` with tests/golden/`golden`. On failure the actual image and the diff image go
    // into the test's working directory (ctest's: the build's tests/ folder), named after the golden.
    void expect_matches_golden(const std::string& output, const std::string& golden) {
        const fs::path golden_path = fs::path(PELT_GOLDEN_DIR) / golden;
        ASSERT_TRUE(fs::exists(golden_path)) << golden_path << " is missing; run scripts/update-goldens.sh";
        const Image8 actual = read_image8(dir_ / output);
        const Image8 expected = read_image8(golden_path);
        ASSERT_FALSE(HasFailure());
        ASSERT_EQ(actual.width, expected.width);
        ASSERT_EQ(actual.height, expected.height);
        ASSERT_EQ(actual.channels, expected.channels);

        const Comparison c = compare(actual, expected);
        const size_t pixels = size_t(actual.width) * actual.height;
        const std::string summary = std::to_string(c.failing) + " of " + std::to_string(pixels) +
                                    " pixels differ by more than " + std::to_string(kChannelTolerance) +
                                    "/255; max difference " + std::to_string(c.max_difference) + "/255 at (" +
                                    std::to_string(c.max_x) + ", " + std::to_string(c.max_y) + ")";
        std::cout << "[ golden   ] " << golden << ": " << summary << "\n";
        if (double(c.failing) <= kMaxFailingFraction * double(pixels)) {
            return;
        }
        const fs::path stem = fs::current_path() / fs::path(golden).stem();
        const fs::path actual_copy = stem.string() + ".actual.png";
        const fs::path diff_path = stem.string() + ".diff.png";
        fs::copy_file(dir_ / output, actual_copy, fs::copy_options::overwrite_existing);
        write_image8(diff_path, c.diff);
        ADD_FAILURE() << golden << ": " << summary << " (allowed: " << kAllowedFailing
                      << ")\n  actual: " << actual_copy.string() << "\n  diff (x16): " << diff_path.string()
                      << "\n  golden: " << golden_path.string();
    }
};

TEST_F(Golden, DefaultScene) {
    const Outcome run = pelt({"render", "-o", "torus.png"});
    ASSERT_EQ(run.status, 0) << run.err;
    expect_matches_golden("torus.png", "torus_default.png");
}

TEST_F(Golden, Fox) {
    const fs::path fox = fs::path(PELT_SHARED_DIR) / "assets" / "models" / "Fox.glb";
    if (!fs::exists(fox)) {
        GTEST_SKIP() << fox << " is absent";
    }
    const Outcome bake = pelt({"bake", "-o", "fur.exr"});
    ASSERT_EQ(bake.status, 0) << bake.err;
    const Outcome run =
        pelt({"render", "--mesh", fox.string(), "--fur", "fur.exr", "--size", "512x384", "-o", "fox.png"});
    ASSERT_EQ(run.status, 0) << run.err;
    expect_matches_golden("fox.png", "fox.png");
}

} // namespace
} // namespace pelt::test
