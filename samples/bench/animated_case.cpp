// pelt-bench's animated case (docs/characters.md "Measured"): what skinning a character on the GPU costs
// per frame next to the passes it feeds, for glTF models given with --model.
#include "animated_case.h"
#include "bench_util.h"

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/model.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/context.h"
#include "pelt/gpu/timestamps.h"

namespace pelt::bench {

namespace {

constexpr VkFormat color_format = VK_FORMAT_R16G16B16A16_SFLOAT;
constexpr VkFormat depth_format = VK_FORMAT_D32_SFLOAT;

double ms_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

struct Timings {
    std::vector<double> skinning_ms; // GPU timestamps of the dispatch
    std::vector<double> skin_ms;
    std::vector<double> shells_ms;
    std::vector<double> frame_ms;         // wall: skinning submission + frame submission
    std::vector<double> static_frame_ms;  // wall: the rest pose, no skinning
    std::vector<double> skinning_wall_ms; // wall: the skinning's submission alone
    std::vector<double> empty_wall_ms;    // wall: an empty submission, the floor of any submission
};

// One table row per model: the first animation at `rounds` times spread over its cycle, each frame
// skinned then drawn, interleaved with the same frame of the rest pose unskinned.
std::string model_row(const gpu::Context& ctx, const std::string& path, const engine::FurAsset& fur,
                      const AnimatedCaseOptions& o) {
    const engine::Model model = engine::load_model(path);
    if (!model.animated()) {
        throw Error("--case animated: '" + path + "' has no animation");
    }
    const std::vector<glm::mat4> rest_palette = engine::joint_palette(model, engine::rest_pose(model));
    const engine::Mesh rest = engine::skin_cpu(model.mesh, rest_palette);
    engine::MeshGpu skinned(ctx, model.mesh, rest_palette);
    const engine::MeshGpu still(ctx, rest);
    engine::Skinner skinner(ctx);
    engine::ShellRenderer renderer(ctx, color_format, depth_format);
    engine::OffscreenTarget target(ctx, o.width, o.height, color_format);
    gpu::GpuTimer skinning_timer(ctx), skin_timer(ctx), shells_timer(ctx);
    const engine::PassTimers timers{&skin_timer, &shells_timer};

    engine::Frame frame;
    frame.albedo = engine::albedo_for(rest);
    frame.lighting = engine::default_lighting(fur.bands());
    frame.shells = o.shells;
    const engine::FurLayout layout = engine::default_fur_layout(rest, fur.tile(), fur.height());
    frame.fur_length = layout.fur_length;
    frame.tiling = layout.tiling;
    frame.view_projection =
        engine::view_projection(engine::default_camera(still.bounds_min(), still.bounds_max()),
                                float(o.width) / float(o.height), still.bounds_min(), still.bounds_max());
    const engine::Animation& a = model.animations[0];
    const glm::vec4 background(0.0f);
    Timings t;
    // Warm-up: pipelines built, shaders compiled.
    ctx.submit_and_wait(
        [&](VkCommandBuffer cmd) { skinner.record(cmd, skinned, rest_palette, &skinning_timer); });
    engine::render_offscreen(ctx, renderer, target, skinned, fur, frame, background, timers);
    engine::render_offscreen(ctx, renderer, target, still, fur, frame, background, timers);
    for (uint32_t round = 0; round < o.rounds; ++round) {
        engine::Pose pose = engine::rest_pose(model);
        engine::apply_animation(a, a.start + a.duration() * float(round) / float(o.rounds),
                                engine::TimeWrap::loop, pose);
        const std::vector<glm::mat4> palette = engine::joint_palette(model, pose);
        auto start = std::chrono::steady_clock::now();
        ctx.submit_and_wait(
            [&](VkCommandBuffer cmd) { skinner.record(cmd, skinned, palette, &skinning_timer); });
        t.skinning_wall_ms.push_back(ms_since(start));
        engine::render_offscreen(ctx, renderer, target, skinned, fur, frame, background, timers);
        t.frame_ms.push_back(ms_since(start));
        start = std::chrono::steady_clock::now();
        ctx.submit_and_wait([](VkCommandBuffer) {});
        t.empty_wall_ms.push_back(ms_since(start));
        t.skinning_ms.push_back(skinning_timer.last_ms());
        t.skin_ms.push_back(skin_timer.last_ms());
        t.shells_ms.push_back(shells_timer.last_ms());
        start = std::chrono::steady_clock::now();
        engine::render_offscreen(ctx, renderer, target, still, fur, frame, background, timers);
        t.static_frame_ms.push_back(ms_since(start));
    }
    const double skinning = median(t.skinning_ms);
    const double shells = median(t.shells_ms);
    std::ostringstream row;
    const double skinning_wall = median(t.skinning_wall_ms);
    const double floor = median(t.empty_wall_ms);
    row << "| " << std::filesystem::path(path).filename().string() << " '" << a.name << "' | "
        << model.mesh.positions.size() << " | " << model.joints.size() << " | " << fixed(1000.0 * skinning, 1)
        << " | " << fixed(skinning_wall, 3) << " | " << fixed(floor, 3) << " | "
        << fixed(skinning_wall / floor, 2) << "x | " << fixed(median(t.skin_ms), 2) << " | "
        << fixed(shells, 2) << " | " << fixed(100.0 * (skinning_wall - floor) / shells, 2) << "% | "
        << fixed(median(t.frame_ms), 1) << " | " << fixed(median(t.static_frame_ms), 1) << " | "
        << fixed(median(t.frame_ms) / median(t.static_frame_ms), 2) << "x |\n";
    return row.str();
}

} // namespace

std::string run_animated_case(const AnimatedCaseOptions& o) {
    if (o.models.empty()) {
        throw Error("--case animated needs at least one --model FILE.gltf|FILE.glb with an animation");
    }
    gpu::ContextOptions context_options;
    context_options.application_name = "pelt-bench";
    const std::unique_ptr<gpu::Context> ctx = gpu::Context::create(context_options);
    bake::BakeOptions bake_options;
    bake_options.context = ctx.get();
    const engine::FurAsset fur(*ctx, bake::bake(bake::default_config(), bake_options));
    std::ostringstream md;
    md << "Device: " << ctx->device_name() << ". Each model's first animation at " << o.rounds
       << " times across its cycle, default fur, " << o.shells << " shells, " << o.width << "x" << o.height
       << ", default camera on the rest pose; medians. Skinning: GPU timestamps of the dispatch; skin and "
          "shells: of the passes; skinning wall: its submission alone, submit to completion, against the "
          "floor, "
          "an empty submission's; (skinning wall - floor) / shells: what the pass adds per frame against the "
          "shell pass; frame: wall time of the skinning's and the frame's submissions; static frame: the "
          "same "
          "frame of the rest pose with no skinning pass.\n\n";
    md << "| model, animation | vertices | joints | skinning GPU us | skinning wall ms | empty submit ms | "
          "skinning / floor | skin pass ms | shell pass ms | (skinning - floor) / shells | frame ms | "
          "static frame ms | frame / static |\n";
    md << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const std::string& model : o.models) {
        md << model_row(*ctx, model, fur, o);
    }
    return md.str();
}

} // namespace pelt::bench
