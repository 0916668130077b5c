// `pelt bake`: the default config, a config file or a density volume baked into a bake file, through the
// bake cache with --cache (docs/bake.md).
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/cache.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/core/files.h"
#include "pelt/gpu/context.h"

namespace pelt::cli {
namespace {

using samples::UsageError;

struct BakeCommand {
    std::string config_file;
    std::vector<std::string> overrides;
    std::string volume_file;
    std::string output;
    bake::Backend backend = bake::Backend::gpu;
    std::string device;
    std::string cache_dir;
    bool timings = false;
    bool validate = false;
};

std::optional<BakeCommand> parse_bake(const std::vector<std::string>& args) {
    BakeCommand c;
    std::vector<std::string> positionals;
    samples::CommandLine line("bake", usage_text);
    line.list("--set", [&c](const std::string& text) { c.overrides.push_back(text); });
    line.option("--volume", c.volume_file);
    line.choice("--backend", c.backend, bake::backend_names);
    line.option("--device", c.device);
    line.option("--cache", c.cache_dir);
    line.option("-o,--output", c.output);
    line.flag("--timings", c.timings);
    line.flag("--validate", c.validate);
    line.positionals(positionals);
    if (!line.parse(args)) {
        return std::nullopt;
    }
    if (positionals.size() > 1) {
        throw UsageError("bake: more than one config file ('" + positionals[0] + "' and '" + positionals[1] +
                         "')");
    }
    if (!positionals.empty()) {
        c.config_file = positionals[0];
    }
    if (c.output.empty()) {
        throw UsageError("bake: missing -o OUT.exr");
    }
    samples::check_output_directory(c.output);
    return c;
}

nlohmann::json stage_json(const bake::StageTiming& t) {
    nlohmann::json j;
    j["wall_ms"] = t.wall_ms;
    if (t.gpu_ms) {
        j["gpu_ms"] = *t.gpu_ms;
    }
    return j;
}

std::string backend_name(const BakeCommand& c) {
    return std::string(enum_to_name(bake::backend_names, c.backend));
}

// With --cache: a hit copies the entry's verified bytes to the output, before any Vulkan object exists,
// and returns true.
bool copy_cached(const BakeCommand& c, bake::BakeCache& cache, const std::string& key) {
    const bake::CacheLookup found = cache.lookup(key);
    if (found.state == bake::CacheLookup::State::hit) {
        write_file_bytes(c.output, found.bytes);
        if (c.timings) {
            nlohmann::json j;
            j["backend"] = backend_name(c);
            j["cache"] = "hit";
            j["stages"] = nlohmann::json::object();
            std::cout << j.dump() << "\n";
        }
        return true;
    }
    if (found.state == bake::CacheLookup::State::corrupt) {
        std::cerr << "pelt: warning: " << found.problem << "; rebuilding it\n";
    }
    return false;
}

void print_bake_timings(const BakeCommand& c, const gpu::Context* ctx, const bake::BakeTimings& timings,
                        bool cached) {
    nlohmann::json j;
    j["device"] = ctx ? ctx->device_name() : cpu_device_name();
    j["backend"] = backend_name(c);
    nlohmann::json stages;
    if (timings.voxelize) {
        stages["voxelize"] = stage_json(*timings.voxelize);
    }
    stages["transfer"] = stage_json(timings.transfer);
    stages["zh_fit"] = stage_json(timings.zh_fit);
    if (timings.direct_map) {
        stages["direct_map"] = stage_json(*timings.direct_map);
    }
    j["stages"] = stages;
    if (cached) {
        j["cache"] = "miss";
    }
    std::cout << j.dump() << "\n";
}

} // namespace

int run_bake(const std::vector<std::string>& args) {
    std::optional<BakeCommand> parsed = parse_bake(args);
    if (!parsed) {
        return samples::exit_success;
    }
    BakeCommand& c = *parsed;
    std::optional<bake::DensityVolume> volume;
    if (!c.volume_file.empty()) {
        volume = bake::read_density_volume(c.volume_file);
        const auto& s = volume->size;
        c.overrides.push_back("volume.size=[" + std::to_string(s[0]) + "," + std::to_string(s[1]) + "," +
                              std::to_string(s[2]) + "]");
    }
    const bake::BakeConfig config = bake::load_config(c.config_file, c.overrides);

    std::optional<bake::BakeCache> cache;
    std::string key;
    if (!c.cache_dir.empty()) {
        cache.emplace(c.cache_dir);
        key = bake::bake_key(config, c.backend, volume ? &*volume : nullptr);
        if (copy_cached(c, *cache, key)) {
            return samples::exit_success;
        }
    }

    std::unique_ptr<gpu::Context> ctx;
    bake::BakeOptions options;
    options.backend = c.backend;
    if (options.backend == bake::Backend::gpu) {
        ctx = create_context(c.validate, c.device);
        options.context = ctx.get();
    }
    ProgressBar bar;
    options.progress = [&bar](const char* stage, double fraction) { bar.update(stage, fraction); };
    bake::BakeTimings stage_timings;
    const bake::BakeResult result = volume ? bake::bake_volume(config, *volume, options, &stage_timings)
                                           : bake::bake(config, options, &stage_timings);
    bar.finish();
    const int validation_status = report_validation(ctx.get());
    if (validation_status != samples::exit_success) {
        std::cerr << "pelt: bake: validation reported problems; no output written\n";
        return validation_status;
    }
    bake::write_bake_file(c.output, result);
    if (cache) {
        // The output is written; a cache that cannot keep it costs the next run a bake, not this one.
        try {
            cache->store(key, read_file_bytes(c.output));
        } catch (const Error& e) {
            std::cerr << "pelt: warning: bake cache: " << e.what() << "\n";
        }
    }
    if (c.timings) {
        print_bake_timings(c, ctx.get(), stage_timings, cache.has_value());
    }
    return samples::exit_success;
}

} // namespace pelt::cli
