// pelt: the command line. `pelt bake` bakes fur (or a user's density volume) into a bake file;
// `pelt info` summarises one; `pelt sh` projects an environment map to SH lighting; `pelt render` draws
// a furry mesh headless into a PNG. docs/bake.md, docs/lighting.md and docs/rendering.md describe every
// option.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "common/arguments.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/cache.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/error.h"
#include "pelt/gpu/timestamps.h"

namespace {

constexpr const char* usage_text = R"(usage:
  pelt bake [CONFIG.json] [--set key=value]... [--volume DENSITY.exr] [--backend gpu|cpu]
            [--cache DIR] [--timings] [--validate] [--device NAME] -o OUT.exr
  pelt info FILE.exr
  pelt sh MAP.hdr|MAP.exr [--bands L] [--backend gpu|cpu] [--window none|hann|lanczos]
          [--validate] [--device NAME]
  pelt render [--mesh torus|sphere|plane|FILE] [--fur BAKE.exr] [--env MAP.hdr|MAP.exr]
              [--env-up X,Y,Z] [--env-forward X,Y,Z] [--light DIR,RGB]... [--window W]
              [--camera EX,EY,EZ[,TX,TY,TZ[,FOV]]] [--size WxH] [--shells N] [--lod PX|off] [--fur-length L]
              [--tiling U,V] [--shading prt|fill|reference] [--reference-directions N]
              [--storage float32|float16|8-bit] [--axes unit|oct16|oct8]
              [--evaluation full|band|table] [--opacity medium|coverage] [--frames N]
              [--no-cache] [--timings] [--validate] [--device NAME] -o OUT.png|OUT.exr
  pelt --help

bake      synthesize the fur volume (or read --volume), bake SH transfer and ZH lobes, write OUT.exr
          (multi-part OpenEXR). Without CONFIG.json: the built-in default (the paper's setup).
  --set key=value   override a config key by dotted path (e.g. transfer.bands=4, volume.size=[64,64,16],
                    hair.coats.1.count=300); the value is JSON when it parses, else a string
  --volume FILE     bake transfer and lobes for a density volume (channel 'density', one part per level);
                    its size sets volume.size
  --backend B       gpu (default: compute shaders on the Vulkan device) or cpu (the CPU twin)
  --cache DIR       reuse bakes kept in DIR (created if missing), keyed by the SHA-256 of the resolved
                    config, the volume's densities, the backend and the format: a hit copies the kept file
                    (byte for byte, no GPU work), a miss bakes and keeps the result; a damaged entry is
                    rebuilt (docs/bake.md "Bake cache")
  --timings         print {"device", "backend", "stages": {stage: {"wall_ms", "gpu_ms"}}} as JSON on stdout;
                    with --cache also "cache": "hit" or "miss" (a hit has no device and no stages)
  --validate        enable the Vulkan validation layer (with synchronization validation); any message fails
  --device NAME     pick the Vulkan device whose name contains NAME (default: $PELT_DEVICE, else the best)
  -o OUT.exr        output file (written to a temporary and renamed: a failure leaves nothing)
info      print a bake file's size, bands, config and value ranges
sh        project an equirectangular environment map (+z up, row 0 = zenith) to SH lighting and print
          {"bands": L, "coefficients": [[r, g, b], ...]} (index l*l + l + m) as JSON (docs/lighting.md)
  --bands L         SH bands, 1..8 (default 5)
  --backend B       gpu (default) or cpu
  --window W        de-ringing window: none (default), hann or lanczos
  --validate, --device NAME   as for bake
render    draw a mesh with shell fur, PRT-shaded, headless into OUT.png (sRGB, straight alpha) or OUT.exr
          (linear half float, premultiplied alpha); docs/rendering.md. No options: the paper's torus with
          the default fur under the built-in sky and sun at 1024x768
  --mesh M          torus (default), sphere, plane or a .gltf/.glb file
  --fur FILE        a bake file (default: bake the built-in default config on the GPU first, or reuse
                    that bake from the cache in $PELT_CACHE_DIR, else $XDG_CACHE_HOME/pelt, else
                    $HOME/.cache/pelt; docs/bake.md "Bake cache")
  --no-cache        bake the default fur afresh, neither reading nor writing the cache
  --storage P       how the fur's textures hold the density and the lobe coefficients: float32, float16
                    (default) or 8-bit (scaled per band; docs/rendering.md "Fur textures and precision")
  --axes A          how they hold the lobe axes: unit (xyz in the --storage precision), oct16 (default)
                    or oct8 (octahedral, 16 or 8 bits per coordinate)
  --env MAP         an equirectangular .hdr/.exr environment (+z up, row 0 = zenith), projected to SH on
                    the GPU; replaces the built-in sky and sun
  --env-up X,Y,Z    where the map's zenith points (default 0,0,1)
  --env-forward X,Y,Z  where the map's azimuth 0 (+x) points, made orthogonal to --env-up (default 1,0,0)
  --light X,Y,Z,R,G,B  a directional light towards X,Y,Z of radiance R,G,B; repeatable; replaces the
                    built-in sun (the sky or the map stays)
  --window W        de-ringing window on the lighting: none (default), hann or lanczos
  --camera E[,T[,F]]  eye E = X,Y,Z, target T (default: the mesh's centre), vertical field of view F in
                    degrees (default 35); default: the built-in view of the mesh
  --size WxH        image size (default 1024x768)
  --shells N        shell count (default 16; 0: the skin alone); with --lod, the most drawn
  --lod PX|off      shell LOD: one shell per PX pixels of the fur's on-screen length, at least 4 and at
                    most --shells (default 1; off: always --shells) (docs/rendering.md "Shell LOD")
  --fur-length L    object-space length of the outermost shell's offset (default: 5% of the mesh's
                    bounding radius, 0.101 on the torus)
  --tiling U,V      fur tiles per unit of uv (default: whole tiles fur-length * tile / height wide in
                    the world, the baked hairs' proportions; 34,12 on the torus)
  --shading S       prt (default), fill (density only: the fill-rate floor) or reference (the ground
                    truth on the CPU, slow: the fur marched as a volume with exact light transmittance to
                    the unprojected sky and lights; built-in meshes only; no --window; --shells and
                    --evaluation do not apply; docs/accuracy.md "Reference renderer")
  --reference-directions N  environment directions of --shading reference (default 1024)
  --evaluation E    how a fragment evaluates a lobe's band: full, band or table (default: the band
                    table for bands 2 and up)
                    (docs/rendering.md "Per-fragment cost")
  --opacity O       a shell's alpha: medium (default: the fur's medium along the view ray through the
                    shell's slab, 1 - exp(-r rho l)) or coverage (the paper's alpha = density)
                    (docs/rendering.md "Shell opacity")
  --frames N        with --timings, the frames timed after the first (default 5)
  --timings         print {"device", "frame_ms", "passes": {"skin": {"gpu_ms"}, "shells": {"gpu_ms"}},
                    "frames", "first_frame_ms", "size", "shells" (drawn), "max_shells", "lod", "shading",
                    "evaluation", "opacity", "storage", "axes"} as JSON on
                    stdout: medians over the timed frames (frame_ms: submit to completion, no read-back);
                    without --fur also "cache": "hit" or "miss" when the bake cache was used
  --validate, --device NAME   as for bake
)";

using pelt::samples::UsageError;

// A one-line progress bar on stderr, shown only on a terminal and only once the bake has run a second.
class ProgressBar {
public:
    ProgressBar() : enabled_(isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()) {}
    ~ProgressBar() { finish(); }

    void update(const char* stage, double fraction) {
        if (!enabled_) {
            return;
        }
        const double elapsed =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        if (elapsed < 1.0) {
            return;
        }
        constexpr int width = 40;
        const int filled = int(fraction * width + 0.5);
        std::fprintf(stderr, "\r[%s%s] %3d%% %-10s %6.1fs", std::string(size_t(filled), '#').c_str(),
                     std::string(size_t(width - filled), '.').c_str(), int(fraction * 100.0 + 0.5), stage,
                     elapsed);
        std::fflush(stderr);
        shown_ = true;
    }

    void finish() {
        if (shown_) {
            std::fprintf(stderr, "\n");
            shown_ = false;
        }
    }

private:
    bool enabled_;
    bool shown_ = false;
    std::chrono::steady_clock::time_point start_;
};

// A command's options: `--name VALUE` (or `--name=VALUE`) into a string, repeatable ones into a list,
// flags; arguments not starting with '-' are positionals. Returns false after printing the usage for
// -h / --help.
struct OptionSpec {
    std::map<std::string, std::string*> values;
    std::map<std::string, std::vector<std::string>*> lists;
    std::map<std::string, bool*> flags;
};

bool parse_options(const std::string& command, const std::vector<std::string>& args, const OptionSpec& spec,
                   std::vector<std::string>& positionals) {
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a == "-h" || a == "--help") {
            std::cout << usage_text;
            return false;
        }
        if (a.empty() || a[0] != '-') {
            positionals.push_back(a);
            continue;
        }
        if (const auto flag = spec.flags.find(a); flag != spec.flags.end()) {
            *flag->second = true;
            continue;
        }
        const size_t equals = a.find('=');
        const std::string name = a.substr(0, equals);
        const auto value = spec.values.find(name);
        const auto list = spec.lists.find(name);
        if (value == spec.values.end() && list == spec.lists.end()) {
            throw UsageError(command + ": unknown option '" + a + "'");
        }
        std::string text;
        if (equals != std::string::npos) {
            text = a.substr(equals + 1);
        } else if (i + 1 < args.size()) {
            text = args[++i];
        } else {
            throw UsageError(command + ": " + name + " needs a value");
        }
        if (value != spec.values.end()) {
            *value->second = text;
        } else {
            list->second->push_back(text);
        }
    }
    return true;
}

// Fail before the work, not after it, when the output cannot be written.
void check_output_directory(const std::string& output) {
    const std::filesystem::path dir = std::filesystem::path(output).parent_path();
    if (!dir.empty() && !std::filesystem::is_directory(dir)) {
        throw pelt::Error("cannot write '" + output + "': directory '" + dir.string() + "' does not exist");
    }
}

nlohmann::json stage_json(const pelt::bake::StageTiming& t) {
    nlohmann::json j;
    j["wall_ms"] = t.wall_ms;
    if (t.gpu_ms) {
        j["gpu_ms"] = *t.gpu_ms;
    }
    return j;
}

int report_validation(const pelt::gpu::Context* ctx) {
    if (!ctx || !ctx->validation_enabled()) {
        return 0;
    }
    const auto messages = ctx->validation_messages();
    for (const auto& m : messages) {
        std::cerr << "pelt: " << m << "\n";
    }
    return messages.empty() ? 0 : 3;
}

int run_bake(const std::vector<std::string>& args) {
    std::string config_file;
    std::vector<std::string> overrides;
    std::string volume_file;
    std::string output;
    std::string backend_name = "gpu";
    std::string device;
    std::string cache_dir;
    bool timings = false;
    bool validate = false;
    std::vector<std::string> positionals;
    const OptionSpec spec{{{"--volume", &volume_file},
                           {"--backend", &backend_name},
                           {"--device", &device},
                           {"--cache", &cache_dir},
                           {"-o", &output},
                           {"--output", &output}},
                          {{"--set", &overrides}},
                          {{"--timings", &timings}, {"--validate", &validate}}};
    if (!parse_options("bake", args, spec, positionals)) {
        return 0;
    }
    if (positionals.size() > 1) {
        throw UsageError("bake: more than one config file ('" + positionals[0] + "' and '" + positionals[1] +
                         "')");
    }
    if (!positionals.empty()) {
        config_file = positionals[0];
    }
    if (output.empty()) {
        throw UsageError("bake: missing -o OUT.exr");
    }
    check_output_directory(output);
    if (backend_name != "gpu" && backend_name != "cpu") {
        throw UsageError("bake: --backend expects gpu or cpu, got '" + backend_name + "'");
    }

    std::optional<pelt::bake::DensityVolume> volume;
    if (!volume_file.empty()) {
        volume = pelt::bake::read_density_volume(volume_file);
        const auto& s = volume->size;
        overrides.push_back("volume.size=[" + std::to_string(s[0]) + "," + std::to_string(s[1]) + "," +
                            std::to_string(s[2]) + "]");
    }
    const pelt::bake::BakeConfig config = pelt::bake::load_config(config_file, overrides);
    const pelt::bake::Backend backend =
        backend_name == "gpu" ? pelt::bake::Backend::gpu : pelt::bake::Backend::cpu;

    // A hit copies the entry's verified bytes and returns before any Vulkan object exists.
    std::optional<pelt::bake::BakeCache> cache;
    std::string key;
    if (!cache_dir.empty()) {
        cache.emplace(cache_dir);
        key = pelt::bake::bake_key(config, backend, volume ? &*volume : nullptr);
        const pelt::bake::CacheLookup found = cache->lookup(key);
        if (found.state == pelt::bake::CacheLookup::State::hit) {
            pelt::bake::write_file_bytes(output, found.bytes);
            if (timings) {
                nlohmann::json j;
                j["backend"] = backend_name;
                j["cache"] = "hit";
                j["stages"] = nlohmann::json::object();
                std::cout << j.dump() << "\n";
            }
            return 0;
        }
        if (found.state == pelt::bake::CacheLookup::State::corrupt) {
            std::cerr << "pelt: warning: " << found.problem << "; rebuilding it\n";
        }
    }

    std::unique_ptr<pelt::gpu::Context> ctx;
    pelt::bake::BakeOptions options;
    options.backend = backend;
    if (options.backend == pelt::bake::Backend::gpu) {
        pelt::gpu::ContextOptions context_options;
        context_options.validation = validate;
        context_options.synchronization_validation = validate;
        context_options.device_filter = device;
        ctx = pelt::gpu::Context::create(context_options);
        options.context = ctx.get();
    }
    ProgressBar bar;
    options.progress = [&bar](const char* stage, double fraction) { bar.update(stage, fraction); };

    pelt::bake::BakeTimings stage_timings;
    const pelt::bake::BakeResult result =
        volume ? pelt::bake::bake_volume(config, *volume, options, &stage_timings)
               : pelt::bake::bake(config, options, &stage_timings);
    bar.finish();
    const int validation_status = report_validation(ctx.get());
    if (validation_status != 0) {
        std::cerr << "pelt: bake: validation reported problems; no output written\n";
        return validation_status;
    }
    pelt::bake::write_bake_file(output, result);
    if (cache) {
        // The output is written; a cache that cannot keep it costs the next run a bake, not this one.
        try {
            cache->store(key, pelt::bake::read_file_bytes(output));
        } catch (const pelt::Error& e) {
            std::cerr << "pelt: warning: bake cache: " << e.what() << "\n";
        }
    }

    if (timings) {
        nlohmann::json j;
        j["device"] =
            ctx ? ctx->device_name()
                : "cpu (" + std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " threads)";
        j["backend"] = backend_name;
        nlohmann::json stages;
        if (stage_timings.voxelize) {
            stages["voxelize"] = stage_json(*stage_timings.voxelize);
        }
        stages["transfer"] = stage_json(stage_timings.transfer);
        stages["zh_fit"] = stage_json(stage_timings.zh_fit);
        j["stages"] = stages;
        if (cache) {
            j["cache"] = "miss";
        }
        std::cout << j.dump() << "\n";
    }
    return 0;
}

int run_info(const std::vector<std::string>& args) {
    if (args.size() != 1) {
        throw UsageError("info: expects exactly one FILE.exr");
    }
    std::cout << pelt::bake::summarize_bake_file(args[0]);
    return 0;
}

pelt::engine::Window parse_window(const std::string& command, const std::string& name) {
    if (name == "hann") {
        return pelt::engine::Window::hann;
    }
    if (name == "lanczos") {
        return pelt::engine::Window::lanczos;
    }
    if (name != "none") {
        throw UsageError(command + ": --window expects none, hann or lanczos, got '" + name + "'");
    }
    return pelt::engine::Window::none;
}

int run_sh(const std::vector<std::string>& args) {
    std::string map_file;
    std::string backend_name = "gpu";
    std::string window_name = "none";
    std::string device;
    std::string bands_text = "5";
    bool validate = false;
    std::vector<std::string> positionals;
    const OptionSpec spec{{{"--bands", &bands_text},
                           {"--backend", &backend_name},
                           {"--window", &window_name},
                           {"--device", &device}},
                          {},
                          {{"--validate", &validate}}};
    if (!parse_options("sh", args, spec, positionals)) {
        return 0;
    }
    if (positionals.size() > 1) {
        throw UsageError("sh: more than one map ('" + positionals[0] + "' and '" + positionals[1] + "')");
    }
    if (!positionals.empty()) {
        map_file = positionals[0];
    }
    if (map_file.empty()) {
        throw UsageError("sh: missing MAP.hdr or MAP.exr");
    }
    uint32_t bands = 0;
    if (bands_text.empty() || bands_text.find_first_not_of("0123456789") != std::string::npos ||
        bands_text.size() > 2 || (bands = uint32_t(std::stoul(bands_text))) < 1 || bands > 8) {
        throw UsageError("sh: --bands expects an integer in [1, 8], got '" + bands_text + "'");
    }
    if (backend_name != "gpu" && backend_name != "cpu") {
        throw UsageError("sh: --backend expects gpu or cpu, got '" + backend_name + "'");
    }
    const pelt::engine::Window window = parse_window("sh", window_name);

    const pelt::engine::EnvironmentMap map = pelt::engine::load_environment(map_file);
    std::unique_ptr<pelt::gpu::Context> ctx;
    pelt::engine::ShLighting lighting;
    if (backend_name == "gpu") {
        pelt::gpu::ContextOptions context_options;
        context_options.validation = validate;
        context_options.synchronization_validation = validate;
        context_options.device_filter = device;
        ctx = pelt::gpu::Context::create(context_options);
        lighting = pelt::engine::project_environment_gpu(*ctx, map, bands);
    } else {
        lighting = pelt::engine::project_environment_cpu(map, bands);
    }
    const int validation_status = report_validation(ctx.get());
    if (validation_status != 0) {
        std::cerr << "pelt: sh: validation reported problems\n";
        return validation_status;
    }
    lighting = pelt::engine::apply_window(lighting, window);
    nlohmann::json coefficients = nlohmann::json::array();
    for (const glm::vec3& c : lighting.coefficients) {
        coefficients.push_back({c.r, c.g, c.b});
    }
    nlohmann::json j;
    j["bands"] = lighting.bands;
    j["coefficients"] = coefficients;
    std::cout << j.dump() << "\n";
    return 0;
}

std::vector<float> parse_floats(const std::string& text, size_t count, const std::string& what) {
    const std::optional<std::vector<float>> v = pelt::samples::split_floats(text);
    if (!v || v->size() != count) {
        throw UsageError("render: " + what + " expects " + std::to_string(count) +
                         " comma-separated numbers, got '" + text + "'");
    }
    return *v;
}

uint32_t parse_count(const std::string& text, uint32_t min, uint32_t max, const std::string& what) {
    const std::optional<uint32_t> v = pelt::samples::parse_uint(text, min, max);
    if (!v) {
        throw UsageError("render: " + what + " expects an integer in [" + std::to_string(min) + ", " +
                         std::to_string(max) + "], got '" + text + "'");
    }
    return *v;
}

// The rotation taking the environment map's frame (+x: azimuth 0, +z: zenith) to `forward` and `up`:
// up normalised, forward made orthogonal to it (Gram-Schmidt).
glm::mat3 environment_rotation(const std::vector<float>& up_values,
                               const std::vector<float>& forward_values) {
    const glm::vec3 up_in(up_values[0], up_values[1], up_values[2]);
    const glm::vec3 forward_in(forward_values[0], forward_values[1], forward_values[2]);
    const float up_length = glm::length(up_in);
    if (!(up_length > 0.0f) || !std::isfinite(up_length)) {
        throw UsageError("render: --env-up must be a finite non-zero vector");
    }
    const glm::vec3 up = up_in / up_length;
    const glm::vec3 side = forward_in - glm::dot(forward_in, up) * up;
    const float side_length = glm::length(side);
    if (!(side_length > 1e-6f * std::max(glm::length(forward_in), 1e-30f)) || !std::isfinite(side_length)) {
        throw UsageError("render: --env-forward must be finite, non-zero and not parallel to --env-up");
    }
    const glm::vec3 forward = side / side_length;
    return glm::mat3(forward, glm::cross(up, forward), up);
}

pelt::engine::Camera parse_camera(const std::string& text, glm::vec3 bounds_min, glm::vec3 bounds_max) {
    const size_t commas = size_t(std::count(text.begin(), text.end(), ','));
    if (commas != 2 && commas != 5 && commas != 6) {
        throw UsageError("render: --camera expects EX,EY,EZ[,TX,TY,TZ[,FOV_DEGREES]], got '" + text + "'");
    }
    const std::vector<float> v = parse_floats(text, commas + 1, "--camera");
    pelt::engine::Camera camera = pelt::engine::default_camera(bounds_min, bounds_max);
    camera.eye = {v[0], v[1], v[2]};
    if (v.size() >= 6) {
        camera.target = {v[3], v[4], v[5]};
    }
    if (v.size() == 7) {
        camera.vertical_fov_degrees = v[6];
    }
    try {
        pelt::engine::validate_camera(camera);
    } catch (const pelt::Error& e) {
        throw UsageError(std::string("render: --camera: ") + e.what());
    }
    return camera;
}

double median(std::vector<double> values) {
    std::sort(values.begin(), values.end());
    const size_t n = values.size();
    return n == 0 ? 0.0 : n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// The default config's bake for `pelt render` without --fur, through the bake cache unless it is off or
// unusable: a render never fails for its cache. `cache_state` becomes "hit" or "miss" when it was used.
pelt::bake::BakeResult default_fur(const pelt::gpu::Context& ctx, bool use_cache, std::string& cache_state) {
    const pelt::bake::BakeConfig config = pelt::bake::default_config();
    std::optional<pelt::bake::BakeCache> cache;
    if (use_cache) {
        if (const auto dir = pelt::bake::default_cache_directory()) {
            try {
                cache.emplace(*dir);
            } catch (const pelt::Error& e) {
                std::cerr << "pelt: note: render: " << e.what() << "; baking the default fur uncached\n";
            }
        } else {
            std::cerr << "pelt: note: render: no bake cache (PELT_CACHE_DIR, XDG_CACHE_HOME and HOME are "
                         "unset); baking the default fur uncached\n";
        }
    }
    const std::string key = pelt::bake::bake_key(config, pelt::bake::Backend::gpu);
    if (cache) {
        pelt::bake::BakeResult cached;
        const pelt::bake::CacheLookup found = cache->load(key, cached);
        if (found.state == pelt::bake::CacheLookup::State::hit) {
            cache_state = "hit";
            return cached;
        }
        if (found.state == pelt::bake::CacheLookup::State::corrupt) {
            std::cerr << "pelt: warning: " << found.problem << "; rebuilding it\n";
        }
    }

    pelt::bake::BakeOptions options;
    options.context = &ctx;
    ProgressBar bar;
    options.progress = [&bar](const char* stage, double fraction) { bar.update(stage, fraction); };
    pelt::bake::BakeResult result = pelt::bake::bake(config, options);
    bar.finish();
    if (cache) {
        cache_state = "miss";
        try {
            cache->store(key, result);
        } catch (const pelt::Error& e) {
            std::cerr << "pelt: note: render: bake cache: " << e.what() << "\n";
        }
    }
    return result;
}

// What `pelt render --shading reference` needs besides the bake: the scene as the PRT path sets it up.
struct ReferenceRequest {
    std::string mesh_name;
    const pelt::engine::Mesh* mesh = nullptr;
    glm::vec3 bounds_min{0.0f};
    glm::vec3 bounds_max{0.0f};
    pelt::engine::Camera camera;
    uint32_t width = 0;
    uint32_t height = 0;
    std::optional<float> fur_length;
    std::optional<glm::vec2> tiling;
    const std::optional<pelt::engine::EnvironmentMap>* environment = nullptr;
    glm::mat3 env_rotation{1.0f};
    const std::vector<std::vector<float>>* lights = nullptr;
    uint32_t directions = 1024;
    std::string output;
    bool timings = false;
    std::string fur_cache;
};

// The reference renderer on the CPU (docs/accuracy.md "Reference renderer") with the PRT path's defaults:
// the same camera, layout, albedo and background, and the unprojected sources of its lighting.
int render_reference(const ReferenceRequest& r, const pelt::bake::BakeResult& bake) {
    pelt::engine::ReferenceScene scene;
    scene.surface = pelt::engine::reference_surface(r.mesh_name);
    const pelt::engine::FurLayout layout =
        pelt::engine::default_fur_layout(*r.mesh, bake.config.volume.tile, bake.config.volume.height);
    scene.fur_length = r.fur_length.value_or(layout.fur_length);
    scene.tiling = r.tiling.value_or(layout.tiling);
    scene.albedo = pelt::engine::Frame{}.albedo;
    scene.view_projection =
        pelt::engine::view_projection(r.camera, float(r.width) / float(r.height), r.bounds_min, r.bounds_max);
    // The PRT path's sources: the map or the built-in sky, turned, plus the --light list; or the built-in
    // sun and sky, turned together.
    if (*r.environment || !r.lights->empty()) {
        scene.lighting.environment = *r.environment ? **r.environment : pelt::engine::builtin_sky();
        scene.lighting.environment_rotation = r.env_rotation;
        for (const std::vector<float>& l : *r.lights) {
            scene.lighting.lights.push_back({{l[0], l[1], l[2]}, {l[3], l[4], l[5]}});
        }
    } else {
        scene.lighting = pelt::engine::default_reference_lighting();
        scene.lighting.environment_rotation = r.env_rotation;
        for (pelt::engine::DirectionalSource& light : scene.lighting.lights) {
            light.direction = r.env_rotation * light.direction;
        }
    }
    pelt::engine::ReferenceOptions options;
    options.directions = r.directions;
    ProgressBar bar;
    options.progress = [&bar](double fraction) { bar.update("reference", fraction); };
    const auto start = std::chrono::steady_clock::now();
    const pelt::engine::ReferenceImage image =
        pelt::engine::render_reference(scene, bake, r.width, r.height, options);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    bar.finish();
    const std::vector<std::byte> texels = pelt::engine::to_rgba16f(image);
    if (std::filesystem::path(r.output).extension() == ".exr") {
        pelt::engine::write_exr(r.output, r.width, r.height, texels);
    } else {
        pelt::engine::write_png(r.output, r.width, r.height,
                                pelt::engine::encode_srgb8(texels, r.width, r.height));
    }
    if (r.timings) {
        nlohmann::json j;
        j["device"] =
            "cpu (" + std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " threads)";
        j["frame_ms"] = ms;
        j["size"] = {r.width, r.height};
        j["shading"] = "reference";
        j["directions"] = r.directions;
        if (!r.fur_cache.empty()) {
            j["cache"] = r.fur_cache;
        }
        std::cout << j.dump() << "\n";
    }
    return 0;
}

int run_render(const std::vector<std::string>& args) {
    std::string mesh_name = "torus";
    std::string fur_file;
    std::string env_file;
    std::string env_up_text = "0,0,1";
    std::string env_forward_text = "1,0,0";
    std::string window_name = "none";
    std::vector<std::string> light_texts;
    std::string camera_text;
    std::string size_text = "1024x768";
    std::string shells_text = "16";
    std::string lod_text = "1";
    std::string length_text;
    std::string tiling_text;
    std::string storage_name = "float16";
    std::string axes_name = "oct16";
    std::string shading_name = "prt";
    std::string reference_directions_text = "1024";
    std::string evaluation_name = "table";
    std::string opacity_name = "medium";
    std::string frames_text = "5";
    std::string output;
    std::string device;
    bool timings = false;
    bool validate = false;
    bool no_cache = false;
    std::vector<std::string> positionals;
    const OptionSpec spec{{{"--mesh", &mesh_name},
                           {"--fur", &fur_file},
                           {"--env", &env_file},
                           {"--env-up", &env_up_text},
                           {"--env-forward", &env_forward_text},
                           {"--window", &window_name},
                           {"--camera", &camera_text},
                           {"--size", &size_text},
                           {"--shells", &shells_text},
                           {"--lod", &lod_text},
                           {"--fur-length", &length_text},
                           {"--tiling", &tiling_text},
                           {"--storage", &storage_name},
                           {"--axes", &axes_name},
                           {"--shading", &shading_name},
                           {"--reference-directions", &reference_directions_text},
                           {"--evaluation", &evaluation_name},
                           {"--opacity", &opacity_name},
                           {"--frames", &frames_text},
                           {"--device", &device},
                           {"-o", &output},
                           {"--output", &output}},
                          {{"--light", &light_texts}},
                          {{"--timings", &timings}, {"--validate", &validate}, {"--no-cache", &no_cache}}};
    if (!parse_options("render", args, spec, positionals)) {
        return 0;
    }
    if (!positionals.empty()) {
        throw UsageError("render: unexpected argument '" + positionals[0] + "'");
    }
    if (output.empty()) {
        throw UsageError("render: missing -o OUT.png|OUT.exr");
    }
    const std::string extension = std::filesystem::path(output).extension().string();
    if (extension != ".png" && extension != ".exr") {
        throw UsageError("render: -o expects a .png or .exr file, got '" + output + "'");
    }
    const size_t x = size_text.find('x');
    if (x == std::string::npos) {
        throw UsageError("render: --size expects WxH, got '" + size_text + "'");
    }
    const uint32_t width = parse_count(size_text.substr(0, x), 1, 16384, "--size width");
    const uint32_t height = parse_count(size_text.substr(x + 1), 1, 16384, "--size height");
    pelt::engine::Frame frame;
    frame.shells = parse_count(shells_text, 0, 1024, "--shells");
    std::optional<float> lod_pixels;
    if (lod_text != "off") {
        lod_pixels = parse_floats(lod_text, 1, "--lod")[0];
        if (!(std::isfinite(*lod_pixels) && *lod_pixels > 0.0f)) {
            throw UsageError("render: --lod expects pixels per shell > 0 or off, got '" + lod_text + "'");
        }
    }
    std::optional<float> fur_length;
    if (!length_text.empty()) {
        fur_length = parse_floats(length_text, 1, "--fur-length")[0];
        if (!(std::isfinite(*fur_length) && *fur_length >= 0.0f)) {
            throw UsageError("render: --fur-length expects a finite length >= 0, got '" + length_text + "'");
        }
    }
    std::optional<glm::vec2> tiling;
    if (!tiling_text.empty()) {
        const std::vector<float> t = parse_floats(tiling_text, 2, "--tiling");
        if (!(std::isfinite(t[0]) && std::isfinite(t[1]) && t[0] > 0.0f && t[1] > 0.0f)) {
            throw UsageError("render: --tiling expects two finite numbers > 0, got '" + tiling_text + "'");
        }
        tiling = glm::vec2(t[0], t[1]);
    }
    pelt::engine::StorageOptions storage;
    if (storage_name == "float32") {
        storage.precision = pelt::engine::Precision::float32;
    } else if (storage_name == "float16") {
        storage.precision = pelt::engine::Precision::float16;
    } else if (storage_name == "8-bit") {
        storage.precision = pelt::engine::Precision::unorm8;
    } else {
        throw UsageError("render: --storage expects float32, float16 or 8-bit, got '" + storage_name + "'");
    }
    if (axes_name == "unit") {
        storage.axes = pelt::engine::AxisEncoding::unit_vector;
    } else if (axes_name == "oct16") {
        storage.axes = pelt::engine::AxisEncoding::octahedral16;
    } else if (axes_name == "oct8") {
        storage.axes = pelt::engine::AxisEncoding::octahedral8;
    } else {
        throw UsageError("render: --axes expects unit, oct16 or oct8, got '" + axes_name + "'");
    }
    if (shading_name != "prt" && shading_name != "fill" && shading_name != "reference") {
        throw UsageError("render: --shading expects prt, fill or reference, got '" + shading_name + "'");
    }
    const bool reference = shading_name == "reference";
    const uint32_t reference_directions =
        parse_count(reference_directions_text, 1, 1u << 20, "--reference-directions");
    frame.shading =
        shading_name == "fill" ? pelt::engine::ShellShading::fill : pelt::engine::ShellShading::prt;
    if (evaluation_name == "full") {
        frame.evaluation = pelt::engine::ShellEvaluation::full;
    } else if (evaluation_name == "band") {
        frame.evaluation = pelt::engine::ShellEvaluation::band;
    } else if (evaluation_name == "table") {
        frame.evaluation = pelt::engine::ShellEvaluation::table;
    } else {
        throw UsageError("render: --evaluation expects full, band or table, got '" + evaluation_name + "'");
    }
    if (opacity_name == "medium") {
        frame.opacity = pelt::engine::ShellOpacity::medium;
    } else if (opacity_name == "coverage") {
        frame.opacity = pelt::engine::ShellOpacity::coverage;
    } else {
        throw UsageError("render: --opacity expects medium or coverage, got '" + opacity_name + "'");
    }
    const uint32_t frames = parse_count(frames_text, 1, 10000, "--frames");
    const pelt::engine::Window window = parse_window("render", window_name);
    std::vector<std::vector<float>> lights;
    for (const std::string& text : light_texts) {
        lights.push_back(parse_floats(text, 6, "--light"));
        const glm::vec3 direction(lights.back()[0], lights.back()[1], lights.back()[2]);
        if (!(glm::length(direction) > 0.0f) || !std::isfinite(glm::length(direction))) {
            throw UsageError("render: --light expects a finite non-zero direction X,Y,Z, got '" + text + "'");
        }
    }
    const glm::mat3 env_rotation = environment_rotation(parse_floats(env_up_text, 3, "--env-up"),
                                                        parse_floats(env_forward_text, 3, "--env-forward"));
    check_output_directory(output);
    const bool builtin = mesh_name == "torus" || mesh_name == "sphere" || mesh_name == "plane";
    const pelt::engine::Mesh mesh =
        builtin ? pelt::engine::make_builtin(mesh_name) : pelt::engine::load_gltf(mesh_name);
    // The camera is checked before any device work: the mesh's box is all it needs.
    glm::vec3 bounds_min = mesh.positions.empty() ? glm::vec3(0.0f) : mesh.positions[0];
    glm::vec3 bounds_max = bounds_min;
    for (const glm::vec3& p : mesh.positions) {
        bounds_min = glm::min(bounds_min, p);
        bounds_max = glm::max(bounds_max, p);
    }
    const pelt::engine::Camera camera = camera_text.empty()
                                            ? pelt::engine::default_camera(bounds_min, bounds_max)
                                            : parse_camera(camera_text, bounds_min, bounds_max);
    const std::optional<pelt::engine::EnvironmentMap> environment =
        env_file.empty() ? std::nullopt : std::optional(pelt::engine::load_environment(env_file));
    if (reference) {
        if (window != pelt::engine::Window::none) {
            throw UsageError("render: --window applies to SH lighting; --shading reference has none");
        }
        try {
            (void)pelt::engine::reference_surface(mesh_name);
        } catch (const pelt::Error& e) {
            throw UsageError("render: --shading reference: " + std::string(e.what()));
        }
    }

    pelt::gpu::ContextOptions context_options;
    context_options.validation = validate;
    context_options.synchronization_validation = validate;
    context_options.device_filter = device;
    // The reference renders on the CPU: a device only to bake the default fur.
    const std::unique_ptr<pelt::gpu::Context> ctx =
        reference && !fur_file.empty() ? nullptr : pelt::gpu::Context::create(context_options);

    std::optional<pelt::engine::FurAsset> fur;
    std::string fur_cache; // "hit" or "miss" when the default fur went through the bake cache
    const pelt::bake::BakeResult bake =
        fur_file.empty() ? default_fur(*ctx, !no_cache, fur_cache) : pelt::bake::read_bake_file(fur_file);
    if (reference) {
        const int validation_status = report_validation(ctx.get());
        if (validation_status != 0) {
            std::cerr << "pelt: render: validation reported problems; no output written\n";
            return validation_status;
        }
        return render_reference({mesh_name, &mesh, bounds_min, bounds_max, camera, width, height, fur_length,
                                 tiling, &environment, env_rotation, &lights, reference_directions, output,
                                 timings, fur_cache},
                                bake);
    }
    fur.emplace(*ctx, bake, storage);

    // The sky (the map or the built-in one) turned by --env-up/--env-forward, plus the lights: the
    // --light list, or the built-in sun when neither lights nor a map are given.
    // The exact identity leaves the coefficients untouched (no quadrature rounding).
    const bool turned = env_rotation != glm::mat3(1.0f);
    const uint32_t bands = fur->bands();
    if (environment || !lights.empty()) {
        frame.lighting = environment
                             ? pelt::engine::project_environment_gpu(*ctx, *environment, bands)
                             : pelt::engine::project_environment_cpu(pelt::engine::builtin_sky(), bands);
        if (turned) {
            frame.lighting = pelt::engine::rotate_lighting(frame.lighting, env_rotation);
        }
        for (const std::vector<float>& l : lights) {
            pelt::engine::accumulate(frame.lighting, pelt::engine::directional_light(
                                                         {l[0], l[1], l[2]}, {l[3], l[4], l[5]}, bands));
        }
    } else {
        frame.lighting = pelt::engine::default_lighting(bands);
        if (turned) {
            // The built-in sun turns with the sky.
            frame.lighting = pelt::engine::rotate_lighting(frame.lighting, env_rotation);
        }
    }
    frame.lighting = pelt::engine::apply_window(frame.lighting, window);

    const pelt::engine::FurLayout layout = pelt::engine::default_fur_layout(mesh, fur->tile(), fur->height());
    frame.fur_length = fur_length.value_or(layout.fur_length);
    frame.tiling = tiling.value_or(layout.tiling);
    const pelt::engine::MeshGpu gpu_mesh(*ctx, mesh);
    frame.view_projection = pelt::engine::view_projection(camera, float(width) / float(height),
                                                          gpu_mesh.bounds_min(), gpu_mesh.bounds_max());
    const uint32_t max_shells = frame.shells;
    if (lod_pixels) {
        frame.shells = pelt::engine::lod_shells(
            pelt::engine::projected_fur_pixels(frame.view_projection, frame.model, gpu_mesh.bounds_min(),
                                               gpu_mesh.bounds_max(), frame.fur_length, {width, height}),
            max_shells, *lod_pixels);
    }
    // Half-float colour: linear for EXR, encoded to sRGB on the host for PNG (8-bit linear would band in
    // the dark fur).
    constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
    pelt::engine::ShellRenderer renderer(*ctx, color_format, VK_FORMAT_D32_SFLOAT);
    pelt::engine::OffscreenTarget target(*ctx, width, height, color_format);
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
    pelt::gpu::GpuTimer skin_timer(*ctx);
    pelt::gpu::GpuTimer shells_timer(*ctx);
    const pelt::engine::PassTimers timers{&skin_timer, timings ? &shells_timer : nullptr};
    auto ms_since = [](std::chrono::steady_clock::time_point start) {
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    };
    // The first frame builds the pipelines (and lavapipe compiles their shaders at the first draw); the
    // timed frames after it are the steady state. Without --timings one frame is drawn.
    auto start = std::chrono::steady_clock::now();
    pelt::engine::render_offscreen(*ctx, renderer, target, gpu_mesh, *fur, frame, background,
                                   timings ? timers : pelt::engine::PassTimers{});
    const double first_frame_ms = ms_since(start);
    std::vector<double> frame_ms;
    std::vector<double> skin_ms;
    std::vector<double> shell_ms;
    if (timings) {
        for (uint32_t i = 0; i < frames; ++i) {
            start = std::chrono::steady_clock::now();
            pelt::engine::render_offscreen(*ctx, renderer, target, gpu_mesh, *fur, frame, background, timers);
            frame_ms.push_back(ms_since(start));
            skin_ms.push_back(skin_timer.last_ms());
            shell_ms.push_back(shells_timer.last_ms());
        }
    }
    const std::vector<std::byte> texels = pelt::engine::read_color(*ctx, target);
    const int validation_status = report_validation(ctx.get());
    if (validation_status != 0) {
        std::cerr << "pelt: render: validation reported problems; no output written\n";
        return validation_status;
    }
    if (extension == ".exr") {
        pelt::engine::write_exr(output, width, height, texels);
    } else {
        pelt::engine::write_png(output, width, height, pelt::engine::encode_srgb8(texels, width, height));
    }

    if (timings) {
        nlohmann::json j;
        j["device"] = ctx->device_name();
        j["frame_ms"] = median(frame_ms);
        const bool gpu_times = skin_timer.supported();
        j["passes"]["skin"]["gpu_ms"] = gpu_times ? nlohmann::json(median(skin_ms)) : nlohmann::json();
        j["passes"]["shells"]["gpu_ms"] =
            gpu_times && frame.shells > 0 ? nlohmann::json(median(shell_ms)) : nlohmann::json();
        j["frames"] = frames;
        j["first_frame_ms"] = first_frame_ms;
        j["size"] = {width, height};
        j["shells"] = frame.shells;
        j["max_shells"] = max_shells;
        j["lod"] = lod_pixels ? nlohmann::json(*lod_pixels) : nlohmann::json("off");
        j["shading"] = shading_name;
        j["evaluation"] = evaluation_name;
        j["opacity"] = opacity_name;
        j["storage"] = storage_name;
        j["axes"] = axes_name;
        if (!fur_cache.empty()) {
            j["cache"] = fur_cache;
        }
        std::cout << j.dump() << "\n";
    }
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    try {
        if (args.empty()) {
            std::cerr << usage_text;
            return 2;
        }
        const std::string command = args[0];
        args.erase(args.begin());
        if (command == "-h" || command == "--help" || command == "help") {
            std::cout << usage_text;
            return 0;
        }
        if (command == "bake") {
            return run_bake(args);
        }
        if (command == "info") {
            return run_info(args);
        }
        if (command == "sh") {
            return run_sh(args);
        }
        if (command == "render") {
            return run_render(args);
        }
        throw UsageError("unknown command '" + command + "'");
    } catch (const UsageError& e) {
        std::cerr << "pelt: " << e.what() << "\n(run 'pelt --help' for usage)\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "pelt: error: " << e.what() << "\n";
        return 1;
    }
}
