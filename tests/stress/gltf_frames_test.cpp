// Numerical stress of the glTF loader's tangent frames (engine/src/mesh.cpp load_gltf,
// docs/meshes.md "Loading glTF", docs/accuracy.md "Numerical stress"): glTF files written by the test whose
// TANGENT holds a zero vector, a vector along the normal (either way, or closer to it than the loader
// accepts), NaN or infinity at one vertex are refused with an error naming the file, the attribute and
// the vertex. A tangent just far enough from the normal, and the same mesh without TANGENT (the way out
// the error names: tangents generated from the UVs), load to valid frames and render without NaN.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "../gpu/vulkan_fixture.h"
#include "pelt/bake/bake_result.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/camera.h"
#include "pelt/engine/fur_asset.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/offscreen.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"
#include "stress_support.h"
#include "support/render_bench.h"
#include "support/synthetic_bake.h"

namespace pelt::test {
namespace {

namespace fs = std::filesystem;

std::string base64(const std::vector<unsigned char>& bytes) {
    static constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const uint32_t n = uint32_t(bytes[i]) << 16 |
                           (i + 1 < bytes.size() ? uint32_t(bytes[i + 1]) << 8 : 0u) |
                           (i + 2 < bytes.size() ? uint32_t(bytes[i + 2]) : 0u);
        out += digits[(n >> 18) & 63];
        out += digits[(n >> 12) & 63];
        out += i + 1 < bytes.size() ? digits[(n >> 6) & 63] : '=';
        out += i + 2 < bytes.size() ? digits[n & 63] : '=';
    }
    return out;
}

template <typename T>
void append(std::vector<unsigned char>& bytes, const std::vector<T>& values) {
    const size_t at = bytes.size();
    bytes.resize(at + values.size() * sizeof(T));
    std::memcpy(bytes.data() + at, values.data(), values.size() * sizeof(T));
}

// Pelt's +z up to glTF's +y up, the inverse of the loader's (x, y, z) -> (x, -z, y).
glm::vec3 to_gltf(glm::vec3 v) {
    return {v.x, v.z, -v.y};
}

// The mesh (in Pelt's axes) as a .gltf with one embedded base64 buffer: POSITION, NORMAL, TEXCOORD_0,
// indices and, when `tangents` is not empty, TANGENT (in glTF's axes, as stored).
fs::path write_gltf(const fs::path& path, const engine::Mesh& mesh, const std::vector<glm::vec4>& tangents) {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    glm::vec3 lo(std::numeric_limits<float>::max());
    glm::vec3 hi(-std::numeric_limits<float>::max());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        positions.push_back(to_gltf(mesh.positions[i]));
        normals.push_back(to_gltf(mesh.normals[i]));
        lo = glm::min(lo, positions.back());
        hi = glm::max(hi, positions.back());
    }
    std::vector<unsigned char> bytes;
    append(bytes, positions);
    append(bytes, normals);
    append(bytes, mesh.uvs);
    append(bytes, mesh.indices);
    append(bytes, tangents);
    const size_t n = mesh.positions.size();
    const size_t offsets[] = {0, 12 * n, 24 * n, 32 * n, 32 * n + 4 * mesh.indices.size()};
    const auto view = [&](int k, size_t length) {
        return "{\"buffer\": 0, \"byteOffset\": " + std::to_string(offsets[k]) +
               ", \"byteLength\": " + std::to_string(length) + "}";
    };
    const auto vec = [](glm::vec3 v) {
        return "[" + std::to_string(v.x) + ", " + std::to_string(v.y) + ", " + std::to_string(v.z) + "]";
    };
    const auto accessor = [](int k, int component, size_t count, const char* type, const std::string& extra) {
        return "{\"bufferView\": " + std::to_string(k) + ", \"componentType\": " + std::to_string(component) +
               ", \"count\": " + std::to_string(count) + ", \"type\": \"" + type + "\"" + extra + "}";
    };
    constexpr int kFloat = 5126;
    constexpr int kUnsignedInt = 5125;
    std::string attributes = R"("POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2)";
    std::string views = view(0, 12 * n) + ", " + view(1, 12 * n) + ", " + view(2, 8 * n) + ", " +
                        view(3, 4 * mesh.indices.size());
    std::string accessors =
        accessor(0, kFloat, n, "VEC3", ", \"min\": " + vec(lo) + ", \"max\": " + vec(hi)) + ", " +
        accessor(1, kFloat, n, "VEC3", "") + ", " + accessor(2, kFloat, n, "VEC2", "") + ", " +
        accessor(3, kUnsignedInt, mesh.indices.size(), "SCALAR", "");
    if (!tangents.empty()) {
        attributes += R"(, "TANGENT": 4)";
        views += ", " + view(4, 16 * n);
        accessors += ", " + accessor(4, kFloat, n, "VEC4", "");
    }
    const std::string json =
        std::string(R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], )") +
        R"("nodes": [{"mesh": 0}], "meshes": [{"name": "patch", "primitives": [{"attributes": {)" +
        attributes + R"(}, "indices": 3}]}], "buffers": [{"byteLength": )" + std::to_string(bytes.size()) +
        R"(, "uri": "data:application/octet-stream;base64,)" + base64(bytes) + R"("}], "bufferViews": [)" +
        views + R"(], "accessors": [)" + accessors + "]}\n";
    std::ofstream(path) << json;
    return path;
}

// The plane's 3 x 3 vertices (normal +z, u along +x: tangent (1, 0, 0) in Pelt's axes, (1, 0, 0) in glTF's
// too) with the tangent of vertex 4, the middle one, replaced.
std::vector<glm::vec4> tangents_with(const engine::Mesh& mesh, glm::vec4 middle) {
    std::vector<glm::vec4> tangents(mesh.positions.size(), glm::vec4(1.0f, 0.0f, 0.0f, 1.0f));
    tangents[4] = middle;
    return tangents;
}

void expect_valid_frames(const engine::Mesh& m, const std::string& what) {
    ASSERT_EQ(m.tangents.size(), m.positions.size()) << what;
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const glm::vec3 t(m.tangents[i]);
        ASSERT_TRUE(std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.z))
            << what << " vertex " << i;
        EXPECT_NEAR(glm::length(t), 1.0f, 1e-6f) << what << " vertex " << i;
        EXPECT_NEAR(glm::dot(t, m.normals[i]), 0.0f, 1e-6f) << what << " vertex " << i;
        EXPECT_TRUE(m.tangents[i].w == 1.0f || m.tangents[i].w == -1.0f) << what << " vertex " << i;
    }
}

TEST(StressGltf, DegenerateTangentsAreRefusedNamingTheVertex) {
    const ScratchDir dir;
    const engine::Mesh plane = engine::make_plane(2.0f, 2);
    ASSERT_EQ(plane.positions.size(), 9u);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    // glTF's normal here is +y. "close": a sine of 0.9e-3 to it, under the loader's 1e-3.
    const float close = 0.9e-3f;
    const std::array<std::pair<const char*, glm::vec4>, 7> cases{{
        {"zero", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f)},
        {"along", glm::vec4(0.0f, 1.0f, 0.0f, 1.0f)},
        {"against", glm::vec4(0.0f, -1.0f, 0.0f, -1.0f)},
        {"close", glm::vec4(close, std::sqrt(1.0f - close * close), 0.0f, 1.0f)},
        {"nan", glm::vec4(nan, 0.0f, 0.0f, 1.0f)},
        {"inf", glm::vec4(1.0f, inf, 0.0f, 1.0f)},
        {"nan-w", glm::vec4(1.0f, 0.0f, 0.0f, nan)},
    }};
    for (const auto& [name, tangent] : cases) {
        const fs::path file =
            write_gltf(dir / (std::string(name) + ".gltf"), plane, tangents_with(plane, tangent));
        try {
            (void)engine::load_gltf(file);
            ADD_FAILURE() << name << ": no error";
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find(file.string()), std::string::npos) << what;
            EXPECT_NE(what.find("accessor 4 (mesh 'patch' primitive 0 TANGENT)"), std::string::npos) << what;
            // Non-finite values are caught where the accessor is read (element = vertex), degenerate
            // directions after the transform into world space.
            const bool finite = std::isfinite(tangent.x + tangent.y + tangent.z + tangent.w);
            EXPECT_NE(what.find(finite ? "vertex 4 " : "element 4"), std::string::npos) << what;
        }
    }
}

// A zero file normal is refused naming the vertex (docs/meshes.md "File normals").
TEST(StressGltf, ZeroNormalIsRefusedNamingTheVertex) {
    const ScratchDir dir;
    engine::Mesh plane = engine::make_plane(2.0f, 2);
    plane.normals[3] = glm::vec3(0.0f);
    const fs::path file = write_gltf(dir / "zero-normal.gltf", plane, {});
    try {
        (void)engine::load_gltf(file);
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(file.string()), std::string::npos) << what;
        EXPECT_NE(what.find("NORMAL): vertex 3 has a zero normal"), std::string::npos) << what;
    }
}

TEST(StressGltf, NearDegenerateAndGeneratedTangentsLoadToValidFrames) {
    const ScratchDir dir;
    const engine::Mesh plane = engine::make_plane(2.0f, 2);
    // A sine of 1.1e-3 to the normal, over the loader's 1e-3: accepted, made orthogonal (+x).
    const float off = 1.1e-3f;
    const engine::Mesh close = engine::load_gltf(
        write_gltf(dir / "close.gltf", plane,
                   tangents_with(plane, glm::vec4(off, std::sqrt(1.0f - off * off), 0.0f, 1.0f))));
    expect_valid_frames(close, "close");
    EXPECT_GT(close.tangents[4].x, 0.999999f);
    // Tiny but valid: 1e-30 long (its square underflows in float).
    const engine::Mesh tiny = engine::load_gltf(
        write_gltf(dir / "tiny.gltf", plane, tangents_with(plane, glm::vec4(1e-30f, 0.0f, 0.0f, 1.0f))));
    expect_valid_frames(tiny, "tiny");
    EXPECT_EQ(glm::vec3(tiny.tangents[4]), glm::vec3(1.0f, 0.0f, 0.0f));
    // Without TANGENT: generated from the uvs, along +u.
    const engine::Mesh generated = engine::load_gltf(write_gltf(dir / "generated.gltf", plane, {}));
    expect_valid_frames(generated, "generated");
    for (const glm::vec4& t : generated.tangents) {
        EXPECT_GT(t.x, 0.999999f);
    }
}

class StressGltfRender : public VulkanTest {};

// The accepted files of the previous test, rendered at 64 x 48 into RGBA16F with fur on: no NaN or
// infinite texel.
TEST_F(StressGltfRender, NearDegenerateAndGeneratedFramesRenderFinite) {
    const ScratchDir dir;
    const engine::Mesh plane = engine::make_plane(2.0f, 2);
    const float off = 1.1e-3f;
    const std::vector<engine::Mesh> meshes{
        engine::load_gltf(
            write_gltf(dir / "close.gltf", plane,
                       tangents_with(plane, glm::vec4(off, std::sqrt(1.0f - off * off), 0.0f, 1.0f)))),
        engine::load_gltf(write_gltf(dir / "generated.gltf", plane, {}))};

    bake::BakeResult bake = blank_bake({8, 8, 4}, 3, 0.5f);
    const uint64_t voxels = bake.config.voxel_count();
    for (uint64_t v = 0; v < voxels; ++v) {
        float* lobe = &bake.lobes[v * bake.config.lobe_floats()];
        lobe[0] = 1.0f;
        for (uint32_t l = 1; l < 3; ++l) {
            lobe[1 + 4 * (l - 1)] = 0.5f;
            lobe[4 + 4 * (l - 1)] = 1.0f; // axis +z
        }
    }
    const engine::FurAsset fur(ctx(), bake);
    constexpr uint32_t width = 64;
    constexpr uint32_t height = 48;
    engine::ShellRenderer renderer(ctx(), VK_FORMAT_R16G16B16A16_SFLOAT, VK_FORMAT_D32_SFLOAT);
    engine::OffscreenTarget target(ctx(), width, height, VK_FORMAT_R16G16B16A16_SFLOAT);
    for (size_t m = 0; m < meshes.size(); ++m) {
        const engine::MeshGpu gpu_mesh(ctx(), meshes[m]);
        const engine::Frame frame = orbit_frame(gpu_mesh, width, height, 3, 0.1f, glm::vec2(4.0f));
        const std::vector<std::byte> image =
            engine::render_to_image(ctx(), renderer, target, gpu_mesh, fur, frame);
        ASSERT_EQ(image.size(), size_t(width) * height * 8);
        EXPECT_EQ(first_non_finite_half(image), -1) << "mesh " << m;
        // Something was drawn: some alpha above 0.
        size_t covered = 0;
        for (size_t i = 0; i < size_t(width) * height; ++i) {
            uint16_t alpha = 0;
            std::memcpy(&alpha, image.data() + i * 8 + 6, 2);
            covered += alpha != 0 ? 1 : 0;
        }
        EXPECT_GT(covered, size_t(width) * height / 10) << "mesh " << m;
    }
}

} // namespace
} // namespace pelt::test
