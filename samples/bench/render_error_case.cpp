// pelt-bench's render-side sweeps (docs/accuracy.md "Run time against error"): PRT settings on the
// default plane against the reference renderer, one CSV per sweep for scripts/plot_tradeoffs.py.
#include "render_error_case.h"
#include "bench_util.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include <sstream>
#include <vector>

#include <glm/gtc/packing.hpp>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_lod.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/timestamps.h"
#include "reference_store.h"
#include "tradeoff.h"

namespace pelt::bench {

namespace {

constexpr std::array<const char*, 6> kCases = {"render-bands",      "render-shells", "render-storage",
                                               "render-evaluation", "render-lod",    "render-tessellation"};

// RMS of the 8-bit sRGB difference over RGB of the covered pixels, from the PSNR (peak 255).
double rms_from_psnr(double psnr) {
    return std::isinf(psnr) ? 0.0 : 255.0 * std::pow(10.0, -psnr / 20.0);
}

// The largest 8-bit sRGB difference between two RGBA16F images over RGB of every pixel, and how many pixels
// differ by more than 1/255 in some channel.
std::pair<int, size_t> srgb8_difference(const std::vector<std::byte>& a, const std::vector<std::byte>& b,
                                        uint32_t w, uint32_t h) {
    const std::vector<std::byte> sa = engine::encode_srgb8(a, w, h);
    const std::vector<std::byte> sb = engine::encode_srgb8(b, w, h);
    int worst = 0;
    size_t over = 0;
    for (size_t p = 0; p < sa.size() / 4; ++p) {
        int pixel = 0;
        for (size_t c = 0; c < 3; ++c) {
            pixel = std::max(pixel, std::abs(int(sa[4 * p + c]) - int(sb[4 * p + c])));
        }
        worst = std::max(worst, pixel);
        over += pixel > 1 ? 1 : 0;
    }
    return {worst, over};
}

// One PRT setting: the fur it draws, its frame, and what was measured.
struct Setting {
    std::string series;
    std::string label;
    const engine::FurAsset* fur = nullptr;
    engine::Frame frame;
    bool is_default = false;
    std::vector<double> gpu_ms; // skin + shells, GPU timestamps
    std::vector<std::byte> image;
};

// The scene every sweep draws: pelt render's default plane.
struct PlaneScene {
    engine::Mesh mesh = engine::make_builtin("plane");
    std::unique_ptr<engine::MeshGpu> gpu_mesh;
    engine::FurLayout layout;
    glm::mat4 view_projection{1.0f};
    glm::vec4 background{0.02f, 0.02f, 0.025f, 1.0f};
    engine::ReferenceScene reference;
};

PlaneScene plane_scene(const gpu::Context& ctx, const bake::BakeConfig& config, uint32_t w, uint32_t h) {
    PlaneScene s;
    s.gpu_mesh = std::make_unique<engine::MeshGpu>(ctx, s.mesh);
    s.layout = engine::default_fur_layout(s.mesh, config.volume.tile, config.volume.height);
    const engine::Camera camera = engine::default_camera(s.gpu_mesh->bounds_min(), s.gpu_mesh->bounds_max());
    s.view_projection = engine::view_projection(camera, float(w) / float(h), s.gpu_mesh->bounds_min(),
                                                s.gpu_mesh->bounds_max());
    s.reference.surface = engine::reference_surface("plane");
    s.reference.view_projection = s.view_projection;
    s.reference.fur_length = s.layout.fur_length;
    s.reference.tiling = s.layout.tiling;
    s.reference.albedo = engine::Frame{}.albedo;
    s.reference.lighting = engine::default_reference_lighting();
    s.reference.background = s.background;
    return s;
}

// Times every setting in interleaved rounds (after two untimed frames that build and compile its
// pipelines) and keeps its image.
void measure(const gpu::Context& ctx, engine::ShellRenderer& renderer, engine::OffscreenTarget& target,
             const engine::MeshGpu& mesh, std::vector<Setting>& settings, glm::vec4 background,
             uint32_t rounds) {
    gpu::GpuTimer skin_timer(ctx);
    gpu::GpuTimer shells_timer(ctx);
    const engine::PassTimers timers{&skin_timer, &shells_timer};
    for (Setting& s : settings) {
        s.image = engine::render_to_image(ctx, renderer, target, mesh, *s.fur, s.frame, background);
        engine::render_offscreen(ctx, renderer, target, mesh, *s.fur, s.frame, background, timers);
    }
    for (uint32_t round = 0; round < rounds; ++round) {
        for (Setting& s : settings) {
            engine::render_offscreen(ctx, renderer, target, mesh, *s.fur, s.frame, background, timers);
            s.gpu_ms.push_back(skin_timer.last_ms() + (s.frame.shells > 0 ? shells_timer.last_ms() : 0.0));
        }
    }
}

std::string finish(const std::string& name, std::vector<TradeoffPoint>& points,
                   const RenderErrorOptions& options, const std::string& x_name, const std::string& x_header,
                   const std::string& preamble) {
    mark_pareto(points);
    if (!options.csv_dir.empty()) {
        std::filesystem::create_directories(options.csv_dir);
        write_tradeoff_csv(options.csv_dir / (name + (options.sun ? "-sun.csv" : ".csv")), points, x_name,
                           "rms_srgb8_covered");
    }
    std::ostringstream front;
    report_defaults_on_front(points, front);
    std::ostringstream md;
    md << preamble << "\n\n"
       << tradeoff_markdown(points, x_header, "RMS error sRGB8 covered (1/255)") << "\n"
       << front.str();
    return md.str();
}

// An RGBA16F image of w x h as the truth of a comparison (compare_with_reference); cover_either sets which
// pixels count.
engine::ReferenceImage image_as_truth(const std::vector<std::byte>& rgba16f, uint32_t w, uint32_t h) {
    engine::ReferenceImage truth;
    truth.width = w;
    truth.height = h;
    truth.rgba.resize(size_t(w) * h);
    const auto* texels = reinterpret_cast<const uint16_t*>(rgba16f.data());
    for (size_t p = 0; p < truth.rgba.size(); ++p) {
        for (int c = 0; c < 4; ++c) {
            truth.rgba[p][c] = glm::unpackHalf1x16(texels[4 * p + c]);
        }
    }
    truth.covered.assign(truth.rgba.size(), 0);
    return truth;
}

// Marks as covered the pixels where either RGBA16F image is not the background.
void cover_either(engine::ReferenceImage& truth, const std::vector<std::byte>& a,
                  const std::vector<std::byte>& b, glm::vec4 background) {
    const auto is_background = [&](const std::vector<std::byte>& image, size_t p) {
        const auto* texel = reinterpret_cast<const uint16_t*>(image.data()) + 4 * p;
        for (int c = 0; c < 3; ++c) {
            if (std::abs(glm::unpackHalf1x16(texel[c]) - background[c]) > 1e-4f) {
                return false;
            }
        }
        return true;
    };
    for (size_t p = 0; p < truth.covered.size(); ++p) {
        truth.covered[p] = !is_background(a, p) || !is_background(b, p);
    }
}

// render-lod: the torus of the paper scene receding from the default camera; at k times the default
// distance the full 16 shells against the LOD's counts for several rules. The full-count image is the
// truth, over the pixels where either image is not the background.
std::string run_lod(const gpu::Context& ctx, engine::ShellRenderer& renderer, engine::OffscreenTarget& target,
                    const engine::FurAsset& fur, const engine::Frame& base, glm::vec4 background,
                    const RenderErrorOptions& options) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    const engine::Mesh torus = engine::make_builtin("torus");
    const engine::MeshGpu mesh(ctx, torus);
    const engine::FurLayout layout = engine::default_fur_layout(torus, fur.tile(), fur.height());
    const engine::Camera near_camera = engine::default_camera(mesh.bounds_min(), mesh.bounds_max());
    struct Rule {
        float per_shell;
        uint32_t min_shells;
    };
    const std::vector<Rule> rules = {{0.5f, engine::kLodMinShells},
                                     {1.0f, 1u},
                                     {engine::kLodPixelsPerShell, engine::kLodMinShells},
                                     {2.0f, engine::kLodMinShells}};
    std::vector<TradeoffPoint> points;
    std::ostringstream table;
    table << "| distance | fur on screen px | rule | shells | GPU ms | 16 shells GPU ms | time / full | fur "
             "pixels | "
             "RMS vs full (1/255) | RMS 4x4 box (1/255) | max vs full (1/255) | mean radiance vs full |\n"
             "|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const double k : {1.0, 2.0, 4.0, 8.0, 16.0}) {
        engine::Camera camera = near_camera;
        camera.eye = camera.target + float(k) * (near_camera.eye - near_camera.target);
        engine::Frame frame = base;
        frame.view_projection =
            engine::view_projection(camera, float(w) / float(h), mesh.bounds_min(), mesh.bounds_max());
        frame.fur_length = layout.fur_length;
        frame.tiling = layout.tiling;
        frame.shells = 16;
        const float px = engine::projected_fur_pixels(frame.view_projection, frame.model, mesh.bounds_min(),
                                                      mesh.bounds_max(), frame.fur_length, {w, h});
        std::vector<Setting> settings;
        settings.push_back({"full", "16 shells", &fur, frame, false, {}, {}});
        for (const Rule& rule : rules) {
            engine::Frame lod = frame;
            lod.shells = engine::lod_shells(px, frame.shells, rule.per_shell, rule.min_shells);
            const bool standard =
                rule.per_shell == engine::kLodPixelsPerShell && rule.min_shells == engine::kLodMinShells;
            settings.push_back(
                {fixed(rule.per_shell, 1) + " px per shell, at least " + std::to_string(rule.min_shells),
                 "x" + fixed(k, 0),
                 &fur,
                 lod,
                 standard,
                 {},
                 {}});
        }
        measure(ctx, renderer, target, mesh, settings, background, options.rounds);
        engine::ReferenceImage truth = image_as_truth(settings[0].image, w, h);
        const double full_ms = median(settings[0].gpu_ms);
        for (size_t i = 1; i < settings.size(); ++i) {
            const Setting& s = settings[i];
            cover_either(truth, settings[0].image, s.image, background);
            const engine::ImageComparison c = engine::compare_with_reference(s.image, truth);
            const double ms = median(s.gpu_ms);
            const double rms = rms_from_psnr(c.psnr_srgb8_covered);
            const double mean = 100.0 * (c.mean_linear / c.mean_linear_reference - 1.0);
            table << "| " << fixed(k, 0) << "x | " << fixed(px, 1) << " | " << s.series << " | "
                  << s.frame.shells << " | " << fixed(ms, 1) << " | " << fixed(full_ms, 1) << " | "
                  << fixed(ms / full_ms, 2) << "x | " << c.covered_pixels << " | " << fixed(rms, 2) << " | "
                  << fixed(rms_from_psnr(box_psnr(s.image, truth, 4)), 2) << " | "
                  << fixed(c.max_abs_srgb8, 0) << " | " << fixed(mean, 2) << "% |\n";
            points.push_back({s.series,
                              s.label,
                              ms / full_ms,
                              rms,
                              s.is_default,
                              false,
                              {{"distance", fixed(k, 0)},
                               {"fur_px", fixed(px, 1)},
                               {"shells", std::to_string(s.frame.shells)},
                               {"mean_radiance_change_percent", fixed(mean, 2)}}});
        }
        std::cerr << "render-lod: distance " << k << " done\n";
    }
    mark_pareto(points);
    if (!options.csv_dir.empty()) {
        std::filesystem::create_directories(options.csv_dir);
        write_tradeoff_csv(options.csv_dir / "render-lod.csv", points, "time_over_full", "rms_srgb8_vs_full");
    }
    std::ostringstream md;
    md << "Device: " << ctx.device_name()
       << ". Scene: the torus, default fur, `pelt render`'s default camera moved "
       << "back to k times its distance, " << w << "x" << h
       << "; the full count is 16 shells. GPU timestamps "
       << "(skin + shells), median of " << options.rounds
       << " interleaved rounds; error against the 16-shell "
       << "image over the fur pixels (where either image is not the background), 8-bit sRGB, per pixel and "
       << "after a 4x4 box filter; mean radiance: of the fur pixels, linear.\n\n"
       << table.str();
    return md.str();
}

// One tessellation of the render-tessellation sweep and what was measured of it.
struct Tessellation {
    uint32_t segments = 0;
    uint32_t sides = 0;
    std::unique_ptr<engine::MeshGpu> mesh;
    std::array<std::vector<double>, 3> shells_ms; // floor, fill, prt
    std::vector<double> frame_ms;                 // prt: skin + shells
    std::vector<std::byte> image;                 // prt
};

// Draws every tessellation with the floor, the fill and `frame` (PRT) once to build the pipelines, keeps
// the PRT image, then times them in `rounds` interleaved rounds.
void measure_tessellations(const gpu::Context& ctx, engine::ShellRenderer& renderer,
                           engine::OffscreenTarget& target, const engine::FurAsset& fur,
                           const engine::Frame& frame, glm::vec4 background, uint32_t rounds,
                           std::vector<Tessellation>& runs) {
    constexpr std::array<engine::ShellShading, 3> shadings = {
        engine::ShellShading::floor, engine::ShellShading::fill, engine::ShellShading::prt};
    gpu::GpuTimer skin_timer(ctx);
    gpu::GpuTimer shells_timer(ctx);
    const engine::PassTimers timers{&skin_timer, &shells_timer};
    for (Tessellation& t : runs) {
        for (const engine::ShellShading shading : shadings) {
            engine::Frame f = frame;
            f.shading = shading;
            engine::render_offscreen(ctx, renderer, target, *t.mesh, fur, f, background, timers);
        }
        t.image = engine::render_to_image(ctx, renderer, target, *t.mesh, fur, frame, background);
    }
    for (uint32_t round = 0; round < rounds; ++round) {
        for (Tessellation& t : runs) {
            for (size_t i = 0; i < shadings.size(); ++i) {
                engine::Frame f = frame;
                f.shading = shadings[i];
                engine::render_offscreen(ctx, renderer, target, *t.mesh, fur, f, background, timers);
                t.shells_ms[i].push_back(shells_timer.last_ms());
                if (shadings[i] == engine::ShellShading::prt) {
                    t.frame_ms.push_back(skin_timer.last_ms() + shells_timer.last_ms());
                }
            }
        }
        std::cerr << "render-tessellation: round " << round + 1 << " of " << rounds << " done\n";
    }
}

// render-tessellation: the paper's torus at several tessellations (segments around the major circle x
// sides around the tube), each drawn with the floor, the fill and the default PRT from the default camera
// (the default torus's framing and fur layout for all, so only the mesh changes), timed in interleaved
// rounds; each PRT image against the finest tessellation's (the torus's limit) and the default's. The
// chord error is the largest distance between the outermost shell's circles and their polygons, (radius)
// (1 - cos(pi / n)), on screen (projected_fur_pixels).
std::string run_tessellation(const gpu::Context& ctx, engine::ShellRenderer& renderer,
                             engine::OffscreenTarget& target, const engine::FurAsset& fur,
                             const engine::Frame& base, glm::vec4 background,
                             const RenderErrorOptions& options) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    constexpr float major = 1.0f; // make_torus's defaults (make_builtin("torus"))
    constexpr float minor = 0.4f;
    const engine::Mesh standard = engine::make_builtin("torus");
    const engine::MeshGpu standard_gpu(ctx, standard);
    const engine::FurLayout layout = engine::default_fur_layout(standard, fur.tile(), fur.height());
    engine::Frame frame = base;
    frame.view_projection = engine::orbit_view_projection(standard_gpu.bounds_min(),
                                                          standard_gpu.bounds_max(), float(w) / float(h));
    frame.fur_length = layout.fur_length;
    frame.tiling = layout.tiling;
    frame.shells = 16;

    std::vector<Tessellation> runs;
    for (const auto& [segments, sides] : std::vector<std::pair<uint32_t, uint32_t>>{
             {192, 96}, {96, 48}, {80, 40}, {64, 32}, {48, 24}, {40, 20}, {32, 16}, {24, 12}}) {
        Tessellation t;
        t.segments = segments;
        t.sides = sides;
        t.mesh = std::make_unique<engine::MeshGpu>(ctx, engine::make_torus(major, minor, segments, sides));
        runs.push_back(std::move(t));
    }
    measure_tessellations(ctx, renderer, target, fur, frame, background, options.rounds, runs);

    const Tessellation& finest = runs[0];
    const Tessellation& standard_run = runs[1];
    const double standard_floor = median(standard_run.shells_ms[0]);
    const double standard_prt = median(standard_run.shells_ms[2]);
    engine::ReferenceImage limit = image_as_truth(finest.image, w, h);
    engine::ReferenceImage today = image_as_truth(standard_run.image, w, h);
    const auto chord_px = [&](float radius, uint32_t n) {
        const float sagitta = radius * (1.0f - std::cos(std::numbers::pi_v<float> / float(n)));
        return engine::projected_fur_pixels(frame.view_projection, frame.model, standard_gpu.bounds_min(),
                                            standard_gpu.bounds_max(), sagitta, {w, h});
    };
    std::vector<TradeoffPoint> points;
    std::ostringstream table;
    table
        << "| tessellation | triangles a shell | chord error px (major, tube) | floor shells ms | fill "
           "shells ms "
           "| PRT shells ms | PRT skin + shells ms | PRT shells / default floor | PRT shells / default PRT | "
           "RMS vs finest (1/255) | RMS 4x4 box vs finest | RMS vs default (1/255) | max vs default (1/255) "
           "|\n"
           "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const Tessellation& t : runs) {
        cover_either(limit, finest.image, t.image, background);
        cover_either(today, standard_run.image, t.image, background);
        const engine::ImageComparison vs_limit = engine::compare_with_reference(t.image, limit);
        const engine::ImageComparison vs_today = engine::compare_with_reference(t.image, today);
        const double prt = median(t.shells_ms[2]);
        const double rms = rms_from_psnr(vs_limit.psnr_srgb8_covered);
        const std::string name = std::to_string(t.segments) + "x" + std::to_string(t.sides);
        table << "| " << name << (&t == &standard_run ? " (default)" : "") << " | "
              << 2 * t.segments * t.sides << " | "
              << fixed(chord_px(major + minor + frame.fur_length, t.segments), 2) << ", "
              << fixed(chord_px(minor + frame.fur_length, t.sides), 2) << " | "
              << fixed(median(t.shells_ms[0]), 1) << " | " << fixed(median(t.shells_ms[1]), 1) << " | "
              << fixed(prt, 1) << " | " << fixed(median(t.frame_ms), 1) << " | "
              << fixed(prt / standard_floor, 2) << "x | " << fixed(prt / standard_prt, 2) << "x | "
              << (&t == &finest ? "-" : fixed(rms, 2)) << " | "
              << (&t == &finest ? "-" : fixed(rms_from_psnr(box_psnr(t.image, limit, 4)), 2)) << " | "
              << (&t == &standard_run ? "-" : fixed(rms_from_psnr(vs_today.psnr_srgb8_covered), 2)) << " | "
              << (&t == &standard_run ? "-" : fixed(vs_today.max_abs_srgb8, 0)) << " |\n";
        if (&t != &finest) {
            points.push_back({"torus",
                              name,
                              prt / standard_prt,
                              rms,
                              &t == &standard_run,
                              false,
                              {{"segments", std::to_string(t.segments)},
                               {"sides", std::to_string(t.sides)},
                               {"floor_shells_ms", fixed(median(t.shells_ms[0]), 2)},
                               {"prt_shells_ms", fixed(prt, 2)}}});
        }
    }
    mark_pareto(points);
    if (!options.csv_dir.empty()) {
        std::filesystem::create_directories(options.csv_dir);
        write_tradeoff_csv(options.csv_dir / "render-tessellation.csv", points, "time_over_default",
                           "rms_srgb8_vs_finest");
    }
    std::ostringstream md;
    md << "Device: " << ctx.device_name() << ". Scene: the paper's torus (R = " << major << ", r = " << minor
       << "), default fur, 16 shells, `pelt render`'s default camera and lighting, " << w << "x" << h
       << ", at each tessellation (segments x sides). GPU timestamps, median of " << options.rounds
       << " interleaved rounds; PRT is the default shading. Error of the PRT image, 8-bit sRGB, over the "
          "pixels "
          "where either image is not the background, against the finest tessellation's and against the "
          "default's.\n\n"
       << table.str();
    return md.str();
}

// The lighting with `bands` bands: the built-in sun and sky, or the sky and a sun from options.sun (both
// renderers).
engine::ShLighting lighting_for(const RenderErrorOptions& options, uint32_t bands) {
    if (!options.sun) {
        return engine::default_lighting(bands);
    }
    engine::ShLighting l = engine::directional_light(*options.sun, engine::default_sun().radiance, bands);
    engine::accumulate(l, engine::project_environment_cpu(engine::builtin_sky(), bands));
    return l;
}

// The start of every sweep's preamble: the device, the scene, the timing and the error.
std::string preamble_head(const gpu::Context& ctx, const RenderErrorOptions& options) {
    std::ostringstream preamble;
    preamble << "Device: " << ctx.device_name()
             << ". Scene: plane, default fur, `pelt render`'s default camera, "
             << "layout and "
             << (options.sun ? "a sun from (" + fixed(options.sun->x, 3) + ", " + fixed(options.sun->y, 3) +
                                   ", " + fixed(options.sun->z, 3) + ") under the built-in sky"
                             : std::string("lighting"))
             << ", " << options.width << "x" << options.height
             << ". Time: GPU timestamps of the skin and shell passes, "
             << "median of " << options.rounds
             << " interleaved rounds. Error: RMS of the 8-bit sRGB difference "
             << "over the pixels the reference covers";
    return preamble.str();
}

// The end of the preamble: the reference's mean radiance, and for render-storage what its error is against.
std::string preamble_tail(const std::string& name, const engine::ReferenceImage& reference) {
    std::ostringstream tail;
    tail << " (mean linear radiance of the reference there: "
         << fixed(engine::compare_with_reference(engine::to_rgba16f(reference), reference)
                      .mean_linear_reference,
                  4)
         << ").";
    if (name == "render-storage") {
        tail << " For this sweep the plotted error is against the float32, unit-vector image over the same "
                "pixels (the storage's own error); the error against the reference is the column "
                "rms_vs_reference.";
    }
    return tail.str();
}

// One sweep's settings, the bakes and furs they draw beyond the default fur, and its x axis.
struct Sweep {
    std::vector<std::unique_ptr<bake::BakeResult>> bakes;
    std::vector<std::unique_ptr<engine::FurAsset>> furs;
    std::vector<Setting> settings;
    std::string x_name = "gpu_ms";
    std::string x_header = "frame GPU ms";
};

// What every sweep's settings start from: the default bake, its fur and the default frame on the plane.
struct SweepBase {
    const std::string& name;
    const gpu::Context& ctx;
    const bake::BakeConfig& config;
    const bake::BakeOptions& bake_options;
    const bake::BakeResult& bake5;
    const engine::FurAsset& fur5;
    const engine::Frame& base;
};

// render-bands: 1 to 8 SH bands, every count but the default's baked anew.
Sweep bands_sweep(const SweepBase& b, const RenderErrorOptions& options) {
    Sweep sweep;
    for (uint32_t bands = 1; bands <= 8; ++bands) {
        const engine::FurAsset* fur = &b.fur5;
        if (bands != b.config.transfer.bands) {
            bake::BakeConfig c = b.config;
            c.transfer.bands = bands;
            std::cerr << b.name << ": baking " << bands << " bands\n";
            sweep.bakes.push_back(std::make_unique<bake::BakeResult>(bake::bake(c, b.bake_options)));
            sweep.furs.push_back(std::make_unique<engine::FurAsset>(b.ctx, *sweep.bakes.back()));
            fur = sweep.furs.back().get();
        }
        engine::Frame frame = b.base;
        frame.lighting = lighting_for(options, bands);
        sweep.settings.push_back(
            {"bands", "L=" + std::to_string(bands), fur, frame, bands == b.config.transfer.bands, {}, {}});
    }
    return sweep;
}

// render-shells: shell counts from 4 to 64, with medium and with coverage opacity.
Sweep shells_sweep(const SweepBase& b) {
    Sweep sweep;
    for (const engine::ShellOpacity opacity :
         {engine::ShellOpacity::medium, engine::ShellOpacity::coverage}) {
        for (const uint32_t n : {4u, 6u, 8u, 12u, 16u, 24u, 32u, 48u, 64u}) {
            engine::Frame frame = b.base;
            frame.shells = n;
            frame.opacity = opacity;
            const bool medium = opacity == engine::ShellOpacity::medium;
            sweep.settings.push_back({medium ? "medium opacity" : "coverage opacity",
                                      "n=" + std::to_string(n),
                                      &b.fur5,
                                      frame,
                                      medium && n == b.base.shells,
                                      {},
                                      {}});
        }
    }
    return sweep;
}

// render-storage: every texture precision with every axis encoding, against the texture bytes.
Sweep storage_sweep(const SweepBase& b) {
    Sweep sweep;
    sweep.x_name = "bytes";
    sweep.x_header = "texture bytes";
    for (const engine::Precision precision :
         {engine::Precision::float32, engine::Precision::float16, engine::Precision::unorm8}) {
        for (const engine::AxisEncoding axes :
             {engine::AxisEncoding::unit_vector, engine::AxisEncoding::octahedral16,
              engine::AxisEncoding::octahedral8}) {
            const engine::StorageOptions storage{precision, axes};
            const engine::FurAsset* fur = &b.fur5;
            if (precision != engine::StorageOptions{}.precision || axes != engine::StorageOptions{}.axes) {
                sweep.furs.push_back(std::make_unique<engine::FurAsset>(b.ctx, b.bake5, storage));
                fur = sweep.furs.back().get();
            }
            sweep.settings.push_back(
                {std::string(engine::to_string(precision)),
                 std::string(engine::to_string(precision)) + " " + engine::to_string(axes),
                 fur,
                 b.base,
                 fur == &b.fur5,
                 {},
                 {}});
        }
    }
    return sweep;
}

// render-evaluation: the full basis, the band only, and the band table from each band on.
Sweep evaluation_sweep(const SweepBase& b) {
    Sweep sweep;
    const auto add = [&](const std::string& label, engine::ShellEvaluation evaluation, uint32_t from) {
        engine::Frame frame = b.base;
        frame.evaluation = evaluation;
        frame.table_from = from;
        sweep.settings.push_back({"evaluation",
                                  label,
                                  &b.fur5,
                                  frame,
                                  evaluation == b.base.evaluation && from == b.base.table_from,
                                  {},
                                  {}});
    };
    add("full basis", engine::ShellEvaluation::full, 1);
    add("band", engine::ShellEvaluation::band, 1);
    for (uint32_t from = 1; from < b.config.transfer.bands; ++from) {
        add("table from band " + std::to_string(from), engine::ShellEvaluation::table, from);
    }
    return sweep;
}

// The settings of the sweep `b.name` (any but render-lod).
Sweep sweep_settings(const SweepBase& b, const RenderErrorOptions& options) {
    if (b.name == "render-bands") {
        return bands_sweep(b, options);
    }
    if (b.name == "render-shells") {
        return shells_sweep(b);
    }
    if (b.name == "render-storage") {
        return storage_sweep(b);
    }
    if (b.name == "render-evaluation") {
        return evaluation_sweep(b);
    }
    return {};
}

// The float32, unit-vector image: what "within 1/255 of float" compares against; null when none was drawn.
const std::vector<std::byte>* float32_image(const std::vector<Setting>& settings) {
    const std::vector<std::byte>* exact = nullptr;
    for (const Setting& s : settings) {
        if (s.fur->storage().precision == engine::Precision::float32 &&
            s.fur->storage().axes == engine::AxisEncoding::unit_vector) {
            exact = &s.image;
        }
    }
    return exact;
}

// render-storage's columns of `p`: the texture bytes as its x, and as its error the storage's own error,
// against the float32, unit-vector image `exact` over the same pixels (the error against the reference is
// the same for all, within 0.03 dB, and stays a column).
void add_storage_columns(TradeoffPoint& p, const Setting& s, const std::vector<std::byte>* exact,
                         const engine::ReferenceImage& reference, uint32_t w, uint32_t h) {
    p.extra.push_back({"gpu_ms", fixed(p.time_ms, 2)});
    p.time_ms = double(s.fur->texture_bytes());
    if (exact == nullptr) {
        return;
    }
    engine::ReferenceImage float_truth = reference;
    const auto* halves = reinterpret_cast<const uint16_t*>(exact->data());
    for (size_t q = 0; q < float_truth.rgba.size(); ++q) {
        for (int c = 0; c < 4; ++c) {
            float_truth.rgba[q][c] = glm::unpackHalf1x16(halves[4 * q + c]);
        }
    }
    p.extra.insert(p.extra.begin(), {"rms_vs_reference", fixed(p.error, 3)});
    p.error = rms_from_psnr(engine::compare_with_reference(s.image, float_truth).psnr_srgb8_covered);
    p.extra.push_back(
        {"max_vs_float32_srgb8", std::to_string(srgb8_difference(s.image, *exact, w, h).first)});
    p.extra.push_back(
        {"pixels_over_1_vs_float32", std::to_string(srgb8_difference(s.image, *exact, w, h).second)});
}

// One point per measured setting of the sweep `name`: its median GPU time and its error against the
// reference.
std::vector<TradeoffPoint> tradeoff_points(const std::string& name, const std::vector<Setting>& settings,
                                           const engine::ReferenceImage& reference, uint32_t w, uint32_t h) {
    const std::vector<std::byte>* exact = float32_image(settings);
    std::vector<TradeoffPoint> points;
    for (const Setting& s : settings) {
        const engine::ImageComparison c = engine::compare_with_reference(s.image, reference);
        TradeoffPoint p{
            s.series, s.label, median(s.gpu_ms), rms_from_psnr(c.psnr_srgb8_covered), s.is_default,
            false,    {}};
        p.extra.push_back({"psnr_srgb8_covered", fixed(c.psnr_srgb8_covered, 2)});
        // After a 4x4 box filter: the error without the per-pixel sub-voxel pattern (reference_store.h).
        p.extra.push_back({"rms_box4_srgb8", fixed(rms_from_psnr(box_psnr(s.image, reference, 4)), 3)});
        p.extra.push_back({"psnr_srgb8_whole", fixed(c.psnr_srgb8, 2)});
        p.extra.push_back({"mean_linear", fixed(c.mean_linear, 4)});
        if (name == "render-storage") {
            add_storage_columns(p, s, exact, reference, w, h);
        } else {
            p.extra.push_back({"shells", std::to_string(s.frame.shells)});
        }
        points.push_back(std::move(p));
    }
    return points;
}

} // namespace

bool is_render_error_case(const std::string& name) {
    return std::find(kCases.begin(), kCases.end(), name) != kCases.end();
}

std::string run_render_error_case(const std::string& name, const RenderErrorOptions& options) {
    if (!is_render_error_case(name)) {
        throw Error("pelt-bench: unknown render sweep '" + name + "'");
    }
    const auto ctx = gpu::Context::create();
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    bake::BakeOptions bake_options;
    bake_options.context = ctx.get();
    const bake::BakeConfig config = bake::default_config();
    std::cerr << name << ": baking the default fur\n";
    const bake::BakeResult bake5 = bake::bake(config, bake_options);
    PlaneScene scene = plane_scene(*ctx, config, w, h);
    constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
    engine::ShellRenderer renderer(*ctx, color_format, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(*ctx, w, h, color_format);
    const engine::FurAsset fur5(*ctx, bake5);

    engine::Frame base;
    base.view_projection = scene.view_projection;
    if (options.sun) {
        scene.reference.lighting.lights[0].direction = glm::normalize(*options.sun);
    }
    base.lighting = lighting_for(options, bake5.config.transfer.bands);
    base.fur_length = scene.layout.fur_length;
    base.tiling = scene.layout.tiling;
    std::string preamble = preamble_head(*ctx, options);

    // render-lod compares with the full shell count, not the reference.
    if (name == "render-lod") {
        return run_lod(*ctx, renderer, target, fur5, base, scene.background, options);
    }
    if (name == "render-tessellation") {
        return run_tessellation(*ctx, renderer, target, fur5, base, scene.background, options);
    }

    const engine::ReferenceOptions reference_options = [&] {
        engine::ReferenceOptions o;
        o.directions = options.directions;
        return o;
    }();
    const engine::ReferenceImage reference =
        cached_reference(options.cache, "reference", scene.reference, bake5, w, h, reference_options);

    Sweep sweep = sweep_settings({name, *ctx, config, bake_options, bake5, fur5, base}, options);
    std::cerr << name << ": rendering " << sweep.settings.size() << " settings\n";
    measure(*ctx, renderer, target, *scene.gpu_mesh, sweep.settings, scene.background, options.rounds);
    std::vector<TradeoffPoint> points = tradeoff_points(name, sweep.settings, reference, w, h);
    preamble += preamble_tail(name, reference);
    return finish(name, points, options, sweep.x_name, sweep.x_header, preamble);
}

} // namespace pelt::bench
