// End-to-end tests of pelt-viewer: the real binary (PELT_VIEWER) runs as a child process under xvfb-run
// (a virtual X server), renders a few frames with validation on and writes the presented swapchain image;
// the test renders the same view headless in-process and compares the two images with the tolerance of
// filament's renderdiff (at most 0.1% of the pixels over 5/255). Bad arguments must fail cleanly.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_lod.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"
#include "support/character_model.h"
#include "support/child_process.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Args = std::vector<std::string>;
using pelt::test::Outcome;
using pelt::test::read_text;
using pelt::test::run_child;

constexpr int exit_usage = 2;
constexpr uint32_t width = 320;
constexpr uint32_t height = 240;

bool contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

// The executable `name` on PATH, if any.
std::optional<fs::path> find_on_path(const std::string& name) {
    const char* path = std::getenv("PATH");
    std::string dirs = path ? path : "";
    size_t start = 0;
    while (start <= dirs.size()) {
        const size_t end = std::min(dirs.find(':', start), dirs.size());
        const fs::path candidate = fs::path(dirs.substr(start, end - start)) / name;
        if (end > start && ::access(candidate.c_str(), X_OK) == 0) {
            return candidate;
        }
        start = end + 1;
    }
    return std::nullopt;
}

struct Image8 {
    int width = 0;
    int height = 0;
    int channels = 0;
    std::vector<uint8_t> pixels;
};

Image8 read_png(const fs::path& path) {
    Image8 image;
    auto input = OIIO::ImageInput::open(path.string());
    if (!input) {
        ADD_FAILURE() << "cannot read " << path << ": " << OIIO::geterror();
        return image;
    }
    const OIIO::ImageSpec& spec = input->spec();
    image.pixels.resize(size_t(spec.width) * spec.height * spec.nchannels);
    if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, image.pixels.data())) {
        ADD_FAILURE() << "cannot read " << path << ": " << input->geterror();
        return {};
    }
    image.width = spec.width;
    image.height = spec.height;
    image.channels = spec.nchannels;
    return image;
}

// One Vulkan context with validation, one default bake written to a file, and the headless reference of
// the view the viewer shows first, for the whole suite.
class Viewer : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        suite_dir_ = fs::temp_directory_path() /
                     ("pelt-viewer-test-" + std::to_string(::getpid()) + "-" + std::to_string(stamp));
        fs::create_directories(suite_dir_);
        pelt::gpu::ContextOptions options;
        options.validation = true;
        options.synchronization_validation = true;
        options.application_name = "pelt-viewer-tests";
        ctx_ = pelt::gpu::Context::create(options);
        pelt::bake::BakeOptions bake_options;
        bake_options.context = ctx_.get();
        pelt::bake::write_bake_file(fur_file(), pelt::bake::bake(pelt::bake::default_config(), bake_options));
    }

    static void TearDownTestSuite() {
        ctx_.reset();
        std::error_code ec;
        fs::remove_all(suite_dir_, ec);
    }

    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = info->name();
        for (char& c : name) {
            c = std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
        }
        dir_ = suite_dir_ / name;
        fs::create_directories(dir_);
    }

    void TearDown() override {
        for (const std::string& m : ctx_->validation_messages()) {
            ADD_FAILURE() << "in-process " << m;
        }
    }

    static fs::path fur_file() { return suite_dir_ / "fur.exr"; }

    // The first frame of `pelt-viewer --fur fur.exr --size 320x240` rendered headless, as `pelt render`
    // does: same mesh, fur, lighting (the sun per fragment), camera, shell LOD, tiling and background;
    // encoded to sRGB on the host.
    static std::vector<std::byte> reference() {
        const pelt::engine::FurAsset fur = pelt::engine::FurAsset::load(*ctx_, fur_file());
        const pelt::engine::Mesh torus = pelt::engine::make_builtin("torus");
        const pelt::engine::MeshGpu mesh(*ctx_, torus);
        pelt::engine::Frame frame;
        frame.lighting = pelt::engine::default_lighting(fur.bands());
        frame.direct_lights = {pelt::engine::default_sun()}; // the built-in sun per fragment, both defaults
        frame.shells = 16;
        const pelt::engine::FurLayout layout =
            pelt::engine::default_fur_layout(torus, fur.tile(), fur.height());
        frame.fur_length = layout.fur_length;
        frame.tiling = layout.tiling;
        frame.view_projection =
            pelt::engine::view_projection(pelt::engine::default_camera(mesh.bounds_min(), mesh.bounds_max()),
                                          float(width) / float(height), mesh.bounds_min(), mesh.bounds_max());
        // The viewer's default shell LOD (at most --shells 16; 8 shells at this size).
        frame.shells = pelt::engine::lod_shells(
            pelt::engine::projected_fur_pixels(frame.view_projection, frame.model, mesh.bounds_min(),
                                               mesh.bounds_max(), frame.fur_length, {width, height}),
            16);
        constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
        pelt::engine::ShellRenderer renderer(*ctx_, color_format, VK_FORMAT_D32_SFLOAT);
        pelt::engine::OffscreenTarget target(*ctx_, width, height, color_format);
        const std::vector<std::byte> texels = pelt::engine::render_to_image(
            *ctx_, renderer, target, mesh, fur, frame, glm::vec4(0.02f, 0.02f, 0.025f, 1.0f));
        return pelt::engine::encode_srgb8(texels, width, height);
    }

    // Runs `program args` in dir_ with `extra_env` added to the environment, stdin from /dev/null, stdout
    // and stderr each to its own file; a child that runs past the deadline is killed and fails the test.
    Outcome run(const fs::path& program, const Args& args, const Args& extra_env = {}) {
        const std::string out_path = (dir_ / "stdout.txt").string();
        const std::string err_path = (dir_ / "stderr.txt").string();
        const std::string cwd = dir_.string();
        Args strings{program.string()};
        strings.insert(strings.end(), args.begin(), args.end());
        Args env_strings;
        for (char** e = environ; *e; ++e) {
            env_strings.emplace_back(*e);
        }
        env_strings.insert(env_strings.end(), extra_env.begin(), extra_env.end());
        return run_child(std::move(strings), std::move(env_strings), cwd, out_path, err_path,
                         std::chrono::seconds(180));
    }

    // pelt-viewer under xvfb-run (a declared dependency: its absence fails, it does not skip).
    Outcome run_windowed(const Args& args, const Args& extra_env = {}) {
        const std::optional<fs::path> xvfb_run = find_on_path("xvfb-run");
        if (!xvfb_run) {
            ADD_FAILURE()
                << "xvfb-run is not on PATH: install the Debian package xvfb (scripts/install-deps.sh)";
            return {};
        }
        Args all{"-a", "-s", "-screen 0 1280x1024x24", PELT_VIEWER};
        all.insert(all.end(), args.begin(), args.end());
        return run(*xvfb_run, all, extra_env);
    }

    // pelt-viewer windowed with `common` then `extra`, its last frame written to dir_ / `name`: it must exit
    // 0 without a validation message.
    Outcome run_screenshot(const Args& common, const Args& extra, const std::string& name) {
        Args args = common;
        args.insert(args.end(), extra.begin(), extra.end());
        args.insert(args.end(), {"--screenshot", name});
        const Outcome run = run_windowed(args);
        EXPECT_EQ(run.status, 0) << "stderr:\n" << run.err;
        EXPECT_FALSE(contains(run.err, "validation")) << run.err;
        return run;
    }

    // The screenshot against the headless reference: at most 0.1% of the pixels may differ by more than
    // 5/255 in any channel.
    void expect_matches_reference(const fs::path& screenshot) {
        const Image8 shot = read_png(screenshot);
        ASSERT_EQ(shot.width, int(width));
        ASSERT_EQ(shot.height, int(height));
        ASSERT_EQ(shot.channels, 4);
        const std::vector<std::byte> expected = reference();
        ASSERT_EQ(expected.size(), shot.pixels.size());

        const size_t pixels = size_t(width) * height;
        size_t failing = 0;
        int max_diff = 0;
        size_t fur_pixels = 0; // pixels of the reference that are not background
        for (size_t p = 0; p < pixels; ++p) {
            int pixel_diff = 0;
            for (size_t c = 0; c < 4; ++c) {
                const int e = int(std::to_integer<uint8_t>(expected[4 * p + c]));
                pixel_diff = std::max(pixel_diff, std::abs(int(shot.pixels[4 * p + c]) - e));
            }
            max_diff = std::max(max_diff, pixel_diff);
            failing += pixel_diff > 5 ? 1 : 0;
            const int red = int(std::to_integer<uint8_t>(expected[4 * p]));
            fur_pixels += std::abs(red - int(std::to_integer<uint8_t>(expected[0]))) > 10 ? 1 : 0;
        }
        RecordProperty("max_abs_diff", max_diff);
        RecordProperty("failing_pixels", int(failing));
        std::cout << "[ viewer   ] " << screenshot.filename() << " vs headless: max abs diff " << max_diff
                  << "/255, " << failing << " of " << pixels << " pixels over 5/255\n";
        EXPECT_LE(double(failing), 0.001 * double(pixels))
            << failing << " pixels differ by more than 5/255 (max " << max_diff << ")";
        // The view holds the torus: a blank (background-only) reference would make the comparison vacuous.
        EXPECT_GT(fur_pixels, pixels / 10);
    }

    static inline std::unique_ptr<pelt::gpu::Context> ctx_;
    static inline fs::path suite_dir_;
    fs::path dir_;
};

// The scripted form: three validated frames, then the presented swapchain image read back as a PNG.
TEST_F(Viewer, ScreenshotMatchesHeadlessRender) {
    const Outcome run = run_windowed({"--validate", "--size", "320x240", "--frames", "3", "--screenshot",
                                      "T.png", "--fur", fur_file().string()});
    ASSERT_EQ(run.status, 0) << "stderr:\n" << run.err;
    EXPECT_FALSE(contains(run.err, "validation")) << run.err;
    EXPECT_TRUE(contains(run.out, "3 frames at 320x240")) << run.out;
    expect_matches_reference(dir_ / "T.png");
}

// The path for surfaces without an sRGB format: the blit encodes into an sRGB image copied bit for bit into
// a UNORM swapchain image; the picture must not change.
TEST_F(Viewer, UnormSwapchainMatchesHeadlessRender) {
    const Outcome run = run_windowed({"--validate", "--size", "320x240", "--frames", "2", "--screenshot",
                                      "U.png", "--fur", fur_file().string()},
                                     {"PELT_VIEWER_SWAPCHAIN=unorm"});
    ASSERT_EQ(run.status, 0) << "stderr:\n" << run.err;
    EXPECT_TRUE(contains(run.err, "UNORM")) << "the UNORM path was not taken; stderr:\n" << run.err;
    EXPECT_FALSE(contains(run.err, "validation")) << run.err;
    expect_matches_reference(dir_ / "U.png");
}

// A swapchain without TRANSFER_SRC usage: the screenshot falls back to the offscreen image, encoded on the
// host, and says so; the picture is the same.
TEST_F(Viewer, UnreadableSwapchainFallsBackToTheOffscreenImage) {
    const Outcome run = run_windowed({"--validate", "--size", "320x240", "--frames", "2", "--screenshot",
                                      "O.png", "--fur", fur_file().string()},
                                     {"PELT_VIEWER_SWAPCHAIN=unreadable"});
    ASSERT_EQ(run.status, 0) << "stderr:\n" << run.err;
    EXPECT_TRUE(contains(run.err, "the screenshot is the offscreen image")) << run.err;
    EXPECT_FALSE(contains(run.err, "validation")) << run.err;
    expect_matches_reference(dir_ / "O.png");
}

// --highlight (docs/rendering.md "Highlights"): validated frames with the highlight on add light to the
// headless picture and take none (the highlight is added to the fibres' radiance), at the rims.
TEST_F(Viewer, HighlightAddsLight) {
    const Args common = {"--validate", "--size", "320x240", "--frames", "2", "--fur", fur_file().string()};
    run_screenshot(common, {}, "plain.png");
    run_screenshot(common, {"--highlight", "3"}, "lit.png");
    const Image8 plain = read_png(dir_ / "plain.png");
    const Image8 lit = read_png(dir_ / "lit.png");
    ASSERT_EQ(plain.pixels.size(), lit.pixels.size());
    size_t brighter = 0;
    for (size_t i = 0; i < lit.pixels.size(); i += 4) {
        for (size_t c = 0; c < 3; ++c) {
            ASSERT_GE(int(lit.pixels[i + c]), int(plain.pixels[i + c])) << "byte " << i + c;
        }
        brighter += lit.pixels[i] > plain.pixels[i] ? 1 : 0;
    }
    EXPECT_GT(brighter, size_t(50)) << "the highlight must show at the rims";
}

// Bad arguments fail before any window opens: exit 2, a message naming the option, nothing written.
TEST_F(Viewer, BadArgumentsNameTheOption) {
    const std::vector<std::pair<Args, std::string>> cases = {
        {{"--size", "0x10"}, "--size"},
        {{"--size", "big"}, "--size"},
        {{"--shells", "many"}, "--shells"},
        {{"--camera", "1,2"}, "--camera"},
        {{"--camera", "0,0,5"}, "--camera"}, // looking straight down +z: up is parallel to the view
        {{"--tiling", "32"}, "--tiling"},
        {{"--frames"}, "--frames"},
        {{"--frobnicate"}, "--frobnicate"},
        {{"--mesh", "--validate"}, "--mesh"},
        {{"--fins", "maybe"}, "--fins"},
        {{"--slab-march", "maybe"}, "--slab-march"},
        {{"--highlight", "-0.5"}, "--highlight"},
        {{"--highlight-environment", "yes"}, "--highlight-environment"},
        {{"--direct-lights", "sometimes"}, "--direct-lights"},
    };
    for (const auto& [args, culprit] : cases) {
        Args all = args;
        all.insert(all.end(), {"--screenshot", "bad.png"});
        const Outcome run = this->run(PELT_VIEWER, all);
        EXPECT_EQ(run.status, exit_usage) << args[0] << "; stderr:\n" << run.err;
        EXPECT_TRUE(contains(run.err, culprit)) << "stderr does not name '" << culprit << "':\n" << run.err;
        EXPECT_FALSE(fs::exists(dir_ / "bad.png"));
    }
    const Outcome help = run(PELT_VIEWER, {"--help"});
    EXPECT_EQ(help.status, 0);
    EXPECT_TRUE(contains(help.out, "usage: pelt-viewer")) << help.out;
}

// Playback: two frames of a quarter second each from 0.25 s draw the pose at 0.75 s, the same image as
// that time paused; time 0 is another pose. Validated.
TEST_F(Viewer, AnimationAdvancesByTheFrameTime) {
    pelt::test::write_character(dir_ / "tube.glb");
    const Args common{"--validate", "--size",   "160x120",     "--fur", fur_file().string(),
                      "--mesh",     "tube.glb", "--animation", "Bend"};
    const auto shot = [&](const Args& extra, const std::string& name) {
        run_screenshot(common, extra, name);
        return read_png(dir_ / name);
    };
    const Image8 played = shot({"--time", "0.25", "--frame-time", "0.25", "--frames", "2"}, "played.png");
    const Image8 paused = shot({"--time", "0.75", "--paused", "--frames", "1"}, "paused.png");
    const Image8 start = shot({"--time", "0", "--paused", "--frames", "1"}, "start.png");
    EXPECT_EQ(played.pixels, paused.pixels);
    EXPECT_NE(played.pixels, start.pixels);
    const Outcome bad = run(PELT_VIEWER, {"--mesh", "torus", "--animation", "Walk"});
    EXPECT_EQ(bad.status, exit_usage) << bad.err;
    EXPECT_TRUE(contains(bad.err, "--animation needs a glTF model")) << bad.err;
}

// --rebake-every: the fur is baked again from its own config after every N frames (a re-bake before
// frames 3 and 5 of 6), on the same context; the bake is deterministic, so the last frame is the image of
// a run without re-bakes. Validated, the animated character playing.
TEST_F(Viewer, RebakeEveryRebakesTheSameFur) {
    pelt::test::write_character(dir_ / "tube.glb");
    const Args common{"--validate", "--size",   "160x120",      "--fur", fur_file().string(),
                      "--mesh",     "tube.glb", "--frame-time", "0.1",   "--frames",
                      "6"};
    const auto shot = [&](const Args& extra, const std::string& name) {
        return run_screenshot(common, extra, name).out;
    };
    const std::string rebaked = shot({"--rebake-every", "2"}, "rebaked.png");
    EXPECT_TRUE(contains(rebaked, "6 frames at 160x120")) << rebaked;
    EXPECT_TRUE(contains(rebaked, "2 re-bakes")) << rebaked;
    const std::string plain = shot({}, "plain.png");
    EXPECT_FALSE(contains(plain, "re-bake")) << plain;
    const Image8 a = read_png(dir_ / "rebaked.png");
    const Image8 b = read_png(dir_ / "plain.png");
    ASSERT_EQ(a.pixels.size(), b.pixels.size());
    size_t differing = 0;
    for (size_t i = 0; i < a.pixels.size(); i += 4) {
        for (size_t c = 0; c < 4; ++c) {
            if (std::abs(int(a.pixels[i + c]) - int(b.pixels[i + c])) > 5) {
                ++differing;
                break;
            }
        }
    }
    EXPECT_LE(double(differing), 0.001 * double(a.pixels.size() / 4)) << differing << " pixels over 5/255";
    for (const std::string bad : {"often", "-1"}) {
        const Outcome refused = run(PELT_VIEWER, {"--rebake-every", bad});
        EXPECT_EQ(refused.status, exit_usage) << refused.err;
        EXPECT_TRUE(contains(refused.err, "--rebake-every")) << refused.err;
    }
}

} // namespace
