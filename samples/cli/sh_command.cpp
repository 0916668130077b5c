// `pelt sh`: an environment map projected to SH lighting, printed as JSON (docs/lighting.md).
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "pelt/bake/bake.h"
#include "pelt/engine/lighting.h"
#include "pelt/gpu/context.h"

namespace pelt::cli {
namespace {

// The bands of shaders/common/sh.h, and the default: the paper's.
constexpr uint32_t max_sh_bands = 8;
constexpr uint32_t default_sh_bands = 5;

struct ShCommand {
    std::string map_file;
    uint32_t bands = default_sh_bands;
    bake::Backend backend = bake::Backend::gpu;
    engine::Window window = engine::Window::none;
    std::string device;
    bool validate = false;
};

std::optional<ShCommand> parse_sh(const std::vector<std::string>& args) {
    ShCommand c;
    std::vector<std::string> positionals;
    samples::CommandLine line("sh", usage_text);
    line.count("--bands", c.bands, 1, max_sh_bands);
    line.choice("--backend", c.backend, bake::backend_names);
    line.choice("--window", c.window, engine::window_names);
    line.option("--device", c.device);
    line.flag("--validate", c.validate);
    line.positionals(positionals);
    if (!line.parse(args)) {
        return std::nullopt;
    }
    if (positionals.size() > 1) {
        throw samples::UsageError("sh: more than one map ('" + positionals[0] + "' and '" + positionals[1] +
                                  "')");
    }
    if (positionals.empty() || positionals[0].empty()) {
        throw samples::UsageError("sh: missing MAP.hdr or MAP.exr");
    }
    c.map_file = positionals[0];
    return c;
}

} // namespace

int run_sh(const std::vector<std::string>& args) {
    const std::optional<ShCommand> c = parse_sh(args);
    if (!c) {
        return samples::exit_success;
    }
    const engine::EnvironmentMap map = engine::load_environment(c->map_file);
    std::unique_ptr<gpu::Context> ctx;
    engine::ShLighting lighting;
    if (c->backend == bake::Backend::gpu) {
        ctx = create_context(c->validate, c->device);
        lighting = engine::project_environment_gpu(*ctx, map, c->bands);
    } else {
        lighting = engine::project_environment_cpu(map, c->bands);
    }
    const int validation_status = report_validation(ctx.get());
    if (validation_status != samples::exit_success) {
        std::cerr << "pelt: sh: validation reported problems\n";
        return validation_status;
    }
    lighting = engine::apply_window(lighting, c->window);
    nlohmann::json coefficients = nlohmann::json::array();
    for (const glm::vec3& coefficient : lighting.coefficients) {
        coefficients.push_back({coefficient.r, coefficient.g, coefficient.b});
    }
    nlohmann::json j;
    j["bands"] = lighting.bands;
    j["coefficients"] = coefficients;
    std::cout << j.dump() << "\n";
    return samples::exit_success;
}

} // namespace pelt::cli
