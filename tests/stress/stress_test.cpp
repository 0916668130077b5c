// Numerical stress (ctest label `stress`, docs/accuracy.md "Numerical stress"): extreme inputs through
// the bake on both backends, the shading function on both, the band table and the storage. For every
// case: nothing NaN or infinite comes out, the GPU equals its CPU twin, or the input is refused with a
// clear error. The direction edge cases run the polyglot functions the shaders compile (their CPU build).
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "../gpu/vulkan_fixture.h"
#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/shading.h"
#include "pelt/engine/shell_renderer.h"
#include "stress_support.h"
#include "support/synthetic_bake.h"

namespace pelt::test {
namespace {

class StressBake : public VulkanTest {};

// Volumes of one voxel, one column and an odd box; densities from 0 to 1e6 (and 1e-30, denormal-adjacent);
// extinction 0 and 1e6; bands 1 and 8; a single ZH candidate.
TEST_F(StressBake, ExtremeVolumesDensitiesAndSettingsStayFiniteAndAgree) {
    const std::array<std::array<uint32_t, 3>, 3> sizes{{{1, 1, 1}, {1, 1, 64}, {5, 3, 7}}};
    for (const auto size : sizes) {
        for (const uint32_t bands : {1u, 8u}) {
            for (const float extinction : {0.0f, 1e6f}) {
                for (const float rho : {0.0f, 1e-30f, 1.0f, 1e6f}) {
                    bake::BakeConfig config = bake::default_config();
                    config.volume.size = size;
                    config.transfer.bands = bands;
                    config.transfer.directions = 64;
                    config.transfer.extinction = extinction;
                    config.zh.candidates = 1;
                    bake::DensityVolume volume{size, std::vector<float>(config.voxel_count(), rho)};
                    // A mixed volume too: every other voxel empty.
                    if (size[2] > 1) {
                        for (size_t v = 0; v < volume.density.size(); v += 2) {
                            volume.density[v] = 0.0f;
                        }
                    }
                    const std::string label = std::to_string(size[0]) + "x" + std::to_string(size[1]) + "x" +
                                              std::to_string(size[2]) + " bands " + std::to_string(bands) +
                                              " extinction " + std::to_string(extinction) + " density " +
                                              std::to_string(rho);
                    SCOPED_TRACE(label);
                    bake::BakeOptions gpu_options;
                    gpu_options.context = &ctx();
                    const bake::BakeResult gpu = bake::bake_volume(config, volume, gpu_options);
                    const bake::BakeResult cpu =
                        bake::bake_volume(config, volume, {.backend = bake::Backend::cpu});
                    ASSERT_TRUE(all_finite(gpu.sh));
                    ASSERT_TRUE(all_finite(gpu.lobes));
                    ASSERT_TRUE(all_finite(cpu.sh));
                    ASSERT_TRUE(all_finite(cpu.lobes));
                    // float32 sums of 64 terms in another order: 1e-5 of the largest coefficient.
                    EXPECT_LE(relative_max(gpu.sh, cpu.sh, 1e-6), 1e-5);
                    // Band 0's g0 is sqrt(4 pi) c_00 on both: the same to float rounding.
                    const uint32_t lobe_floats = config.lobe_floats();
                    for (size_t v = 0; v < config.voxel_count(); ++v) {
                        EXPECT_NEAR(gpu.lobes[v * lobe_floats], cpu.lobes[v * lobe_floats],
                                    1e-5 * std::max(1.0f, std::abs(cpu.lobes[v * lobe_floats])));
                    }
                }
            }
        }
    }
}

// Directions exactly on the poles and axes, and with z = +-0 and +-1e-7: the traversal's transmittance is
// finite and in [0, 1], the SH basis finite, the octahedral encoding round-trips.
TEST(StressDirections, PolesAxesAndGrazingDirections) {
    bake::BakeConfig config = bake::default_config();
    config.volume.size = {4, 4, 4};
    shader::TransferParams p{};
    p.size_x = 4;
    p.size_y = 4;
    p.size_z = 4;
    p.direction_count = 1;
    p.tile = 1.0f;
    p.height = 0.5f;
    p.extinction = 32.0f;
    p.optical_limit = shader::TRANSFER_NEVER;
    p.max_distance = 8.0f;
    p.below_open = 1u;
    p.max_steps = 4000;
    std::vector<float> density(64);
    for (size_t i = 0; i < density.size(); ++i) {
        density[i] = float(i % 3) * 0.5f;
    }
    const float z = 0.0f;
    const std::vector<glm::vec3> directions = {
        {0, 0, 1},           {0, 0, -1},    {1, 0, 0},          {-1, 0, 0},         {0, 1, 0},
        {0, -1, 0},          {1, 0, z},     {1, 0, -z},         {1, 0, 1e-7f},      {1, 0, -1e-7f},
        {0, 1, 1e-7f},       {1e-7f, 0, 1}, {1e-7f, 1e-7f, -1}, {0.6f, 0.8f, 0.0f}, {-0.0f, -0.0f, 1.0f},
        {0.0f, -0.0f, -1.0f}};
    for (const uint32_t below_open : {0u, 1u}) {
        p.below_open = below_open;
        for (const glm::vec3 d : directions) {
            const glm::vec3 w = glm::normalize(d);
            for (uint32_t voxel = 0; voxel < 64; ++voxel) {
                const float t = shader::transfer_transmittance(density.data(), p, voxel, w);
                ASSERT_TRUE(std::isfinite(t) && t >= 0.0f && t <= 1.0f)
                    << t << " at (" << w.x << ", " << w.y << ", " << w.z << ") voxel " << voxel;
            }
            float y[shader::SH_MAX_COEFFS];
            shader::sh_eval(w, shader::SH_MAX_BANDS, y);
            for (const float v : y) {
                ASSERT_TRUE(std::isfinite(v));
            }
            const glm::vec3 back = shader::oct_decode(shader::oct_encode(w));
            EXPECT_GT(glm::dot(back, w), 1.0f - 1e-6f) << w.x << ", " << w.y << ", " << w.z;
        }
    }
}

class StressShading : public VulkanTest {};

// A sun of 1e5 through 8 bands, all-zero lobes and zero axes, a zero SH: finite on both backends, equal to
// 1e-5 of the case's scale.
TEST_F(StressShading, BrightSunZeroLobesAndZeroLightingStayFinite) {
    for (const float sun : {0.0f, 1.0f, 1e5f}) {
        engine::ShLighting lighting = engine::directional_light({0.2f, -0.3f, 0.9f}, glm::vec3(sun), 8);
        std::vector<engine::ShadingCase> cases;
        for (int k = 0; k < 4; ++k) {
            engine::ShadingCase c;
            c.bands = 8;
            c.g0 = k == 0 ? 0.0f : 1.5f;
            for (uint32_t l = 0; l < engine::shading_max_lobes; ++l) {
                // zero lobes, zero axes with non-zero g, unit axes, axes along -z
                c.lobes[l] = k == 0   ? glm::vec4(0.0f)
                             : k == 1 ? glm::vec4(0.7f, 0.0f, 0.0f, 0.0f)
                             : k == 2 ? glm::vec4(0.7f, 0.0f, 0.0f, 1.0f)
                                      : glm::vec4(-2.0f, 0.0f, 0.0f, -1.0f);
            }
            cases.push_back(c);
        }
        const std::vector<glm::vec3> gpu = engine::shade_probe_gpu(ctx(), cases, lighting);
        const std::vector<glm::vec3> cpu = engine::shade_probe_cpu(cases, lighting);
        for (size_t i = 0; i < cases.size(); ++i) {
            for (int c = 0; c < 3; ++c) {
                ASSERT_TRUE(std::isfinite(gpu[i][c]) && std::isfinite(cpu[i][c])) << sun << " case " << i;
                EXPECT_NEAR(gpu[i][c], cpu[i][c], 1e-5f * std::max(1.0f, std::abs(cpu[i][c])))
                    << sun << " case " << i;
            }
        }
    }
    // The band table of that sun (float32 texels) stays finite.
    const std::vector<glm::vec4> table =
        engine::band_table_cpu(engine::directional_light({0.2f, -0.3f, 0.9f}, glm::vec3(1e5f), 8), 8);
    for (const glm::vec4& t : table) {
        ASSERT_TRUE(std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.z));
    }
}

// An environment with a 1e5 sun pixel projects to finite SH, the GPU equal to the CPU; a NaN or
// infinite pixel is refused when loading (lighting tests), and the projection of a map built in memory
// with one is refused too.
TEST_F(StressShading, SunOf1e5InAnEnvironmentMap) {
    engine::EnvironmentMap map = engine::builtin_sky(64);
    map.pixels[5 * 64 + 17] = glm::vec3(1e5f);
    const engine::ShLighting gpu = engine::project_environment_gpu(ctx(), map, 8);
    const engine::ShLighting cpu = engine::project_environment_cpu(map, 8);
    for (size_t i = 0; i < cpu.coefficients.size(); ++i) {
        for (int c = 0; c < 3; ++c) {
            ASSERT_TRUE(std::isfinite(gpu.coefficients[i][c]));
            EXPECT_NEAR(gpu.coefficients[i][c], cpu.coefficients[i][c],
                        1e-5f * std::max(1.0f, std::abs(cpu.coefficients[i][c])));
        }
    }
}

// Values float16 cannot hold are refused by name rather than stored as infinity.
TEST(StressStorage, Float16OverflowIsRefused) {
    bake::BakeResult bake = blank_bake({2, 2, 1}, 2, 0.5f);
    bake.lobes[bake.config.lobe_floats() * 3 + 1] = 1e6f; // g*_1 of voxel 3
    try {
        engine::encode_fur_textures(bake, {engine::Precision::float16, engine::AxisEncoding::octahedral16});
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("voxel 3"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("float16"), std::string::npos) << e.what();
    }
    // float32 holds it.
    EXPECT_NO_THROW(
        engine::encode_fur_textures(bake, {engine::Precision::float32, engine::AxisEncoding::octahedral16}));
}

// Degenerate tangent frames: a mesh whose uvs are all equal (no derivative anywhere) and one whose
// derivative runs along the normal still get finite unit tangents orthogonal to the normals; a NaN normal
// is refused by the GPU mesh, naming the vertex.
TEST(StressFrames, DegenerateTangentsAndNanNormals) {
    engine::Mesh flat = engine::make_plane(2.0f, 2);
    for (glm::vec2& uv : flat.uvs) {
        uv = glm::vec2(0.25f);
    }
    engine::generate_tangents(flat);
    engine::Mesh along = engine::make_plane(2.0f, 2);
    for (size_t i = 0; i < along.uvs.size(); ++i) {
        // u grows with x, the normal is +z; tilt the normals to lie along +x: dp/du parallel to N.
        along.normals[i] = glm::vec3(1.0f, 0.0f, 0.0f);
    }
    engine::generate_tangents(along);
    for (const engine::Mesh* m : {&flat, &along}) {
        for (size_t i = 0; i < m->positions.size(); ++i) {
            const glm::vec3 t(m->tangents[i]);
            ASSERT_TRUE(std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.z)) << i;
            EXPECT_NEAR(glm::length(t), 1.0f, 1e-5f) << i;
            EXPECT_NEAR(glm::dot(t, m->normals[i]), 0.0f, 1e-5f) << i;
            EXPECT_TRUE(m->tangents[i].w == 1.0f || m->tangents[i].w == -1.0f) << i;
        }
    }
}

class StressMesh : public VulkanTest {};

TEST_F(StressMesh, NanNormalIsRefusedByName) {
    engine::Mesh mesh = engine::make_plane(2.0f, 2);
    mesh.normals[4] = glm::vec3(std::numeric_limits<float>::quiet_NaN());
    try {
        const engine::MeshGpu gpu(ctx(), mesh);
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("vertex 4"), std::string::npos) << e.what();
    }
}

} // namespace
} // namespace pelt::test
