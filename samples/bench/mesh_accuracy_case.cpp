// pelt-bench's three-mesh accuracy case (docs/accuracy.md "Three meshes"): for the plane, the sphere and
// the torus, the default fur in `pelt render`'s default scene drawn by the shell renderer (PRT, 16 shells,
// medium opacity, 5 bands) and by the reference renderer (its light integral on the CPU or the device),
// compared per covered pixel, after a 4 x 4 box filter, and in the band along the skin's silhouette.
#include "mesh_accuracy_case.h"
#include "bench_util.h"
#include "reference_store.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <glm/gtc/packing.hpp>

#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/bake/sampling.h"
#include "pelt/bake/stages.h"
#include "pelt/core/parallel.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"

namespace pelt::bench {

namespace {

std::string number(double v, int digits) {
    return fixed(v, digits, "identical");
}

// The error image's scale, as the plane's accuracy case: |difference| of the 8-bit sRGB values times this.
constexpr float error_scale = 4.0f;

// A sampled reference's blocks, box_psnr's 4 x 4 so that every block drawn counts in the box filter.
constexpr uint32_t sample_block = 4;

// One row of the table: `image` (RGBA16F) against `truth`, with the time `ms` that made `truth` (0: none,
// or from the cache).
std::string table_row(const std::string& mesh, const std::string& image_name, const std::string& against,
                      const std::vector<std::byte>& image, const engine::ReferenceImage& truth, double ms) {
    const engine::ImageComparison c = engine::compare_with_reference(image, truth);
    std::ostringstream row;
    row << "| " << mesh << " | " << image_name << " | " << against << " | " << c.covered_pixels << " | "
        << number(c.psnr_srgb8_covered, 2) << " | " << number(c.psnr_linear_covered, 2) << " | "
        << number(box_psnr(image, truth, 4), 2) << " | " << c.silhouette_pixels << " | "
        << number(c.psnr_srgb8_silhouette, 2) << " | " << number(c.psnr_linear_silhouette, 2) << " | "
        << number(c.psnr_srgb8_interior, 2) << " | " << number(c.psnr_srgb8, 2) << " | "
        << number(c.max_abs_srgb8, 0) << " | " << number(c.mean_linear, 4) << " / "
        << number(c.mean_linear_reference, 4) << " | " << (ms > 0.0 ? number(ms / 1000.0, 1) : "-") << " | "
        << (ms > 0.0 && c.lit_pixels > 0 ? number(ms / double(c.lit_pixels), 2) : "-") << " |";
    // A sampled reference's two columns (docs/accuracy.md "Sampled references").
    if (!truth.traced.empty()) {
        const std::optional<PsnrRange> range = sampled_psnr_range(image, truth, sample_block);
        row << ' ' << c.lit_pixels << " | "
            << (range ? number(range->low, 2) + " .. " + number(range->high, 2) : std::string("-")) << " |";
    }
    row << '\n';
    std::cout << row.str() << std::flush;
    return row.str();
}

// The parts of PRT's SH lighting one by one (docs/accuracy.md "The SH lighting's parts"): the shell
// diagnostic with one of PRT's light approximations at a time against the diagnostic, then all of them
// together, and PRT against that (what is left: SH truncation, the lobe fit, storage).
// The rows, and the exact light at the voxel centres the bent bake's parts are measured against.
struct LightParts {
    std::string rows;
    engine::ReferenceImage centres;
};

LightParts light_part_rows(const MeshAccuracyOptions& options, const std::string& name,
                           const engine::ReferenceScene& scene, const bake::BakeResult& bake,
                           const engine::ReferenceOptions& diagnostic_options,
                           const engine::ReferenceImage& diagnostic, const std::vector<std::byte>& prt,
                           const gpu::Context* light_device) {
    using Options = engine::ReferenceOptions;
    const auto variant = [&](const std::string& label, const std::function<void(Options&)>& change,
                             const gpu::Context* device) {
        Options o = diagnostic_options;
        change(o);
        double ms = 0.0;
        engine::ReferenceImage image = cached_reference(options.cache, name + " diagnostic, " + label, scene,
                                                        bake, options.width, options.height, o, &ms, device);
        return std::pair(std::move(image), ms);
    };
    std::string rows;
    const auto [skin, skin_ms] = variant(
        "skin lit at the skin", [](Options& o) { o.skin_own_light = true; }, light_device);
    rows += table_row(name, "diagnostic, skin lit at the skin", "shell diagnostic", engine::to_rgba16f(skin),
                      diagnostic, skin_ms);
    const auto [centres, centres_ms] = variant(
        "light at voxel centres",
        [](Options& o) { o.shell_light_point = Options::ShellLightPoint::voxel_centres; }, light_device);
    rows += table_row(name, "diagnostic, light at voxel centres", "shell diagnostic",
                      engine::to_rgba16f(centres), diagnostic, centres_ms);
    // The flat media are the CPU's.
    const auto [flat, flat_ms] = variant(
        "flat light", [](Options& o) { o.light_medium = Options::LightMedium::flat; }, nullptr);
    rows += table_row(name, "diagnostic, flat light", "shell diagnostic", engine::to_rgba16f(flat),
                      diagnostic, flat_ms);
    const auto [frame, frame_ms] = variant(
        "flat light, orthonormal frame",
        [](Options& o) { o.light_medium = Options::LightMedium::flat_orthonormal; }, nullptr);
    rows += table_row(name, "diagnostic, flat light, orthonormal frame", "diagnostic, flat light",
                      engine::to_rgba16f(frame), flat, frame_ms);
    const auto [all, all_ms] = variant(
        "PRT's light points",
        [](Options& o) {
            o.shell_light_point = Options::ShellLightPoint::voxel_centres;
            o.light_medium = Options::LightMedium::flat;
        },
        nullptr);
    rows += table_row(name, "diagnostic, PRT's light points (voxel centres, flat)", "shell diagnostic",
                      engine::to_rgba16f(all), diagnostic, all_ms);
    rows += table_row(name, "PRT, flat bake", "diagnostic, PRT's light points", prt, all, 0.0);
    // The bake's SH transfer at the same points: the SH truncation's share, with the directional lights
    // through the SH and with their horizon.
    const auto baked = [&](Options::LightMedium medium) {
        return variant(
            medium == Options::LightMedium::baked_sh ? "baked SH" : "baked SH, lights with their horizon",
            [medium](Options& o) {
                o.shell_light_point = Options::ShellLightPoint::voxel_centres;
                o.light_medium = medium;
            },
            nullptr);
    };
    const auto [sh, sh_ms] = baked(Options::LightMedium::baked_sh);
    rows += table_row(name, "diagnostic, baked SH transfer at voxel centres",
                      "diagnostic, PRT's light points", engine::to_rgba16f(sh), all, sh_ms);
    const auto [horizon, horizon_ms] = baked(Options::LightMedium::baked_sh_horizon);
    rows += table_row(name, "diagnostic, baked SH, lights with their horizon",
                      "diagnostic, PRT's light points", engine::to_rgba16f(horizon), all, horizon_ms);
    const auto [lobes, lobes_ms] = variant(
        "baked lobes",
        [](Options& o) {
            o.shell_light_point = Options::ShellLightPoint::voxel_centres;
            o.light_medium = Options::LightMedium::baked_lobes;
        },
        nullptr);
    rows += table_row(name, "diagnostic, baked ZH lobes at voxel centres", "diagnostic, baked SH",
                      engine::to_rgba16f(lobes), sh, lobes_ms);
    rows += table_row(name, "PRT, flat bake", "diagnostic, baked ZH lobes", prt, lobes, 0.0);
    // The truncation again with the whole diagnostic on nearest density, the medium the bake's traversal
    // reads: what of the baked SH's error is the bilinear medium the bake does not see.
    const auto nearest = [&](const std::string& label, Options::LightMedium medium) {
        return variant(
            label,
            [medium](Options& o) {
                o.density = engine::DensityFilter::nearest;
                o.shell_light_point = Options::ShellLightPoint::voxel_centres;
                o.light_medium = medium;
            },
            nullptr);
    };
    const auto [exact_nearest, exact_nearest_ms] =
        nearest("PRT's light points, nearest", Options::LightMedium::flat);
    const auto [sh_nearest, sh_nearest_ms] = nearest("baked SH, nearest", Options::LightMedium::baked_sh);
    rows += table_row(name, "diagnostic, baked SH at voxel centres, nearest density",
                      "diagnostic, PRT's light points, nearest density", engine::to_rgba16f(sh_nearest),
                      exact_nearest, sh_nearest_ms);
    return {std::move(rows), std::move(centres)};
}

// The shell diagnostic of the frame's n shells with the medium opacity (docs/accuracy.md "The shell
// diagnostic"), on the reference's options.
engine::ReferenceOptions shell_diagnostic_options(const engine::ReferenceOptions& reference_options,
                                                  uint32_t shells) {
    engine::ReferenceOptions o = reference_options;
    o.shells = shells;
    o.shell_opacity = engine::ReferenceOptions::ShellOpacity::medium;
    return o;
}

// That diagnostic with the shells' own slab march on the exact geometry (ReferenceOptions::shell_slab_march),
// lit through `medium` at the voxel centres: bent_part_rows' and march_rows' images, one cache key.
engine::ReferenceOptions slab_march_options(const engine::ReferenceOptions& diagnostic_options,
                                            engine::ReferenceOptions::LightMedium medium) {
    engine::ReferenceOptions o = diagnostic_options;
    o.shell_light_point = engine::ReferenceOptions::ShellLightPoint::voxel_centres;
    o.light_medium = medium;
    o.shell_slab_march = true;
    return o;
}

// The same chain for the bent bake (docs/accuracy.md "The bent bake's curvature, swept"): the exact light
// at the voxel centres (the mesh's own medium, which the bent bake bends to), then the bent bake's SH
// transfer there (the bent transfer's truncation and the bake's geometry), its lobes (the ZH fit), and
// PRT with the bent bake against those lobes (the shells' evaluation: the lobes' rotation, the band table,
// the direct lights' fit, the interpolation between voxel centres).
std::string bent_part_rows(const MeshAccuracyOptions& options, const std::string& name,
                           const engine::ReferenceScene& scene, const bake::BakeResult& bent,
                           const engine::ReferenceOptions& diagnostic_options,
                           const engine::ReferenceImage& centres, const engine::ReferenceImage& exact_limit,
                           const std::vector<std::byte>& prt) {
    using Options = engine::ReferenceOptions;
    using Medium = Options::LightMedium;
    // The diagnostic of the bent bake lit at the voxel centres through `medium`, on the default slabs or on
    // the slab march's exact limit (each slab's exact depth, its light where it is emitted; docs/accuracy.md
    // "The slab march").
    const auto variant = [&](const std::string& label, Medium medium, bool exact_slabs) {
        Options o = diagnostic_options;
        o.shell_light_point = Options::ShellLightPoint::voxel_centres;
        o.light_medium = medium;
        o.shell_slab_depth = exact_slabs;
        o.shell_parallax = exact_slabs;
        double ms = 0.0;
        engine::ReferenceImage image = cached_reference(options.cache, name + " " + label, scene, bent,
                                                        options.width, options.height, o, &ms, nullptr);
        return std::pair(std::move(image), ms);
    };
    std::string rows;
    const auto [sh, sh_ms] = variant("diagnostic, bent baked SH", Medium::baked_sh, false);
    rows += table_row(name, "diagnostic, bent bake's SH transfer at voxel centres",
                      "diagnostic, light at voxel centres", engine::to_rgba16f(sh), centres, sh_ms);
    const auto [lobes, lobes_ms] = variant("diagnostic, bent baked lobes", Medium::baked_lobes, false);
    rows += table_row(name, "diagnostic, bent bake's ZH lobes at voxel centres", "diagnostic, bent bake's SH",
                      engine::to_rgba16f(lobes), sh, lobes_ms);
    rows += table_row(name, "PRT default", "diagnostic, bent bake's ZH lobes", prt, lobes, 0.0);
    // The same chain on the exact limit: the light at the voxel centres, then the bent lobes there, then PRT
    // against them.
    const auto [at_centres, centres_ms] =
        variant("exact slab depths with parallax, light at voxel centres", Medium::curved, true);
    rows +=
        table_row(name, "exact slab depths with parallax, light at voxel centres",
                  "exact slab depths with parallax", engine::to_rgba16f(at_centres), exact_limit, centres_ms);
    const auto [marched_lobes, marched_ms] =
        variant("exact slab depths with parallax, bent lobes", Medium::baked_lobes, true);
    rows += table_row(name, "exact slab depths with parallax, bent bake's ZH lobes at voxel centres",
                      "exact slab depths with parallax, light at voxel centres",
                      engine::to_rgba16f(marched_lobes), at_centres, marched_ms);
    rows += table_row(name, "PRT default", "exact slab depths with parallax, bent bake's ZH lobes", prt,
                      marched_lobes, 0.0);
    // The sun through the bake's direct-light map instead (the sky through the lobes), as PRT reads it.
    if (bent.has_direct_map()) {
        const auto [mapped, mapped_ms] =
            variant("exact slab depths with parallax, bent lobes and direct-light map",
                    Medium::baked_lobes_map, true);
        rows += table_row(name,
                          "exact slab depths with parallax, bent lobes and direct-light map at voxel centres",
                          "exact slab depths with parallax, light at voxel centres",
                          engine::to_rgba16f(mapped), at_centres, mapped_ms);
        rows +=
            table_row(name, "PRT default", "exact slab depths with parallax, bent lobes and direct-light map",
                      prt, mapped, 0.0);
        // The shells' own march on the exact geometry (ReferenceOptions::shell_slab_march), lit the same
        // way: the march's approximations against the exact slabs, then PRT against the march, what the
        // drawing adds (facets, screen derivatives, interpolated frames, storage, fins).
        Options o = slab_march_options(diagnostic_options, Medium::baked_lobes_map);
        double march_ms = 0.0;
        const engine::ReferenceImage march =
            cached_reference(options.cache, name + " shells' slab march, bent lobes and direct-light map",
                             scene, bent, options.width, options.height, o, &march_ms, nullptr);
        rows += table_row(name, "shells' slab march, bent lobes and direct-light map at voxel centres",
                          "exact slab depths with parallax, bent lobes and direct-light map",
                          engine::to_rgba16f(march), mapped, march_ms);
        rows += table_row(name, "PRT default", "shells' slab march, bent lobes and direct-light map", prt,
                          march, 0.0);
        // And the march lit by the exact light at the voxel centres, against the reference: the most the
        // shells' march could reach with an exact transfer.
        const engine::ReferenceImage march_exact = cached_reference(
            options.cache, name + " shells' slab march, light at voxel centres", scene, bent, options.width,
            options.height, slab_march_options(diagnostic_options, Medium::curved), &march_ms, nullptr);
        rows += table_row(name, "shells' slab march, light at voxel centres",
                          "exact slab depths with parallax, light at voxel centres",
                          engine::to_rgba16f(march_exact), at_centres, march_ms);
    }
    return rows;
}

// The default bake with its transfer taken on the sphere instead of the flat tiled slab (docs/accuracy.md
// "The SH lighting's parts"): each voxel's transmittance over the bake's directions is the reference's
// exact light ray through the sphere's curved medium (nearest density and the bake's min_transmittance,
// as the bake's traversal reads it) from that voxel's centre in one tile, the directions taken in the
// surface frame there (T along u, B along v, N the normal, as the bake's x, y, z); then projected to SH
// as the bake does and fitted to lobes by the bake's ZH fit. The tile is the one at latitude 36 degrees,
// where the layout's u and v metrics agree (the flat bake's isotropic voxels), so only the curvature
// differs from the flat bake.
bake::BakeResult curved_transfer_bake(const engine::ReferenceScene& scene, const bake::BakeResult& flat) {
    engine::ReferenceOptions options;
    options.density = engine::DensityFilter::nearest;
    options.min_transmittance = flat.config.transfer.min_transmittance;
    const engine::ReferenceRenderer reference(scene, flat, options);
    const bake::BakeConfig& config = flat.config;
    const uint32_t nx = config.volume.size[0];
    const uint32_t ny = config.volume.size[1];
    const uint32_t nz = config.volume.size[2];
    const uint32_t bands = config.transfer.bands;
    const uint32_t coeffs = config.coeff_count();
    const std::vector<glm::vec3> directions = bake::transfer_directions(config);
    std::vector<float> basis(directions.size() * coeffs);
    for (size_t n = 0; n < directions.size(); ++n) {
        float y[shader::SH_MAX_COEFFS];
        shader::sh_eval(directions[n], int(bands), y);
        std::copy_n(y, coeffs, &basis[n * coeffs]);
    }
    // The tile row holding the latitude where a tile is as long along u as along v, cos(latitude) 2 pi /
    // tiling.x = pi / tiling.y (36 degrees north on the default layout), v = 1/2 + latitude / pi.
    const double tile_v = std::floor(
        (0.5 + std::acos(double(scene.tiling.x) / (2.0 * scene.tiling.y)) / 3.14159265358979323846) *
        scene.tiling.y);
    const double weight = 4.0 * 3.14159265358979323846 / double(directions.size());
    bake::BakeResult curved = flat;
    curved.sh.assign(config.voxel_count() * coeffs, 0.0f);
    pelt::parallel_for(config.voxel_count(), 64, [&](size_t begin, size_t end) {
        for (size_t index = begin; index < end; ++index) {
            const uint32_t i = uint32_t(index % nx);
            const uint32_t j = uint32_t((index / nx) % ny);
            const uint32_t k = uint32_t(index / (size_t(nx) * ny));
            const double u = (i + 0.5) / nx / scene.tiling.x;
            const double v = (tile_v + (j + 0.5) / ny) / scene.tiling.y;
            const double h = (k + 0.5) / nz;
            const glm::dvec3 x = reference.world_point(u, v, h);
            const glm::dvec3 n = reference.skin_normal(x);
            const glm::dvec3 du =
                reference.world_point(u + 1e-6, v, h) - reference.world_point(u - 1e-6, v, h);
            const glm::dvec3 t = glm::normalize(du - glm::dot(du, n) * n);
            const glm::dvec3 b = glm::cross(n, t);
            double c[shader::SH_MAX_COEFFS] = {};
            for (size_t d = 0; d < directions.size(); ++d) {
                const glm::dvec3 w =
                    double(directions[d].x) * t + double(directions[d].y) * b + double(directions[d].z) * n;
                const double transmittance = reference.transmittance(x, w);
                for (uint32_t l = 0; l < coeffs; ++l) {
                    c[l] += transmittance * basis[d * coeffs + l];
                }
            }
            for (uint32_t l = 0; l < coeffs; ++l) {
                curved.sh[index * coeffs + l] = float(weight * c[l]);
            }
        }
    });
    curved.lobes = bake::zh_fit::run_cpu(config, curved.sh);
    return curved;
}

// The default bake's config bent to `curvature` (transfer.curvature), baked on the device (timed, stderr).
bake::BakeResult bent_bake(const gpu::Context& ctx, const bake::BakeResult& flat, float curvature,
                           const std::string& name) {
    bake::BakeConfig config = flat.config;
    config.transfer.curvature = curvature;
    bake::BakeOptions bake_options;
    bake_options.context = &ctx;
    const auto start = std::chrono::steady_clock::now();
    bake::BakeResult bent = bake::bake(config, bake_options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << name << ": baked with transfer.curvature " << curvature << " in " << seconds << " s\n";
    return bent;
}

// One mesh: its reference and (plane, sphere) shell diagnostic, cached; its PRT image; their comparisons
// as table rows; the images.
// The fibres' highlight (docs/rendering.md "Highlights"): the reference with it (the CPU's light: the GPU's
// does not integrate it) against PRT with it (the sun and the sky's dominant light), PRT without it, with
// the rest of the sky through its SH too (Highlight::environment), with the sun alone, and with the sun and
// the sky all through its SH.
std::string highlight_rows(const gpu::Context& ctx, const MeshAccuracyOptions& options,
                           const std::string& name, const engine::ReferenceScene& scene,
                           const bake::BakeResult& bake, const engine::Frame& frame,
                           engine::ShellRenderer& renderer, engine::OffscreenTarget& target,
                           const engine::MeshGpu& mesh, const engine::FurAsset& fur,
                           const std::vector<std::byte>& prt, glm::vec4 background,
                           const engine::ReferenceOptions& reference_options) {
    engine::ReferenceScene lit = scene;
    lit.highlight_strength = options.highlight;
    lit.highlight_exponent = options.highlight_exponent;
    double ms = 0.0;
    const engine::ReferenceImage reference =
        cached_reference(options.cache, name + " reference with highlight", lit, bake, options.width,
                         options.height, reference_options, &ms, nullptr);
    const std::string label =
        "highlight " + number(options.highlight, 2) + ", exponent " + number(options.highlight_exponent, 0);
    engine::Frame highlighted = frame;
    highlighted.highlight.strength = options.highlight;
    highlighted.highlight.exponent = options.highlight_exponent;
    highlighted.highlight.lights = engine::highlight_lights(scene.lighting, fur.bands());
    const std::vector<std::byte> with =
        engine::render_to_image(ctx, renderer, target, mesh, fur, highlighted, background);
    std::string rows = table_row(name, "PRT default, " + label, "reference, " + label, with, reference, ms);
    rows += table_row(name, "PRT default (no highlight)", "reference, " + label, prt, reference, 0.0);
    // With the rest of the lighting too (Highlight::environment), then the sun alone without and with the
    // rest (the sky all through its SH).
    engine::Frame with_rest = highlighted;
    with_rest.highlight.environment = true;
    rows += table_row(name, "PRT default, " + label + ", with the environment", "reference, " + label,
                      engine::render_to_image(ctx, renderer, target, mesh, fur, with_rest, background),
                      reference, 0.0);
    engine::Frame sun_only = highlighted;
    sun_only.highlight.lights = scene.lighting.lights;
    rows += table_row(name, "PRT default, " + label + ", the sun alone", "reference, " + label,
                      engine::render_to_image(ctx, renderer, target, mesh, fur, sun_only, background),
                      reference, 0.0);
    engine::Frame sky_sh = sun_only;
    sky_sh.highlight.environment = true;
    rows += table_row(
        name, "PRT default, " + label + ", the sun and the sky all through its SH", "reference, " + label,
        engine::render_to_image(ctx, renderer, target, mesh, fur, sky_sh, background), reference, 0.0);
    if (!options.images.empty()) {
        const std::filesystem::path dir(options.images);
        const std::string stem = "accuracy-meshes-" + name + "-highlight";
        const uint32_t w = options.width;
        const uint32_t h = options.height;
        engine::write_png(dir / (stem + "-prt.png"), w, h, engine::encode_srgb8(with, w, h));
        engine::write_png(dir / (stem + "-reference.png"), w, h,
                          engine::encode_srgb8(engine::to_rgba16f(reference), w, h));
        engine::write_png(dir / (stem + "-error.png"), w, h,
                          engine::error_image(with, reference, error_scale));
    }
    return rows;
}

// The sun through the SH lighting as the paper has it (direct lights off), and through the direct lights'
// fit at other off-cap weights (docs/rendering.md "Direct lights"), the fur's fit rebuilt for each.
std::string direct_light_rows(const gpu::Context& ctx, const MeshAccuracyOptions& options,
                              const std::string& name, const bake::BakeResult& bake,
                              const engine::FurAsset& fur, const engine::Frame& frame,
                              engine::ShellRenderer& renderer, engine::OffscreenTarget& target,
                              const engine::MeshGpu& mesh, const engine::ReferenceImage& reference,
                              glm::vec4 background) {
    engine::Frame sh_sun = frame;
    sh_sun.direct_lights.clear();
    std::string rows = table_row(
        name, "PRT default, sun through the SH (direct lights off)", "reference",
        engine::render_to_image(ctx, renderer, target, mesh, fur, sh_sun, background), reference, 0.0);
    // The weight is the refit's: these rows refit whether or not the fur has a direct-light map.
    engine::Frame refit = frame;
    refit.direct_map = false;
    for (const float weight : options.direct_weights) {
        const engine::FurAsset weighted(ctx, bake, {}, weight);
        rows += table_row(name, "PRT default, sun through the refit, off-cap weight " + number(weight, 2),
                          "reference",
                          engine::render_to_image(ctx, renderer, target, mesh, weighted, refit, background),
                          reference, 0.0);
    }
    return rows;
}

// The pixels a sampled reference lights (MeshAccuracyOptions::sample_blocks): the reference's view rays
// marched without light for its coverage, then sample_blocks of them.
std::vector<uint8_t> sampled_pixels(const MeshAccuracyOptions& options, const std::string& name,
                                    const engine::ReferenceScene& scene, const bake::BakeResult& bake) {
    engine::ReferenceOptions coverage_options;
    coverage_options.directions = options.directions;
    coverage_options.traced.assign(size_t(options.width) * options.height, 0);
    const auto start = std::chrono::steady_clock::now();
    const engine::ReferenceImage coverage =
        engine::render_reference(scene, bake, options.width, options.height, coverage_options);
    size_t population = 0;
    std::vector<uint8_t> mask = sample_blocks(coverage, sample_block, options.sample_blocks, &population);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cerr << name << ": " << std::min<size_t>(options.sample_blocks, population) << " of " << population
              << " blocks of " << sample_block << "x" << sample_block
              << " pixels holding covered ones drawn (" << seconds << " s for the coverage)\n";
    return mask;
}

// PRT default with one of its parts changed at a time: without the fins at the silhouette edges
// (docs/rendering.md "Fins"), with the shells' parallax ("Parallax"), with flat slabs ("Curved slabs"):
// what each does to the band and the rest.
std::string without_rows(const gpu::Context& ctx, const std::string& name, const engine::FurAsset& fur,
                         const engine::Frame& frame, engine::ShellRenderer& renderer,
                         engine::OffscreenTarget& target, const engine::MeshGpu& mesh,
                         const engine::ReferenceImage& reference, glm::vec4 background) {
    const auto row = [&](const std::string& label, const engine::Frame& changed) {
        return table_row(name, label, "reference",
                         engine::render_to_image(ctx, renderer, target, mesh, fur, changed, background),
                         reference, 0.0);
    };
    engine::Frame without_fins = frame;
    without_fins.fins = false;
    std::string rows = row("PRT default without fins", without_fins);
    // The shells' front faces alone (docs/rendering.md "Far crossings"): the view rays' way out of the fur
    // not counted.
    engine::Frame front_only = frame;
    front_only.far_crossings = !frame.far_crossings;
    rows += row(frame.far_crossings ? "PRT default without the far crossings"
                                    : "PRT default with the far crossings",
                front_only);
    // The parallax only without the slab march, which has its own.
    engine::Frame with_parallax = frame;
    with_parallax.parallax = true;
    with_parallax.slab_march = false;
    rows += row(frame.slab_march ? "PRT default without the slab march, with parallax"
                                 : "PRT default with parallax",
                with_parallax);
    engine::Frame with_march = frame;
    with_march.slab_march = !frame.slab_march;
    rows += row(frame.slab_march ? "PRT default without the slab march" : "PRT default with the slab march",
                with_march);
    engine::Frame flat_slabs = frame;
    flat_slabs.opacity = engine::ShellOpacity::medium_flat;
    rows += row("PRT default, flat slabs (opacity medium-flat)", flat_slabs);
    // The direct lights through the refit instead of the fur's map (docs/rendering.md "Direct-light map").
    if (fur.has_direct_map()) {
        engine::Frame refit = frame;
        refit.direct_map = false;
        rows += row("PRT default, sun through the refit (direct-light map off)", refit);
    }
    // The direct lights kept from the fur's side where the mesh's surface ends (docs/rendering.md "Open
    // edges"): as the tiled bake has it, as if the fur went on past the edges.
    if (mesh.open_edges()) {
        engine::Frame closed = frame;
        closed.open_edges = false;
        rows += row("PRT default without the open edges", closed);
    }
    return rows;
}

// The shell diagnostic's rows (plane and sphere): PRT's shells, medium opacity and sample heights lit
// exactly, against the reference (the slicing's error) and PRT against it (the SH lighting's), with and
// without the parallax, then the light's parts for the flat bake and, when the mesh has one, the bent.
std::string diagnostic_rows(const MeshAccuracyOptions& options, const std::string& name,
                            const engine::ReferenceScene& scene, const bake::BakeResult& bake,
                            const bake::BakeResult* bent, const engine::ReferenceOptions& reference_options,
                            uint32_t shells, const engine::ReferenceImage& reference,
                            const std::vector<std::byte>& flat_prt, const std::vector<std::byte>& prt,
                            const gpu::Context* light_device) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    std::string rows;
    const engine::ReferenceOptions diagnostic_options = shell_diagnostic_options(reference_options, shells);
    double diagnostic_ms = 0.0;
    const engine::ReferenceImage diagnostic =
        cached_reference(options.cache, name + " shell diagnostic", scene, bake, w, h, diagnostic_options,
                         &diagnostic_ms, light_device);
    rows += table_row(name, "shell diagnostic", "reference", engine::to_rgba16f(diagnostic), reference,
                      diagnostic_ms);
    // The same shells with one option changed, against the reference.
    using Options = engine::ReferenceOptions;
    const auto variant = [&](const std::string& label, const std::function<void(Options&)>& change) {
        Options o = diagnostic_options;
        change(o);
        double ms = 0.0;
        engine::ReferenceImage image =
            cached_reference(options.cache, name + " " + label, scene, bake, w, h, o, &ms, light_device);
        rows += table_row(name, label, "reference", engine::to_rgba16f(image), reference, ms);
        return image;
    };
    // Read with the parallax (docs/rendering.md "Parallax"): what it does to the slicing. With the view ray's
    // exact path through each slab, then each slab's exact optical depth along it, alone and with the light
    // where that depth is emitted (docs/accuracy.md "The slab march"): what an exact slab would give.
    variant("shell diagnostic with parallax", [](Options& o) { o.shell_parallax = true; });
    variant("shell diagnostic, exact slab paths", [](Options& o) { o.shell_slab_path = true; });
    variant("shell diagnostic, exact slab depths", [](Options& o) { o.shell_slab_depth = true; });
    const engine::ReferenceImage exact_limit =
        variant("shell diagnostic, exact slab depths with parallax", [](Options& o) {
            o.shell_slab_depth = true;
            o.shell_parallax = true;
        });
    rows += table_row(name, "PRT, flat bake", "shell diagnostic", flat_prt, diagnostic, 0.0);
    const LightParts parts =
        light_part_rows(options, name, scene, bake, diagnostic_options, diagnostic, flat_prt, light_device);
    rows += parts.rows;
    if (bent != nullptr) {
        rows +=
            bent_part_rows(options, name, scene, *bent, diagnostic_options, parts.centres, exact_limit, prt);
    }
    return rows;
}

// PRT against the shells' slab march on the exact geometry lit as PRT is (the bent lobes and the
// direct-light map, bent_part_rows' row, read from the cache): the drawing's part of the renderer's error
// taken apart. PRT without fins, with float32 unit-vector storage, and on the --mesh-details finer facets;
// and the march lit by the exact light against the reference.
std::string march_rows(const gpu::Context& ctx, const MeshAccuracyOptions& options, const std::string& name,
                       const engine::ReferenceScene& scene, const bake::BakeResult& bent,
                       const engine::ReferenceOptions& reference_options,
                       const engine::ReferenceImage& reference, const engine::FurAsset& default_fur,
                       const engine::Frame& frame, engine::ShellRenderer& renderer,
                       engine::OffscreenTarget& target, const engine::MeshGpu& mesh_gpu,
                       glm::vec4 background) {
    using Medium = engine::ReferenceOptions::LightMedium;
    const engine::ReferenceOptions diagnostic = shell_diagnostic_options(reference_options, frame.shells);
    const std::string against = "shells' slab march, bent lobes and direct-light map";
    const engine::ReferenceImage march =
        cached_reference(options.cache, name + " " + against, scene, bent, options.width, options.height,
                         slab_march_options(diagnostic, Medium::baked_lobes_map), nullptr, nullptr);
    const auto row = [&](const std::string& label, const engine::MeshGpu& mesh, const engine::FurAsset& fur,
                         const engine::Frame& changed) {
        return table_row(name, label, against,
                         engine::render_to_image(ctx, renderer, target, mesh, fur, changed, background),
                         march, 0.0);
    };
    // (PRT default against the march is bent_part_rows' row.) The march lit by the exact light at the voxel
    // centres, against the reference: the shells' march with an exact transfer and no drawing.
    const engine::ReferenceImage exact_light = cached_reference(
        options.cache, name + " shells' slab march, light at voxel centres", scene, bent, options.width,
        options.height, slab_march_options(diagnostic, Medium::curved), nullptr, nullptr);
    std::string rows = table_row(name, "shells' slab march, light at voxel centres", "reference",
                                 engine::to_rgba16f(exact_light), reference, 0.0);
    engine::Frame without_fins = frame;
    without_fins.fins = false;
    rows += row("PRT default without fins", mesh_gpu, default_fur, without_fins);
    const engine::FurAsset float_fur(
        ctx, bent, engine::StorageOptions{engine::Precision::float32, engine::AxisEncoding::unit_vector});
    rows += row("PRT default, float32 unit-vector storage", mesh_gpu, float_fur, frame);
    for (const uint32_t detail : options.mesh_details) {
        const engine::MeshGpu finer(ctx, engine::make_builtin(name, detail));
        rows += row("PRT default on the mesh's facets " + std::to_string(detail) + " x finer", finer,
                    default_fur, frame);
    }
    return rows;
}

// The torus's curvature per covered pixel, from its first fur point along the pixel's view ray (the ray's
// closest hit of the torus of tube radius r + L, by sphere tracing): the fur length L times the skin's mean
// curvature there, (1 / r + cos v / (R + r cos v)) / 2, and times its normal curvature along the sun's
// tangential direction, kappa_u cos^2 a + kappa_v sin^2 a (a the angle of that direction to u). NaN where
// the ray meets no fur.
struct PixelCurvatures {
    std::vector<float> mean;
    std::vector<float> sun;
};

PixelCurvatures torus_pixel_curvatures(const engine::ReferenceScene& scene, uint32_t w, uint32_t h,
                                       glm::vec3 sun) {
    const double big = scene.surface.major_radius;
    const double r = scene.surface.minor_radius;
    const double tube = r + scene.fur_length;
    const glm::dmat4 inverse = glm::inverse(glm::dmat4(scene.view_projection));
    PixelCurvatures out;
    out.mean.assign(size_t(w) * h, std::numeric_limits<float>::quiet_NaN());
    out.sun = out.mean;
    for (uint32_t y = 0; y < h; ++y) {
        for (uint32_t x = 0; x < w; ++x) {
            const glm::dvec2 ndc(2.0 * (x + 0.5) / w - 1.0, 2.0 * (y + 0.5) / h - 1.0);
            const glm::dvec4 a = inverse * glm::dvec4(ndc, 0.0, 1.0);
            const glm::dvec4 b = inverse * glm::dvec4(ndc, 1.0, 1.0);
            const glm::dvec3 origin = glm::dvec3(a) / a.w;
            const glm::dvec3 end = glm::dvec3(b) / b.w;
            const double far = glm::length(end - origin);
            const glm::dvec3 d = (end - origin) / far;
            double t = 0.0;
            bool hit = false;
            for (int step = 0; step < 512 && t < far; ++step) {
                const glm::dvec3 p = origin + t * d;
                const double distance = std::hypot(std::hypot(p.x, p.y) - big, p.z) - tube;
                if (distance < 1e-7) {
                    hit = true;
                    break;
                }
                t += distance;
            }
            if (!hit) {
                continue;
            }
            const glm::dvec3 p = origin + t * d;
            const double radial = std::hypot(p.x, p.y);
            const double v = std::atan2(p.z, radial - big);
            const double kappa_u = std::cos(v) / (big + r * std::cos(v));
            const double kappa_v = 1.0 / r;
            const glm::dvec3 outward(p.x / radial, p.y / radial, 0.0);
            const glm::dvec3 n = std::cos(v) * outward + glm::dvec3(0.0, 0.0, std::sin(v));
            const glm::dvec3 u_dir(-outward.y, outward.x, 0.0);
            const glm::dvec3 s = glm::dvec3(sun) - glm::dot(glm::dvec3(sun), n) * n;
            const double s2 = glm::dot(s, s);
            const double c2 = s2 > 1e-12 ? glm::dot(s, u_dir) * glm::dot(s, u_dir) / s2 : 0.5;
            const size_t i = size_t(y) * w + x;
            out.mean[i] = float(scene.fur_length * 0.5 * (kappa_u + kappa_v));
            out.sun[i] = float(scene.fur_length * (kappa_u * c2 + kappa_v * (1.0 - c2)));
        }
    }
    return out;
}

// An estimate of what a bake whose bend followed the torus's curvature would give (an experiment,
// --curvature-blend): PRT drawn with bakes bent to each of `scales` times the default curvature, and per
// pixel the two images whose curvatures bracket the pixel's (torus_pixel_curvatures) blended linearly in
// the curvature (the end layers beyond them), once keyed by the mean curvature and once by the sun's; then
// the frame's light in two parts, the sky (its SH) blended by the mean curvature and the sun (per fragment)
// by its own, their sum: what a renderer that bent each direct light's transfer by the surface's normal
// curvature along the light would give.
std::string curvature_blend_rows(const gpu::Context& ctx, const MeshAccuracyOptions& options,
                                 const std::string& name, const engine::ReferenceScene& scene,
                                 const bake::BakeResult& bake, float curvature, const engine::Frame& frame,
                                 engine::ShellRenderer& renderer, engine::OffscreenTarget& target,
                                 const engine::MeshGpu& mesh_gpu, const engine::ReferenceImage& reference,
                                 glm::vec4 background) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    const auto decode = [&](const std::vector<std::byte>& image) {
        std::vector<glm::vec4> decoded(size_t(w) * h);
        for (size_t i = 0; i < decoded.size(); ++i) {
            uint16_t half[4];
            std::memcpy(half, image.data() + 8 * i, 8);
            decoded[i] = glm::vec4(glm::unpackHalf1x16(half[0]), glm::unpackHalf1x16(half[1]),
                                   glm::unpackHalf1x16(half[2]), glm::unpackHalf1x16(half[3]));
        }
        return decoded;
    };
    // The sky alone (the frame's SH less the direct lights', no direct light) over the background, and the
    // direct lights alone (their own SH taken out again: nothing left in the SH) over nothing.
    const engine::DirectionalSource& sun = frame.direct_lights.front();
    engine::Frame sky = frame;
    sky.lighting = engine::without_lights(frame.lighting, frame.direct_lights);
    sky.direct_lights.clear();
    // The direct lights' own SH, which the renderer takes out again.
    engine::Frame direct = frame;
    direct.lighting.coefficients.assign(direct.lighting.coefficients.size(), glm::vec3(0.0f));
    for (const engine::DirectionalSource& light : frame.direct_lights) {
        engine::accumulate(direct.lighting,
                           engine::directional_light(light.direction, light.radiance, direct.lighting.bands));
    }
    std::vector<float> layers;
    std::vector<std::vector<glm::vec4>> images;
    std::vector<std::vector<glm::vec4>> sky_images;
    std::vector<std::vector<glm::vec4>> direct_images;
    for (const float scale : options.curvature_blend) {
        const engine::FurAsset fur(ctx, bent_bake(ctx, bake, scale * curvature, name));
        images.push_back(
            decode(engine::render_to_image(ctx, renderer, target, mesh_gpu, fur, frame, background)));
        sky_images.push_back(
            decode(engine::render_to_image(ctx, renderer, target, mesh_gpu, fur, sky, background)));
        direct_images.push_back(
            decode(engine::render_to_image(ctx, renderer, target, mesh_gpu, fur, direct, glm::vec4(0.0f))));
        layers.push_back(scale * curvature);
    }
    const PixelCurvatures k = torus_pixel_curvatures(scene, w, h, sun.direction);
    // Pixel i of the layers' images blended at curvature c.
    const auto blend = [&](const std::vector<std::vector<glm::vec4>>& set, size_t i, float c) {
        if (!std::isfinite(c)) {
            return set.front()[i];
        }
        size_t j = 0;
        while (j + 1 < layers.size() && layers[j + 1] < c) {
            ++j;
        }
        if (j + 1 == layers.size()) {
            return set.back()[i];
        }
        const float f = std::clamp((c - layers[j]) / (layers[j + 1] - layers[j]), 0.0f, 1.0f);
        return glm::mix(set[j][i], set[j + 1][i], f);
    };
    std::string rows;
    std::string list;
    for (const float scale : options.curvature_blend) {
        list += (list.empty() ? "" : ", ") + number(scale, 3);
    }
    engine::ReferenceImage blended;
    blended.width = w;
    blended.height = h;
    blended.rgba.resize(size_t(w) * h);
    for (const auto& [key, label] :
         {std::pair(&k.mean, "mean curvature"), std::pair(&k.sun, "sun's curvature")}) {
        for (size_t i = 0; i < size_t(w) * h; ++i) {
            blended.rgba[i] = blend(images, i, (*key)[i]);
        }
        rows += table_row(
            name, std::string("PRT blended by the ") + label + " between bakes at " + list + " x default",
            "reference", engine::to_rgba16f(blended), reference, 0.0);
    }
    for (size_t i = 0; i < size_t(w) * h; ++i) {
        // The two parts' radiance adds; their alpha is the same fur's (the bends differ in light only).
        const glm::vec4 sky_part = blend(sky_images, i, k.mean[i]);
        blended.rgba[i] =
            glm::vec4(glm::vec3(sky_part) + glm::vec3(blend(direct_images, i, k.sun[i])), sky_part.a);
    }
    rows += table_row(name,
                      "PRT blended, the sky by the mean curvature and the sun by its own, between bakes at " +
                          list + " x default",
                      "reference", engine::to_rgba16f(blended), reference, 0.0);
    return rows;
}

// PRT on finer facets of the same mesh (--mesh-details) and at other shell counts (--shell-counts, with the
// shell diagnostic at that count on the plane and the sphere), each against the reference.
std::string drawing_rows(const gpu::Context& ctx, const MeshAccuracyOptions& options, const std::string& name,
                         const engine::ReferenceScene& scene, const bake::BakeResult& bake,
                         const engine::ReferenceOptions& reference_options,
                         const engine::ReferenceImage& reference, const engine::FurAsset& default_fur,
                         const engine::Frame& frame, engine::ShellRenderer& renderer,
                         engine::OffscreenTarget& target, const engine::MeshGpu& mesh_gpu,
                         glm::vec4 background, const gpu::Context* light_device) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    std::string rows;
    for (const uint32_t detail : options.mesh_details) {
        const engine::MeshGpu finer(ctx, engine::make_builtin(name, detail));
        rows += table_row(
            name, "PRT default on the mesh's facets " + std::to_string(detail) + " x finer", "reference",
            engine::render_to_image(ctx, renderer, target, finer, default_fur, frame, background), reference,
            0.0);
    }
    for (const uint32_t count : options.shell_counts) {
        engine::Frame more = frame;
        more.shells = count;
        rows +=
            table_row(name, "PRT default at " + std::to_string(count) + " shells", "reference",
                      engine::render_to_image(ctx, renderer, target, mesh_gpu, default_fur, more, background),
                      reference, 0.0);
        if (name != "torus") {
            engine::ReferenceOptions diagnostic = reference_options;
            diagnostic.shells = count;
            diagnostic.shell_opacity = engine::ReferenceOptions::ShellOpacity::medium;
            double ms = 0.0;
            const std::string label = "shell diagnostic at " + std::to_string(count) + " shells";
            const engine::ReferenceImage image = cached_reference(options.cache, name + " " + label, scene,
                                                                  bake, w, h, diagnostic, &ms, light_device);
            rows += table_row(name, label, "reference", engine::to_rgba16f(image), reference, ms);
        }
    }
    return rows;
}

// One PRT row per --direct-maps size: the default fur (`config`, bent where the mesh's is) baked again with
// an M x M direct-light map.
std::string direct_map_rows(const gpu::Context& ctx, const MeshAccuracyOptions& options,
                            const std::string& name, bake::BakeConfig config, const engine::Frame& frame,
                            engine::ShellRenderer& renderer, engine::OffscreenTarget& target,
                            const engine::MeshGpu& mesh_gpu, const engine::ReferenceImage& reference,
                            glm::vec4 background) {
    std::string rows;
    for (const uint32_t size : options.direct_maps) {
        config.transfer.direct_map = size;
        bake::BakeOptions bake_options;
        bake_options.context = &ctx;
        bake::BakeTimings timings;
        const engine::FurAsset mapped(ctx, bake::bake(config, bake_options, &timings));
        std::cerr << name << ": direct-light map " << size << " x " << size << " in "
                  << timings.direct_map->wall_ms << " ms\n";
        rows += table_row(
            name, "PRT default, direct-light map " + std::to_string(size) + " x " + std::to_string(size),
            "reference", engine::render_to_image(ctx, renderer, target, mesh_gpu, mapped, frame, background),
            reference, 0.0);
    }
    return rows;
}

// Other bends of the default fur than its own: each --curvature-scales multiple of the default curvature,
// each --bend-pairs pair of bends, the blend experiment of --curvature-blend, the torus's tube curvature L /
// r, and with --curved-transfer the sphere's transfer taken on the sphere itself.
std::string other_bend_rows(const gpu::Context& ctx, const MeshAccuracyOptions& options,
                            const std::string& name, const engine::ReferenceScene& scene,
                            const bake::BakeResult& bake, float curvature, float fur_length,
                            const engine::Frame& frame, engine::ShellRenderer& renderer,
                            engine::OffscreenTarget& target, const engine::MeshGpu& mesh_gpu,
                            const engine::ReferenceImage& reference, glm::vec4 background) {
    std::string rows;
    for (const float scale : options.curvature_scales) {
        if (curvature > 0.0f) {
            const float k = std::min(1.0f, scale * curvature);
            const engine::FurAsset scaled_fur(ctx, bent_bake(ctx, bake, k, name));
            rows += table_row(
                name, "PRT, transfer.curvature " + number(scale, 3) + " x default = " + number(k, 4),
                "reference",
                engine::render_to_image(ctx, renderer, target, mesh_gpu, scaled_fur, frame, background),
                reference, 0.0);
        }
    }
    for (size_t i = 0; i + 1 < options.bend_pairs.size(); i += 2) {
        const std::vector<bake::BakeResult> bends{bent_bake(ctx, bake, options.bend_pairs[i], name),
                                                  bent_bake(ctx, bake, options.bend_pairs[i + 1], name)};
        const engine::FurAsset pair(ctx, bends);
        rows += table_row(name,
                          "PRT with bends " + number(options.bend_pairs[i], 4) + " and " +
                              number(options.bend_pairs[i + 1], 4),
                          "reference",
                          engine::render_to_image(ctx, renderer, target, mesh_gpu, pair, frame, background),
                          reference, 0.0);
    }
    if (name == "torus" && !options.curvature_blend.empty()) {
        rows += curvature_blend_rows(ctx, options, name, scene, bake, curvature, frame, renderer, target,
                                     mesh_gpu, reference, background);
    }
    if (name == "torus") {
        const float tube = fur_length / engine::reference_surface(name).minor_radius;
        const engine::FurAsset tube_fur(ctx, bent_bake(ctx, bake, tube, name));
        rows +=
            table_row(name, "PRT, transfer.curvature L / r = " + number(tube, 4), "reference",
                      engine::render_to_image(ctx, renderer, target, mesh_gpu, tube_fur, frame, background),
                      reference, 0.0);
    }
    if (name == "sphere" && options.curved_transfer) {
        const auto start = std::chrono::steady_clock::now();
        const bake::BakeResult curved = curved_transfer_bake(scene, bake);
        const double bake_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::cerr << "sphere: the transfer taken on the sphere in " << bake_s << " s\n";
        const engine::FurAsset curved_fur(ctx, curved);
        rows +=
            table_row(name, "PRT, transfer taken on the sphere", "reference",
                      engine::render_to_image(ctx, renderer, target, mesh_gpu, curved_fur, frame, background),
                      reference, 0.0);
    }
    return rows;
}

// The light the far side of the torus's hole takes (--mesh-shadow): the reference without the mesh's own
// shadow (ReferenceOptions::mesh_shadows false) against the reference, and PRT against it.
std::string mesh_shadow_rows(const MeshAccuracyOptions& options, const std::string& name,
                             const engine::ReferenceScene& scene, const bake::BakeResult& bake,
                             const engine::ReferenceOptions& reference_options,
                             const engine::ReferenceImage& reference, const std::vector<std::byte>& prt) {
    engine::ReferenceOptions local = reference_options;
    local.mesh_shadows = false;
    double local_ms = 0.0;
    const engine::ReferenceImage unshadowed =
        cached_reference(options.cache, name + " reference without the mesh's own shadow", scene, bake,
                         options.width, options.height, local, &local_ms, nullptr);
    return table_row(name, "reference without the mesh's own shadow", "reference",
                     engine::to_rgba16f(unshadowed), reference, local_ms) +
           table_row(name, "PRT default", "reference without the mesh's own shadow", prt, unshadowed, 0.0);
}

std::string measure_mesh(const gpu::Context& ctx, const MeshAccuracyOptions& options, const std::string& name,
                         const bake::BakeResult& bake, const engine::FurAsset& fur) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    const engine::Mesh mesh = engine::make_builtin(name);
    const engine::MeshGpu mesh_gpu(ctx, mesh);
    const engine::FurLayout layout =
        engine::default_fur_layout(mesh, bake.config.volume.tile, bake.config.volume.height);
    const engine::Camera camera = engine::default_camera(mesh_gpu.bounds_min(), mesh_gpu.bounds_max());
    const glm::mat4 view_projection =
        engine::view_projection(camera, float(w) / float(h), mesh_gpu.bounds_min(), mesh_gpu.bounds_max());
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);

    const engine::ReferenceScene scene = default_reference_scene(name, view_projection, layout, background);
    engine::ReferenceOptions reference_options;
    reference_options.directions = options.directions;
    if (options.sample_blocks > 0) {
        reference_options.traced = sampled_pixels(options, name, scene, bake);
    }
    const gpu::Context* light_device = options.gpu_reference ? &ctx : nullptr;
    double reference_ms = 0.0;
    const engine::ReferenceImage reference =
        cached_reference(options.cache, name + " reference", scene, bake, w, h, reference_options,
                         &reference_ms, light_device);

    constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
    engine::ShellRenderer renderer(ctx, color_format, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx, w, h, color_format);
    engine::Frame frame;
    frame.view_projection = view_projection;
    frame.lighting = engine::default_lighting(fur.bands());
    // `pelt render`'s default: the sun shaded per fragment (docs/rendering.md "Direct lights").
    frame.direct_lights = {engine::default_sun()};
    frame.fur_length = layout.fur_length;
    frame.tiling = layout.tiling;
    // `pelt render`'s default fur for this mesh: the default config bent to its mean curvature
    // (engine::default_curvature, docs/bake.md "Curvature"; the plane's is flat), the flat bake (the
    // paper's) beside it; on the torus also the tube's curvature L / r instead of the mean L / (2 r).
    const float curvature = engine::default_fur_config(mesh).transfer.curvature;
    const std::optional<bake::BakeResult> bent =
        curvature > 0.0f ? std::optional<bake::BakeResult>(bent_bake(ctx, bake, curvature, name))
                         : std::nullopt;
    const std::optional<engine::FurAsset> bent_fur =
        bent ? std::optional<engine::FurAsset>(std::in_place, ctx, *bent) : std::nullopt;
    const engine::FurAsset& one_bend = bent_fur ? *bent_fur : fur;
    // Where the mesh's curvature spreads (engine::default_bend_curvatures: the torus), the default fur has
    // two bends blended per fragment (docs/rendering.md "Bends"); the rows after the first two draw it too,
    // except the direct lights' off-cap weights and the direct-light map sizes, which rebuild the one bend.
    const std::vector<float> bend_curvatures = engine::default_bend_curvatures(mesh, layout.fur_length);
    std::optional<engine::FurAsset> two_bends;
    if (bend_curvatures.size() > 1) {
        std::vector<bake::BakeResult> bends;
        for (const float k : bend_curvatures) {
            bends.push_back(bent_bake(ctx, bake, k, name));
        }
        two_bends.emplace(ctx, bends);
    }
    const engine::FurAsset& default_fur = two_bends ? *two_bends : one_bend;
    const std::vector<std::byte> prt =
        engine::render_to_image(ctx, renderer, target, mesh_gpu, default_fur, frame, background);
    std::string rows;
    if (two_bends) {
        rows += table_row(name,
                          "PRT default (bends " + number(bend_curvatures[0], 4) + " and " +
                              number(bend_curvatures[1], 4) + ")",
                          "reference", prt, reference, reference_ms);
        rows +=
            table_row(name, "PRT, one bend (transfer.curvature " + number(curvature, 4) + ")", "reference",
                      engine::render_to_image(ctx, renderer, target, mesh_gpu, one_bend, frame, background),
                      reference, 0.0);
    } else {
        rows += table_row(name, "PRT default (transfer.curvature " + number(curvature, 4) + ")", "reference",
                          prt, reference, reference_ms);
    }
    rows += direct_light_rows(ctx, options, name, bent ? *bent : bake, default_fur, frame, renderer, target,
                              mesh_gpu, reference, background);
    rows += without_rows(ctx, name, default_fur, frame, renderer, target, mesh_gpu, reference, background);
    const std::vector<std::byte> flat_prt =
        bent_fur ? engine::render_to_image(ctx, renderer, target, mesh_gpu, fur, frame, background) : prt;
    if (bent_fur) {
        rows +=
            table_row(name, "PRT, flat bake (transfer.curvature 0)", "reference", flat_prt, reference, 0.0);
    }
    rows += other_bend_rows(ctx, options, name, scene, bake, curvature, layout.fur_length, frame, renderer,
                            target, mesh_gpu, reference, background);
    rows += direct_map_rows(ctx, options, name, bent ? bent->config : bake.config, frame, renderer, target,
                            mesh_gpu, reference, background);
    rows += drawing_rows(ctx, options, name, scene, bake, reference_options, reference, default_fur, frame,
                         renderer, target, mesh_gpu, background, light_device);
    if (name == "torus" && options.mesh_shadow) {
        rows += mesh_shadow_rows(options, name, scene, bake, reference_options, reference, prt);
    }
    if (name != "torus") {
        rows += diagnostic_rows(options, name, scene, bake, bent ? &*bent : nullptr, reference_options,
                                frame.shells, reference, flat_prt, prt, light_device);
        if (bent && bent->has_direct_map()) {
            rows += march_rows(ctx, options, name, scene, *bent, reference_options, reference, default_fur,
                               frame, renderer, target, mesh_gpu, background);
        }
    }

    if (options.highlight > 0.0f) {
        rows += highlight_rows(ctx, options, name, scene, bake, frame, renderer, target, mesh_gpu,
                               default_fur, prt, background, reference_options);
    }
    if (!options.images.empty()) {
        const std::filesystem::path dir(options.images);
        const std::string stem = "accuracy-meshes-" + name;
        engine::write_png(dir / (stem + "-prt.png"), w, h, engine::encode_srgb8(prt, w, h));
        engine::write_png(dir / (stem + "-reference.png"), w, h,
                          engine::encode_srgb8(engine::to_rgba16f(reference), w, h));
        engine::write_png(dir / (stem + "-error.png"), w, h,
                          engine::error_image(prt, reference, error_scale));
    }
    return rows;
}

} // namespace

std::string run_mesh_accuracy_case(const MeshAccuracyOptions& options) {
    const auto ctx = gpu::Context::create();
    bake::BakeOptions bake_options;
    bake_options.context = ctx.get();
    const bake::BakeResult bake = bake::bake(bake::default_config(), bake_options);
    const engine::FurAsset fur(*ctx, bake);
    std::ostringstream md;
    md << "PRT (`pelt render`'s default: 16 shells, medium opacity, " << fur.bands()
       << " bands) against the reference (" << options.directions << " directions, bilinear density; light "
       << (options.gpu_reference
               ? "integrated on " + ctx->device_name()
               : "integrated on the CPU, " +
                     std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " threads")
       << "), default fur, camera, layout, sun and sky, " << options.width << "x" << options.height
       << "; PRT on " << ctx->device_name() << ". Silhouette band: the covered pixels within "
       << engine::silhouette_radius << " pixels of the skin's silhouette."
       << (options.sample_blocks > 0
               ? " Sampled: the reference lit in " + std::to_string(options.sample_blocks) + " random " +
                     std::to_string(sample_block) + "x" + std::to_string(sample_block) +
                     " blocks of covered pixels per mesh; every figure over their pixels (the whole image's "
                     "with their mean error for every covered pixel)."
               : std::string())
       << "\n\n";
    md << "| mesh | image | against | covered px | PSNR sRGB8 covered dB | PSNR linear covered dB | PSNR "
          "sRGB8 "
          "covered, 4x4 box dB | silhouette px | PSNR sRGB8 silhouette dB | PSNR linear silhouette dB | PSNR "
          "sRGB8 interior dB | PSNR sRGB8 whole dB | max abs sRGB8 (1/255) | mean linear covered, image / "
          "against | against s | "
          "against "
          "ms per lit covered px |"
       << (options.sample_blocks > 0 ? " lit covered px | PSNR sRGB8 covered, 95% range dB |" : "") << "\n";
    md << "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
       << (options.sample_blocks > 0 ? "---:|---:|" : "") << "\n";

    std::cout << md.str() << std::flush;
    for (const std::string& name : options.meshes) {
        md << measure_mesh(*ctx, options, name, bake, fur);
    }
    return md.str();
}

} // namespace pelt::bench
