// What pelt's commands share: the usage text of all of them, the progress bar, the Vulkan context of
// --validate/--device and the validation report.
#include "commands.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <thread>

#include "pelt/gpu/context.h"

namespace pelt::cli {
namespace {

// Below this a bake is over before a bar would be worth reading.
constexpr double progress_delay_s = 1.0;
constexpr int progress_width = 40;
constexpr double percent = 100.0;

} // namespace

const char* const usage_text = R"(usage:
  pelt bake [CONFIG.json] [--set key=value]... [--volume DENSITY.exr] [--backend gpu|cpu]
            [--cache DIR] [--timings] [--validate] [--device NAME] -o OUT.exr
  pelt info FILE.exr|MODEL.gltf|MODEL.glb
  pelt sh MAP.hdr|MAP.exr [--bands L] [--backend gpu|cpu] [--window none|hann|lanczos]
          [--validate] [--device NAME]
  pelt render [--mesh torus|sphere|plane|FILE] [--mesh-detail K] [--fur BAKE.exr]... [--groom MAP.png]
              [--env MAP.hdr|MAP.exr]
              [--env-up X,Y,Z] [--env-forward X,Y,Z] [--light DIR,RGB]... [--window W]
              [--animation NAME|INDEX] [--time SECONDS] [--time-wrap loop|clamp]
              [--camera EX,EY,EZ[,TX,TY,TZ[,FOV]]] [--size WxH] [--shells N] [--lod PX|off] [--fur-length L]
              [--tiling U,V] [--shading prt|fill|floor|reference] [--reference-directions N]
              [--reference-backend cpu|gpu] [--reference-light-step V] [--storage float32|float16|8-bit] [--axes unit|oct16|oct8]
              [--evaluation full|band|table] [--opacity medium|coverage] [--fins on|off]
              [--parallax on|off] [--highlight S] [--highlight-exponent P] [--highlight-environment on|off]
              [--slab-march on|off] [--direct-lights on|off] [--direct-map on|off] [--bends auto|one]
              [--open-edges on|off] [--far-crossings on|off] [--frames N]
              [--no-cache] [--timings] [--validate] [--device NAME] -o OUT.png|OUT.exr
  pelt --help

bake      synthesize the fur volume (or read --volume), bake SH transfer and ZH lobes, write OUT.exr
          (multi-part OpenEXR). Without CONFIG.json: the built-in default (the paper's setup).
  --set key=value   override a config key by dotted path (e.g. transfer.bands=4, volume.size=[64,64,16],
                    hair.coats.1.count=300); the value is JSON when it parses, else a string
  --volume FILE     bake transfer and lobes for a density volume (channel 'density', one part per level);
                    its size sets volume.size
  --backend B       gpu (default: compute shaders on the Vulkan device) or cpu (the CPU twin)
  --cache DIR       reuse bakes kept in DIR (created if missing), keyed by the SHA-256 of the resolved
                    config, the volume's densities, the backend and the format: a hit copies the kept file
                    (byte for byte, no GPU work), a miss bakes and keeps the result; a damaged entry is
                    rebuilt (docs/bake.md "Bake cache")
  --timings         print {"device", "backend", "stages": {stage: {"wall_ms", "gpu_ms"}}} as JSON on stdout;
                    with --cache also "cache": "hit" or "miss" (a hit has no device and no stages)
  --validate        enable the Vulkan validation layer (with synchronization validation); any message fails
  --device NAME     pick the Vulkan device whose name contains NAME (default: $PELT_DEVICE, else the best)
  -o OUT.exr        output file (written to a temporary and renamed: a failure leaves nothing)
info      print a bake file's size, bands, config and value ranges; or a glTF model's parts, materials,
          textures, joints and animations (with their durations) and what the loader warns about
sh        project an equirectangular environment map (+z up, row 0 = zenith) to SH lighting and print
          {"bands": L, "coefficients": [[r, g, b], ...]} (index l*l + l + m) as JSON (docs/lighting.md)
  --bands L         SH bands, 1..8 (default 5)
  --backend B       gpu (default) or cpu
  --window W        de-ringing window: none (default), hann or lanczos
  --validate, --device NAME   as for bake
render    draw a mesh with shell fur, PRT-shaded, headless into OUT.png (sRGB, straight alpha) or OUT.exr
          (linear half float, premultiplied alpha); docs/rendering.md. No options: the paper's torus with
          the default fur under the built-in sky and sun at 1024x768
  --mesh M          torus (default), sphere, plane or a .gltf/.glb file (its materials colour the fur;
                    docs/characters.md)
  --mesh-detail K   a built-in mesh's subdivisions times K, 1 .. 64 (default 1): the same surface with
                    finer facets (docs/meshes.md "Built-in meshes"); a glTF model keeps its own
  --animation A     pose a glTF model by its animation A (a name or an index, as `pelt info MODEL` lists
                    them), skinned on the GPU; without it the model is drawn in its rest pose
  --time S          the animation's time in seconds (default 0)
  --time-wrap W     loop (default: a time past the end wraps into the cycle) or clamp (held at the ends)
  --groom MAP       a grooming map over the model's texture layout: red scales the fur's length, green its
                    density (one channel: both), 0 .. 1; no shells where the length is 0
                    (docs/characters.md "Grooming")
  --fur FILE        a bake file (default: bake the built-in default config on the GPU first, or reuse
                    that bake from the cache in $PELT_CACHE_DIR, else $XDG_CACHE_HOME/pelt, else
                    $HOME/.cache/pelt; docs/bake.md "Bake cache"); given twice, two bakes of one fur
                    at two transfer.curvature values, in either order: its two bends, blended per
                    fragment by the surface's curvature (docs/rendering.md "Bends")
  --no-cache        bake the default fur afresh, neither reading nor writing the cache
  --storage P       how the fur's textures hold the density and the lobe coefficients: float32, float16
                    (default) or 8-bit (scaled per band; docs/rendering.md "Fur textures and precision")
  --axes A          how they hold the lobe axes: unit (xyz in the --storage precision), oct16 (default)
                    or oct8 (octahedral, 16 or 8 bits per coordinate)
  --env MAP         an equirectangular .hdr/.exr environment (+z up, row 0 = zenith), projected to SH on
                    the GPU; replaces the built-in sky and sun
  --env-up X,Y,Z    where the map's zenith points (default 0,0,1)
  --env-forward X,Y,Z  where the map's azimuth 0 (+x) points, made orthogonal to --env-up (default 1,0,0)
  --light X,Y,Z,R,G,B  a directional light towards X,Y,Z of radiance R,G,B; repeatable; replaces the
                    built-in sun (the sky or the map stays)
  --window W        de-ringing window on the lighting: none (default), hann or lanczos
  --camera E[,T[,F]]  eye E = X,Y,Z, target T (default: the mesh's centre), vertical field of view F in
                    degrees (default 35); default: the built-in view of the mesh
  --size WxH        image size (default 1024x768)
  --shells N        shell count (default 16; 0: the skin alone); with --lod, the most drawn
  --lod PX|off      shell LOD: one shell per PX pixels of the fur's on-screen length, at least 4 and at
                    most --shells (default 1; off: always --shells) (docs/rendering.md "Shell LOD")
  --fur-length L    object-space length of the outermost shell's offset (default: 5% of the mesh's
                    bounding radius, 0.101 on the torus)
  --tiling U,V      fur tiles per unit of uv (default: whole tiles fur-length * tile / height wide in
                    the world, the baked hairs' proportions; 34,12 on the torus)
  --shading S       prt (default), fill (the shells' opacity only, unlit), floor (a constant colour over
                    the same shells, depth test and blending: the cost floor; docs/rendering.md "Floor") or
                    reference (the ground
                    truth on the CPU, slow: the fur marched as a volume with exact light transmittance to
                    the unprojected sky and lights; built-in meshes only; no --window; --shells and
                    --evaluation do not apply; docs/accuracy.md "Reference renderer")
  --reference-directions N  environment directions of --shading reference (default 1024)
  --reference-backend B     where --shading reference integrates the light: cpu (default, double
                    precision) or gpu (a compute pass, float; the view rays stay on the CPU;
                    docs/accuracy.md "The light integral on the GPU")
  --reference-light-step V  the longest chord of a light ray on the sphere and the torus, in
                    voxels per volume axis (default 1; docs/accuracy.md "Light chords")
  --evaluation E    how a fragment evaluates a lobe's band: full, band or table (default: the band
                    table for bands 2 and up)
                    (docs/rendering.md "Per-fragment cost")
  --opacity O       a shell's alpha: medium (default: the fur's medium along the view ray through the
                    shell's slab, bent as the shell is, 1 - exp(-r rho l)), coverage (the paper's
                    alpha = density) or medium-flat (medium through a flat slab)
                    (docs/rendering.md "Shell opacity")
  --fins on|off     fins at the silhouette edges over the shells (default on; docs/rendering.md "Fins")
  --parallax on|off with a medium opacity, each shell reads the fur where the view ray's light through
                    its slab comes from, not at the shell (default off; with --slab-march off only, the
                    march has its own; docs/rendering.md "Parallax")
  --slab-march on|off  with a medium opacity, each shell's opacity from the density along the view ray's
                    path through its slab and the fur read where that path's light comes from (default
                    on; replaces --parallax; docs/rendering.md "Slab march")
  --highlight S     the hair fibres' highlight at strength S (default 0: off; docs/rendering.md
                    "Highlights"): the --light list (at most 3 with it) and the sky's or map's dominant
                    light reflected along each voxel's hair direction, shadowed by the fur's transfer
  --highlight-exponent P  the highlight lobe's exponent (default 48; larger is sharper)
  --highlight-environment on|off  also reflect the rest of the lighting (the sky or the map less the
                    lights) through the lobe's zonal kernel (default off; the reference always
                    integrates all the light)
  --direct-lights on|off  shade the directional lights (the --light list, or the built-in sun) per
                    fragment through the fur's transfer refitted where a light can arrive, instead
                    of through the SH lighting (default on; docs/rendering.md "Direct lights")
  --direct-map on|off  the direct lights read the fur's direct-light map (the bake's
                    transfer.direct_map) where it has one, instead of the refitted transfer
                    (default on; docs/rendering.md "Direct-light map")
  --bends auto|one  without --fur: the default fur baked at two curvatures where the mesh's spreads,
                    blended per fragment by the surface's own (default auto), or at its mean alone
                    (one; docs/rendering.md "Bends")
  --open-edges on|off  the direct lights enter the fur through the mesh's open boundary, where the
                    fur's side is (default on; a closed mesh has none; docs/rendering.md "Open edges")
  --far-crossings on|off  the shells' back faces drawn too, each the view ray's way out of its slab
                    where it passes through the fur without meeting the skin (default off, medium
                    opacity only; docs/rendering.md "Far crossings")
  --frames N        with --timings, the frames timed after the first (default 5)
  --timings         print {"device", "frame_ms", "passes": {"skin": {"gpu_ms", "counts"}, "shells": {...}},
                    "frames", "first_frame_ms", "size", "shells" (drawn), "max_shells", "lod", "shading",
                    "evaluation", "opacity", "fins", "fins_drawn", "parallax", "slab_march", "highlight",
                    "highlight_exponent", "highlight_lights", "highlight_environment", "direct_lights",
                    "direct_map", "open_edges", "far_crossings", "storage", "axes", "fur_bends" (each bend's transfer.curvature), "fur_bytes"} as JSON on
                    stdout: medians over the timed frames (frame_ms: submit to completion, no read-back);
                    counts: {"triangles_in", "triangles_set_up", "vertex_shader_runs",
                    "fragment_shader_invocations" (as the device counts them),
                    "samples_written"} of one more frame (null where the device has no pipeline
                    statistics); without --fur also "cache": "hit" or "miss" when the bake cache was used
  --validate, --device NAME   as for bake
)";

ProgressBar::ProgressBar() : enabled_(isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() {
    finish();
}

void ProgressBar::update(const char* stage, double fraction) {
    if (!enabled_) {
        return;
    }
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (elapsed < progress_delay_s) {
        return;
    }
    const int filled = int(fraction * progress_width + 0.5);
    std::fprintf(stderr, "\r[%s%s] %3d%% %-10s %6.1fs", std::string(size_t(filled), '#').c_str(),
                 std::string(size_t(progress_width - filled), '.').c_str(), int(fraction * percent + 0.5),
                 stage, elapsed);
    std::fflush(stderr);
    shown_ = true;
}

void ProgressBar::finish() {
    if (shown_) {
        std::fprintf(stderr, "\n");
        shown_ = false;
    }
}

std::unique_ptr<gpu::Context> create_context(bool validate, const std::string& device) {
    gpu::ContextOptions options;
    options.validation = validate;
    options.synchronization_validation = validate;
    options.device_filter = device;
    return gpu::Context::create(options);
}

int report_validation(const gpu::Context* ctx) {
    if (!ctx || !ctx->validation_enabled()) {
        return samples::exit_success;
    }
    const auto messages = ctx->validation_messages();
    for (const auto& m : messages) {
        std::cerr << "pelt: " << m << "\n";
    }
    return messages.empty() ? samples::exit_success : samples::exit_validation;
}

std::string cpu_device_name() {
    return "cpu (" + std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " threads)";
}

} // namespace pelt::cli
