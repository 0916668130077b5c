// The reference renderer (docs/accuracy.md "Reference renderer"): the fur as a participating medium in
// shell space, view rays marched and composited front to back, light rays traced exactly through the same
// medium to the unprojected sources. Everything here is double precision; the density is the bake's
// float32 volume.
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <glm/glm.hpp>
#include <glm/gtc/packing.hpp>

#include "common/cxx.h"
#include "pelt/bake/direct_map.h"
#include "pelt/bake/sampling.h"
#include "pelt/core/error.h"
#include "pelt/core/parallel.h"
#include "pelt/engine/offscreen.h"

namespace pelt::engine {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

void require(bool ok, const std::string& message) {
    if (!ok) {
        throw Error("reference: " + message);
    }
}

bool finite(glm::dvec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

// x mod n in [0, n).
int wrap(int x, int n) {
    const int r = x % n;
    return r < 0 ? r + n : r;
}

// A parameter difference across a periodic seam (u or v of a closed surface), in (-1/2, 1/2].
double seam_difference(double d) {
    return d > 0.5 ? d - 1.0 : (d <= -0.5 ? d + 1.0 : d);
}

// Where, as a fraction of a piece of optical depth x with constant density, the emission
// integral_0^1 e^(-x s) s ds / integral_0^1 e^(-x s) ds of the piece is centred (1/2 as x -> 0).
double emission_centre(double x) {
    if (x < 1e-3) {
        return 0.5 - x / 12.0;
    }
    return 1.0 / x - std::exp(-x) / -std::expm1(-x);
}

} // namespace

ReferenceSurface reference_surface(std::string_view mesh_name) {
    ReferenceSurface surface;
    if (mesh_name == "plane") {
        surface.kind = ReferenceSurface::Kind::plane;
    } else if (mesh_name == "sphere") {
        surface.kind = ReferenceSurface::Kind::sphere;
    } else if (mesh_name == "torus") {
        surface.kind = ReferenceSurface::Kind::torus;
    } else {
        throw Error("reference: the reference renderer supports the built-in meshes plane, sphere and torus, "
                    "not '" +
                    std::string(mesh_name) + "' (a general mesh has no closed-form shell space)");
    }
    return surface;
}

ReferenceLighting default_reference_lighting() {
    ReferenceLighting lighting;
    lighting.lights.push_back(default_sun());
    lighting.environment = builtin_sky();
    return lighting;
}

std::vector<DirectionalSource> highlight_lights(const ReferenceLighting& sources, uint32_t bands,
                                                const gpu::Context* ctx) {
    std::vector<DirectionalSource> lights = sources.lights;
    if (sources.environment) {
        ShLighting sky = ctx != nullptr ? project_environment_gpu(*ctx, *sources.environment, bands)
                                        : project_environment_cpu(*sources.environment, bands);
        if (sources.environment_rotation != glm::mat3(1.0f)) {
            sky = rotate_lighting(sky, sources.environment_rotation);
        }
        if (const std::optional<DirectionalSource> dominant = dominant_light(sky)) {
            lights.push_back(*dominant);
        }
    }
    if (lights.size() > highlight_max_lights) {
        throw Error("highlight_lights: the highlight reflects at most " +
                    std::to_string(highlight_max_lights) +
                    " lights (the directional lights and the sky's dominant light), got " +
                    std::to_string(lights.size()));
    }
    return lights;
}

namespace {

// Refuses a scene, bake or options the renderer cannot integrate, naming the field.
void check_reference_inputs(const ReferenceScene& scene, const bake::BakeResult& bake,
                            const ReferenceOptions& options) {
    const auto& volume = bake.config.volume;
    require(volume.size[0] >= 1 && volume.size[1] >= 1 && volume.size[2] >= 1,
            "volume.size must be at least 1 in each axis");
    require(bake.density.size() == bake.config.voxel_count(),
            "the bake's density has " + std::to_string(bake.density.size()) + " voxels, volume.size needs " +
                std::to_string(bake.config.voxel_count()));
    require(std::isfinite(volume.tile) && volume.tile > 0.0f && std::isfinite(volume.height) &&
                volume.height > 0.0f,
            "volume.tile and volume.height must be finite and > 0");
    require(std::isfinite(bake.config.transfer.extinction) && bake.config.transfer.extinction >= 0.0f,
            "transfer.extinction must be finite and >= 0");
    for (const float rho : bake.density) {
        require(std::isfinite(rho) && rho >= 0.0f, "the bake's density must be finite and >= 0");
    }
    require(!bake.has_tint() || bake.tint.size() == 2 * bake.config.voxel_count(),
            "the bake's tint has " + std::to_string(bake.tint.size()) + " floats, volume.size needs " +
                std::to_string(2 * bake.config.voxel_count()) + " (or none)");
    for (const float t : bake.tint) {
        require(std::isfinite(t), "the bake's tint must be finite");
    }
    require(std::isfinite(scene.fur_length) && scene.fur_length > 0.0f, "fur_length must be finite and > 0");
    require(std::isfinite(scene.tiling.x) && std::isfinite(scene.tiling.y) && scene.tiling.x > 0.0f &&
                scene.tiling.y > 0.0f,
            "tiling must be finite and > 0");
    require(finite(glm::dvec3(scene.albedo)), "albedo must be finite");
    require(!bake.has_direction() || bake.direction.size() == 2 * bake.config.voxel_count(),
            "the bake's hair direction has " + std::to_string(bake.direction.size()) +
                " floats, volume.size needs " + std::to_string(2 * bake.config.voxel_count()) + " (or none)");
    for (size_t v = 0; 2 * v < bake.direction.size(); ++v) {
        require(bake::is_hair_direction(bake.direction[2 * v], bake.direction[2 * v + 1]),
                "the bake's hair direction must be the finite (x, y) of a unit vector");
    }
    require(std::isfinite(scene.highlight_strength) && scene.highlight_strength >= 0.0f,
            "highlight_strength must be finite and >= 0");
    require(std::isfinite(scene.highlight_exponent) && scene.highlight_exponent > 0.0f,
            "highlight_exponent must be finite and > 0");
    require(!(scene.highlight_strength > 0.0f) || options.shells == 0,
            "the shell diagnostic (shells > 0) has no highlight; render it with highlight_strength 0");
    const ReferenceSurface& s = scene.surface;
    switch (s.kind) {
    case ReferenceSurface::Kind::plane:
        require(std::isfinite(s.size) && s.size > 0.0f, "the plane's size must be finite and > 0");
        break;
    case ReferenceSurface::Kind::sphere:
        require(std::isfinite(s.radius) && s.radius > 0.0f, "the sphere's radius must be finite and > 0");
        break;
    case ReferenceSurface::Kind::torus:
        require(std::isfinite(s.major_radius) && std::isfinite(s.minor_radius) && s.minor_radius > 0.0f &&
                    s.minor_radius + scene.fur_length < s.major_radius,
                "the torus needs 0 < minor_radius and minor_radius + fur_length < major_radius");
        break;
    }
    require(options.directions >= 1 && options.directions <= (1u << 20), "directions must be in [1, 2^20]");
    require(std::isfinite(options.step) && options.step > 0.0f && options.step <= 1.0f,
            "step must be in (0, 1] voxels");
    require(std::isfinite(options.light_step) && options.light_step > 0.0f && options.light_step <= 8.0f,
            "light_step must be in (0, 8] voxels");
    require(std::isfinite(options.max_optical_step) && options.max_optical_step > 0.0f,
            "max_optical_step must be finite and > 0");
    require(options.min_transmittance >= 0.0f && options.min_transmittance < 1.0f,
            "min_transmittance must be in [0, 1)");
    require(options.shells <= 1024, "shells must be at most 1024");
    require(options.shells == 0 || s.kind != ReferenceSurface::Kind::torus,
            "the shell diagnostic supports the plane and the sphere");
    require(!options.shell_slab_march ||
                (options.shells > 0 && options.shell_opacity == ReferenceOptions::ShellOpacity::medium),
            "shell_slab_march is a shell diagnostic's medium opacity: it needs shells > 0 and shell_opacity "
            "medium");
    require(!options.shell_slab_march ||
                !(options.shell_slab_path || options.shell_slab_depth || options.shell_parallax),
            "shell_slab_march takes its own path, depth and light point: it excludes shell_slab_path, "
            "shell_slab_depth and shell_parallax");
}

// The environment map as weighted samples at `count` Fibonacci directions (zero-radiance ones dropped).
void sample_environment(const EnvironmentMap& map, const glm::mat3& rotation_matrix, uint32_t count,
                        std::vector<glm::dvec3>& directions, std::vector<glm::dvec3>& radiance_samples) {
    require(map.width >= 2 && map.width == 2 * map.height &&
                map.pixels.size() == size_t(map.width) * map.height,
            "the environment map must be 2:1 with width * height pixels");
    const glm::dmat3 rotation(rotation_matrix);
    const glm::dmat3 gram = glm::transpose(rotation) * rotation;
    double worst = std::abs(glm::determinant(rotation) - 1.0);
    for (int c = 0; c < 3; ++c) {
        for (int r = 0; r < 3; ++r) {
            worst = std::max(worst, std::abs(gram[c][r] - (c == r ? 1.0 : 0.0)));
        }
    }
    require(worst <= 1e-4, "the environment rotation must be orthonormal with determinant +1");
    const glm::dmat3 to_map = glm::transpose(rotation);
    const double weight = 4.0 * kPi / count;
    for (const glm::vec3& direction : pelt::fibonacci_sphere(count)) {
        const glm::dvec3 w = glm::normalize(glm::dvec3(direction));
        // The map as the piecewise-constant function over its pixels that project_environment_*
        // integrates: the pixel containing the direction (docs/lighting.md "Orientation").
        const glm::dvec3 m = to_map * w;
        const double theta = std::acos(std::clamp(m.z, -1.0, 1.0));
        double phi = std::atan2(m.y, m.x);
        if (phi < 0.0) {
            phi += 2.0 * kPi;
        }
        const uint32_t row = std::min(map.height - 1, uint32_t(theta / kPi * map.height));
        const uint32_t column = std::min(map.width - 1, uint32_t(phi / (2.0 * kPi) * map.width));
        const glm::dvec3 radiance(map.pixels[size_t(row) * map.width + column]);
        require(finite(radiance), "the environment map must be finite");
        if (radiance != glm::dvec3(0.0)) {
            directions.push_back(w);
            radiance_samples.push_back(weight * radiance);
        }
    }
}

// The SH of the bake's lobes (per voxel g*_0, then (g*_l, axis) for l = 1 .. bands-1): band l's
// coefficients g*_l Y_lm(axis), band 0's g*_0 Y_00 (docs/bake.md "Stage 3"), bands^2 per voxel.
std::vector<float> lobe_sh(const std::vector<float>& lobes, uint32_t bands) {
    const size_t floats = 1 + 4 * size_t(bands - 1);
    const size_t coeffs = size_t(bands) * bands;
    const size_t voxels = lobes.size() / floats;
    std::vector<float> sh(voxels * coeffs);
    for (size_t v = 0; v < voxels; ++v) {
        const float* lobe = &lobes[v * floats];
        float* out = &sh[v * coeffs];
        float y[shader::SH_MAX_COEFFS];
        shader::sh_eval(glm::vec3(0.0f, 0.0f, 1.0f), 1, y);
        out[0] = lobe[0] * y[0];
        for (uint32_t l = 1; l < bands; ++l) {
            const float* g = lobe + 1 + 4 * (l - 1);
            shader::sh_eval(glm::vec3(g[1], g[2], g[3]), int(l + 1), y);
            for (uint32_t i = l * l; i < (l + 1) * (l + 1); ++i) {
                out[i] = g[0] * y[i];
            }
        }
    }
    return sh;
}

} // namespace

ReferenceRenderer::ReferenceRenderer(const ReferenceScene& scene, const bake::BakeResult& bake,
                                     const ReferenceOptions& options)
    : scene_(scene), options_(options) {
    check_reference_inputs(scene, bake, options);
    const auto& volume = bake.config.volume;
    size_x_ = volume.size[0];
    size_y_ = volume.size[1];
    size_z_ = volume.size[2];
    const ReferenceSurface& s = scene.surface;
    density_ = bake.density;
    tint_ = bake.tint;
    direction_ = bake.direction;
    if (options.light_medium == ReferenceOptions::LightMedium::baked_sh ||
        options.light_medium == ReferenceOptions::LightMedium::baked_sh_horizon) {
        require(bake.sh.size() == bake.config.voxel_count() * bake.config.coeff_count(),
                "the baked_sh light media need the bake's SH transfer (sh: voxel_count * bands^2 values)");
        sh_ = bake.sh;
        bands_ = bake.config.transfer.bands;
    } else if (options.light_medium == ReferenceOptions::LightMedium::baked_lobes ||
               options.light_medium == ReferenceOptions::LightMedium::baked_lobes_map) {
        require(bake.lobes.size() == bake.config.voxel_count() * bake.config.lobe_floats(),
                "the baked_lobes light media need the bake's lobes (voxel_count * lobe_floats values)");
        bands_ = bake.config.transfer.bands;
        sh_ = lobe_sh(bake.lobes, bands_);
    }
    if (options.light_medium == ReferenceOptions::LightMedium::baked_lobes_map) {
        require(
            bake.has_direct_map() &&
                bake.direct_map.size() == bake.config.voxel_count() * bake.config.direct_map_texels(),
            "the baked_lobes_map light medium needs the bake's direct-light map (transfer.direct_map > 0)");
        direct_map_ = bake.direct_map;
        direct_map_size_ = bake.config.transfer.direct_map;
        direct_map_horizon_ = bake::direct_map_horizon(bake.config);
        for (uint32_t k = 0; k < bake.config.volume.size[2]; ++k) {
            level_horizons_.push_back(bake::light_horizon(bake.config, k));
        }
    }
    cell_ = glm::dvec3(double(volume.tile) / size_x_, double(volume.tile) / size_y_,
                       double(volume.height) / size_z_);
    height_ = volume.height;
    extinction_ = bake.config.transfer.extinction;
    below_open_ = bake.config.transfer.below == bake::Below::open;

    for (const DirectionalSource& light : scene.lighting.lights) {
        const glm::dvec3 d(light.direction);
        const double length = glm::length(d);
        require(finite(d) && length > 0.0, "a directional light's direction must be finite and non-zero");
        require(finite(glm::dvec3(light.radiance)), "a directional light's radiance must be finite");
        light_directions_.push_back(d / length);
        light_power_.push_back(kPi * glm::dvec3(light.radiance));
    }
    if (const auto& map = scene.lighting.environment) {
        sample_environment(*map, scene.lighting.environment_rotation, options.directions, env_directions_,
                           env_radiance_);
    }
    // The world size of a voxel at the surface's nominal scale (the plane's, the sphere's equator, the
    // torus's tube centre): what the first chord of a march starts from.
    const double length = scene.fur_length;
    glm::dvec2 uv_length(1.0);
    switch (s.kind) {
    case ReferenceSurface::Kind::plane:
        uv_length = glm::dvec2(s.size);
        bound_radius_ = std::sqrt(0.5 * double(s.size) * s.size + length * length);
        break;
    case ReferenceSurface::Kind::sphere:
        uv_length = glm::dvec2(2.0 * kPi * s.radius, kPi * s.radius);
        bound_radius_ = s.radius + length;
        break;
    case ReferenceSurface::Kind::torus:
        uv_length = glm::dvec2(2.0 * kPi * s.major_radius, 2.0 * kPi * s.minor_radius);
        bound_radius_ = double(s.major_radius) + s.minor_radius + length;
        break;
    }
    const double world_cell = std::min({uv_length.x / (double(scene.tiling.x) * size_x_),
                                        uv_length.y / (double(scene.tiling.y) * size_y_), length / size_z_});
    nominal_chord_ = options.step * world_cell;
    // Near the sphere's poles the u direction of shell space degenerates (every tile's column meets
    // there) and a chord of `step` voxels shrinks towards zero length; a floor keeps the march finite
    // there, at the price of straight volume chords longer than `step` within about a voxel of the axis.
    min_chord_ = 0.05 * nominal_chord_;
    light_nominal_chord_ = options.light_step * world_cell;
    depth_limit_ = options.min_transmittance > 0.0f && extinction_ > 0.0
                       ? -std::log(double(options.min_transmittance)) / extinction_
                       : kInfinity;
    light_min_chord_ = 0.05 * light_nominal_chord_;
    empty_ = std::all_of(density_.begin(), density_.end(), [](float rho) { return rho == 0.0f; });
    top_empty_level_ = int(size_z_);
    const size_t level_size = size_t(size_x_) * size_y_;
    while (top_empty_level_ > 0 && std::all_of(density_.begin() + (top_empty_level_ - 1) * level_size,
                                               density_.begin() + top_empty_level_ * level_size,
                                               [](float rho) { return rho == 0.0f; })) {
        --top_empty_level_;
    }
}

ShellPoint ReferenceRenderer::shell_point(glm::dvec3 p) const {
    const ReferenceSurface& s = scene_.surface;
    const double length = scene_.fur_length;
    ShellPoint out;
    switch (s.kind) {
    case ReferenceSurface::Kind::plane:
        out.u = p.x / s.size + 0.5;
        out.v = p.y / s.size + 0.5;
        out.h = p.z / length;
        out.in_domain = out.u >= 0.0 && out.u <= 1.0 && out.v >= 0.0 && out.v <= 1.0;
        break;
    case ReferenceSurface::Kind::sphere: {
        const double r = glm::length(p);
        out.h = (r - s.radius) / length;
        double u = std::atan2(p.y, p.x) / (2.0 * kPi);
        out.u = u < 0.0 ? u + 1.0 : u;
        out.v = r > 0.0 ? 1.0 - std::acos(std::clamp(p.z / r, -1.0, 1.0)) / kPi : 0.5;
        break;
    }
    case ReferenceSurface::Kind::torus: {
        const double radial = std::hypot(p.x, p.y);
        const double a = radial - s.major_radius;
        double u = std::atan2(p.y, p.x) / (2.0 * kPi);
        out.u = u < 0.0 ? u + 1.0 : u;
        double v = std::atan2(p.z, a) / (2.0 * kPi);
        out.v = v < 0.0 ? v + 1.0 : v;
        out.h = (std::hypot(a, p.z) - s.minor_radius) / length;
        break;
    }
    }
    return out;
}

glm::dvec3 ReferenceRenderer::world_point(double u, double v, double h) const {
    const ReferenceSurface& s = scene_.surface;
    const double offset = h * scene_.fur_length;
    switch (s.kind) {
    case ReferenceSurface::Kind::plane:
        return {(u - 0.5) * s.size, (v - 0.5) * s.size, offset};
    case ReferenceSurface::Kind::sphere: {
        const double phi = 2.0 * kPi * u;
        const double theta = kPi * (1.0 - v);
        const glm::dvec3 n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
        return (s.radius + offset) * n;
    }
    case ReferenceSurface::Kind::torus: {
        const double phi = 2.0 * kPi * u;
        const double psi = 2.0 * kPi * v;
        const glm::dvec3 radial(std::cos(phi), std::sin(phi), 0.0);
        const glm::dvec3 n = std::cos(psi) * radial + glm::dvec3(0.0, 0.0, std::sin(psi));
        return double(s.major_radius) * radial + (s.minor_radius + offset) * n;
    }
    }
    return glm::dvec3(0.0);
}

glm::dvec3 ReferenceRenderer::skin_normal(glm::dvec3 p) const {
    const ReferenceSurface& s = scene_.surface;
    switch (s.kind) {
    case ReferenceSurface::Kind::plane:
        return {0.0, 0.0, 1.0};
    case ReferenceSurface::Kind::sphere: {
        const double r = glm::length(p);
        return r > 0.0 ? p / r : glm::dvec3(0.0, 0.0, 1.0);
    }
    case ReferenceSurface::Kind::torus: {
        const double radial = std::hypot(p.x, p.y);
        const glm::dvec3 outward =
            radial > 0.0 ? glm::dvec3(p.x, p.y, 0.0) / radial : glm::dvec3(1.0, 0.0, 0.0);
        const glm::dvec3 n = (radial - s.major_radius) * outward + glm::dvec3(0.0, 0.0, p.z);
        const double length = glm::length(n);
        return length > 0.0 ? n / length : outward;
    }
    }
    return {0.0, 0.0, 1.0};
}

glm::dvec3 ReferenceRenderer::volume_point(const ShellPoint& s) const {
    const double tile = cell_.x * size_x_;
    return {s.u * scene_.tiling.x * tile, s.v * double(scene_.tiling.y) * cell_.y * size_y_,
            std::clamp(s.h, 0.0, 1.0) * height_};
}

// The volume point of s1 continued from (s0, q0) across the closed surfaces' uv seams, so that a chord's
// volume vector is the short way round (its world length is a fraction of a voxel).
glm::dvec3 ReferenceRenderer::chord_end(const ShellPoint& s0, glm::dvec3 q0, const ShellPoint& s1) const {
    const ReferenceSurface::Kind kind = scene_.surface.kind;
    double du = s1.u - s0.u;
    double dv = s1.v - s0.v;
    if (kind != ReferenceSurface::Kind::plane) {
        du = seam_difference(du);
    }
    if (kind == ReferenceSurface::Kind::torus) {
        dv = seam_difference(dv);
    }
    return {q0.x + du * scene_.tiling.x * cell_.x * size_x_,
            q0.y + dv * double(scene_.tiling.y) * cell_.y * size_y_, std::clamp(s1.h, 0.0, 1.0) * height_};
}

double ReferenceRenderer::volume_stretch(glm::dvec3 dq) const {
    return std::max({std::abs(dq.x) / cell_.x, std::abs(dq.y) / cell_.y, std::abs(dq.z) / cell_.z});
}

// integral rho dl along the straight volume segment q0 -> q1 (volume units), exactly: the segment is cut
// where it crosses the cell boundaries of the density's reconstruction (voxel faces for nearest; texel
// centre lines in x, y and level faces in z for bilinear), and on each piece the density is constant
// (nearest) or bilinear along a line, a quadratic that Simpson's rule integrates exactly. Stops once the
// depth exceeds `limit`. With Emission, also where the chord's emission (density times the view
// transmittance from the chord's start, each piece taken as constant) is centred.
// Long: one exact walk over the reconstruction's cells; its per-axis state (next crossing, advance, step)
// and running sums are shared by every piece, and split into helpers they would be passed around whole.
template <bool Emission>
ReferenceRenderer::Chord ReferenceRenderer::chord(glm::dvec3 q0, glm::dvec3 q1, double limit) const {
    Chord out;
    const glm::dvec3 dq = q1 - q0;
    const double length = glm::length(dq);
    if (!(length > 0.0)) {
        return out;
    }
    const bool bilinear = options_.density == DensityFilter::bilinear;
    const double offset = bilinear ? 0.5 : 0.0;
    const glm::dvec3 c0(q0.x / cell_.x - offset, q0.y / cell_.y - offset, q0.z / cell_.z);
    const glm::dvec3 dc = dq / cell_;
    const int nx = int(size_x_);
    const int ny = int(size_y_);
    const int nz = int(size_z_);
    int n[3] = {int(std::floor(c0.x)), int(std::floor(c0.y)), int(std::floor(c0.z))};
    double next[3];
    double advance[3];
    int step[3];
    for (int a = 0; a < 3; ++a) {
        if (dc[a] > 0.0) {
            advance[a] = 1.0 / dc[a];
            next[a] = (n[a] + 1 - c0[a]) * advance[a];
            step[a] = 1;
        } else if (dc[a] < 0.0) {
            advance[a] = -1.0 / dc[a];
            next[a] = (c0[a] - n[a]) * advance[a];
            step[a] = -1;
        } else {
            advance[a] = 0.0;
            next[a] = kInfinity;
            step[a] = 0;
        }
    }
    int ix = wrap(n[0], nx);
    int iy = wrap(n[1], ny);
    const float* d = density_.data();
    const size_t level_size = size_t(size_x_) * size_y_;
    // The current cell's density: its four bilinear corners (or the voxel's value), the coefficient of s^2
    // of the bilinear function along the segment, and its value at the start of the current piece. The
    // bilinear reconstruction is continuous across x and y cell boundaries, so a piece's end value starts
    // the next piece there; a level change (z) starts afresh.
    double f00 = 0.0, f10 = 0.0, f01 = 0.0, f11 = 0.0, curvature = 0.0, f_start = 0.0;
    bool empty_cell = true;
    const auto load = [&] {
        const size_t level = size_t(std::clamp(n[2], 0, nz - 1)) * level_size;
        if (bilinear) {
            const int ix1 = ix + 1 == nx ? 0 : ix + 1;
            const size_t row0 = level + size_t(iy) * nx;
            const size_t row1 = level + size_t(iy + 1 == ny ? 0 : iy + 1) * nx;
            f00 = d[row0 + ix];
            f10 = d[row0 + ix1];
            f01 = d[row1 + ix];
            f11 = d[row1 + ix1];
            curvature = (f00 - f10 - f01 + f11) * dc.x * dc.y;
            empty_cell = f00 + f10 + f01 + f11 == 0.0;
        } else {
            f00 = d[level + size_t(iy) * nx + ix];
            empty_cell = f00 == 0.0;
        }
    };
    const auto value_at = [&](double t) {
        const double fx = c0.x + t * dc.x - n[0];
        const double fy = c0.y + t * dc.y - n[1];
        const double bottom = f00 + (f10 - f00) * fx;
        const double top = f01 + (f11 - f01) * fx;
        return bottom + (top - bottom) * fy;
    };
    load();
    if (bilinear) {
        f_start = empty_cell ? 0.0 : value_at(0.0);
    }
    double s = 0.0;
    double weight_sum = 0.0;
    double weighted_position = 0.0;
    for (;;) {
        // Above the last level holding any density, moving up or level: nothing more to integrate.
        if (n[2] >= top_empty_level_ && step[2] >= 0) {
            break;
        }
        const double s_end = std::min({next[0], next[1], next[2], 1.0});
        double f_end = f_start;
        if (s_end > s && !empty_cell) {
            const double ds = s_end - s;
            double piece;
            if (bilinear) {
                // A bilinear function along a line is quadratic in s: the trapezoid plus its exact
                // correction.
                f_end = value_at(s_end);
                piece = (0.5 * (f_start + f_end) * ds - curvature * ds * ds * ds / 6.0) * length;
            } else {
                piece = f00 * ds * length;
            }
            if constexpr (Emission) {
                const double x = extinction_ * piece;
                if (x > 0.0) {
                    const double w = std::exp(-extinction_ * out.depth) * -std::expm1(-x);
                    weight_sum += w;
                    weighted_position += w * (s + ds * emission_centre(x));
                }
            }
            out.depth += piece;
            if (out.depth > limit) {
                return out;
            }
        }
        if (s_end >= 1.0) {
            break;
        }
        const int a = next[0] == s_end ? 0 : (next[1] == s_end ? 1 : 2);
        n[a] += step[a];
        next[a] += advance[a];
        if (a == 0) {
            ix = ix + step[0] == nx ? 0 : (ix + step[0] < 0 ? nx - 1 : ix + step[0]);
        } else if (a == 1) {
            iy = iy + step[1] == ny ? 0 : (iy + step[1] < 0 ? ny - 1 : iy + step[1]);
        }
        s = s_end;
        load();
        if (bilinear) {
            f_start = empty_cell ? 0.0 : (a == 2 || s_end <= 0.0 ? value_at(s) : f_end);
        }
    }
    if constexpr (Emission) {
        if (weight_sum > 0.0) {
            out.centroid = weighted_position / weight_sum;
        }
    }
    return out;
}

// The fur intervals of the ray o + t d, t in [t_min, t_max], in order (up to the first that ends on the
// skin, with stop_at_skin); each says whether it ends on the skin. Closed forms for the plane (the box over
// its square) and the sphere (two concentric spheres); the torus is found numerically (torus_intervals).
void ReferenceRenderer::intervals(glm::dvec3 o, glm::dvec3 d, double t_min, double t_max, bool stop_at_skin,
                                  std::vector<Interval>& out) const {
    out.clear();
    const ReferenceSurface& s = scene_.surface;
    const double length = scene_.fur_length;
    const auto add = [&](double t0, double t1, bool ends_on_skin) {
        t0 = std::max(t0, t_min);
        if (t1 > t_max) {
            t1 = t_max;
            ends_on_skin = false;
        }
        if (t1 > t0) {
            out.push_back({t0, t1, ends_on_skin});
        }
    };
    switch (s.kind) {
    case ReferenceSurface::Kind::plane: {
        const double half = 0.5 * s.size;
        const glm::dvec3 lo(-half, -half, 0.0);
        const glm::dvec3 hi(half, half, length);
        double enter = -kInfinity;
        double exit = kInfinity;
        bool exit_on_skin = false;
        for (int a = 0; a < 3; ++a) {
            if (d[a] == 0.0) {
                if (o[a] < lo[a] || o[a] > hi[a]) {
                    return;
                }
                continue;
            }
            const double ta = (lo[a] - o[a]) / d[a];
            const double tb = (hi[a] - o[a]) / d[a];
            enter = std::max(enter, std::min(ta, tb));
            const double far = std::max(ta, tb);
            if (far < exit) {
                exit = far;
                exit_on_skin = a == 2 && d[a] < 0.0;
            } else if (far == exit && a == 2 && d[a] < 0.0) {
                exit_on_skin = true; // through the skin's edge: the skin
            }
        }
        add(enter, exit, exit_on_skin);
        return;
    }
    case ReferenceSurface::Kind::sphere: {
        const double b = glm::dot(o, d);
        const double oo = glm::dot(o, o);
        const double outer = double(s.radius) + length;
        const double disc = b * b - (oo - outer * outer);
        if (!(disc > 0.0)) {
            return;
        }
        const double root = std::sqrt(disc);
        const double ta = -b - root;
        const double tb = -b + root;
        const double disc_skin = b * b - (oo - double(s.radius) * s.radius);
        if (disc_skin > 0.0) {
            const double root_skin = std::sqrt(disc_skin);
            const size_t before = out.size();
            add(ta, -b - root_skin, true);
            if (!(stop_at_skin && out.size() > before && out.back().ends_on_skin)) {
                add(-b + root_skin, tb, false);
            }
        } else {
            add(ta, tb, false);
        }
        return;
    }
    case ReferenceSurface::Kind::torus:
        torus_intervals(o, d, t_min, t_max, stop_at_skin, out);
        return;
    }
}

// The torus's fur intervals: sphere tracing (the distance to the outer torus and, inside the body, to the
// skin are exact: |(radial - R, z)| - (r + L) and r - |(radial - R, z)|) between them; inside the fur, steps
// of the distance to the nearer boundary (exact, so they cross none) but at least L / 16, and bisection
// where a step leaves it. A ray that dips below the skin (or out of the fur) and back within one L / 16
// step is missed: its dip is shallower than step^2 / (8 r), about 1/500 of a voxel.
void ReferenceRenderer::torus_intervals(glm::dvec3 o, glm::dvec3 d, double t_min, double t_max,
                                        bool stop_at_skin, std::vector<Interval>& out) const {
    const double length = scene_.fur_length;
    const double epsilon = 1e-7 * length;
    const double bracket = length / 16.0;
    const auto inside = [](const ShellPoint& s) { return s.h >= 0.0 && s.h <= 1.0; };
    double t = t_min;
    for (int iteration = 0; iteration < 1000000 && t < t_max; ++iteration) {
        const glm::dvec3 p = o + t * d;
        const ShellPoint s = shell_point(p);
        if (!inside(s)) {
            if (glm::length(p) > bound_radius_ && glm::dot(p, d) > 0.0) {
                return; // beyond the bounding sphere, moving away
            }
            const double distance = (s.h > 1.0 ? s.h - 1.0 : -s.h) * length;
            // At the boundary and moving into the fur: an interval starts; otherwise trace on.
            const ShellPoint ahead = shell_point(o + (t + epsilon) * d);
            const bool entering = s.h > 1.0 ? ahead.h < s.h : ahead.h > s.h;
            if (!(distance < epsilon && entering)) {
                t += std::max(distance, epsilon);
                continue;
            }
        }
        const double start = t;
        double h = s.h; // at t
        for (;;) {
            // The fur's boundaries are the tori of tube radius r and r + L, so min(h, 1 - h) L is the exact
            // distance to the nearest one: a step that long cannot cross one. Shorter than a bracket, the
            // bracket and the bisection below find the exit.
            const double te = std::min(t + std::max(bracket, std::min(h, 1.0 - h) * length), t_max);
            const ShellPoint se = shell_point(o + te * d);
            if (inside(se)) {
                t = te;
                h = se.h;
                if (te >= t_max) {
                    out.push_back({start, t_max, false});
                    return;
                }
                continue;
            }
            double lo = t;
            double hi = te;
            // To 1e-10 of the fur's length (a path error of 1e-10 L; 30 halvings of the bracket L / 16).
            for (int i = 0; i < 60 && hi - lo > 1e-10 * length; ++i) {
                const double mid = 0.5 * (lo + hi);
                (inside(shell_point(o + mid * d)) ? lo : hi) = mid;
            }
            if (lo > start) {
                out.push_back({start, lo, se.h < 0.0});
                if (se.h < 0.0 && stop_at_skin) {
                    return;
                }
            }
            t = hi + epsilon;
            break;
        }
    }
}

// integral rho dl (volume units) along o + t d over [t0, t1] inside the fur: chords of at most
// options.light_step voxels along each volume axis (the world ray is straight, its volume path curves with
// the surface: each chord is the straight volume segment between the exactly mapped ends), integrated exactly
// (chord()).
double ReferenceRenderer::march_depth(glm::dvec3 o, glm::dvec3 d, double t0, double t1, double limit) const {
    const double step = options_.light_step;
    double t = t0;
    ShellPoint s0 = shell_point(o + t * d);
    glm::dvec3 q0 = volume_point(s0);
    double dt = light_nominal_chord_;
    double depth = 0.0;
    while (t < t1) {
        double te;
        ShellPoint s1;
        glm::dvec3 q1;
        double stretch;
        for (;;) {
            te = std::min(t + dt, t1);
            s1 = shell_point(o + te * d);
            q1 = chord_end(s0, q0, s1);
            stretch = volume_stretch(q1 - q0);
            if (stretch <= step || dt <= light_min_chord_) {
                break;
            }
            dt = std::max(light_min_chord_, (te - t) * 0.9 * step / stretch);
        }
        depth += chord<false>(q0, q1, limit - depth).depth;
        if (depth > limit) {
            return depth;
        }
        if (stretch < 0.5 * step) {
            dt *= 1.5;
        }
        t = te;
        s0 = s1;
        q0 = q1;
    }
    return depth;
}

double ReferenceRenderer::transmittance_impl(glm::dvec3 p, glm::dvec3 w, bool on_skin,
                                             bool exact_plane) const {
    if (!finite(p) || !finite(w) || !(glm::length(w) > 0.0)) {
        return 0.0;
    }
    if (on_skin && !below_open_ && glm::dot(w, skin_normal(p)) <= 0.0) {
        return 0.0; // below the skin's tangent plane
    }
    const double limit = depth_limit_;
    thread_local std::vector<Interval> list;
    intervals(p, w, 0.0, kInfinity, !below_open_, list);
    if (!options_.mesh_shadows && list.size() > 1) {
        list.erase(list.begin() + 1, list.end()); // the fur around p only
    }
    if (!below_open_) {
        for (const Interval& interval : list) {
            if (interval.ends_on_skin) {
                return 0.0;
            }
        }
    }
    if (empty_) {
        return 1.0;
    }
    double depth = 0.0;
    for (const Interval& interval : list) {
        if (exact_plane && scene_.surface.kind == ReferenceSurface::Kind::plane) {
            // The plane's shell space is affine: the whole interval is one exact chord.
            const glm::dvec3 q0 = volume_point(shell_point(p + interval.t0 * w));
            const glm::dvec3 q1 = volume_point(shell_point(p + interval.t1 * w));
            depth += chord<false>(q0, q1, limit - depth).depth;
        } else {
            depth += march_depth(p, w, interval.t0, interval.t1, limit - depth);
        }
        if (depth > limit) {
            return 0.0;
        }
    }
    return std::exp(-extinction_ * depth);
}

double ReferenceRenderer::transmittance(glm::dvec3 p, glm::dvec3 w, bool on_skin) const {
    return transmittance_impl(p, w, on_skin, true);
}

double ReferenceRenderer::transmittance_marched(glm::dvec3 p, glm::dvec3 w, bool on_skin) const {
    return transmittance_impl(p, w, on_skin, false);
}

glm::dvec3 ReferenceRenderer::incident(glm::dvec3 p, bool on_skin) const {
    glm::dvec3 unused(0.0);
    return incident(p, on_skin, glm::dvec3(0.0), glm::dvec3(0.0), unused);
}

glm::dvec3 ReferenceRenderer::incident(glm::dvec3 p, bool on_skin, glm::dvec3 fibre, glm::dvec3 view,
                                       glm::dvec3& highlight) const {
    const bool flat = options_.light_medium != ReferenceOptions::LightMedium::curved;
    glm::dmat3 frame(1.0);
    glm::dvec3 q(0.0);
    if (flat) {
        frame = flat_frame(p);
        q = volume_point(shell_point(p));
        if (on_skin) {
            q.z = 0.0;
        }
    }
    const bool baked = !sh_.empty();
    const auto t_of = [&](glm::dvec3 w, bool light) {
        if (baked) {
            return baked_transfer(q, glm::normalize(frame * w), light);
        }
        return flat ? flat_transmittance(q, frame * w, on_skin) : transmittance(p, w, on_skin);
    };
    // S(fibre, w, view) of shaders/common/highlight.h in double; 0 without a fibre.
    const bool lit = glm::dot(fibre, fibre) > 0.0;
    const double exponent = scene_.highlight_exponent;
    const auto lobe = [&](glm::dvec3 w) {
        const double tl = glm::dot(fibre, w);
        const double tv = glm::dot(fibre, view);
        const double c =
            std::sqrt(std::max(1.0 - tl * tl, 0.0)) * std::sqrt(std::max(1.0 - tv * tv, 0.0)) - tl * tv;
        return c > 0.0 ? std::pow(c, exponent) : 0.0;
    };
    glm::dvec3 sum(0.0);
    highlight = glm::dvec3(0.0);
    for (size_t i = 0; i < light_directions_.size(); ++i) {
        const double t = t_of(light_directions_[i], true);
        sum += light_power_[i] * t;
        if (lit) {
            highlight += light_power_[i] * (t * lobe(light_directions_[i]));
        }
    }
    for (size_t i = 0; i < env_directions_.size(); ++i) {
        // The SH transfer rings negative; its product with the environment is the sum, negative parts too.
        const double t = t_of(env_directions_[i], false);
        if (t > 0.0 || baked) {
            sum += env_radiance_[i] * t;
            if (lit) {
                highlight += env_radiance_[i] * (t * lobe(env_directions_[i]));
            }
        }
    }
    highlight /= kPi;
    return sum;
}

double ReferenceRenderer::baked_transfer(glm::dvec3 q, glm::dvec3 d, bool light) const {
    if (light && options_.light_medium == ReferenceOptions::LightMedium::baked_sh_horizon && !(d.z > 0.0)) {
        return 0.0;
    }
    const auto cell_index = [](double x, double size, uint32_t n) {
        const int i = int(std::floor(x / size));
        return uint32_t(std::clamp(i - int(n) * int(std::floor(double(i) / n)), 0, int(n) - 1));
    };
    const uint32_t level = level_of(q.z);
    const size_t voxel = (size_t(level) * size_y_ + cell_index(q.y, cell_.y, size_y_)) * size_x_ +
                         cell_index(q.x, cell_.x, size_x_);
    if (light && !direct_map_.empty()) {
        // The voxel's map, bilinear between its texel centres as a filtered fetch of its block reads it.
        if (!(d.z > double(level_horizons_[level]))) {
            return 0.0;
        }
        const size_t texels = size_t(direct_map_size_) * direct_map_size_;
        return bake::direct_map_lookup(direct_map_.data() + voxel * texels, direct_map_size_,
                                       direct_map_horizon_, glm::vec3(d));
    }
    float y[shader::SH_MAX_COEFFS];
    shader::sh_eval(glm::vec3(d), int(bands_), y);
    double sum = 0.0;
    const float* t = sh_.data() + voxel * bands_ * bands_;
    for (uint32_t i = 0; i < bands_ * bands_; ++i) {
        sum += double(t[i]) * y[i];
    }
    return light && options_.light_medium == ReferenceOptions::LightMedium::baked_sh_horizon
               ? std::max(sum, 0.0)
               : sum;
}

glm::dmat3 ReferenceRenderer::volume_to_world(glm::dvec3 p) const {
    // By central differences of the closed-form shell space (smooth in u, v, h; exact on the plane).
    const ShellPoint s = shell_point(p);
    const double du_dx = 1.0 / (scene_.tiling.x * cell_.x * size_x_);
    const double dv_dy = 1.0 / (double(scene_.tiling.y) * cell_.y * size_y_);
    const double dh_dz = 1.0 / height_;
    constexpr double delta = 1e-6; // in u, v, h: a millionth of the surface, well above rounding
    const auto derivative = [&](glm::dvec3 step, double scale) {
        const glm::dvec3 a = world_point(s.u + step.x, s.v + step.y, s.h + step.z);
        const glm::dvec3 b = world_point(s.u - step.x, s.v - step.y, s.h - step.z);
        return (a - b) * (scale / (2.0 * delta));
    };
    return glm::dmat3(derivative({delta, 0.0, 0.0}, du_dx), derivative({0.0, delta, 0.0}, dv_dy),
                      derivative({0.0, 0.0, delta}, dh_dz));
}

glm::dmat3 ReferenceRenderer::flat_frame(glm::dvec3 p) const {
    if (options_.light_medium == ReferenceOptions::LightMedium::curved) {
        return glm::dmat3(1.0);
    }
    const glm::dmat3 m = volume_to_world(p);
    const double scale = glm::length(m[0]) * glm::length(m[1]) * glm::length(m[2]);
    if (!(std::abs(glm::determinant(m)) > 1e-9 * scale)) {
        throw Error("reference: the flat light medium is undefined at a point where the surface frame is "
                    "singular (the sphere's poles)");
    }
    if (options_.light_medium != ReferenceOptions::LightMedium::flat_orthonormal) {
        return glm::inverse(m); // J: world -> volume
    }
    const glm::dvec3 n = glm::normalize(m[2]);
    const glm::dvec3 t = glm::normalize(m[0] - glm::dot(m[0], n) * n);
    const glm::dvec3 b = glm::cross(n, t) * (glm::dot(glm::cross(n, t), m[1]) < 0.0 ? -1.0 : 1.0);
    return glm::transpose(glm::dmat3(t, b, n)); // rows T, B, N: w -> (w.T, w.B, w.N)
}

double ReferenceRenderer::flat_transmittance(glm::dvec3 q, glm::dvec3 d, bool on_skin) const {
    if (!finite(q) || !finite(d)) {
        return 0.0;
    }
    double t_exit = 0.0; // where the ray leaves the slab, in units of d
    if (d.z > 0.0) {
        t_exit = (height_ - q.z) / d.z;
    } else if (d.z < 0.0 && below_open_ && !on_skin) {
        t_exit = -q.z / d.z;
    } else if (d.z < 0.0 || !below_open_ || on_skin) {
        return 0.0; // into the skin (or along the skin's plane)
    } else {
        return empty_ ? 1.0 : 0.0; // parallel to the slab, below open: an endless path through the fur
    }
    if (empty_) {
        return 1.0;
    }
    const double depth = chord<false>(q, q + t_exit * d, depth_limit_).depth;
    return depth > depth_limit_ ? 0.0 : std::exp(-extinction_ * depth);
}

// Front-to-back emission-absorption: each chord of optical depth tau = r integral rho dl (at most
// options.step voxels per axis and max_optical_step deep) adds T (1 - e^-tau) albedo incident(x) with x
// where the chord's emission is centred, then T *= e^-tau; a ray that reaches the skin adds T times the
// skin's albedo incident(skin point).
RaySample ReferenceRenderer::trace(glm::dvec3 origin, glm::dvec3 direction, double t_min,
                                   double t_max) const {
    std::vector<EmissionSample> samples;
    RaySample out = trace_emission(origin, direction, t_min, t_max, samples);
    glm::dvec3 radiance(0.0);
    for (const EmissionSample& sample : samples) {
        glm::dvec3 highlight(0.0);
        radiance +=
            sample.weight * incident(sample.position, sample.on_skin, sample.fibre, sample.view, highlight) +
            sample.highlight * highlight;
    }
    out.radiance = radiance + out.radiance;
    return out;
}

// The view ray's march, the light at each chord left to the caller: trace() and render() add
// sample.weight * incident(sample.position) in the samples' order, then the background's share.
RaySample ReferenceRenderer::trace_emission(glm::dvec3 origin, glm::dvec3 direction, double t_min,
                                            double t_max, std::vector<EmissionSample>& samples) const {
    if (options_.shells > 0) {
        return trace_shells(origin, direction, t_min, t_max, samples);
    }
    RaySample out;
    std::vector<Interval> list;
    intervals(origin, direction, t_min, t_max, true, list);
    const double step = options_.step;
    const double max_tau = options_.max_optical_step;
    double transmittance = 1.0;
    for (const Interval& interval : list) {
        out.covered = true;
        double t = interval.t0;
        ShellPoint s0 = shell_point(origin + t * direction);
        glm::dvec3 q0 = volume_point(s0);
        double dt = nominal_chord_;
        bool opaque = false;
        while (t < interval.t1) {
            double te;
            ShellPoint s1;
            glm::dvec3 q1;
            double stretch;
            Chord c;
            double tau;
            for (;;) {
                te = std::min(t + dt, interval.t1);
                s1 = shell_point(origin + te * direction);
                q1 = chord_end(s0, q0, s1);
                stretch = volume_stretch(q1 - q0);
                if (stretch > step && dt > min_chord_) {
                    dt = std::max(min_chord_, (te - t) * 0.9 * step / stretch);
                    continue;
                }
                c = chord<true>(q0, q1, kInfinity);
                tau = extinction_ * c.depth;
                if (tau > max_tau && dt > min_chord_) {
                    dt = std::max(min_chord_, (te - t) * 0.9 * max_tau / tau);
                    continue;
                }
                break;
            }
            if (tau > 0.0) {
                const glm::dvec3 x = origin + (t + c.centroid * (te - t)) * direction;
                const glm::dvec3 q = q0 + c.centroid * (q1 - q0); // x on the volume chord
                const double share = transmittance * -std::expm1(-tau);
                EmissionSample sample{x, share * albedo_at(q, level_of(q.z)), false};
                if (scene_.highlight_strength > 0.0f) {
                    sample.highlight = share * double(scene_.highlight_strength);
                    sample.fibre = glm::normalize(volume_to_world(x) * direction_at(q.x, q.y, level_of(q.z)));
                    sample.view = -direction;
                }
                samples.push_back(sample);
                transmittance *= std::exp(-tau);
            }
            if (stretch < 0.5 * step && tau < 0.5 * max_tau) {
                dt *= 1.5;
            }
            t = te;
            s0 = s1;
            q0 = q1;
            if (transmittance < options_.min_transmittance) {
                opaque = true;
                break;
            }
        }
        if (opaque) {
            transmittance = 0.0;
            break;
        }
        if (interval.ends_on_skin) {
            const glm::dvec3 skin = origin + interval.t1 * direction;
            samples.push_back({skin, transmittance * albedo_at(volume_point(shell_point(skin)), 0), true});
            transmittance = 0.0;
            out.hit_skin = true;
            break;
        }
    }
    out.radiance = transmittance * glm::dvec3(scene_.background);
    out.transmittance = transmittance;
    return out;
}

// The bilinear sample of a level at volume point (x, y): between texel centres, wrapping in x and y (the
// shells' REPEAT sampler).
ReferenceRenderer::Texels ReferenceRenderer::texels(double x, double y) const {
    const double cx = x / cell_.x - 0.5;
    const double cy = y / cell_.y - 0.5;
    const double fx0 = std::floor(cx);
    const double fy0 = std::floor(cy);
    const int ix = wrap(int(fx0), int(size_x_));
    const int iy = wrap(int(fy0), int(size_y_));
    const int ix1 = ix + 1 == int(size_x_) ? 0 : ix + 1;
    const int iy1 = iy + 1 == int(size_y_) ? 0 : iy + 1;
    return {size_t(iy) * size_x_ + ix,
            size_t(iy) * size_x_ + ix1,
            size_t(iy1) * size_x_ + ix,
            size_t(iy1) * size_x_ + ix1,
            cx - fx0,
            cy - fy0};
}

// The density of `level` at volume point (x, y), bilinear with wrap (the shells' texture sampling).
double ReferenceRenderer::density_at(double x, double y, uint32_t level) const {
    const Texels t = texels(x, y);
    const float* d = density_.data() + size_t(level) * size_y_ * size_x_;
    const double bottom = d[t.i00] * (1.0 - t.fx) + d[t.i10] * t.fx;
    const double top = d[t.i01] * (1.0 - t.fx) + d[t.i11] * t.fx;
    return bottom * (1.0 - t.fy) + top * t.fy;
}

// The tint of `level` at volume point (x, y), sampled as the density: the tint texture's layer `level`
// through the density's sampler.
glm::dvec2 ReferenceRenderer::pair_at(const std::vector<float>& values, double x, double y,
                                      uint32_t level) const {
    const Texels t = texels(x, y);
    const float* d = values.data() + 2 * size_t(level) * size_y_ * size_x_;
    const auto texel = [&](size_t i) { return glm::dvec2(d[2 * i], d[2 * i + 1]); };
    const glm::dvec2 bottom = texel(t.i00) * (1.0 - t.fx) + texel(t.i10) * t.fx;
    const glm::dvec2 top = texel(t.i01) * (1.0 - t.fx) + texel(t.i11) * t.fx;
    return bottom * (1.0 - t.fy) + top * t.fy;
}

glm::dvec2 ReferenceRenderer::tint_at(double x, double y, uint32_t level) const {
    return tint_.empty() ? glm::dvec2(1.0, 0.0) : pair_at(tint_, x, y, level);
}

glm::dvec3 ReferenceRenderer::direction_at(double x, double y, uint32_t level) const {
    if (direction_.empty()) {
        return {0.0, 0.0, 1.0};
    }
    const glm::dvec2 xy = pair_at(direction_, x, y, level);
    return {xy.x, xy.y, std::sqrt(std::max(1.0 - xy.x * xy.x - xy.y * xy.y, 0.0))};
}

// fur_tint of the scene's albedo by the tint at q, in float as the shader computes it. Without a tint the
// albedo is returned untouched, so that an untinted bake renders exactly as before tints existed.
glm::dvec3 ReferenceRenderer::albedo_at(glm::dvec3 q, uint32_t level) const {
    if (tint_.empty()) {
        return glm::dvec3(scene_.albedo);
    }
    return glm::dvec3(shader::fur_tint(scene_.albedo, glm::vec2(tint_at(q.x, q.y, level))));
}

uint32_t ReferenceRenderer::level_of(double z) const {
    return uint32_t(std::clamp(std::floor(z / cell_.z), 0.0, double(size_z_ - 1)));
}

// The shell diagnostic (ReferenceOptions::shells): the shell renderer's slicing and opacity, exact light.
RaySample ReferenceRenderer::trace_shells(glm::dvec3 origin, glm::dvec3 direction, double t_min, double t_max,
                                          std::vector<EmissionSample>& samples) const {
    const ReferenceSurface& surface = scene_.surface;
    const uint32_t n = options_.shells;
    const double length = scene_.fur_length;
    // Where the ray enters the offset surface at height h (front faces only: the shells cull back faces).
    const auto enter = [&](double h) {
        if (surface.kind == ReferenceSurface::Kind::plane) {
            if (!(direction.z < 0.0)) {
                return kInfinity;
            }
            const double t = (h * length - origin.z) / direction.z;
            return shell_point(origin + t * direction).in_domain ? t : kInfinity;
        }
        const double radius = surface.radius + h * length;
        const double b = glm::dot(origin, direction);
        const double disc = b * b - (glm::dot(origin, origin) - radius * radius);
        return disc > 0.0 ? -b - std::sqrt(disc) : kInfinity;
    };
    RaySample out;
    const double skin = enter(0.0);
    const double t_end = std::min(t_max, skin);
    double transmittance = 1.0;
    for (uint32_t i = n; i-- > 0;) {
        const double t = enter(double(i + 1) / n);
        if (!(t >= t_min && t < t_end)) {
            continue;
        }
        out.covered = true;
        const uint32_t level = shader::shell_level(i, n, size_z_);
        ShellPoint s = shell_point(origin + t * direction);
        glm::dvec3 q = volume_point(s);
        const bool medium = options_.shell_opacity == ReferenceOptions::ShellOpacity::medium;
        // The view ray's volume path through a slab 1/n of the fur thick, from the local rates of change of
        // the volume point and the height along the ray (medium opacity).
        double path = 0.0;
        if (medium) {
            const double dt = 1e-3 * nominal_chord_;
            const ShellPoint ahead = shell_point(origin + (t + dt) * direction);
            if (options_.shell_slab_march) {
                const double alpha = slab_march(direction, dt, ahead, n, level, s, q);
                if (alpha > 0.0) {
                    push_shell_light(s, q, level, transmittance * alpha * albedo_at(q, level), samples);
                    transmittance *= 1.0 - alpha;
                }
                continue;
            }
            const double dh = std::abs(ahead.h - s.h);
            const double dq = glm::length(chord_end(s, q, ahead) - q);
            path = dh > 0.0 ? dq / (dh * n) : kInfinity;
            // The world length of the ray's way through the slab: at the local rate, or exact.
            double along =
                dh > 0.0 ? std::min(dt / (dh * n), shader::SHELL_MAX_PATH_RATIO * length / n) : 0.0;
            const bool exact = options_.shell_slab_path || options_.shell_slab_depth;
            if (exact) {
                const double exit = slab_exit(origin, direction, t, t_end, i, n);
                path = options_.shell_slab_depth ? march_depth(origin, direction, t, exit, kInfinity)
                                                 : slab_path(origin, direction, t, exit);
                along = std::max(exit - t, 0.0);
            }
            if (options_.shell_parallax && (dh > 0.0 || exact)) {
                // Where the light of the ray's path through the slab comes from, as the shells' parallax:
                // shell_emission_centre of the path's optical depth (from the density at the shell point, or
                // the exact one) along the path (at most SHELL_MAX_PATH_RATIO slab thicknesses at the local
                // rate); the level stays the slab's.
                const double depth = options_.shell_slab_depth
                                         ? extinction_ * path
                                         : extinction_ * density_at(q.x, q.y, level) * path;
                s = shell_point(origin + (t + along * double(shader::shell_emission_centre(float(depth)))) *
                                             direction);
                q = volume_point(s);
            }
        }
        const double rho = density_at(q.x, q.y, level);
        double alpha = std::clamp(rho, 0.0, 1.0);
        if (medium) {
            // With the slab's exact depth, `path` already holds integral rho dl through the slab.
            const double depth = options_.shell_slab_depth ? path : rho * path;
            alpha = std::isfinite(depth) ? -std::expm1(-extinction_ * depth) : 1.0;
        }
        if (alpha > 0.0) {
            push_shell_light(s, q, level, transmittance * alpha * albedo_at(q, level), samples);
            transmittance *= 1.0 - alpha;
        }
    }
    if (skin >= t_min && skin <= t_max) {
        out.covered = true;
        out.hit_skin = true;
        const ShellPoint s = shell_point(origin + skin * direction);
        const glm::dvec3 q = volume_point(s);
        const glm::dvec3 weight = transmittance * albedo_at(q, 0);
        if (options_.skin_own_light) {
            samples.push_back({world_point(s.u, s.v, 0.0), weight, true});
        } else {
            push_shell_light(s, q, 0, weight, samples);
        }
        transmittance = 0.0;
    }
    out.radiance = transmittance * glm::dvec3(scene_.background);
    out.transmittance = transmittance;
    return out;
}

// Where the view ray that enters shell i's slab (between heights i / n and (i + 1) / n) at t leaves it, the
// ray ending at t_end (the skin or the fur's end): on the shell below, or, where it passes above that one
// (the sphere), back out through shell i after crossing the slab, the climb out, one continuous chord. A
// ray that meets the shell below and later comes back out through the slab on the far side crosses it again
// behind the deeper slabs; as the shell renderer (shell_convex_path), that crossing is not counted here.
double ReferenceRenderer::slab_exit(glm::dvec3 origin, glm::dvec3 direction, double t, double t_end,
                                    uint32_t i, uint32_t n) const {
    const ReferenceSurface& surface = scene_.surface;
    const double bottom = double(i) / n * scene_.fur_length;
    if (surface.kind == ReferenceSurface::Kind::plane) {
        return std::min(t_end, (bottom - origin.z) / direction.z);
    }
    const double b = glm::dot(origin, direction);
    const double c = glm::dot(origin, origin);
    const double inner = surface.radius + bottom;
    const double disc_inner = b * b - (c - inner * inner);
    if (disc_inner > 0.0) {
        const double t_in = -b - std::sqrt(disc_inner);
        if (t_in >= t) {
            return std::min(t_end, t_in);
        }
    }
    const double outer = surface.radius + double(i + 1) / n * scene_.fur_length;
    return std::min(t_end, -b + std::sqrt(std::max(b * b - (c - outer * outer), 0.0)));
}

// The shell renderer's slab march (shell.frag's SLAB_MARCH) with the exact geometry's local quantities in
// place of the fragment's screen derivatives: the ray's rates of descent and of the volume point at the shell
// point (the differences over dt towards `ahead`), the shell's curvature 1 / (R + h L) (the plane's 0) per
// slab thickness L / n, the path P slab thicknesses as shell_path_shift takes it (shell_view_path), the
// path's image the straight line `across` = (volume rate) P L / n / |rate of descent| within the level, its
// optical depth at the local rate, extinction * rho * |volume rate| * (the path's t length), over
// shell_slab_taps midpoint taps composited front to back; the light where the taps' emission is centred.
double ReferenceRenderer::slab_march(glm::dvec3 direction, double dt, const ShellPoint& ahead, uint32_t n,
                                     uint32_t level, ShellPoint& s, glm::dvec3& q) const {
    const ReferenceSurface& surface = scene_.surface;
    const double length = scene_.fur_length;
    const glm::dvec3 rate = (chord_end(s, q, ahead) - q) / dt;
    // cos(theta) to the shell's normal: the world height lost per unit of world length along the ray.
    const double c = (s.h - ahead.h) * length / (dt * glm::length(direction));
    // A ray tangent to the shell where it enters (measure zero): no path, as the march's at cos(theta) = 0.
    if (!(c > 0.0)) {
        return 0.0;
    }
    const double thickness = length / n;
    const double curvature =
        surface.kind == ReferenceSurface::Kind::sphere ? thickness / (surface.radius + s.h * length) : 0.0;
    const double path = shader::shell_view_path(float(curvature), float(c));
    // The path's length in t, and its image in the level (x, y only: the slab's own level throughout).
    const double along = path * thickness / glm::length(direction);
    const glm::dvec2 across = glm::dvec2(rate) * along;
    const int taps =
        shader::shell_slab_taps(glm::vec2(across.x / cell_.x, across.y / cell_.y), glm::vec2(1.0f));
    const double depth_per_density = extinction_ * glm::length(rate) * along / taps;
    double clear = 1.0;
    double emitted = 0.0;
    double centre = 0.0;
    for (int j = 0; j < taps; ++j) {
        const double f = (j + 0.5) / taps;
        const double rho = density_at(q.x + across.x * f, q.y + across.y * f, level);
        const double a = clear * -std::expm1(-rho * depth_per_density);
        emitted += a;
        centre += a * f;
        clear -= a;
    }
    if (emitted > 0.0) {
        const glm::dvec2 shift = across * (centre / emitted);
        q.x += shift.x;
        q.y += shift.y;
        s.u += shift.x / (double(scene_.tiling.x) * cell_.x * size_x_);
        s.v += shift.y / (double(scene_.tiling.y) * cell_.y * size_y_);
    }
    return 1.0 - clear;
}

// The volume length of the view ray from t0 to t1 (inside the fur), as the sum of kSlabChords straight
// volume chords between exactly mapped points: each chord's error is its sagitta, second order in its
// length.
double ReferenceRenderer::slab_path(glm::dvec3 origin, glm::dvec3 direction, double t0, double t1) const {
    constexpr int kSlabChords = 32;
    ShellPoint s = shell_point(origin + t0 * direction);
    glm::dvec3 q = volume_point(s);
    double path = 0.0;
    for (int k = 1; k <= kSlabChords; ++k) {
        const ShellPoint next = shell_point(origin + (t0 + (t1 - t0) * k / kSlabChords) * direction);
        const glm::dvec3 q_next = chord_end(s, q, next);
        path += glm::length(q_next - q);
        s = next;
        q = q_next;
    }
    return path;
}

void ReferenceRenderer::push_shell_light(const ShellPoint& s, glm::dvec3 q, uint32_t level, glm::dvec3 weight,
                                         std::vector<EmissionSample>& samples) const {
    const double h = (level + 0.5) / size_z_;
    if (options_.shell_light_point == ReferenceOptions::ShellLightPoint::shell) {
        samples.push_back({world_point(s.u, s.v, h), weight, false});
        return;
    }
    // The texel grid of a level: centres at (i + 1/2) cells; the fetch's weights are the bilinear ones of
    // the point between the four centres around it.
    const double fx = q.x / cell_.x - 0.5;
    const double fy = q.y / cell_.y - 0.5;
    const double x0 = std::floor(fx);
    const double y0 = std::floor(fy);
    const double tx = fx - x0;
    const double ty = fy - y0;
    const double du_dx = 1.0 / (scene_.tiling.x * cell_.x * size_x_);
    const double dv_dy = 1.0 / (double(scene_.tiling.y) * cell_.y * size_y_);
    for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) {
            const double w = (i == 0 ? 1.0 - tx : tx) * (j == 0 ? 1.0 - ty : ty);
            if (w > 0.0) {
                const double u = (x0 + i + 0.5) * cell_.x * du_dx;
                const double v = (y0 + j + 0.5) * cell_.y * dv_dy;
                samples.push_back({world_point(u, v, h), w * weight, false});
            }
        }
    }
}

namespace {

// The pixels whose view rays one batch of render() traces before their light is evaluated: enough samples
// for the GPU's light pass to fill the device, few enough to hold (a covered pixel keeps one 56-byte sample
// per view chord that meets density, plus one for the skin).
constexpr size_t kBatchPixels = 16384;

} // namespace

void IncidentLight::evaluate(std::span<const EmissionSample> samples, std::span<glm::dvec3> incident,
                             std::span<glm::dvec3> highlight) const {
    for (const EmissionSample& s : samples) {
        if (s.highlight > 0.0) {
            throw Error("reference: this light integral does not integrate the fibres' highlight (render the "
                        "reference with its CPU light, or without --highlight)");
        }
    }
    evaluate(samples, incident);
    std::fill(highlight.begin(), highlight.end(), glm::dvec3(0.0));
}

namespace {

// The light at every sample by the renderer's own incident(), samples in parallel.
class CpuIncidentLight final : public IncidentLight {
public:
    explicit CpuIncidentLight(const ReferenceRenderer& renderer) : renderer_(renderer) {}
    void evaluate(std::span<const EmissionSample> samples, std::span<glm::dvec3> incident) const override {
        pelt::parallel_for(samples.size(), 16, [&](size_t begin, size_t end) {
            for (size_t i = begin; i < end; ++i) {
                incident[i] = renderer_.incident(samples[i].position, samples[i].on_skin);
            }
        });
    }
    void evaluate(std::span<const EmissionSample> samples, std::span<glm::dvec3> incident,
                  std::span<glm::dvec3> highlight) const override {
        pelt::parallel_for(samples.size(), 16, [&](size_t begin, size_t end) {
            for (size_t i = begin; i < end; ++i) {
                const EmissionSample& s = samples[i];
                if (s.highlight > 0.0) {
                    incident[i] = renderer_.incident(s.position, s.on_skin, s.fibre, s.view, highlight[i]);
                } else {
                    incident[i] = renderer_.incident(s.position, s.on_skin);
                    highlight[i] = glm::dvec3(0.0);
                }
            }
        });
    }

private:
    const ReferenceRenderer& renderer_;
};

} // namespace

ReferenceImage ReferenceRenderer::render(uint32_t width, uint32_t height, const IncidentLight* light) const {
    require(width >= 1 && height >= 1 && width <= 16384 && height <= 16384,
            "the image size must be in [1, 16384] in each axis");
    ReferenceImage image;
    image.width = width;
    image.height = height;
    image.rgba.assign(size_t(width) * height, glm::vec4(0.0f));
    image.covered.assign(size_t(width) * height, 0);
    image.skin.assign(size_t(width) * height, 0);
    const std::vector<uint8_t>& traced = options_.traced;
    require(traced.empty() || traced.size() == size_t(width) * height,
            "ReferenceOptions::traced holds " + std::to_string(traced.size()) +
                " entries, expected none or " + std::to_string(size_t(width) * height) + " (one per pixel)");
    image.traced = traced;
    const auto lit = [&](size_t pixel) { return traced.empty() || traced[pixel] != 0; };
    const glm::dmat4 inverse = glm::inverse(glm::dmat4(scene_.view_projection));
    const auto unproject = [&](double x, double y, double z) {
        const glm::dvec4 p = inverse * glm::dvec4(x, y, z, 1.0);
        return glm::dvec3(p) / p.w;
    };
    const CpuIncidentLight cpu_light(*this);
    const IncidentLight& evaluator = light ? *light : cpu_light;
    const double background_alpha = scene_.background.a;
    const uint32_t batch_rows = uint32_t(std::max<size_t>(1, kBatchPixels / width));
    for (uint32_t row0 = 0; row0 < height; row0 += batch_rows) {
        const uint32_t rows = std::min(batch_rows, height - row0);
        // Each row's samples, pixel after pixel, and where each pixel's end in them.
        std::vector<std::vector<EmissionSample>> row_samples(rows);
        std::vector<std::vector<size_t>> row_ends(rows, std::vector<size_t>(width));
        std::vector<RaySample> rays(size_t(rows) * width);
        pelt::parallel_for(rows, 1, [&](size_t begin, size_t end) {
            for (size_t r = begin; r < end; ++r) {
                const size_t y = row0 + r;
                for (uint32_t x = 0; x < width; ++x) {
                    // The pixel centre in Vulkan's normalised device coordinates (row 0 at y = -1).
                    const double nx = 2.0 * (x + 0.5) / width - 1.0;
                    const double ny = 2.0 * (y + 0.5) / height - 1.0;
                    const glm::dvec3 near = unproject(nx, ny, 0.0);
                    const glm::dvec3 far = unproject(nx, ny, 1.0);
                    const double span = glm::length(far - near);
                    RaySample& ray = rays[r * width + x];
                    const size_t before = row_samples[r].size();
                    if (finite(near) && finite(far) && span > 0.0) {
                        ray = trace_emission(near, (far - near) / span, 0.0, span, row_samples[r]);
                    } else {
                        ray.radiance = glm::dvec3(scene_.background);
                    }
                    if (!lit(y * width + x)) {
                        row_samples[r].resize(before); // marched for its coverage, not lit
                    }
                    row_ends[r][x] = row_samples[r].size();
                }
            }
        });
        std::vector<EmissionSample> samples;
        for (const std::vector<EmissionSample>& row : row_samples) {
            samples.insert(samples.end(), row.begin(), row.end());
        }
        std::vector<glm::dvec3> incident(samples.size());
        std::vector<glm::dvec3> highlight(samples.size());
        evaluator.evaluate(samples, incident, highlight);
        size_t first = 0; // the row's first sample in `samples`
        for (uint32_t r = 0; r < rows; ++r) {
            size_t begin = 0;
            for (uint32_t x = 0; x < width; ++x) {
                const RaySample& ray = rays[size_t(r) * width + x];
                glm::dvec3 radiance(0.0);
                for (size_t k = begin; k < row_ends[r][x]; ++k) {
                    const EmissionSample& sample = samples[first + k];
                    radiance += sample.weight * incident[first + k] + sample.highlight * highlight[first + k];
                }
                begin = row_ends[r][x];
                const size_t i = size_t(row0 + r) * width + x;
                const double alpha = 1.0 - ray.transmittance * (1.0 - background_alpha);
                image.rgba[i] = !ray.covered || lit(i)
                                    ? glm::vec4(glm::vec3(radiance + ray.radiance), float(alpha))
                                    : glm::vec4(0.0f);
                image.covered[i] = ray.covered ? 1 : 0;
                image.skin[i] = ray.hit_skin ? 1 : 0;
            }
            first += row_samples[r].size();
        }
        if (options_.progress) {
            options_.progress(double(row0 + rows) / height);
        }
    }
    return image;
}

ReferenceMedium ReferenceRenderer::medium() const {
    ReferenceMedium m;
    m.surface = scene_.surface;
    m.fur_length = scene_.fur_length;
    m.tiling = glm::dvec2(scene_.tiling);
    m.size[0] = size_x_;
    m.size[1] = size_y_;
    m.size[2] = size_z_;
    m.cell = cell_;
    m.height = height_;
    m.extinction = extinction_;
    m.below_open = below_open_;
    m.empty = empty_;
    m.top_empty_level = top_empty_level_;
    m.density_filter = options_.density;
    m.light_medium = options_.light_medium;
    m.mesh_shadows = options_.mesh_shadows;
    m.step = options_.light_step;
    m.depth_limit = depth_limit_;
    m.nominal_chord = light_nominal_chord_;
    m.min_chord = light_min_chord_;
    m.bound_radius = bound_radius_;
    m.density = density_;
    m.source_directions = light_directions_;
    m.source_directions.insert(m.source_directions.end(), env_directions_.begin(), env_directions_.end());
    m.source_power = light_power_;
    m.source_power.insert(m.source_power.end(), env_radiance_.begin(), env_radiance_.end());
    return m;
}

ReferenceImage render_reference(const ReferenceScene& scene, const bake::BakeResult& bake, uint32_t width,
                                uint32_t height, const ReferenceOptions& options) {
    return ReferenceRenderer(scene, bake, options).render(width, height);
}

std::vector<std::byte> to_rgba16f(const ReferenceImage& image) {
    std::vector<std::byte> texels(image.rgba.size() * 8);
    auto* halves = reinterpret_cast<uint16_t*>(texels.data());
    for (size_t i = 0; i < image.rgba.size(); ++i) {
        for (int c = 0; c < 4; ++c) {
            halves[4 * i + c] = glm::packHalf1x16(image.rgba[i][c]);
        }
    }
    return texels;
}

namespace {

void check_same_size(std::span<const std::byte> rgba16f, const ReferenceImage& reference, const char* what) {
    if (rgba16f.size() != size_t(reference.width) * reference.height * 8) {
        throw Error(std::string(what) + ": " + std::to_string(rgba16f.size()) + " bytes of RGBA16F for a " +
                    std::to_string(reference.width) + "x" + std::to_string(reference.height) + " reference");
    }
    const size_t n = size_t(reference.width) * reference.height;
    if (reference.covered.size() != n || !(reference.traced.empty() || reference.traced.size() == n)) {
        throw Error(std::string(what) + ": the reference's covered or traced mask does not match its " +
                    std::to_string(reference.width) + "x" + std::to_string(reference.height) + " pixels");
    }
}

double psnr(double sum_squares, size_t count, double peak) {
    if (count == 0) {
        return 0.0;
    }
    const double mse = sum_squares / double(count);
    return mse > 0.0 ? 10.0 * std::log10(peak * peak / mse) : kInfinity;
}

} // namespace

std::vector<uint8_t> silhouette_band(const ReferenceImage& reference, uint32_t radius) {
    const uint32_t w = reference.width;
    const uint32_t h = reference.height;
    const size_t n = size_t(w) * h;
    if (reference.skin.size() != n || reference.covered.size() != n) {
        return {};
    }
    // The pixels on either side of a skin edge, then every covered pixel within `radius` of one.
    std::vector<uint8_t> edge(n, 0);
    for (uint32_t y = 0; y < h; ++y) {
        for (uint32_t x = 0; x < w; ++x) {
            const size_t i = size_t(y) * w + x;
            if (x + 1 < w && reference.skin[i] != reference.skin[i + 1]) {
                edge[i] = edge[i + 1] = 1;
            }
            if (y + 1 < h && reference.skin[i] != reference.skin[i + w]) {
                edge[i] = edge[i + w] = 1;
            }
        }
    }
    std::vector<uint8_t> band(n, 0);
    const int r = int(radius);
    for (int y = 0; y < int(h); ++y) {
        for (int x = 0; x < int(w); ++x) {
            if (!edge[size_t(y) * w + x]) {
                continue;
            }
            for (int v = std::max(0, y - r); v <= std::min(int(h) - 1, y + r); ++v) {
                for (int u = std::max(0, x - r); u <= std::min(int(w) - 1, x + r); ++u) {
                    const size_t j = size_t(v) * w + u;
                    band[j] = reference.covered[j];
                }
            }
        }
    }
    return band;
}

ImageComparison compare_with_reference(std::span<const std::byte> rgba16f, const ReferenceImage& reference) {
    check_same_size(rgba16f, reference, "compare_with_reference");
    const uint32_t w = reference.width;
    const uint32_t h = reference.height;
    const std::vector<std::byte> a8 = encode_srgb8(rgba16f, w, h);
    const std::vector<std::byte> reference16 = to_rgba16f(reference);
    const std::vector<std::byte> b8 = encode_srgb8(reference16, w, h);
    const auto* a16 = reinterpret_cast<const uint16_t*>(rgba16f.data());
    const auto* b16 = reinterpret_cast<const uint16_t*>(reference16.data());
    const std::vector<uint8_t> band = silhouette_band(reference, silhouette_radius);
    // Sums over the known pixels of the background, the silhouette band and the interior (the covered
    // pixels out of the band), each over RGB.
    struct Sums {
        double srgb = 0.0;
        double linear = 0.0;
        double mean = 0.0;
        double mean_reference = 0.0;
        size_t pixels = 0;
    };
    Sums background;
    Sums in_band;
    Sums interior;
    ImageComparison out;
    for (size_t p = 0; p < size_t(w) * h; ++p) {
        const bool covered = reference.covered[p] != 0;
        const bool banded = !band.empty() && band[p] != 0;
        out.covered_pixels += covered ? 1 : 0;
        out.silhouette_pixels += banded ? 1 : 0;
        out.interior_pixels += covered && !banded ? 1 : 0;
        if (!reference_pixel_known(reference, p)) {
            continue;
        }
        Sums& sums = !covered ? background : (banded ? in_band : interior);
        ++sums.pixels;
        for (int c = 0; c < 3; ++c) {
            const double d8 = double(int(a8[4 * p + c]) - int(b8[4 * p + c]));
            const double va = glm::unpackHalf1x16(a16[4 * p + c]);
            const double vb = glm::unpackHalf1x16(b16[4 * p + c]);
            sums.srgb += d8 * d8;
            sums.linear += (va - vb) * (va - vb);
            sums.mean += va;
            sums.mean_reference += vb;
            if (covered) {
                out.max_abs_srgb8 = std::max(out.max_abs_srgb8, std::abs(d8));
            }
        }
    }
    out.lit_pixels = in_band.pixels + interior.pixels;
    // The covered pixels' means. Lit everywhere: over all of them. Sampled: post-stratified, the band's
    // and the interior's means over their lit pixels weighted by the two sets' shares of the whole image's
    // covered pixels (known from the coverage of every pixel), when both have lit pixels; otherwise over
    // the lit ones.
    const auto covered_mean = [&](double Sums::*field) {
        const double lit = double(3 * out.lit_pixels);
        if (reference.traced.empty() || in_band.pixels == 0 || interior.pixels == 0) {
            return lit > 0.0 ? (in_band.*field + interior.*field) / lit : 0.0;
        }
        const double band_share = double(out.silhouette_pixels) / double(out.covered_pixels);
        return band_share * in_band.*field / double(3 * in_band.pixels) +
               (1.0 - band_share) * interior.*field / double(3 * interior.pixels);
    };
    const auto to_db = [](double mse, double peak) {
        return mse > 0.0 ? 10.0 * std::log10(peak * peak / mse) : kInfinity;
    };
    const double srgb_mse = covered_mean(&Sums::srgb);
    const double linear_mse = covered_mean(&Sums::linear);
    if (out.lit_pixels > 0) {
        out.psnr_srgb8_covered = to_db(srgb_mse, 255.0);
        out.psnr_linear_covered = to_db(linear_mse, 1.0);
        out.mean_linear = covered_mean(&Sums::mean);
        out.mean_linear_reference = covered_mean(&Sums::mean_reference);
    }
    // The whole image: the background's error (every uncovered pixel is known) and the covered mean for
    // every covered pixel; the sum of all without a mask.
    const double all = 3.0 * double(w) * double(h);
    if (reference.traced.empty()) {
        out.psnr_srgb8 = psnr(background.srgb + in_band.srgb + interior.srgb, size_t(all), 255.0);
        out.psnr_linear = psnr(background.linear + in_band.linear + interior.linear, size_t(all), 1.0);
    } else if (out.lit_pixels > 0 || out.covered_pixels == 0) {
        const double covered = 3.0 * double(out.covered_pixels);
        out.psnr_srgb8 = to_db((background.srgb + covered * srgb_mse) / all, 255.0);
        out.psnr_linear = to_db((background.linear + covered * linear_mse) / all, 1.0);
    }
    out.psnr_srgb8_silhouette = psnr(in_band.srgb, 3 * in_band.pixels, 255.0);
    out.psnr_linear_silhouette = psnr(in_band.linear, 3 * in_band.pixels, 1.0);
    out.psnr_srgb8_interior = psnr(interior.srgb, 3 * interior.pixels, 255.0);
    return out;
}

std::vector<std::byte> error_image(std::span<const std::byte> rgba16f, const ReferenceImage& reference,
                                   float scale) {
    check_same_size(rgba16f, reference, "error_image");
    const uint32_t w = reference.width;
    const uint32_t h = reference.height;
    const std::vector<std::byte> a8 = encode_srgb8(rgba16f, w, h);
    const std::vector<std::byte> b8 = encode_srgb8(to_rgba16f(reference), w, h);
    std::vector<std::byte> out(a8.size());
    for (size_t p = 0; p < size_t(w) * h; ++p) {
        for (int c = 0; c < 3; ++c) {
            // 0 where a sampled reference has no value (ReferenceOptions::traced).
            const float d = !reference_pixel_known(reference, p)
                                ? 0.0f
                                : std::abs(float(int(a8[4 * p + c]) - int(b8[4 * p + c]))) * scale;
            out[4 * p + c] = std::byte(uint8_t(std::min(255.0f, std::round(d))));
        }
        out[4 * p + 3] = std::byte{255};
    }
    return out;
}

} // namespace pelt::engine
