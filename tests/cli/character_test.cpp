// `pelt render --animation/--time/--time-wrap/--groom` and `pelt info MODEL` end to end on the test's own
// skinned, textured character (tests/support/character_model.h).
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/character_model.h"
#include "support/cli_fixture.h"
#include "support/png_image.h"

namespace pelt::test {
namespace {

size_t differing_pixels(const Image8& a, const Image8& b) {
    size_t count = 0;
    for (int y = 0; y < a.height; ++y) {
        for (int x = 0; x < a.width; ++x) {
            count += std::memcmp(a.at(x, y), b.at(x, y), size_t(a.channels)) != 0 ? 1 : 0;
        }
    }
    return count;
}

class CharacterCli : public SmallFurCliTest {
protected:
    Outcome render(const std::vector<std::string>& extra, const std::string& output) {
        std::vector<std::string> args{"render", "--mesh", (dir_ / "tube.glb").string(),
                                      "--fur",  fur(),    "--size",
                                      "96x96",  "-o",     output};
        args.insert(args.end(), extra.begin(), extra.end());
        return pelt(args);
    }
    void SetUp() override {
        SmallFurCliTest::SetUp();
        write_character(dir_ / "tube.glb");
    }
};

TEST_F(CharacterCli, InfoListsTheAnimationsWithTheirDurations) {
    const Outcome run = pelt({"info", (dir_ / "tube.glb").string()});
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_TRUE(contains(run.out, "palette joints 2")) << run.out;
    EXPECT_TRUE(contains(run.out, "material 'coat'")) << run.out;
    EXPECT_TRUE(contains(run.out, "texture '' 4x4") || contains(run.out, "4x4")) << run.out;
    EXPECT_TRUE(contains(run.out, "animations 3")) << run.out;
    EXPECT_TRUE(contains(run.out, "0 'Bend': 1.000 s (0.000 .. 1.000)")) << run.out;
    EXPECT_TRUE(contains(run.out, "2 'Sway': 1.000 s")) << run.out;
    // What `pelt render` would bake for it (docs/bake.md "Curvature"): a tube is convex on average.
    EXPECT_TRUE(contains(run.out, "mean curvature ")) << run.out;
    EXPECT_TRUE(contains(run.out, "default transfer.curvature 0.")) << run.out;
    EXPECT_FALSE(contains(run.out, "default transfer.curvature 0\n")) << run.out;
}

TEST_F(CharacterCli, AnimationTimeChangesThePoseAndLoopsByDefault) {
    ASSERT_EQ(render({}, "rest.png").status, 0);
    // The end of the cycle, held (looped, 1 s of a 1 s cycle is its start again).
    const Outcome bent = render({"--animation", "Bend", "--time", "1", "--time-wrap", "clamp"}, "bent.png");
    ASSERT_EQ(bent.status, 0) << bent.err;
    const Outcome start = render({"--animation", "0", "--time", "0"}, "start.png");
    ASSERT_EQ(start.status, 0) << start.err;
    // Looping (the default): 2 s into a 1 s cycle is its start; clamped, the end.
    ASSERT_EQ(render({"--animation", "Bend", "--time", "2"}, "looped.png").status, 0);
    ASSERT_EQ(render({"--animation", "Bend", "--time", "2", "--time-wrap", "clamp"}, "clamped.png").status,
              0);
    const Image8 rest = read_image8(dir_ / "rest.png");
    const Image8 bent_image = read_image8(dir_ / "bent.png");
    EXPECT_GT(differing_pixels(rest, bent_image), size_t(96 * 96 / 50)) << "bending moves the upper half";
    EXPECT_EQ(differing_pixels(rest, read_image8(dir_ / "start.png")), 0u) << "time 0 is the rest pose";
    EXPECT_EQ(differing_pixels(rest, read_image8(dir_ / "looped.png")), 0u);
    EXPECT_EQ(differing_pixels(bent_image, read_image8(dir_ / "clamped.png")), 0u);
}

TEST_F(CharacterCli, BadAnimationArgumentsAreUsageErrors) {
    Outcome run = render({"--animation", "Run"}, "out.png");
    EXPECT_EQ(run.status, 2) << run.err;
    EXPECT_TRUE(contains(run.err, "no animation 'Run'")) << run.err;
    EXPECT_TRUE(contains(run.err, "0 'Bend', 1 'Hop', 2 'Sway'")) << run.err;
    run = pelt({"render", "--mesh", "torus", "--animation", "0", "-o", "out.png"});
    EXPECT_EQ(run.status, 2) << run.err;
    EXPECT_TRUE(contains(run.err, "--animation needs a glTF model")) << run.err;
    run = render({"--animation", "0", "--time", "soon"}, "out.png");
    EXPECT_EQ(run.status, 2) << run.err;
    EXPECT_TRUE(contains(run.err, "--time")) << run.err;
    run = render({"--time-wrap", "bounce"}, "out.png");
    EXPECT_EQ(run.status, 2) << run.err;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "out.png"));
}

TEST_F(CharacterCli, GroomingMapOfZeroLengthRendersTheSkin) {
    const std::vector<uint8_t> black(4 * 4 * 3, 0);
    auto out = OIIO::ImageOutput::create((dir_ / "bald.png").string());
    ASSERT_TRUE(out &&
                out->open((dir_ / "bald.png").string(), OIIO::ImageSpec(4, 4, 3, OIIO::TypeDesc::UINT8)) &&
                out->write_image(OIIO::TypeDesc::UINT8, black.data()) && out->close());
    ASSERT_EQ(render({"--groom", (dir_ / "bald.png").string()}, "bald_render.png").status, 0);
    ASSERT_EQ(render({"--shells", "0"}, "skin.png").status, 0);
    ASSERT_EQ(render({}, "furry.png").status, 0);
    const Image8 bald = read_image8(dir_ / "bald_render.png");
    EXPECT_EQ(differing_pixels(bald, read_image8(dir_ / "skin.png")), 0u);
    EXPECT_GT(differing_pixels(bald, read_image8(dir_ / "furry.png")), 0u);
    const Outcome missing = render({"--groom", "nothing.png"}, "x.png");
    EXPECT_EQ(missing.status, 1) << missing.err;
    EXPECT_TRUE(contains(missing.err, "grooming map 'nothing.png': no such file")) << missing.err;
}

} // namespace
} // namespace pelt::test
