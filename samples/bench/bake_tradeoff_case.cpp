// pelt-bench's bake sweeps (docs/tradeoffs/): run time against error of the SH transfer over the number
// of directions N, and of the ZH fit over the number of candidates K, each point the median GPU time of
// interleaved rounds on the default fur.
#include "bake_tradeoff_case.h"
#include "bench_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/cxx.h"
#include "pelt/bake/config.h"
#include "pelt/bake/stages.h"
#include "pelt/gpu/context.h"
#include "tradeoff.h"

namespace pelt::bench {

namespace {

// The sweep's N and K. The config allows 1 .. 32768 for both (config.cpp, max_directions and
// max_candidates; docs/bake.md "Config reference"); every value here is inside that range, and
// checked_config() rejects any config the parser would reject.
constexpr uint32_t sweep_counts[] = {16, 32, 64, 128, 256, 512, 1024, 2048, 4096};
constexpr uint32_t reference_directions = 16384;
constexpr uint32_t convergence_directions = 8192;
// A default on the front is also checked against the points that are faster with an error within this
// fraction of its own (report_defaults_on_front): smaller differences are rounding, not accuracy.
constexpr double near_tolerance = 1.0e-3;
// Above this N the CPU twin's time is not measured: it tracks the GPU's on lavapipe (docs/bake.md
// "Performance") and would add minutes to the case.
constexpr uint32_t cpu_twin_max_directions = 1024;

std::string sci(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2e", v);
    return buf;
}

// sqrt(sum (a - b)^2 / sum b^2) over all values: the error of a against the reference b.
double relative_rms(const std::vector<float>& a, const std::vector<float>& b) {
    double num = 0.0;
    double den = 0.0;
    for (size_t i = 0; i < a.size(); ++i) {
        const double d = double(a[i]) - double(b[i]);
        num += d * d;
        den += double(b[i]) * double(b[i]);
    }
    return den > 0.0 ? std::sqrt(num / den) : std::sqrt(num);
}

// The config as the parser sees it: throws pelt::Error naming the key if a sweep value were out of range.
bake::BakeConfig checked_config(const bake::BakeConfig& config) {
    return bake::parse_config(bake::to_json(config));
}

double gpu_ms(const bake::StageTiming& t) {
    return t.gpu_ms.value_or(NAN);
}

// The SH coefficients of the fitted lobes (bake_result.h): band 0 is g*_0 Y_00, band l >= 1 is
// g*_l Y_lm(axis_l).
std::vector<float> sh_of_lobes(const bake::BakeConfig& config, const std::vector<float>& lobes) {
    const uint32_t bands = config.transfer.bands;
    const uint32_t coeffs = config.coeff_count();
    const uint32_t lobe_floats = config.lobe_floats();
    const uint64_t voxels = config.voxel_count();
    std::vector<float> sh(voxels * coeffs);
    for (uint64_t v = 0; v < voxels; ++v) {
        const float* lobe = &lobes[v * lobe_floats];
        float* out = &sh[v * coeffs];
        out[0] = lobe[0] * float(0.5 / std::sqrt(std::numbers::pi));
        for (uint32_t l = 1; l < bands; ++l) {
            const float* g = &lobe[1 + 4 * (l - 1)];
            float y[shader::SH_MAX_COEFFS] = {};
            shader::sh_eval(shader::vec3(g[1], g[2], g[3]), int(l) + 1, y);
            for (uint32_t i = l * l; i < (l + 1) * (l + 1); ++i) {
                out[i] = g[0] * y[i];
            }
        }
    }
    return sh;
}

// The same error over bands 1+ only (band 0 is reproduced exactly and holds most of the energy).
double relative_rms_bands_1_up(const bake::BakeConfig& config, const std::vector<float>& a,
                               const std::vector<float>& b) {
    const uint32_t coeffs = config.coeff_count();
    double num = 0.0;
    double den = 0.0;
    for (size_t i = 0; i < a.size(); ++i) {
        if (i % coeffs == 0) {
            continue;
        }
        const double d = double(a[i]) - double(b[i]);
        num += d * d;
        den += double(b[i]) * double(b[i]);
    }
    return den > 0.0 ? std::sqrt(num / den) : std::sqrt(num);
}

// Writes the CSV when a directory was given and returns the markdown of the table and the default check
// (both also printed to stdout).
std::string finish(const std::string& name, std::vector<TradeoffPoint>& points,
                   const BakeTradeoffOptions& options, const std::string& time_name,
                   const std::string& error_name, const std::string& time_header,
                   const std::string& error_header) {
    mark_pareto(points);
    std::ostringstream md;
    md << tradeoff_markdown(points, time_header, error_header) << "\n";
    report_defaults_on_front(points, md, near_tolerance);
    if (!options.csv_dir.empty()) {
        std::filesystem::create_directories(options.csv_dir);
        const std::filesystem::path csv = options.csv_dir / (name + ".csv");
        write_tradeoff_csv(csv, points, time_name, error_name);
        std::cerr << name << ": wrote " << csv.string() << "\n";
    } else {
        std::cerr << name << ": no --csv-dir, no CSV written\n";
    }
    return md.str();
}

} // namespace

std::string run_transfer_error_case(const BakeTradeoffOptions& options) {
    const auto ctx = gpu::Context::create();
    const bake::BakeConfig base = bake::default_config();
    const std::vector<float> density = bake::voxelize::run_cpu(base);
    const unsigned threads = std::max(1u, std::thread::hardware_concurrency());

    std::cerr << "transfer-error: reference bakes (Fibonacci, N = " << convergence_directions << " and "
              << reference_directions << ")\n";
    const auto bake_fibonacci = [&](uint32_t n, bake::StageTiming* t) {
        bake::BakeConfig c = base;
        c.transfer.directions = n;
        c.transfer.sampling = bake::Sampling::fibonacci;
        return bake::transfer::run_gpu(*ctx, checked_config(c), density, t);
    };
    bake::StageTiming reference_time;
    const std::vector<float> reference = bake_fibonacci(reference_directions, &reference_time);
    const std::vector<float> half = bake_fibonacci(convergence_directions, nullptr);
    const double convergence = relative_rms(half, reference);

    struct Setting {
        bake::BakeConfig config;
        std::string series;
        std::vector<float> sh;
        std::vector<double> gpu;
        std::vector<double> cpu;
    };
    std::vector<Setting> settings;
    for (const bake::Sampling sampling : {bake::Sampling::fibonacci, bake::Sampling::random}) {
        for (const uint32_t n : sweep_counts) {
            bake::BakeConfig c = base;
            c.transfer.directions = n;
            c.transfer.sampling = sampling;
            settings.push_back({checked_config(c),
                                sampling == bake::Sampling::fibonacci ? "fibonacci" : "random",
                                {},
                                {},
                                {}});
        }
    }
    // One untimed first run per setting (lavapipe compiles the pipelines at the first dispatch) gives the
    // SH; the bake is deterministic, so the timed rounds only time.
    for (Setting& s : settings) {
        std::cerr << "transfer-error: first run " << s.series << " N=" << s.config.transfer.directions
                  << "\n";
        s.sh = bake::transfer::run_gpu(*ctx, s.config, density);
    }
    for (uint32_t r = 0; r < options.rounds; ++r) {
        std::cerr << "transfer-error: round " << r + 1 << "/" << options.rounds << "\n";
        for (Setting& s : settings) {
            bake::StageTiming t;
            bake::transfer::run_gpu(*ctx, s.config, density, &t);
            s.gpu.push_back(gpu_ms(t));
            if (s.config.transfer.directions <= cpu_twin_max_directions) {
                bake::transfer::run_cpu(s.config, density, &t);
                s.cpu.push_back(t.wall_ms);
            }
        }
    }

    std::vector<TradeoffPoint> points;
    const bake::BakeConfig defaults = bake::default_config();
    for (const Setting& s : settings) {
        TradeoffPoint p;
        p.series = s.series;
        p.label = "N=" + std::to_string(s.config.transfer.directions);
        p.time_ms = median(s.gpu);
        p.error = relative_rms(s.sh, reference);
        p.is_default = s.config.transfer.directions == defaults.transfer.directions &&
                       s.config.transfer.sampling == defaults.transfer.sampling;
        p.extra = {{"N", std::to_string(s.config.transfer.directions)},
                   {"cpu_twin_ms", s.cpu.empty() ? "" : fixed(median(s.cpu), 1)},
                   {"rounds", std::to_string(s.gpu.size())}};
        points.push_back(p);
    }

    std::ostringstream md;
    md << "Device: " << ctx->device_name() << "; CPU twin on " << threads << " threads. Default config ("
       << base.volume.size[0] << "x" << base.volume.size[1] << "x" << base.volume.size[2] << ", "
       << base.transfer.bands << " bands), the density voxelized once. Time: the transfer stage's GPU "
       << "timestamps, median of " << options.rounds << " interleaved rounds after one untimed first run; "
       << "CPU twin: wall ms, median of the same rounds, N <= " << cpu_twin_max_directions
       << " only. Error: relative RMS of all voxels' SH coefficients against Fibonacci N = "
       << reference_directions << " (its own GPU time " << fixed(gpu_ms(reference_time), 1)
       << " ms, one run). Random sampling: one draw, transfer.seed = " << base.transfer.seed
       << ". All N are inside the config's range 1 .. 32768.\n\n";
    md << "Convergence of the reference: Fibonacci N = " << convergence_directions
       << " against N = " << reference_directions << ": relative RMS " << sci(convergence) << ".\n\n";
    md << finish("transfer-error", points, options, "gpu_ms", "rel_rms_error",
                 "GPU ms (median of " + std::to_string(options.rounds) + ")",
                 "rel. RMS error vs N=" + std::to_string(reference_directions));
    return md.str();
}

std::string run_zh_error_case(const BakeTradeoffOptions& options) {
    const auto ctx = gpu::Context::create();
    const bake::BakeConfig base = bake::default_config();
    const std::vector<float> density = bake::voxelize::run_cpu(base);
    std::cerr << "zh-error: default transfer (N = " << base.transfer.directions << ")\n";
    const std::vector<float> sh = bake::transfer::run_gpu(*ctx, base, density);

    struct Setting {
        bake::BakeConfig config;
        std::string series;
        std::vector<float> lobes;
        std::vector<double> gpu;
    };
    std::vector<Setting> settings;
    for (const bake::ZhMode mode : {bake::ZhMode::paper, bake::ZhMode::refined}) {
        for (const uint32_t k : sweep_counts) {
            bake::BakeConfig c = base;
            c.zh.mode = mode;
            c.zh.candidates = k;
            settings.push_back(
                {checked_config(c), mode == bake::ZhMode::paper ? "paper" : "refined", {}, {}});
        }
    }
    for (Setting& s : settings) {
        std::cerr << "zh-error: first run " << s.series << " K=" << s.config.zh.candidates << "\n";
        s.lobes = bake::zh_fit::run_gpu(*ctx, s.config, sh);
    }
    for (uint32_t r = 0; r < options.rounds; ++r) {
        std::cerr << "zh-error: round " << r + 1 << "/" << options.rounds << "\n";
        for (Setting& s : settings) {
            bake::StageTiming t;
            bake::zh_fit::run_gpu(*ctx, s.config, sh, &t);
            s.gpu.push_back(gpu_ms(t));
        }
    }

    std::vector<TradeoffPoint> points;
    const bake::BakeConfig defaults = bake::default_config();
    for (const Setting& s : settings) {
        const std::vector<float> fitted = sh_of_lobes(s.config, s.lobes);
        TradeoffPoint p;
        p.series = s.series;
        p.label = "K=" + std::to_string(s.config.zh.candidates);
        p.time_ms = median(s.gpu);
        p.error = relative_rms(fitted, sh);
        p.is_default =
            s.config.zh.candidates == defaults.zh.candidates && s.config.zh.mode == defaults.zh.mode;
        p.extra = {{"K", std::to_string(s.config.zh.candidates)},
                   {"rel_rms_error_bands_1_up", sci(relative_rms_bands_1_up(s.config, fitted, sh))},
                   {"rounds", std::to_string(s.gpu.size())}};
        points.push_back(p);
    }

    std::ostringstream md;
    md << "Device: " << ctx->device_name() << ". Default config (" << base.volume.size[0] << "x"
       << base.volume.size[1] << "x" << base.volume.size[2] << ", " << base.transfer.bands
       << " bands); input: the default transfer (Fibonacci, N = " << base.transfer.directions
       << ", GPU), one bake. Time: the zh_fit stage's GPU timestamps, median of " << options.rounds
       << " interleaved rounds after one untimed first run. Error: relative RMS over all voxels of (the SH "
       << "of the fitted lobes, g*_l Y_lm(axis_l)) - (the input SH), relative to the input SH's RMS; "
       << "rel_rms_error_bands_1_up: the same over bands 1+ (band 0 is exact). One lobe per band cannot "
       << "represent a general band, so the error has a floor that no K removes. All K are inside the "
       << "config's range 1 .. 32768.\n\n";
    md << finish("zh-error", points, options, "gpu_ms", "rel_rms_error",
                 "GPU ms (median of " + std::to_string(options.rounds) + ")", "rel. RMS error of the fit");
    return md.str();
}

} // namespace pelt::bench
