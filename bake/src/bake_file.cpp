#include "pelt/bake/bake_file.h"

#include <cmath>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <system_error>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "pelt/bake/direct_map.h"
#include "pelt/core/error.h"
#include "pelt/core/exr_header.h"
#include "pelt/core/files.h"

namespace pelt::bake {
namespace {

namespace fs = std::filesystem;

constexpr const char* conventions_text =
    "real SH, Condon-Shortley phase, index l*l+l+m; lobe SH = g*Y_lm(axis); axes unit vectors in the "
    "tangent frame (x=+u, y=+v, z=normal), upper hemisphere; level 0 at the skin; voxel (x,y,k) = pixel "
    "(x,y) of part k";

// The layout of one voxel in the file: density, the SH coefficients, then the lobe floats in the order
// BakeResult keeps them, so that channel c of the pixel is value c of the voxel.
std::vector<std::string> channel_names(uint32_t bands) {
    std::vector<std::string> names{"density"};
    for (uint32_t i = 0; i < bands * bands; ++i) {
        names.push_back("sh." + std::to_string(i));
    }
    names.push_back("zh.0.g");
    for (uint32_t l = 1; l < bands; ++l) {
        for (const char* component : {"g", "x", "y", "z"}) {
            names.push_back("zh." + std::to_string(l) + "." + component);
        }
    }
    return names;
}

// The tint's channels (docs/bake.md "File format"), after the others when the bake has a tint; then the
// hair direction's when it has one.
constexpr const char* tint_value_channel = "tint.value";
constexpr const char* tint_hue_channel = "tint.hue";
constexpr const char* direction_x_channel = "direction.x";
constexpr const char* direction_y_channel = "direction.y";
// The direct-light map's parts (format version 4): "direct.<k>", one half-float channel.
constexpr const char* direct_map_part_prefix = "direct.";
constexpr const char* direct_map_channel = "T";

std::vector<std::string> channel_names(const BakeResult& bake) {
    std::vector<std::string> names = channel_names(bake.config.transfer.bands);
    if (bake.has_tint()) {
        names.push_back(tint_value_channel);
        names.push_back(tint_hue_channel);
    }
    if (bake.has_direction()) {
        names.push_back(direction_x_channel);
        names.push_back(direction_y_channel);
    }
    return names;
}

std::string voxel_text(uint64_t v, const BakeConfig& config) {
    const uint64_t x = config.volume.size[0];
    const uint64_t y = config.volume.size[1];
    return "(" + std::to_string(v % x) + ", " + std::to_string(v / x % y) + ", " +
           std::to_string(v / (x * y)) + ")";
}

// What a tint must be (bake_result.h): a finite value > 0 and a finite hue with |hue| <= 0.5. Empty when
// it is, else what is wrong.
std::string tint_problem(float value, float hue) {
    if (!(value > 0.0f) || !std::isfinite(value)) {
        return "tint value " + std::to_string(value) + "; expected a finite value > 0";
    }
    if (!(std::abs(hue) <= 0.5f)) {
        return "tint hue " + std::to_string(hue) + "; expected a finite hue in [-0.5, 0.5] turns";
    }
    return {};
}

// What a hair direction must be (is_hair_direction, bake_result.h). Empty when it is, else what is wrong.
std::string direction_problem(float x, float y) {
    if (!is_hair_direction(x, y)) {
        return "hair direction (" + std::to_string(x) + ", " + std::to_string(y) +
               "); expected the finite x and y of a unit vector, x^2 + y^2 <= 1";
    }
    return {};
}

// An optional pair of per-voxel channels (the tint, the hair direction): their names, the BakeResult array
// they fill (2 floats per voxel), the check of one voxel's pair and what `pelt info` says without them.
struct ChannelPair {
    const char* what;
    const char* absent;
    const char* first;
    const char* second;
    std::vector<float> BakeResult::*values;
    std::string (*problem)(float, float);
};

constexpr ChannelPair channel_pairs[] = {
    {"tint", "none (neutral)", tint_value_channel, tint_hue_channel, &BakeResult::tint, tint_problem},
    {"hair direction", "none (straight up)", direction_x_channel, direction_y_channel, &BakeResult::direction,
     direction_problem},
};

// What a voxel's other values must be: a finite density >= 0 (like a density volume's) and finite SH and
// lobe values; `columns` and `names` are the voxel layout's (channel_names). Empty when they are, else what
// is wrong.
std::string voxel_problem(const float* pixel, const std::vector<int>& columns,
                          const std::vector<std::string>& names) {
    const float density = pixel[columns[0]];
    if (!(density >= 0.0f) || !std::isfinite(density)) {
        return "density " + std::to_string(density) + "; expected a finite value >= 0";
    }
    for (size_t c = 1; c < columns.size(); ++c) {
        const float value = pixel[columns[c]];
        if (!std::isfinite(value)) {
            return names[c] + " " + std::to_string(value) + "; expected a finite value";
        }
    }
    return {};
}

std::string or_unknown(std::string message) {
    return message.empty() ? "unknown OpenImageIO error" : message;
}

std::string oiio_error() {
    return or_unknown(OIIO::geterror());
}

// A bake file's or density volume's parts as the headers declare them (pelt/core/exr_header.h), checked
// before OpenEXR reads them: each a level of at most max_volume_axis pixels a side, at most max_volume_axis
// of them.
void check_levels(const std::vector<ExrPartHeader>& parts, const fs::path& path) {
    if (parts.size() > max_volume_axis) {
        throw Error(quoted(path) + ": has " + std::to_string(parts.size()) + " parts; a volume has at most " +
                    std::to_string(max_volume_axis) + " levels");
    }
    for (size_t k = 0; k < parts.size(); ++k) {
        if (uint64_t(parts[k].width) > max_volume_axis || uint64_t(parts[k].height) > max_volume_axis) {
            throw Error(quoted(path) + ": part " + std::to_string(k) + " is " +
                        std::to_string(parts[k].width) + " x " + std::to_string(parts[k].height) +
                        " pixels; a level is at most " + std::to_string(max_volume_axis) + " a side");
        }
    }
}

// OpenImageIO's OpenEXR reader alone, on `name` or through `proxy`: ImageInput::open would try every other
// reader it has (DICOM and camera raw among them) on a file this one refuses.
std::unique_ptr<OIIO::ImageInput> open_openexr(const fs::path& name, OIIO::Filesystem::IOProxy* proxy) {
    auto input = OIIO::ImageInput::create("openexr");
    if (!input) {
        throw Error(quoted(name) + ": cannot open: " + oiio_error());
    }
    OIIO::ImageSpec spec;
    if ((proxy != nullptr && !input->set_ioproxy(proxy)) || !input->open(name.string(), spec)) {
        throw Error(quoted(name) + ": cannot open: " + or_unknown(input->geterror()));
    }
    return input;
}

// The limits of volume.size for a density volume, from its headers before anything is allocated.
void check_volume_size(int64_t width, int64_t height, size_t levels, const fs::path& path) {
    const bool fits = width >= 1 && height >= 1 && uint64_t(width) <= max_volume_axis &&
                      uint64_t(height) <= max_volume_axis && levels <= max_volume_axis &&
                      uint64_t(width) * uint64_t(height) * levels <= max_volume_voxels;
    if (!fits) {
        throw Error(quoted(path) + ": a density volume of " + std::to_string(width) + " x " +
                    std::to_string(height) + " x " + std::to_string(levels) + " voxels; the limit is " +
                    std::to_string(max_volume_axis) + " an axis and " + std::to_string(max_volume_voxels) +
                    " in all");
    }
}

// A bake file (or, with `density_volume`, a density volume) checked from its headers, then opened.
std::unique_ptr<OIIO::ImageInput> open_exr(const fs::path& path, bool density_volume = false) {
    std::error_code ec;
    if (!fs::exists(path, ec)) {
        throw Error(quoted(path) + ": no such file");
    }
    if (fs::is_directory(path, ec)) {
        throw Error(quoted(path) + ": is a directory, not an OpenEXR file");
    }
    const std::vector<ExrPartHeader> parts = read_exr_headers(path, quoted(path));
    if (density_volume) {
        check_volume_size(parts[0].width, parts[0].height, parts.size(), path);
    }
    check_levels(parts, path);
    return open_openexr(path, nullptr);
}

// Every part in file order; seek_subimage is the portable way to count them.
std::vector<OIIO::ImageSpec> read_specs(OIIO::ImageInput& input, const fs::path& path) {
    std::vector<OIIO::ImageSpec> specs;
    while (input.seek_subimage(static_cast<int>(specs.size()), 0)) {
        const OIIO::ImageSpec& spec = input.spec();
        if (spec.deep) {
            throw Error(quoted(path) + ": part " + std::to_string(specs.size()) + " is a deep image");
        }
        specs.push_back(spec);
    }
    (void)input.geterror(); // seeking past the last part records an error that is not one
    if (specs.empty()) {
        throw Error(quoted(path) + ": has no image parts");
    }
    return specs;
}

std::string list_channels(const OIIO::ImageSpec& spec) {
    std::string list;
    for (const std::string& name : spec.channelnames) {
        list += (list.empty() ? "" : ", ") + name;
    }
    return list;
}

// OpenEXR keeps channels sorted by name (sh.10 before sh.2), so positions in the file mean nothing.
int find_channel(const OIIO::ImageSpec& spec, const std::string& name, const fs::path& path, int part) {
    const auto it = std::find(spec.channelnames.begin(), spec.channelnames.end(), name);
    if (it == spec.channelnames.end()) {
        throw Error(quoted(path) + ": part " + std::to_string(part) + " has no '" + name +
                    "' channel (channels: " + list_channels(spec) + ")");
    }
    return static_cast<int>(it - spec.channelnames.begin());
}

// The columns of a channel pair in a part: both or neither (a file written without them, which reads as
// the neutral value); one without the other is an error.
std::optional<std::array<int, 2>> find_pair_channels(const OIIO::ImageSpec& spec, const ChannelPair& pair,
                                                     const fs::path& path, int part) {
    const auto has = [&](const char* name) {
        return std::find(spec.channelnames.begin(), spec.channelnames.end(), name) != spec.channelnames.end();
    };
    if (!has(pair.first) && !has(pair.second)) {
        return std::nullopt;
    }
    return std::array<int, 2>{find_channel(spec, pair.first, path, part),
                              find_channel(spec, pair.second, path, part)};
}

// Checks and appends a channel pair of `count` pixels (interleaved, `stride` floats) of part k to its
// array of `bake`, the first of them voxel `first`.
void append_pair(BakeResult& bake, const ChannelPair& pair, const float* pixels, size_t count, size_t stride,
                 const std::array<int, 2>& columns, uint32_t k, uint64_t first, const fs::path& path) {
    std::vector<float>& values = bake.*pair.values;
    for (size_t i = 0; i < count; ++i) {
        const float* pixel = pixels + i * stride;
        const float a = pixel[columns[0]];
        const float b = pixel[columns[1]];
        const std::string problem = pair.problem(a, b);
        if (!problem.empty()) {
            throw Error(quoted(path) + ": part " + std::to_string(k) + " (level." + std::to_string(k) +
                        "), voxel " + voxel_text(first + i, bake.config) + " has " + problem);
        }
        values.push_back(a);
        values.push_back(b);
    }
}

// The most bytes one strip of a part takes as float32 while it is read.
constexpr size_t max_strip_bytes = size_t(1) << 24;

// Calls rows(y0, y1, pixels) for the strips of rows [y0, y1) of one part in order, all channels as
// interleaved float32 whatever the stored pixel type. Read a strip at a time, so that memory grows with
// the pixels the file holds, not with what its header declares (a small file may declare 4096 x 4096
// pixels of a hundred channels). A tiled part is read a row of tiles at a time.
template <typename Rows>
void for_each_strip(OIIO::ImageInput& input, const OIIO::ImageSpec& spec, int part, const fs::path& path,
                    const Rows& rows) {
    const size_t row_bytes = size_t(spec.width) * size_t(spec.nchannels) * sizeof(float);
    const bool tiled = spec.tile_width > 0;
    const int strip = tiled
                          ? std::max(spec.tile_height, 1)
                          : int(std::clamp<size_t>(max_strip_bytes / std::max<size_t>(row_bytes, 1), 1, 32));
    if (tiled && row_bytes * size_t(strip) > max_strip_bytes) {
        throw Error(quoted(path) + ": part " + std::to_string(part) + " has tiles of " +
                    std::to_string(spec.tile_height) + " rows: a row of tiles takes " +
                    std::to_string(row_bytes * size_t(strip)) + " bytes as float; the limit is " +
                    std::to_string(max_strip_bytes));
    }
    // Left uninitialised: the reader fills it, and a file that fails early costs no zero-filled pages.
    const auto pixels = std::make_unique_for_overwrite<float[]>(
        size_t(spec.width) * size_t(std::min(strip, spec.height)) * size_t(spec.nchannels));
    for (int y0 = 0; y0 < spec.height; y0 += strip) {
        const int y1 = y0 + std::min(strip, spec.height - y0);
        const bool read =
            tiled ? input.read_tiles(part, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y1, spec.z,
                                     spec.z + 1, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.get())
                  : input.read_scanlines(part, 0, spec.y + y0, spec.y + y1, spec.z, 0, spec.nchannels,
                                         OIIO::TypeDesc::FLOAT, pixels.get());
        if (!read) {
            throw Error(quoted(path) + ": cannot read part " + std::to_string(part) + ": " +
                        or_unknown(input.geterror()));
        }
        rows(y0, y1, pixels.get());
    }
}

void check_sizes(const BakeResult& bake, const fs::path& path) {
    const BakeConfig& config = bake.config;
    const uint64_t voxels = config.voxel_count();
    const auto check = [&](const char* what, size_t actual, uint64_t expected) {
        if (actual != expected) {
            throw Error("cannot write " + quoted(path) + ": " + what + " has " + std::to_string(actual) +
                        " values, expected " + std::to_string(expected) + " for the config");
        }
    };
    check("density", bake.density.size(), voxels);
    check("sh", bake.sh.size(), voxels * config.coeff_count());
    check("lobes", bake.lobes.size(), voxels * config.lobe_floats());
    check("direct_map", bake.direct_map.size(), voxels * config.direct_map_texels());
    for (size_t i = 0; i < bake.direct_map.size(); ++i) {
        const float t = bake.direct_map[i];
        if (!(t >= 0.0f && t <= 1.0f) || direct_map_round(t) != t) {
            throw Error("cannot write " + quoted(path) + ": direct_map value " + std::to_string(i) + " is " +
                        std::to_string(t) + "; expected a half float in [0, 1]");
        }
    }
    for (const ChannelPair& pair : channel_pairs) {
        const std::vector<float>& values = bake.*pair.values;
        if (values.empty()) {
            continue;
        }
        check(pair.what, values.size(), voxels * 2);
        for (uint64_t v = 0; v < voxels; ++v) {
            const std::string problem = pair.problem(values[2 * v], values[2 * v + 1]);
            if (!problem.empty()) {
                throw Error("cannot write " + quoted(path) + ": voxel " + voxel_text(v, config) + " has " +
                            problem);
            }
        }
    }
}

void write_parts(const fs::path& temporary, const BakeResult& bake) {
    const BakeConfig& config = bake.config;
    const uint32_t X = config.volume.size[0];
    const uint32_t Y = config.volume.size[1];
    const uint32_t Z = config.volume.size[2];
    const uint32_t coeffs = config.coeff_count();
    const uint32_t lobe_floats = config.lobe_floats();
    const std::vector<std::string> names = channel_names(bake);
    const int channels = static_cast<int>(names.size());
    const std::string config_text = to_json(config).dump();

    std::vector<OIIO::ImageSpec> specs;
    for (uint32_t k = 0; k < Z; ++k) {
        OIIO::ImageSpec spec(static_cast<int>(X), static_cast<int>(Y), channels, OIIO::TypeDesc::FLOAT);
        spec.channelnames = names;
        spec.attribute("name", "level." + std::to_string(k));
        spec.attribute("compression", "zip");
        spec.attribute("pelt:format_version", bake_format_version);
        spec.attribute("pelt:config", config_text);
        spec.attribute("pelt:conventions", conventions_text);
        spec.attribute("pelt:level", static_cast<int>(k));
        specs.push_back(std::move(spec));
    }
    const uint32_t M = config.transfer.direct_map;
    for (uint32_t k = 0; k < Z && M > 0; ++k) {
        OIIO::ImageSpec spec(static_cast<int>(X * M), static_cast<int>(Y * M), 1, OIIO::TypeDesc::HALF);
        spec.channelnames = {direct_map_channel};
        // The parts of a multi-part file share one display window: the levels' X x Y.
        spec.full_width = static_cast<int>(X);
        spec.full_height = static_cast<int>(Y);
        spec.attribute("name", direct_map_part_prefix + std::to_string(k));
        spec.attribute("compression", "zip");
        spec.attribute("pelt:level", static_cast<int>(k));
        specs.push_back(std::move(spec));
    }
    const int parts = static_cast<int>(specs.size());

    auto output = OIIO::ImageOutput::create(temporary.string());
    if (!output) {
        throw Error(oiio_error());
    }
    if (parts > 1 && !output->supports("multiimage")) {
        throw Error(std::string("the ") + output->format_name() + " writer cannot write multi-part files");
    }
    if (!output->open(temporary.string(), parts, specs.data())) {
        throw Error(or_unknown(output->geterror()));
    }
    std::vector<float> pixels(size_t(X) * Y * size_t(channels));
    for (uint32_t k = 0; k < Z; ++k) {
        if (k > 0 && !output->open(temporary.string(), specs[k], OIIO::ImageOutput::AppendSubimage)) {
            throw Error(or_unknown(output->geterror()));
        }
        for (uint32_t y = 0; y < Y; ++y) {
            for (uint32_t x = 0; x < X; ++x) {
                const size_t voxel = (size_t(k) * Y + y) * X + x;
                float* pixel = pixels.data() + (size_t(y) * X + x) * size_t(channels);
                pixel[0] = bake.density[voxel];
                std::copy_n(bake.sh.data() + voxel * coeffs, coeffs, pixel + 1);
                std::copy_n(bake.lobes.data() + voxel * lobe_floats, lobe_floats, pixel + 1 + coeffs);
                float* extra = pixel + 1 + coeffs + lobe_floats;
                for (const ChannelPair& pair : channel_pairs) {
                    const std::vector<float>& values = bake.*pair.values;
                    if (!values.empty()) {
                        std::copy_n(values.data() + voxel * 2, 2, extra);
                        extra += 2;
                    }
                }
            }
        }
        if (!output->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) {
            throw Error(or_unknown(output->geterror()));
        }
    }
    // Part Z + k: level k's maps in the renderer's texture layout (direct_map_level_image).
    for (uint32_t k = 0; k < Z && M > 0; ++k) {
        if (!output->open(temporary.string(), specs[Z + k], OIIO::ImageOutput::AppendSubimage)) {
            throw Error(or_unknown(output->geterror()));
        }
        const std::vector<float> texels = direct_map_level_image(bake, k);
        if (!output->write_image(OIIO::TypeDesc::FLOAT, texels.data())) {
            throw Error(or_unknown(output->geterror()));
        }
    }
    if (!output->close()) {
        throw Error(or_unknown(output->geterror()));
    }
}

// Whether two float arrays hold the same bits (a NaN equals itself; the file keeps every bit).
bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

// Reads the temporary back with the reader (which checks every value) and compares what it holds with
// `bake`: OpenImageIO's writers do not report every failed write (a full disk), so a file is trusted only
// once it reads back as what was meant.
void verify_written(const fs::path& temporary, const BakeResult& bake) {
    const BakeResult back = read_bake_file(temporary);
    const std::pair<const char*, bool> checks[] = {
        {"config", to_json(back.config) == to_json(bake.config)},
        {"density", same_bits(back.density, bake.density)},
        {"SH", same_bits(back.sh, bake.sh)},
        {"lobes", same_bits(back.lobes, bake.lobes)},
        {"tint", same_bits(back.tint, bake.tint)},
        {"hair direction", same_bits(back.direction, bake.direction)},
        {"direct-light map", same_bits(back.direct_map, bake.direct_map)},
    };
    for (const auto& [what, same] : checks) {
        if (!same) {
            throw Error("the file read back holds a different " + std::string(what) + " than was written");
        }
    }
}

struct ChannelStats {
    float min = std::numeric_limits<float>::infinity();
    float max = -std::numeric_limits<float>::infinity();
    double sum = 0.0;
    uint64_t count = 0;

    void add(float value) {
        min = std::min(min, value);
        max = std::max(max, value);
        sum += value;
        ++count;
    }
};

std::string format_stats(const std::string& name, const ChannelStats& stats) {
    char line[160];
    std::snprintf(line, sizeof line, "  %-10s min %-12.6g max %-12.6g mean %.6g\n", name.c_str(), stats.min,
                  stats.max, stats.count ? stats.sum / double(stats.count) : 0.0);
    return line;
}

} // namespace

void write_bake_file(const std::filesystem::path& path, const BakeResult& bake) {
    check_sizes(bake, path);
    try {
        // A config that cannot be parsed back would make the file unreadable by read_bake_file.
        (void)parse_config(to_json(bake.config));
    } catch (const Error& error) {
        throw Error("cannot write " + quoted(path) + ": invalid config: " + error.what());
    }
    write_atomically(
        path, [&](const fs::path& temporary) { write_parts(temporary, bake); },
        [&](const fs::path& temporary) { verify_written(temporary, bake); });
}

namespace {

// The file's pelt:format_version, one this build reads.
int format_version(const OIIO::ImageSpec& first, const fs::path& path) {
    const OIIO::ParamValue* version = first.find_attribute("pelt:format_version", OIIO::TypeDesc::INT);
    if (version == nullptr) {
        throw Error(quoted(path) + ": not a Pelt bake file (no pelt:format_version attribute)");
    }
    const int number = version->get_int();
    if (number < bake_format_oldest_readable || number > bake_format_version) {
        throw Error(quoted(path) + ": unsupported bake format version " + std::to_string(number) +
                    " (this build reads versions " + std::to_string(bake_format_oldest_readable) + " to " +
                    std::to_string(bake_format_version) + ")");
    }
    return number;
}

// Checks and appends the voxels of `count` pixels of part k (interleaved, `stride` floats; `columns` and
// `names` the voxel layout's) to the density, SH and lobes, the first of them voxel `first`.
void append_voxels(BakeResult& bake, const float* pixels, size_t count, size_t stride,
                   const std::vector<int>& columns, const std::vector<std::string>& names, uint32_t k,
                   uint64_t first, const fs::path& path) {
    const uint32_t coeffs = bake.config.coeff_count();
    const uint32_t lobe_floats = bake.config.lobe_floats();
    for (size_t i = 0; i < count; ++i) {
        const float* pixel = pixels + i * stride;
        const std::string problem = voxel_problem(pixel, columns, names);
        if (!problem.empty()) {
            throw Error(quoted(path) + ": part " + std::to_string(k) + " (level." + std::to_string(k) +
                        "), voxel " + voxel_text(first + i, bake.config) + " has " + problem);
        }
        bake.density.push_back(pixel[columns[0]]);
        for (uint32_t c = 0; c < coeffs; ++c) {
            bake.sh.push_back(pixel[columns[1 + c]]);
        }
        for (uint32_t l = 0; l < lobe_floats; ++l) {
            bake.lobes.push_back(pixel[columns[1 + coeffs + l]]);
        }
    }
}

// The direct-light map from parts Z .. 2Z - 1 (write_parts' layout), each checked against the config before
// it is read and every value checked as it arrives.
void read_direct_map(OIIO::ImageInput& input, const std::vector<OIIO::ImageSpec>& specs, BakeResult& bake,
                     const fs::path& path) {
    const BakeConfig& config = bake.config;
    const uint32_t X = config.volume.size[0];
    const uint32_t Y = config.volume.size[1];
    const uint32_t Z = config.volume.size[2];
    const uint32_t M = config.transfer.direct_map;
    // Filled in voxel order as the rows arrive: rows b of every voxel of row j, for every j.
    std::vector<float> level;
    for (uint32_t k = 0; k < Z; ++k) {
        const OIIO::ImageSpec& spec = specs[Z + k];
        const int part = static_cast<int>(Z + k);
        const std::string name = direct_map_part_prefix + std::to_string(k);
        const std::string stored = std::string(spec.get_string_attribute("name"));
        if (stored != name || spec.width != int(X * M) || spec.height != int(Y * M) || spec.depth != 1) {
            throw Error(quoted(path) + ": part " + std::to_string(part) + " is '" + stored + "', " +
                        std::to_string(spec.width) + " x " + std::to_string(spec.height) +
                        " pixels; expected '" + name + "', " + std::to_string(X * M) + " x " +
                        std::to_string(Y * M) + " (volume.size times transfer.direct_map)");
        }
        const size_t column = size_t(find_channel(spec, direct_map_channel, path, part));
        const size_t stride = size_t(spec.nchannels);
        level.clear();
        for_each_strip(input, spec, part, path, [&](int y0, int y1, const float* pixels) {
            for (size_t i = 0; i < size_t(y1 - y0) * X * M; ++i) {
                const float t = pixels[i * stride + column];
                if (!(t >= 0.0f && t <= 1.0f)) {
                    const size_t at = size_t(y0) * X * M + i;
                    throw Error(quoted(path) + ": part " + std::to_string(part) + " (" + name + "), pixel (" +
                                std::to_string(at % (X * M)) + ", " + std::to_string(at / (X * M)) + ") is " +
                                std::to_string(t) + "; expected a transmittance in [0, 1]");
                }
                level.push_back(t);
            }
        });
        const size_t first = bake.direct_map.size();
        bake.direct_map.resize(first + level.size());
        for (uint32_t j = 0; j < Y; ++j) {
            for (uint32_t b = 0; b < M; ++b) {
                for (uint32_t i = 0; i < X; ++i) {
                    std::copy_n(level.data() + (size_t(j) * M + b) * X * M + size_t(i) * M, M,
                                bake.direct_map.data() + first + ((size_t(j) * X + i) * M + b) * M);
                }
            }
        }
    }
}

// The body of both read_bake_file overloads: `path` names the file in errors.
BakeResult read_bake(OIIO::ImageInput& input, const fs::path& path) {
    const std::vector<OIIO::ImageSpec> specs = read_specs(input, path);
    const OIIO::ImageSpec& first = specs[0];

    const int version = format_version(first, path);
    const OIIO::ParamValue* config_attribute = first.find_attribute("pelt:config", OIIO::TypeDesc::STRING);
    if (config_attribute == nullptr) {
        throw Error(quoted(path) + ": not a Pelt bake file (no pelt:config attribute)");
    }

    BakeResult bake;
    // parse_json_input checks size and depth first: the attribute is as untrusted as a config file.
    const nlohmann::json doc =
        parse_json_input(config_attribute->get_string(), quoted(path) + ": pelt:config");
    try {
        bake.config = parse_config(doc);
    } catch (const Error& error) {
        throw Error(quoted(path) + ": pelt:config: " + error.what());
    }
    if (version < 4) {
        bake.config.transfer.direct_map = 0; // written before the map existed: its config has no key
    }

    const BakeConfig& config = bake.config;
    const uint32_t X = config.volume.size[0];
    const uint32_t Y = config.volume.size[1];
    const uint32_t Z = config.volume.size[2];
    const uint32_t M = config.transfer.direct_map;
    const size_t expected_parts = M > 0 ? 2 * size_t(Z) : Z;
    if (specs.size() != expected_parts) {
        throw Error(quoted(path) + ": has " + std::to_string(specs.size()) + " parts, expected " +
                    std::to_string(expected_parts) + " (volume.size[2] of its config" +
                    (M > 0 ? ", twice with transfer.direct_map)" : ")"));
    }
    const std::vector<std::string> names = channel_names(config.transfer.bands);
    for (uint32_t k = 0; k < Z; ++k) {
        const OIIO::ImageSpec& spec = specs[k];
        if (spec.width != int(X) || spec.height != int(Y) || spec.depth != 1) {
            throw Error(quoted(path) + ": part " + std::to_string(k) + " is " + std::to_string(spec.width) +
                        " x " + std::to_string(spec.height) + " pixels, expected " + std::to_string(X) +
                        " x " + std::to_string(Y));
        }
    }
    // The arrays grow as the pixels arrive (for_each_strip), not to what the config declares.
    std::vector<int> columns(names.size());
    constexpr size_t pairs = std::size(channel_pairs);
    std::array<bool, pairs> present{}; // part 0 decides; every other part must agree
    for (uint32_t k = 0; k < Z; ++k) {
        const OIIO::ImageSpec& spec = specs[k];
        const int part = static_cast<int>(k);
        for (size_t c = 0; c < names.size(); ++c) {
            columns[c] = find_channel(spec, names[c], path, part);
        }
        std::array<std::optional<std::array<int, 2>>, pairs> pair_columns;
        for (size_t q = 0; q < pairs; ++q) {
            const ChannelPair& pair = channel_pairs[q];
            pair_columns[q] = find_pair_channels(spec, pair, path, part);
            if (k == 0) {
                present[q] = pair_columns[q].has_value();
            } else if (pair_columns[q].has_value() != present[q]) {
                throw Error(quoted(path) + ": part " + std::to_string(k) + (present[q] ? " has no" : " has") +
                            " " + pair.what + " channels (" + pair.first + ", " + pair.second +
                            ") but part 0 " + (present[q] ? "has" : "has none"));
            }
        }
        const size_t stride = size_t(spec.nchannels);
        for_each_strip(input, spec, part, path, [&](int y0, int y1, const float* pixels) {
            const size_t count = size_t(y1 - y0) * X;
            const uint64_t first = (uint64_t(k) * Y + uint64_t(y0)) * X;
            for (size_t q = 0; q < pairs; ++q) {
                if (pair_columns[q]) {
                    append_pair(bake, channel_pairs[q], pixels, count, stride, *pair_columns[q], k, first,
                                path);
                }
            }
            append_voxels(bake, pixels, count, stride, columns, names, k, first, path);
        });
    }
    if (M > 0) {
        read_direct_map(input, specs, bake, path);
    }
    return bake;
}

} // namespace

BakeResult read_bake_file(const std::filesystem::path& path) {
    auto input = open_exr(path);
    return read_bake(*input, path);
}

BakeResult read_bake_file(std::span<const std::byte> bytes, const std::filesystem::path& name) {
    // The proxy outlives the reader that reads through it (locals end in reverse order).
    check_levels(read_exr_headers(bytes, quoted(name)), name);
    OIIO::Filesystem::IOMemReader proxy(bytes.data(), bytes.size());
    const auto input = open_openexr(name, &proxy);
    return read_bake(*input, name);
}

DensityVolume read_density_volume(const std::filesystem::path& path) {
    auto input = open_exr(path, true);
    const std::vector<OIIO::ImageSpec> specs = read_specs(*input, path);
    // A bake file's direct-light map parts (format version 4) are not levels of the density.
    const auto is_map = [](const OIIO::ImageSpec& spec) {
        return std::string(spec.get_string_attribute("name")).starts_with(direct_map_part_prefix);
    };
    const size_t levels =
        size_t(std::count_if(specs.begin(), specs.end(), [&](const auto& s) { return !is_map(s); }));
    if (levels == 0 || is_map(specs[0])) {
        throw Error(quoted(path) + ": its first part is a direct-light map part, not a density level");
    }
    const int width = specs[0].width;
    const int height = specs[0].height;

    check_volume_size(width, height, levels, path); // as OpenImageIO reads it, too
    DensityVolume volume;
    volume.size = {uint32_t(width), uint32_t(height), uint32_t(levels)};
    for (size_t k = 0; k < specs.size(); ++k) {
        const OIIO::ImageSpec& spec = specs[k];
        if (!is_map(spec) && (spec.width != width || spec.height != height || spec.depth != 1)) {
            throw Error(quoted(path) + ": part " + std::to_string(k) + " is " + std::to_string(spec.width) +
                        " x " + std::to_string(spec.height) + " pixels, but part 0 is " +
                        std::to_string(width) + " x " + std::to_string(height));
        }
    }
    // The density grows as the pixels arrive (for_each_strip), not to what the headers declare.
    size_t level = 0;
    for (size_t k = 0; k < specs.size(); ++k) {
        const OIIO::ImageSpec& spec = specs[k];
        if (is_map(spec)) {
            continue;
        }
        const int part = static_cast<int>(k);
        const size_t column = size_t(find_channel(spec, "density", path, part));
        for_each_strip(*input, spec, part, path, [&](int y0, int y1, const float* pixels) {
            for (size_t i = 0; i < size_t(y1 - y0) * size_t(width); ++i) {
                const float d = pixels[i * size_t(spec.nchannels) + column];
                if (!(d >= 0.0f) || !std::isfinite(d)) {
                    const size_t at = size_t(y0) * size_t(width) + i;
                    throw Error(quoted(path) + ": density at voxel (" + std::to_string(at % size_t(width)) +
                                ", " + std::to_string(at / size_t(width)) + ", " + std::to_string(level) +
                                ") is " + std::to_string(d) + "; expected a finite value >= 0");
                }
                volume.density.push_back(d);
            }
        });
        ++level;
    }
    return volume;
}

std::string summarize_bake_file(const std::filesystem::path& path) {
    const BakeResult bake = read_bake_file(path);
    const BakeConfig& config = bake.config;
    const uint32_t bands = config.transfer.bands;
    const uint32_t coeffs = config.coeff_count();
    const uint32_t lobe_floats = config.lobe_floats();
    const uint64_t voxels = config.voxel_count();

    ChannelStats density;
    ChannelStats sh0;
    std::vector<ChannelStats> lobe_g(bands);
    for (uint64_t v = 0; v < voxels; ++v) {
        density.add(bake.density[v]);
        sh0.add(bake.sh[v * coeffs]);
        lobe_g[0].add(bake.lobes[v * lobe_floats]);
        for (uint32_t l = 1; l < bands; ++l) {
            lobe_g[l].add(bake.lobes[v * lobe_floats + 1 + 4 * (l - 1)]);
        }
    }

    const nlohmann::json resolved = to_json(config);
    const auto& size = config.volume.size;
    std::ostringstream text;
    text << "file: " << path.string() << "\n";
    text << "format version: " << format_version(open_exr(path)->spec(), path) << "\n";
    text << "size: " << size[0] << " x " << size[1] << " x " << size[2] << " voxels\n";
    text << "bands: " << bands << " (" << coeffs << " SH coefficients, " << bands << " ZH lobes)\n";
    text << "tile: " << config.volume.tile << ", height: " << config.volume.height << "\n";
    text << "zh mode: " << resolved["zh"]["mode"].get<std::string>() << " (" << config.zh.candidates
         << " candidates)\n";
    text << "directions: " << config.transfer.directions << " ("
         << resolved["transfer"]["sampling"].get<std::string>() << ")\n";
    text << "channels:\n";
    text << format_stats("density", density);
    text << format_stats("sh.0", sh0);
    for (uint32_t l = 0; l < bands; ++l) {
        text << format_stats("zh." + std::to_string(l) + ".g", lobe_g[l]);
    }
    for (const ChannelPair& pair : channel_pairs) {
        const std::vector<float>& values = bake.*pair.values;
        if (values.empty()) {
            text << pair.what << ": " << pair.absent << "\n";
            continue;
        }
        ChannelStats first;
        ChannelStats second;
        for (uint64_t v = 0; v < voxels; ++v) {
            first.add(values[2 * v]);
            second.add(values[2 * v + 1]);
        }
        text << pair.what << ":\n" << format_stats(pair.first, first) << format_stats(pair.second, second);
    }
    if (bake.has_direct_map()) {
        ChannelStats map;
        for (const float t : bake.direct_map) {
            map.add(t);
        }
        text << "direct-light map: " << config.transfer.direct_map << " x " << config.transfer.direct_map
             << " directions a voxel, horizon " << direct_map_horizon(config) << "\n"
             << format_stats(direct_map_channel, map);
    } else {
        text << "direct-light map: none\n";
    }
    text << "config:\n" << resolved.dump(2) << "\n";
    return text.str();
}

} // namespace pelt::bake
