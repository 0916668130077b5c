#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace pelt::bench {

struct BakeTradeoffOptions {
    uint32_t rounds = 7;           // timed runs per setting (interleaved), after one untimed first run
    std::filesystem::path csv_dir; // where <case>.csv goes; empty: no CSV is written
};

// transfer-error: the default fur's SH transfer for N in 16 .. 4096 directions, Fibonacci and random,
// GPU time against the relative RMS error of the SH against a converged bake (Fibonacci, N = 16384).
// Prints progress to stderr; returns the markdown (convergence, table, default-on-front line).
std::string run_transfer_error_case(const BakeTradeoffOptions& options);

// zh-error: the ZH fit of the default SH for K in 16 .. 4096 candidates, paper and refined mode, GPU
// time against the relative RMS of (SH of the fitted lobes - input SH). Returns the markdown.
std::string run_zh_error_case(const BakeTradeoffOptions& options);

} // namespace pelt::bench
