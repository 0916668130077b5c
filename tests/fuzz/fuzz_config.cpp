// Fuzz target: the bake config, as `pelt bake CONFIG.json --set key=value...` reads it (load_config), and
// apply_override and parse_config on their own. The input is the config file's text, then `--set`
// assignments, each after a NUL byte; an input starting with NUL has no config file. A config that is
// accepted must come back unchanged through to_json and parse_config.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_input.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"

namespace {

void check_round_trip(const pelt::bake::BakeConfig& config) {
    const nlohmann::json resolved = pelt::bake::to_json(config);
    pelt::fuzz::require(pelt::bake::to_json(pelt::bake::parse_config(resolved)) == resolved,
                        "parse_config(to_json(config)) == config");
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view input(reinterpret_cast<const char*>(data), size);
    const size_t file_end = input.find('\0');
    std::vector<std::string> overrides;
    for (size_t start = file_end; start != std::string_view::npos && start < input.size();) {
        const size_t next = input.find('\0', start + 1);
        overrides.emplace_back(
            input.substr(start + 1, next == std::string_view::npos ? next : next - start - 1));
        start = next;
    }
    std::filesystem::path file;
    if (file_end != 0) {
        file = pelt::fuzz::input_file("config.json", data, std::min(size, file_end));
    }
    try {
        check_round_trip(pelt::bake::load_config(file, overrides));
    } catch (const pelt::Error&) {
    }
    // The same assignments through the public apply_override, on an empty document.
    nlohmann::json doc = nlohmann::json::object();
    try {
        for (const std::string& assignment : overrides) {
            pelt::bake::apply_override(doc, assignment);
        }
        check_round_trip(pelt::bake::parse_config(doc));
    } catch (const pelt::Error&) {
    }
    return 0;
}
