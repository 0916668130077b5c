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

#include <glm/gtc/packing.hpp>
#include <nlohmann/json.hpp>

#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/error.h"

namespace {

constexpr const char* usage_text = R"(usage:
  pelt bake [CONFIG.json] [--set key=value]... [--volume DENSITY.exr] [--backend gpu|cpu]
            [--timings] [--validate] [--device NAME] -o OUT.exr
  pelt info FILE.exr
  pelt sh MAP.hdr|MAP.exr [--bands L] [--backend gpu|cpu] [--window none|hann|lanczos]
          [--validate] [--device NAME]
  pelt render [--mesh torus|sphere|plane|FILE] [--fur BAKE.exr] [--light DIR,RGB]... [--size WxH]
              [--shells N] [--fur-length L] [--tiling U,V] [--shading prt|fill] [--timings]
              [--validate] [--device NAME] -o OUT.png
  pelt --help

bake      synthesize the fur volume (or read --volume), bake SH transfer and ZH lobes, write OUT.exr
          (multi-part OpenEXR). Without CONFIG.json: the built-in default (the paper's setup).
  --set key=value   override a config key by dotted path (e.g. transfer.bands=4, volume.size=[64,64,16],
                    hair.coats.1.count=300); the value is JSON when it parses, else a string
  --volume FILE     bake transfer and lobes for a density volume (channel 'density', one part per level);
                    its size sets volume.size
  --backend B       gpu (default: compute shaders on the Vulkan device) or cpu (the CPU twin)
  --timings         print {"device", "backend", "stages": {stage: {"wall_ms", "gpu_ms"}}} as JSON on stdout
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
render    draw a mesh with shell fur, PRT-shaded, headless into OUT.png (docs/rendering.md "Shell renderer")
  --mesh M          torus (default), sphere, plane or a .gltf/.glb file
  --fur FILE        a bake file (default: bake the built-in default config on the GPU first)
  --light X,Y,Z,R,G,B  a directional light towards X,Y,Z of radiance R,G,B; repeatable; replaces the
                    built-in light from above the camera (the constant ambient 0.1 stays)
  --size WxH        image size (default 1024x768)
  --shells N        shell count (default 16; 0: the skin alone)
  --fur-length L    object-space length of the outermost shell's offset (default 0.1)
  --tiling U,V      fur tiles per unit of uv (default 32,12: about square tiles on the default torus)
  --shading S       prt (default) or fill (density only: the fill-rate floor)
  --timings         print {"device", "size", "shells", "first_frame_ms", "frame_ms"} as JSON on stdout
                    (frame_ms: median of 3 further frames, read-back included)
  --validate, --device NAME   as for bake
)";

struct UsageError : pelt::Error {
    using pelt::Error::Error;
};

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
    bool timings = false;
    bool validate = false;
    std::vector<std::string> positionals;
    const OptionSpec spec{{{"--volume", &volume_file},
                           {"--backend", &backend_name},
                           {"--device", &device},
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

    std::unique_ptr<pelt::gpu::Context> ctx;
    pelt::bake::BakeOptions options;
    options.backend = backend_name == "gpu" ? pelt::bake::Backend::gpu : pelt::bake::Backend::cpu;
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
    pelt::engine::Window window = pelt::engine::Window::none;
    if (window_name == "hann") {
        window = pelt::engine::Window::hann;
    } else if (window_name == "lanczos") {
        window = pelt::engine::Window::lanczos;
    } else if (window_name != "none") {
        throw UsageError("sh: --window expects none, hann or lanczos, got '" + window_name + "'");
    }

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
    std::vector<float> out;
    size_t start = 0;
    while (start <= text.size()) {
        const size_t end = std::min(text.find(',', start), text.size());
        const std::string part = text.substr(start, end - start);
        size_t used = 0;
        float v = 0.0f;
        try {
            v = std::stof(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (part.empty() || used != part.size() || !std::isfinite(v)) {
            throw UsageError("render: " + what + " expects " + std::to_string(count) +
                             " comma-separated numbers, got '" + text + "'");
        }
        out.push_back(v);
        start = end + 1;
    }
    if (out.size() != count) {
        throw UsageError("render: " + what + " expects " + std::to_string(count) +
                         " comma-separated numbers, got '" + text + "'");
    }
    return out;
}

uint32_t parse_count(const std::string& text, uint32_t min, uint32_t max, const std::string& what) {
    if (text.empty() || text.size() > 6 || text.find_first_not_of("0123456789") != std::string::npos ||
        std::stoul(text) < min || std::stoul(text) > max) {
        throw UsageError("render: " + what + " expects an integer in [" + std::to_string(min) + ", " +
                         std::to_string(max) + "], got '" + text + "'");
    }
    return uint32_t(std::stoul(text));
}

int run_render(const std::vector<std::string>& args) {
    std::string mesh_name = "torus";
    std::string fur_file;
    std::vector<std::string> light_texts;
    std::string size_text = "1024x768";
    std::string shells_text = "16";
    std::string length_text = "0.1";
    std::string tiling_text = "32,12";
    std::string shading_name = "prt";
    std::string output;
    std::string device;
    bool timings = false;
    bool validate = false;
    std::vector<std::string> positionals;
    const OptionSpec spec{{{"--mesh", &mesh_name},
                           {"--fur", &fur_file},
                           {"--size", &size_text},
                           {"--shells", &shells_text},
                           {"--fur-length", &length_text},
                           {"--tiling", &tiling_text},
                           {"--shading", &shading_name},
                           {"--device", &device},
                           {"-o", &output},
                           {"--output", &output}},
                          {{"--light", &light_texts}},
                          {{"--timings", &timings}, {"--validate", &validate}}};
    if (!parse_options("render", args, spec, positionals)) {
        return 0;
    }
    if (!positionals.empty()) {
        throw UsageError("render: unexpected argument '" + positionals[0] + "'");
    }
    if (output.empty()) {
        throw UsageError("render: missing -o OUT.png");
    }
    const size_t x = size_text.find('x');
    if (x == std::string::npos) {
        throw UsageError("render: --size expects WxH, got '" + size_text + "'");
    }
    const uint32_t width = parse_count(size_text.substr(0, x), 1, 16384, "--size width");
    const uint32_t height = parse_count(size_text.substr(x + 1), 1, 16384, "--size height");
    pelt::engine::Frame frame;
    frame.shells = parse_count(shells_text, 0, 1024, "--shells");
    frame.fur_length = parse_floats(length_text, 1, "--fur-length")[0];
    const std::vector<float> tiling = parse_floats(tiling_text, 2, "--tiling");
    frame.tiling = {tiling[0], tiling[1]};
    if (shading_name != "prt" && shading_name != "fill") {
        throw UsageError("render: --shading expects prt or fill, got '" + shading_name + "'");
    }
    frame.shading =
        shading_name == "fill" ? pelt::engine::ShellShading::fill : pelt::engine::ShellShading::prt;
    std::vector<std::vector<float>> lights;
    for (const std::string& text : light_texts) {
        lights.push_back(parse_floats(text, 6, "--light"));
    }
    check_output_directory(output);
    const bool builtin = mesh_name == "torus" || mesh_name == "sphere" || mesh_name == "plane";
    const pelt::engine::Mesh mesh =
        builtin ? pelt::engine::make_builtin(mesh_name) : pelt::engine::load_gltf(mesh_name);

    pelt::gpu::ContextOptions context_options;
    context_options.validation = validate;
    context_options.synchronization_validation = validate;
    context_options.device_filter = device;
    const std::unique_ptr<pelt::gpu::Context> ctx = pelt::gpu::Context::create(context_options);

    std::optional<pelt::engine::FurAsset> fur;
    if (fur_file.empty()) {
        pelt::bake::BakeOptions options;
        options.context = ctx.get();
        ProgressBar bar;
        options.progress = [&bar](const char* stage, double fraction) { bar.update(stage, fraction); };
        fur.emplace(*ctx, pelt::bake::bake(pelt::bake::default_config(), options));
    } else {
        fur.emplace(pelt::engine::FurAsset::load(*ctx, fur_file));
    }

    const uint32_t bands = fur->bands();
    if (lights.empty()) {
        frame.lighting = pelt::engine::default_lighting(bands);
    } else {
        frame.lighting = pelt::engine::constant_ambient(glm::vec3(0.1f), bands);
        for (const std::vector<float>& l : lights) {
            const pelt::engine::ShLighting d =
                pelt::engine::directional_light({l[0], l[1], l[2]}, {l[3], l[4], l[5]}, bands);
            for (size_t i = 0; i < d.coefficients.size(); ++i) {
                frame.lighting.coefficients[i] += d.coefficients[i];
            }
        }
    }

    const pelt::engine::MeshGpu gpu_mesh(*ctx, mesh);
    frame.view_projection = pelt::engine::orbit_view_projection(gpu_mesh.bounds_min(), gpu_mesh.bounds_max(),
                                                                float(width) / float(height));
    // Half-float colour, encoded to sRGB on the host: 8-bit linear would band in the dark fur.
    constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
    pelt::engine::ShellRenderer renderer(*ctx, color_format, VK_FORMAT_D32_SFLOAT);
    pelt::engine::OffscreenTarget target(*ctx, width, height, color_format);
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
    auto render = [&] {
        return pelt::engine::render_to_image(*ctx, renderer, target, gpu_mesh, *fur, frame, background);
    };
    auto ms_since = [](std::chrono::steady_clock::time_point start) {
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    };
    auto start = std::chrono::steady_clock::now();
    const std::vector<std::byte> texels = render();
    const double first_frame_ms = ms_since(start);
    std::vector<double> frame_ms;
    if (timings) {
        for (int i = 0; i < 3; ++i) {
            start = std::chrono::steady_clock::now();
            (void)render();
            frame_ms.push_back(ms_since(start));
        }
        std::sort(frame_ms.begin(), frame_ms.end());
    }
    const int validation_status = report_validation(ctx.get());
    if (validation_status != 0) {
        std::cerr << "pelt: render: validation reported problems; no output written\n";
        return validation_status;
    }

    const std::vector<std::byte> rgba8 = pelt::engine::encode_srgb8(texels, width, height);
    pelt::engine::write_png(output, width, height, rgba8);

    if (timings) {
        nlohmann::json j;
        j["device"] = ctx->device_name();
        j["size"] = {width, height};
        j["shells"] = frame.shells;
        j["first_frame_ms"] = first_frame_ms;
        j["frame_ms"] = frame_ms[1];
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
