// `pelt render`: a furry mesh drawn headless into a PNG or EXR, PRT-shaded with the shell renderer or as
// the CPU reference (docs/rendering.md, docs/accuracy.md "Reference renderer").
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/cache.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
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
#include "pelt/engine/reference_gpu.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_lod.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/pass_counters.h"
#include "pelt/gpu/timestamps.h"

namespace pelt::cli {
namespace {

using samples::UsageError;

// --shading: the shell renderer's shadings, or the CPU ground truth.
enum class Shading { prt, fill, floor, reference };
constexpr EnumNames<Shading, 4> shading_names{{{Shading::prt, "prt"},
                                               {Shading::fill, "fill"},
                                               {Shading::floor, "floor"},
                                               {Shading::reference, "reference"}}};

constexpr uint32_t max_frames = 10000;
constexpr uint32_t max_reference_directions = 1u << 20;
// Half-float colour: linear for EXR, encoded to sRGB on the host for PNG (8-bit linear would band in the
// dark fur).
constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
constexpr VkFormat depth_format = VK_FORMAT_D32_SFLOAT;
// Opaque, the reference renderer's (engine::ReferenceScene::background).
const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
// A forward this much shorter than its length is taken as parallel to --env-up.
constexpr float parallel_tolerance = 1e-6f;
constexpr float tiny_length = 1e-30f;

struct RenderCommand {
    std::string mesh = "torus";
    // A built-in mesh's subdivisions times this (engine::make_builtin's detail; docs/meshes.md).
    uint32_t mesh_detail = 1;
    std::string animation; // empty: the rest pose
    float time = 0.0f;
    engine::TimeWrap time_wrap = engine::TimeWrap::loop;
    // Bake files, one per bend (at most engine::fur_max_bends); empty: the default fur.
    std::vector<std::string> fur;
    std::string groom; // a grooming map, empty: none
    std::string env;
    std::vector<float> env_up{0.0f, 0.0f, 1.0f};
    std::vector<float> env_forward{1.0f, 0.0f, 0.0f};
    engine::Window window = engine::Window::none;
    std::vector<std::vector<float>> lights; // X,Y,Z,R,G,B each
    std::vector<float> camera;              // empty, or EX,EY,EZ[,TX,TY,TZ[,FOV]]
    samples::Size size{1024, 768};
    uint32_t shells = engine::Frame{}.shells;
    std::optional<float> lod = engine::kLodPixelsPerShell; // pixels per shell; empty: off
    std::optional<float> fur_length;
    std::optional<glm::vec2> tiling;
    engine::StorageOptions storage;
    Shading shading = Shading::prt;
    uint32_t reference_directions = engine::ReferenceOptions{}.directions;
    // Where the reference integrates the light (docs/accuracy.md "The light integral on the GPU").
    bake::Backend reference_backend = bake::Backend::cpu;
    float reference_light_step = engine::ReferenceOptions{}.light_step; // voxels
    engine::ShellEvaluation evaluation = engine::Frame{}.evaluation;
    engine::ShellOpacity opacity = engine::Frame{}.opacity;
    bool fins = engine::Frame{}.fins;
    bool parallax = engine::Frame{}.parallax;
    bool slab_march = engine::Frame{}.slab_march;
    // The default fur's bends (engine::default_fur_bends; docs/rendering.md "Bends"); false: one bend.
    bool bends = true;
    float highlight = engine::Highlight{}.strength; // 0: off
    float highlight_exponent = engine::Highlight{}.exponent;
    bool highlight_environment = engine::Highlight{}.environment;
    // The directional lights (--light, or the built-in sun) shaded per fragment
    // (engine::Frame::direct_lights).
    bool direct_lights = true;
    // They read the fur's direct-light map where it has one (engine::Frame::direct_map).
    bool direct_map = engine::Frame{}.direct_map;
    // They enter the fur through the mesh's open edges (engine::Frame::open_edges).
    bool open_edges = engine::Frame{}.open_edges;
    bool far_crossings = engine::Frame{}.far_crossings;
    uint32_t frames = 5;
    std::string output;
    std::string device;
    bool timings = false;
    bool validate = false;
    bool no_cache = false;
};

void add_scene_options(samples::CommandLine& line, RenderCommand& c) {
    line.option("--mesh", c.mesh);
    line.count("--mesh-detail", c.mesh_detail, 1, engine::max_builtin_detail);
    line.option("--animation", c.animation);
    line.option("--time", [&c](const std::string& text) {
        c.time = samples::parse_numbers(text, {1}, "--time", "a finite number of seconds")[0];
    });
    line.choice("--time-wrap", c.time_wrap, engine::time_wrap_names);
    line.list("--fur", [&c](const std::string& text) {
        if (c.fur.size() == engine::fur_max_bends) {
            throw UsageError("render: --fur is given at most " + std::to_string(engine::fur_max_bends) +
                             " times (one bake file per bend), got '" + text + "' after " +
                             std::to_string(c.fur.size()));
        }
        c.fur.push_back(text);
    });
    line.option("--env", c.env);
    line.option("--env-up", [&c](const std::string& text) {
        c.env_up = samples::parse_numbers(text, {3}, "--env-up", "X,Y,Z (3 comma-separated numbers)");
    });
    line.option("--env-forward", [&c](const std::string& text) {
        c.env_forward =
            samples::parse_numbers(text, {3}, "--env-forward", "X,Y,Z (3 comma-separated numbers)");
    });
    line.choice("--window", c.window, engine::window_names);
    line.list("--light", [&c](const std::string& text) {
        const std::vector<float> l =
            samples::parse_numbers(text, {6}, "--light", "X,Y,Z,R,G,B (6 comma-separated numbers)");
        const float length = glm::length(glm::vec3(l[0], l[1], l[2]));
        if (!(length > 0.0f) || !std::isfinite(length)) {
            throw UsageError("--light expects a finite non-zero direction X,Y,Z, got '" + text + "'");
        }
        c.lights.push_back(l);
    });
    line.option("--camera", [&c](const std::string& text) {
        c.camera = samples::parse_numbers(text, {3, 6, 7}, "--camera", "EX,EY,EZ[,TX,TY,TZ[,FOV_DEGREES]]");
    });
}

void add_fur_options(samples::CommandLine& line, RenderCommand& c) {
    line.option("--groom", c.groom);
    line.count("--shells", c.shells, 0, samples::max_shells);
    line.option("--lod", [&c](const std::string& text) {
        c.lod =
            text == "off"
                ? std::nullopt
                : std::optional(samples::parse_length(text, true, "--lod", "pixels per shell > 0 or off"));
    });
    line.option("--fur-length", [&c](const std::string& text) {
        c.fur_length = samples::parse_length(text, false, "--fur-length", "a finite length >= 0");
    });
    line.option("--tiling", [&c](const std::string& text) {
        const std::vector<float> t = samples::parse_numbers(text, {2}, "--tiling", "two finite numbers > 0");
        if (!(t[0] > 0.0f && t[1] > 0.0f)) {
            throw UsageError("--tiling expects two finite numbers > 0, got '" + text + "'");
        }
        c.tiling = glm::vec2(t[0], t[1]);
    });
    line.choice("--storage", c.storage.precision, engine::precision_names);
    line.choice("--axes", c.storage.axes, engine::axis_encoding_names);
}

void add_output_options(samples::CommandLine& line, RenderCommand& c) {
    line.size("--size", c.size);
    line.choice("--shading", c.shading, shading_names);
    line.count("--reference-directions", c.reference_directions, 1, max_reference_directions);
    line.choice("--reference-backend", c.reference_backend, bake::backend_names);
    line.option("--reference-light-step", [&c](const std::string& text) {
        c.reference_light_step =
            samples::parse_length(text, true, "--reference-light-step", "voxels in (0, 8]");
        if (c.reference_light_step > 8.0f) {
            throw UsageError("render: --reference-light-step expects voxels in (0, 8], got '" + text + "'");
        }
    });
    line.choice("--evaluation", c.evaluation, engine::shell_evaluation_names);
    line.choice("--opacity", c.opacity, engine::shell_opacity_names);
    line.option("--fins", [&c](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("render: --fins expects on or off, got '" + text + "'");
        }
        c.fins = text == "on";
    });
    line.option("--parallax", [&c](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("render: --parallax expects on or off, got '" + text + "'");
        }
        c.parallax = text == "on";
    });
    line.option("--slab-march", [&c](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("render: --slab-march expects on or off, got '" + text + "'");
        }
        c.slab_march = text == "on";
    });
    line.option("--bends", [&c](const std::string& text) {
        if (text != "auto" && text != "one") {
            throw UsageError("render: --bends expects auto or one, got '" + text + "'");
        }
        c.bends = text == "auto";
    });
    line.option("--highlight", [&c](const std::string& text) {
        c.highlight = samples::parse_length(text, false, "--highlight", "a finite strength >= 0 (0: off)");
    });
    line.option("--highlight-environment", [&c](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("render: --highlight-environment expects on or off, got '" + text + "'");
        }
        c.highlight_environment = text == "on";
    });
    line.option("--direct-lights", [&c](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("render: --direct-lights expects on or off, got '" + text + "'");
        }
        c.direct_lights = text == "on";
    });
    line.option("--direct-map", [&c](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("render: --direct-map expects on or off, got '" + text + "'");
        }
        c.direct_map = text == "on";
    });
    line.option("--open-edges", [&c](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("render: --open-edges expects on or off, got '" + text + "'");
        }
        c.open_edges = text == "on";
    });
    line.option("--far-crossings", [&c](const std::string& text) {
        if (text != "on" && text != "off") {
            throw UsageError("render: --far-crossings expects on or off, got '" + text + "'");
        }
        c.far_crossings = text == "on";
    });
    line.option("--highlight-exponent", [&c](const std::string& text) {
        c.highlight_exponent =
            samples::parse_length(text, true, "--highlight-exponent", "a finite exponent > 0");
    });
    line.count("--frames", c.frames, 1, max_frames);
    line.option("--device", c.device);
    line.option("-o,--output", c.output);
    line.flag("--timings", c.timings);
    line.flag("--validate", c.validate);
    line.flag("--no-cache", c.no_cache);
}

std::optional<RenderCommand> parse_render(const std::vector<std::string>& args) {
    RenderCommand c;
    samples::CommandLine line("render", usage_text);
    add_scene_options(line, c);
    add_fur_options(line, c);
    add_output_options(line, c);
    if (!line.parse(args)) {
        return std::nullopt;
    }
    if (c.output.empty()) {
        throw UsageError("render: missing -o OUT.png|OUT.exr");
    }
    const std::string extension = std::filesystem::path(c.output).extension().string();
    if (extension != ".png" && extension != ".exr") {
        throw UsageError("render: -o expects a .png or .exr file, got '" + c.output + "'");
    }
    return c;
}

// The rotation taking the environment map's frame (+x: azimuth 0, +z: zenith) to --env-forward and
// --env-up: up normalised, forward made orthogonal to it (Gram-Schmidt).
glm::mat3 environment_rotation(const RenderCommand& c) {
    const glm::vec3 up_in(c.env_up[0], c.env_up[1], c.env_up[2]);
    const glm::vec3 forward_in(c.env_forward[0], c.env_forward[1], c.env_forward[2]);
    const float up_length = glm::length(up_in);
    if (!(up_length > 0.0f) || !std::isfinite(up_length)) {
        throw UsageError("render: --env-up must be a finite non-zero vector");
    }
    const glm::vec3 up = up_in / up_length;
    const glm::vec3 side = forward_in - glm::dot(forward_in, up) * up;
    const float side_length = glm::length(side);
    if (!(side_length > parallel_tolerance * std::max(glm::length(forward_in), tiny_length)) ||
        !std::isfinite(side_length)) {
        throw UsageError("render: --env-forward must be finite, non-zero and not parallel to --env-up");
    }
    const glm::vec3 forward = side / side_length;
    return glm::mat3(forward, glm::cross(up, forward), up);
}

// --camera over the built-in view of the mesh's box: the eye, the target, the field of view.
engine::Camera render_camera(const RenderCommand& c, glm::vec3 bounds_min, glm::vec3 bounds_max) {
    engine::Camera camera = engine::default_camera(bounds_min, bounds_max);
    if (c.camera.empty()) {
        return camera;
    }
    const std::vector<float>& v = c.camera;
    camera.eye = {v[0], v[1], v[2]};
    if (v.size() >= 6) {
        camera.target = {v[3], v[4], v[5]};
    }
    if (v.size() == 7) {
        camera.vertical_fov_degrees = v[6];
    }
    try {
        engine::validate_camera(camera);
    } catch (const Error& e) {
        throw UsageError(std::string("render: --camera: ") + e.what());
    }
    return camera;
}

// Everything of the scene that can be checked before any device work: the mesh, its box, the camera, the
// environment and its turn.
struct Scene {
    engine::Mesh mesh; // the rest pose: the fur's layout and the camera's box
    // With --animation: the bind mesh and the pose's joint palette, skinned on the GPU.
    std::optional<engine::Mesh> bind_mesh;
    std::vector<glm::mat4> rest_palette;
    std::vector<glm::mat4> palette;
    glm::vec3 bounds_min{0.0f};
    glm::vec3 bounds_max{0.0f};
    engine::Camera camera;
    std::optional<engine::EnvironmentMap> environment;
    glm::mat3 env_rotation{1.0f};
};

Scene load_scene(const RenderCommand& c) {
    Scene s;
    s.env_rotation = environment_rotation(c);
    samples::check_output_directory(c.output);
    const bool builtin = c.mesh == "torus" || c.mesh == "sphere" || c.mesh == "plane";
    if (builtin) {
        if (!c.animation.empty()) {
            throw UsageError("render: --animation needs a glTF model; the built-in '" + c.mesh +
                             "' has none");
        }
        s.mesh = engine::make_builtin(c.mesh, c.mesh_detail);
    } else {
        if (c.mesh_detail != 1) {
            throw UsageError("render: --mesh-detail subdivides a built-in mesh (torus, sphere, plane); '" +
                             c.mesh + "' has its own facets");
        }
        engine::Model model = engine::load_model(c.mesh);
        for (const std::string& warning : model.warnings) {
            std::cerr << "pelt: warning: " << warning << "\n";
        }
        engine::Pose pose = engine::rest_pose(model);
        s.rest_palette = engine::joint_palette(model, pose);
        s.mesh = engine::skin_cpu(model.mesh, s.rest_palette);
        if (!c.animation.empty()) {
            uint32_t index = 0;
            try {
                index = engine::find_animation(model, c.animation);
            } catch (const Error& e) {
                throw UsageError("render: --animation: '" + c.mesh + "': " + e.what());
            }
            engine::apply_animation(model.animations[index], c.time, c.time_wrap, pose);
            s.palette = engine::joint_palette(model, pose);
            s.bind_mesh = std::move(model.mesh);
        }
    }
    const engine::Bounds bounds = engine::mesh_bounds(s.mesh);
    s.bounds_min = bounds.min;
    s.bounds_max = bounds.max;
    if (!c.groom.empty()) {
        const engine::GroomMap groom = engine::load_groom_map(c.groom);
        engine::apply_groom(s.mesh, groom);
        if (s.bind_mesh) {
            engine::apply_groom(*s.bind_mesh, groom);
        }
    }
    s.camera = render_camera(c, s.bounds_min, s.bounds_max);
    if (!c.env.empty()) {
        s.environment = engine::load_environment(c.env);
    }
    // The highlight reflects the --light list and the sky's dominant light (docs/rendering.md "Highlights").
    if (c.highlight > 0.0f && c.lights.size() + 1 > engine::highlight_max_lights) {
        throw UsageError(
            "render: --highlight reflects at most " + std::to_string(engine::highlight_max_lights - 1) +
            " --light lights (and the sky's dominant light), got " + std::to_string(c.lights.size()));
    }
    // The direct lights are the --light list (docs/rendering.md "Direct lights").
    if (c.direct_lights && c.shading != Shading::reference && c.lights.size() > engine::direct_max_lights) {
        throw UsageError("render: --direct-lights on shades at most " +
                         std::to_string(engine::direct_max_lights) + " --light lights per fragment, got " +
                         std::to_string(c.lights.size()) +
                         " (--direct-lights off puts them all in the SH lighting)");
    }
    if (c.shading == Shading::reference && c.highlight > 0.0f && c.reference_backend == bake::Backend::gpu) {
        throw UsageError(
            "render: --highlight needs --reference-backend cpu: the GPU's light integral does not "
            "integrate the fibres' highlight");
    }
    if (c.shading == Shading::reference) {
        if (c.window != engine::Window::none) {
            throw UsageError("render: --window applies to SH lighting; --shading reference has none");
        }
        if (!c.groom.empty()) {
            throw UsageError("render: --groom applies to the shell renderer; --shading reference draws the "
                             "ungroomed fur");
        }
        try {
            (void)engine::reference_surface(c.mesh);
        } catch (const Error& e) {
            throw UsageError("render: --shading reference: " + std::string(e.what()));
        }
    }
    return s;
}

// The default config's bake for `pelt render` without --fur, through the bake cache unless it is off or
// unusable: a render never fails for its cache. `cache_state` becomes "hit" or "miss" when it was used.
std::optional<bake::BakeCache> open_default_cache(bool use_cache) {
    std::optional<bake::BakeCache> cache;
    if (!use_cache) {
        return cache;
    }
    if (const auto dir = bake::default_cache_directory()) {
        try {
            cache.emplace(*dir);
        } catch (const Error& e) {
            std::cerr << "pelt: note: render: " << e.what() << "; baking the default fur uncached\n";
        }
    } else {
        std::cerr << "pelt: note: render: no bake cache (PELT_CACHE_DIR, XDG_CACHE_HOME and HOME are "
                     "unset); baking the default fur uncached\n";
    }
    return cache;
}

// `config` (engine::default_fur_config of the mesh: the default bent to its curvature, docs/bake.md
// "Curvature"), baked or from the cache.
bake::BakeResult default_fur(const gpu::Context& ctx, const bake::BakeConfig& config, bool use_cache,
                             std::string& cache_state) {
    std::optional<bake::BakeCache> cache = open_default_cache(use_cache);
    const std::string key = bake::bake_key(config, bake::Backend::gpu);
    if (cache) {
        bake::BakeResult cached;
        const bake::CacheLookup found = cache->load(key, cached);
        if (found.state == bake::CacheLookup::State::hit) {
            cache_state = "hit";
            return cached;
        }
        if (found.state == bake::CacheLookup::State::corrupt) {
            std::cerr << "pelt: warning: " << found.problem << "; rebuilding it\n";
        }
    }
    bake::BakeOptions options;
    options.context = &ctx;
    ProgressBar bar;
    options.progress = [&bar](const char* stage, double fraction) { bar.update(stage, fraction); };
    bake::BakeResult result = bake::bake(config, options);
    bar.finish();
    if (cache) {
        cache_state = "miss";
        try {
            cache->store(key, result);
        } catch (const Error& e) {
            std::cerr << "pelt: note: render: bake cache: " << e.what() << "\n";
        }
    }
    return result;
}

void write_image(const std::string& output, uint32_t width, uint32_t height,
                 const std::vector<std::byte>& texels) {
    if (std::filesystem::path(output).extension() == ".exr") {
        engine::write_exr(output, width, height, texels);
    } else {
        engine::write_png(output, width, height, engine::encode_srgb8(texels, width, height));
    }
}

double ms_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The PRT path's sources unprojected: the map or the built-in sky, turned, plus the --light list; or the
// built-in sun and sky, turned together.
engine::ReferenceLighting reference_lighting(const RenderCommand& c, const Scene& s) {
    engine::ReferenceLighting lighting;
    if (s.environment || !c.lights.empty()) {
        lighting.environment = s.environment ? *s.environment : engine::builtin_sky();
        lighting.environment_rotation = s.env_rotation;
        for (const std::vector<float>& l : c.lights) {
            lighting.lights.push_back({{l[0], l[1], l[2]}, {l[3], l[4], l[5]}});
        }
        return lighting;
    }
    lighting = engine::default_reference_lighting();
    lighting.environment_rotation = s.env_rotation;
    for (engine::DirectionalSource& light : lighting.lights) {
        light.direction = s.env_rotation * light.direction;
    }
    return lighting;
}

// The reference renderer on the CPU (docs/accuracy.md "Reference renderer") with the PRT path's defaults:
// the same camera, layout, albedo and background.
int render_reference(const gpu::Context* ctx, const RenderCommand& c, const Scene& s,
                     const bake::BakeResult& bake, const std::string& fur_cache) {
    const uint32_t width = c.size.width;
    const uint32_t height = c.size.height;
    engine::ReferenceScene scene;
    scene.surface = engine::reference_surface(c.mesh);
    const engine::FurLayout layout =
        engine::default_fur_layout(s.mesh, bake.config.volume.tile, bake.config.volume.height);
    scene.fur_length = c.fur_length.value_or(layout.fur_length);
    scene.tiling = c.tiling.value_or(layout.tiling);
    scene.albedo = engine::Frame{}.albedo;
    scene.view_projection =
        engine::view_projection(s.camera, float(width) / float(height), s.bounds_min, s.bounds_max);
    scene.lighting = reference_lighting(c, s);
    scene.highlight_strength = c.highlight;
    scene.highlight_exponent = c.highlight_exponent;
    engine::ReferenceOptions options;
    options.directions = c.reference_directions;
    options.light_step = c.reference_light_step;
    ProgressBar bar;
    options.progress = [&bar](double fraction) { bar.update("reference", fraction); };
    const auto start = std::chrono::steady_clock::now();
    const engine::ReferenceImage image =
        c.reference_backend == bake::Backend::gpu
            ? engine::render_reference_gpu(*ctx, scene, bake, width, height, options)
            : engine::render_reference(scene, bake, width, height, options);
    const double ms = ms_since(start);
    bar.finish();
    const int validation_status = report_validation(ctx);
    if (validation_status != samples::exit_success) {
        std::cerr << "pelt: render: validation reported problems; no output written\n";
        return validation_status;
    }
    write_image(c.output, width, height, engine::to_rgba16f(image));
    if (c.timings) {
        nlohmann::json j;
        j["device"] = c.reference_backend == bake::Backend::gpu ? ctx->device_name() : cpu_device_name();
        j["backend"] = enum_to_name(bake::backend_names, c.reference_backend);
        j["frame_ms"] = ms;
        j["size"] = {width, height};
        j["shading"] = "reference";
        j["directions"] = c.reference_directions;
        j["light_step"] = c.reference_light_step;
        if (!fur_cache.empty()) {
            j["cache"] = fur_cache;
        }
        std::cout << j.dump() << "\n";
    }
    return samples::exit_success;
}

// The sky (the map or the built-in one) turned by --env-up/--env-forward, plus the lights: the --light
// list, or the built-in sun when neither lights nor a map are given; then --window. With --direct-lights
// on, the lights reach the fur per fragment (engine::Frame::direct_lights takes them out of this again):
// --window then applies to the sky alone, so that what is taken out is exactly what was added.
engine::ShLighting render_lighting(const gpu::Context& ctx, const RenderCommand& c, const Scene& s,
                                   uint32_t bands) {
    // The exact identity leaves the coefficients untouched (no quadrature rounding).
    const bool turned = s.env_rotation != glm::mat3(1.0f);
    const bool custom = s.environment || !c.lights.empty();
    engine::ShLighting lighting = s.environment
                                      ? engine::project_environment_gpu(ctx, *s.environment, bands)
                                      : engine::project_environment_cpu(engine::builtin_sky(), bands);
    if (turned) {
        lighting = engine::rotate_lighting(lighting, s.env_rotation);
    }
    if (c.direct_lights) {
        lighting = engine::apply_window(lighting, c.window);
    }
    if (custom) {
        for (const std::vector<float>& l : c.lights) {
            engine::accumulate(lighting,
                               engine::directional_light({l[0], l[1], l[2]}, {l[3], l[4], l[5]}, bands));
        }
    } else {
        // The built-in sun turns with the sky (default_lighting's sun and sky).
        const engine::DirectionalSource sun = engine::default_sun();
        engine::accumulate(lighting,
                           engine::directional_light(s.env_rotation * sun.direction, sun.radiance, bands));
    }
    return c.direct_lights ? lighting : engine::apply_window(lighting, c.window);
}

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    const size_t n = values.size();
    return n == 0 ? 0.0 : n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// The frame times of --timings: medians over the timed frames after the first.
struct FrameTimes {
    double first_frame_ms = 0.0;
    std::vector<double> frame_ms;
    std::vector<double> skin_ms;
    std::vector<double> shell_ms;
    bool gpu_times = false;
    std::optional<gpu::PassCounts> skin_counts; // one more frame with the counters, where the device has them
    std::optional<gpu::PassCounts> shell_counts;
    uint32_t fins = 0; // drawn in the last frame, over every draw
};

// The first frame builds the pipelines (and lavapipe compiles their shaders at the first draw); the timed
// frames after it are the steady state. Without --timings one frame is drawn.
FrameTimes draw_frames(const gpu::Context& ctx, const RenderCommand& c, engine::OffscreenTarget& target,
                       const engine::MeshGpu& mesh, const engine::FurAsset& fur, const engine::Frame& frame) {
    engine::ShellRenderer renderer(ctx, color_format, depth_format);
    gpu::GpuTimer skin_timer(ctx);
    gpu::GpuTimer shells_timer(ctx);
    const engine::PassTimers timers{&skin_timer, c.timings ? &shells_timer : nullptr};
    FrameTimes times;
    auto start = std::chrono::steady_clock::now();
    engine::render_offscreen(ctx, renderer, target, mesh, fur, frame, background,
                             c.timings ? timers : engine::PassTimers{});
    times.first_frame_ms = ms_since(start);
    if (c.timings) {
        for (uint32_t i = 0; i < c.frames; ++i) {
            start = std::chrono::steady_clock::now();
            engine::render_offscreen(ctx, renderer, target, mesh, fur, frame, background, timers);
            times.frame_ms.push_back(ms_since(start));
            times.skin_ms.push_back(skin_timer.last_ms());
            times.shell_ms.push_back(shells_timer.last_ms());
        }
        gpu::PassCounters skin_counts(ctx);
        gpu::PassCounters shell_counts(ctx);
        if (skin_counts.supported()) {
            engine::PassTimers counted;
            counted.skin_counts = &skin_counts;
            counted.shell_counts = &shell_counts;
            engine::render_offscreen(ctx, renderer, target, mesh, fur, frame, background, counted);
            times.skin_counts = skin_counts.last();
            times.shell_counts = shell_counts.last();
        }
    }
    times.gpu_times = skin_timer.supported();
    // The commands are reset to 0 fins by every record with fins; without fins they are never written.
    if (frame.fins && frame.shells > 0 && frame.shading != engine::ShellShading::floor) {
        for (const uint32_t n : engine::fins_drawn(ctx, mesh)) {
            times.fins += n;
        }
    }
    return times;
}

// A pass's counts as JSON (docs/rendering.md "Counting the work"); null where the device cannot count.
nlohmann::json counts_json(const std::optional<gpu::PassCounts>& counts) {
    if (!counts) {
        return nullptr;
    }
    return {{"triangles_in", counts->input_primitives},
            {"triangles_set_up", counts->clipped_primitives},
            {"vertex_shader_runs", counts->vertex_invocations},
            {"fragment_shader_invocations", counts->fragment_invocations},
            {"samples_written", counts->samples_passed}};
}

void print_render_timings(const gpu::Context& ctx, const RenderCommand& c, const engine::Frame& frame,
                          const FrameTimes& times, const std::string& fur_cache, const engine::FurAsset& fur,
                          const engine::MeshGpu& mesh) {
    nlohmann::json j;
    j["device"] = ctx.device_name();
    j["frame_ms"] = median(times.frame_ms);
    j["passes"]["skin"]["gpu_ms"] =
        times.gpu_times ? nlohmann::json(median(times.skin_ms)) : nlohmann::json();
    j["passes"]["shells"]["gpu_ms"] =
        times.gpu_times && frame.shells > 0 ? nlohmann::json(median(times.shell_ms)) : nlohmann::json();
    j["passes"]["skin"]["counts"] = counts_json(times.skin_counts);
    j["passes"]["shells"]["counts"] = frame.shells > 0 ? counts_json(times.shell_counts) : nullptr;
    j["frames"] = c.frames;
    j["first_frame_ms"] = times.first_frame_ms;
    // Every bend's textures and direct-light maps (FurAsset::texture_bytes, direct_map_bytes).
    j["fur_bytes"] = fur.texture_bytes() + fur.direct_map_bytes();
    // Each bend's transfer.curvature (docs/rendering.md "Bends").
    j["fur_bends"] = nlohmann::json::array();
    for (uint32_t b = 0; b < fur.bend_count(); ++b) {
        j["fur_bends"].push_back(fur.bend_curvature(b));
    }
    j["size"] = {c.size.width, c.size.height};
    j["shells"] = frame.shells;
    j["max_shells"] = c.shells;
    j["lod"] = c.lod ? nlohmann::json(*c.lod) : nlohmann::json("off");
    j["shading"] = enum_to_name(shading_names, c.shading);
    j["evaluation"] = enum_to_name(engine::shell_evaluation_names, c.evaluation);
    j["opacity"] = enum_to_name(engine::shell_opacity_names, c.opacity);
    j["fins"] = frame.fins && frame.shading != engine::ShellShading::floor && frame.shells > 0;
    j["fins_drawn"] = times.fins;
    const bool marchable = frame.shading != engine::ShellShading::floor && frame.shells > 0 &&
                           frame.opacity != engine::ShellOpacity::coverage;
    j["slab_march"] = frame.slab_march && marchable;
    // The slab march reads the fur where its taps' emission is centred: its own parallax.
    j["parallax"] = frame.parallax && !frame.slab_march && marchable;
    j["highlight"] = frame.highlight.strength;
    j["highlight_exponent"] = frame.highlight.exponent;
    j["highlight_lights"] = frame.highlight.lights.size();
    j["highlight_environment"] = frame.highlight.strength > 0.0f && frame.highlight.environment;
    j["direct_lights"] = frame.shading == engine::ShellShading::prt ? frame.direct_lights.size() : 0;
    // Whether those lights read the fur's direct-light map (a fur without one refits its transfer).
    j["direct_map"] = j["direct_lights"].get<size_t>() > 0 && frame.direct_map && fur.has_direct_map();
    // Whether they, or the highlight's lights, enter the fur through the mesh's open edges (a closed mesh
    // has none).
    const bool highlighted = frame.shading == engine::ShellShading::prt && frame.highlight.strength > 0.0f &&
                             (!frame.highlight.lights.empty() || frame.highlight.environment);
    j["open_edges"] =
        (j["direct_lights"].get<size_t>() > 0 || highlighted) && frame.open_edges && mesh.open_edges();
    // Whether the shells' back faces were drawn (the medium opacity's far crossings).
    j["far_crossings"] = engine::far_crossings_drawn(frame);
    j["storage"] = enum_to_name(engine::precision_names, c.storage.precision);
    j["axes"] = enum_to_name(engine::axis_encoding_names, c.storage.axes);
    if (!fur_cache.empty()) {
        j["cache"] = fur_cache;
    }
    std::cout << j.dump() << "\n";
}

// The shell renderer's frame: the fur's layout unless given, the camera, the shells the LOD picks.
engine::Frame render_frame(const RenderCommand& c, const Scene& s, const engine::MeshGpu& mesh,
                           const engine::FurAsset& fur) {
    engine::Frame frame;
    frame.albedo = engine::albedo_for(s.mesh);
    frame.shading = c.shading == Shading::fill    ? engine::ShellShading::fill
                    : c.shading == Shading::floor ? engine::ShellShading::floor
                                                  : engine::ShellShading::prt;
    frame.evaluation = c.evaluation;
    frame.opacity = c.opacity;
    frame.fins = c.fins;
    frame.parallax = c.parallax;
    frame.slab_march = c.slab_march;
    frame.direct_map = c.direct_map;
    frame.open_edges = c.open_edges;
    frame.far_crossings = c.far_crossings;
    const engine::FurLayout layout = engine::default_fur_layout(s.mesh, fur.tile(), fur.height());
    frame.fur_length = c.fur_length.value_or(layout.fur_length);
    frame.tiling = c.tiling.value_or(layout.tiling);
    const VkExtent2D extent{c.size.width, c.size.height};
    frame.view_projection = engine::view_projection(s.camera, float(extent.width) / float(extent.height),
                                                    mesh.bounds_min(), mesh.bounds_max());
    frame.shells = c.shells;
    if (c.lod) {
        frame.shells = engine::lod_shells(engine::projected_fur_pixels(frame.view_projection, frame.model,
                                                                       mesh.bounds_min(), mesh.bounds_max(),
                                                                       frame.fur_length, extent),
                                          c.shells, *c.lod);
    }
    return frame;
}

int render_prt(const gpu::Context& ctx, const RenderCommand& c, const Scene& s,
               const std::vector<bake::BakeResult>& bends, const std::string& fur_cache,
               std::span<const float> curvatures) {
    const engine::FurAsset fur = [&] {
        try {
            return engine::FurAsset(ctx, bends, c.storage);
        } catch (const Error& e) {
            if (c.fur.size() < 2) {
                throw;
            }
            // Name the files: the asset's message names bends by their order of curvature.
            throw Error("render: --fur " + c.fur[0] + " and " + c.fur[1] +
                        " are not one fur at two curvatures: " + e.what());
        }
    }();
    // Skinned on the GPU from the bind mesh with --animation; one pose for every frame, so once, first.
    engine::MeshGpu mesh(ctx, s.bind_mesh ? *s.bind_mesh : s.mesh, s.rest_palette, curvatures);
    if (s.bind_mesh) {
        engine::Skinner skinner(ctx);
        ctx.submit_and_wait([&](VkCommandBuffer cmd) { skinner.record(cmd, mesh, s.palette); });
    }
    engine::Frame frame = render_frame(c, s, mesh, fur);
    frame.lighting = render_lighting(ctx, c, s, fur.bands());
    frame.highlight.strength = c.highlight;
    frame.highlight.exponent = c.highlight_exponent;
    frame.highlight.environment = c.highlight_environment;
    if (c.direct_lights) {
        // The directional sources the lighting holds: the --light list, or the built-in sun turned.
        frame.direct_lights = reference_lighting(c, s).lights;
    }
    if (c.highlight > 0.0f) {
        // The sources the reference integrates; a map projected on the device as the SH lighting is.
        frame.highlight.lights =
            engine::highlight_lights(reference_lighting(c, s), fur.bands(), s.environment ? &ctx : nullptr);
    }
    engine::OffscreenTarget target(ctx, c.size.width, c.size.height, color_format);
    const FrameTimes times = draw_frames(ctx, c, target, mesh, fur, frame);
    const std::vector<std::byte> texels = engine::read_color(ctx, target);
    const int validation_status = report_validation(&ctx);
    if (validation_status != samples::exit_success) {
        std::cerr << "pelt: render: validation reported problems; no output written\n";
        return validation_status;
    }
    write_image(c.output, c.size.width, c.size.height, texels);
    if (c.timings) {
        print_render_timings(ctx, c, frame, times, fur_cache, fur, mesh);
    }
    return samples::exit_success;
}

} // namespace

int run_render(const std::vector<std::string>& args) {
    const std::optional<RenderCommand> c = parse_render(args);
    if (!c) {
        return samples::exit_success;
    }
    const Scene scene = load_scene(*c);
    const bool reference = c->shading == Shading::reference;
    // The CPU reference needs a device only to bake the default fur.
    const bool device = !reference || c->fur.empty() || c->reference_backend == bake::Backend::gpu;
    const std::unique_ptr<gpu::Context> ctx = device ? create_context(c->validate, c->device) : nullptr;
    // "hit" or "miss" when the default fur went through the bake cache ("miss" when any bend was baked).
    std::string fur_cache;
    // The vertices' curvature at the fur's scale, once (a host cost that grows with the mesh): what the
    // default fur's bends are chosen from and the shells blend them by.
    const bool bent = c->fur.empty() && c->bends;
    const std::vector<float> curvatures =
        !reference || bent ? engine::fur_vertex_curvatures(scene.mesh) : std::vector<float>{};
    // The default fur: one bake per bend (engine::default_fur_bends, docs/rendering.md "Bends").
    std::vector<bake::BakeResult> bends;
    if (c->fur.empty()) {
        const std::vector<bake::BakeConfig> configs =
            bent ? engine::default_fur_bends(scene.mesh, c->fur_length, curvatures)
                 : std::vector<bake::BakeConfig>{engine::default_fur_config(scene.mesh, c->fur_length)};
        for (const bake::BakeConfig& config : configs) {
            std::string state;
            bends.push_back(default_fur(*ctx, config, !c->no_cache, state));
            fur_cache = fur_cache == "miss" ? fur_cache : state;
        }
    } else {
        // The bends in order of their curvature, whichever order the files came in.
        for (const std::string& file : c->fur) {
            bends.push_back(bake::read_bake_file(file));
        }
        std::stable_sort(bends.begin(), bends.end(),
                         [](const bake::BakeResult& a, const bake::BakeResult& b) {
                             return a.config.transfer.curvature < b.config.transfer.curvature;
                         });
    }
    if (!reference) {
        return render_prt(*ctx, *c, scene, bends, fur_cache, curvatures);
    }
    // The reference integrates the fur's medium, which every bend shares.
    return render_reference(ctx.get(), *c, scene, bends.front(), fur_cache);
}

} // namespace pelt::cli
