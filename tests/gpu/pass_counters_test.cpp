// gpu::PassCounters around the shell renderer's passes (docs/rendering.md "Counting the work"): the
// triangle counts are exact (mesh triangles x instances), samples written equal the pixels the image
// shows covered, and what the density discards shows as fragments shaded but not written.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "pelt/engine/fur_asset.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/pass_counters.h"
#include "support/render_bench.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kWidth = 96;
constexpr uint32_t kHeight = 72;
constexpr uint32_t kBands = 2;

// Density 1 on texel columns 0..3 of 8, 0 on 4..7: the bilinear density is 0 over the 3 texels between
// the centres of columns 4 and 7, so 3/8 of the shell fragments are discarded.
bake::BakeResult striped_bake() {
    return filled_bake({8, 8, 4}, kBands, [](uint32_t i, uint32_t, uint32_t, float& density, float* lobe) {
        density = i < 4 ? 1.0f : 0.0f;
        lobe[0] = 1.0f;
        lobe[1] = 0.5f;
        lobe[4] = 1.0f;
    });
}

size_t covered_pixels(const std::vector<std::byte>& rgba) {
    size_t n = 0;
    for (size_t i = 3; i < rgba.size(); i += 4) {
        n += rgba[i] != std::byte{0} ? 1 : 0;
    }
    return n;
}

class PassCountersTest : public VulkanTest {};

TEST_F(PassCountersTest, CountTheSkinAndTheShells) {
    gpu::PassCounters skin_counts(ctx());
    gpu::PassCounters shell_counts(ctx());
    if (!skin_counts.supported()) {
        GTEST_SKIP() << ctx().device_name() << " has no pipeline statistics queries";
    }
    const engine::Mesh mesh = engine::make_plane(1.0f, 4);
    const engine::MeshGpu gpu_mesh(ctx(), mesh);
    const engine::FurAsset fur(ctx(), striped_bake());
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R8G8B8A8_UNORM);
    engine::Frame frame = orbit_frame(gpu_mesh, kWidth, kHeight, kBands, 0.1f, {2.0f, 2.0f});
    frame.shells = 6;
    engine::PassTimers counted;
    counted.skin_counts = &skin_counts;
    counted.shell_counts = &shell_counts;
    const size_t triangles = mesh.indices.size() / 3;

    // The skin alone: every triangle once, one sample written per covered pixel (opaque, depth-tested).
    engine::Frame skin_only = frame;
    skin_only.shells = 0;
    engine::render_offscreen(ctx(), renderer, target, gpu_mesh, fur, skin_only, glm::vec4(0.0f), counted);
    const size_t skin_pixels = covered_pixels(engine::read_color(ctx(), target));
    ASSERT_GT(skin_pixels, size_t(kWidth * kHeight / 10));
    EXPECT_EQ(skin_counts.last().input_primitives, triangles);
    EXPECT_GT(skin_counts.last().vertex_invocations, 0u);
    EXPECT_GE(skin_counts.last().fragment_invocations, skin_pixels);
    if (skin_counts.precise()) {
        EXPECT_EQ(skin_counts.last().samples_passed, skin_pixels);
    }

    // The floor over the shells: no discard, so (the plane seen from above, nothing hides a shell) every
    // fragment is written; the triangles are the fur's, once per shell (without the far crossings, the
    // default), and with them twice: their back faces too, which the plane seen from above culls before
    // any fragment.
    engine::Frame floor = frame;
    floor.shading = engine::ShellShading::floor;
    engine::render_offscreen(ctx(), renderer, target, gpu_mesh, fur, floor, glm::vec4(0.0f), counted);
    const gpu::PassCounts floor_counts = shell_counts.last();
    std::printf(
        "[ measured ] plane: skin %llu counted, %llu written (%zu pixels); floor shells %llu counted, "
        "%llu written\n",
        (unsigned long long)skin_counts.last().fragment_invocations,
        (unsigned long long)skin_counts.last().samples_passed, skin_pixels,
        (unsigned long long)floor_counts.fragment_invocations,
        (unsigned long long)floor_counts.samples_passed);
    EXPECT_EQ(floor_counts.input_primitives, triangles * frame.shells);
    EXPECT_GE(floor_counts.fragment_invocations, floor_counts.samples_passed);
    EXPECT_GE(floor_counts.samples_passed, skin_pixels * frame.shells / 2);

    // PRT over the striped density: the shells' geometry and fragments are the floor's, 3/8 of them
    // discarded.
    engine::render_offscreen(ctx(), renderer, target, gpu_mesh, fur, frame, glm::vec4(0.0f), counted);
    const gpu::PassCounts prt_counts = shell_counts.last();
    EXPECT_EQ(prt_counts.input_primitives, floor_counts.input_primitives);
    EXPECT_EQ(prt_counts.fragment_invocations, floor_counts.fragment_invocations);
    if (shell_counts.precise()) {
        const double kept = double(prt_counts.samples_passed) / double(floor_counts.samples_passed);
        EXPECT_NEAR(kept, 5.0 / 8.0, 0.08);
    }
}

} // namespace
} // namespace pelt::test
