// pelt-viewer: the shell renderer in a window (docs/viewer.md). It renders exactly what `pelt render`
// renders, into its own half-float image, and blits that into the swapchain each frame; the mouse turns
// the camera and the lighting, keys change the shells and re-bake the fur. `--frames N --screenshot F`
// makes it a script: N frames, then the last presented image read back into a PNG.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "controls.h"
#include "presenter.h"
#include "window.h"

#include "common/options.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/core/temporary_files.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/groom.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/model.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_lod.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/context.h"

namespace {

using namespace pelt;

constexpr const char* usage_text =
    R"(usage: pelt-viewer [--mesh torus|sphere|plane|FILE] [--fur BAKE.exr] [--groom MAP.png]
                   [--env MAP.hdr|MAP.exr] [--animation NAME|INDEX|none] [--time S] [--speed X]
                   [--time-wrap loop|clamp] [--frame-time S] [--paused] [--size WxH] [--shells N] [--lod PX|off] [--fur-length L] [--tiling U,V]
                   [--fins on|off] [--slab-march on|off] [--highlight S] [--highlight-environment on|off]
                   [--direct-lights on|off] [--direct-map on|off] [--open-edges on|off] [--far-crossings on|off] [--bends auto|one] [--camera EX,EY,EZ[,TX,TY,TZ[,FOV_DEG]]] [--frames N] [--rebake-every N]
                   [--screenshot OUT.png] [--validate] [--device NAME]

Draws a mesh with shell fur, PRT-shaded, in a window (docs/viewer.md).
  --mesh M          torus (default), sphere, plane or a .gltf/.glb file
  --fur FILE        a bake file (default: bake the built-in default config on the GPU first)
  --groom MAP       a grooming map (red: fur length, green: density, 0 .. 1), as pelt render's
  --animation A     the glTF model's animation to play: a name or an index (default: the first, when the
                    model has any; none: the rest pose), skinned on the GPU every frame
  --time S          the animation's time at the start, in seconds (default 0)
  --speed X         the playback speed, a factor of real time (default 1)
  --time-wrap W     loop (default) or clamp: what a time past the animation's end does
  --frame-time S    advance the animation by S seconds per frame instead of by the wall clock (scripts,
                    screenshots: the same frames every run)
  --paused          start paused
  --env MAP         light with an equirectangular .hdr/.exr projected to SH (default: the built-in sky and sun
                    of `pelt render`)
  --size WxH        window size (default 1024x768)
  --shells N        shell count (default 16; 0: the skin alone); with the LOD on, the most drawn
  --lod PX|off      shell LOD: one shell per PX pixels of the fur's on-screen length, at least 4 and at
                    most --shells (default 1, as pelt render; off: always --shells)
  --fur-length L    object-space length of the outermost shell's offset (default: as pelt render, 5%
                    of the mesh's bounding radius)
  --fins on|off     fins at the silhouette edges (default on, as pelt render; the f key toggles them)
  --slab-march on|off  each shell's opacity from the density along the view's path through its slab
                    (default on, as pelt render; the m key toggles it)
  --highlight S     the hair fibres' highlight at strength S (default 0: off, as pelt render; the s key
                    toggles it, at strength 1 when S is 0)
  --highlight-environment on|off  the highlight also reflects the rest of the lighting through its SH
                    (default off, as pelt render)
  --direct-lights on|off  shade the built-in sun per fragment through the fur's transfer refitted where
                    a light can arrive (default on, as pelt render; a map's light stays in its SH)
  --direct-map on|off  the direct lights read the fur's direct-light map where it has one (default
                    on, as pelt render)
  --open-edges on|off  the direct lights enter the fur through the mesh's open boundary (default on,
                    as pelt render; a closed mesh has none)
  --far-crossings on|off  the shells' back faces drawn too, the view ray's way out of the fur (default
                    off, as pelt render)
  --bends auto|one  without --fur: the fur baked at two curvatures where the mesh's spreads, blended
                    per fragment by the surface's own (default auto, as pelt render), or at its mean
                    alone (one)
  --tiling U,V      fur tiles per unit of uv (default: as pelt render, from the mesh's uv scale)
  --camera E[,T[,F]]  eye EX,EY,EZ; target TX,TY,TZ (default: the mesh's bounding-box centre); vertical
                    field of view in degrees (default 35); +z is up (default: the view of `pelt render`)
  --frames N        render N frames, then exit (default 0: until the window is closed)
  --rebake-every N  re-bake the fur (its current config, unchanged) after every N frames, as the hair keys
                    do (scripted soak runs; default 0: never)
  --screenshot F    after the last frame, write the presented image, read back, to F (PNG)
  --validate        enable the Vulkan validation layer (with synchronization validation); any message
                    fails (exit status 3, no screenshot written)
  --device NAME     pick the Vulkan device whose name contains NAME (default: $PELT_DEVICE, else the best)

Controls: left drag orbits the camera, the wheel zooms, right drag turns the lighting; + and - add and
remove a shell (the LOD's maximum), l turns the shell LOD off and on, f the fins, m the slab march, s the
highlight, [ and ]
shorten and lengthen the fur; h/H more/fewer hairs, t/T thicker/thinner hairs,
c/C more/less curl (each re-bakes the fur); r resets the view and the lighting; space pauses and resumes
the animation, . and , step it a thirtieth of a second forward and back, > and < double and halve its
speed, n plays the next animation; Esc quits.
)";

using samples::UsageError;

// --frames: a script's length; far past any test, short of overflowing the frame counter.
constexpr uint32_t max_frames = 100000000;
constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
// The s key's highlight strength when --highlight gave none: a peak as bright as what a white Lambertian
// surface facing the light reflects (engine::Highlight).
constexpr float toggled_highlight = 1.0f;
constexpr VkFormat depth_format = VK_FORMAT_D32_SFLOAT;
// As `pelt render`'s.
const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
// The zoom's range: from inside the fur (a fraction of the bounding radius) to far away, and always
// including the starting distance (these multiples of it).
constexpr float zoom_in_radii = 0.2f;
constexpr float zoom_in_start = 0.5f;
constexpr float zoom_out_radii = 50.0f;
constexpr float zoom_out_start = 2.0f;
constexpr float min_radius = 1e-6f;
constexpr float wheel_factor = 0.85f;       // the camera distance's factor per wheel notch
constexpr float length_factor = 1.2f;       // the fur length's factor per [ or ]
constexpr float regrown_length = 0.01f;     // what ] gives fur of length 0
constexpr double newest_frame_weight = 0.1; // in the title's moving average of the frame time
constexpr auto title_interval = std::chrono::milliseconds(250);
constexpr double ms_per_s = 1000.0;

struct Options {
    std::string mesh = "torus";
    std::string fur;
    std::string groom;
    std::string animation; // empty: the first; "none": the rest pose
    float time = 0.0f;
    float speed = 1.0f;
    engine::TimeWrap time_wrap = engine::TimeWrap::loop;
    std::optional<float> frame_time; // seconds per frame; empty: the wall clock
    bool paused = false;
    std::string env;
    samples::Size size{1024, 768};
    uint32_t shells = engine::Frame{}.shells;
    std::optional<float> lod = engine::kLodPixelsPerShell; // pixels per shell; empty: off
    bool fins = engine::Frame{}.fins;
    bool slab_march = engine::Frame{}.slab_march;
    float highlight = engine::Highlight{}.strength; // 0: off
    bool highlight_environment = engine::Highlight{}.environment;
    bool direct_lights = true; // the built-in sun per fragment (engine::Frame::direct_lights), as pelt render
    bool direct_map = engine::Frame{}.direct_map;       // through the fur's direct-light map, as pelt render
    bool open_edges = engine::Frame{}.open_edges;       // through the mesh's open edges, as pelt render
    bool far_crossings = engine::Frame{}.far_crossings; // the shells' back faces, as pelt render
    bool bends = true; // the default fur's bends (engine::default_bend_curvatures), as pelt render
    std::optional<float> fur_length; // default: engine::default_fur_layout of the mesh, as pelt render
    std::optional<glm::vec2> tiling;
    std::vector<float> camera; // empty, or 3, 6 or 7 numbers
    uint32_t frames = 0;
    uint32_t rebake_every = 0; // frames between scripted re-bakes; 0: none
    std::string screenshot;
    bool validate = false;
    std::string device;
};

// Nullopt after printing the usage for -h / --help.
std::optional<Options> parse_arguments(const std::vector<std::string>& args) {
    Options o;
    samples::CommandLine line("", usage_text);
    line.option("--mesh", [&o](const std::string& text) {
        if (text.empty()) {
            throw UsageError("--mesh expects torus, sphere, plane or a .gltf/.glb file, got ''");
        }
        o.mesh = text;
    });
    line.option("--fur", o.fur);
    line.option("--groom", o.groom);
    line.option("--animation", o.animation);
    line.option("--time", [&o](const std::string& text) {
        o.time = samples::parse_numbers(text, {1}, "--time", "a finite number of seconds")[0];
    });
    line.option("--speed", [&o](const std::string& text) {
        o.speed = samples::parse_numbers(text, {1}, "--speed", "a finite factor of real time")[0];
    });
    line.choice("--time-wrap", o.time_wrap, engine::time_wrap_names);
    line.option("--frame-time", [&o](const std::string& text) {
        o.frame_time = samples::parse_length(text, false, "--frame-time", "seconds per frame >= 0");
    });
    line.flag("--paused", o.paused);
    line.option("--env", o.env);
    line.size("--size", o.size);
    line.count("--shells", o.shells, 0, samples::max_shells);
    line.option("--lod", [&o](const std::string& text) {
        o.lod =
            text == "off"
                ? std::nullopt
                : std::optional(samples::parse_length(text, true, "--lod", "pixels per shell > 0 or off"));
    });
    line.option("--fur-length", [&o](const std::string& text) {
        o.fur_length = samples::parse_length(text, false, "--fur-length", "a number >= 0");
    });
    line.option("--fins", [&o](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("--fins expects on or off, got '" + text + "'");
        }
        o.fins = text == "on";
    });
    line.option("--slab-march", [&o](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("--slab-march expects on or off, got '" + text + "'");
        }
        o.slab_march = text == "on";
    });
    line.option("--highlight", [&o](const std::string& text) {
        o.highlight = samples::parse_length(text, false, "--highlight", "a finite strength >= 0 (0: off)");
    });
    line.option("--highlight-environment", [&o](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("--highlight-environment expects on or off, got '" + text + "'");
        }
        o.highlight_environment = text == "on";
    });
    line.option("--direct-lights", [&o](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("--direct-lights expects on or off, got '" + text + "'");
        }
        o.direct_lights = text == "on";
    });
    line.option("--direct-map", [&o](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("--direct-map expects on or off, got '" + text + "'");
        }
        o.direct_map = text == "on";
    });
    line.option("--open-edges", [&o](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("--open-edges expects on or off, got '" + text + "'");
        }
        o.open_edges = text == "on";
    });
    line.option("--far-crossings", [&o](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("--far-crossings expects on or off, got '" + text + "'");
        }
        o.far_crossings = text == "on";
    });
    line.option("--bends", [&o](const std::string& text) {
        if (text != "auto" && text != "one") {
            throw UsageError("--bends expects auto or one, got '" + text + "'");
        }
        o.bends = text == "auto";
    });
    line.option("--tiling", [&o](const std::string& text) {
        const std::vector<float> t =
            samples::parse_numbers(text, {2}, "--tiling", "2 comma-separated numbers U,V");
        o.tiling = glm::vec2(t[0], t[1]);
    });
    line.option("--camera", [&o](const std::string& text) {
        o.camera = samples::parse_numbers(
            text, {3, 6, 7}, "--camera", "EX,EY,EZ[,TX,TY,TZ[,FOV_DEG]] (3, 6 or 7 comma-separated numbers)");
    });
    line.count("--frames", o.frames, 0, max_frames);
    line.count("--rebake-every", o.rebake_every, 0, max_frames);
    line.option("--screenshot", [&o](const std::string& text) {
        if (text.empty()) {
            throw UsageError("--screenshot expects a file name, got ''");
        }
        o.screenshot = text;
    });
    line.flag("--validate", o.validate);
    line.option("--device", o.device);
    if (!line.parse(args)) {
        return std::nullopt;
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

int report_validation(const gpu::Context& ctx) {
    if (!ctx.validation_enabled()) {
        return samples::exit_success;
    }
    const auto messages = ctx.validation_messages();
    for (const auto& m : messages) {
        std::cerr << "pelt-viewer: " << m << "\n";
    }
    return messages.empty() ? samples::exit_success : samples::exit_validation;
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
    bool toggle_fins = false;
    bool toggle_slab_march = false;
    bool toggle_far_crossings = false;
    bool toggle_highlight = false;
    int length_steps = 0;
    int hair_count_steps = 0;
    int radius_steps = 0;
    int curl_steps = 0;
    bool reset = false;
    bool toggle_pause = false;
    int time_steps = 0;  // frames of step_seconds
    int speed_steps = 0; // doublings
    bool next_animation = false;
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
    case 'f':
    case 'F':
        input.toggle_fins = !input.toggle_fins;
        break;
    case 'm':
    case 'M':
        input.toggle_slab_march = !input.toggle_slab_march;
        break;
    case 'b':
    case 'B':
        input.toggle_far_crossings = !input.toggle_far_crossings;
        break;
    case 's':
    case 'S':
        input.toggle_highlight = !input.toggle_highlight;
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
    case ' ':
        input.toggle_pause = !input.toggle_pause;
        break;
    case '.':
        ++input.time_steps;
        break;
    case ',':
        --input.time_steps;
        break;
    case '>':
        ++input.speed_steps;
        break;
    case '<':
        --input.speed_steps;
        break;
    case 'n':
    case 'N':
        input.next_animation = true;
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

// The hair keys' steps: big enough to see at once, small enough to stay near the baked look.
constexpr double hair_count_factor = 1.25;
constexpr float hair_radius_factor = 1.2f;
constexpr float hair_curl_step = 0.01f;

// The config after the hair keys: counts scaled by hair_count_factor per step, radii by
// hair_radius_factor, curl shifted by hair_curl_step (not below 0). Validated like a config file
// (bake::parse_config), so a step past a limit is refused with the config's own message.
bake::BakeConfig edited_config(bake::BakeConfig config, int count_steps, int radius_steps, int curl_steps) {
    for (bake::CoatConfig& coat : config.hair.coats) {
        coat.count = uint32_t(std::lround(double(coat.count) * std::pow(hair_count_factor, count_steps)));
        for (float& r : coat.radius) {
            r *= std::pow(hair_radius_factor, float(radius_steps));
        }
        for (float& c : coat.curl) {
            c = std::max(0.0f, c + hair_curl_step * float(curl_steps));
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

// A step of the . and , keys: one frame at 30 frames per second.
constexpr float step_seconds = 1.0f / 30.0f;

// What is read from disk and checked before a window opens.
struct Inputs {
    engine::Mesh mesh; // the rest pose
    std::optional<engine::Model> model;
    std::vector<glm::mat4> rest_palette;
    std::optional<uint32_t> animation; // what plays; empty: the rest pose
    std::optional<engine::EnvironmentMap> env;
    std::optional<bake::BakeResult> baked;
};

Inputs load_inputs(const Options& o) {
    if (!o.screenshot.empty()) {
        samples::check_output_directory(o.screenshot);
    }
    Inputs in;
    const bool builtin = o.mesh == "torus" || o.mesh == "sphere" || o.mesh == "plane";
    if (builtin) {
        if (!o.animation.empty() && o.animation != "none") {
            throw UsageError("--animation needs a glTF model; the built-in '" + o.mesh + "' has none");
        }
        in.mesh = engine::make_builtin(o.mesh);
    } else {
        in.model = engine::load_model(o.mesh);
        for (const std::string& warning : in.model->warnings) {
            std::cerr << "pelt-viewer: warning: " << warning << "\n";
        }
        in.rest_palette = engine::joint_palette(*in.model, engine::rest_pose(*in.model));
        in.mesh = engine::skin_cpu(in.model->mesh, in.rest_palette);
        if (o.animation != "none" && (in.model->animated() || !o.animation.empty())) {
            try {
                in.animation = engine::find_animation(*in.model, o.animation.empty() ? "0" : o.animation);
            } catch (const Error& e) {
                throw UsageError("--animation: '" + o.mesh + "': " + e.what());
            }
        }
    }
    if (!o.groom.empty()) {
        const engine::GroomMap groom = engine::load_groom_map(o.groom);
        engine::apply_groom(in.mesh, groom);
        if (in.model) {
            engine::apply_groom(in.model->mesh, groom);
        }
    }
    if (!o.camera.empty() && !in.mesh.positions.empty()) {
        // Refuse a bad --camera before opening anything (the bounds are MeshGpu's, computed the same way).
        const engine::Bounds bounds = engine::mesh_bounds(in.mesh);
        (void)initial_camera(o, bounds.min, bounds.max);
    }
    if (!o.env.empty()) {
        in.env = engine::load_environment(o.env);
    }
    if (!o.fur.empty()) {
        in.baked = bake::read_bake_file(o.fur);
    }
    return in;
}

std::unique_ptr<gpu::Context> create_context(const Options& o, const viewer::Glfw& glfw) {
    gpu::ContextOptions options;
    options.validation = o.validate;
    options.synchronization_validation = o.validate;
    options.device_filter = o.device;
    options.application_name = "pelt-viewer";
    options.instance_extensions = glfw.required_instance_extensions();
    options.device_extensions = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
    options.queue_family_filter = &viewer::presentation_supported;
    return gpu::Context::create(options);
}

// Testing aids (docs/viewer.md "Presenting"): the paths for surfaces without sRGB formats and for
// swapchains that cannot be read back.
viewer::PresenterOptions presenter_options() {
    viewer::PresenterOptions options;
    if (const char* swapchain = std::getenv("PELT_VIEWER_SWAPCHAIN")) {
        const std::string paths = std::string(",") + swapchain + ",";
        options.force_unorm = paths.find(",unorm,") != std::string::npos;
        options.force_unreadable = paths.find(",unreadable,") != std::string::npos;
    }
    return options;
}

struct ZoomRange {
    float min_distance = 0.0f;
    float max_distance = 0.0f;
};

ZoomRange zoom_range(const engine::Camera& home, const engine::MeshGpu& mesh) {
    const float radius = std::max(0.5f * glm::length(mesh.bounds_max() - mesh.bounds_min()), min_radius);
    const float home_distance = glm::length(home.eye - home.target);
    return {std::min(zoom_in_radii * radius, zoom_in_start * home_distance),
            std::max(zoom_out_radii * radius, zoom_out_start * home_distance)};
}

// The curvatures of the default fur's bends on `mesh` (engine::default_fur_bends' rule) for `config` drawn
// `fur_length` long, or as long as the default layout makes it.
// `curvatures`: engine::fur_vertex_curvatures(mesh), computed once for this and the mesh's surface stream.
std::vector<float> default_bends(const engine::Mesh& mesh, const bake::BakeConfig& config,
                                 std::optional<float> fur_length, std::span<const float> curvatures) {
    const float length =
        fur_length ? *fur_length
                   : engine::default_fur_layout(mesh, config.volume.tile, config.volume.height).fur_length;
    return engine::default_bend_curvatures(mesh, length, curvatures);
}

// The window, the device and everything drawn, and the loop that turns input into frames.
class Viewer {
public:
    Viewer(const Options& o, Inputs inputs);
    Viewer(const Viewer&) = delete;
    Viewer& operator=(const Viewer&) = delete;

    // Until the window closes or --frames are drawn; the exit status.
    int run();

private:
    using clock = std::chrono::steady_clock;
    enum class WindowState { ready, minimised, gone };

    engine::FurAsset bake_fur(const bake::BakeConfig& config);
    engine::FurAsset first_fur(const std::optional<bake::BakeResult>& baked);
    void install_callbacks();
    void set_up_frame();
    // The highlight's and the direct lights turned with the lighting (light_rotation_).
    void turn_highlight_lights();
    void apply_view_controls();
    void apply_fur_controls();
    // Whether --rebake-every asks for a re-bake before the next frame (once per frame count).
    bool rebake_due();
    // Returns the memory a re-bake freed to the system, where the C library keeps it.
    static void release_freed_memory();
    void clear_input();
    WindowState follow_window(bool closing);
    void choose_shells();
    // The animation's clock: the keys, then the time since the last frame (or --frame-time) times the speed.
    void apply_animation_controls();
    void record(VkCommandBuffer cmd);
    // Draws and presents a frame (and captures it when `capturing`); false when the swapchain was out of
    // date and nothing was drawn.
    bool present(bool capturing);
    void time_frame();
    void update_title();
    void print_summary() const;

    const Options& o_;
    engine::Mesh mesh_; // the rest pose
    std::optional<engine::Model> model_;
    std::vector<glm::mat4> rest_palette_;
    std::optional<uint32_t> animation_;
    float time_ = 0.0f;
    float speed_ = 1.0f;
    bool paused_ = false;
    std::optional<clock::time_point> last_tick_;
    std::optional<uint32_t> skinned_animation_; // what the geometry stream holds
    float skinned_time_ = 0.0f;
    std::optional<engine::EnvironmentMap> env_;
    viewer::Glfw glfw_;
    viewer::Window window_;
    Input input_;
    std::unique_ptr<gpu::Context> ctx_;
    // Declared after the context, so destroyed before it.
    viewer::Surface surface_;
    bake::BakeConfig config_;
    // The rest pose's vertex curvature at the fur's scale (engine::fur_vertex_curvatures), once: what the
    // default fur's bends are chosen from and the mesh's surface stream holds.
    std::vector<float> curvatures_;
    // The curvatures of the fur's bends (engine::default_bend_curvatures; a given bake's own): every re-bake
    // bakes config_ once per bend (docs/rendering.md "Bends").
    std::vector<float> bends_;
    std::optional<engine::FurAsset> fur_;
    engine::ShLighting base_lighting_;
    // The lights the highlight reflects before the lighting is turned (engine::highlight_lights of the
    // sources the SH lighting projects).
    std::vector<engine::DirectionalSource> base_highlight_lights_;
    // The lights shaded per fragment before the lighting is turned: the built-in sun (none with a map).
    std::vector<engine::DirectionalSource> base_direct_lights_;
    engine::MeshGpu gpu_mesh_; // the bind mesh, skinned every frame, while an animation plays
    std::optional<engine::Skinner> skinner_;
    engine::Camera home_;
    ZoomRange zoom_;
    engine::Camera camera_;
    glm::quat light_rotation_{1.0f, 0.0f, 0.0f, 0.0f};
    engine::Frame frame_;
    // The user's shell count; with the LOD on, frame_.shells is chosen from it every frame.
    uint32_t max_shells_;
    std::optional<float> lod_;
    engine::ShellRenderer renderer_;
    viewer::Presenter presenter_;
    std::optional<engine::OffscreenTarget> target_;

    std::optional<clock::time_point> last_frame_;
    clock::time_point last_title_ = clock::now() - title_interval;
    double smoothed_ms_ = 0.0; // exponential moving average of the time between presented frames
    uint32_t timed_frames_ = 0;
    bool title_stale_ = true;
    bool recreate_ = false;
    bool captured_ = false;
    int status_ = samples::exit_success;
    uint32_t frame_count_ = 0;
    uint32_t rebakes_ = 0;        // re-bakes that replaced the fur (keys and --rebake-every)
    uint32_t last_rebake_at_ = 0; // frame_count_ at the last scripted re-bake
};

Viewer::Viewer(const Options& o, Inputs inputs)
    : o_(o), mesh_(std::move(inputs.mesh)), model_(std::move(inputs.model)),
      rest_palette_(std::move(inputs.rest_palette)), animation_(inputs.animation), time_(o.time),
      speed_(o.speed), paused_(o.paused), env_(std::move(inputs.env)),
      window_(o.size.width, o.size.height, "pelt-viewer"), ctx_(create_context(o, glfw_)),
      surface_(ctx_->instance(), window_),
      config_(inputs.baked ? inputs.baked->config : engine::default_fur_config(mesh_, o.fur_length)),
      curvatures_(engine::fur_vertex_curvatures(mesh_)),
      bends_(inputs.baked || !o.bends ? std::vector<float>{config_.transfer.curvature}
                                      : default_bends(mesh_, config_, o.fur_length, curvatures_)),
      fur_(first_fur(inputs.baked)),
      base_lighting_(env_ ? engine::project_environment_gpu(*ctx_, *env_, fur_->bands())
                          : engine::default_lighting(fur_->bands())),
      base_highlight_lights_(engine::highlight_lights(
          env_ ? engine::ReferenceLighting{{}, *env_, glm::mat3(1.0f)} : engine::default_reference_lighting(),
          fur_->bands(), env_ ? ctx_.get() : nullptr)),
      base_direct_lights_(o.direct_lights && !env_
                              ? std::vector<engine::DirectionalSource>{engine::default_sun()}
                              : std::vector<engine::DirectionalSource>{}),
      gpu_mesh_(*ctx_, animation_ ? model_->mesh : mesh_, rest_palette_, curvatures_),
      home_(initial_camera(o, gpu_mesh_.bounds_min(), gpu_mesh_.bounds_max())),
      zoom_(zoom_range(home_, gpu_mesh_)), camera_(home_), max_shells_(o.shells), lod_(o.lod),
      renderer_(*ctx_, color_format, depth_format),
      presenter_(*ctx_, surface_.handle(), window_.framebuffer_extent(), presenter_options()) {
    inputs.baked.reset();
    if (animation_) {
        skinner_.emplace(*ctx_);
    }
    install_callbacks();
    set_up_frame();
    target_.emplace(*ctx_, presenter_.extent().width, presenter_.extent().height, color_format);
    if (!o_.screenshot.empty() && !presenter_.readable()) {
        std::cerr << "pelt-viewer: the swapchain images cannot be read back (no TRANSFER_SRC usage); the "
                     "screenshot is the offscreen image, encoded on the host\n";
    }
}

engine::FurAsset Viewer::bake_fur(const bake::BakeConfig& config) {
    glfwSetWindowTitle(window_.handle(), "pelt-viewer | baking...");
    bake::BakeOptions options;
    options.context = ctx_.get();
    std::vector<bake::BakeResult> bends;
    for (const float k : bends_) {
        bake::BakeConfig bent = config;
        bent.transfer.curvature = k;
        bends.push_back(bake::bake(bent, options));
    }
    return engine::FurAsset(*ctx_, bends);
}

engine::FurAsset Viewer::first_fur(const std::optional<bake::BakeResult>& baked) {
    return baked ? engine::FurAsset(*ctx_, *baked) : bake_fur(config_);
}

void Viewer::install_callbacks() {
    glfwSetWindowUserPointer(window_.handle(), &input_);
    glfwSetCursorPosCallback(window_.handle(), &on_cursor);
    glfwSetScrollCallback(window_.handle(), &on_scroll);
    glfwSetCharCallback(window_.handle(), &on_char);
    glfwSetKeyCallback(window_.handle(), &on_key);
}

void Viewer::set_up_frame() {
    frame_.lighting = base_lighting_;
    frame_.albedo = engine::albedo_for(mesh_);
    frame_.shells = max_shells_;
    const engine::FurLayout layout = engine::default_fur_layout(mesh_, fur_->tile(), fur_->height());
    frame_.fur_length = o_.fur_length.value_or(layout.fur_length);
    frame_.tiling = o_.tiling.value_or(layout.tiling);
    frame_.fins = o_.fins;
    frame_.slab_march = o_.slab_march;
    frame_.highlight.strength = o_.highlight;
    frame_.highlight.environment = o_.highlight_environment;
    frame_.highlight.lights = base_highlight_lights_;
    frame_.direct_lights = base_direct_lights_;
    frame_.direct_map = o_.direct_map;
    frame_.open_edges = o_.open_edges;
    frame_.far_crossings = o_.far_crossings;
}

void Viewer::turn_highlight_lights() {
    const glm::mat3 turn = glm::mat3_cast(light_rotation_);
    for (size_t i = 0; i < base_highlight_lights_.size(); ++i) {
        frame_.highlight.lights[i].direction = turn * base_highlight_lights_[i].direction;
    }
    for (size_t i = 0; i < base_direct_lights_.size(); ++i) {
        frame_.direct_lights[i].direction = turn * base_direct_lights_[i].direction;
    }
}

void Viewer::apply_view_controls() {
    const float turn = viewer::turn_per_pixel(presenter_.extent().height);
    if (input_.reset) {
        camera_ = home_;
        light_rotation_ = glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
        frame_.lighting = base_lighting_;
        turn_highlight_lights();
    }
    if (input_.orbit_drag != glm::vec2(0.0f)) {
        camera_ = viewer::orbit(camera_, glm::vec2(-input_.orbit_drag.x, input_.orbit_drag.y) * turn);
    }
    if (input_.wheel != 0.0f) {
        camera_ = viewer::dolly(camera_, std::pow(wheel_factor, input_.wheel), zoom_.min_distance,
                                zoom_.max_distance);
    }
    if (input_.light_drag != glm::vec2(0.0f)) {
        light_rotation_ =
            glm::normalize(viewer::lighting_turn(camera_, input_.light_drag * turn) * light_rotation_);
        frame_.lighting = engine::rotate_lighting(base_lighting_, glm::mat3_cast(light_rotation_));
        turn_highlight_lights();
    }
}

void Viewer::apply_fur_controls() {
    if (input_.shell_steps != 0) {
        max_shells_ =
            uint32_t(std::clamp(int(max_shells_) + input_.shell_steps, 0, int(samples::max_shells)));
        title_stale_ = true;
    }
    if (input_.toggle_lod) {
        lod_ = lod_ ? std::nullopt : std::optional<float>(o_.lod.value_or(engine::kLodPixelsPerShell));
        title_stale_ = true;
    }
    if (input_.toggle_fins) {
        frame_.fins = !frame_.fins;
        title_stale_ = true;
    }
    if (input_.toggle_slab_march) {
        frame_.slab_march = !frame_.slab_march;
        title_stale_ = true;
    }
    if (input_.toggle_far_crossings) {
        frame_.far_crossings = !frame_.far_crossings;
        title_stale_ = true;
    }
    if (input_.toggle_highlight) {
        frame_.highlight.strength = frame_.highlight.strength > 0.0f
                                        ? 0.0f
                                        : (o_.highlight > 0.0f ? o_.highlight : toggled_highlight);
        title_stale_ = true;
    }
    if (input_.length_steps != 0) {
        frame_.fur_length = frame_.fur_length > 0.0f || input_.length_steps < 0
                                ? frame_.fur_length * std::pow(length_factor, float(input_.length_steps))
                                : regrown_length;
        title_stale_ = true;
    }
    const bool hair_keys = input_.hair_count_steps != 0 || input_.radius_steps != 0 || input_.curl_steps != 0;
    if (hair_keys || rebake_due()) {
        try {
            const bake::BakeConfig next = hair_keys ? edited_config(config_, input_.hair_count_steps,
                                                                    input_.radius_steps, input_.curl_steps)
                                                    : config_;
            presenter_.wait_idle(); // the old fur may still be read by frames in flight
            engine::FurAsset fresh = bake_fur(next);
            fur_.reset();
            fur_.emplace(std::move(fresh));
            config_ = next;
            ++rebakes_;
        } catch (const Error& e) {
            std::cerr << "pelt-viewer: re-bake refused: " << e.what() << "\n";
        }
        release_freed_memory();
        last_frame_.reset(); // the bake's time is not a frame time
        title_stale_ = true;
    }
}

// A bake's transient arrays (the transfer's samples, the direct-light map's floats: about 160 MiB above the
// viewer's resting level for the default fur) are freed by now, whether the re-bake replaced the fur or was
// refused; glibc's allocator keeps the pages of those it placed on its heaps resident, and which re-bake
// raises that high-water mark is up to chance (docs/reliability.md "Soak"). Hand them back, so that the
// viewer rests at what it holds.
void Viewer::release_freed_memory() {
#if defined(__GLIBC__)
    malloc_trim(0);
#endif
}

bool Viewer::rebake_due() {
    if (o_.rebake_every == 0 || frame_count_ == 0 || frame_count_ % o_.rebake_every != 0 ||
        frame_count_ == last_rebake_at_) {
        return false;
    }
    last_rebake_at_ = frame_count_;
    return true;
}

// The events are consumed; the cursor is where it is.
void Viewer::clear_input() {
    const glm::dvec2 cursor = input_.cursor;
    const bool have_cursor = input_.have_cursor;
    input_ = Input{};
    input_.cursor = cursor;
    input_.have_cursor = have_cursor;
}

// The swapchain follows the window's framebuffer.
Viewer::WindowState Viewer::follow_window(bool closing) {
    const VkExtent2D extent = window_.framebuffer_extent();
    if (extent.width == 0 || extent.height == 0) {
        if (closing) {
            std::cerr << "pelt-viewer: the window has no area; no screenshot written\n";
            return WindowState::gone;
        }
        glfwWaitEvents(); // minimised
        return WindowState::minimised;
    }
    if (recreate_ || extent.width != presenter_.extent().width ||
        extent.height != presenter_.extent().height) {
        presenter_.recreate(extent);
        target_.emplace(*ctx_, presenter_.extent().width, presenter_.extent().height, color_format);
        recreate_ = false;
        last_frame_.reset();
    }
    return WindowState::ready;
}

void Viewer::choose_shells() {
    const VkExtent2D size = presenter_.extent();
    frame_.view_projection = engine::view_projection(camera_, float(size.width) / float(size.height),
                                                     gpu_mesh_.bounds_min(), gpu_mesh_.bounds_max());
    const uint32_t shells =
        lod_ ? engine::lod_shells(engine::projected_fur_pixels(frame_.view_projection, frame_.model,
                                                               gpu_mesh_.bounds_min(), gpu_mesh_.bounds_max(),
                                                               frame_.fur_length, size),
                                  max_shells_, *lod_)
             : max_shells_;
    if (shells != frame_.shells) {
        frame_.shells = shells;
        title_stale_ = true;
    }
}

void Viewer::apply_animation_controls() {
    const clock::time_point now = clock::now();
    const float elapsed = last_tick_ ? std::chrono::duration<float>(now - *last_tick_).count() : 0.0f;
    last_tick_ = now;
    if (!animation_) {
        return;
    }
    if (input_.toggle_pause || input_.time_steps != 0 || input_.speed_steps != 0 || input_.next_animation) {
        title_stale_ = true;
    }
    paused_ = paused_ != input_.toggle_pause;
    speed_ *= std::pow(2.0f, float(input_.speed_steps));
    if (input_.next_animation) {
        animation_ = (*animation_ + 1) % uint32_t(model_->animations.size());
        time_ = model_->animations[*animation_].start;
    }
    time_ += step_seconds * float(input_.time_steps);
    if (!paused_) {
        time_ += speed_ * o_.frame_time.value_or(elapsed);
    }
    // The clock stays inside the cycle (or at its ends), so that the title shows the time that is drawn.
    time_ = engine::wrap_time(model_->animations[*animation_], time_, o_.time_wrap);
}

void Viewer::record(VkCommandBuffer cmd) {
    // Skinned when the pose changed: a paused animation costs no skinning pass (the geometry stream keeps
    // the last pose for every frame in flight).
    if (animation_ && (skinned_animation_ != animation_ || skinned_time_ != time_)) {
        engine::Pose pose = engine::rest_pose(*model_);
        engine::apply_animation(model_->animations[*animation_], time_, o_.time_wrap, pose);
        skinner_->record(cmd, gpu_mesh_, engine::joint_palette(*model_, pose));
        skinned_animation_ = animation_;
        skinned_time_ = time_;
    }
    gpu::Image& color = target_->color();
    const VkPipelineStageFlags2 tests =
        VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
    // Both attachments are cleared (old contents discarded); the colour after the previous frame's
    // blit out of it, the depth after the previous frame's depth writes.
    gpu::pipeline_barrier(
        cmd, gpu::image_barrier(
                 color, color.last_stage(), VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                 VK_ACCESS_2_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                 VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL));
    gpu::pipeline_barrier(cmd, gpu::image_barrier(target_->depth(), tests,
                                                  VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT, tests,
                                                  VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                                                      VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                                                  VK_IMAGE_LAYOUT_UNDEFINED,
                                                  VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL));
    engine::DrawTarget draw;
    draw.color = color.view();
    draw.depth = target_->depth().view();
    draw.extent = {target_->width(), target_->height()};
    draw.clear = true;
    draw.clear_color = background;
    renderer_.record(cmd, draw, gpu_mesh_, *fur_, frame_);
}

bool Viewer::present(bool capturing) {
    viewer::Capture capture;
    const viewer::Presenter::FrameResult result = presenter_.draw(
        [this](VkCommandBuffer cmd) { record(cmd); }, target_->color(), capturing ? &capture : nullptr);
    if (result.status == viewer::Presenter::Status::out_of_date) {
        recreate_ = true;
        return false;
    }
    recreate_ = result.suboptimal;
    ++frame_count_;
    time_frame();
    if (capturing) {
        captured_ = true;
        status_ = report_validation(*ctx_);
        if (status_ != samples::exit_success) {
            std::cerr << "pelt-viewer: validation reported problems; no screenshot written\n";
        } else {
            engine::write_png(o_.screenshot, capture.width, capture.height, capture.rgba8);
        }
    }
    return true;
}

void Viewer::time_frame() {
    const clock::time_point now = clock::now();
    if (last_frame_) {
        const double ms = std::chrono::duration<double, std::milli>(now - *last_frame_).count();
        smoothed_ms_ =
            timed_frames_ == 0 ? ms : (1.0 - newest_frame_weight) * smoothed_ms_ + newest_frame_weight * ms;
        ++timed_frames_;
    }
    last_frame_ = now;
    if (title_stale_ || now - last_title_ > title_interval) {
        update_title();
    }
}

void Viewer::update_title() {
    std::ostringstream title;
    title.setf(std::ios::fixed);
    title.precision(1);
    title << "pelt-viewer | ";
    if (timed_frames_ > 0) {
        title << smoothed_ms_ << " ms (" << ms_per_s / smoothed_ms_ << " fps)";
    } else {
        title << "-- ms";
    }
    title.precision(3);
    title << " | " << frame_.shells << " shells";
    if (lod_) {
        title << " (LOD, at most " << max_shells_ << ")";
    }
    title << (frame_.fins ? " | fins" : "");
    title << (frame_.slab_march ? " | slab march" : "");
    title << (frame_.far_crossings ? " | far crossings" : "");
    if (frame_.highlight.strength > 0.0f) {
        title << " | highlight " << frame_.highlight.strength;
    }
    title << " | fur length " << frame_.fur_length << " | " << hair_count(config_) << " hairs";
    if (animation_) {
        const engine::Animation& a = model_->animations[*animation_];
        title.precision(2);
        title << " | " << a.name << " " << time_ << " / " << a.end << " s x" << speed_
              << (paused_ ? " (paused)" : "");
    }
    glfwSetWindowTitle(window_.handle(), title.str().c_str());
    last_title_ = clock::now();
    title_stale_ = false;
}

void Viewer::print_summary() const {
    std::printf("pelt-viewer: %u frames at %ux%u on %s", frame_count_, presenter_.extent().width,
                presenter_.extent().height, ctx_->device_name().c_str());
    if (rebakes_ > 0) {
        std::printf(", %u re-bake%s", rebakes_, rebakes_ == 1 ? "" : "s");
    }
    if (timed_frames_ > 0) {
        std::printf(", %.1f ms per frame (smoothed, %.1f fps)", smoothed_ms_, ms_per_s / smoothed_ms_);
    }
    std::printf("\n");
}

int Viewer::run() {
    while (true) {
        glfwPollEvents();
        const bool closing = glfwWindowShouldClose(window_.handle()) == GLFW_TRUE;
        if (closing && (o_.screenshot.empty() || captured_)) {
            break;
        }
        apply_view_controls();
        apply_fur_controls();
        apply_animation_controls();
        clear_input();
        const WindowState state = follow_window(closing);
        if (state == WindowState::gone) {
            break;
        }
        if (state == WindowState::minimised) {
            continue;
        }
        choose_shells();
        const bool last = closing || (o_.frames != 0 && frame_count_ + 1 == o_.frames);
        if (!present(last && !o_.screenshot.empty())) {
            continue;
        }
        if (closing || (o_.frames != 0 && frame_count_ >= o_.frames)) {
            break;
        }
    }
    presenter_.wait_idle();
    print_summary();
    if (status_ == samples::exit_success) {
        status_ = report_validation(*ctx_);
        if (status_ != samples::exit_success) {
            std::cerr << "pelt-viewer: validation reported problems\n";
        }
    }
    return status_;
}

} // namespace

int main(int argc, char** argv) {
    // A signal mid-write removes the screenshot's temporary file (docs/reliability.md "Outputs").
    pelt::install_temporary_file_cleanup();
    const std::vector<std::string> args(argv + 1, argv + argc);
    try {
        const std::optional<Options> options = parse_arguments(args);
        if (!options) {
            return samples::exit_success;
        }
        Viewer viewer(*options, load_inputs(*options));
        return viewer.run();
    } catch (const UsageError& e) {
        std::cerr << "pelt-viewer: " << e.what() << "\n(run 'pelt-viewer --help' for usage)\n";
        return samples::exit_usage;
    } catch (const std::exception& e) {
        std::cerr << "pelt-viewer: error: " << e.what() << "\n";
        return samples::exit_error;
    }
}
