// pelt-bench: times each bake stage on both backends in one run, on the same inputs, and prints the
// CPU/GPU ratios and the backends' agreement. A program, not a test: docs/bake.md keeps its output with
// the command and the machine.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bake_tradeoff_case.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/error.h"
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
        double cpu_total = 0.0;
        double gpu_total = 0.0;
        for (const Row& r : rows) {
            std::ostringstream line;
            line << "| " << c.name << " (" << cfg.volume.size[0] << "x" << cfg.volume.size[1] << "x"
                 << cfg.volume.size[2] << ", N=" << cfg.transfer.directions << ", K=" << cfg.zh.candidates
                 << ") | " << r.stage << " | " << format_ms(r.cpu_ms) << " | " << format_ms(r.gpu_cold_ms)
                 << " | " << format_ms(r.gpu_wall_ms) << " | " << format_ms(r.gpu_ms) << " | "
                 << format_ratio(r.cpu_ms / r.gpu_wall_ms) << " | " << format_sci(r.agreement) << " |\n";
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
} // namespace

int main(int argc, char** argv) {
    std::string markdown;
    std::vector<std::string> only;
    pelt::bench::RenderCaseOptions render_options;
    pelt::bench::ReferenceCaseOptions reference_options;
    pelt::bench::BakeTradeoffOptions tradeoff_options;
    pelt::bench::RenderErrorOptions render_error_options;
    const std::vector<std::string> case_names = {
        "default",  "large",        "render",        "skip",           "reference",         "transfer-error",
        "zh-error", "render-bands", "render-shells", "render-storage", "render-evaluation", "render-lod"};
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--markdown" && i + 1 < argc) {
            markdown = argv[++i];
        } else if (a == "--case" && i + 1 < argc) {
            only.push_back(argv[++i]);
            if (std::find(case_names.begin(), case_names.end(), only.back()) == case_names.end()) {
                std::cerr << "pelt-bench: --case expects default, large, render, skip, reference, "
                             "transfer-error, zh-error, render-bands, render-shells, render-storage, "
                             "render-evaluation or render-lod, got '"
                          << only.back() << "'\n";
                return 2;
            }
        } else if (a == "--rounds" && i + 1 < argc) {
            const std::string n = argv[++i];
            if (n.empty() || n.size() > 4 || n.find_first_not_of("0123456789") != std::string::npos ||
                std::stoul(n) == 0) {
                std::cerr << "pelt-bench: --rounds expects a positive integer, got '" << n << "'\n";
                return 2;
            }
            render_options.rounds = uint32_t(std::stoul(n));
            tradeoff_options.rounds = render_options.rounds;
            render_error_options.rounds = render_options.rounds;
        } else if (a == "--csv-dir" && i + 1 < argc) {
            tradeoff_options.csv_dir = argv[++i];
            render_error_options.csv_dir = tradeoff_options.csv_dir;
            if (tradeoff_options.csv_dir.empty()) {
                std::cerr << "pelt-bench: --csv-dir expects a directory\n";
                return 2;
            }
        } else if (a == "--images" && i + 1 < argc) {
            reference_options.images = argv[++i];
        } else if (a == "--sun" && i + 1 < argc) {
            float x = 0.0f;
            float y = 0.0f;
            float z = 0.0f;
            char tail = 0;
            if (std::sscanf(argv[++i], "%f,%f,%f%c", &x, &y, &z, &tail) != 3 ||
                !(std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) ||
                x * x + y * y + z * z == 0.0f) {
                std::cerr << "pelt-bench: --sun expects X,Y,Z, a finite non-zero direction\n";
                return 2;
            }
            render_error_options.sun = glm::vec3(x, y, z);
        } else if (a == "--reference-cache" && i + 1 < argc) {
            reference_options.cache = argv[++i];
            render_error_options.cache = reference_options.cache;
        } else if (a == "--reference-size" && i + 1 < argc) {
            if (std::sscanf(argv[++i], "%ux%u", &reference_options.width, &reference_options.height) != 2 ||
                reference_options.width == 0 || reference_options.height == 0) {
                std::cerr << "pelt-bench: --reference-size expects WxH\n";
                return 2;
            }
            render_error_options.width = reference_options.width;
            render_error_options.height = reference_options.height;
        } else if (a == "-h" || a == "--help") {
            std::cout
                << "usage: pelt-bench [--case "
                   "default|large|render|skip|reference|transfer-error|zh-error]...\n"
                   "                  [--rounds N] [--markdown FILE] [--reference-size WxH] [--images DIR]\n"
                   "                  [--csv-dir DIR]\n"
                   "default, large: times voxelize, transfer and zh_fit on the GPU (Vulkan) and CPU "
                   "backends,\n"
                   "  on the same inputs, for the default config and a large one (128x128x32, 1024 "
                   "directions).\n"
                   "render: the paper's scene (torus, default fur, 16 shells, 1024x768) with every shading\n"
                   "  variant, N interleaved rounds (default 7): frame and pass times, error vs the full "
                   "basis.\n"
                   "skip: transfer and ZH fit of the default and a sparse fur with and without skipping\n"
                   "  hidden voxels (N rounds).\n"
                   "reference: PRT vs the CPU reference renderer on the plane (docs/accuracy.md; minutes,\n"
                   "  only when named), --reference-size WxH (default 512x384), PNGs into --images DIR.\n"
                   "  --reference-cache DIR keeps the reference renders there (keyed on the scene and fur).\n"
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
                   "  --sun X,Y,Z: the render sweeps with the sun from that direction (CSV <case>-sun.csv).\n"
                   "Without --case: default, large, render and skip. --markdown writes the tables to FILE.\n";
            return 0;
        } else {
            std::cerr << "pelt-bench: unknown argument '" << a << "' (try --help)\n";
            return 2;
        }
    }
    try {
        std::vector<Case> cases;
        cases.push_back({"default", pelt::bake::default_config()});
        pelt::bake::BakeConfig large = pelt::bake::default_config();
        large.volume.size = {128, 128, 32};
        large.transfer.directions = 1024;
        cases.push_back({"large", large});

        const auto selected = [&](const std::string& name) {
            return only.empty() || std::find(only.begin(), only.end(), name) != only.end();
        };
        std::ostringstream md;
        if (selected("default") || selected("large")) {
            md << run_bake_cases(cases, selected);
        }
        if (selected("render")) {
            const std::string table = pelt::bench::run_render_case(render_options);
            std::cout << table << std::flush;
            md << (md.tellp() > 0 ? "\n" : "") << table;
        }
        if (selected("skip")) {
            const std::string table = pelt::bench::run_skip_case(render_options.rounds);
            std::cout << table << std::flush;
            md << (md.tellp() > 0 ? "\n" : "") << table;
        }
        if (std::find(only.begin(), only.end(), "reference") != only.end()) {
            const std::string table = pelt::bench::run_reference_case(reference_options);
            md << (md.tellp() > 0 ? "\n" : "") << table;
        }
        const auto named = [&](const std::string& name) {
            return std::find(only.begin(), only.end(), name) != only.end();
        };
        if (named("transfer-error")) {
            const std::string table = pelt::bench::run_transfer_error_case(tradeoff_options);
            std::cout << table << std::flush;
            md << (md.tellp() > 0 ? "\n" : "") << table;
        }
        if (named("zh-error")) {
            const std::string table = pelt::bench::run_zh_error_case(tradeoff_options);
            std::cout << table << std::flush;
            md << (md.tellp() > 0 ? "\n" : "") << table;
        }
        for (const std::string& name : only) {
            if (pelt::bench::is_render_error_case(name)) {
                const std::string table = pelt::bench::run_render_error_case(name, render_error_options);
                std::cout << table << std::flush;
                md << (md.tellp() > 0 ? "\n" : "") << table;
            }
        }
        if (!markdown.empty()) {
            pelt::bench::write_text_file(markdown, md.str());
        }
    } catch (const std::exception& e) {
        std::cerr << "pelt-bench: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
