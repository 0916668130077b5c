// pelt-bench's render case (docs/rendering.md "Measured"): the paper's scene (the torus, the default fur,
// 16 shells, 1024 x 768) drawn headless with every shading variant in one run, frames interleaved round
// by round so that machine noise hits all variants alike, and each variant's image compared with the
// exact baseline (prt with the full basis per lobe).
#include "render_case.h"
#include "bench_util.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/model.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/pass_counters.h"
#include "pelt/gpu/timestamps.h"

namespace pelt::bench {

namespace {

struct Variant {
    std::string name;
    uint32_t shells = 0;
    engine::ShellShading shading = engine::ShellShading::prt;
    engine::ShellEvaluation evaluation = engine::ShellEvaluation::band;
    uint32_t table_from = 1;
    bool every_round = true; // false: timed in one round only (the full basis takes seconds a frame here)
    std::vector<double> frame_ms;
    std::vector<double> skin_ms;
    std::vector<double> shells_ms;
    std::vector<std::byte> srgb8;
    gpu::PassCounts skin_counts;
    gpu::PassCounts shell_counts;
    bool fins = false; // fins at the silhouette edges (docs/rendering.md "Fins")
    // The fibres' highlight's strength (docs/rendering.md "Highlights"; 0: off) and exponent.
    float highlight = 0.0f;
    float highlight_exponent = engine::Highlight{}.exponent;
    bool highlight_environment = engine::Highlight{}.environment;
    // The sun shaded per fragment (docs/rendering.md "Direct lights"; `pelt render`'s default).
    bool direct = false;
    // Through the fur's direct-light map (docs/rendering.md "Direct-light map"), else the refit.
    bool direct_map = true;
    engine::ShellOpacity opacity = engine::ShellOpacity::medium; // set from engine::Frame by make_variant
};

struct ImageError {
    int max_abs = 0;     // in 1/255 steps, over RGB of every pixel
    double rms = 0.0;    // in 1/255 steps
    double psnr = 0.0;   // dB, 8-bit peak; infinite when identical
    double over_1 = 0.0; // fraction of pixels with a channel more than 1/255 off
};

ImageError compare(const std::vector<std::byte>& a, const std::vector<std::byte>& b) {
    ImageError e;
    double sum = 0.0;
    size_t over = 0;
    const size_t pixels = a.size() / 4;
    for (size_t p = 0; p < pixels; ++p) {
        int worst = 0;
        for (int c = 0; c < 3; ++c) {
            const int d = std::abs(int(a[4 * p + c]) - int(b[4 * p + c]));
            worst = std::max(worst, d);
            sum += double(d) * d;
        }
        e.max_abs = std::max(e.max_abs, worst);
        over += worst > 1 ? 1 : 0;
    }
    e.rms = std::sqrt(sum / double(3 * pixels));
    e.psnr = e.rms > 0.0 ? 20.0 * std::log10(255.0 / e.rms) : INFINITY;
    e.over_1 = double(over) / double(pixels);
    return e;
}

// One variant with no measurements yet, drawn with the frame's default opacity.
Variant make_variant(std::string name, uint32_t shells, engine::ShellShading shading,
                     engine::ShellEvaluation evaluation, uint32_t table_from, bool every_round,
                     const engine::Frame& defaults) {
    Variant v;
    v.name = std::move(name);
    v.shells = shells;
    v.shading = shading;
    v.evaluation = evaluation;
    v.table_from = table_from;
    v.every_round = every_round;
    v.opacity = defaults.opacity;
    return v;
}

// The shading variants of one run: the skin only, the floor (a constant colour: the ratio every other
// variant's cost is stated against), the fill, PRT with the full basis (the exact baseline),
// PRT with the band only, and PRT with the band table from each band of the fur's `bands` on.
std::vector<Variant> shading_variants(uint32_t shells, uint32_t bands) {
    using engine::ShellEvaluation;
    using engine::ShellShading;
    const engine::Frame defaults;
    std::vector<Variant> variants;
    variants.push_back(
        make_variant("skin only", 0, ShellShading::prt, ShellEvaluation::band, 1, true, defaults));
    variants.push_back(
        make_variant("floor", shells, ShellShading::floor, ShellEvaluation::band, 1, true, defaults));
    variants.push_back(
        make_variant("fill", shells, ShellShading::fill, ShellEvaluation::band, 1, true, defaults));
    variants.push_back(
        make_variant("prt full basis", shells, ShellShading::prt, ShellEvaluation::full, 1, false, defaults));
    variants.push_back(
        make_variant("prt band only", shells, ShellShading::prt, ShellEvaluation::band, 1, true, defaults));
    for (uint32_t from = 1; from < bands; ++from) {
        variants.push_back(make_variant("prt band table from band " + std::to_string(from), shells,
                                        ShellShading::prt, ShellEvaluation::table, from, true, defaults));
    }
    // The default (the table from band 2) with fins: what they cost.
    Variant fins = variants.back();
    for (const Variant& v : variants) {
        if (v.evaluation == defaults.evaluation && v.table_from == defaults.table_from) {
            fins = v;
        }
    }
    // And with flat slabs (docs/rendering.md "Curved slabs"): what the curved ones cost.
    Variant flat = fins;
    flat.name += ", flat slabs (opacity medium-flat)";
    flat.opacity = engine::ShellOpacity::medium_flat;
    variants.push_back(flat);
    // And with the paper's alpha (the density, ShellOpacity::coverage): what the medium opacity costs.
    Variant coverage = fins;
    coverage.name += ", the paper's alpha (opacity coverage)";
    coverage.opacity = engine::ShellOpacity::coverage;
    variants.push_back(coverage);
    // And with the fibres' highlight (docs/rendering.md "Highlights"): what it costs.
    Variant highlighted = fins;
    highlighted.name += ", highlight 1, exponent 16";
    highlighted.highlight = 1.0f;
    highlighted.highlight_exponent = 16.0f;
    variants.push_back(highlighted);
    Variant with_rest = highlighted;
    with_rest.name += ", with the environment";
    with_rest.highlight_environment = true;
    variants.push_back(with_rest);
    fins.name += " with fins";
    fins.fins = true;
    variants.push_back(fins);
    // And with the sun per fragment: `pelt render`'s default, and what the direct light costs.
    Variant direct = fins;
    direct.name += " and the sun per fragment (direct lights)";
    direct.direct = true;
    variants.push_back(direct);
    Variant refit = direct;
    refit.name = fins.name + " and the sun per fragment through the refit (direct-light map off)";
    refit.direct_map = false;
    variants.push_back(refit);
    return variants;
}

// What every frame of the run draws with: the renderer, its target, the torus and the default fur.
struct Drawing {
    const gpu::Context& ctx;
    engine::ShellRenderer& renderer;
    engine::OffscreenTarget& target;
    const engine::MeshGpu& mesh;
    const engine::FurAsset& fur;
    glm::vec4 background;
};

double ms_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// `base` drawn as the variant `v`.
engine::Frame frame_of(const engine::Frame& base, const Variant& v) {
    engine::Frame frame = base;
    frame.shells = v.shells;
    frame.shading = v.shading;
    frame.evaluation = v.evaluation;
    frame.table_from = v.table_from;
    frame.fins = v.fins;
    frame.opacity = v.opacity;
    frame.highlight.strength = v.highlight;
    frame.highlight.exponent = v.highlight_exponent;
    frame.highlight.environment = v.highlight_environment;
    frame.direct_lights.clear();
    frame.direct_map = v.direct_map;
    if (v.direct) {
        frame.direct_lights.push_back(engine::default_sun());
    }
    return frame;
}

// Keeps every variant's image (after its warm-up frames) and times it in interleaved rounds.
void time_variants(const Drawing& d, const engine::Frame& base, std::vector<Variant>& variants,
                   const RenderCaseOptions& options, const gpu::GpuTimer& skin_timer,
                   const gpu::GpuTimer& shells_timer, const engine::PassTimers& timers) {
    // Warm-up: builds each pipeline and lets lavapipe compile its shaders (inside the first draw).
    for (Variant& v : variants) {
        for (int i = 0; i < (v.every_round ? 2 : 1); ++i) {
            engine::render_offscreen(d.ctx, d.renderer, d.target, d.mesh, d.fur, frame_of(base, v),
                                     d.background, timers);
        }
        v.srgb8 = engine::encode_srgb8(engine::read_color(d.ctx, d.target), options.width, options.height);
    }
    for (uint32_t round = 0; round < options.rounds; ++round) {
        for (Variant& v : variants) {
            if (!v.every_round && round > 0) {
                continue;
            }
            const auto start = std::chrono::steady_clock::now();
            engine::render_offscreen(d.ctx, d.renderer, d.target, d.mesh, d.fur, frame_of(base, v),
                                     d.background, timers);
            v.frame_ms.push_back(ms_since(start));
            v.skin_ms.push_back(skin_timer.last_ms());
            v.shells_ms.push_back(v.shells > 0 ? shells_timer.last_ms() : 0.0);
        }
    }
    // One more frame per variant with the counters (outside the timed frames: the queries cost a little).
    gpu::PassCounters skin_counts(d.ctx);
    gpu::PassCounters shell_counts(d.ctx);
    engine::PassTimers counted;
    counted.skin_counts = &skin_counts;
    counted.shell_counts = &shell_counts;
    for (Variant& v : variants) {
        engine::render_offscreen(d.ctx, d.renderer, d.target, d.mesh, d.fur, frame_of(base, v), d.background,
                                 counted);
        v.skin_counts = skin_counts.last();
        v.shell_counts = shell_counts.last();
    }
}

// ns per unit of work: `ms` spread over `count` (a dash when there is none).
std::string ns_per(double ms, uint64_t count) {
    constexpr double ns_per_ms = 1.0e6;
    return count > 0 ? fixed(ms * ns_per_ms / double(count), 2) : "-";
}

// The counters' table (docs/rendering.md "Counting the work"): each variant's shell pass as work done
// and as its GPU time per fragment shaded and per triangle assembled.
std::string counts_report(const gpu::Context& ctx, const std::vector<Variant>& variants) {
    std::ostringstream md;
    if (!ctx.pipeline_statistics_query()) {
        md << "\nThe device has no pipeline statistics queries: no counts.\n";
        return md.str();
    }
    md << "\nWork per frame (pipeline statistics and an occlusion query over each pass, one extra frame per "
          "variant; samples passed "
       << (ctx.occlusion_query_precise() ? "exact" : "not exact on this device")
       << "), and the shell pass's GPU time spread over it:\n\n"
       << "| variant | pass | triangles in | triangles set up | vertex shader runs | fragments counted | "
          "samples written | counted, not written | ns / fragment | ns / triangle in |\n"
       << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const Variant& v : variants) {
        for (int pass = 0; pass < 2; ++pass) {
            const gpu::PassCounts& c = pass == 0 ? v.skin_counts : v.shell_counts;
            if (pass == 1 && v.shells == 0) {
                continue;
            }
            const double ms = median(pass == 0 ? v.skin_ms : v.shells_ms);
            const uint64_t unwritten =
                c.fragment_invocations - std::min(c.samples_passed, c.fragment_invocations);
            md << "| " << v.name << " | " << (pass == 0 ? "skin" : "shells") << " | " << c.input_primitives
               << " | " << c.clipped_primitives << " | " << c.vertex_invocations << " | "
               << c.fragment_invocations << " | " << c.samples_passed << " | "
               << (c.fragment_invocations > 0
                       ? fixed(100.0 * double(unwritten) / double(c.fragment_invocations), 1) + "%"
                       : std::string("-"))
               << " | " << ns_per(ms, c.fragment_invocations) << " | " << ns_per(ms, c.input_primitives)
               << " |\n";
        }
    }
    return md.str();
}

// The report's preamble and its table of the variants, each compared with the exact baseline.
std::string variants_report(const gpu::Context& ctx, const engine::FurAsset& fur,
                            const std::vector<Variant>& variants, const RenderCaseOptions& options) {
    const Variant& floor = variants[1];
    const Variant& exact = variants[3];
    std::ostringstream md;
    md << "Device: " << ctx.device_name() << ". Scene: torus, default fur (" << fur.bands() << " bands), "
       << options.shells << " shells, " << options.width << "x" << options.height << ", default camera and "
       << "lighting. Median of " << options.rounds << " interleaved rounds (the full basis: one frame, "
       << "it takes seconds); frame = submit to completion of "
       << "one frame's command buffer (clear, skin, shells; no read-back), passes by GPU timestamps.\n\n";
    md << "| variant | frame ms | fps | skin GPU ms | shells GPU ms | shells / floor | frame / floor | "
          "max err vs full (1/255) | RMS err (1/255) | PSNR dB | pixels > 1/255 |\n";
    md << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const Variant& v : variants) {
        const double frame = median(v.frame_ms);
        const double shells = median(v.shells_ms);
        const ImageError e = compare(v.srgb8, exact.srgb8);
        const bool comparable = v.shells > 0 && v.shading == engine::ShellShading::prt;
        md << "| " << v.name << " | " << fixed(frame, 1) << " | " << fixed(1000.0 / frame, 1) << " | "
           << fixed(median(v.skin_ms), 1) << " | " << (v.shells > 0 ? fixed(shells, 1) : "-") << " | "
           << (v.shells > 0 ? fixed(shells / median(floor.shells_ms), 2) + "x" : "-") << " | "
           << fixed(frame / median(floor.frame_ms), 2) << "x | "
           << (comparable ? std::to_string(e.max_abs) : "-") << " | " << (comparable ? fixed(e.rms, 3) : "-")
           << " | " << (comparable ? (std::isinf(e.psnr) ? std::string("identical") : fixed(e.psnr, 1)) : "-")
           << " | " << (comparable ? fixed(100.0 * e.over_1, 3) + "%" : "-") << " |\n";
    }
    return md.str();
}

// The lighting's work before the rendering when the lighting changes every frame (the band table is
// rebuilt) against frames whose lighting is the previous frame's (skipped): frames a, a, b, b, ... with b
// the default lighting turned 90 degrees about +z. Returns the report's section on it.
std::string lighting_report(const Drawing& d, const engine::Frame& base, gpu::GpuTimer& skin_timer,
                            gpu::GpuTimer& shells_timer, const RenderCaseOptions& options) {
    gpu::GpuTimer lighting_timer(d.ctx);
    const engine::PassTimers all_timers{&skin_timer, &shells_timer, &lighting_timer};
    engine::Frame lit_a = base;
    engine::Frame lit_b = base;
    lit_b.lighting = engine::rotate_lighting(
        base.lighting,
        glm::mat3(glm::vec3(0.0f, 1.0f, 0.0f), glm::vec3(-1.0f, 0.0f, 0.0f), glm::vec3(0.0f, 0.0f, 1.0f)));
    std::vector<double> rebuilt_ms;
    std::vector<double> skipped_ms;
    std::vector<double> rebuilt_frame_ms;
    std::vector<double> skipped_frame_ms;
    std::vector<double> shell_pass_ms;
    for (uint32_t round = 0; round < options.rounds; ++round) {
        for (int i = 0; i < 4; ++i) {
            const engine::Frame& f = i < 2 ? lit_a : lit_b;
            const auto start = std::chrono::steady_clock::now();
            engine::render_offscreen(d.ctx, d.renderer, d.target, d.mesh, d.fur, f, d.background, all_timers);
            const double frame_ms = ms_since(start);
            // Frames 0 and 2 of each group follow the other lighting: rebuilt; 1 and 3 repeat it: skipped.
            (i % 2 == 0 ? rebuilt_ms : skipped_ms).push_back(lighting_timer.last_ms());
            (i % 2 == 0 ? rebuilt_frame_ms : skipped_frame_ms).push_back(frame_ms);
            shell_pass_ms.push_back(shells_timer.last_ms());
        }
    }
    std::ostringstream md;
    md << "\nLighting rebuilt only when it changes (" << options.rounds
       << " rounds of frames a, a, b, b; GPU timestamps around the band table's rebuild, or around nothing "
          "when the lighting is unchanged):\n\n"
       << "| frames | lighting GPU ms | frame ms | shells GPU ms (all frames) |\n|---|---:|---:|---:|\n"
       << "| lighting changed: band table rebuilt | " << fixed(median(rebuilt_ms), 3) << " | "
       << fixed(median(rebuilt_frame_ms), 1) << " | " << fixed(median(shell_pass_ms), 1) << " |\n"
       << "| lighting unchanged: rebuild skipped | " << fixed(median(skipped_ms), 3) << " | "
       << fixed(median(skipped_frame_ms), 1) << " | |\n";
    return md.str();
}

// One scene's three passes timed (floor, fill, the default PRT), interleaved with the other scenes'.
struct SceneRun {
    std::string name;
    engine::Mesh mesh;
    std::unique_ptr<engine::MeshGpu> gpu_mesh;
    engine::Frame frame;
    std::array<std::vector<double>, 3> shells_ms; // floor, fill, prt
    std::vector<double> frame_ms;                 // prt, wall: submit to completion
    std::array<gpu::PassCounts, 3> shell_counts;
};

constexpr std::array<engine::ShellShading, 3> kPassShadings = {
    engine::ShellShading::floor, engine::ShellShading::fill, engine::ShellShading::prt};

// The built-in meshes and the models of options.models (their rest pose), each framed as `pelt render`
// frames it (default camera, fur layout, albedo and lighting), with the default shading: floor, fill and
// PRT per scene, ns per shell sample written and per triangle assembled.
std::string scenes_report(const gpu::Context& ctx, const engine::FurAsset& fur, VkFormat color_format,
                          const RenderCaseOptions& options) {
    std::vector<SceneRun> scenes;
    for (const char* name : {"plane", "sphere", "torus"}) {
        SceneRun s;
        s.name = name;
        s.mesh = engine::make_builtin(name);
        scenes.push_back(std::move(s));
    }
    for (const std::string& path : options.models) {
        const engine::Model model = engine::load_model(path);
        SceneRun s;
        s.name = std::filesystem::path(path).filename().string() + " (rest pose)";
        s.mesh = engine::skin_cpu(model.mesh, engine::joint_palette(model, engine::rest_pose(model)));
        scenes.push_back(std::move(s));
    }
    for (SceneRun& s : scenes) {
        s.gpu_mesh = std::make_unique<engine::MeshGpu>(ctx, s.mesh);
        s.frame.view_projection = engine::orbit_view_projection(
            s.gpu_mesh->bounds_min(), s.gpu_mesh->bounds_max(), float(options.width) / float(options.height));
        s.frame.lighting = engine::default_lighting(fur.bands());
        s.frame.albedo = engine::albedo_for(s.mesh);
        s.frame.shells = options.shells;
        const engine::FurLayout layout = engine::default_fur_layout(s.mesh, fur.tile(), fur.height());
        s.frame.fur_length = layout.fur_length;
        s.frame.tiling = layout.tiling;
    }
    engine::ShellRenderer renderer(ctx, color_format, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx, options.width, options.height, color_format);
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
    gpu::GpuTimer skin_timer(ctx);
    gpu::GpuTimer shells_timer(ctx);
    const engine::PassTimers timers{&skin_timer, &shells_timer};
    const auto frame_for = [](const SceneRun& s, size_t pass) {
        engine::Frame f = s.frame;
        f.shading = kPassShadings[pass];
        return f;
    };
    for (const SceneRun& s : scenes) { // warm-up: pipelines and shader compilation
        for (size_t pass = 0; pass < kPassShadings.size(); ++pass) {
            engine::render_offscreen(ctx, renderer, target, *s.gpu_mesh, fur, frame_for(s, pass), background,
                                     timers);
        }
    }
    for (uint32_t round = 0; round < options.rounds; ++round) {
        for (SceneRun& s : scenes) {
            for (size_t pass = 0; pass < kPassShadings.size(); ++pass) {
                const auto start = std::chrono::steady_clock::now();
                engine::render_offscreen(ctx, renderer, target, *s.gpu_mesh, fur, frame_for(s, pass),
                                         background, timers);
                const double wall = ms_since(start);
                s.shells_ms[pass].push_back(shells_timer.last_ms());
                if (kPassShadings[pass] == engine::ShellShading::prt) {
                    s.frame_ms.push_back(wall);
                }
            }
        }
    }
    std::ostringstream md;
    md << "\nPer scene (" << options.rounds << " interleaved rounds, " << options.shells << " shells, "
       << options.width << "x" << options.height
       << ", `pelt render`'s default camera, fur layout and lighting "
       << "for each mesh; the default PRT; models in their rest pose):\n\n";
    const bool counted = ctx.pipeline_statistics_query();
    md << "| scene | triangles | shell samples written (PRT) | floor shells ms | fill shells ms | PRT shells "
          "ms "
          "| PRT / floor | PRT frame ms | fps | floor ns / triangle in | floor ns / sample | PRT ns / sample "
          "|\n"
       << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    gpu::PassCounters skin_counts(ctx);
    gpu::PassCounters shell_counts(ctx);
    engine::PassTimers counting;
    if (counted) {
        counting.skin_counts = &skin_counts;
        counting.shell_counts = &shell_counts;
    }
    for (SceneRun& s : scenes) {
        for (size_t pass = 0; pass < kPassShadings.size(); ++pass) {
            engine::render_offscreen(ctx, renderer, target, *s.gpu_mesh, fur, frame_for(s, pass), background,
                                     counting);
            s.shell_counts[pass] = counted ? shell_counts.last() : gpu::PassCounts{};
        }
        const double floor = median(s.shells_ms[0]);
        const double prt = median(s.shells_ms[2]);
        const double frame = median(s.frame_ms);
        const gpu::PassCounts& floor_counts = s.shell_counts[0];
        const gpu::PassCounts& prt_counts = s.shell_counts[2];
        md << "| " << s.name << " | " << s.mesh.indices.size() / 3 << " | "
           << (counted ? std::to_string(prt_counts.samples_passed) : "-") << " | " << fixed(floor, 1) << " | "
           << fixed(median(s.shells_ms[1]), 1) << " | " << fixed(prt, 1) << " | " << fixed(prt / floor, 2)
           << "x | " << fixed(frame, 1) << " | " << fixed(1000.0 / frame, 1) << " | "
           << ns_per(floor, floor_counts.input_primitives) << " | "
           << ns_per(floor, floor_counts.samples_passed) << " | " << ns_per(prt, prt_counts.samples_passed)
           << " |\n";
    }
    return md.str();
}

// The default PRT and the floor of the paper's scene drawn into each colour format the shell renderer
// takes (ShellRenderer: half floats, the bench's, or bytes): what the target's format costs.
std::string formats_report(const gpu::Context& ctx, const engine::FurAsset& fur, const engine::MeshGpu& mesh,
                           const engine::Frame& base, const RenderCaseOptions& options) {
    struct FormatRun {
        const char* name;
        VkFormat format;
        std::unique_ptr<engine::ShellRenderer> renderer;
        std::unique_ptr<engine::OffscreenTarget> target;
        std::array<std::vector<double>, 2> shells_ms; // floor, prt
    };
    std::vector<FormatRun> runs;
    for (const auto& [name, format] : std::vector<std::pair<const char*, VkFormat>>{
             {"R16G16B16A16_SFLOAT (the bench's)", VK_FORMAT_R16G16B16A16_SFLOAT},
             {"R8G8B8A8_UNORM", VK_FORMAT_R8G8B8A8_UNORM}}) {
        VkFormatProperties properties{};
        vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), format, &properties);
        if ((properties.optimalTilingFeatures & VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT) == 0) {
            continue;
        }
        FormatRun r{name, format, nullptr, nullptr, {}};
        r.renderer = std::make_unique<engine::ShellRenderer>(ctx, format, VK_FORMAT_D32_SFLOAT);
        r.target = std::make_unique<engine::OffscreenTarget>(ctx, options.width, options.height, format);
        runs.push_back(std::move(r));
    }
    gpu::GpuTimer skin_timer(ctx);
    gpu::GpuTimer shells_timer(ctx);
    const engine::PassTimers timers{&skin_timer, &shells_timer};
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
    engine::Frame floor_frame = base;
    floor_frame.shading = engine::ShellShading::floor;
    for (FormatRun& r : runs) { // warm-up
        for (size_t i = 0; i < 2; ++i) {
            engine::render_offscreen(ctx, *r.renderer, *r.target, mesh, fur, i == 0 ? floor_frame : base,
                                     background, timers);
        }
    }
    for (uint32_t round = 0; round < options.rounds; ++round) {
        for (FormatRun& r : runs) {
            for (size_t i = 0; i < 2; ++i) {
                engine::render_offscreen(ctx, *r.renderer, *r.target, mesh, fur, i == 0 ? floor_frame : base,
                                         background, timers);
                r.shells_ms[i].push_back(shells_timer.last_ms());
            }
        }
    }
    std::ostringstream md;
    md << "\nColour target formats (the paper's scene, floor and the default PRT, " << options.rounds
       << " interleaved rounds; a format the device cannot blend into is left out):\n\n"
       << "| target format | floor shells ms | PRT shells ms | floor / half floats' | PRT / half floats' |\n"
       << "|---|---:|---:|---:|---:|\n";
    for (const FormatRun& r : runs) {
        const double floor = median(r.shells_ms[0]);
        const double prt = median(r.shells_ms[1]);
        md << "| " << r.name << " | " << fixed(floor, 1) << " | " << fixed(prt, 1) << " | "
           << fixed(floor / median(runs[0].shells_ms[0]), 2) << "x | "
           << fixed(prt / median(runs[0].shells_ms[1]), 2) << "x |\n";
    }
    return md.str();
}

} // namespace

std::string run_render_case(const RenderCaseOptions& options) {
    const auto ctx = gpu::Context::create();
    const bake::BakeConfig config = bake::default_config();
    bake::BakeOptions bake_options;
    bake_options.context = ctx.get();
    const engine::FurAsset fur(*ctx, bake::bake(config, bake_options));
    const engine::Mesh torus = engine::make_builtin("torus");
    const engine::MeshGpu mesh(*ctx, torus);
    constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
    engine::ShellRenderer renderer(*ctx, color_format, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(*ctx, options.width, options.height, color_format);
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);
    const Drawing drawing{*ctx, renderer, target, mesh, fur, background};

    engine::Frame base;
    base.view_projection = engine::orbit_view_projection(mesh.bounds_min(), mesh.bounds_max(),
                                                         float(options.width) / float(options.height));
    base.lighting = engine::default_lighting(fur.bands());
    // The highlight's lights (used by the variants that turn it on): the sun and the sky's dominant light.
    base.highlight.lights = engine::highlight_lights(engine::default_reference_lighting(), fur.bands());
    base.shells = options.shells;
    const engine::FurLayout layout = engine::default_fur_layout(torus, fur.tile(), fur.height());
    base.fur_length = layout.fur_length;
    base.tiling = layout.tiling;

    std::vector<Variant> variants = shading_variants(options.shells, fur.bands());
    gpu::GpuTimer skin_timer(*ctx);
    gpu::GpuTimer shells_timer(*ctx);
    const engine::PassTimers timers{&skin_timer, &shells_timer};
    time_variants(drawing, base, variants, options, skin_timer, shells_timer, timers);
    std::string md = variants_report(*ctx, fur, variants, options);
    md += counts_report(*ctx, variants);
    md += lighting_report(drawing, base, skin_timer, shells_timer, options);
    md += scenes_report(*ctx, fur, color_format, options);
    md += formats_report(*ctx, fur, mesh, base, options);
    return md;
}

} // namespace pelt::bench
