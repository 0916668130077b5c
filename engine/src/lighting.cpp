// SH lighting (docs/lighting.md): directional light, constant ambient, environment maps. The environment
// projection runs as shaders/render/env_project.comp (GPU) and as its CPU twin below; both evaluate
// shaders/common/env_project.h per (row, segment) and add the partial sums up with sum_partials.
#include "pelt/engine/lighting.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <string>
#include <string_view>
#include <system_error>

#include <OpenImageIO/imageio.h>
#include <glm/glm.hpp>

#include "common/cxx.h"
#include "pelt/core/error.h"
#include "pelt/core/exr_header.h"
#include "pelt/core/parallel.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/compute_pipeline.h"
#include "pelt/gpu/context.h"
#include "pelt_spirv/env_project_comp.h"
#include "quadrature.h"

namespace pelt::engine {

// The std430 layout env_project.comp sees.
static_assert(sizeof(shader::EnvProjectParams) == 16 && offsetof(shader::EnvProjectParams, segments) == 8);
static_assert(sizeof(glm::vec4) == 16 && sizeof(glm::vec2) == 8);

namespace {

constexpr double pi = std::numbers::pi;

void check_bands(uint32_t bands, const char* where) {
    if (bands < 1 || bands > uint32_t(shader::SH_MAX_BANDS)) {
        throw Error(std::string(where) + ": bands must be in [1, " + std::to_string(shader::SH_MAX_BANDS) +
                    "], got " + std::to_string(bands));
    }
}

// integral_0^1 x P_l(x) dx: 1/2, 1/3, 0 for odd l >= 3, and for even l >= 2
// (-1)^(l/2 - 1) (l-2)! / (2^l (l/2 - 1)! (l/2 + 1)!), which is the clamped-cosine convolution factor
// A^_l of Ramamoorthi and Hanrahan 2001 ("An efficient representation for irradiance environment maps")
// divided by 2 pi, rewritten with factorials.
double half_moment_legendre(uint32_t l) {
    if (l == 0) {
        return 0.5;
    }
    if (l == 1) {
        return 1.0 / 3.0;
    }
    if (l % 2 == 1) {
        return 0.0;
    }
    const auto factorial = [](uint32_t n) {
        double f = 1.0;
        for (uint32_t k = 2; k <= n; ++k) {
            f *= double(k);
        }
        return f;
    };
    const double sign = (l / 2 - 1) % 2 == 0 ? 1.0 : -1.0;
    return sign * factorial(l - 2) / (std::ldexp(1.0, int(l)) * factorial(l / 2 - 1) * factorial(l / 2 + 1));
}

// Host-side tables of the equirectangular parameterisation (docs/lighting.md "Orientation"), in double:
// rows (sin theta, cos theta, dOmega, 0) at the row centre and columns (cos phi, sin phi).
struct EnvTables {
    std::vector<glm::vec4> rows;
    std::vector<glm::vec2> columns;
};

EnvTables make_tables(const EnvironmentMap& map) {
    EnvTables t;
    t.rows.resize(map.height);
    t.columns.resize(map.width);
    const double dtheta = pi / map.height;
    for (uint32_t y = 0; y < map.height; ++y) {
        const double theta = dtheta * (y + 0.5);
        // Exact solid angle: (2 pi / W)(cos theta_top - cos theta_bottom), written as
        // (2 pi / W) 2 sin(theta) sin(dtheta / 2) (sum-to-product) so the poles' rows do not cancel.
        const double solid_angle = 2.0 * pi / map.width * 2.0 * std::sin(theta) * std::sin(0.5 * dtheta);
        t.rows[y] = glm::vec4(float(std::sin(theta)), float(std::cos(theta)), float(solid_angle), 0.0f);
    }
    for (uint32_t x = 0; x < map.width; ++x) {
        const double phi = 2.0 * pi * (x + 0.5) / map.width;
        t.columns[x] = glm::vec2(float(std::cos(phi)), float(std::sin(phi)));
    }
    return t;
}

void check_map(const EnvironmentMap& map, const char* where) {
    if (map.height == 0 || map.width != 2 * map.height ||
        map.pixels.size() != size_t(map.width) * map.height) {
        throw Error(std::string(where) +
                    ": the environment map must be 2:1 with width * height pixels, got " +
                    std::to_string(map.width) + "x" + std::to_string(map.height) + " with " +
                    std::to_string(map.pixels.size()) + " pixels");
    }
}

shader::EnvProjectParams make_params(const EnvironmentMap& map) {
    shader::EnvProjectParams p{};
    p.width = map.width;
    p.height = map.height;
    p.segments = (map.width + shader::ENV_SEGMENT - 1) / shader::ENV_SEGMENT;
    return p;
}

// The final sum shared by both backends: partials in item order (row-major over (row, segment)),
// accumulated in double.
ShLighting sum_partials(const EnvironmentMap& map, const std::vector<glm::vec4>& partial, uint32_t items,
                        uint32_t bands, const char* where) {
    const uint32_t coeffs = bands * bands;
    std::vector<glm::dvec3> sum(coeffs, glm::dvec3(0.0));
    for (uint32_t item = 0; item < items; ++item) {
        for (uint32_t i = 0; i < coeffs; ++i) {
            sum[i] += glm::dvec3(glm::vec3(partial[size_t(item) * shader::SH_MAX_COEFFS + i]));
        }
    }
    ShLighting out{bands, std::vector<glm::vec3>(coeffs)};
    for (uint32_t i = 0; i < coeffs; ++i) {
        const glm::vec3 c = glm::vec3(sum[i]);
        if (!std::isfinite(c.r) || !std::isfinite(c.g) || !std::isfinite(c.b)) {
            const std::string map_name = map.name.empty() ? "the environment map" : "'" + map.name + "'";
            throw Error(std::string(where) + ": " + map_name + " projects to a non-finite SH coefficient " +
                        std::to_string(i) + " (" + std::to_string(c.r) + ", " + std::to_string(c.g) + ", " +
                        std::to_string(c.b) + "): its radiance is too large to project in float");
        }
        out.coefficients[i] = c;
    }
    return out;
}

std::vector<glm::vec4> padded(const std::vector<glm::vec3>& pixels) {
    std::vector<glm::vec4> out;
    out.reserve(pixels.size());
    for (const glm::vec3& p : pixels) {
        out.emplace_back(p, 0.0f);
    }
    return out;
}

template <typename T>
std::span<const std::byte> bytes_of(const std::vector<T>& values) {
    return std::as_bytes(std::span<const T>(values));
}

} // namespace

double cos_weight_integral(uint32_t bands) {
    check_bands(bands, "cos_weight_integral");
    double sum = 0.0;
    for (uint32_t l = 0; l < bands; ++l) {
        sum += (2.0 * l + 1.0) / 2.0 * half_moment_legendre(l);
    }
    return sum;
}

ShLighting directional_light(glm::vec3 direction, glm::vec3 radiance, uint32_t bands,
                             LightNormalization normalization) {
    check_bands(bands, "directional_light");
    const float length = glm::length(direction);
    if (!std::isfinite(length) || !(length > 0.0f)) {
        throw Error("directional_light: direction must be finite and non-zero, got (" +
                    std::to_string(direction.x) + ", " + std::to_string(direction.y) + ", " +
                    std::to_string(direction.z) + ")");
    }
    const glm::vec3 d = direction / length;
    float y[shader::SH_MAX_COEFFS];
    shader::sh_eval(d, int(bands), y);
    // exact: the delta of integral pi E. clamped_cosine: pi / CosWtInt(L), so the facing surface's truncated
    // clamped-cosine irradiance becomes pi E.
    const float scale =
        float(normalization == LightNormalization::exact ? pi : pi / cos_weight_integral(bands));
    ShLighting out{bands, std::vector<glm::vec3>(bands * bands)};
    for (uint32_t i = 0; i < bands * bands; ++i) {
        out.coefficients[i] = radiance * (y[i] * scale);
    }
    return out;
}

std::optional<DirectionalSource> dominant_light(const ShLighting& lighting) {
    check_bands(lighting.bands, "dominant_light");
    if (lighting.coefficients.size() != size_t(lighting.bands) * lighting.bands || lighting.bands < 2) {
        return std::nullopt;
    }
    // Rec. 709 luminance.
    const glm::vec3 luminance(0.2126f, 0.7152f, 0.0722f);
    // Y_1m(d) is linear in d: Y_1m(d) = a_m . d with a_m = (Y_1m(x), Y_1m(y), Y_1m(z)) at the axes.
    glm::vec3 gradient(0.0f);
    const glm::vec3 axes[3] = {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}};
    for (int a = 0; a < 3; ++a) {
        float y[shader::SH_MAX_COEFFS];
        shader::sh_eval(axes[a], 2, y);
        for (int i = 1; i < 4; ++i) {
            gradient[a] += y[i] * glm::dot(luminance, lighting.coefficients[size_t(i)]);
        }
    }
    const float length = glm::length(gradient);
    if (!(length > 0.0f) || !std::isfinite(length)) {
        return std::nullopt;
    }
    const glm::vec3 d = gradient / length;
    const uint32_t fitted = std::min(lighting.bands, 3u);
    float y[shader::SH_MAX_COEFFS];
    shader::sh_eval(d, int(fitted), y);
    glm::vec3 sum(0.0f);
    for (uint32_t i = 0; i < fitted * fitted; ++i) {
        sum += y[i] * lighting.coefficients[i];
    }
    const glm::vec3 radiance = glm::max(sum * (4.0f / float(fitted * fitted)), glm::vec3(0.0f));
    if (!(radiance.r > 0.0f || radiance.g > 0.0f || radiance.b > 0.0f)) {
        return std::nullopt;
    }
    return DirectionalSource{d, radiance};
}

ShLighting constant_ambient(glm::vec3 radiance, uint32_t bands) {
    check_bands(bands, "constant_ambient");
    ShLighting out{bands, std::vector<glm::vec3>(bands * bands, glm::vec3(0.0f))};
    // integral of c * Y_00 over the sphere, Y_00 = 1 / sqrt(4 pi).
    out.coefficients[0] = radiance * float(std::sqrt(4.0 * pi));
    return out;
}

namespace {

// The map's size, before anything is allocated: positive, 2:1 (in 64 bits: a header's ints may be anything)
// and within the limit.
void check_environment_size(int64_t width, int64_t height, const std::string& what) {
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    if (width <= 0 || height <= 0 || width != 2 * height) {
        throw Error(what + ": an equirectangular map must be 2:1, this one is " + size);
    }
    if (width > int64_t(max_environment_width)) {
        throw Error(what + ": " + size + " pixels; the limit is " + std::to_string(max_environment_width) +
                    "x" + std::to_string(max_environment_height));
    }
}

// The header as OpenImageIO read it: the size, and for a Radiance file a file long enough for its rows.
void check_environment_header(const OIIO::ImageSpec& spec, std::string_view format,
                              const std::filesystem::path& path, const std::string& what) {
    const int64_t height = spec.height;
    check_environment_size(spec.width, height, what);
    // Every scanline of a Radiance file takes at least 4 bytes (one RGBE pixel, one run-length record or
    // the 4-byte header of an RLE scanline), whatever its encoding.
    std::error_code ec;
    const uintmax_t bytes = std::filesystem::file_size(path, ec);
    if (format == "hdr" && !ec && bytes < uintmax_t(4 * height)) {
        throw Error(what + ": its header declares " + std::to_string(spec.width) + "x" +
                    std::to_string(height) + " pixels, but the file has only " + std::to_string(bytes) +
                    " bytes (a Radiance file needs at least 4 a row, " + std::to_string(4 * height) + ")");
    }
}

// OpenImageIO's reader for the file's format alone, "hdr" (it starts with "#?") or "openexr" (OpenEXR's
// magic number), whatever its name: ImageInput::open would try every other reader it has (DICOM and
// camera raw among them) on a file that the first refuses. An OpenEXR file's headers are checked first
// (pelt/core/exr_header.h), and its size against the limit.
std::unique_ptr<OIIO::ImageInput> open_environment(const std::filesystem::path& path,
                                                   const std::string& what) {
    char magic[4] = {};
    std::FILE* file = std::fopen(path.c_str(), "rb");
    const size_t read = file != nullptr ? std::fread(magic, 1, sizeof magic, file) : 0;
    if (file != nullptr) {
        std::fclose(file);
    }
    const bool radiance = read >= 2 && magic[0] == '#' && magic[1] == '?';
    const bool openexr = read == 4 && std::memcmp(magic, "\x76\x2f\x31\x01", 4) == 0;
    if (!radiance && !openexr) {
        throw Error(what +
                    ": not a Radiance .hdr or an OpenEXR .exr file (it starts with neither \"#?\" nor " +
                    "OpenEXR's magic number)");
    }
    if (openexr) {
        const std::vector<ExrPartHeader> parts = read_exr_headers(path, what);
        check_environment_size(parts[0].width, parts[0].height, what);
    }
    auto input = OIIO::ImageInput::create(radiance ? "hdr" : "openexr");
    OIIO::ImageSpec spec;
    if (!input || !input->open(path.string(), spec)) {
        const std::string message = input ? input->geterror() : OIIO::geterror();
        throw Error(what + ": cannot read it (" +
                    (message.empty() ? std::string("unknown OpenImageIO error") : message) + ")");
    }
    return input;
}

// The first three channels, a strip of rows at a time, so that memory grows with the pixels the file
// holds, not with what its header declares; a tiled map is read a row of tiles at a time.
void read_environment_pixels(OIIO::ImageInput& input, EnvironmentMap& map, const std::string& what) {
    const OIIO::ImageSpec& spec = input.spec();
    const bool tiled = spec.tile_width > 0;
    const int strip = tiled ? std::max(spec.tile_height, 1) : 16;
    constexpr size_t max_strip_bytes = size_t(1) << 26;
    if (size_t(map.width) * size_t(strip) * sizeof(glm::vec3) > max_strip_bytes) {
        throw Error(what + ": has tiles of " + std::to_string(strip) +
                    " rows; a row of tiles takes more than " + std::to_string(max_strip_bytes) +
                    " bytes as float RGB");
    }
    for (int y0 = 0; y0 < int(map.height); y0 += strip) {
        const int y1 = y0 + std::min(strip, int(map.height) - y0);
        const size_t first = map.pixels.size();
        map.pixels.resize(first + size_t(map.width) * size_t(y1 - y0));
        glm::vec3* rows = map.pixels.data() + first;
        const bool read = tiled
                              ? input.read_tiles(0, 0, spec.x, spec.x + spec.width, spec.y + y0, spec.y + y1,
                                                 spec.z, spec.z + 1, 0, 3, OIIO::TypeDesc::FLOAT, rows)
                              : input.read_scanlines(0, 0, spec.y + y0, spec.y + y1, spec.z, 0, 3,
                                                     OIIO::TypeDesc::FLOAT, rows);
        if (!read) {
            throw Error(what + ": cannot read its pixels (" + input.geterror() + ")");
        }
        for (size_t i = first; i < map.pixels.size(); ++i) {
            const glm::vec3& p = map.pixels[i];
            if (!std::isfinite(p.r) || !std::isfinite(p.g) || !std::isfinite(p.b)) {
                throw Error(what + ": pixel (" + std::to_string(i % map.width) + ", " +
                            std::to_string(i / map.width) + ") is not finite (" + std::to_string(p.r) + ", " +
                            std::to_string(p.g) + ", " + std::to_string(p.b) + ")");
            }
        }
    }
}

} // namespace

EnvironmentMap load_environment(const std::filesystem::path& path) {
    const std::string name = path.string();
    const std::string what = "environment map '" + name + "'";
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        throw Error(what + ": no such file");
    }
    const auto input = open_environment(path, what);
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.nchannels < 3) {
        throw Error(what + ": needs 3 channels (RGB), has " + std::to_string(spec.nchannels));
    }
    check_environment_header(spec, input->format_name(), path, what);
    EnvironmentMap map;
    map.name = name;
    map.width = uint32_t(spec.width);
    map.height = uint32_t(spec.height);
    read_environment_pixels(*input, map, what);
    return map;
}

ShLighting project_environment_gpu(const gpu::Context& ctx, const EnvironmentMap& map, uint32_t bands) {
    check_bands(bands, "project_environment_gpu");
    check_map(map, "project_environment_gpu");
    const shader::EnvProjectParams params = make_params(map);
    const EnvTables tables = make_tables(map);
    const uint32_t items = params.height * params.segments;
    const uint64_t radiance_bytes = uint64_t(map.pixels.size()) * sizeof(glm::vec4);
    const uint64_t partial_bytes = uint64_t(items) * shader::SH_MAX_COEFFS * sizeof(glm::vec4);
    const VkPhysicalDeviceLimits& limits = ctx.properties().limits;
    if (std::max(radiance_bytes, partial_bytes) > limits.maxStorageBufferRange) {
        throw Error(
            "project_environment_gpu: a " + std::to_string(map.width) + "x" + std::to_string(map.height) +
            " map needs a " + std::to_string(std::max(radiance_bytes, partial_bytes)) +
            "-byte storage buffer; the device allows " + std::to_string(limits.maxStorageBufferRange));
    }
    const uint32_t groups = (items + shader::ENV_GROUP_SIZE - 1) / shader::ENV_GROUP_SIZE;
    if (groups > limits.maxComputeWorkGroupCount[0]) {
        throw Error("project_environment_gpu: a " + std::to_string(map.width) + "x" +
                    std::to_string(map.height) + " map needs " + std::to_string(groups) +
                    " workgroups; the device allows " + std::to_string(limits.maxComputeWorkGroupCount[0]));
    }
    const gpu::Buffer radiance_buffer =
        gpu::create_storage_buffer(ctx, bytes_of(padded(map.pixels)), "env radiance");
    const gpu::Buffer row_buffer = gpu::create_storage_buffer(ctx, bytes_of(tables.rows), "env rows");
    const gpu::Buffer column_buffer =
        gpu::create_storage_buffer(ctx, bytes_of(tables.columns), "env columns");
    const gpu::Buffer partial_buffer = gpu::create_storage_buffer(ctx, partial_bytes, "env partial sums");
    const VkDescriptorType layout[] = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                       VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER};
    gpu::Specialization specialization;
    specialization.set(shader::ENV_SPEC_BANDS, bands);
    const gpu::ComputePipeline project(ctx, pelt_spirv_env_project_comp, layout,
                                       sizeof(shader::EnvProjectParams), specialization, "env project");
    const gpu::Binding bindings[] = {gpu::Binding::storage(radiance_buffer),
                                     gpu::Binding::storage(row_buffer), gpu::Binding::storage(column_buffer),
                                     gpu::Binding::storage(partial_buffer)};
    ctx.submit_and_wait([&](VkCommandBuffer cmd) { project.dispatch(cmd, bindings, &params, groups); });
    std::vector<glm::vec4> partial(size_t(items) * shader::SH_MAX_COEFFS);
    gpu::read_storage_buffer(ctx, partial_buffer, std::as_writable_bytes(std::span(partial)));
    return sum_partials(map, partial, items, bands, "project_environment_gpu");
}

ShLighting project_environment_cpu(const EnvironmentMap& map, uint32_t bands) {
    check_bands(bands, "project_environment_cpu");
    check_map(map, "project_environment_cpu");
    const shader::EnvProjectParams params = make_params(map);
    const EnvTables tables = make_tables(map);
    const std::vector<glm::vec4> radiance = padded(map.pixels);
    const uint32_t items = params.height * params.segments;
    std::vector<glm::vec4> partial(size_t(items) * shader::SH_MAX_COEFFS);
    // env_project.comp, invocation `item`, in the same order of operations.
    pelt::parallel_for(items, 1, [&](size_t first, size_t last) {
        for (size_t item = first; item < last; ++item) {
            glm::vec3 c[shader::SH_MAX_COEFFS];
            shader::env_project_segment(radiance.data(), tables.rows.data(), tables.columns.data(), params,
                                        uint32_t(item) / params.segments, uint32_t(item) % params.segments,
                                        int(bands), c);
            for (uint32_t i = 0; i < bands * bands; ++i) {
                partial[item * shader::SH_MAX_COEFFS + i] = glm::vec4(c[i], 0.0f);
            }
        }
    });
    return sum_partials(map, partial, items, bands, "project_environment_cpu");
}

std::vector<float> window_factors(Window window, uint32_t bands, float width) {
    check_bands(bands, "window_factors");
    const double w = width > 0.0f ? double(width) : double(bands);
    std::vector<float> f(bands, 1.0f);
    for (uint32_t l = 0; l < bands; ++l) {
        const double t = pi * l / w; // 0 at l = 0, pi at l = width
        switch (window) {
        case Window::none:
            break;
        case Window::hann:
            f[l] = l < w ? float(0.5 * (1.0 + std::cos(t))) : 0.0f;
            break;
        case Window::lanczos:
            f[l] = l == 0 ? 1.0f : (l < w ? float(std::sin(t) / t) : 0.0f);
            break;
        }
    }
    return f;
}

ShLighting apply_window(const ShLighting& lighting, Window window, float width) {
    if (lighting.coefficients.size() != size_t(lighting.bands) * lighting.bands) {
        throw Error("apply_window: lighting has " + std::to_string(lighting.coefficients.size()) +
                    " coefficients, bands = " + std::to_string(lighting.bands) + " needs " +
                    std::to_string(lighting.bands * lighting.bands));
    }
    const std::vector<float> f = window_factors(window, lighting.bands, width);
    ShLighting out = lighting;
    for (uint32_t l = 0; l < lighting.bands; ++l) {
        for (uint32_t i = l * l; i < (l + 1) * (l + 1); ++i) {
            out.coefficients[i] *= f[l];
        }
    }
    return out;
}

} // namespace pelt::engine

namespace pelt::engine {

void accumulate(ShLighting& into, const ShLighting& other) {
    if (into.bands != other.bands || into.coefficients.size() != other.coefficients.size()) {
        throw Error("accumulate: lighting of " + std::to_string(into.bands) + " and " +
                    std::to_string(other.bands) + " bands cannot be added");
    }
    for (size_t i = 0; i < into.coefficients.size(); ++i) {
        into.coefficients[i] += other.coefficients[i];
    }
}

ShLighting without_lights(const ShLighting& lighting, std::span<const DirectionalSource> lights) {
    ShLighting rest = lighting;
    for (const DirectionalSource& light : lights) {
        const ShLighting delta = directional_light(light.direction, light.radiance, rest.bands);
        for (size_t i = 0; i < rest.coefficients.size(); ++i) {
            rest.coefficients[i] -= delta.coefficients[i];
        }
    }
    return rest;
}

EnvironmentMap builtin_sky(uint32_t width) {
    if (width < 4 || width % 2 != 0 || width > 16384) {
        throw Error("builtin_sky: width must be even and in [4, 16384], got " + std::to_string(width));
    }
    const glm::vec3 horizon(0.06f, 0.065f, 0.07f);
    const glm::vec3 zenith(0.035f, 0.05f, 0.09f);
    const glm::vec3 ground(0.025f, 0.02f, 0.015f);
    EnvironmentMap map;
    map.name = "built-in sky";
    map.width = width;
    map.height = width / 2;
    map.pixels.resize(size_t(map.width) * map.height);
    for (uint32_t y = 0; y < map.height; ++y) {
        // The pixel row's direction z = cos theta, theta = pi (y + 0.5) / height (the map's orientation).
        const float z = float(std::cos(std::numbers::pi * (double(y) + 0.5) / double(map.height)));
        const glm::vec3 radiance =
            z >= 0.0f ? glm::mix(horizon, zenith, z) : glm::mix(horizon, ground, std::min(1.0f, -4.0f * z));
        for (uint32_t x = 0; x < map.width; ++x) {
            map.pixels[size_t(y) * map.width + x] = radiance;
        }
    }
    return map;
}

ShLighting rotate_lighting(const ShLighting& lighting, const glm::mat3& rotation) {
    if (lighting.bands < 1 || lighting.bands > uint32_t(shader::SH_MAX_BANDS) ||
        lighting.coefficients.size() != size_t(lighting.bands) * lighting.bands) {
        throw Error("rotate_lighting: lighting must have 1..8 bands and bands^2 coefficients, got " +
                    std::to_string(lighting.bands) + " bands and " +
                    std::to_string(lighting.coefficients.size()) + " coefficients");
    }
    const glm::mat3 gram = glm::transpose(rotation) * rotation;
    float worst = std::abs(glm::determinant(rotation) - 1.0f);
    for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) {
            worst = std::max(worst, std::abs(gram[c][r] - (c == r ? 1.0f : 0.0f)));
        }
    }
    if (!(worst <= 1e-4f)) {
        throw Error(
            "rotate_lighting: the rotation must be orthonormal with determinant +1 (to 1e-4), it is off "
            "by " +
            std::to_string(worst));
    }
    const int bands = int(lighting.bands);
    const int count = bands * bands;
    std::vector<double> nodes;
    std::vector<double> weights;
    gauss_legendre(bands, nodes, weights);
    const int azimuths = 2 * bands;
    std::vector<glm::dvec3> sum(size_t(count), glm::dvec3(0.0));
    const glm::mat3 inverse = glm::transpose(rotation);
    for (int i = 0; i < bands; ++i) {
        const double z = nodes[size_t(i)];
        const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
        const double weight = weights[size_t(i)] * 2.0 * std::numbers::pi / double(azimuths);
        for (int j = 0; j < azimuths; ++j) {
            const double phi = 2.0 * std::numbers::pi * (double(j) + 0.5) / double(azimuths);
            const glm::vec3 w(float(s * std::cos(phi)), float(s * std::sin(phi)), float(z));
            float y_source[shader::SH_MAX_COEFFS];
            float y_target[shader::SH_MAX_COEFFS];
            shader::sh_eval(glm::normalize(inverse * w), bands, y_source);
            shader::sh_eval(w, bands, y_target);
            glm::dvec3 radiance(0.0);
            for (int k = 0; k < count; ++k) {
                radiance += double(y_source[k]) * glm::dvec3(lighting.coefficients[size_t(k)]);
            }
            for (int k = 0; k < count; ++k) {
                sum[size_t(k)] += weight * double(y_target[k]) * radiance;
            }
        }
    }
    ShLighting rotated;
    rotated.bands = lighting.bands;
    rotated.coefficients.resize(size_t(count));
    for (int k = 0; k < count; ++k) {
        rotated.coefficients[size_t(k)] = glm::vec3(sum[size_t(k)]);
    }
    return rotated;
}

} // namespace pelt::engine
