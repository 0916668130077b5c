// pelt-bench: times each bake stage on both backends in one run, on the same inputs, and prints the
// CPU/GPU ratios and the backends' agreement. A program, not a test: docs/bake.md keeps its output with
// the command and the machine.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "animated_case.h"
#include "bake_tradeoff_case.h"
#include "common/options.h"
#include "direct_fit_case.h"
#include "mesh_accuracy_case.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/core/files.h"
#include "pelt/core/temporary_files.h"
#include "pelt/gpu/context.h"
#include "reference_case.h"
#include "render_case.h"
#include "render_error_case.h"
#include "skip_case.h"
#include "tradeoff.h"

namespace {

struct Case {
    std::string name;
    pelt::bake::BakeConfig config;
};

double relative_rms(const std::vector<float>& a, const std::vector<float>& b) {
    double num = 0.0;
    double den = 0.0;
    for (size_t i = 0; i < a.size(); ++i) {
        num += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
        den += double(b[i]) * b[i];
    }
    return den > 0.0 ? std::sqrt(num / den) : std::sqrt(num);
}

struct Row {
    std::string stage;
    double cpu_ms;
    double gpu_cold_ms;
    double gpu_wall_ms;
    double gpu_ms;
    double agreement;
};

std::string format_ms(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", v);
    return buf;
}

std::string format_ratio(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2fx", v);
    return buf;
}

std::string format_sci(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1e", v);
    return buf;
}

// The bake cases selected, timed on both backends: returns their markdown table (also printed).
template <typename Selected>
std::string run_bake_cases(const std::vector<Case>& cases, const Selected& selected) {
    const auto ctx = pelt::gpu::Context::create();
    const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
    std::ostringstream md;
    md << "Device: " << ctx->device_name() << "; CPU twin on " << threads << " threads.\n\n";
    md << "| case | stage | CPU ms | GPU first run ms | GPU wall ms | GPU ms (timestamps) | CPU/GPU wall "
          "| "
          "GPU vs CPU rel. RMS |\n";
    md << "|---|---|---:|---:|---:|---:|---:|---:|\n";
    std::cout << md.str();
    for (const Case& c : cases) {
        if (!selected(c.name)) {
            continue;
        }
        const auto& cfg = c.config;
        std::vector<Row> rows;
        pelt::bake::StageTiming cpu_t;
        pelt::bake::StageTiming gpu_t;
        // lavapipe compiles a pipeline's machine code at its first dispatch (inside the timestamps)
        // and caches it on disk, so a GPU stage runs twice: the second run is the steady state a user
        // sees from the second bake of a config on. A first run over 10 s is not repeated (the
        // compile, well under a second, is then noise) and reported as both.
        const auto run_twice = [&](const auto& run, pelt::bake::StageTiming& cold,
                                   pelt::bake::StageTiming& warm) {
            auto result = run(cold);
            warm = cold;
            if (cold.wall_ms < 10000.0) {
                result = run(warm);
            }
            return result;
        };
        pelt::bake::StageTiming gpu_cold;
        const auto density_cpu = pelt::bake::voxelize::run_cpu(cfg, &cpu_t);
        const auto density_gpu = run_twice(
            [&](pelt::bake::StageTiming& t) { return pelt::bake::voxelize::run_gpu(*ctx, cfg, &t); },
            gpu_cold, gpu_t);
        rows.push_back({"voxelize", cpu_t.wall_ms, gpu_cold.wall_ms, gpu_t.wall_ms,
                        gpu_t.gpu_ms.value_or(NAN), relative_rms(density_gpu, density_cpu)});
        const auto sh_cpu = pelt::bake::transfer::run_cpu(cfg, density_cpu, &cpu_t);
        const auto sh_gpu = run_twice(
            [&](pelt::bake::StageTiming& t) {
                return pelt::bake::transfer::run_gpu(*ctx, cfg, density_cpu, &t);
            },
            gpu_cold, gpu_t);
        rows.push_back({"transfer", cpu_t.wall_ms, gpu_cold.wall_ms, gpu_t.wall_ms,
                        gpu_t.gpu_ms.value_or(NAN), relative_rms(sh_gpu, sh_cpu)});
        const auto lobes_cpu = pelt::bake::zh_fit::run_cpu(cfg, sh_cpu, &cpu_t);
        const auto lobes_gpu = run_twice(
            [&](pelt::bake::StageTiming& t) { return pelt::bake::zh_fit::run_gpu(*ctx, cfg, sh_cpu, &t); },
            gpu_cold, gpu_t);
        rows.push_back({"zh_fit", cpu_t.wall_ms, gpu_cold.wall_ms, gpu_t.wall_ms, gpu_t.gpu_ms.value_or(NAN),
                        relative_rms(lobes_gpu, lobes_cpu)});
        if (cfg.transfer.direct_map > 0) {
            const auto map_cpu = pelt::bake::direct_map::run_cpu(cfg, density_cpu, &cpu_t);
            const auto map_gpu = run_twice(
                [&](pelt::bake::StageTiming& t) {
                    return pelt::bake::direct_map::run_gpu(*ctx, cfg, density_cpu, &t);
                },
                gpu_cold, gpu_t);
            rows.push_back({"direct_map", cpu_t.wall_ms, gpu_cold.wall_ms, gpu_t.wall_ms,
                            gpu_t.gpu_ms.value_or(NAN), relative_rms(map_gpu, map_cpu)});
        }
        double cpu_total = 0.0;
        double gpu_total = 0.0;
        for (const Row& r : rows) {
            std::ostringstream line;
            line << "| " << c.name << " (" << cfg.volume.size[0] << "x" << cfg.volume.size[1] << "x"
                 << cfg.volume.size[2] << ", N=" << cfg.transfer.directions << ", K=" << cfg.zh.candidates
                 << ", M=" << cfg.transfer.direct_map << ") | " << r.stage << " | " << format_ms(r.cpu_ms)
                 << " | " << format_ms(r.gpu_cold_ms) << " | " << format_ms(r.gpu_wall_ms) << " | "
                 << format_ms(r.gpu_ms) << " | " << format_ratio(r.cpu_ms / r.gpu_wall_ms) << " | "
                 << format_sci(r.agreement) << " |\n";
            std::cout << line.str() << std::flush;
            md << line.str();
            cpu_total += r.cpu_ms;
            gpu_total += r.gpu_wall_ms;
        }
        std::ostringstream total;
        total << "| " << c.name << " | **total** | " << format_ms(cpu_total) << " | | "
              << format_ms(gpu_total) << " | | " << format_ratio(cpu_total / gpu_total) << " | |\n";
        std::cout << total.str() << std::flush;
        md << total.str();
    }
    return md.str();
}

constexpr const char* usage_text =
    "usage: pelt-bench [--case "
    "default|large|render|skip|reference|meshes|direct-fit|transfer-error|zh-error|animated]...\n"
    "                  [--rounds N] [--markdown FILE] [--reference-size WxH] [--images DIR]\n"
    "                  [--mesh plane|sphere|torus]... [--reference-backend cpu|gpu]\n"
    "                  [--reference-directions N] [--curved-transfer] [--mesh-shadow]\n"
    "                  [--highlight S[,P]]\n"
    "                  [--direct-weights W[,W...]] [--curvature-scales S[,S...]]\n"
    "                  [--curvature-blend S,S[,S...]] [--bend-pairs K0,K1[,K0,K1...]]\n"
    "                  [--mesh-details K[,K...]] [--shell-counts N[,N...]]\n"
    "                  [--direct-maps M[,M...]] [--reference-sample BLOCKS]\n"
    "                  [--csv-dir DIR] [--model FILE.glb]...\n"
    "default, large: times voxelize, transfer, zh_fit and direct_map on the GPU (Vulkan) and CPU "
    "backends,\n"
    "  on the same inputs, for the default config and a large one (128x128x32, 1024 "
    "directions).\n"
    "render: the paper's scene (torus, default fur, 16 shells, 1024x768) with every shading\n"
    "  variant, N interleaved rounds (default 7): frame and pass times, error vs the full "
    "basis;\n"
    "  then floor, fill and PRT per scene (plane, sphere, torus, each --model in its rest pose)\n"
    "  and per colour target format.\n"
    "skip: transfer and ZH fit of the default and a sparse fur with and without skipping\n"
    "  hidden voxels (N rounds).\n"
    "reference: PRT vs the CPU reference renderer on the plane (docs/accuracy.md; minutes,\n"
    "  only when named), --reference-size WxH (default 512x384), PNGs into --images DIR.\n"
    "  --reference-cache DIR keeps the reference renders there (keyed on the scene and fur).\n"
    "meshes: PRT vs the reference on the plane, sphere and torus (--mesh picks; only when\n"
    "  named; hours on the CPU at the default 1024x768): covered pixels, 4x4 box, silhouette\n"
    "  band; --reference-backend gpu integrates the reference's light on the device;\n"
    "  --reference-directions N (default 1024); --reference-size, --reference-cache, --images;\n"
    "  --curved-transfer adds the sphere with a transfer taken on the sphere (minutes);\n"
    "  --mesh-shadow adds the torus's reference without the mesh's own shadow (its light\n"
    "  rays end where they leave the fur around them) and PRT against it (the reference's time);\n"
    "  --highlight S[,P] adds PRT with the fibres' highlight against the reference with it;\n"
    "  --direct-weights W,... adds PRT with the direct lights' fit at those off-cap weights;\n"
    "  --curvature-scales S,... adds PRT with the fur baked at S times the mesh's default\n"
    "  curvature (the sphere and the torus; the curvature capped at 1);\n"
    "  --curvature-blend S,S,... (ascending, 2 .. 8) adds the torus blended per pixel between\n"
    "  bakes at those multiples of its curvature by the pixel's own, and its sky by the mean\n"
    "  curvature with its sun by the sun's own (an experiment);\n"
    "  --bend-pairs K0,K1,... adds PRT with the fur's two bends baked at each pair of\n"
    "  transfer.curvature (0 <= K0 < K1 <= 1, at most 4 pairs), blended by the renderer;\n"
    "  --mesh-details K,... adds PRT drawn on the built-in mesh with K times its subdivisions\n"
    "  (the same camera, layout and fur; K = 1 .. 64);\n"
    "  --shell-counts N,... adds PRT at N shells (1 .. 256), and the shell diagnostic at N on\n"
    "  the plane and the sphere;\n"
    "  --direct-maps M,... adds PRT with the fur baked with an M x M direct-light map (2 .. 64);\n"
    "  --reference-sample BLOCKS lights only that many random 4x4 blocks of the covered\n"
    "  pixels (the full size's figures estimated, with their 95% range).\n"
    "direct-fit: the direct lights' transmittance against the exact one over the default fur's\n"
    "  voxels on the plane and the sphere, per off-cap weight (a minute, only when named).\n"
    "transfer-error: SH transfer GPU time against its error vs a converged bake (Fibonacci\n"
    "  N=16384) for N = 16 .. 4096 directions, Fibonacci and random (minutes, only when "
    "named).\n"
    "zh-error: ZH fit GPU time against the fit's error for K = 16 .. 4096 candidates, paper\n"
    "  and refined mode (minutes, only when named). Both take N rounds (default 7) and print\n"
    "  a table and whether the default is on the Pareto front; with --csv-dir DIR (created\n"
    "  when missing) each also writes DIR/<case>.csv for scripts/plot_tradeoffs.py; without\n"
    "  it no CSV is written.\n"
    "render-bands, render-shells, render-storage, render-evaluation: PRT settings on the\n"
    "  default plane against the reference (--reference-size, --reference-cache as for\n"
    "  reference; the reference is rendered once and cached), CSVs like transfer-error.\n"
    "render-lod: the shell LOD's counts against 16 shells as the torus recedes.\n"
    "render-tessellation: the paper's torus at tessellations 192x96 .. 24x12: floor, fill and\n"
    "  PRT shell times, each PRT image against the finest's and the default's.\n"
    "animated: per --model (a glTF file with an animation; only when named), GPU skinning's\n"
    "  time per frame against the skin and shell passes and against the unskinned rest pose.\n"
    "  --sun X,Y,Z: the render sweeps with the sun from that direction (CSV <case>-sun.csv).\n"
    "Without --case: default, large, render and skip. --markdown writes the tables to FILE.\n";

// Every --case, in the order of the usage.
const std::vector<std::string> case_names = {"default",
                                             "large",
                                             "render",
                                             "skip",
                                             "reference",
                                             "meshes",
                                             "direct-fit",
                                             "transfer-error",
                                             "zh-error",
                                             "render-bands",
                                             "render-shells",
                                             "render-storage",
                                             "render-evaluation",
                                             "render-lod",
                                             "render-tessellation",
                                             "animated"};
// --rounds: more than a sweep would finish in a day.
constexpr uint32_t max_rounds = 9999;

struct BenchOptions {
    std::string markdown;
    std::vector<std::string> only; // the --case names; empty: default, large, render and skip
    pelt::bench::RenderCaseOptions render;
    pelt::bench::ReferenceCaseOptions reference;
    pelt::bench::MeshAccuracyOptions meshes;
    bool meshes_named = false; // --mesh given: replaces the default three
    pelt::bake::Backend reference_backend = pelt::bake::Backend::cpu;
    pelt::bench::BakeTradeoffOptions tradeoff;
    pelt::bench::RenderErrorOptions render_error;
    pelt::bench::AnimatedCaseOptions animated;
};

// Up to 8 comma-separated whole numbers 1 .. `most` for `flag`; a usage error naming the flag otherwise.
std::vector<uint32_t> parse_whole_numbers(const std::string& text, const std::string& flag, uint32_t most) {
    const std::string expected = "whole numbers 1 .. " + std::to_string(most);
    const std::vector<float> values = pelt::samples::parse_numbers(
        text, {1, 2, 3, 4, 5, 6, 7, 8}, flag, "at most 8 " + expected + ", comma-separated");
    std::vector<uint32_t> out;
    for (const float v : values) {
        if (!(v >= 1.0f && v <= float(most) && v == std::floor(v))) {
            throw pelt::samples::UsageError(flag + " expects " + expected + ", got '" + text + "'");
        }
        out.push_back(uint32_t(v));
    }
    return out;
}

// The meshes case's extra rows: --highlight, --direct-weights, --curvature-scales, --mesh-details and
// --shell-counts.
void add_mesh_variant_options(pelt::samples::CommandLine& line, pelt::bench::MeshAccuracyOptions& m) {
    using pelt::samples::UsageError;
    line.option("--highlight", [&m](const std::string& text) {
        const std::vector<float> v =
            pelt::samples::parse_numbers(text, {1, 2}, "--highlight", "STRENGTH[,EXPONENT], finite, > 0");
        if (!(v[0] > 0.0f) || (v.size() == 2 && !(v[1] > 0.0f))) {
            throw UsageError("--highlight expects STRENGTH[,EXPONENT], both finite and > 0, got '" + text +
                             "'");
        }
        m.highlight = v[0];
        if (v.size() == 2) {
            m.highlight_exponent = v[1];
        }
    });
    line.option("--direct-weights", [&m](const std::string& text) {
        m.direct_weights = pelt::samples::parse_numbers(text, {1, 2, 3, 4, 5, 6, 7, 8}, "--direct-weights",
                                                        "W[,W...], at most 8, each finite, 0 .. 1");
        for (const float w : m.direct_weights) {
            if (!(w >= 0.0f && w <= 1.0f)) {
                throw UsageError("--direct-weights expects weights in 0 .. 1, got '" + text + "'");
            }
        }
    });
    line.option("--curvature-scales", [&m](const std::string& text) {
        m.curvature_scales = pelt::samples::parse_numbers(
            text, {1, 2, 3, 4, 5, 6, 7, 8}, "--curvature-scales", "S[,S...], at most 8, each finite, > 0");
        for (const float s : m.curvature_scales) {
            if (!(s > 0.0f)) {
                throw UsageError("--curvature-scales expects scales > 0, got '" + text + "'");
            }
        }
    });
    line.option("--curvature-blend", [&m](const std::string& text) {
        m.curvature_blend = pelt::samples::parse_numbers(text, {2, 3, 4, 5, 6, 7, 8}, "--curvature-blend",
                                                         "S,S[,S...], 2 to 8 ascending, each finite, > 0");
        for (size_t i = 0; i < m.curvature_blend.size(); ++i) {
            if (!(m.curvature_blend[i] > 0.0f) ||
                (i > 0 && !(m.curvature_blend[i] > m.curvature_blend[i - 1]))) {
                throw UsageError("--curvature-blend expects ascending scales > 0, got '" + text + "'");
            }
        }
    });
    line.option("--bend-pairs", [&m](const std::string& text) {
        m.bend_pairs = pelt::samples::parse_numbers(text, {2, 4, 6, 8}, "--bend-pairs",
                                                    "K0,K1[,K0,K1...], 1 to 4 pairs, each finite, 0 .. 1");
        for (size_t i = 0; i < m.bend_pairs.size(); i += 2) {
            const float k0 = m.bend_pairs[i];
            const float k1 = m.bend_pairs[i + 1];
            if (!(k0 >= 0.0f && k0 < k1 && k1 <= 1.0f)) {
                throw UsageError("--bend-pairs expects pairs 0 <= K0 < K1 <= 1, got '" + text + "'");
            }
        }
    });
    line.option("--mesh-details", [&m](const std::string& text) {
        m.mesh_details = parse_whole_numbers(text, "--mesh-details", 64);
    });
    line.option("--shell-counts", [&m](const std::string& text) {
        m.shell_counts = parse_whole_numbers(text, "--shell-counts", 256);
    });
    line.option("--direct-maps", [&m](const std::string& text) {
        m.direct_maps = parse_whole_numbers(text, "--direct-maps", pelt::bake::max_direct_map);
        for (const uint32_t size : m.direct_maps) {
            if (size < 2) {
                throw UsageError("--direct-maps expects map sizes 2 .. " +
                                 std::to_string(pelt::bake::max_direct_map) + ", got '" + text + "'");
            }
        }
    });
}

// Nullopt after printing the usage for --help.
std::optional<BenchOptions> parse_options(const std::vector<std::string>& args) {
    using pelt::samples::UsageError;
    BenchOptions o;
    pelt::samples::CommandLine line("", usage_text);
    line.option("--markdown", o.markdown);
    line.list("--case", [&o](const std::string& name) {
        if (std::find(case_names.begin(), case_names.end(), name) == case_names.end()) {
            std::string expected;
            for (size_t i = 0; i < case_names.size(); ++i) {
                expected += (i == 0 ? "" : i + 1 == case_names.size() ? " or " : ", ") + case_names[i];
            }
            throw UsageError("--case expects " + expected + ", got '" + name + "'");
        }
        o.only.push_back(name);
    });
    line.option("--rounds", [&o](const std::string& text) {
        o.render.rounds = pelt::samples::parse_count(text, 1, max_rounds, "--rounds");
        o.animated.rounds = o.render.rounds;
        o.tradeoff.rounds = o.render.rounds;
        o.render_error.rounds = o.render.rounds;
    });
    line.option("--csv-dir", [&o](const std::string& text) {
        if (text.empty()) {
            throw UsageError("--csv-dir expects a directory");
        }
        o.tradeoff.csv_dir = text;
        o.render_error.csv_dir = o.tradeoff.csv_dir;
    });
    line.option("--images", [&o](const std::string& text) { o.reference.images = o.meshes.images = text; });
    line.list("--mesh", [&o](const std::string& text) {
        if (text != "plane" && text != "sphere" && text != "torus") {
            throw UsageError("--mesh expects plane, sphere or torus, got '" + text + "'");
        }
        if (!o.meshes_named) {
            o.meshes.meshes.clear();
            o.meshes_named = true;
        }
        o.meshes.meshes.push_back(text);
    });
    line.choice("--reference-backend", o.reference_backend, pelt::bake::backend_names);
    line.option("--reference-directions", [&o](const std::string& text) {
        o.meshes.directions = pelt::samples::parse_count(text, 1, 1u << 20, "--reference-directions");
    });
    line.flag("--curved-transfer", o.meshes.curved_transfer);
    line.flag("--mesh-shadow", o.meshes.mesh_shadow);
    add_mesh_variant_options(line, o.meshes);
    line.list("--model", [&o](const std::string& text) {
        o.animated.models.push_back(text);
        o.render.models.push_back(text);
    });
    line.option("--sun", [&o](const std::string& text) {
        const std::vector<float> v =
            pelt::samples::parse_numbers(text, {3}, "--sun", "X,Y,Z, a finite non-zero direction");
        const glm::vec3 sun(v[0], v[1], v[2]);
        if (!(glm::length(sun) > 0.0f)) {
            throw UsageError("--sun expects X,Y,Z, a finite non-zero direction, got '" + text + "'");
        }
        o.render_error.sun = sun;
    });
    line.option("--reference-cache", [&o](const std::string& text) {
        o.reference.cache = text;
        o.render_error.cache = o.meshes.cache = o.reference.cache;
    });
    line.option("--reference-sample", [&o](const std::string& text) {
        o.meshes.sample_blocks = pelt::samples::parse_count(text, 1, 1u << 20, "--reference-sample");
    });
    line.option("--reference-size", [&o](const std::string& text) {
        const pelt::samples::Size size = pelt::samples::parse_size(text, "--reference-size");
        o.reference.width = o.render_error.width = size.width;
        o.reference.height = o.render_error.height = size.height;
        o.meshes.width = size.width;
        o.meshes.height = size.height;
    });
    if (!line.parse(args)) {
        return std::nullopt;
    }
    o.meshes.gpu_reference = o.reference_backend == pelt::bake::Backend::gpu;
    return o;
}

// Runs the cases `o` selects, printing each table as it is done; returns them all, for --markdown.
std::string run_cases(const BenchOptions& o) {
    std::vector<Case> cases;
    cases.push_back({"default", pelt::bake::default_config()});
    pelt::bake::BakeConfig large = pelt::bake::default_config();
    large.volume.size = {128, 128, 32};
    large.transfer.directions = 1024;
    // The largest direct-light map that volume holds within the map's texel limit (docs/bake.md "Stage 4").
    large.transfer.direct_map = 11;
    cases.push_back({"large", large});

    // The minutes-long cases run only when named; the others also without --case.
    const auto named = [&](const std::string& name) {
        return std::find(o.only.begin(), o.only.end(), name) != o.only.end();
    };
    const auto selected = [&](const std::string& name) { return o.only.empty() || named(name); };
    std::ostringstream md;
    const auto add = [&md](const std::string& table, bool print) {
        if (print) {
            std::cout << table << std::flush;
        }
        md << (md.tellp() > 0 ? "\n" : "") << table;
    };
    if (selected("default") || selected("large")) {
        md << run_bake_cases(cases, selected);
    }
    if (selected("render")) {
        add(pelt::bench::run_render_case(o.render), true);
    }
    if (selected("skip")) {
        add(pelt::bench::run_skip_case(o.render.rounds), true);
    }
    if (named("reference")) {
        add(pelt::bench::run_reference_case(o.reference), false); // printed as it goes
    }
    if (named("meshes")) {
        add(pelt::bench::run_mesh_accuracy_case(o.meshes), false); // printed as it goes
    }
    if (named("direct-fit")) {
        add(pelt::bench::run_direct_fit_case(), false); // printed as it goes
    }
    if (named("transfer-error")) {
        add(pelt::bench::run_transfer_error_case(o.tradeoff), true);
    }
    if (named("zh-error")) {
        add(pelt::bench::run_zh_error_case(o.tradeoff), true);
    }
    if (named("animated")) {
        add(pelt::bench::run_animated_case(o.animated), true);
    }
    for (const std::string& name : o.only) {
        if (pelt::bench::is_render_error_case(name)) {
            add(pelt::bench::run_render_error_case(name, o.render_error), true);
        }
    }
    return md.str();
}

} // namespace

int main(int argc, char** argv) {
    // A signal mid-write removes the output's temporary file (docs/reliability.md "Outputs").
    pelt::install_temporary_file_cleanup();
    try {
        const std::optional<BenchOptions> options =
            parse_options(std::vector<std::string>(argv + 1, argv + argc));
        if (!options) {
            return pelt::samples::exit_success;
        }
        const std::string markdown = run_cases(*options);
        if (!options->markdown.empty()) {
            pelt::write_file_text(options->markdown, markdown);
        }
    } catch (const pelt::samples::UsageError& e) {
        std::cerr << "pelt-bench: " << e.what() << " (try --help)\n";
        return pelt::samples::exit_usage;
    } catch (const std::exception& e) {
        std::cerr << "pelt-bench: error: " << e.what() << "\n";
        return pelt::samples::exit_error;
    }
    return pelt::samples::exit_success;
}
