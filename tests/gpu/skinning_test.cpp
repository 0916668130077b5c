// The skinning pass (shaders/render/skin.comp) against its CPU twin engine::skin_cpu on the test's own
// skinned character (tests/support/character_model.h) in several poses, and the image test of a rigid
// motion: the skinned character moved by its root joint renders what the unskinned tube shows under the
// same node transform.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include "pelt/engine/mesh_gpu.h"
#include "pelt/engine/model.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "pelt/gpu/barriers.h"
#include "pelt/gpu/context.h"
#include "support/character_model.h"
#include "support/render_bench.h"
#include "support/scratch_dir.h"
#include "support/synthetic_bake.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kWidth = 96;
constexpr uint32_t kHeight = 96;
constexpr uint32_t kBands = 3;

class SkinningTest : public VulkanTest {};

// The geometry stream the skin and the shells draw, read back as positions, normals, tangents.
std::vector<glm::vec4> read_geometry(const gpu::Context& ctx, const engine::MeshGpu& mesh) {
    const VkDeviceSize size = VkDeviceSize(mesh.vertex_count()) * 48;
    gpu::Buffer readback(ctx, size, VK_BUFFER_USAGE_TRANSFER_DST_BIT, gpu::MemoryUsage::readback, "readback");
    ctx.submit_and_wait([&](VkCommandBuffer cmd) {
        const VkBufferCopy region{0, 0, size};
        vkCmdCopyBuffer(cmd, mesh.geometry().handle(), readback.handle(), 1, &region);
        gpu::pipeline_barrier(
            cmd, gpu::buffer_barrier(readback, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                                     VK_PIPELINE_STAGE_2_HOST_BIT, VK_ACCESS_2_HOST_READ_BIT));
    });
    readback.invalidate();
    std::vector<glm::vec4> out(size_t(mesh.vertex_count()) * 3);
    std::memcpy(out.data(), readback.mapped(), size);
    return out;
}

TEST_F(SkinningTest, GpuSkinningMatchesItsCpuTwinInEveryPose) {
    const ScratchDir dir;
    CharacterOptions options;
    options.second_set = true;
    const engine::Model model = engine::load_model(write_character(dir.path() / "tube.gltf", options));
    engine::MeshGpu mesh(ctx(), model.mesh, engine::joint_palette(model, engine::rest_pose(model)));
    ASSERT_TRUE(mesh.skinned());
    engine::Skinner skinner(ctx());
    struct Case {
        uint32_t animation;
        float time;
    };
    float worst = 0.0f;
    for (const Case c : {Case{0, 0.0f}, Case{0, 0.37f}, Case{0, 1.0f}, Case{1, 0.6f}, Case{2, 0.5f}}) {
        engine::Pose pose = engine::rest_pose(model);
        engine::apply_animation(model.animations[c.animation], c.time, engine::TimeWrap::clamp, pose);
        const std::vector<glm::mat4> palette = engine::joint_palette(model, pose);
        ctx().submit_and_wait([&](VkCommandBuffer cmd) { skinner.record(cmd, mesh, palette); });
        const std::vector<glm::vec4> gpu = read_geometry(ctx(), mesh);
        const engine::Mesh cpu = engine::skin_cpu(model.mesh, palette);
        for (size_t i = 0; i < cpu.positions.size(); ++i) {
            const glm::vec4 expected[3] = {glm::vec4(cpu.positions[i], 1.0f), glm::vec4(cpu.normals[i], 0.0f),
                                           cpu.tangents[i]};
            for (int k = 0; k < 3; ++k) {
                for (int e = 0; e < 4; ++e) {
                    const float d = std::abs(gpu[3 * i + size_t(k)][e] - expected[k][e]);
                    worst = std::max(worst, d);
                    ASSERT_LE(d, 1e-5f) << "animation " << c.animation << " t " << c.time << " vertex " << i
                                        << " attribute " << k << " component " << e;
                }
            }
        }
    }
    RecordProperty("worst_difference", std::to_string(worst));
}

TEST_F(SkinningTest, RecordRefusesAShortPaletteOrAStaticMesh) {
    const ScratchDir dir;
    const engine::Model model = engine::load_model(write_character(dir.path() / "tube.gltf"));
    engine::MeshGpu skinned(ctx(), model.mesh, engine::joint_palette(model, engine::rest_pose(model)));
    engine::MeshGpu rigid(
        ctx(), engine::skin_cpu(model.mesh, engine::joint_palette(model, engine::rest_pose(model))));
    engine::Skinner skinner(ctx());
    const std::vector<glm::mat4> one(1, glm::mat4(1.0f));
    EXPECT_THROW(engine::MeshGpu(ctx(), model.mesh), Error) << "a skinned mesh without its rest palette";
    EXPECT_THROW(ctx().submit_and_wait([&](VkCommandBuffer cmd) { skinner.record(cmd, skinned, one); }),
                 Error);
    EXPECT_THROW(ctx().submit_and_wait([&](VkCommandBuffer cmd) { skinner.record(cmd, rigid, one); }), Error);
}

TEST_F(SkinningTest, RigidJointMotionRendersAsTheNodeTransform) {
    const ScratchDir dir;
    CharacterOptions options;
    options.translation = glm::vec3(0.2f, 0.1f, -0.3f);
    options.rotation = glm::angleAxis(0.6f, glm::normalize(glm::vec3(1, 0.5f, 0.2f)));
    const engine::Model model = engine::load_model(write_character(dir.path() / "skinned.gltf", options));
    options.skinned = false;
    const engine::Mesh rigid_mesh = engine::load_gltf(write_character(dir.path() / "rigid.gltf", options));

    engine::MeshGpu skinned(ctx(), model.mesh, engine::joint_palette(model, engine::rest_pose(model)));
    engine::MeshGpu rigid(ctx(), rigid_mesh);
    engine::Skinner skinner(ctx());
    const std::vector<glm::mat4> palette = engine::joint_palette(model, engine::rest_pose(model));
    ctx().submit_and_wait([&](VkCommandBuffer cmd) { skinner.record(cmd, skinned, palette); });

    const engine::FurAsset fur(
        ctx(),
        filled_bake({8, 8, 4}, kBands, [](uint32_t i, uint32_t j, uint32_t, float& density, float* lobe) {
            density = (i + 2 * j) % 3 == 0 ? 1.0f : 0.0f;
            lobe[0] = 1.0f;
            for (uint32_t l = 1; l < kBands; ++l) {
                lobe[1 + 4 * (l - 1)] = 0.4f / float(l);
                lobe[4 + 4 * (l - 1)] = 1.0f;
            }
        }));
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R8G8B8A8_UNORM);
    // One camera for both (the rigid mesh's bounds), textured albedo as the programs choose it.
    engine::Frame frame = orbit_frame(rigid, kWidth, kHeight, kBands, 0.05f, {4.0f, 4.0f});
    frame.albedo = engine::albedo_for(rigid_mesh);
    const auto a = engine::render_to_image(ctx(), renderer, target, skinned, fur, frame);
    const auto b = engine::render_to_image(ctx(), renderer, target, rigid, fur, frame);
    ASSERT_EQ(a.size(), b.size());
    int worst = 0;
    size_t covered = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        worst = std::max(worst, std::abs(int(a[i]) - int(b[i])));
        covered += i % 4 == 3 && b[i] != std::byte{0} ? 1 : 0;
    }
    EXPECT_GT(covered, size_t(kWidth * kHeight / 20)) << "the tube must cover part of the image";
    EXPECT_LE(worst, 2) << "8-bit difference between the skinned and the rigid tube";
}

TEST_F(SkinningTest, FoxWalksWithFiniteFramesOverItsWholeCycle) {
    const std::filesystem::path fox =
        std::filesystem::path(PELT_SHARED_DIR) / "assets" / "models" / "Fox.glb";
    if (!std::filesystem::is_regular_file(fox)) {
        GTEST_SKIP() << fox << " is absent";
    }
    const engine::Model model = engine::load_model(fox);
    const uint32_t walk = engine::find_animation(model, "Walk");
    const engine::Animation& a = model.animations[walk];
    engine::MeshGpu mesh(ctx(), model.mesh, engine::joint_palette(model, engine::rest_pose(model)));
    engine::Skinner skinner(ctx());
    const engine::FurAsset fur(
        ctx(), filled_bake({8, 8, 4}, kBands, [](uint32_t i, uint32_t, uint32_t, float& d, float* lobe) {
            d = i % 2 == 0 ? 1.0f : 0.0f;
            lobe[0] = 1.0f;
        }));
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), kWidth, kHeight, VK_FORMAT_R8G8B8A8_UNORM);
    engine::Frame frame = orbit_frame(mesh, kWidth, kHeight, kBands, 2.0f, {8.0f, 8.0f});
    frame.albedo = engine::albedo_for(model.mesh);
    constexpr int kSteps = 12;
    std::vector<std::byte> previous;
    size_t changed = 0;
    for (int step = 0; step <= kSteps; ++step) {
        const float t = a.start + a.duration() * float(step) / float(kSteps);
        engine::Pose pose = engine::rest_pose(model);
        engine::apply_animation(a, t, engine::TimeWrap::clamp, pose);
        ctx().submit_and_wait(
            [&](VkCommandBuffer cmd) { skinner.record(cmd, mesh, engine::joint_palette(model, pose)); });
        for (const glm::vec4& v : read_geometry(ctx(), mesh)) {
            ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w))
                << "t " << t;
        }
        const std::vector<std::byte> image =
            engine::render_to_image(ctx(), renderer, target, mesh, fur, frame);
        size_t covered = 0;
        for (size_t i = 3; i < image.size(); i += 4) {
            covered += image[i] != std::byte{0} ? 1 : 0;
        }
        EXPECT_GT(covered, size_t(kWidth * kHeight / 50)) << "t " << t;
        changed += !previous.empty() && image != previous ? 1 : 0;
        previous = image;
    }
    EXPECT_GE(changed, size_t(kSteps - 1)) << "the walk moves the fox from frame to frame";
}

} // namespace
} // namespace pelt::test
