#pragma once

// A cache of reference renders for pelt-bench (docs/accuracy.md): the reference renderer takes tens of
// minutes per image on a small CPU, and every accuracy case compares many PRT renders against the same
// one. An entry is DIR/reference-<key>.exr, float RGBA plus a "covered" channel (1 where the reference's
// ray met the fur region or the skin), a "skin" one (1 where it ended on the skin) and, for a sampled
// reference, a "traced" one (1 where it was lit: ReferenceOptions::traced), keyed on a SHA-256 of
// everything the image depends on.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "pelt/bake/bake_result.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/reference.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::bench {

// The key of a reference render: the scene, the options that change the image (not `progress`), the
// bake's inputs to the reference (volume size and extent, extinction, skin mode, density; its SH or lobes
// and bands only under a baked light medium, which reads them), and the image size.
std::string reference_key(const engine::ReferenceScene& scene, const engine::ReferenceOptions& options,
                          const bake::BakeResult& bake, uint32_t width, uint32_t height);

// Writes `image` to `path` (temporary file, renamed into place). Throws pelt::Error naming the file.
void write_reference_image(const std::filesystem::path& path, const engine::ReferenceImage& image);
// Reads what write_reference_image wrote; std::nullopt when the file does not exist. Throws pelt::Error
// naming the file when it exists but is not such an image.
std::optional<engine::ReferenceImage> read_reference_image(const std::filesystem::path& path);

// PSNR in 8-bit sRGB after averaging both images' linear radiance over `block` x `block` pixel blocks,
// over the blocks whose pixels `truth` covers entirely: the agreement of what survives a box filter (the
// mean over a few voxels), without the per-pixel sampling noise of the fur's fine structure. `rgba16f` is
// an image of truth's size (render_to_image's RGBA16F texels).
double box_psnr(const std::vector<std::byte>& rgba16f, const engine::ReferenceImage& truth, uint32_t block);

// Of a sampled reference (ReferenceImage::traced, lit in whole blocks of `block` x `block` pixels drawn at
// random from those holding covered pixels: sample_blocks), the 95% range of the covered pixels' 8-bit
// PSNR: compare_with_reference's estimate of their mean squared error (post-stratified by the silhouette
// band) +- 1.96 standard errors over the blocks drawn (by linearisation, with the finite-population
// correction for the blocks of truth's that hold covered pixels), as [low, high] dB; high is infinite
// where the range reaches 0. std::nullopt for a reference lit everywhere or fewer than two blocks drawn.
struct PsnrRange {
    double low = 0.0;
    double high = 0.0;
};
std::optional<PsnrRange> sampled_psnr_range(const std::vector<std::byte>& rgba16f,
                                            const engine::ReferenceImage& truth, uint32_t block);

// The pixels a sampled reference lights (ReferenceOptions::traced, docs/accuracy.md "Sampled references"):
// of the image's `block` x `block` blocks (from the top left, those at the right and bottom edges
// partial), `count` drawn uniformly without replacement from those holding a covered pixel of `coverage`
// (a reference image, lit or not), every pixel of each; a fixed seed, so the same coverage draws the same
// blocks. `population` receives how many blocks hold a covered pixel.
std::vector<uint8_t> sample_blocks(const engine::ReferenceImage& coverage, uint32_t block, uint32_t count,
                                   size_t* population);

// The reference's scene for built-in mesh `mesh_name` as `pelt render` draws it by default: its camera's
// view_projection, its fur layout, the shell renderer's albedo, the built-in sun and sky, `background`.
engine::ReferenceScene default_reference_scene(const std::string& mesh_name, const glm::mat4& view_projection,
                                               const engine::FurLayout& layout, glm::vec4 background);

// render_reference(scene, bake, width, height, options) (with `gpu`: render_reference_gpu on it), or the
// entry of `cache_dir` with its key (empty cache_dir: no cache). A render is stored there. `name` labels
// the progress and cache messages (stderr).
engine::ReferenceImage cached_reference(const std::filesystem::path& cache_dir, const std::string& name,
                                        const engine::ReferenceScene& scene, const bake::BakeResult& bake,
                                        uint32_t width, uint32_t height, engine::ReferenceOptions options,
                                        double* render_ms = nullptr, const gpu::Context* gpu = nullptr);

} // namespace pelt::bench
