#include "pelt/bake/config.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <system_error>
#include <utility>

#include "pelt/bake/limits.h"
#include "pelt/core/error.h"
#include "pelt/core/files.h"
#include "pelt/core/json_nesting.h"

namespace pelt::bake {
namespace {

using nlohmann::json;

// Limits of the config reference: generous for real bakes, but they stop a typo from asking for
// terabytes of volume or hours of tracing before anything fails.
constexpr uint64_t max_axis = max_volume_axis;
constexpr uint64_t max_voxels = max_volume_voxels;
constexpr uint64_t max_planes = 64;
constexpr uint64_t max_coat_count = 1000000;
constexpr uint64_t max_hairs = 1000000;
constexpr uint64_t max_bands = 8;
// One invocation loops over all directions (transfer projection) or all candidates (ZH fit of one band):
// both stay inside shader_loop_budget (limits.h).
constexpr uint64_t max_directions = 32768;
constexpr uint64_t max_candidates = 32768;
constexpr float max_distance_limit = 1.0e6f;
// hair.tint.root_value and tip_value.
constexpr float min_tint_value = 1.0e-3f;
constexpr float max_tint_value = 1.0e3f;
constexpr uint64_t no_limit = std::numeric_limits<uint64_t>::max();

[[noreturn]] void fail(const std::string& key, const std::string& expected, const std::string& got) {
    throw Error("config: " + key + ": expected " + expected + ", got " + got);
}

// Like dump(), but spaced as people write JSON ("[0.2, 0.1]"); strings with broken UTF-8 (possible from a
// --set value) must not make the error path itself throw. Bounded whatever the value: containers more
// than `levels` deep print as [...] or {...}, and it stops adding once `text` is longer than `budget`
// (describe cuts it there), so neither its recursion nor its text grows with the input.
void spaced_dump(const json& value, int levels, size_t budget, std::string& text) {
    const auto dump = [](const json& item) {
        return item.dump(-1, ' ', false, json::error_handler_t::replace);
    };
    if (!value.is_array() && !value.is_object()) {
        text += dump(value);
        return;
    }
    const bool array = value.is_array();
    if (levels <= 0) {
        text += array ? "[...]" : "{...}";
        return;
    }
    text += array ? "[" : "{";
    bool first = true;
    for (const auto& item : value.items()) {
        if (text.size() > budget) {
            return;
        }
        text += first ? "" : ", ";
        first = false;
        if (!array) {
            text += dump(item.key()) + ": ";
        }
        spaced_dump(item.value(), levels - 1, budget, text);
    }
    text += array ? "]" : "}";
}

// A whole coat list pasted into a message would bury the point.
std::string describe(const json& value) {
    constexpr size_t max_length = 80;
    constexpr int max_levels = 8;
    std::string text;
    spaced_dump(value, max_levels, max_length, text);
    if (text.size() > max_length) {
        text = text.substr(0, max_length - 3) + "...";
    }
    return text;
}

std::string format_float(float value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

std::string format_range(const std::array<float, 2>& range) {
    return "[" + format_float(range[0]) + ", " + format_float(range[1]) + "]";
}

// The shortest decimal that reads back as the same float, so that to_json writes 0.004 rather than
// 0.004000000189989805; the fallback keeps the round trip exact if double rounding ever bites.
double tidy(float value) {
    char buffer[64];
    const auto written = std::to_chars(buffer, buffer + sizeof buffer, value);
    double shortest = 0.0;
    const auto read = std::from_chars(buffer, written.ptr, shortest);
    if (read.ec == std::errc() && static_cast<float>(shortest) == value) {
        return shortest;
    }
    return static_cast<double>(value);
}

json range_json(const std::array<float, 2>& range) {
    return json::array({tidy(range[0]), tidy(range[1])});
}

std::string join_key(const std::string& path, std::string_view key) {
    return path.empty() ? std::string(key) : path + "." + std::string(key);
}

const json* member(const json& object, std::string_view key) {
    const auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
}

// Rejects unknown keys, so that a misspelt key is an error instead of a silently ignored setting.
void check_object(const json& value, const std::string& path, std::initializer_list<std::string_view> known) {
    if (!value.is_object()) {
        fail(path, "an object", describe(value));
    }
    for (const auto& item : value.items()) {
        bool found = false;
        for (const std::string_view key : known) {
            found = found || item.key() == key;
        }
        if (!found) {
            std::string list;
            for (const std::string_view key : known) {
                list += (list.empty() ? "" : ", ") + std::string(key);
            }
            throw Error("config: unknown key '" + join_key(path, item.key()) + "' (known keys: " + list +
                        ")");
        }
    }
}

// Integers only: a float such as 2.0 or 2.5 is rejected rather than rounded, like a string would be.
uint64_t read_integer(const json& value, const std::string& key, uint64_t lo, uint64_t hi) {
    const std::string expected =
        hi == no_limit ? "an integer >= " + std::to_string(lo)
                       : "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!value.is_number_integer()) {
        fail(key, expected, describe(value));
    }
    if (!value.is_number_unsigned() && value.get<int64_t>() < 0) {
        fail(key, expected, describe(value));
    }
    const uint64_t result = value.get<uint64_t>();
    if (result < lo || result > hi) {
        fail(key, expected, describe(value));
    }
    return result;
}

uint32_t read_u32(const json& value, const std::string& key, uint64_t lo, uint64_t hi) {
    return static_cast<uint32_t>(read_integer(value, key, lo, hi));
}

// The value must stay finite once narrowed to float (1e39 is a fine double but not a float).
bool read_finite_float(const json& value, float& result) {
    if (!value.is_number()) {
        return false;
    }
    const double wide = value.get<double>();
    if (!std::isfinite(wide) || std::fabs(wide) > double(std::numeric_limits<float>::max())) {
        return false;
    }
    result = static_cast<float>(wide);
    return std::isfinite(result);
}

template <class Valid>
float read_float(const json& value, const std::string& key, const std::string& expected, Valid valid) {
    float result = 0.0f;
    if (!read_finite_float(value, result) || !valid(result)) {
        fail(key, expected, describe(value));
    }
    return result;
}

// Only the shape is checked here; the bounds depend on other keys and are checked on the resolved config.
std::array<float, 2> read_range(const json& value, const std::string& key) {
    const std::string expected = "[min, max] (two finite numbers)";
    std::array<float, 2> result{};
    if (!value.is_array() || value.size() != 2 || !read_finite_float(value[0], result[0]) ||
        !read_finite_float(value[1], result[1])) {
        fail(key, expected, describe(value));
    }
    return result;
}

std::string read_string(const json& value, const std::string& key) {
    if (!value.is_string()) {
        fail(key, "a string", describe(value));
    }
    try {
        // The config is written back into bake files as JSON, which needs valid UTF-8.
        (void)value.dump();
    } catch (const json::type_error&) {
        fail(key, "a UTF-8 string", describe(value));
    }
    return value.get<std::string>();
}

// The enum's names are its table's (next to its declaration in config.h), quoted as JSON strings.
template <class Enum, size_t N>
Enum read_enum(const json& value, const std::string& key, const EnumNames<Enum, N>& names) {
    if (value.is_string()) {
        if (const std::optional<Enum> item = enum_from_name(names, value.get_ref<const std::string&>())) {
            return *item;
        }
    }
    fail(key, "one of " + enum_name_list(names, "\"", ", "), describe(value));
}

template <class Enum, size_t N>
std::string enum_name(Enum value, const EnumNames<Enum, N>& names) {
    return std::string(enum_to_name(names, value));
}

std::array<uint32_t, 3> read_size(const json& value, const std::string& key) {
    const std::string expected = "[X, Y, Z] with integers in [1, " + std::to_string(max_axis) + "]";
    if (!value.is_array() || value.size() != 3) {
        fail(key, expected, describe(value));
    }
    std::array<uint32_t, 3> size{};
    uint64_t voxels = 1;
    for (size_t i = 0; i < 3; ++i) {
        const json& axis = value[i];
        if (!axis.is_number_integer() || (!axis.is_number_unsigned() && axis.get<int64_t>() < 0) ||
            axis.get<uint64_t>() < 1 || axis.get<uint64_t>() > max_axis) {
            fail(key, expected, describe(value));
        }
        size[i] = static_cast<uint32_t>(axis.get<uint64_t>());
        voxels *= size[i];
    }
    if (voxels > max_voxels) {
        fail(key, "[X, Y, Z] with X * Y * Z <= " + std::to_string(max_voxels), describe(value));
    }
    return size;
}

CoatConfig read_coat(const json& value, const std::string& key) {
    check_object(value, key, {"name", "count", "radius", "length", "curl"});
    CoatConfig coat;
    if (const json* v = member(value, "name")) {
        coat.name = read_string(*v, key + ".name");
    }
    if (const json* v = member(value, "count")) {
        coat.count = read_u32(*v, key + ".count", 0, max_coat_count);
    }
    if (const json* v = member(value, "radius")) {
        coat.radius = read_range(*v, key + ".radius");
    }
    if (const json* v = member(value, "length")) {
        coat.length = read_range(*v, key + ".length");
    }
    if (const json* v = member(value, "curl")) {
        coat.curl = read_range(*v, key + ".curl");
    }
    return coat;
}

void read_volume(const json& value, BakeConfig::Volume& volume) {
    check_object(value, "volume", {"size", "tile", "height", "planes"});
    const auto positive = [](float x) { return x > 0.0f; };
    if (const json* v = member(value, "size")) {
        volume.size = read_size(*v, "volume.size");
    }
    if (const json* v = member(value, "tile")) {
        volume.tile = read_float(*v, "volume.tile", "a finite number > 0", positive);
    }
    if (const json* v = member(value, "height")) {
        volume.height = read_float(*v, "volume.height", "a finite number > 0", positive);
    }
    if (const json* v = member(value, "planes")) {
        volume.planes = read_u32(*v, "volume.planes", 1, max_planes);
    }
}

void read_tint(const json& value, BakeConfig::Hair::Tint& tint) {
    check_object(value, "hair.tint", {"value_jitter", "hue_jitter", "root_value", "tip_value"});
    if (const json* v = member(value, "value_jitter")) {
        tint.value_jitter = read_float(*v, "hair.tint.value_jitter", "a number in [0, 1)",
                                       [](float x) { return x >= 0.0f && x < 1.0f; });
    }
    if (const json* v = member(value, "hue_jitter")) {
        tint.hue_jitter = read_float(*v, "hair.tint.hue_jitter", "a number of turns in [0, 0.5]",
                                     [](float x) { return x >= 0.0f && x <= 0.5f; });
    }
    // A value factor is a multiplier of the base colour: positive, and bounded so that every product of
    // the bake (jitter times gradient, coverage-weighted) stays a normal float and fits float16.
    const auto factor = [](float x) { return x >= min_tint_value && x <= max_tint_value; };
    const std::string factor_range =
        "a number in [" + format_float(min_tint_value) + ", " + format_float(max_tint_value) + "]";
    if (const json* v = member(value, "root_value")) {
        tint.root_value = read_float(*v, "hair.tint.root_value", factor_range, factor);
    }
    if (const json* v = member(value, "tip_value")) {
        tint.tip_value = read_float(*v, "hair.tint.tip_value", factor_range, factor);
    }
}

void read_hair(const json& value, BakeConfig::Hair& hair) {
    check_object(value, "hair", {"seed", "coats", "tint"});
    if (const json* v = member(value, "seed")) {
        hair.seed = read_integer(*v, "hair.seed", 0, no_limit);
    }
    if (const json* v = member(value, "coats")) {
        if (!v->is_array()) {
            fail("hair.coats", "an array of coat objects", describe(*v));
        }
        hair.coats.clear();
        for (size_t i = 0; i < v->size(); ++i) {
            hair.coats.push_back(read_coat((*v)[i], "hair.coats[" + std::to_string(i) + "]"));
        }
    }
    if (const json* v = member(value, "tint")) {
        read_tint(*v, hair.tint);
    }
}

void read_transfer(const json& value, BakeConfig::Transfer& transfer) {
    check_object(value, "transfer",
                 {"bands", "directions", "sampling", "seed", "extinction", "below", "min_transmittance",
                  "max_distance", "curvature", "skip_hidden", "direct_map"});
    if (const json* v = member(value, "bands")) {
        transfer.bands = read_u32(*v, "transfer.bands", 1, max_bands);
    }
    if (const json* v = member(value, "directions")) {
        transfer.directions = read_u32(*v, "transfer.directions", 1, max_directions);
    }
    if (const json* v = member(value, "sampling")) {
        transfer.sampling = read_enum(*v, "transfer.sampling", sampling_names);
    }
    if (const json* v = member(value, "seed")) {
        transfer.seed = read_integer(*v, "transfer.seed", 0, no_limit);
    }
    if (const json* v = member(value, "extinction")) {
        transfer.extinction =
            read_float(*v, "transfer.extinction", "a finite number >= 0", [](float x) { return x >= 0.0f; });
    }
    if (const json* v = member(value, "below")) {
        transfer.below = read_enum(*v, "transfer.below", below_names);
    }
    if (const json* v = member(value, "min_transmittance")) {
        transfer.min_transmittance = read_float(*v, "transfer.min_transmittance", "a number in [0, 1)",
                                                [](float x) { return x >= 0.0f && x < 1.0f; });
    }
    if (const json* v = member(value, "max_distance")) {
        transfer.max_distance = read_float(*v, "transfer.max_distance", "a number in (0, 1e6]",
                                           [](float x) { return x > 0.0f && x <= max_distance_limit; });
    }
    if (const json* v = member(value, "curvature")) {
        transfer.curvature = read_float(*v, "transfer.curvature", "a number in [0, 1] (fur length / radius)",
                                        [](float x) { return x >= 0.0f && x <= 1.0f; });
    }
    if (const json* v = member(value, "skip_hidden")) {
        if (!v->is_boolean()) {
            fail("transfer.skip_hidden", "true or false", describe(*v));
        }
        transfer.skip_hidden = v->get<bool>();
    }
    if (const json* v = member(value, "direct_map")) {
        transfer.direct_map = read_u32(*v, "transfer.direct_map", 0, max_direct_map);
        if (transfer.direct_map == 1) {
            fail("transfer.direct_map", "0 (no map) or 2 .. " + std::to_string(max_direct_map), "1");
        }
    }
}

void read_zh(const json& value, BakeConfig::Zh& zh) {
    check_object(value, "zh", {"mode", "candidates"});
    if (const json* v = member(value, "mode")) {
        zh.mode = read_enum(*v, "zh.mode", zh_mode_names);
    }
    if (const json* v = member(value, "candidates")) {
        zh.candidates = read_u32(*v, "zh.candidates", 1, max_candidates);
    }
}

// Checks that depend on more than one key, run on the resolved values: default coats must still fit a
// tile or height that the user changed.
void check_coats(const BakeConfig& config) {
    const float max_radius = config.volume.tile / 2.0f;
    const float height = config.volume.height;
    uint64_t hairs = 0;
    for (size_t i = 0; i < config.hair.coats.size(); ++i) {
        const CoatConfig& coat = config.hair.coats[i];
        const std::string key = "hair.coats[" + std::to_string(i) + "]";
        const auto& [r0, r1] = coat.radius;
        if (!(0.0f <= r0 && r0 <= r1 && r1 <= max_radius)) {
            fail(key + ".radius",
                 "[min, max] with 0 <= min <= max <= volume.tile / 2 = " + format_float(max_radius),
                 format_range(coat.radius));
        }
        const auto& [l0, l1] = coat.length;
        if (!(0.0f < l0 && l0 <= l1 && l1 <= height)) {
            fail(key + ".length", "[min, max] with 0 < min <= max <= volume.height = " + format_float(height),
                 format_range(coat.length));
        }
        const auto& [c0, c1] = coat.curl;
        if (!(0.0f <= c0 && c0 <= c1)) {
            fail(key + ".curl", "[min, max] with 0 <= min <= max", format_range(coat.curl));
        }
        hairs += coat.count;
    }
    if (hairs > max_hairs) {
        fail("hair.coats", "at most " + std::to_string(max_hairs) + " hairs in total", std::to_string(hairs));
    }
}

// One transfer ray is one shader invocation's loop: its step bound must fit the loop budget.
void check_transfer_steps(const BakeConfig& config) {
    const uint64_t steps = transfer_max_steps(config);
    if (steps > shader_loop_budget) {
        const double per_length = double(steps - 3) / config.transfer.max_distance;
        fail("transfer.max_distance",
             "a path of at most " + std::to_string(shader_loop_budget) + " voxel steps, i.e. <= " +
                 format_float(float(double(shader_loop_budget - 3) / per_length)) + " for this volume",
             format_float(config.transfer.max_distance) + " (" + std::to_string(steps) + " steps)");
    }
}

// The direct-light map holds M * M texels a voxel: the whole must stay within max_direct_map_texels.
void check_direct_map(const BakeConfig& config) {
    const uint64_t texels = config.voxel_count() * config.direct_map_texels();
    if (texels > max_direct_map_texels) {
        uint64_t fits = 0; // the largest M whose map fits this volume
        while ((fits + 1) * (fits + 1) * config.voxel_count() <= max_direct_map_texels) {
            ++fits;
        }
        fail("transfer.direct_map",
             "at most " + std::to_string(max_direct_map_texels) + " texels in all (voxels x M x M): for " +
                 std::to_string(config.voxel_count()) +
                 " voxels M <= " + std::to_string(fits < 2 ? 0 : fits) + " (0 bakes no map)",
             std::to_string(config.transfer.direct_map) + " (" + std::to_string(texels) + " texels)");
    }
    // The bake file holds a level's maps as one (X M) x (Y M) part beside each level's (bake_file.h), both
    // within max_volume_axis; the renderer's texture is as wide.
    const uint64_t m = config.transfer.direct_map;
    const auto& size = config.volume.size;
    if (m > 0 && (size[0] * m > max_axis || size[1] * m > max_axis || 2 * uint64_t(size[2]) > max_axis)) {
        fail("transfer.direct_map",
             "volume.size[0] and [1] times M at most " + std::to_string(max_axis) +
                 " and volume.size[2] at most " + std::to_string(max_axis / 2),
             std::to_string(m) + " for a " + std::to_string(size[0]) + " x " + std::to_string(size[1]) +
                 " x " + std::to_string(size[2]) + " volume");
    }
}

struct Assignment {
    std::vector<std::string> path;
    json value;
};

// The assignment as quoted in errors: up to 80 characters, so that a huge value does not flood them.
[[noreturn]] void bad_assignment(std::string_view assignment, const std::string& why) {
    constexpr size_t max_length = 80;
    const std::string shown = assignment.size() <= max_length
                                  ? std::string(assignment)
                                  : std::string(assignment.substr(0, max_length - 3)) + "...";
    throw Error("config: bad assignment '" + shown + "': " + why);
}

// A document built from path parts and the value nests at most max_json_depth levels.
void check_assignment_depth(std::string_view assignment, size_t path_parts, std::string_view value) {
    const std::string limit = "the limit is " + std::to_string(max_json_depth) +
                              " levels (path parts plus the value's arrays and objects)";
    if (path_parts > max_json_depth) {
        bad_assignment(assignment, "a path of " + std::to_string(path_parts) + " parts; " + limit);
    }
    const JsonNesting nesting = scan_json_nesting(value, max_json_depth - path_parts);
    if (nesting.too_deep_at != std::string_view::npos) {
        bad_assignment(assignment,
                       "nests more than " + std::to_string(max_json_depth) + " levels deep; " + limit);
    }
}

Assignment split_assignment(std::string_view assignment) {
    const size_t equals = assignment.find('=');
    if (equals == std::string_view::npos) {
        bad_assignment(assignment, "expected dotted.path=value");
    }
    const std::string_view path = assignment.substr(0, equals);
    const std::string_view text = assignment.substr(equals + 1);
    if (assignment.size() > max_json_bytes) {
        bad_assignment(assignment, std::to_string(assignment.size()) + " bytes; the limit is " +
                                       std::to_string(max_json_bytes) + " bytes");
    }
    if (path.empty()) {
        bad_assignment(assignment, "empty path");
    }
    Assignment result;
    size_t start = 0;
    while (true) {
        const size_t dot = path.find('.', start);
        const std::string_view part = path.substr(start, dot == std::string_view::npos ? dot : dot - start);
        if (part.empty()) {
            bad_assignment(assignment, "empty path component");
        }
        result.path.emplace_back(part);
        if (dot == std::string_view::npos) {
            break;
        }
        start = dot + 1;
    }
    // Bare words such as `random` are not JSON; taking them as strings spares the shell quoting.
    // json::accept and json::parse do not recurse; the depth check keeps later walks shallow.
    if (json::accept(text.begin(), text.end())) {
        check_assignment_depth(assignment, result.path.size(), text);
        result.value = json::parse(text.begin(), text.end());
    } else {
        check_assignment_depth(assignment, result.path.size(), {});
        result.value = std::string(text);
    }
    return result;
}

bool parse_index(const std::string& part, size_t& index) {
    if (part.empty() || part.find_first_not_of("0123456789") != std::string::npos) {
        return false;
    }
    const auto result = std::from_chars(part.data(), part.data() + part.size(), index);
    return result.ec == std::errc() && result.ptr == part.data() + part.size();
}

std::string join_parts(const std::vector<std::string>& parts, size_t count) {
    std::string joined;
    for (size_t i = 0; i < count; ++i) {
        joined += (i ? "." : "") + parts[i];
    }
    return joined;
}

void apply(json& doc, const Assignment& assignment, std::string_view text) {
    json* node = &doc;
    for (size_t i = 0; i < assignment.path.size(); ++i) {
        const std::string& part = assignment.path[i];
        if (node->is_array()) {
            size_t index = 0;
            if (!parse_index(part, index)) {
                bad_assignment(text, "'" + join_parts(assignment.path, i) + "' is an array and '" + part +
                                         "' is not an index");
            }
            if (index >= node->size()) {
                bad_assignment(text, "index " + part + " is out of range for '" +
                                         join_parts(assignment.path, i) + "' (" +
                                         std::to_string(node->size()) + " elements)");
            }
            node = &(*node)[index];
        } else if (node->is_object() || node->is_null()) {
            // A missing member starts as null and becomes an object on the next step.
            node = &(*node)[part];
        } else {
            bad_assignment(text, "'" + join_parts(assignment.path, i) + "' is a " + node->type_name() +
                                     ", not an object or array");
        }
    }
    *node = assignment.value;
}

// `--set hair.coats.1.count=50` without a config file means the default coat 1; creating an object for
// the missing list would instead fail, so the default array is copied in first. Objects need no such help
// since parse_config fills their missing keys.
void seed_default_arrays(json& doc, const std::vector<std::string>& path, const json& defaults) {
    json* node = &doc;
    const json* fallback = &defaults;
    for (size_t i = 0; i + 1 < path.size(); ++i) {
        const std::string& part = path[i];
        if (node->is_array() && fallback->is_array()) {
            size_t index = 0;
            if (!parse_index(part, index) || index >= node->size() || index >= fallback->size()) {
                return;
            }
            node = &(*node)[index];
            fallback = &(*fallback)[index];
        } else if ((node->is_object() || node->is_null()) && fallback->is_object()) {
            const json* next = member(*fallback, part);
            if (next == nullptr) {
                return;
            }
            if (!node->is_object() || !node->contains(part) || (*node)[part].is_null()) {
                if (next->is_array()) {
                    (*node)[part] = *next;
                } else if (next->is_object()) {
                    (*node)[part] = json::object();
                } else {
                    return;
                }
            }
            node = &(*node)[part];
            fallback = next;
        } else {
            return;
        }
    }
}

// nlohmann reports the byte offset of the offending character (1-based); editors want line and column.
std::pair<size_t, size_t> line_and_column(std::string_view text, size_t byte) {
    const size_t offset = std::min(byte == 0 ? 0 : byte - 1, text.size());
    size_t line = 1;
    size_t line_start = 0;
    for (size_t i = 0; i < offset; ++i) {
        if (text[i] == '\n') {
            ++line;
            line_start = i + 1;
        }
    }
    return {line, offset - line_start + 1};
}

// Drops nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 2: " prefix, whose
// position we give ourselves.
std::string parse_error_reason(const json::parse_error& error) {
    const std::string what = error.what();
    const size_t start = what.find("parse error");
    const size_t colon = start == std::string::npos ? std::string::npos : what.find(": ", start);
    return colon == std::string::npos ? what : what.substr(colon + 2);
}

} // namespace

nlohmann::json parse_json_input(std::string_view text, const std::string& source) {
    if (text.size() > max_json_bytes) {
        throw Error(source + ": " + std::to_string(text.size()) + " bytes; the limit is " +
                    std::to_string(max_json_bytes) + " bytes of JSON");
    }
    const JsonNesting nesting = scan_json_nesting(text, max_json_depth);
    if (nesting.too_deep_at != std::string_view::npos) {
        const auto [line, column] = line_and_column(text, nesting.too_deep_at + 1);
        throw Error(source + ": JSON nested more than " + std::to_string(max_json_depth) +
                    " levels deep at line " + std::to_string(line) + ", column " + std::to_string(column) +
                    " (the limit is " + std::to_string(max_json_depth) + " levels of arrays and objects)");
    }
    try {
        return json::parse(text.begin(), text.end());
    } catch (const json::parse_error& error) {
        const auto [line, column] = line_and_column(text, error.byte);
        throw Error(source + ": invalid JSON at line " + std::to_string(line) + ", column " +
                    std::to_string(column) + ": " + parse_error_reason(error));
    } catch (const json::out_of_range& error) {
        // A number beyond double (1e999): nlohmann names the number, not where it is.
        const std::string what = error.what();
        const size_t open = what.find('\'');
        const size_t close = open == std::string::npos ? open : what.find('\'', open + 1);
        const std::string number = close == std::string::npos ? "" : what.substr(open + 1, close - open - 1);
        const size_t at = number.empty() ? std::string_view::npos : text.find(number);
        const auto [line, column] = line_and_column(text, at == std::string_view::npos ? 0 : at + 1);
        throw Error(source + ": invalid JSON at line " + std::to_string(line) + ", column " +
                    std::to_string(column) + ": the number " +
                    (number.size() <= 40 ? number : number.substr(0, 37) + "...") +
                    " is out of range (a double holds up to about 1.8e308)");
    }
}

BakeConfig default_config() {
    BakeConfig config;
    CoatConfig under;
    under.name = "undercoat";
    under.count = 1500;
    under.radius = {0.004f, 0.008f};
    under.length = {0.15f, 0.25f};
    under.curl = {0.0f, 0.03f};
    CoatConfig over;
    over.name = "overcoat";
    over.count = 200;
    over.radius = {0.010f, 0.020f};
    over.length = {0.35f, 0.5f};
    over.curl = {0.02f, 0.08f};
    config.hair.coats = {under, over};
    return config;
}

BakeConfig parse_config(const nlohmann::json& doc) {
    if (!doc.is_object()) {
        throw Error("config: expected a JSON object at the top level, got " + describe(doc));
    }
    check_object(doc, "", {"volume", "hair", "transfer", "zh"});
    BakeConfig config = default_config();
    if (const json* v = member(doc, "volume")) {
        read_volume(*v, config.volume);
    }
    if (const json* v = member(doc, "hair")) {
        read_hair(*v, config.hair);
    }
    if (const json* v = member(doc, "transfer")) {
        read_transfer(*v, config.transfer);
    }
    if (const json* v = member(doc, "zh")) {
        read_zh(*v, config.zh);
    }
    check_coats(config);
    check_transfer_steps(config);
    check_direct_map(config);
    return config;
}

nlohmann::json to_json(const BakeConfig& config) {
    json coats = json::array();
    for (const CoatConfig& coat : config.hair.coats) {
        coats.push_back(json::object({
            {"name", coat.name},
            {"count", coat.count},
            {"radius", range_json(coat.radius)},
            {"length", range_json(coat.length)},
            {"curl", range_json(coat.curl)},
        }));
    }
    const auto& volume = config.volume;
    const auto& transfer = config.transfer;
    const auto& tint = config.hair.tint;
    return json::object({
        {"volume", json::object({
                       {"size", json::array({volume.size[0], volume.size[1], volume.size[2]})},
                       {"tile", tidy(volume.tile)},
                       {"height", tidy(volume.height)},
                       {"planes", volume.planes},
                   })},
        {"hair", json::object({
                     {"seed", config.hair.seed},
                     {"coats", coats},
                     {"tint", json::object({
                                  {"value_jitter", tidy(tint.value_jitter)},
                                  {"hue_jitter", tidy(tint.hue_jitter)},
                                  {"root_value", tidy(tint.root_value)},
                                  {"tip_value", tidy(tint.tip_value)},
                              })},
                 })},
        {"transfer", json::object({
                         {"bands", transfer.bands},
                         {"directions", transfer.directions},
                         {"sampling", enum_name(transfer.sampling, sampling_names)},
                         {"seed", transfer.seed},
                         {"extinction", tidy(transfer.extinction)},
                         {"below", enum_name(transfer.below, below_names)},
                         {"min_transmittance", tidy(transfer.min_transmittance)},
                         {"max_distance", tidy(transfer.max_distance)},
                         {"curvature", tidy(transfer.curvature)},
                         {"skip_hidden", transfer.skip_hidden},
                         {"direct_map", transfer.direct_map},
                     })},
        {"zh", json::object({
                   {"mode", enum_name(config.zh.mode, zh_mode_names)},
                   {"candidates", config.zh.candidates},
               })},
    });
}

void apply_override(nlohmann::json& doc, std::string_view assignment) {
    apply(doc, split_assignment(assignment), assignment);
}

BakeConfig load_config(const std::filesystem::path& file, std::span<const std::string> overrides) {
    json doc = json::object();
    if (!file.empty()) {
        std::string text;
        std::error_code ec;
        const uintmax_t bytes = std::filesystem::file_size(file, ec);
        if (!ec && bytes > max_json_bytes) {
            throw Error("config: '" + file.string() + "': " + std::to_string(bytes) +
                        " bytes; the limit is " + std::to_string(max_json_bytes) + " bytes of JSON");
        }
        try {
            text = read_file_text(file);
        } catch (const Error& error) {
            throw Error(std::string("config: ") + error.what());
        }
        doc = parse_json_input(text, "config: '" + file.string() + "'");
        if (!doc.is_object()) {
            throw Error("config: '" + file.string() + "': expected a JSON object at the top level, got " +
                        describe(doc));
        }
    }
    const json defaults = to_json(default_config());
    for (const std::string& text : overrides) {
        const Assignment assignment = split_assignment(text);
        seed_default_arrays(doc, assignment.path, defaults);
        apply(doc, assignment, text);
    }
    return parse_config(doc);
}

} // namespace pelt::bake
