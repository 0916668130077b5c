// pelt-bench's three-mesh accuracy case (docs/accuracy.md "Three meshes"): for the plane, the sphere and
// the torus, the default fur in `pelt render`'s default scene drawn by the shell renderer (PRT, 16 shells,
// medium opacity, 5 bands) and by the reference renderer (its light integral on the CPU or the device),
// compared per covered pixel, after a 4 x 4 box filter, and in the band along the skin's silhouette.
#include "mesh_accuracy_case.h"
#include "bench_util.h"
#include "reference_store.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"

namespace pelt::bench {

namespace {

std::string number(double v, int digits) {
    return fixed(v, digits, "identical");
}

// The error image's scale, as the plane's accuracy case: |difference| of the 8-bit sRGB values times this.
constexpr float error_scale = 4.0f;

// One row of the table: `image` (RGBA16F) against `truth`, with the time `ms` that made `truth` (0: none,
// or from the cache).
std::string table_row(const std::string& mesh, const std::string& image_name, const std::string& against,
                      const std::vector<std::byte>& image, const engine::ReferenceImage& truth, double ms) {
    const engine::ImageComparison c = engine::compare_with_reference(image, truth);
    std::ostringstream row;
    row << "| " << mesh << " | " << image_name << " | " << against << " | " << c.covered_pixels << " | "
        << number(c.psnr_srgb8_covered, 2) << " | " << number(c.psnr_linear_covered, 2) << " | "
        << number(box_psnr(image, truth, 4), 2) << " | " << c.silhouette_pixels << " | "
        << number(c.psnr_srgb8_silhouette, 2) << " | " << number(c.psnr_linear_silhouette, 2) << " | "
        << number(c.psnr_srgb8, 2) << " | " << number(c.max_abs_srgb8, 0) << " | " << number(c.mean_linear, 4)
        << " / " << number(c.mean_linear_reference, 4) << " | " << (ms > 0.0 ? number(ms / 1000.0, 1) : "-")
        << " | " << (ms > 0.0 && c.covered_pixels > 0 ? number(ms / double(c.covered_pixels), 2) : "-")
        << " |\n";
    std::cout << row.str() << std::flush;
    return row.str();
}

// One mesh: its reference and (plane, sphere) shell diagnostic, cached; its PRT image; their comparisons
// as table rows; the images.
std::string measure_mesh(const gpu::Context& ctx, const MeshAccuracyOptions& options, const std::string& name,
                         const bake::BakeResult& bake, const engine::FurAsset& fur) {
    const uint32_t w = options.width;
    const uint32_t h = options.height;
    const engine::Mesh mesh = engine::make_builtin(name);
    const engine::MeshGpu mesh_gpu(ctx, mesh);
    const engine::FurLayout layout =
        engine::default_fur_layout(mesh, bake.config.volume.tile, bake.config.volume.height);
    const engine::Camera camera = engine::default_camera(mesh_gpu.bounds_min(), mesh_gpu.bounds_max());
    const glm::mat4 view_projection =
        engine::view_projection(camera, float(w) / float(h), mesh_gpu.bounds_min(), mesh_gpu.bounds_max());
    const glm::vec4 background(0.02f, 0.02f, 0.025f, 1.0f);

    const engine::ReferenceScene scene = default_reference_scene(name, view_projection, layout, background);
    engine::ReferenceOptions reference_options;
    reference_options.directions = options.directions;
    const gpu::Context* light_device = options.gpu_reference ? &ctx : nullptr;
    double reference_ms = 0.0;
    const engine::ReferenceImage reference =
        cached_reference(options.cache, name + " reference", scene, bake, w, h, reference_options,
                         &reference_ms, light_device);

    constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
    engine::ShellRenderer renderer(ctx, color_format, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx, w, h, color_format);
    engine::Frame frame;
    frame.view_projection = view_projection;
    frame.lighting = engine::default_lighting(fur.bands());
    frame.fur_length = layout.fur_length;
    frame.tiling = layout.tiling;
    const std::vector<std::byte> prt =
        engine::render_to_image(ctx, renderer, target, mesh_gpu, fur, frame, background);
    const std::string prt_name = "PRT default";
    std::string rows = table_row(name, prt_name, "reference", prt, reference, reference_ms);
    if (name != "torus") {
        // PRT's 16 shells, medium opacity and sample heights lit exactly (the shell diagnostic, plane and
        // sphere only): against the reference it is the slicing's error, PRT against it the SH lighting's.
        engine::ReferenceOptions diagnostic_options = reference_options;
        diagnostic_options.shells = frame.shells;
        diagnostic_options.shell_opacity = engine::ReferenceOptions::ShellOpacity::medium;
        double diagnostic_ms = 0.0;
        const engine::ReferenceImage diagnostic =
            cached_reference(options.cache, name + " shell diagnostic", scene, bake, w, h, diagnostic_options,
                             &diagnostic_ms, light_device);
        rows += table_row(name, "shell diagnostic", "reference", engine::to_rgba16f(diagnostic), reference,
                          diagnostic_ms);
        rows += table_row(name, prt_name, "shell diagnostic", prt, diagnostic, 0.0);
    }

    if (!options.images.empty()) {
        const std::filesystem::path dir(options.images);
        const std::string stem = "accuracy-meshes-" + name;
        engine::write_png(dir / (stem + "-prt.png"), w, h, engine::encode_srgb8(prt, w, h));
        engine::write_png(dir / (stem + "-reference.png"), w, h,
                          engine::encode_srgb8(engine::to_rgba16f(reference), w, h));
        engine::write_png(dir / (stem + "-error.png"), w, h,
                          engine::error_image(prt, reference, error_scale));
    }
    return rows;
}

} // namespace

std::string run_mesh_accuracy_case(const MeshAccuracyOptions& options) {
    const auto ctx = gpu::Context::create();
    bake::BakeOptions bake_options;
    bake_options.context = ctx.get();
    const bake::BakeResult bake = bake::bake(bake::default_config(), bake_options);
    const engine::FurAsset fur(*ctx, bake);
    std::ostringstream md;
    md << "PRT (`pelt render`'s default: 16 shells, medium opacity, " << fur.bands()
       << " bands) against the reference (" << options.directions << " directions, bilinear density; light "
       << (options.gpu_reference
               ? "integrated on " + ctx->device_name()
               : "integrated on the CPU, " +
                     std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " threads")
       << "), default fur, camera, layout, sun and sky, " << options.width << "x" << options.height
       << "; PRT on " << ctx->device_name() << ". Silhouette band: the covered pixels within "
       << engine::silhouette_radius << " pixels of the skin's silhouette.\n\n";
    md << "| mesh | image | against | covered px | PSNR sRGB8 covered dB | PSNR linear covered dB | PSNR "
          "sRGB8 "
          "covered, 4x4 box dB | silhouette px | PSNR sRGB8 silhouette dB | PSNR linear silhouette dB | PSNR "
          "sRGB8 whole dB | max abs sRGB8 (1/255) | mean linear covered, image / against | against s | "
          "against "
          "ms per covered px |\n";
    md << "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    std::cout << md.str() << std::flush;
    for (const std::string& name : options.meshes) {
        md << measure_mesh(*ctx, options, name, bake, fur);
    }
    return md.str();
}

} // namespace pelt::bench
