// pelt-viewer: the shell renderer in a window (docs/viewer.md). It renders exactly what `pelt render`
// renders, into its own half-float image, and blits that into the swapchain each frame; the mouse turns
// the camera and the lighting, keys change the shells and re-bake the fur. `--frames N --screenshot F`
// makes it a script: N frames, then the last presented image read back into a PNG.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "controls.h"
#include "presenter.h"
#include "window.h"

#include "common/arguments.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/error.h"

namespace {

using namespace pelt;

constexpr const char* usage_text =
    R"(usage: pelt-viewer [--mesh torus|sphere|plane|FILE] [--fur BAKE.exr] [--env MAP.hdr|MAP.exr]
                   [--size WxH] [--shells N] [--lod PX|off] [--fur-length L] [--tiling U,V]
                   [--camera EX,EY,EZ[,TX,TY,TZ[,FOV_DEG]]] [--frames N] [--screenshot OUT.png]
                   [--validate] [--device NAME]

Draws a mesh with shell fur, PRT-shaded, in a window (docs/viewer.md).
  --mesh M          torus (default), sphere, plane or a .gltf/.glb file
  --fur FILE        a bake file (default: bake the built-in default config on the GPU first)
  --env MAP         light with an equirectangular .hdr/.exr projected to SH (default: the built-in sky and sun
                    of `pelt render`)
  --size WxH        window size (default 1024x768)
  --shells N        shell count (default 16; 0: the skin alone); with the LOD on, the most drawn
  --lod PX|off      shell LOD: one shell per PX pixels of the fur's on-screen length, at least 4 and at
                    most --shells (default 1, as pelt render; off: always --shells)
  --fur-length L    object-space length of the outermost shell's offset (default: as pelt render, 5%
                    of the mesh's bounding radius)
  --tiling U,V      fur tiles per unit of uv (default: as pelt render, from the mesh's uv scale)
  --camera E[,T[,F]]  eye EX,EY,EZ; target TX,TY,TZ (default: the mesh's bounding-box centre); vertical
                    field of view in degrees (default 35); +z is up (default: the view of `pelt render`)
  --frames N        render N frames, then exit (default 0: until the window is closed)
  --screenshot F    after the last frame, write the presented image, read back, to F (PNG)
  --validate        enable the Vulkan validation layer (with synchronization validation); any message
                    fails (exit status 3, no screenshot written)
  --device NAME     pick the Vulkan device whose name contains NAME (default: $PELT_DEVICE, else the best)

Controls: left drag orbits the camera, the wheel zooms, right drag turns the lighting; + and - add and
remove a shell (the LOD's maximum), l turns the shell LOD off and on, [ and ] shorten and lengthen the fur; h/H more/fewer hairs, t/T thicker/thinner hairs,
c/C more/less curl (each re-bakes the fur); r resets the view and the lighting; Esc quits.
)";

using samples::UsageError;

struct Options {
    std::string mesh = "torus";
    std::string fur;
    std::string env;
    uint32_t width = 1024;
    uint32_t height = 768;
    uint32_t shells = 16;
    std::optional<float> lod = engine::kLodPixelsPerShell; // pixels per shell; empty: off
    std::optional<float> fur_length; // default: engine::default_fur_layout of the mesh, as pelt render
    std::optional<glm::vec2> tiling;
    std::vector<float> camera; // empty, or 3, 6 or 7 numbers
    uint32_t frames = 0;
    std::string screenshot;
    bool validate = false;
    std::string device;
};

uint32_t parse_count(const std::string& text, uint32_t min, uint32_t max, const std::string& what) {
    const std::optional<uint32_t> v = samples::parse_uint(text, min, max);
    if (!v) {
        throw UsageError(what + " expects an integer in [" + std::to_string(min) + ", " +
                         std::to_string(max) + "], got '" + text + "'");
    }
    return *v;
}

// Comma-separated finite numbers; their count must be one of `counts`.
std::vector<float> parse_floats(const std::string& text, const std::vector<size_t>& counts,
                                const std::string& what, const std::string& expected) {
    const std::optional<std::vector<float>> v = samples::split_floats(text);
    if (!v || std::find(counts.begin(), counts.end(), v->size()) == counts.end()) {
        throw UsageError(what + " expects " + expected + ", got '" + text + "'");
    }
    return *v;
}

// `--name VALUE` or `--name=VALUE`; nullopt after printing the usage for -h / --help.
std::optional<Options> parse_arguments(const std::vector<std::string>& args) {
    std::map<std::string, std::string> values;
    Options o;
    const std::vector<std::string> valued{"--mesh",   "--fur",        "--env",    "--size",
                                          "--shells", "--fur-length", "--tiling", "--camera",
                                          "--frames", "--screenshot", "--device", "--lod"};
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "-h" || a == "--help") {
            std::cout << usage_text;
            return std::nullopt;
        }
        if (a == "--validate") {
            o.validate = true;
            continue;
        }
        if (a.empty() || a[0] != '-') {
            throw UsageError("unexpected argument '" + a + "'");
        }
        const size_t equals = a.find('=');
        const std::string name = a.substr(0, equals);
        if (std::find(valued.begin(), valued.end(), name) == valued.end()) {
            throw UsageError("unknown option '" + a + "'");
        }
        if (equals != std::string::npos) {
            values[name] = a.substr(equals + 1);
        } else if (i + 1 < args.size() && args[i + 1].rfind("--", 0) != 0) {
            values[name] = args[++i];
        } else {
            throw UsageError(name + " needs a value");
        }
    }
    auto value = [&](const char* name) -> const std::string* {
        const auto found = values.find(name);
        return found == values.end() ? nullptr : &found->second;
    };
    if (const std::string* v = value("--mesh")) {
        if (v->empty()) {
            throw UsageError("--mesh expects torus, sphere, plane or a .gltf/.glb file, got ''");
        }
        o.mesh = *v;
    }
    if (const std::string* v = value("--fur")) {
        o.fur = *v;
    }
    if (const std::string* v = value("--env")) {
        o.env = *v;
    }
    if (const std::string* v = value("--size")) {
        const size_t x = v->find('x');
        if (x == std::string::npos) {
            throw UsageError("--size expects WxH, got '" + *v + "'");
        }
        o.width = parse_count(v->substr(0, x), 1, 16384, "--size width");
        o.height = parse_count(v->substr(x + 1), 1, 16384, "--size height");
    }
    if (const std::string* v = value("--shells")) {
        o.shells = parse_count(*v, 0, 1024, "--shells");
    }
    if (const std::string* v = value("--lod")) {
        if (*v == "off") {
            o.lod.reset();
        } else {
            o.lod = parse_floats(*v, {1}, "--lod", "pixels per shell > 0 or off")[0];
            if (!(std::isfinite(*o.lod) && *o.lod > 0.0f)) {
                throw UsageError("--lod expects pixels per shell > 0 or off, got '" + *v + "'");
            }
        }
    }
    if (const std::string* v = value("--fur-length")) {
        o.fur_length = parse_floats(*v, {1}, "--fur-length", "a number >= 0")[0];
        if (!(*o.fur_length >= 0.0f)) {
            throw UsageError("--fur-length expects a number >= 0, got '" + *v + "'");
        }
    }
    if (const std::string* v = value("--tiling")) {
        const std::vector<float> t = parse_floats(*v, {2}, "--tiling", "2 comma-separated numbers U,V");
        o.tiling = glm::vec2(t[0], t[1]);
    }
    if (const std::string* v = value("--camera")) {
        o.camera = parse_floats(*v, {3, 6, 7}, "--camera",
                                "EX,EY,EZ[,TX,TY,TZ[,FOV_DEG]] (3, 6 or 7 comma-separated numbers)");
    }
    if (const std::string* v = value("--frames")) {
        o.frames = parse_count(*v, 0, 100000000, "--frames");
    }
    if (const std::string* v = value("--screenshot")) {
        if (v->empty()) {
            throw UsageError("--screenshot expects a file name, got ''");
        }
        o.screenshot = *v;
    }
    if (const std::string* v = value("--device")) {
        o.device = *v;
    }
    return o;
}

// The camera of --camera (target defaulting to the bounds' centre, field of view to 35 degrees), or the
// default view of `pelt render`. Throws UsageError naming --camera when it is unusable.
engine::Camera initial_camera(const Options& o, glm::vec3 bounds_min, glm::vec3 bounds_max) {
    if (o.camera.empty()) {
        return engine::default_camera(bounds_min, bounds_max);
    }
    engine::Camera camera;
    camera.eye = {o.camera[0], o.camera[1], o.camera[2]};
    camera.target = o.camera.size() >= 6 ? glm::vec3(o.camera[3], o.camera[4], o.camera[5])
                                         : 0.5f * (bounds_min + bounds_max);
    if (o.camera.size() == 7) {
        camera.vertical_fov_degrees = o.camera[6];
    }
    try {
        engine::validate_camera(camera);
    } catch (const Error& e) {
        throw UsageError(std::string("--camera: ") + e.what() + " (+z is up)");
    }
    return camera;
}

void check_output_directory(const std::string& output) {
    const std::filesystem::path dir = std::filesystem::path(output).parent_path();
    if (!dir.empty() && !std::filesystem::is_directory(dir)) {
        throw Error("cannot write '" + output + "': directory '" + dir.string() + "' does not exist");
    }
}

int report_validation(const gpu::Context& ctx) {
    if (!ctx.validation_enabled()) {
        return 0;
    }
    const auto messages = ctx.validation_messages();
    for (const auto& m : messages) {
        std::cerr << "pelt-viewer: " << m << "\n";
    }
    return messages.empty() ? 0 : 3;
}

// What the GLFW callbacks gathered since the last frame; applied once per frame, so the lighting is
// rotated (and the fur re-baked) at most once per frame however many events arrived.
struct Input {
    glm::dvec2 cursor{0.0};
    bool have_cursor = false;
    glm::vec2 orbit_drag{0.0f}; // pixels, x right, y down
    glm::vec2 light_drag{0.0f};
    float wheel = 0.0f;
    int shell_steps = 0;
    bool toggle_lod = false;
    int length_steps = 0;
    int hair_count_steps = 0;
    int radius_steps = 0;
    int curl_steps = 0;
    bool reset = false;
};

void on_cursor(GLFWwindow* window, double x, double y) {
    auto& input = *static_cast<Input*>(glfwGetWindowUserPointer(window));
    const glm::dvec2 position(x, y);
    if (input.have_cursor) {
        const glm::vec2 delta(position - input.cursor);
        if (glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS) {
            input.orbit_drag += delta;
        } else if (glfwGetMouseButton(window, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS) {
            input.light_drag += delta;
        }
    }
    input.cursor = position;
    input.have_cursor = true;
}

void on_scroll(GLFWwindow* window, double, double y) {
    static_cast<Input*>(glfwGetWindowUserPointer(window))->wheel += float(y);
}

// Characters, not key codes: '+', '[' and the letters are where the keyboard layout puts them.
void on_char(GLFWwindow* window, unsigned int codepoint) {
    auto& input = *static_cast<Input*>(glfwGetWindowUserPointer(window));
    switch (codepoint) {
    case '+':
    case '=':
        ++input.shell_steps;
        break;
    case '-':
    case '_':
        --input.shell_steps;
        break;
    case 'l':
    case 'L':
        input.toggle_lod = !input.toggle_lod;
        break;
    case ']':
        ++input.length_steps;
        break;
    case '[':
        --input.length_steps;
        break;
    case 'h':
        ++input.hair_count_steps;
        break;
    case 'H':
        --input.hair_count_steps;
        break;
    case 't':
        ++input.radius_steps;
        break;
    case 'T':
        --input.radius_steps;
        break;
    case 'c':
        ++input.curl_steps;
        break;
    case 'C':
        --input.curl_steps;
        break;
    case 'r':
    case 'R':
        input.reset = true;
        break;
    default:
        break;
    }
}

void on_key(GLFWwindow* window, int key, int, int action, int) {
    if (key == GLFW_KEY_ESCAPE && action == GLFW_PRESS) {
        glfwSetWindowShouldClose(window, GLFW_TRUE);
    }
}

// The config after the hair keys: counts scaled by 1.25 per step, radii by 1.2, curl shifted by 0.01
// (not below 0). Validated like a config file (bake::parse_config), so a step past a limit is refused
// with the config's own message.
bake::BakeConfig edited_config(bake::BakeConfig config, int count_steps, int radius_steps, int curl_steps) {
    for (bake::CoatConfig& coat : config.hair.coats) {
        coat.count = uint32_t(std::lround(double(coat.count) * std::pow(1.25, count_steps)));
        for (float& r : coat.radius) {
            r *= std::pow(1.2f, float(radius_steps));
        }
        for (float& c : coat.curl) {
            c = std::max(0.0f, c + 0.01f * float(curl_steps));
        }
    }
    return bake::parse_config(bake::to_json(config));
}

uint32_t hair_count(const bake::BakeConfig& config) {
    uint32_t count = 0;
    for (const bake::CoatConfig& coat : config.hair.coats) {
        count += coat.count;
    }
    return count;
}

int run(const Options& o) {
    if (!o.screenshot.empty()) {
        check_output_directory(o.screenshot);
    }
    const bool builtin = o.mesh == "torus" || o.mesh == "sphere" || o.mesh == "plane";
    const engine::Mesh mesh = builtin ? engine::make_builtin(o.mesh) : engine::load_gltf(o.mesh);
    if (!o.camera.empty() && !mesh.positions.empty()) {
        // Refuse a bad --camera before opening anything (the bounds are MeshGpu's, computed the same way).
        glm::vec3 lo = mesh.positions[0];
        glm::vec3 hi = mesh.positions[0];
        for (const glm::vec3& p : mesh.positions) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        (void)initial_camera(o, lo, hi);
    }
    std::optional<engine::EnvironmentMap> env;
    if (!o.env.empty()) {
        env = engine::load_environment(o.env);
    }
    std::optional<bake::BakeResult> baked;
    if (!o.fur.empty()) {
        baked = bake::read_bake_file(o.fur);
    }

    viewer::Glfw glfw;
    viewer::Window window(o.width, o.height, "pelt-viewer");
    Input input;
    glfwSetWindowUserPointer(window.handle(), &input);
    glfwSetCursorPosCallback(window.handle(), &on_cursor);
    glfwSetScrollCallback(window.handle(), &on_scroll);
    glfwSetCharCallback(window.handle(), &on_char);
    glfwSetKeyCallback(window.handle(), &on_key);

    gpu::ContextOptions context_options;
    context_options.validation = o.validate;
    context_options.synchronization_validation = o.validate;
    context_options.device_filter = o.device;
    context_options.application_name = "pelt-viewer";
    context_options.instance_extensions = glfw.required_instance_extensions();
    context_options.device_extensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
    context_options.queue_family_filter = &viewer::presentation_supported;
    const std::unique_ptr<gpu::Context> ctx = gpu::Context::create(context_options);
    // Declared after the context, so destroyed before it.
    const viewer::Surface surface(ctx->instance(), window);

    bake::BakeConfig config = baked ? baked->config : bake::default_config();
    std::optional<engine::FurAsset> fur;
    auto bake_fur = [&](const bake::BakeConfig& c) {
        glfwSetWindowTitle(window.handle(), "pelt-viewer | baking...");
        bake::BakeOptions options;
        options.context = ctx.get();
        engine::FurAsset fresh(*ctx, bake::bake(c, options));
        fur.reset();
        fur.emplace(std::move(fresh));
    };
    if (baked) {
        fur.emplace(*ctx, *baked);
        baked.reset();
    } else {
        bake_fur(config);
    }
    const uint32_t bands = fur->bands();
    const engine::ShLighting base_lighting =
        env ? engine::project_environment_gpu(*ctx, *env, bands) : engine::default_lighting(bands);

    const engine::MeshGpu gpu_mesh(*ctx, mesh);
    const glm::vec3 bounds_min = gpu_mesh.bounds_min();
    const glm::vec3 bounds_max = gpu_mesh.bounds_max();
    const engine::Camera home = initial_camera(o, bounds_min, bounds_max);
    // The zoom's range: from inside the fur to far away, and always including the starting distance.
    const float radius = std::max(0.5f * glm::length(bounds_max - bounds_min), 1e-6f);
    const float home_distance = glm::length(home.eye - home.target);
    const float min_distance = std::min(0.2f * radius, 0.5f * home_distance);
    const float max_distance = std::max(50.0f * radius, 2.0f * home_distance);
    engine::Camera camera = home;
    glm::quat light_rotation(1.0f, 0.0f, 0.0f, 0.0f);

    engine::Frame frame;
    frame.lighting = base_lighting;
    // The user's shell count; with the LOD on, frame.shells is chosen from it every frame.
    uint32_t max_shells = o.shells;
    std::optional<float> lod = o.lod;
    frame.shells = max_shells;
    const engine::FurLayout layout = engine::default_fur_layout(mesh, fur->tile(), fur->height());
    frame.fur_length = o.fur_length.value_or(layout.fur_length);
    frame.tiling = o.tiling.value_or(layout.tiling);

    constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
    engine::ShellRenderer renderer(*ctx, color_format, VK_FORMAT_D32_SFLOAT);
    viewer::PresenterOptions presenter_options;
    // Testing aids (docs/viewer.md "Presenting"): the paths for surfaces without sRGB formats and for
    // swapchains that cannot be read back.
    if (const char* swapchain = std::getenv("PELT_VIEWER_SWAPCHAIN")) {
        const std::string paths = std::string(",") + swapchain + ",";
        presenter_options.force_unorm = paths.find(",unorm,") != std::string::npos;
        presenter_options.force_unreadable = paths.find(",unreadable,") != std::string::npos;
    }
    viewer::Presenter presenter(*ctx, surface.handle(), window.framebuffer_extent(), presenter_options);
    std::optional<engine::OffscreenTarget> target;
    target.emplace(*ctx, presenter.extent().width, presenter.extent().height, color_format);
    if (!o.screenshot.empty() && !presenter.readable()) {
        std::cerr << "pelt-viewer: the swapchain images cannot be read back (no TRANSFER_SRC usage); the "
                     "screenshot is the offscreen image, encoded on the host\n";
    }

    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
    auto record = [&](VkCommandBuffer cmd) {
        gpu::Image& color = target->color();
        const VkPipelineStageFlags2 tests =
            VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
        // Both attachments are cleared (old contents discarded); the colour after the previous frame's
        // blit out of it, the depth after the previous frame's depth writes.
        gpu::image_barrier(cmd, color, color.last_stage(), VK_ACCESS_2_NONE,
                           VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                           VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                           VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL);
        gpu::image_barrier(cmd, target->depth(), tests, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, tests,
                           VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                               VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                           VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL);
        engine::DrawTarget draw;
        draw.color = color.view();
        draw.depth = target->depth().view();
        draw.extent = {target->width(), target->height()};
        draw.clear = true;
        draw.clear_color = background;
        renderer.record(cmd, draw, gpu_mesh, *fur, frame);
    };

    using clock = std::chrono::steady_clock;
    std::optional<clock::time_point> last_frame;
    clock::time_point last_title = clock::now() - std::chrono::seconds(1);
    double smoothed_ms = 0.0; // exponential moving average of the time between presented frames
    uint32_t timed_frames = 0;
    bool title_stale = true;
    auto update_title = [&] {
        std::ostringstream title;
        title.setf(std::ios::fixed);
        title.precision(1);
        title << "pelt-viewer | ";
        if (timed_frames > 0) {
            title << smoothed_ms << " ms (" << 1000.0 / smoothed_ms << " fps)";
        } else {
            title << "-- ms";
        }
        title.precision(3);
        title << " | " << frame.shells << " shells";
        if (lod) {
            title << " (LOD, at most " << max_shells << ")";
        }
        title << " | fur length " << frame.fur_length << " | " << hair_count(config) << " hairs";
        glfwSetWindowTitle(window.handle(), title.str().c_str());
        last_title = clock::now();
        title_stale = false;
    };

    bool recreate = false;
    bool captured = false;
    int status = 0;
    uint32_t frame_count = 0;
    while (true) {
        glfwPollEvents();
        const bool closing = glfwWindowShouldClose(window.handle()) == GLFW_TRUE;
        if (closing && (o.screenshot.empty() || captured)) {
            break;
        }

        // Controls.
        const float turn = viewer::turn_per_pixel(presenter.extent().height);
        if (input.reset) {
            camera = home;
            light_rotation = glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
            frame.lighting = base_lighting;
        }
        if (input.orbit_drag != glm::vec2(0.0f)) {
            camera = viewer::orbit(camera, glm::vec2(-input.orbit_drag.x, input.orbit_drag.y) * turn);
        }
        if (input.wheel != 0.0f) {
            camera = viewer::dolly(camera, std::pow(0.85f, input.wheel), min_distance, max_distance);
        }
        if (input.light_drag != glm::vec2(0.0f)) {
            light_rotation =
                glm::normalize(viewer::lighting_turn(camera, input.light_drag * turn) * light_rotation);
            frame.lighting = engine::rotate_lighting(base_lighting, glm::mat3_cast(light_rotation));
        }
        if (input.shell_steps != 0) {
            max_shells = uint32_t(std::clamp(int(max_shells) + input.shell_steps, 0, 1024));
            title_stale = true;
        }
        if (input.toggle_lod) {
            lod = lod ? std::nullopt : std::optional<float>(o.lod.value_or(engine::kLodPixelsPerShell));
            title_stale = true;
        }
        if (input.length_steps != 0) {
            frame.fur_length = frame.fur_length > 0.0f || input.length_steps < 0
                                   ? frame.fur_length * std::pow(1.2f, float(input.length_steps))
                                   : 0.01f;
            title_stale = true;
        }
        if (input.hair_count_steps != 0 || input.radius_steps != 0 || input.curl_steps != 0) {
            try {
                const bake::BakeConfig next =
                    edited_config(config, input.hair_count_steps, input.radius_steps, input.curl_steps);
                presenter.wait_idle(); // the old fur may still be read by frames in flight
                bake_fur(next);
                config = next;
            } catch (const Error& e) {
                std::cerr << "pelt-viewer: re-bake refused: " << e.what() << "\n";
            }
            last_frame.reset(); // the bake's time is not a frame time
            title_stale = true;
        }
        const glm::dvec2 cursor = input.cursor;
        const bool have_cursor = input.have_cursor;
        input = Input{};
        input.cursor = cursor;
        input.have_cursor = have_cursor;

        // The swapchain follows the window.
        const VkExtent2D extent = window.framebuffer_extent();
        if (extent.width == 0 || extent.height == 0) {
            if (closing) {
                std::cerr << "pelt-viewer: the window has no area; no screenshot written\n";
                break;
            }
            glfwWaitEvents(); // minimised
            continue;
        }
        if (recreate || extent.width != presenter.extent().width ||
            extent.height != presenter.extent().height) {
            presenter.recreate(extent);
            target.emplace(*ctx, presenter.extent().width, presenter.extent().height, color_format);
            recreate = false;
            last_frame.reset();
        }

        const VkExtent2D size = presenter.extent();
        frame.view_projection =
            engine::view_projection(camera, float(size.width) / float(size.height), bounds_min, bounds_max);
        const uint32_t shells =
            lod ? engine::lod_shells(
                      engine::projected_fur_pixels(frame.view_projection, frame.model, gpu_mesh.bounds_min(),
                                                   gpu_mesh.bounds_max(), frame.fur_length, size),
                      max_shells, *lod)
                : max_shells;
        if (shells != frame.shells) {
            frame.shells = shells;
            title_stale = true;
        }
        const bool last = closing || (o.frames != 0 && frame_count + 1 == o.frames);
        viewer::Capture capture;
        const bool capturing = last && !o.screenshot.empty();
        const viewer::Presenter::FrameResult result =
            presenter.draw(record, target->color(), capturing ? &capture : nullptr);
        if (result.status == viewer::Presenter::Status::out_of_date) {
            recreate = true;
            continue;
        }
        recreate = result.suboptimal;
        ++frame_count;

        const clock::time_point now = clock::now();
        if (last_frame) {
            const double ms = std::chrono::duration<double, std::milli>(now - *last_frame).count();
            smoothed_ms = timed_frames == 0 ? ms : 0.9 * smoothed_ms + 0.1 * ms;
            ++timed_frames;
        }
        last_frame = now;
        if (title_stale || now - last_title > std::chrono::milliseconds(250)) {
            update_title();
        }

        if (capturing) {
            captured = true;
            status = report_validation(*ctx);
            if (status != 0) {
                std::cerr << "pelt-viewer: validation reported problems; no screenshot written\n";
            } else {
                engine::write_png(o.screenshot, capture.width, capture.height, capture.rgba8);
            }
        }
        if (closing || (o.frames != 0 && frame_count >= o.frames)) {
            break;
        }
    }
    presenter.wait_idle();

    std::printf("pelt-viewer: %u frames at %ux%u on %s", frame_count, presenter.extent().width,
                presenter.extent().height, ctx->device_name().c_str());
    if (timed_frames > 0) {
        std::printf(", %.1f ms per frame (smoothed, %.1f fps)", smoothed_ms, 1000.0 / smoothed_ms);
    }
    std::printf("\n");
    if (status == 0) {
        status = report_validation(*ctx);
        if (status != 0) {
            std::cerr << "pelt-viewer: validation reported problems\n";
        }
    }
    return status;
}

} // namespace

int main(int argc, char** argv) {
    const std::vector<std::string> args(argv + 1, argv + argc);
    try {
        const std::optional<Options> options = parse_arguments(args);
        if (!options) {
            return 0;
        }
        return run(*options);
    } catch (const UsageError& e) {
        std::cerr << "pelt-viewer: " << e.what() << "\n(run 'pelt-viewer --help' for usage)\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "pelt-viewer: error: " << e.what() << "\n";
        return 1;
    }
}
