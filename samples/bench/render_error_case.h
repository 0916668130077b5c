#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <glm/vec3.hpp>

namespace pelt::bench {

struct RenderErrorOptions {
    uint32_t width = 512; // the images (PRT and the reference) on the default plane
    uint32_t height = 384;
    uint32_t rounds = 7;           // timed frames per setting, interleaved round by round
    uint32_t directions = 1024;    // the reference's environment directions
    std::filesystem::path cache;   // reference renders (reference_store.h); empty: rendered every run
    std::filesystem::path csv_dir; // where <case>.csv goes; empty: no CSV
    // The sun's direction (towards it) instead of the built-in one, for PRT and the reference alike (the
    // built-in sky stays); CSVs then go to <case>-sun.csv.
    std::optional<glm::vec3> sun;
};

// The render-side sweeps of docs/accuracy.md "Run time against error", each PRT on the default plane
// (pelt render's camera, layout and lighting) against the reference renderer (the same image as the
// `reference` case, shared through the cache):
//   render-bands       SH bands 1 .. 8 of the fur (one bake each): frame GPU time vs image error;
//   render-shells      4 .. 64 shells, medium and coverage opacity: frame GPU time vs image error;
//   render-storage     float32 / float16 textures x unit-vector / 16-bit / 8-bit octahedral axes: bytes
//                      vs image error, and each one's largest difference from the float32 image;
//   render-evaluation  the per-fragment strategies (full basis, band, band table from each band): frame
//                      GPU time vs image error;
//   render-lod         automatic shell counts (shell LOD) against the full count as the plane recedes.
// Image error: the RMS difference of the 8-bit sRGB values over the pixels the reference covers (1/255),
// PSNR alongside. Returns the markdown; prints progress to stderr.
std::string run_render_error_case(const std::string& name, const RenderErrorOptions& options);

bool is_render_error_case(const std::string& name);

} // namespace pelt::bench
