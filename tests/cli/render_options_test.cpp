// The options of `pelt render`, end to end: each test runs the real binary on a small bake at 96 x 72 and
// checks its exit status, its stdout (the --timings JSON), the images it wrote (PNG and EXR) and that a
// failing run leaves nothing behind. The images are compared with each other, not with goldens
// (tests/cli/golden_test.cpp has those): an option must change the image when it should and keep it when
// it should not.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/cli_fixture.h"
#include "support/png_image.h"

namespace pelt::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The exit statuses of samples/cli/main.cpp.
constexpr int exit_error = 1;
constexpr int exit_usage = 2;

constexpr int kWidth = 96;
constexpr int kHeight = 72;
constexpr size_t kPixels = size_t(kWidth) * kHeight;

bool is_background(const Image8& image, int x, int y) {
    return std::equal(kRenderBackground, kRenderBackground + 4, image.at(x, y));
}

// The pixels the mesh or its fur covers: those that are not the background.
std::set<size_t> covered(const Image8& image) {
    std::set<size_t> pixels;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            if (!is_background(image, x, y)) {
                pixels.insert(size_t(y) * image.width + x);
            }
        }
    }
    return pixels;
}

// How many pixels one image covers and the other does not (either way): how far their silhouettes differ.
size_t covered_apart(const Image8& a, const Image8& b) {
    const std::set<size_t> in_a = covered(a);
    const std::set<size_t> in_b = covered(b);
    std::vector<size_t> either;
    std::set_symmetric_difference(in_a.begin(), in_a.end(), in_b.begin(), in_b.end(),
                                  std::back_inserter(either));
    return either.size();
}

// Pixels with a channel differing by more than `tolerance` (of 255), and the largest difference.
struct Difference {
    size_t over = 0;
    int max = 0;
};

Difference difference(const Image8& a, const Image8& b, int tolerance) {
    EXPECT_EQ(a.width, b.width);
    EXPECT_EQ(a.height, b.height);
    EXPECT_EQ(a.channels, b.channels);
    Difference d;
    if (a.width != b.width || a.height != b.height || a.channels != b.channels) {
        d.over = std::numeric_limits<size_t>::max();
        return d;
    }
    for (int y = 0; y < a.height; ++y) {
        for (int x = 0; x < a.width; ++x) {
            int worst = 0;
            for (int c = 0; c < a.channels; ++c) {
                worst = std::max(worst, std::abs(int(a.at(x, y)[c]) - int(b.at(x, y)[c])));
            }
            d.over += worst > tolerance ? 1 : 0;
            d.max = std::max(d.max, worst);
        }
    }
    return d;
}

// The sum of the red, green and blue bytes over the image: which of two renders is brighter.
double brightness(const Image8& image) {
    double sum = 0.0;
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            sum += double(image.at(x, y)[0]) + image.at(x, y)[1] + image.at(x, y)[2];
        }
    }
    return sum;
}

// The linear-to-sRGB encoding of samples/cli/main.cpp's PNG output (engine/src/offscreen.cpp).
int encode_srgb(float linear) {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    const float s = c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
    return int(std::lround(s * 255.0f));
}

// The linear RGBA pixels of an EXR that `pelt render` wrote, as float; a failure is a test failure and
// zeros.
std::vector<float> read_exr(const fs::path& path) {
    std::vector<float> pixels(kPixels * 4, 0.0f);
    auto input = OIIO::ImageInput::open(path.string());
    if (!input) {
        ADD_FAILURE() << "cannot read " << path << ": " << OIIO::geterror();
        return pixels;
    }
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.width != kWidth || spec.height != kHeight || spec.nchannels != 4) {
        ADD_FAILURE() << path << " is " << spec.width << " x " << spec.height << " x " << spec.nchannels
                      << ", expected " << kWidth << " x " << kHeight << " x 4";
        return pixels;
    }
    if (!input->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, pixels.data())) {
        ADD_FAILURE() << "cannot read " << path << ": " << input->geterror();
    }
    return pixels;
}

// The background in a linear EXR pixel: the clear colour to half-float precision.
bool is_background(const float* rgba) {
    return std::abs(rgba[0] - 0.02f) < 1e-4f && std::abs(rgba[1] - 0.02f) < 1e-4f &&
           std::abs(rgba[2] - 0.025f) < 1e-4f;
}

// An equirectangular RGB float EXR, `radiance(x, y)` at pixel (x, y) (row 0 = the zenith; docs/lighting.md).
void write_environment(const fs::path& path, int width, int height,
                       const std::function<float(int, int)>& radiance) {
    auto output = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(output) << OIIO::geterror();
    const OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::FLOAT);
    std::vector<float> pixels;
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            pixels.insert(pixels.end(), 3, radiance(x, y));
        }
    }
    ASSERT_TRUE(output->open(path.string(), spec)) << output->geterror();
    ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << output->geterror();
    ASSERT_TRUE(output->close()) << output->geterror();
}

// The maps below are 64 x 32: pixel (x, y) looks along theta = pi (y + 1/2) / 32 from +z and
// phi = 2 pi (x + 1/2) / 64 from +x towards +y (docs/lighting.md).
constexpr int kMapWidth = 64;
constexpr int kMapHeight = 32;

float bright_above(int, int y) {
    return y < kMapHeight / 2 ? 2.0f : 0.0f; // z > 0
}
float bright_below(int, int y) {
    return y >= kMapHeight / 2 ? 2.0f : 0.0f; // z < 0
}
float bright_towards_x(int x, int) {
    return x < kMapWidth / 4 || x >= 3 * kMapWidth / 4 ? 2.0f : 0.0f; // cos phi > 0
}
float bright_towards_y(int x, int) {
    return x < kMapWidth / 2 ? 2.0f : 0.0f; // sin phi > 0
}

// The eye of the default camera on the built-in torus (engine/src/camera.cpp default_camera): the
// torus (major radius 1, minor 0.4; its vertices reach the extremes) has the bounding box
// [-1.4, 1.4]^2 x [-0.4, 0.4], centred on the origin, with bounding sphere radius r = |(2.8, 2.8, 0.8)| / 2;
// the eye looks from (sqrt 3, -3, 2) / 4 at the distance r / (0.9 sin(35 deg / 2)).
std::string default_torus_eye() {
    const double radius = 0.5 * std::sqrt(2.8 * 2.8 + 2.8 * 2.8 + 0.8 * 0.8);
    const double distance = radius / (0.9 * std::sin(0.5 * 35.0 * std::numbers::pi / 180.0));
    std::ostringstream text;
    text.precision(9);
    text << distance * std::sqrt(3.0) / 4.0 << "," << distance * -3.0 / 4.0 << "," << distance * 2.0 / 4.0;
    return text.str();
}

class RenderOptions : public SmallFurCliTest {
protected:
    Args base() {
        return {"render", "--fur", fur(), "--size", std::to_string(kWidth) + "x" + std::to_string(kHeight)};
    }

    Outcome render(const Args& options, const std::string& output) {
        return pelt(cat({base(), options, {"-o", output}}));
    }

    // Renders into dir_/`output`, expecting success: exit 0, nothing on stderr, a PNG of the size asked for.
    Image8 rendered(const Args& options, const std::string& output) {
        const Outcome run = render(options, output);
        EXPECT_EQ(run.status, 0) << "stderr:\n" << run.err;
        EXPECT_EQ(run.err, "");
        // Without --timings stdout stays empty, so that the CLI composes in scripts.
        EXPECT_EQ(run.out, "");
        if (run.status != 0) {
            return {};
        }
        const Image8 image = read_image8(dir_ / output);
        EXPECT_EQ(image.width, kWidth);
        EXPECT_EQ(image.height, kHeight);
        EXPECT_EQ(image.channels, 4);
        return image;
    }

    // A failing render: the exit status, stderr naming every culprit, stdout empty and nothing changed on
    // disk (no output, no temporary).
    void expect_failure(const Args& args, int status, const std::vector<std::string>& culprits,
                        const std::string& output) {
        const std::set<std::string> before = listing();
        const Outcome run = pelt(args);
        EXPECT_EQ(run.status, status) << "stderr:\n" << run.err;
        for (const std::string& culprit : culprits) {
            EXPECT_TRUE(contains(run.err, culprit)) << "stderr does not name '" << culprit << "':\n"
                                                    << run.err;
        }
        EXPECT_EQ(run.out, "");
        EXPECT_EQ(listing(), before);
        EXPECT_EQ(fs::exists(dir_ / output), before.count(output) == 1);
    }
};

// --timings ------------------------------------------------------------------------------------------------

// The --timings document: exactly one JSON object, on one line.
json parse_timings(const std::string& out) {
    EXPECT_FALSE(out.empty());
    EXPECT_EQ(out.find('\n'), out.size() - 1) << "expected exactly one line:\n" << out;
    try {
        const json j = json::parse(out);
        EXPECT_TRUE(j.is_object()) << out;
        return j;
    } catch (const json::exception& error) {
        ADD_FAILURE() << "stdout is not JSON (" << error.what() << "):\n" << out;
        return json::object();
    }
}

TEST_F(RenderOptions, TimingsPrintOneJsonObject) {
    const Outcome run = render({"--timings", "--frames", "3"}, "out.png");
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_EQ(run.err, "");
    const json j = parse_timings(run.out);
    ASSERT_TRUE(j.contains("device")) << j.dump();
    EXPECT_TRUE(j["device"].is_string());
    EXPECT_FALSE(j["device"].get<std::string>().empty());
    ASSERT_TRUE(j.contains("frame_ms") && j["frame_ms"].is_number()) << j.dump();
    EXPECT_GT(j["frame_ms"].get<double>(), 0.0);
    for (const char* pass : {"skin", "shells"}) {
        SCOPED_TRACE(pass);
        ASSERT_TRUE(j.contains("passes") && j["passes"].contains(pass)) << j.dump();
        const json& gpu_ms = j["passes"][pass]["gpu_ms"];
        ASSERT_TRUE(gpu_ms.is_number()) << j.dump();
        EXPECT_GE(gpu_ms.get<double>(), 0.0);
    }
    // The counts of one more frame (lavapipe has pipeline statistics): the shells' triangles are the
    // skin's times the shells drawn (twice with the far crossings, off by default), plus two per fin.
    const json& skin_counts = j["passes"]["skin"]["counts"];
    const json& shell_counts = j["passes"]["shells"]["counts"];
    ASSERT_TRUE(skin_counts.is_object() && shell_counts.is_object()) << j.dump();
    EXPECT_GT(skin_counts.value("triangles_in", 0), 0) << j.dump();
    EXPECT_TRUE(j.value("fins", false)) << j.dump();
    EXPECT_GT(j.value("fins_drawn", 0), 0) << j.dump();
    EXPECT_FALSE(j.value("far_crossings", true)) << j.dump();
    EXPECT_EQ(shell_counts.value("triangles_in", 0),
              skin_counts.value("triangles_in", 0) * j.value("shells", 0) + 2 * j.value("fins_drawn", 0))
        << j.dump();
    EXPECT_GT(shell_counts.value("samples_written", 0), 0) << j.dump();
    EXPECT_GE(shell_counts.value("fragment_shader_invocations", 0), shell_counts.value("samples_written", 0))
        << j.dump();
    // 3, not the default 5.
    EXPECT_EQ(j.value("frames", 0), 3) << j.dump();
    // The shell LOD is on by default: at this size the torus's fur is about 2 pixels long on screen, so
    // the count drawn is the LOD's floor of 4 out of the 16 allowed.
    EXPECT_EQ(j.value("shells", 0), 4) << j.dump();
    EXPECT_EQ(j.value("max_shells", 0), 16) << j.dump();
    EXPECT_EQ(j.value("lod", 0.0), 1.0) << j.dump();
    EXPECT_EQ(j["size"], json({kWidth, kHeight})) << j.dump();
    // --timings still writes the image.
    EXPECT_TRUE(fs::exists(dir_ / "out.png"));
}

// --lod: off draws --shells; finer rules and larger images draw more shells, never more than --shells; a
// different count changes the image but not the fur's silhouette.
TEST_F(RenderOptions, LodChoosesTheShellCount) {
    const auto shells = [&](const Args& options) {
        const Outcome run = render(cat({{"--timings", "--frames", "1"}, options}), "lod.png");
        EXPECT_EQ(run.status, 0) << run.err;
        return run.status == 0 ? parse_timings(run.out).value("shells", -1) : -1;
    };
    EXPECT_EQ(shells({"--lod", "off"}), 16);
    EXPECT_EQ(shells({}), 4);
    EXPECT_EQ(shells({"--lod", "0.25"}), 9);
    EXPECT_EQ(shells({"--lod", "0.01"}), 16);
    EXPECT_EQ(shells({"--lod", "0.01", "--shells", "7"}), 7);
    EXPECT_EQ(shells({"--shells", "3"}), 3);
    EXPECT_EQ(shells({"--size", "1024x768"}), 16);
    EXPECT_EQ(shells({"--size", "512x384"}), 12);
}

// With no shells the shell pass does not run: its time is null, not 0 (a pass that took no time).
TEST_F(RenderOptions, TimingsWithoutShellsHaveNoShellTime) {
    const Outcome run = render({"--timings", "--shells", "0"}, "out.png");
    ASSERT_EQ(run.status, 0) << run.err;
    const json j = parse_timings(run.out);
    ASSERT_TRUE(j.contains("passes")) << j.dump();
    ASSERT_TRUE(j["passes"].contains("shells") && j["passes"]["shells"].contains("gpu_ms")) << j.dump();
    EXPECT_TRUE(j["passes"]["shells"]["gpu_ms"].is_null()) << j.dump();
    EXPECT_TRUE(j["passes"]["skin"]["gpu_ms"].is_number()) << j.dump();
    EXPECT_TRUE(j["passes"]["shells"]["counts"].is_null()) << j.dump();
    EXPECT_EQ(j.value("frames", 0), 5) << j.dump();
    EXPECT_EQ(j.value("shells", -1), 0) << j.dump();
}

// -o OUT.exr ----------------------------------------------------------------------------------------------

// The EXR holds the linear half-float pixels the PNG was encoded from: the PNG is the EXR divided by its
// alpha (straight alpha), encoded to sRGB.
TEST_F(RenderOptions, ExrIsTheLinearImageOfThePng) {
    const Image8 png = rendered({"--validate"}, "out.png");
    const Outcome run = render({"--validate"}, "out.exr");
    ASSERT_EQ(run.status, 0) << run.err;
    EXPECT_EQ(run.err, "");
    ASSERT_FALSE(HasFailure());

    auto input = OIIO::ImageInput::open((dir_ / "out.exr").string());
    ASSERT_TRUE(input) << OIIO::geterror();
    const OIIO::ImageSpec spec = input->spec();
    EXPECT_EQ(input->format_name(), std::string("openexr"));
    ASSERT_EQ(spec.width, kWidth);
    ASSERT_EQ(spec.height, kHeight);
    ASSERT_EQ(spec.nchannels, 4);
    EXPECT_EQ(spec.format, OIIO::TypeDesc::HALF);
    EXPECT_EQ(spec.alpha_channel, 3);
    std::vector<float> exr(kPixels * 4);
    ASSERT_TRUE(input->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, exr.data())) << input->geterror();
    input->close();

    // The background is the clear colour, linear (an sRGB-encoded 0.02 would be 0.15), alpha 1.
    size_t background = 0;
    for (size_t p = 0; p < kPixels; ++p) {
        const float* px = &exr[4 * p];
        if (is_background(px)) {
            ++background;
            EXPECT_EQ(px[3], 1.0f) << "background pixel " << p;
        }
    }
    // The PNG's background bytes hold those pixels and the few fur pixels whose colour rounds to them.
    const size_t png_background = kPixels - covered(png).size();
    EXPECT_LE(background, png_background);
    EXPECT_GE(background, png_background * 99 / 100);
    EXPECT_GT(background, kPixels / 10);
    EXPECT_LT(background, kPixels * 9 / 10);

    size_t mismatches = 0;
    int worst = 0;
    for (int y = 0; y < kHeight; ++y) {
        for (int x = 0; x < kWidth; ++x) {
            const float* px = &exr[4 * (size_t(y) * kWidth + x)];
            const float alpha = std::clamp(px[3], 0.0f, 1.0f);
            int pixel_worst = std::abs(int(std::lround(alpha * 255.0f)) - int(png.at(x, y)[3]));
            for (int c = 0; c < 3; ++c) {
                const int encoded = encode_srgb(alpha > 0.0f ? px[c] / alpha : 0.0f);
                pixel_worst = std::max(pixel_worst, std::abs(encoded - int(png.at(x, y)[c])));
            }
            mismatches += pixel_worst > 1 ? 1 : 0;
            worst = std::max(worst, pixel_worst);
        }
    }
    EXPECT_LE(double(mismatches), 0.001 * double(kPixels)) << "largest difference " << worst << "/255";
}

// --camera ------------------------------------------------------------------------------------------------

// An eye equal to the default camera's is the default view (the target stays the mesh's centre, the field
// of view 35 degrees); another eye or field of view is another view.
TEST_F(RenderOptions, CameraSetsTheView) {
    const Image8 standard = rendered({}, "default.png");
    const Image8 given = rendered({"--camera", default_torus_eye()}, "given.png");
    // From straight above (a view a little off the vertical: +z up is not parallel to it), and from the
    // default eye with a narrower field of view.
    const Image8 above = rendered({"--camera", "0.1,0,8"}, "above.png");
    const Image8 zoomed = rendered({"--camera", default_torus_eye() + ",0,0,0,20"}, "zoomed.png");
    ASSERT_FALSE(HasFailure());
    // The eye given in decimal may differ from the computed one in the last bit of a float, which can move
    // a silhouette pixel across a pixel centre; nothing else may change.
    const Difference d = difference(standard, given, 1);
    EXPECT_LE(double(d.over), 0.001 * double(kPixels)) << "largest difference " << d.max << "/255";
    EXPECT_GT(difference(standard, above, 8).over, kPixels / 10);
    // The torus fills more of a narrower view.
    EXPECT_GT(covered(zoomed).size(), covered(standard).size() * 3 / 2);
}

// --env, --env-up, --env-forward --------------------------------------------------------------------------

// A constant environment of radiance c lights the skin, and the shading is linear in the lighting (the
// clamp keeps it so: max(0, k x) = k max(0, x) for k > 0; --shells 0: no blending with the background):
// doubling c doubles every skin pixel of the linear EXR, and c = 0 leaves the skin black.
TEST_F(RenderOptions, ConstantEnvironmentLightsTheSkinLinearly) {
    for (const auto& [name, c] :
         {std::pair{"half", 0.5f}, std::pair{"one", 1.0f}, std::pair{"black", 0.0f}}) {
        write_environment(dir_ / (std::string(name) + ".map.exr"), kMapWidth, kMapHeight,
                          [c](int, int) { return c; });
        ASSERT_FALSE(HasFatalFailure());
        const Outcome run =
            render({"--env", std::string(name) + ".map.exr", "--shells", "0"}, std::string(name) + ".exr");
        ASSERT_EQ(run.status, 0) << run.err;
        EXPECT_EQ(run.err, "");
    }
    const std::vector<float> half = read_exr(dir_ / "half.exr");
    const std::vector<float> one = read_exr(dir_ / "one.exr");
    const std::vector<float> black = read_exr(dir_ / "black.exr");
    ASSERT_FALSE(HasFailure());
    size_t skin = 0;
    size_t lit = 0;
    size_t not_black = 0;
    size_t not_linear = 0;
    for (size_t p = 0; p < kPixels; ++p) {
        if (is_background(&black[4 * p])) {
            continue;
        }
        ++skin;
        for (size_t c = 0; c < 3; ++c) {
            const size_t i = 4 * p + c;
            not_black += black[i] != 0.0f ? 1 : 0;
            // Half floats keep 11 significant bits.
            not_linear += std::abs(one[i] - 2.0f * half[i]) > 2e-3f * one[i] + 1e-4f ? 1 : 0;
        }
        lit += one[4 * p] > 0.05f ? 1 : 0;
    }
    EXPECT_GT(skin, kPixels / 10);
    EXPECT_GT(lit, skin * 9 / 10);
    EXPECT_EQ(not_black, 0u) << "skin channels lit under a black environment";
    EXPECT_EQ(not_linear, 0u) << "skin channels not doubled by doubling the environment";
}

// --env-up 0,0,-1 turns the map upside down (and --env-forward 1,0,0 keeps its azimuth 0 on +x, so that
// phi -> -phi): the map bright above becomes the map bright below. Both are symmetric in phi and the pixel
// grid is symmetric under theta -> pi - theta, so the two lightings are the same up to rounding.
TEST_F(RenderOptions, EnvUpTurnsTheMap) {
    write_environment(dir_ / "above.exr", kMapWidth, kMapHeight, bright_above);
    write_environment(dir_ / "below.exr", kMapWidth, kMapHeight, bright_below);
    ASSERT_FALSE(HasFatalFailure());
    const Image8 above = rendered({"--env", "above.exr"}, "above.png");
    const Image8 turned =
        rendered({"--env", "above.exr", "--env-up", "0,0,-1", "--env-forward", "1,0,0"}, "turned.png");
    const Image8 below = rendered({"--env", "below.exr"}, "below.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_GT(difference(above, turned, 8).over, covered(above).size() / 4);
    // The camera looks from above, at the sides of the torus that face the sky.
    EXPECT_LT(brightness(turned), brightness(above));
    const Difference d = difference(turned, below, 1);
    EXPECT_LE(double(d.over), 0.001 * double(kPixels)) << "largest difference " << d.max << "/255";
}

// --env-forward 0,2,5 is made orthogonal to --env-up (+z): 0,1,0, the map's azimuth 0 on +y. The map bright
// towards +x then lights from +y: it is the map bright towards +y (a shift of a quarter of the columns,
// exact on the grid).
TEST_F(RenderOptions, EnvForwardTurnsTheMapAboutTheUpAxis) {
    write_environment(dir_ / "x.exr", kMapWidth, kMapHeight, bright_towards_x);
    write_environment(dir_ / "y.exr", kMapWidth, kMapHeight, bright_towards_y);
    ASSERT_FALSE(HasFatalFailure());
    const Image8 x = rendered({"--env", "x.exr"}, "x.png");
    const Image8 turned = rendered({"--env", "x.exr", "--env-forward", "0,2,5"}, "turned.png");
    const Image8 y = rendered({"--env", "y.exr"}, "y.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_GT(difference(x, turned, 8).over, covered(x).size() / 4);
    const Difference d = difference(turned, y, 1);
    EXPECT_LE(double(d.over), 0.001 * double(kPixels)) << "largest difference " << d.max << "/255";
}

// --evaluation --------------------------------------------------------------------------------------------

// full and band compute the same sum (shell_renderer.h ShellEvaluation); table approximates it by a
// bilinear fetch, within filament's renderdiff tolerance and a little more (6/255).
TEST_F(RenderOptions, EvaluationsAgree) {
    const Image8 band = rendered({"--evaluation", "band"}, "band.png");
    const Image8 full = rendered({"--evaluation", "full"}, "full.png");
    const Image8 table = rendered({"--evaluation", "table"}, "table.png");
    ASSERT_FALSE(HasFailure());
    const Difference f = difference(band, full, 1);
    EXPECT_EQ(f.over, 0u) << "largest difference " << f.max << "/255";
    const Difference t = difference(band, table, 6);
    EXPECT_LE(double(t.over), 0.001 * double(kPixels)) << "largest difference " << t.max << "/255";
    // A shaded image, not a flat one (which every evaluation would agree on): many shades of red.
    std::set<uint8_t> reds;
    for (const size_t p : covered(band)) {
        reds.insert(band.at(int(p % kWidth), int(p / kWidth))[0]);
    }
    EXPECT_GT(reds.size(), 30u);
}

// --opacity ----------------------------------------------------------------------------------------------

// medium (the default) and coverage draw the same pixels (the fur's silhouette is where density is > 0 in
// both) with different alphas: the default camera sees the fur obliquely, so the medium's shells are more
// opaque than their coverage at the top of the fur and less at its sparse bottom; the images differ.
TEST_F(RenderOptions, OpacityModes) {
    // 16 shells for both (--lod off): with fewer shells than levels the medium sums every level a slab
    // spans, coverage samples one, and their silhouettes differ by design.
    const Image8 standard = rendered({"--lod", "off"}, "default.png");
    const Image8 medium = rendered({"--lod", "off", "--opacity", "medium"}, "medium.png");
    const Image8 coverage = rendered({"--lod", "off", "--opacity", "coverage"}, "coverage.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, medium, 0).over, 0u);
    // The same silhouette, but for pixels where one mode's faint fringe rounds to the background in 8 bits.
    EXPECT_LE(double(covered_apart(medium, coverage)), 0.02 * double(covered(medium).size()));
    EXPECT_GT(difference(medium, coverage, 4).over, covered(medium).size() / 10);
}

// --fins, --opacity medium-flat -----------------------------------------------------------------------------

// The fins (on by default) and the curved slabs of the medium opacity each change the image; --fins off
// draws none and says so in --timings; medium-flat is named back in the JSON.
TEST_F(RenderOptions, FinsAndFlatSlabs) {
    const Image8 standard = rendered({}, "default.png");
    const Image8 no_fins = rendered({"--fins", "off"}, "no_fins.png");
    const Image8 fins = rendered({"--fins", "on"}, "fins.png");
    const Image8 flat = rendered({"--opacity", "medium-flat"}, "flat.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, fins, 0).over, 0u);
    EXPECT_GT(difference(standard, no_fins, 0).over, 0u);
    EXPECT_GT(difference(standard, flat, 0).over, 0u);
    const Outcome off =
        render({"--fins", "off", "--opacity", "medium-flat", "--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(off.status, 0) << off.err;
    const json j = parse_timings(off.out);
    EXPECT_FALSE(j.value("fins", true)) << j.dump();
    EXPECT_EQ(j.value("fins_drawn", -1), 0) << j.dump();
    EXPECT_EQ(j.value("opacity", ""), "medium-flat") << j.dump();
}

// --parallax (docs/rendering.md "Parallax"): off by default; on (without the slab march, which has its
// own), it moves where the shells read the fur, so the image changes and the silhouette does not; --timings
// names it, false under the coverage opacity, which has no path through the slab, and under the slab march.
TEST_F(RenderOptions, Parallax) {
    const std::vector<std::string> unmarched = {"--slab-march", "off"};
    const auto with = [&](std::vector<std::string> args) {
        args.insert(args.end(), unmarched.begin(), unmarched.end());
        return args;
    };
    const Image8 standard = rendered(with({}), "default.png");
    const Image8 on = rendered(with({"--parallax", "on"}), "on.png");
    const Image8 off = rendered(with({"--parallax", "off"}), "off.png");
    const Image8 coverage_on = rendered({"--opacity", "coverage", "--parallax", "on"}, "coverage_on.png");
    const Image8 coverage_off = rendered({"--opacity", "coverage"}, "coverage_off.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, off, 0).over, 0u);
    EXPECT_GT(difference(standard, on, 2).over, covered(standard).size() / 20);
    EXPECT_EQ(difference(coverage_on, coverage_off, 0).over, 0u);
    EXPECT_LE(double(covered_apart(standard, on)), 0.02 * double(covered(standard).size()));
    const Outcome timed = render(with({"--parallax", "on", "--timings", "--frames", "1"}), "t.png");
    ASSERT_EQ(timed.status, 0) << timed.err;
    EXPECT_TRUE(parse_timings(timed.out).value("parallax", false)) << timed.out;
    const Outcome timed_off = render(with({"--timings", "--frames", "1"}), "t.png");
    ASSERT_EQ(timed_off.status, 0) << timed_off.err;
    EXPECT_FALSE(parse_timings(timed_off.out).value("parallax", true)) << timed_off.out;
    const Outcome timed_coverage =
        render({"--opacity", "coverage", "--parallax", "on", "--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(timed_coverage.status, 0) << timed_coverage.err;
    EXPECT_FALSE(parse_timings(timed_coverage.out).value("parallax", true)) << timed_coverage.out;
    const Outcome timed_marched = render({"--parallax", "on", "--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(timed_marched.status, 0) << timed_marched.err;
    EXPECT_FALSE(parse_timings(timed_marched.out).value("parallax", true)) << timed_marched.out;
}

// --slab-march (docs/rendering.md "Slab march"): on by default; off, the shells' opacity is the density at
// the shell point again, so the image changes inside the silhouette and not the silhouette; the coverage
// opacity has no path to march; --timings names it; a value other than on or off is a usage error.
TEST_F(RenderOptions, SlabMarch) {
    const Image8 standard = rendered({}, "default.png");
    const Image8 on = rendered({"--slab-march", "on"}, "on.png");
    const Image8 off = rendered({"--slab-march", "off"}, "off.png");
    const Image8 coverage_on = rendered({"--opacity", "coverage", "--slab-march", "on"}, "coverage_on.png");
    const Image8 coverage_off =
        rendered({"--opacity", "coverage", "--slab-march", "off"}, "coverage_off.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, on, 0).over, 0u);
    EXPECT_GT(difference(standard, off, 2).over, covered(standard).size() / 20);
    EXPECT_EQ(difference(coverage_on, coverage_off, 0).over, 0u);
    EXPECT_LE(double(covered_apart(standard, off)), 0.02 * double(covered(standard).size()));
    const Outcome timed = render({"--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(timed.status, 0) << timed.err;
    EXPECT_TRUE(parse_timings(timed.out).value("slab_march", false)) << timed.out;
    const Outcome timed_off = render({"--slab-march", "off", "--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(timed_off.status, 0) << timed_off.err;
    EXPECT_FALSE(parse_timings(timed_off.out).value("slab_march", true)) << timed_off.out;
    const Outcome timed_coverage = render({"--opacity", "coverage", "--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(timed_coverage.status, 0) << timed_coverage.err;
    EXPECT_FALSE(parse_timings(timed_coverage.out).value("slab_march", true)) << timed_coverage.out;
    const Outcome bad = render({"--slab-march", "maybe"}, "t.png");
    EXPECT_EQ(bad.status, 2) << bad.err;
    EXPECT_NE(bad.err.find("--slab-march"), std::string::npos) << bad.err;
}

// --far-crossings (docs/rendering.md "Far crossings"): off by default; on, the shells' back faces are drawn
// too, so the fringe beyond the silhouettes thickens and the image changes there; the coverage opacity
// draws none either way; --timings names it; a value other than on or off is a usage error.
TEST_F(RenderOptions, FarCrossings) {
    const Image8 standard = rendered({}, "default.png");
    const Image8 on = rendered({"--far-crossings", "on"}, "on.png");
    const Image8 off = rendered({"--far-crossings", "off"}, "off.png");
    const Image8 coverage_on =
        rendered({"--opacity", "coverage", "--far-crossings", "on"}, "coverage_on.png");
    const Image8 coverage_off =
        rendered({"--opacity", "coverage", "--far-crossings", "off"}, "coverage_off.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, off, 0).over, 0u);
    EXPECT_GT(difference(standard, on, 2).over, 0u);
    EXPECT_EQ(difference(coverage_on, coverage_off, 0).over, 0u);
    const Outcome timed = render({"--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(timed.status, 0) << timed.err;
    EXPECT_FALSE(parse_timings(timed.out).value("far_crossings", true)) << timed.out;
    const Outcome timed_on = render({"--far-crossings", "on", "--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(timed_on.status, 0) << timed_on.err;
    EXPECT_TRUE(parse_timings(timed_on.out).value("far_crossings", false)) << timed_on.out;
    const Outcome timed_coverage =
        render({"--opacity", "coverage", "--far-crossings", "on", "--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(timed_coverage.status, 0) << timed_coverage.err;
    EXPECT_FALSE(parse_timings(timed_coverage.out).value("far_crossings", true)) << timed_coverage.out;
    const Outcome bad = render({"--far-crossings", "maybe"}, "t.png");
    EXPECT_EQ(bad.status, 2) << bad.err;
    EXPECT_NE(bad.err.find("--far-crossings"), std::string::npos) << bad.err;
}

// --highlight, --highlight-exponent, --highlight-environment (docs/rendering.md "Highlights"): off by default
// (the same image as at strength 0), on it adds light and never takes any (the highlight is added to the
// fibres' radiance); its lights are the sun and the sky's dominant light, and with --highlight-environment
// on the rest of the sky adds its own; --timings reports the parameters.
TEST_F(RenderOptions, Highlight) {
    const Image8 standard = rendered({}, "default.png");
    const Image8 zero = rendered({"--highlight", "0"}, "zero.png");
    const Image8 lit = rendered({"--highlight", "3", "--highlight-exponent", "8"}, "lit.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, zero, 0).over, 0u);
    EXPECT_GT(difference(standard, lit, 0).over, 0u);
    ASSERT_EQ(standard.pixels.size(), lit.pixels.size());
    const size_t channels = size_t(lit.channels);
    for (size_t i = 0; i < lit.pixels.size(); i += channels) {
        for (size_t c = 0; c < 3; ++c) {
            ASSERT_GE(int(lit.pixels[i + c]), int(standard.pixels[i + c])) << "byte " << i + c;
        }
    }
    const Outcome run =
        render({"--highlight", "3", "--highlight-exponent", "8", "--timings", "--frames", "1"}, "t.png");
    ASSERT_EQ(run.status, 0) << run.err;
    const json j = parse_timings(run.out);
    EXPECT_EQ(j.value("highlight", 0.0), 3.0) << j.dump();
    EXPECT_EQ(j.value("highlight_exponent", 0.0), 8.0) << j.dump();
    EXPECT_EQ(j.value("highlight_lights", 0), 2) << j.dump(); // the sun and the sky's dominant light
    EXPECT_FALSE(j.value("highlight_environment", true)) << j.dump();
    // --highlight-environment on: the rest of the sky adds its own highlight, more light and another image
    // (off is the default's image).
    const Image8 off = rendered(
        {"--highlight", "3", "--highlight-exponent", "8", "--highlight-environment", "off"}, "off.png");
    const Image8 with_sky = rendered(
        {"--highlight", "3", "--highlight-exponent", "8", "--highlight-environment", "on"}, "on.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(lit, off, 0).over, 0u);
    EXPECT_GT(difference(lit, with_sky, 0).over, 0u);
    for (size_t i = 0; i < lit.pixels.size(); i += channels) {
        for (size_t c = 0; c < 3; ++c) {
            ASSERT_GE(int(with_sky.pixels[i + c]), int(lit.pixels[i + c])) << "byte " << i + c;
        }
    }
}

// --storage, --axes ---------------------------------------------------------------------------------------

// The defaults are float16 and oct16 (the same image when named); float32 unit vectors and 8-bit storage
// with 8-bit octahedral axes are other encodings of the same fur: other images (the option reaches the
// textures; how close they are is measured in tests/gpu/fur_asset_test.cpp). float32 keeps the silhouette
// but for pixels where a faint fringe rounds to the background in 8 bits; 8-bit storage loses some fringe:
// densities under 1 / 510 round to 0, which the shells discard (2.9% of the silhouette on this small fur),
// and gains almost none: a density rounded up can lift a faint fringe pixel over the 8-bit threshold (one
// pixel here, 0.2% of the silhouette allowed). --timings reports both choices.
TEST_F(RenderOptions, StorageAndAxes) {
    const Image8 standard = rendered({}, "default.png");
    const Image8 named = rendered({"--storage", "float16", "--axes", "oct16"}, "named.png");
    const Image8 unit = rendered({"--storage", "float32", "--axes", "unit"}, "unit.png");
    const Outcome run =
        render({"--storage", "8-bit", "--axes", "oct8", "--timings", "--frames", "1"}, "eight.png");
    ASSERT_EQ(run.status, 0) << run.err;
    const json j = parse_timings(run.out);
    EXPECT_EQ(j.value("storage", ""), "8-bit") << j.dump();
    EXPECT_EQ(j.value("axes", ""), "oct8") << j.dump();
    const Image8 eight = read_image8(dir_ / "eight.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, named, 0).over, 0u);
    EXPECT_GT(difference(standard, unit, 0).over, 0u);
    EXPECT_GT(difference(standard, eight, 0).over, 0u);

    const std::set<size_t> silhouette = covered(standard);
    const auto minus = [](const std::set<size_t>& a, const std::set<size_t>& b) {
        std::vector<size_t> out;
        std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
        return out.size();
    };
    const std::set<size_t> unit_silhouette = covered(unit);
    EXPECT_LE(double(minus(silhouette, unit_silhouette) + minus(unit_silhouette, silhouette)),
              0.02 * double(silhouette.size()));
    const std::set<size_t> eight_silhouette = covered(eight);
    EXPECT_LE(double(minus(eight_silhouette, silhouette)), 0.002 * double(silhouette.size()));
    EXPECT_LE(double(minus(silhouette, eight_silhouette)), 0.05 * double(silhouette.size()));

    const Outcome defaults = render({"--timings", "--frames", "1"}, "timed.png");
    ASSERT_EQ(defaults.status, 0) << defaults.err;
    const json d = parse_timings(defaults.out);
    EXPECT_EQ(d.value("storage", ""), "float16") << d.dump();
    EXPECT_EQ(d.value("axes", ""), "oct16") << d.dump();
}

// --light, --window ---------------------------------------------------------------------------------------

TEST_F(RenderOptions, LightDirectionChangesTheImage) {
    const Image8 from_above = rendered({"--light", "0,0,1,2,2,2"}, "above.png");
    const Image8 from_below = rendered({"--light", "0,0,-1,2,2,2"}, "below.png");
    // Lights add up (their SH coefficients do, onto the built-in sky's): two lights of radiance 1 are one of
    // radiance 2, up to the rounding of the sums.
    const Image8 twice = rendered({"--light", "0,0,1,1,1,1", "--light", "0,0,1,1,1,1"}, "twice.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_GT(difference(from_above, from_below, 8).over, covered(from_above).size() / 4);
    EXPECT_EQ(difference(from_above, twice, 1).over, 0u);
}

TEST_F(RenderOptions, WindowChangesTheLighting) {
    // With the sun in the SH (--direct-lights off) the windows damp its higher bands (band 0, the ambient
    // and the sun's DC, stays).
    const Image8 none = rendered({"--window", "none", "--direct-lights", "off"}, "none.png");
    const Image8 hann = rendered({"--window", "hann", "--direct-lights", "off"}, "hann.png");
    const Image8 lanczos = rendered({"--window", "lanczos", "--direct-lights", "off"}, "lanczos.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_GT(difference(none, hann, 1).over, covered(none).size() / 10);
    EXPECT_GT(difference(none, lanczos, 1).over, covered(none).size() / 10);
    EXPECT_GT(difference(hann, lanczos, 0).over, 0u);
    // With the sun per fragment (the default) the window reaches the sky alone: the built-in sky is smooth,
    // so it moves far fewer pixels than it did with the sun, yet some.
    const Image8 direct_none = rendered({"--window", "none"}, "direct-none.png");
    const Image8 direct_hann = rendered({"--window", "hann"}, "direct-hann.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_GT(difference(direct_none, direct_hann, 0).over, 0u);
    EXPECT_LT(difference(direct_none, direct_hann, 1).over, difference(none, hann, 1).over / 4);
}

// --direct-lights: off draws the sun through the SH, on (the default) per fragment; the timings say which.
TEST_F(RenderOptions, DirectLights) {
    const Image8 on = rendered({}, "direct-on.png");
    const Image8 off = rendered({"--direct-lights", "off"}, "direct-off.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_GT(difference(on, off, 1).over, covered(on).size() / 20);
}

// --mesh-detail -------------------------------------------------------------------------------------------

// Finer facets of the same built-in surface: the same pixels covered within its silhouette's rounding and
// another image inside (the shells sample the fur at other points of their finer facets); 1 is the default.
TEST_F(RenderOptions, MeshDetailRefinesTheBuiltinMesh) {
    const Image8 standard = rendered({"--mesh", "sphere"}, "sphere.png");
    const Image8 same = rendered({"--mesh", "sphere", "--mesh-detail", "1"}, "sphere-1.png");
    const Image8 finer = rendered({"--mesh", "sphere", "--mesh-detail", "4"}, "sphere-4.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, same, 0).over, 0u);
    EXPECT_LT(covered_apart(standard, finer), covered(standard).size() / 20);
    EXPECT_GT(difference(standard, finer, 2).over, 0u);
}

// --fur twice -------------------------------------------------------------------------------------------

// Two bakes of the small fur at two curvatures are its two bends (docs/rendering.md "Bends"), in either
// order: --timings lists them ascending, the image is the same both ways and differs from each bend's alone
// (the sphere's k, 0.087, lies between them); a pair that is not one fur is refused naming both files, a
// third --fur is a usage error.
TEST_F(RenderOptions, TwoBakesAreTheFursBends) {
    const auto bake = [&](const std::string& name, const std::string& curvature, const std::string& size) {
        const std::string file = (root_ / name).string();
        const Outcome run = pelt({"bake", "--backend", "cpu", "--set", "volume.size=" + size, "--set",
                                  "transfer.directions=32", "--set", "zh.candidates=32", "--set",
                                  "transfer.curvature=" + curvature, "-o", file});
        EXPECT_EQ(run.status, 0) << run.err;
        return file;
    };
    const std::string bent = bake("bent.exr", "0.3", "[8,8,4]");
    const std::string deeper = bake("deeper.exr", "0.3", "[8,8,8]");
    const Args size{"--size", std::to_string(kWidth) + "x" + std::to_string(kHeight)};
    const Args sphere{"--mesh", "sphere"};
    const Outcome both =
        pelt(cat({{"render", "--fur", fur(), "--fur", bent}, size, sphere, {"--timings", "-o", "both.png"}}));
    ASSERT_EQ(both.status, 0) << both.err;
    const json bends = parse_timings(both.out).value("fur_bends", json::array());
    ASSERT_EQ(bends.size(), 2u) << both.out;
    EXPECT_EQ(bends[0].get<float>(), 0.0f);
    EXPECT_NEAR(bends[1].get<float>(), 0.3f, 1e-6f);
    const Image8 two = read_image8(dir_ / "both.png");
    const Outcome swapped =
        pelt(cat({{"render", "--fur", bent, "--fur", fur()}, size, sphere, {"-o", "swapped.png"}}));
    ASSERT_EQ(swapped.status, 0) << swapped.err;
    EXPECT_EQ(difference(two, read_image8(dir_ / "swapped.png"), 0).over, 0u);
    const Image8 flat = rendered(sphere, "flat.png"); // the small fur alone: its flat bend
    const Outcome alone = pelt(cat({{"render", "--fur", bent}, size, sphere, {"-o", "bent.png"}}));
    ASSERT_EQ(alone.status, 0) << alone.err;
    const Image8 bent_alone = read_image8(dir_ / "bent.png");
    EXPECT_GT(difference(two, flat, 1).over, covered(two).size() / 20);
    EXPECT_GT(difference(two, bent_alone, 1).over, covered(two).size() / 20);

    expect_failure(cat({{"render", "--fur", fur(), "--fur", deeper}, size, {"-o", "x.png"}}), exit_error,
                   {fur(), deeper, "not one fur at two curvatures", "differs from bend 0's"}, "x.png");
    expect_failure(cat({{"render", "--fur", fur(), "--fur", bent, "--fur", bent}, size, {"-o", "x.png"}}),
                   exit_usage, {"--fur is given at most 2 times"}, "x.png");
}

// --shells, --fur-length ----------------------------------------------------------------------------------

// Coverage by design: the skin is drawn (and depth-tested) the same way with and without shells, and the
// shells only blend fur over it and, offset along the normal by up to the fur length, beyond its
// silhouette; the longer the fur, the further. With fur length 0 the shells lie on the skin and cover no
// pixel outside it (they may still blend on it, so that image is not the skin's).
TEST_F(RenderOptions, ShellsAddFurBeyondTheSkin) {
    const Image8 bare = rendered({"--shells", "0"}, "skin.png");
    const Image8 furry = rendered({}, "furry.png");
    const Image8 flat = rendered({"--fur-length", "0"}, "flat.png");
    const Image8 shaggy = rendered({"--fur-length", "0.3"}, "shaggy.png");
    ASSERT_FALSE(HasFailure());
    const std::set<size_t> skin = covered(bare);
    const std::set<size_t> fur = covered(furry);
    const std::set<size_t> long_fur = covered(shaggy);
    ASSERT_GT(skin.size(), kPixels / 10);
    EXPECT_TRUE(std::includes(fur.begin(), fur.end(), skin.begin(), skin.end()));
    EXPECT_GT(fur.size(), skin.size() + 20);
    EXPECT_TRUE(std::includes(long_fur.begin(), long_fur.end(), skin.begin(), skin.end()));
    EXPECT_GT(long_fur.size(), fur.size() + 20);
    EXPECT_EQ(covered(flat), skin);
    // The shells show on the skin, too.
    EXPECT_GT(difference(furry, bare, 8).over, skin.size() / 4);
}

// --tiling ------------------------------------------------------------------------------------------------

TEST_F(RenderOptions, TilingChangesTheFur) {
    const Image8 standard = rendered({}, "default.png");
    // The torus's default tiling (shell_renderer.h default_fur_layout).
    const Image8 same = rendered({"--tiling", "34,12"}, "same.png");
    const Image8 coarse = rendered({"--tiling", "3,1"}, "coarse.png");
    ASSERT_FALSE(HasFailure());
    EXPECT_EQ(difference(standard, same, 0).over, 0u);
    EXPECT_GT(difference(standard, coarse, 8).over, covered(standard).size() / 10);
}

// Failures -------------------------------------------------------------------------------------------------

// One bad invocation: the options after `pelt render --size 96x72`, the exit status, what stderr must
// name, the files to create first, whether it needs the small fur (a failure found after the fur is loaded;
// the others are given none, so they fail before any bake) and the output it names. One test runs them all
// (each pelt process costs a third of a second before main), each failure traced to its case's name.
struct BadCase {
    std::string name;
    Args options;
    int status;
    std::vector<std::string> culprits;
    std::function<void(const fs::path&)> prepare = {};
    bool needs_fur = false;
    std::string output = "out.png";
};

std::vector<BadCase> bad_cases() {
    const auto map = [](const std::string& name, int width, int height, float bad) {
        return [=](const fs::path& dir) {
            write_environment(dir / name, width, height,
                              [bad](int x, int y) { return x == 5 && y == 3 ? bad : 1.0f; });
        };
    };
    constexpr float nan = std::numeric_limits<float>::quiet_NaN();
    constexpr bool fur = true;
    return {
        {"JpegOutput", {"-o", "out.jpg"}, exit_usage, {"-o", "out.jpg"}, {}, false, "out.jpg"},
        {"OutputWithoutExtension", {"-o", "out"}, exit_usage, {"-o", "'out'"}, {}, false, "out"},
        {"CameraEyeOnTarget", {"--camera", "1,2,3,1,2,3"}, exit_usage, {"--camera", "differ"}, {}, fur},
        {"CameraOfTwoNumbers", {"--camera", "1,2"}, exit_usage, {"--camera", "'1,2'"}, {}, fur},
        {"CameraWithNan", {"--camera", "nan,0,5"}, exit_usage, {"--camera"}, {}, fur},
        {"CameraWithInfinity", {"--camera", "0,inf,5"}, exit_usage, {"--camera"}, {}, fur},
        {"CameraFieldOfView180", {"--camera", "0,-5,3,0,0,0,180"}, exit_usage, {"--camera", "180"}, {}, fur},
        {"CameraLookingAlongUp", {"--camera", "0,0,5"}, exit_usage, {"--camera", "up"}, {}, fur},
        {"EnvForwardParallelToUp",
         {"--env", "sky.exr", "--env-forward", "0,0,2"},
         exit_usage,
         {"--env-forward"},
         map("sky.exr", kMapWidth, kMapHeight, 1.0f)},
        {"EnvForwardAgainstTurnedUp",
         {"--env-up", "1,0,0", "--env-forward", "-3,0,0"},
         exit_usage,
         {"--env-forward"}},
        {"EnvUpZero", {"--env-up", "0,0,0"}, exit_usage, {"--env-up"}},
        {"EnvUpOfTwoNumbers", {"--env-up", "0,1"}, exit_usage, {"--env-up"}},
        {"EnvMissing", {"--env", "nowhere.exr"}, exit_error, {"nowhere.exr"}},
        {"EnvWithNanPixel",
         {"--env", "nan.exr"},
         exit_error,
         {"nan.exr", "pixel (5, 3)"},
         map("nan.exr", kMapWidth, kMapHeight, nan)},
        {"EnvNotTwoToOne",
         {"--env", "square.exr"},
         exit_error,
         {"square.exr", "2:1"},
         map("square.exr", 32, 32, 1.0f)},
        {"EvaluationBogus", {"--evaluation", "bogus"}, exit_usage, {"--evaluation", "'bogus'"}},
        {"OpacityBogus", {"--opacity", "alpha"}, exit_usage, {"--opacity", "'alpha'"}},
        {"FinsBogus", {"--fins", "yes"}, exit_usage, {"--fins", "'yes'"}},
        {"ParallaxBogus", {"--parallax", "1"}, exit_usage, {"--parallax", "'1'"}},
        {"HighlightNegative", {"--highlight", "-1"}, exit_usage, {"--highlight", "'-1'"}},
        {"HighlightExponentZero", {"--highlight-exponent", "0"}, exit_usage, {"--highlight-exponent", "'0'"}},
        {"HighlightEnvironmentNotOnOff",
         {"--highlight-environment", "yes"},
         exit_usage,
         {"--highlight-environment", "'yes'"}},
        {"DirectLightsNotOnOff", {"--direct-lights", "1"}, exit_usage, {"--direct-lights", "'1'"}},
        {"DirectLightsOfTooManyLights",
         {"--light", "0,0,1,1,1,1", "--light", "0,1,1,1,1,1", "--light", "1,0,1,1,1,1", "--light",
          "1,1,1,1,1,1", "--light", "1,1,2,1,1,1"},
         exit_usage,
         {"--direct-lights", "at most 4 --light"}},
        {"HighlightOfTooManyLights",
         {"--highlight", "1", "--light", "0,0,1,1,1,1", "--light", "0,1,1,1,1,1", "--light", "1,0,1,1,1,1",
          "--light", "1,1,1,1,1,1"},
         exit_usage,
         {"--highlight", "at most 3 --light"}},
        {"HighlightOnTheGpuReference",
         {"--shading", "reference", "--reference-backend", "gpu", "--highlight", "1"},
         exit_usage,
         {"--highlight", "--reference-backend cpu"}},
        {"LodZero", {"--lod", "0"}, exit_usage, {"--lod", "'0'"}},
        {"LodWord", {"--lod", "on"}, exit_usage, {"--lod"}},
        {"StorageBogus", {"--storage", "int8"}, exit_usage, {"--storage", "'int8'"}},
        {"StorageMissesTheDash", {"--storage", "8bit"}, exit_usage, {"--storage", "'8bit'"}},
        {"AxesBogus", {"--axes", "polar"}, exit_usage, {"--axes", "'polar'"}},
        {"AxesLongName", {"--axes", "octahedral16"}, exit_usage, {"--axes", "'octahedral16'"}},
        {"LightOfTwoNumbers", {"--light", "1,2"}, exit_usage, {"--light", "'1,2'"}},
        {"LightWithNan", {"--light", "0,0,1,nan,1,1"}, exit_usage, {"--light"}},
        {"WindowBogus", {"--window", "x"}, exit_usage, {"--window", "'x'"}},
        {"TilingZero", {"--tiling", "0,1"}, exit_usage, {"--tiling", "'0,1'"}},
        {"TilingOfOneNumber", {"--tiling", "4"}, exit_usage, {"--tiling"}},
        {"FurLengthNegative", {"--fur-length", "-1"}, exit_usage, {"--fur-length", "'-1'"}},
        {"FurLengthNan", {"--fur-length", "nan"}, exit_usage, {"--fur-length"}},
        {"ShellsNegative", {"--shells", "-1"}, exit_usage, {"--shells"}},
        {"FramesZero", {"--timings", "--frames", "0"}, exit_usage, {"--frames"}},
        {"FurMissing", {"--fur", "nowhere.exr"}, exit_error, {"nowhere.exr"}},
        {"MeshValueIsAnOption", {"--mesh", "--timings"}, exit_usage, {"--mesh", "'--timings'"}},
        {"MeshDetailZero", {"--mesh-detail", "0"}, exit_usage, {"--mesh-detail", "'0'"}},
        {"MeshDetailTooFine", {"--mesh-detail", "65"}, exit_usage, {"--mesh-detail", "'65'"}},
        // Refused before the model is read: a glTF has its own facets.
        {"MeshDetailOfAModel",
         {"--mesh", "nowhere.glb", "--mesh-detail", "2"},
         exit_usage,
         {"--mesh-detail", "nowhere.glb"}},
    };
}

TEST_F(RenderOptions, BadOptionsFailNamingTheOptionAndWriteNothing) {
    for (const BadCase& bad : bad_cases()) {
        SCOPED_TRACE(bad.name);
        if (bad.prepare) {
            bad.prepare(dir_);
            ASSERT_FALSE(HasFatalFailure());
        }
        Args args = cat({{"render", "--size", std::to_string(kWidth) + "x" + std::to_string(kHeight)},
                         bad.needs_fur ? Args{"--fur", fur()} : Args{},
                         bad.options});
        // A case with its own -o names it last.
        if (std::find(bad.options.begin(), bad.options.end(), "-o") == bad.options.end()) {
            args.insert(args.end(), {"-o", bad.output});
        }
        expect_failure(args, bad.status, bad.culprits, bad.output);
    }
}

// after the device and the fur: `pelt render --light 0,0,0,1,1,1 -o out.png` exits 1 with
// "pelt: error: directional_light: direction must be finite and non-zero, got (0.000000, 0.000000,
// 0.000000)", which does not name --light. A bad option value should exit 2 naming the option, as
// --env-up 0,0,0 does.
TEST_F(RenderOptions, LightTowardsNowhereIsAUsageError) {
    expect_failure(cat({base(), {"--light", "0,0,0,1,1,1", "-o", "out.png"}}), exit_usage, {"--light"},
                   "out.png");
}

// A failure after the frame was drawn, when the PNG is written (the output is a directory), removes the
// temporary it wrote.
TEST_F(RenderOptions, OutputOntoADirectoryLeavesNoTemporary) {
    fs::create_directory(dir_ / "taken.png");
    expect_failure(cat({base(), {"-o", "taken.png"}}), exit_error, {"taken.png"}, "taken.png");
    EXPECT_TRUE(fs::is_directory(dir_ / "taken.png"));
}

// A failed render leaves an earlier output as it was.
TEST_F(RenderOptions, FailureKeepsAnExistingOutput) {
    std::ofstream(dir_ / "out.png") << "previous";
    expect_failure(cat({base(), {"--camera", "1,2,3,1,2,3", "-o", "out.png"}}), exit_usage, {"--camera"},
                   "out.png");
    EXPECT_EQ(read_text(dir_ / "out.png"), "previous");
}

} // namespace
} // namespace pelt::test
