// pelt-bench's accuracy case (docs/accuracy.md "PRT against the reference"): the default fur on the plane,
// `pelt render`'s default camera, layout and lighting, drawn by the shell renderer (PRT) in its default
// form and in variants that each relax one of its approximations (more shells, more SH bands), and once by
// the reference renderer on the CPU; every PRT image is compared with the reference.
#include "reference_case.h"
#include "bench_util.h"
#include "reference_store.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <glm/gtc/packing.hpp>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"

namespace pelt::bench {

namespace {

std::string fixed_or_identical(double v, int digits) {
    return fixed(v, digits, "identical");
}

double ms_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The error image's scale: |difference| of the 8-bit sRGB values times this (docs/accuracy.md).
constexpr float error_scale = 4.0f;

// The CPU renders every PRT image is compared with, and how long the first two took.
struct References {
    engine::ReferenceImage reference;
    engine::ReferenceImage diagnostic;        // PRT's 16 shells, alphas and sample heights, lit exactly
    engine::ReferenceImage diagnostic_medium; // the same with medium opacity
    double reference_ms = 0.0;
    double diagnostic_ms = 0.0;
};

References render_references(const ReferenceCaseOptions& options, const engine::ReferenceScene& scene,
                             const bake::BakeResult& bake5) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    References r;
    engine::ReferenceOptions reference_options;
    reference_options.directions = options.directions;
    r.reference =
        cached_reference(options.cache, "reference", scene, bake5, w, h, reference_options, &r.reference_ms);
    // The shell diagnostic: PRT's 16 shells, alphas and sample heights, lit exactly.
    engine::ReferenceOptions diagnostic_options = reference_options;
    diagnostic_options.shells = 16;
    r.diagnostic = cached_reference(options.cache, "shell diagnostic", scene, bake5, w, h, diagnostic_options,
                                    &r.diagnostic_ms);
    diagnostic_options.shell_opacity = engine::ReferenceOptions::ShellOpacity::medium;
    r.diagnostic_medium = cached_reference(options.cache, "shell diagnostic (medium opacity)", scene, bake5,
                                           w, h, diagnostic_options);
    return r;
}

struct Variant {
    std::string name;
    const engine::FurAsset* fur;
    uint32_t shells;
    engine::ShellOpacity opacity = engine::ShellOpacity::medium;
};

// The PRT variants: `pelt render`'s default first, then each relaxing one approximation; variants 0, 3
// and 6 are also compared with the diagnostics.
std::vector<Variant> prt_variants(const engine::FurAsset& fur5, const engine::FurAsset& fur8) {
    return {
        {"PRT, `pelt render` default (5 bands, 16 shells, medium opacity)", &fur5, 16},
        {"PRT, 5 bands, 32 shells", &fur5, 32},
        {"PRT, 5 bands, 64 shells", &fur5, 64},
        {"PRT, 8 bands, 16 shells", &fur8, 16},
        {"PRT, 8 bands, 64 shells", &fur8, 64},
        {"PRT, skin only (0 shells)", &fur5, 0},
        {"PRT, coverage opacity (the paper's), 16 shells", &fur5, 16, engine::ShellOpacity::coverage},
        {"PRT, coverage opacity, 32 shells", &fur5, 32, engine::ShellOpacity::coverage},
    };
}

// The report's preamble (the scene, the renderers and the reference's timings) and its table's header.
std::string report_head(const gpu::Context& ctx, const ReferenceCaseOptions& options,
                        const bake::BakeConfig& config, const engine::FurLayout& layout, const References& r,
                        const std::vector<std::byte>& reference16) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    std::ostringstream md;
    size_t covered = 0;
    for (const uint8_t c : r.reference.covered) {
        covered += c;
    }
    md << "Scene: plane, default fur (" << config.volume.size[0] << "x" << config.volume.size[1] << "x"
       << config.volume.size[2] << "), fur length " << fixed_or_identical(layout.fur_length, 4) << ", tiling "
       << fixed_or_identical(layout.tiling.x, 0) << "x" << fixed_or_identical(layout.tiling.y, 0)
       << ", default camera, built-in sun and sky, " << w << "x" << h << ". PRT on " << ctx.device_name()
       << "; reference on the CPU (" << std::max(1u, std::thread::hardware_concurrency()) << " threads, "
       << options.directions
       << " directions, bilinear density): " << fixed_or_identical(r.reference_ms / 1000.0, 1)
       << " s; shell diagnostic (16 shells): " << fixed_or_identical(r.diagnostic_ms / 1000.0, 1)
       << " s. Covered pixels (the reference's rays meeting the fur or the skin): " << covered << " of "
       << size_t(w) * h << ". Mean linear radiance of the covered pixels: reference "
       << fixed_or_identical(engine::compare_with_reference(reference16, r.reference).mean_linear_reference,
                             4)
       << ".\n\n";
    md << "| image | against | PSNR sRGB8 covered dB | PSNR sRGB8 whole dB | PSNR linear covered dB | "
          "PSNR linear whole dB | PSNR sRGB8 covered, 4x4 box dB | max abs sRGB8 (1/255) | mean linear "
          "covered | frame ms |\n";
    md << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    return md.str();
}

// One row of the table: `image` compared with `truth`; printed at once and added to `md`.
void add_row(std::ostringstream& md, const std::string& name, const std::string& against,
             const std::vector<std::byte>& image, const engine::ReferenceImage& truth, double frame_ms) {
    const engine::ImageComparison c = engine::compare_with_reference(image, truth);
    std::ostringstream line;
    line << "| " << name << " | " << against << " | " << fixed_or_identical(c.psnr_srgb8_covered, 2) << " | "
         << fixed_or_identical(c.psnr_srgb8, 2) << " | " << fixed_or_identical(c.psnr_linear_covered, 2)
         << " | " << fixed_or_identical(c.psnr_linear, 2) << " | "
         << fixed_or_identical(box_psnr(image, truth, 4), 2) << " | "
         << fixed_or_identical(c.max_abs_srgb8, 0) << " | " << fixed_or_identical(c.mean_linear, 4) << " | "
         << (frame_ms > 0.0 ? fixed_or_identical(frame_ms, 1) : "-") << " |\n";
    std::cout << line.str() << std::flush;
    md << line.str();
}

// What every PRT frame draws with: the renderer, its target, the plane and its camera and layout.
struct PlaneDrawing {
    const gpu::Context& ctx;
    engine::ShellRenderer& renderer;
    engine::OffscreenTarget& target;
    const engine::MeshGpu& mesh;
    const glm::mat4& view_projection;
    const engine::FurLayout& layout;
    glm::vec4 background;
};

// The images of variants 0, 3 and 6, which are also compared with the diagnostics.
struct PrtImages {
    std::vector<std::byte> prt_default;
    std::vector<std::byte> prt_8_bands;
    std::vector<std::byte> prt_coverage;
};

// Draws every variant (timing its second frame) and adds its row against the reference.
PrtImages draw_variants(const PlaneDrawing& d, const std::vector<Variant>& variants,
                        const engine::ReferenceImage& reference, std::ostringstream& md) {
    PrtImages images;
    for (const Variant& v : variants) {
        engine::Frame frame;
        frame.view_projection = d.view_projection;
        frame.lighting = engine::default_lighting(v.fur->bands());
        frame.shells = v.shells;
        frame.opacity = v.opacity;
        frame.fur_length = d.layout.fur_length;
        frame.tiling = d.layout.tiling;
        // The first frame builds the pipelines (lavapipe compiles at the first draw); time the second.
        engine::render_offscreen(d.ctx, d.renderer, d.target, d.mesh, *v.fur, frame, d.background);
        const auto start = std::chrono::steady_clock::now();
        const std::vector<std::byte> texels =
            engine::render_to_image(d.ctx, d.renderer, d.target, d.mesh, *v.fur, frame, d.background);
        add_row(md, v.name, "reference", texels, reference, ms_since(start));
        if (&v == &variants[0]) {
            images.prt_default = texels;
        } else if (&v == &variants[3]) {
            images.prt_8_bands = texels;
        } else if (&v == &variants[6]) {
            images.prt_coverage = texels;
        }
    }
    return images;
}

// The PRT, reference and error PNGs in options.images (none when it is empty).
void write_images(const ReferenceCaseOptions& options, const std::vector<std::byte>& prt_default,
                  const std::vector<std::byte>& reference16, const engine::ReferenceImage& reference) {
    if (options.images.empty()) {
        return;
    }
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    const std::filesystem::path dir(options.images);
    engine::write_png(dir / "accuracy-plane-prt.png", w, h, engine::encode_srgb8(prt_default, w, h));
    engine::write_png(dir / "accuracy-plane-reference.png", w, h, engine::encode_srgb8(reference16, w, h));
    engine::write_png(dir / "accuracy-plane-error.png", w, h,
                      engine::error_image(prt_default, reference, error_scale));
}

} // namespace

std::string run_reference_case(const ReferenceCaseOptions& options) {
    const auto ctx = gpu::Context::create();
    const uint32_t w = options.width;
    const uint32_t h = options.height;

    // The default fur (5 bands) and the same fur with 8 SH bands (the bake's maximum): the voxels, hence
    // the density the reference sees, are the same.
    bake::BakeOptions bake_options;
    bake_options.context = ctx.get();
    const bake::BakeConfig config = bake::default_config();
    const bake::BakeResult bake5 = bake::bake(config, bake_options);
    bake::BakeConfig config8 = config;
    config8.transfer.bands = 8;
    const bake::BakeResult bake8 = bake::bake(config8, bake_options);

    const engine::Mesh plane = engine::make_builtin("plane");
    const engine::MeshGpu mesh(*ctx, plane);
    const engine::FurLayout layout =
        engine::default_fur_layout(plane, config.volume.tile, config.volume.height);
    const engine::Camera camera = engine::default_camera(mesh.bounds_min(), mesh.bounds_max());
    const glm::mat4 view_projection =
        engine::view_projection(camera, float(w) / float(h), mesh.bounds_min(), mesh.bounds_max());
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);

    // The reference first: it takes minutes.
    const References r = render_references(
        options, default_reference_scene("plane", view_projection, layout, background), bake5);
    const std::vector<std::byte> reference16 = engine::to_rgba16f(r.reference);
    const std::vector<std::byte> diagnostic16 = engine::to_rgba16f(r.diagnostic);

    constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
    engine::ShellRenderer renderer(*ctx, color_format, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(*ctx, w, h, color_format);
    const engine::FurAsset fur5(*ctx, bake5);
    const engine::FurAsset fur8(*ctx, bake8);
    const std::vector<Variant> variants = prt_variants(fur5, fur8);

    std::ostringstream md;
    md << report_head(*ctx, options, config, layout, r, reference16);
    std::cout << md.str() << std::flush;
    const PrtImages prt = draw_variants({*ctx, renderer, target, mesh, view_projection, layout, background},
                                        variants, r.reference, md);
    // The diagnostics light PRT's shells exactly: against them only PRT's SH lighting differs.
    add_row(md, "shell diagnostic (16 shells, exact light), coverage opacity", "reference", diagnostic16,
            r.reference, r.diagnostic_ms);
    add_row(md, "shell diagnostic, medium opacity", "reference", engine::to_rgba16f(r.diagnostic_medium),
            r.reference, 0.0);
    add_row(md, variants[0].name, "diagnostic, medium opacity", prt.prt_default, r.diagnostic_medium, 0.0);
    add_row(md, variants[3].name, "diagnostic, medium opacity", prt.prt_8_bands, r.diagnostic_medium, 0.0);
    add_row(md, variants[6].name, "diagnostic, coverage opacity", prt.prt_coverage, r.diagnostic, 0.0);
    write_images(options, prt.prt_default, reference16, r.reference);
    return md.str();
}

} // namespace pelt::bench
