#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace pelt::bench {

struct MeshAccuracyOptions {
    uint32_t width = 1024; // `pelt render`'s default size; --reference-size for a quick look
    uint32_t height = 768;
    uint32_t directions = 1024;                                     // the reference's environment directions
    std::vector<std::string> meshes = {"plane", "sphere", "torus"}; // built-in meshes
    bool gpu_reference = false; // the reference's light integral on the device
    std::string images; // directory for each mesh's PRT, reference and error PNGs (empty: none written)
    std::string cache;  // directory of reference renders (reference_store.h; empty: none)
    // The sphere also drawn with a transfer taken on the sphere itself (curved_transfer_bake): what a
    // curvature-aware bake could give (minutes on the CPU).
    bool curved_transfer = false;
    // The torus's reference again without the mesh's own shadow (ReferenceOptions::mesh_shadows false: its
    // light rays end where they leave the fur around them), against the reference and PRT against it: the
    // share of PRT's error that is the light the far side of the hole takes (as long as the reference).
    bool mesh_shadow = false;
    // The fibres' highlight at this strength and exponent (docs/rendering.md "Highlights"): PRT with it
    // against the reference with it (whose light is the CPU's). 0: not measured.
    float highlight = 0.0f;
    float highlight_exponent = 48.0f;
    // The direct lights' off-cap weights to compare with the default's (engine::direct_light_off_cap_weight,
    // docs/accuracy.md "Direct lights"): one PRT row each, the fur's fit rebuilt with it.
    std::vector<float> direct_weights;
    // Multiples of the mesh's default curvature (engine::default_curvature, docs/bake.md "Curvature") to
    // bake the fur with besides it: one PRT row each, on the curved meshes.
    std::vector<float> curvature_scales;
    // An experiment on the torus: PRT blended per pixel between bakes bent to these multiples of the default
    // curvature (ascending) by the pixel's own curvature (curvature_blend_rows).
    std::vector<float> curvature_blend;
    // Pairs of transfer.curvature (k0 < k1, each in [0, 1]) to bake the fur's two bends at: one PRT row each,
    // drawn with the renderer's blend by the mesh's vertex curvature (docs/rendering.md "Bends").
    std::vector<float> bend_pairs;
    // Multiples of the built-in mesh's subdivisions to draw PRT on besides the default
    // (engine::make_builtin's detail): one row each, the same camera, layout and fur, only the facets finer.
    std::vector<uint32_t> mesh_details;
    // Shell counts to draw PRT with besides the default's 16: one row each, and on the plane and the sphere
    // the shell diagnostic at that count, both against the reference (what more shells buy the slicing).
    std::vector<uint32_t> shell_counts;
    // Direct-light map sizes M (bake transfer.direct_map, docs/bake.md "Direct-light map") to bake the
    // default fur with besides its own: one PRT row each, the directional lights read through the map.
    std::vector<uint32_t> direct_maps;
    // A sampled reference (docs/accuracy.md "Sampled references"): this many of the image's 4 x 4 blocks
    // holding covered pixels, drawn at random, are the only ones lit; every figure is over their pixels, with
    // the covered PSNR's 95% range. 0: every pixel.
    uint32_t sample_blocks = 0;
};

// The three meshes (docs/accuracy.md "Three meshes"): the default fur on each built-in mesh, `pelt
// render`'s default camera, layout and lighting at the paper's 16 shells, PRT against the reference over
// the covered pixels, box-filtered, and in the skin's silhouette band; returns the markdown table (also
// printed as it goes) and writes the images.
std::string run_mesh_accuracy_case(const MeshAccuracyOptions& options);

} // namespace pelt::bench
