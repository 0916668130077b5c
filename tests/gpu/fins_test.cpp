// The fins (docs/rendering.md "Fins"): the selection pass (shaders/render/fin_select.comp) against its CPU
// twin engine::silhouette_edges_cpu on built-in meshes from several cameras and on the test's own skinned
// character in two poses; a fin's opacity on the GPU against fin_medium_opacity (shaders/common/
// fin_interface.h) on a ridge seen square-on; fins drawn only at the sphere's rim; and the shadings that
// draw no fins.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/packing.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fins.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/model.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/context.h"
#include "support/character_model.h"
#include "support/render_bench.h"
#include "support/scratch_dir.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kBands = 3;

class FinsTest : public VulkanTest {};

// `bytes` of `buffer`, after the selection pass's writes.
std::vector<uint32_t> read_words(const gpu::Context& ctx, const gpu::Buffer& buffer, VkDeviceSize bytes) {
    gpu::Buffer readback(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, gpu::MemoryUsage::readback,
                         "readback");
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        gpu::pipeline_barrier(cmd, gpu::buffer_barrier(buffer, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                                                       VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT,
                                                       VK_PIPELINE_STAGE_2_COPY_BIT,
                                                       VK_ACCESS_2_TRANSFER_READ_BIT));
        const VkBufferCopy region{0, 0, bytes};
        vkCmdCopyBuffer(cmd, buffer.handle(), readback.handle(), 1, &region);
        gpu::pipeline_barrier(
            cmd, gpu::buffer_barrier(readback, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                                     VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT));
    });
    readback.invalidate();
    std::vector<uint32_t> words(bytes / sizeof(uint32_t));
    std::memcpy(words.data(), readback.mapped(), bytes);
    return words;
}

// The edges the last record selected for draw `draw`, as indices into the draw's own edges, in the list's
// order (the pass writes them in edge order: ascending).
std::vector<uint32_t> gpu_selection(const gpu::Context& ctx, const engine::MeshGpu& mesh, size_t draw) {
    const std::vector<uint32_t> commands =
        read_words(ctx, mesh.fin_commands(), mesh.draws().size() * sizeof(VkDrawIndirectCommand));
    EXPECT_EQ(commands[4 * draw], uint32_t(shader::FIN_VERTICES));
    const uint32_t count = commands[4 * draw + 1];
    const engine::MeshDraw& d = mesh.draws()[draw];
    EXPECT_LE(count, d.fin_edge_count);
    const std::vector<uint32_t> list = read_words(
        ctx, mesh.fin_selected(), VkDeviceSize(std::max(mesh.fin_edge_count(), 1u)) * sizeof(uint32_t));
    std::vector<uint32_t> selected(list.begin() + d.fin_first_edge, list.begin() + d.fin_first_edge + count);
    for (uint32_t& e : selected) {
        e -= d.fin_first_edge;
    }
    return selected;
}

engine::FurAsset uniform_fur(const gpu::Context& ctx, float density) {
    return engine::FurAsset(
        ctx, filled_bake({8, 8, 4}, kBands, [density](uint32_t, uint32_t, uint32_t, float& d, float* lobe) {
            d = density;
            lobe[0] = 1.0f;
        }));
}

TEST_F(FinsTest, SelectionMatchesItsCpuTwin) {
    const engine::FurAsset fur = uniform_fur(ctx(), 0.5f);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), 64, 48, VK_FORMAT_R8G8B8A8_UNORM);
    for (const char* name : {"sphere", "torus"}) {
        const engine::Mesh mesh = engine::make_builtin(name);
        const engine::MeshGpu gpu_mesh(ctx(), mesh);
        ASSERT_EQ(gpu_mesh.draws().size(), 1u);
        const std::vector<engine::FinEdge> edges = engine::fin_edges(mesh, mesh.indices);
        ASSERT_EQ(gpu_mesh.fin_edge_count(), uint32_t(edges.size()));
        engine::Frame frame = orbit_frame(gpu_mesh, 64, 48, kBands, 0.1f, {4.0f, 4.0f});
        frame.fins = true;
        // Perspective from three places, one with a model transform, and an orthographic view.
        const glm::mat4 turn = glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(0.2f, -0.1f, 0.3f)),
                                           0.7f, glm::normalize(glm::vec3(1.0f, 2.0f, 0.5f)));
        glm::mat4 ortho =
            glm::orthoRH_ZO(-2.0f, 2.0f, -1.5f, 1.5f, 0.1f, 20.0f) *
            glm::lookAt(glm::vec3(3.0f, -4.0f, 5.0f), glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, 1.0f));
        ortho = glm::scale(glm::mat4(1.0f), glm::vec3(1.0f, -1.0f, 1.0f)) * ortho;
        struct View {
            glm::mat4 view_projection;
            glm::mat4 model;
        };
        const View views[] = {
            {frame.view_projection, glm::mat4(1.0f)},
            {engine::view_projection(
                 {glm::vec3(0.3f, -3.0f, 0.4f), glm::vec3(0.0f), glm::vec3(0, 0, 1), 35.0f}, 4.0f / 3.0f,
                 gpu_mesh.bounds_min(), gpu_mesh.bounds_max()),
             glm::mat4(1.0f)},
            {frame.view_projection, turn},
            {ortho, glm::mat4(1.0f)},
        };
        for (size_t v = 0; v < std::size(views); ++v) {
            frame.view_projection = views[v].view_projection;
            frame.model = views[v].model;
            engine::render_offscreen(ctx(), renderer, target, gpu_mesh, fur, frame);
            const glm::vec4 eye = glm::inverse(frame.model) * engine::camera_eye(frame.view_projection);
            const std::vector<uint32_t> expected = engine::silhouette_edges_cpu(edges, mesh.positions, eye);
            EXPECT_GT(expected.size(), 16u) << name << " view " << v;
            EXPECT_EQ(gpu_selection(ctx(), gpu_mesh, 0), expected) << name << " view " << v;
        }
    }
}

TEST_F(FinsTest, SkinnedSelectionFollowsThePose) {
    const ScratchDir dir;
    const engine::Model model = engine::load_model(write_character(dir.path() / "tube.gltf"));
    engine::MeshGpu mesh(ctx(), model.mesh, engine::joint_palette(model, engine::rest_pose(model)));
    engine::Skinner skinner(ctx());
    const engine::FurAsset fur = uniform_fur(ctx(), 0.5f);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), 64, 64, VK_FORMAT_R8G8B8A8_UNORM);
    engine::Frame frame = orbit_frame(mesh, 64, 64, kBands, 0.05f, {4.0f, 4.0f});
    frame.fins = true;
    std::vector<std::vector<uint32_t>> selections;
    for (const float t : {0.0f, 1.0f}) {
        engine::Pose pose = engine::rest_pose(model);
        engine::apply_animation(model.animations[0], t, engine::TimeWrap::clamp, pose);
        const std::vector<glm::mat4> palette = engine::joint_palette(model, pose);
        ctx().submit_and_wait([&](VkCommandBuffer cmd) { skinner.record(cmd, mesh, palette); });
        engine::render_offscreen(ctx(), renderer, target, mesh, fur, frame);
        const engine::Mesh posed = engine::skin_cpu(model.mesh, palette);
        const glm::vec4 eye = engine::camera_eye(frame.view_projection);
        for (size_t d = 0; d < mesh.draws().size(); ++d) {
            const engine::MeshDraw& draw = mesh.draws()[d];
            if (draw.fin_edge_count == 0) {
                continue;
            }
            // The draw's edges from its shell triangles, as MeshGpu builds them (no grooming map here).
            const std::span<const uint32_t> triangles(model.mesh.indices.data() + draw.fur_first_index,
                                                      draw.fur_index_count);
            const std::vector<engine::FinEdge> edges = engine::fin_edges(model.mesh, triangles);
            ASSERT_EQ(edges.size(), draw.fin_edge_count);
            const std::vector<uint32_t> expected = engine::silhouette_edges_cpu(edges, posed.positions, eye);
            EXPECT_GT(expected.size(), 4u) << "t " << t;
            EXPECT_EQ(gpu_selection(ctx(), mesh, d), expected) << "t " << t << " draw " << d;
            selections.push_back(expected);
        }
    }
    ASSERT_EQ(selections.size(), 2u);
    EXPECT_NE(selections[0], selections[1]) << "the pose moves the silhouette";
}

// A roof: the ridge from (-1, 0, 0) to (1, 0, 0), its faces sloping down to (0, -1, -s) and (0, 1, -s),
// every vertex normal +z, so that the shells are the roof lifted and the fin on the ridge stands in the
// plane y = 0. Seen from +y and a little above (orthographic, below the faces' slope) the ridge is on the
// silhouette, and every fragment of the fin has the same view, fade, density and strip: one alpha,
// fin_medium_opacity's.
engine::Mesh roof(float slope) {
    engine::Mesh m;
    m.positions = {{-1, 0, 0}, {1, 0, 0}, {0, -1, -slope}, {0, 1, -slope}};
    m.normals.assign(4, glm::vec3(0, 0, 1));
    m.tangents.assign(4, glm::vec4(1, 0, 0, 1));
    for (const glm::vec3& p : m.positions) {
        m.uvs.push_back(glm::vec2(p.x, p.y) * 0.5f + 0.5f);
    }
    // Counter-clockwise seen from above: (a, c, b) on the -y side, (b, d, a) on the +y side.
    m.indices = {0, 2, 1, 1, 3, 0};
    return m;
}

TEST_F(FinsTest, FinOpacityMatchesItsCpuTwin) {
    constexpr float kSlope = 0.5f;
    constexpr float kDensity = 0.05f;
    constexpr uint32_t kSize = 96;
    const engine::Mesh mesh = roof(kSlope);
    const engine::MeshGpu gpu_mesh(ctx(), mesh);
    ASSERT_EQ(gpu_mesh.fin_edge_count(), 1u) << "the ridge; the roof's boundary edges get no fin";
    const engine::FurAsset fur = uniform_fur(ctx(), kDensity);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kSize, kSize, VK_FORMAT_R16G16B16A16_SFLOAT);
    engine::Frame frame;
    frame.lighting = engine::default_lighting(kBands);
    frame.shading = engine::ShellShading::fill;
    frame.shells = 8;
    frame.fur_length = 0.4f;
    frame.tiling = glm::vec2(2.0f);
    // Towards the camera: (0, 12, 5) / 13, 22.6 degrees above the horizon, under the faces' 26.6.
    const glm::vec3 towards(0.0f, 12.0f / 13.0f, 5.0f / 13.0f);
    const glm::mat4 vp = glm::orthoRH_ZO(-1.2f, 1.2f, -1.2f, 1.2f, 0.1f, 10.0f) *
                         glm::lookAt(5.0f * towards, glm::vec3(0), glm::vec3(0, 0, 1));
    frame.view_projection = glm::scale(glm::mat4(1.0f), glm::vec3(1, -1, 1)) * vp;
    frame.fins = false;
    const std::vector<std::byte> off = engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);
    frame.fins = true;
    const std::vector<std::byte> on = engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);

    // The CPU twin, in the vertices' frame (t = +x, b = +y, n = +z): the fin plane's normal +y, the strip's
    // width over the fur length, the mesh's mean stretch, the fade from the faces' normals.
    const float area = std::sqrt(1.0f + kSlope * kSlope); // each face: base 2, height sqrt(1 + s^2)
    const float width = 2.0f * area / (3.0f * 2.0f);
    const glm::vec2 anisotropy =
        engine::fur_anisotropy(gpu_mesh.uv_scale(), frame.tiling, frame.fur_length, fur.tile(), fur.height());
    const float ratio =
        shader::fin_path_ratio(towards, glm::vec3(0, 1, 0), anisotropy, width / frame.fur_length);
    const glm::vec3 n1 = glm::normalize(glm::vec3(0, -kSlope, 1));
    const glm::vec3 n2 = glm::normalize(glm::vec3(0, kSlope, 1));
    const float fade = shader::fin_fade(n1, n2, glm::vec3(1, 0, 0), towards);
    EXPECT_NEAR(fade, 1.0f - (5.0f / 13.0f) / (kSlope / std::sqrt(1.0f + kSlope * kSlope)), 1e-5f);
    const float expected = shader::fin_medium_opacity(kDensity, fur.extinction() * fur.height(), ratio, fade);
    ASSERT_GT(expected, 0.02f);

    const glm::mat4 to_world = glm::inverse(frame.view_projection);
    size_t checked = 0;
    float worst = 0.0f;
    for (uint32_t y = 0; y < kSize; ++y) {
        for (uint32_t x = 0; x < kSize; ++x) {
            // Where the pixel's ray meets the fin's plane y = 0: well inside the fin, away from its ends,
            // its bottom and its top.
            const glm::vec2 ndc((float(x) + 0.5f) / kSize * 2.0f - 1.0f,
                                (float(y) + 0.5f) / kSize * 2.0f - 1.0f);
            const glm::vec4 near = to_world * glm::vec4(ndc, 0.0f, 1.0f);
            const glm::vec4 far = to_world * glm::vec4(ndc, 1.0f, 1.0f);
            const glm::vec3 o = glm::vec3(near) / near.w;
            const glm::vec3 d = glm::vec3(far) / far.w - o;
            const glm::vec3 p = o - (o.y / d.y) * d;
            if (std::abs(p.x) > 0.8f || p.z < 0.1f * frame.fur_length || p.z > 0.9f * frame.fur_length) {
                continue;
            }
            const size_t i = (size_t(y) * kSize + x) * 4 + 3; // alpha, a half float
            uint16_t h_off = 0;
            uint16_t h_on = 0;
            std::memcpy(&h_off, &off[2 * i], 2);
            std::memcpy(&h_on, &on[2 * i], 2);
            const float a_off = glm::unpackHalf1x16(h_off);
            const float a_on = glm::unpackHalf1x16(h_on);
            ASSERT_LT(a_off, 0.9f) << "the shells behind must leave the fin's alpha measurable";
            // Premultiplied over composes the alphas in either order (the fin is drawn under the shells):
            // on = fin + (1 - fin) off.
            const float fin = (a_on - a_off) / (1.0f - a_off);
            worst = std::max(worst, std::abs(fin - expected));
            ++checked;
        }
    }
    EXPECT_GT(checked, size_t(300));
    EXPECT_LE(worst, 3e-3f) << "expected alpha " << expected;
    RecordProperty("worst_alpha_difference", std::to_string(worst));
}

TEST_F(FinsTest, FinsDrawOnlyAtTheSilhouetteRim) {
    constexpr uint32_t kSize = 128;
    constexpr float kLength = 0.1f;
    const engine::Mesh mesh = engine::make_sphere();
    const engine::MeshGpu gpu_mesh(ctx(), mesh);
    // Thin enough that the shells' stack over the rim, drawn over the fins, leaves them visible.
    const engine::FurAsset fur = uniform_fur(ctx(), 0.4f);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kSize, kSize, VK_FORMAT_R8G8B8A8_UNORM);
    engine::Frame frame = orbit_frame(gpu_mesh, kSize, kSize, kBands, kLength, {8.0f, 4.0f});
    frame.fins = false;
    const std::vector<std::byte> off = engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);
    frame.fins = true;
    const std::vector<std::byte> on = engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);
    // The selection is deterministic (no atomics), so the fins blend in one order: the same image again.
    EXPECT_EQ(engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame), on);

    // Each pixel's view ray's distance from the sphere's centre: a fin stands between the skin (radius 1)
    // and the fur's top (1 + kLength), seen edge-on around the rim; 3% of the radius (a few pixels here)
    // covers the pixel footprint and the tessellation's sagitta.
    const glm::mat4 to_world = glm::inverse(frame.view_projection);
    size_t changed = 0;
    for (uint32_t y = 0; y < kSize; ++y) {
        for (uint32_t x = 0; x < kSize; ++x) {
            const size_t i = (size_t(y) * kSize + x) * 4;
            if (std::memcmp(&on[i], &off[i], 4) == 0) {
                continue;
            }
            ++changed;
            const glm::vec2 ndc((float(x) + 0.5f) / kSize * 2.0f - 1.0f,
                                (float(y) + 0.5f) / kSize * 2.0f - 1.0f);
            const glm::vec4 near = to_world * glm::vec4(ndc, 0.0f, 1.0f);
            const glm::vec4 far = to_world * glm::vec4(ndc, 1.0f, 1.0f);
            const glm::vec3 a = glm::vec3(near) / near.w;
            const glm::vec3 d = glm::normalize(glm::vec3(far) / far.w - a);
            const float distance = glm::length(a - glm::dot(a, d) * d);
            EXPECT_GT(distance, 1.0f - 0.03f) << "pixel " << x << ", " << y;
            EXPECT_LT(distance, 1.0f + kLength + 0.03f) << "pixel " << x << ", " << y;
        }
    }
    EXPECT_GT(changed, size_t(40)) << "the fins must show around the rim";
}

TEST_F(FinsTest, FloorAndBareSkinDrawNoFins) {
    const engine::Mesh mesh = engine::make_builtin("torus");
    const engine::MeshGpu gpu_mesh(ctx(), mesh);
    const engine::FurAsset fur = uniform_fur(ctx(), 0.5f);
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), 64, 48, VK_FORMAT_R8G8B8A8_UNORM);
    engine::Frame frame = orbit_frame(gpu_mesh, 64, 48, kBands, 0.1f, {4.0f, 4.0f});
    for (const engine::ShellShading shading : {engine::ShellShading::floor, engine::ShellShading::prt}) {
        frame.shading = shading;
        frame.shells = shading == engine::ShellShading::floor ? 8 : 0;
        frame.fins = false;
        const auto without = engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);
        frame.fins = true;
        const auto with = engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);
        EXPECT_EQ(with, without) << (frame.shells == 0 ? "no shells" : "floor");
    }
    // Fill and coverage opacity draw fins (with validation on): they change the image.
    for (const engine::ShellOpacity opacity :
         {engine::ShellOpacity::coverage, engine::ShellOpacity::medium_flat}) {
        frame.shading = engine::ShellShading::fill;
        frame.shells = 8;
        frame.opacity = opacity;
        frame.fins = false;
        const auto without = engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);
        frame.fins = true;
        const auto with = engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);
        EXPECT_NE(with, without) << enum_to_name(engine::shell_opacity_names, opacity);
    }
}

} // namespace
} // namespace pelt::test
