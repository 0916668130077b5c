// Tests of the glTF accessor reader (engine/src/gltf_accessor.cpp) and of the glTF builder the loader's
// tests write their files with (tests/support/gltf_builder.h): every storage each semantic accepts
// against values worked out by hand, sparse accessors, the refusals, required extensions, and files
// compressed here with meshoptimizer's and draco's encoders read back.
#include "gltf_accessor.h"

#include <gtest/gtest.h>

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <meshoptimizer.h>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "pelt/engine/mesh.h"
#include "support/gltf_builder.h"
#include "support/scratch_dir.h"

namespace {

namespace fs = std::filesystem;
namespace gltf = pelt::engine::gltf;
using gltf::Semantic;
using pelt::test::bytes_of;
using pelt::test::error_of;
using pelt::test::GltfBuilder;

constexpr int kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125,
              kFloat = 5126;

// Loads as the mesh loader does: tinygltf through load_model, then the extension check and decoding.
tinygltf::Model load(const fs::path& path) {
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int,
                             const unsigned char*, int, void*) { return true; },
                          nullptr);
    tinygltf::Model model;
    const std::string file = "'" + path.string() + "'";
    gltf::load_model(loader, model, path, file);
    gltf::check_required_extensions(model, file);
    gltf::decode_compression(model, file);
    return model;
}

std::string file_of(const fs::path& path) {
    return "'" + path.string() + "'";
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

// ---------------------------------------------------------------------------------------------------------
// The builder

// One triangle with uvs, as the builder's simplest document.
GltfBuilder triangle() {
    GltfBuilder b;
    const int position = b.add_vec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    const int uv = b.add_vec2({{0, 0}, {1, 0}, {0, 1}});
    const int indices = b.add_indices({0, 1, 2}, kUnsignedShort);
    const int mesh = b.add_mesh(
        {{"attributes", {{"POSITION", position}, {"TEXCOORD_0", uv}}}, {"indices", indices}}, "tri");
    b.add_node({{"mesh", mesh}});
    return b;
}

TEST(GltfBuilder, Base64MatchesRfc4648) {
    const auto encode = [](const std::string& s) {
        return pelt::test::base64(std::as_bytes(std::span<const char>(s.data(), s.size())));
    };
    EXPECT_EQ(encode(""), "");
    EXPECT_EQ(encode("f"), "Zg==");
    EXPECT_EQ(encode("fo"), "Zm8=");
    EXPECT_EQ(encode("foo"), "Zm9v");
    EXPECT_EQ(encode("foob"), "Zm9vYg==");
    EXPECT_EQ(encode("fooba"), "Zm9vYmE=");
    EXPECT_EQ(encode("foobar"), "Zm9vYmFy");
}

TEST(GltfBuilder, TriangleLoadsAsGltfAndGlb) {
    const pelt::test::ScratchDir dir;
    const GltfBuilder b = triangle();
    for (const auto& path : {b.write_gltf(dir / "tri.gltf"), b.write_glb(dir / "tri.glb")}) {
        SCOPED_TRACE(path.string());
        const pelt::engine::Mesh mesh = pelt::engine::load_gltf(path);
        ASSERT_EQ(mesh.positions.size(), 3u);
        ASSERT_EQ(mesh.indices, (std::vector<uint32_t>{0, 1, 2}));
        // glTF +y up becomes Pelt +z up: (x, y, z) -> (x, -z, y).
        EXPECT_EQ(mesh.positions[1], glm::vec3(1, 0, 0));
        EXPECT_EQ(mesh.positions[2], glm::vec3(0, 0, 1));
        EXPECT_EQ(mesh.uvs[1], glm::vec2(1, 0));
    }
}

TEST(GltfBuilder, PngImageIsStoredInAView) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b = triangle();
    const int image = b.add_png_image(2, 1, {255, 0, 0, 255, 0, 255, 0, 128});
    EXPECT_EQ(image, 0);
    const nlohmann::json& entry = b.json()["images"][0];
    EXPECT_EQ(entry["mimeType"], "image/png");
    const nlohmann::json& view = b.json()["bufferViews"][entry["bufferView"].get<int>()];
    const size_t offset = view["byteOffset"];
    ASSERT_GE(b.buffer().size(), offset + 8);
    EXPECT_EQ(std::memcmp(b.buffer().data() + offset, "\x89PNG\r\n\x1a\n", 8), 0);
    // tinygltf decodes it (its own stb_image) to the pixels written.
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string error, warning;
    ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &error, &warning, b.write_glb(dir / "png.glb").string()))
        << error;
    ASSERT_EQ(model.images.size(), 1u);
    EXPECT_EQ(model.images[0].width, 2);
    EXPECT_EQ(model.images[0].height, 1);
    EXPECT_EQ(model.images[0].image, (std::vector<unsigned char>{255, 0, 0, 255, 0, 255, 0, 128}));
}

// ---------------------------------------------------------------------------------------------------------
// Storages

struct Storage {
    int component_type;
    bool normalized;
};

// Four raw component values per storage and what glTF 2.0 (3.11) makes of them, worked out by hand:
// signed normalized c / (2^(n-1) - 1) clamped at -1, unsigned normalized c / (2^n - 1).
struct StorageCase {
    Storage storage;
    std::vector<double> raw;
    std::vector<float> expected;
};

const std::vector<StorageCase>& storage_cases() {
    static const std::vector<StorageCase> cases = {
        {{kFloat, false}, {1.5, -2.25, 0.0, 3e5}, {1.5f, -2.25f, 0.0f, 3e5f}},
        {{kByte, true}, {127, -128, 64, -1}, {1.0f, -1.0f, 0.503937f, -0.00787402f}},
        {{kByte, false}, {-5, 7, 127, -128}, {-5.0f, 7.0f, 127.0f, -128.0f}},
        {{kUnsignedByte, true}, {255, 0, 128, 1}, {1.0f, 0.0f, 0.501961f, 0.00392157f}},
        {{kUnsignedByte, false}, {200, 0, 255, 3}, {200.0f, 0.0f, 255.0f, 3.0f}},
        {{kShort, true}, {32767, -32768, -16384, 1}, {1.0f, -1.0f, -0.500015f, 3.05185e-05f}},
        {{kShort, false}, {-300, 32767, -32768, 5}, {-300.0f, 32767.0f, -32768.0f, 5.0f}},
        {{kUnsignedShort, true}, {65535, 0, 32768, 1}, {1.0f, 0.0f, 0.500008f, 1.5259e-05f}},
        {{kUnsignedShort, false}, {60000, 0, 1, 65535}, {60000.0f, 0.0f, 1.0f, 65535.0f}},
    };
    return cases;
}

// `values` stored as `component_type`.
std::vector<std::byte> encode(int component_type, const std::vector<double>& values) {
    std::vector<std::byte> out;
    const auto put = [&out](auto v) {
        const auto* p = reinterpret_cast<const std::byte*>(&v);
        out.insert(out.end(), p, p + sizeof(v));
    };
    for (double v : values) {
        switch (component_type) {
        case kByte:
            put(int8_t(v));
            break;
        case kUnsignedByte:
            put(uint8_t(v));
            break;
        case kShort:
            put(int16_t(v));
            break;
        case kUnsignedShort:
            put(uint16_t(v));
            break;
        case kUnsignedInt:
            put(uint32_t(v));
            break;
        default:
            put(float(v));
        }
    }
    return out;
}

int components_of(const std::string& type) {
    return type == "SCALAR" ? 1 : type == "VEC2" ? 2 : type == "VEC3" ? 3 : type == "VEC4" ? 4 : 16;
}

// What glTF 2.0 and KHR_mesh_quantization allow, restated from the specifications for the test.
struct SemanticRule {
    Semantic semantic;
    const char* name;
    std::vector<std::string> types;
    // Per type (one list for all types, or one per type).
    std::vector<std::vector<Storage>> storages;
};

const std::vector<SemanticRule>& semantic_rules() {
    const std::vector<Storage> all = {
        {kFloat, false},        {kByte, false},          {kByte, true},
        {kUnsignedByte, false}, {kUnsignedByte, true},   {kShort, false},
        {kShort, true},         {kUnsignedShort, false}, {kUnsignedShort, true}};
    const std::vector<Storage> unit = {{kFloat, false}, {kByte, true}, {kShort, true}};
    const std::vector<Storage> unsigned_unit = {
        {kFloat, false}, {kUnsignedByte, true}, {kUnsignedShort, true}};
    const std::vector<Storage> float_only = {{kFloat, false}};
    const std::vector<Storage> rotation = {
        {kFloat, false}, {kByte, true}, {kUnsignedByte, true}, {kShort, true}, {kUnsignedShort, true}};
    static const std::vector<SemanticRule> rules = {
        {Semantic::position, "POSITION", {"VEC3"}, {all}},
        {Semantic::normal, "NORMAL", {"VEC3"}, {unit}},
        {Semantic::tangent, "TANGENT", {"VEC4"}, {unit}},
        {Semantic::texcoord, "TEXCOORD", {"VEC2"}, {all}},
        {Semantic::color, "COLOR", {"VEC3", "VEC4"}, {unsigned_unit}},
        {Semantic::weights, "WEIGHTS", {"VEC4"}, {unsigned_unit}},
        {Semantic::animation_input, "animation input", {"SCALAR"}, {float_only}},
        {Semantic::animation_output,
         "animation output",
         {"SCALAR", "VEC3", "VEC4"},
         {rotation, float_only, rotation}},
        {Semantic::inverse_bind_matrices, "inverse bind matrices", {"MAT4"}, {float_only}},
    };
    return rules;
}

bool contains(const std::vector<Storage>& list, Storage s) {
    for (const Storage& t : list) {
        if (t.component_type == s.component_type && t.normalized == s.normalized) {
            return true;
        }
    }
    return false;
}

TEST(GltfAccessor, ConvertsEveryAllowedStorageOfEverySemantic) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    struct Expected {
        int accessor;
        const SemanticRule* rule;
        std::string type;
        const StorageCase* storage;
    };
    std::vector<Expected> expected;
    constexpr size_t kCount = 3;
    for (const SemanticRule& rule : semantic_rules()) {
        for (size_t t = 0; t < rule.types.size(); ++t) {
            const std::vector<Storage>& allowed = rule.storages[rule.storages.size() == 1 ? 0 : t];
            for (const StorageCase& c : storage_cases()) {
                if (!contains(allowed, c.storage)) {
                    continue;
                }
                const size_t n = kCount * size_t(components_of(rule.types[t]));
                std::vector<double> raw(n);
                for (size_t i = 0; i < n; ++i) {
                    raw[i] = c.raw[i % c.raw.size()];
                }
                const int view = b.add_view(encode(c.storage.component_type, raw));
                const int accessor = b.add_accessor(view, c.storage.component_type, kCount, rule.types[t],
                                                    c.storage.normalized);
                expected.push_back({accessor, &rule, rule.types[t], &c});
            }
        }
    }
    const fs::path path = b.write_gltf(dir / "storages.gltf");
    const tinygltf::Model model = load(path);
    for (const Expected& e : expected) {
        SCOPED_TRACE(std::string(e.rule->name) + " " + e.type + " component type " +
                     std::to_string(e.storage->storage.component_type) +
                     (e.storage->storage.normalized ? " normalized" : ""));
        const gltf::Floats floats =
            gltf::read_floats(model, e.accessor, e.rule->semantic, file_of(path), "test");
        ASSERT_EQ(floats.components, uint32_t(components_of(e.type)));
        ASSERT_EQ(floats.count, kCount);
        ASSERT_EQ(floats.values.size(), kCount * floats.components);
        for (size_t i = 0; i < floats.values.size(); ++i) {
            const float want = e.storage->expected[i % e.storage->expected.size()];
            EXPECT_NEAR(floats.values[i], want, 1e-6f * std::max(1.0f, std::abs(want))) << "value " << i;
        }
    }
    EXPECT_EQ(expected.size(), 9u + 3 + 3 + 9 + 3 * 2 + 3 + 1 + (5 + 1 + 5) + 1);
}

TEST(GltfAccessor, RefusesStoragesAndTypesTheSemanticDoesNotAllow) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    std::vector<Storage> candidates;
    for (const StorageCase& c : storage_cases()) {
        candidates.push_back(c.storage);
    }
    // Never allowed for floats: UNSIGNED_INT, and normalized FLOAT (glTF forbids normalized on both).
    candidates.insert(candidates.end(), {{kUnsignedInt, false}, {kUnsignedInt, true}, {kFloat, true}});
    struct Refused {
        int accessor;
        Semantic semantic;
        std::string expected_part;
    };
    std::vector<Refused> refused;
    const int view = b.add_view(std::vector<std::byte>(16 * 4 * 4));
    for (const SemanticRule& rule : semantic_rules()) {
        for (size_t t = 0; t < rule.types.size(); ++t) {
            const std::vector<Storage>& allowed = rule.storages[rule.storages.size() == 1 ? 0 : t];
            for (const Storage& s : candidates) {
                if (!contains(allowed, s)) {
                    refused.push_back({b.add_accessor(view, s.component_type, 1, rule.types[t], s.normalized),
                                       rule.semantic, std::string("; expected for ") + rule.name});
                }
            }
        }
        for (const char* type : {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT4"}) {
            if (std::find(rule.types.begin(), rule.types.end(), type) == rule.types.end()) {
                refused.push_back({b.add_accessor(view, kFloat, 1, type), rule.semantic,
                                   std::string("has type ") + type + "; expected "});
            }
        }
    }
    const fs::path path = b.write_gltf(dir / "refused.gltf");
    const tinygltf::Model model = load(path);
    for (const Refused& r : refused) {
        const std::string message = error_of(
            [&] { gltf::read_floats(model, r.accessor, r.semantic, file_of(path), "mesh 'm' primitive 0"); });
        EXPECT_CONTAINS(message, file_of(path) + ": accessor " + std::to_string(r.accessor) +
                                     " (mesh 'm' primitive 0)");
        EXPECT_CONTAINS(message, r.expected_part);
    }
    // One message in full: what is stored and the whole list of what is allowed.
    const int normal = b.add_accessor(view, kUnsignedByte, 1, "VEC3", true);
    const fs::path again = b.write_gltf(dir / "normal.gltf");
    EXPECT_EQ(
        error_of([&] { gltf::read_floats(load(again), normal, Semantic::normal, "'n.gltf'", "NORMAL"); }),
        "'n.gltf': accessor " + std::to_string(normal) +
            " (NORMAL) stores normalized UNSIGNED_BYTE; expected for NORMAL VEC3 one of: FLOAT, normalized "
            "BYTE, normalized SHORT");
}

TEST(GltfAccessor, ReadsIndicesAndJointsAsIntegers) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    const int i8 = b.add_indices({0, 255, 7}, kUnsignedByte);
    const int i16 = b.add_indices({65535, 1, 300}, kUnsignedShort);
    const int i32 = b.add_indices({70000, 0, 4000000000u}, kUnsignedInt);
    const int j8 = b.add_joints({{0, 1, 2, 255}, {9, 8, 7, 6}}, kUnsignedByte);
    const int j16 = b.add_joints({{0, 1000, 2, 65535}}, kUnsignedShort);
    const int j32 = b.add_accessor(b.add_view(encode(kUnsignedInt, {1, 2, 3, 4})), kUnsignedInt, 1, "VEC4");
    const int normalized =
        b.add_accessor(b.add_view(encode(kUnsignedShort, {1})), kUnsignedShort, 1, "SCALAR", true);
    const int signed_index = b.add_accessor(b.add_view(encode(kShort, {1})), kShort, 1, "SCALAR");
    const fs::path path = b.write_glb(dir / "ints.glb");
    const tinygltf::Model model = load(path);
    const std::string file = file_of(path);
    EXPECT_EQ(gltf::read_uints(model, i8, Semantic::indices, file, "i", 1),
              (std::vector<uint32_t>{0, 255, 7}));
    EXPECT_EQ(gltf::read_uints(model, i16, Semantic::indices, file, "i", 1),
              (std::vector<uint32_t>{65535, 1, 300}));
    EXPECT_EQ(gltf::read_uints(model, i32, Semantic::indices, file, "i", 1),
              (std::vector<uint32_t>{70000, 0, 4000000000u}));
    EXPECT_EQ(gltf::read_uints(model, j8, Semantic::joints, file, "j", 4),
              (std::vector<uint32_t>{0, 1, 2, 255, 9, 8, 7, 6}));
    EXPECT_EQ(gltf::read_uints(model, j16, Semantic::joints, file, "j", 4),
              (std::vector<uint32_t>{0, 1000, 2, 65535}));
    EXPECT_CONTAINS(
        error_of([&] { gltf::read_uints(model, j32, Semantic::joints, file, "JOINTS_0", 4); }),
        "(JOINTS_0) stores UNSIGNED_INT; expected for JOINTS VEC4 one of: UNSIGNED_BYTE, UNSIGNED_SHORT");
    EXPECT_CONTAINS(error_of([&] { gltf::read_uints(model, normalized, Semantic::indices, file, "i", 1); }),
                    "stores normalized UNSIGNED_SHORT; expected for indices SCALAR one of: UNSIGNED_BYTE, "
                    "UNSIGNED_SHORT, UNSIGNED_INT");
    EXPECT_CONTAINS(error_of([&] { gltf::read_uints(model, signed_index, Semantic::indices, file, "i", 1); }),
                    "stores SHORT");
    EXPECT_CONTAINS(error_of([&] { gltf::read_uints(model, j8, Semantic::indices, file, "i", 1); }),
                    "has type VEC4; expected SCALAR for indices");
    EXPECT_CONTAINS(error_of([&] { gltf::read_uints(model, i8, Semantic::position, file, "p", 3); }),
                    "read_floats");
    EXPECT_CONTAINS(error_of([&] { gltf::read_floats(model, i8, Semantic::indices, file, "p"); }),
                    "read_uints");
}

TEST(GltfAccessor, HonoursByteStrideAndOffsets) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    // Interleaved: position (3 floats), then a quantized uv (2 unsigned shorts) and 4 bytes of padding, 24
    // bytes per vertex; the view itself starts after 8 bytes of something else.
    std::vector<std::byte> bytes(8);
    for (int v = 0; v < 3; ++v) {
        const std::vector<std::byte> p = encode(kFloat, {double(v), double(10 * v), -1.0});
        const std::vector<std::byte> uv = encode(kUnsignedShort, {double(v * 1000), 65535.0});
        bytes.insert(bytes.end(), p.begin(), p.end());
        bytes.insert(bytes.end(), uv.begin(), uv.end());
        bytes.insert(bytes.end(), 8, std::byte{0xff}); // 12 + 4 + 8 = 24
    }
    const int view = b.add_view(bytes, 24);
    const int position = b.add_accessor(view, kFloat, 3, "VEC3", false, 8);
    const int uv = b.add_accessor(view, kUnsignedShort, 3, "VEC2", true, 20);
    const fs::path path = b.write_gltf(dir / "stride.gltf");
    const tinygltf::Model model = load(path);
    const gltf::Floats p = gltf::read_floats(model, position, Semantic::position, file_of(path), "p");
    EXPECT_EQ(p.values, (std::vector<float>{0, 0, -1, 1, 10, -1, 2, 20, -1}));
    const gltf::Floats t = gltf::read_floats(model, uv, Semantic::texcoord, file_of(path), "t");
    EXPECT_EQ(t.values, (std::vector<float>{0.0f, 1.0f, 1000.0f / 65535.0f, 1.0f, 2000.0f / 65535.0f, 1.0f}));
}

TEST(GltfAccessor, RefusesWhatLiesOutsideItsViewOrBuffer) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    const int view = b.add_view(encode(kFloat, std::vector<double>(9, 1.0))); // 36 bytes
    const int too_many = b.add_accessor(view, kFloat, 4, "VEC3");
    const int offset_past = b.add_accessor(view, kFloat, 3, "VEC3", false, 4);
    const int fits = b.add_accessor(view, kFloat, 3, "VEC3");
    const int strided =
        b.add_accessor(b.add_view(encode(kFloat, std::vector<double>(9, 1.0)), 8), kFloat, 1, "VEC3");
    const int missing_view = b.add_accessor(40, kFloat, 1, "VEC3");
    const int long_view = b.add_view(encode(kFloat, {1, 2, 3}));
    b.json()["bufferViews"][long_view]["byteLength"] = 4096; // beyond buffer 0
    const int past_buffer = b.add_accessor(long_view, kFloat, 1, "VEC3");
    const fs::path path = b.write_glb(dir / "bounds.glb");
    const tinygltf::Model model = load(path);
    const std::string file = file_of(path);
    const auto error = [&](int accessor) {
        return error_of([&] { gltf::read_floats(model, accessor, Semantic::position, file, "POSITION"); });
    };
    EXPECT_EQ(error(too_many),
              file + ": accessor " + std::to_string(too_many) +
                  " (POSITION): 4 elements of 12 bytes every 12 bytes from byteOffset 0 reach past "
                  "the end of buffer view 0 (36 bytes)");
    EXPECT_CONTAINS(error(offset_past), "from byteOffset 4 reach past the end of buffer view 0");
    EXPECT_EQ(gltf::read_floats(model, fits, Semantic::position, file, "p").values.size(), 9u);
    EXPECT_CONTAINS(error(strided), "byteStride 8 of buffer view 1 is smaller than an element (12 bytes)");
    EXPECT_CONTAINS(error(missing_view), "names buffer view 40, which does not exist");
    EXPECT_CONTAINS(error(past_buffer),
                    "buffer view " + std::to_string(long_view) +
                        " (4096 bytes from byteOffset 72) reaches past the end of buffer 0");
    EXPECT_CONTAINS(error(1000), "accessor 1000 (POSITION) does not exist");
}

TEST(GltfAccessor, RefusesCountsOverTheLimitBeforeAllocating) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    const size_t over = gltf::kMaxAccessorElements + 1;
    const int zeros = b.add_accessor(-1, kFloat, over, "VEC3");
    const int stored = b.add_accessor(b.add_view(encode(kFloat, {1, 2, 3})), kFloat, over, "VEC3");
    const int at_limit_stored = b.add_accessor(0, kFloat, gltf::kMaxAccessorElements, "VEC3");
    const int indices = b.add_accessor(0, kUnsignedInt, size_t(1) << 40, "SCALAR");
    const fs::path path = b.write_gltf(dir / "limit.gltf");
    const tinygltf::Model model = load(path);
    const std::string file = file_of(path);
    EXPECT_EQ(gltf::kMaxAccessorElements, 67108864u);
    EXPECT_EQ(error_of([&] { gltf::read_floats(model, zeros, Semantic::position, file, "POSITION"); }),
              file + ": accessor 0 (POSITION) has 67108865 elements; at most 67108864 (2^26) are accepted");
    EXPECT_CONTAINS(error_of([&] { gltf::read_floats(model, stored, Semantic::position, file, "POSITION"); }),
                    "has 67108865 elements; at most 67108864");
    // At the limit, the 12 bytes present do not hold what the header claims: refused without allocating.
    EXPECT_CONTAINS(
        error_of([&] { gltf::read_floats(model, at_limit_stored, Semantic::position, file, "p"); }),
        "67108864 elements of 12 bytes every 12 bytes from byteOffset 0 reach past the end");
    EXPECT_CONTAINS(error_of([&] { gltf::read_uints(model, indices, Semantic::indices, file, "i", 1); }),
                    "has 1099511627776 elements; at most 67108864");
}

TEST(GltfAccessor, RefusesNanAndInfinityNamingTheElement) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const int with_nan = b.add_vec2({{0, 0}, {1, nan}});
    const int with_inf = b.add_floats({0, 1, 2, -inf});
    // A sparse value brings the infinity into an accessor without a view.
    const int sparse = b.add_accessor(
        -1, kFloat, 5, "SCALAR", false, 0,
        {{"sparse",
          {{"count", 1},
           {"indices",
            {{"bufferView", b.add_view(encode(kUnsignedByte, {3}))}, {"componentType", kUnsignedByte}}},
           {"values", {{"bufferView", b.add_view(bytes_of(std::vector<float>{inf}))}}}}}});
    const fs::path path = b.write_gltf(dir / "nan.gltf");
    const tinygltf::Model model = load(path);
    const std::string file = file_of(path);
    EXPECT_EQ(
        error_of([&] {
            gltf::read_floats(model, with_nan, Semantic::texcoord, file, "mesh 'm' primitive 0 TEXCOORD_0");
        }),
        file + ": accessor 0 (mesh 'm' primitive 0 TEXCOORD_0) holds a NaN or infinite value at element 1");
    EXPECT_CONTAINS(
        error_of([&] { gltf::read_floats(model, with_inf, Semantic::animation_input, file, "input"); }),
        "holds a NaN or infinite value at element 3");
    EXPECT_CONTAINS(
        error_of([&] { gltf::read_floats(model, sparse, Semantic::animation_input, file, "input"); }),
        "holds a NaN or infinite value at element 3");
}

// ---------------------------------------------------------------------------------------------------------
// Sparse accessors

// A sparse object: indices as `index_type` and float values, each in a view of their own.
nlohmann::json sparse_of(GltfBuilder& b, const std::vector<double>& indices, int index_type,
                         const std::vector<float>& values) {
    return {{"sparse",
             {{"count", indices.size()},
              {"indices",
               {{"bufferView", b.add_view(encode(index_type, indices))}, {"componentType", index_type}}},
              {"values", {{"bufferView", b.add_view(bytes_of(values))}}}}}};
}

TEST(GltfAccessor, AppliesSparseValuesOverStoredDataAndOverZeros) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    const std::vector<glm::vec3> base = {{1, 1, 1}, {2, 2, 2}, {3, 3, 3}, {4, 4, 4}};
    const int stored = b.add_accessor(b.add_view(bytes_of(base)), kFloat, 4, "VEC3", false, 0,
                                      sparse_of(b, {1, 3}, kUnsignedShort, {9, 8, 7, 6, 5, 4}));
    const int zeros = b.add_accessor(-1, kFloat, 4, "VEC3", false, 0,
                                     sparse_of(b, {0, 2}, kUnsignedInt, {1, 2, 3, -4, -5, -6}));
    const int plain_zeros = b.add_accessor(-1, kFloat, 2, "VEC2");
    // Sparse indices into a quantized accessor: values stored like the accessor (normalized unsigned byte).
    const int quantized = b.add_accessor(
        b.add_view(encode(kUnsignedByte, {0, 0, 0, 0})), kUnsignedByte, 2, "VEC2", true, 0,
        {{"sparse",
          {{"count", 1},
           {"indices",
            {{"bufferView", b.add_view(encode(kUnsignedByte, {1}))}, {"componentType", kUnsignedByte}}},
           {"values", {{"bufferView", b.add_view(encode(kUnsignedByte, {255, 51}))}}}}}});
    // And into integers.
    const int indices = b.add_accessor(
        b.add_view(encode(kUnsignedShort, {0, 1, 2, 3})), kUnsignedShort, 4, "SCALAR", false, 0,
        {{"sparse",
          {{"count", 2},
           {"indices",
            {{"bufferView", b.add_view(encode(kUnsignedByte, {0, 3}))}, {"componentType", kUnsignedByte}}},
           {"values", {{"bufferView", b.add_view(encode(kUnsignedShort, {70, 71}))}}}}}});
    const int joints = b.add_accessor(
        -1, kUnsignedByte, 2, "VEC4", false, 0,
        {{"sparse",
          {{"count", 1},
           {"indices",
            {{"bufferView", b.add_view(encode(kUnsignedByte, {1}))}, {"componentType", kUnsignedByte}}},
           {"values", {{"bufferView", b.add_view(encode(kUnsignedByte, {4, 3, 2, 1}))}}}}}});
    const fs::path path = b.write_glb(dir / "sparse.glb");
    const tinygltf::Model model = load(path);
    const std::string file = file_of(path);
    EXPECT_EQ(gltf::read_floats(model, stored, Semantic::position, file, "p").values,
              (std::vector<float>{1, 1, 1, 9, 8, 7, 3, 3, 3, 6, 5, 4}));
    EXPECT_EQ(gltf::read_floats(model, zeros, Semantic::animation_output, file, "p").values,
              (std::vector<float>{1, 2, 3, 0, 0, 0, -4, -5, -6, 0, 0, 0}));
    EXPECT_EQ(gltf::read_floats(model, plain_zeros, Semantic::texcoord, file, "t").values,
              std::vector<float>(4, 0.0f));
    EXPECT_EQ(gltf::read_floats(model, quantized, Semantic::texcoord, file, "t").values,
              (std::vector<float>{0.0f, 0.0f, 1.0f, 0.2f}));
    EXPECT_EQ(gltf::read_uints(model, indices, Semantic::indices, file, "i", 1),
              (std::vector<uint32_t>{70, 1, 2, 71}));
    EXPECT_EQ(gltf::read_uints(model, joints, Semantic::joints, file, "j", 4),
              (std::vector<uint32_t>{0, 0, 0, 0, 4, 3, 2, 1}));
}

TEST(GltfAccessor, RefusesBrokenSparseAccessors) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b;
    const int repeated =
        b.add_accessor(-1, kFloat, 4, "SCALAR", false, 0, sparse_of(b, {1, 1}, kUnsignedByte, {1, 2}));
    const int decreasing =
        b.add_accessor(-1, kFloat, 4, "SCALAR", false, 0, sparse_of(b, {2, 1}, kUnsignedByte, {1, 2}));
    const int out_of_range =
        b.add_accessor(-1, kFloat, 4, "SCALAR", false, 0, sparse_of(b, {0, 4}, kUnsignedShort, {1, 2}));
    const int too_many =
        b.add_accessor(-1, kFloat, 1, "SCALAR", false, 0, sparse_of(b, {0, 1}, kUnsignedByte, {1, 2}));
    nlohmann::json short_values = sparse_of(b, {0, 1}, kUnsignedByte, {1});
    const int values_past = b.add_accessor(-1, kFloat, 4, "SCALAR", false, 0, short_values);
    nlohmann::json signed_indices = sparse_of(b, {0}, kUnsignedByte, {1});
    signed_indices["sparse"]["indices"]["componentType"] = kByte;
    const int bad_index_type = b.add_accessor(-1, kFloat, 4, "SCALAR", false, 0, signed_indices);
    const fs::path path = b.write_gltf(dir / "sparse.gltf");
    const tinygltf::Model model = load(path);
    const std::string file = file_of(path);
    const auto error = [&](int accessor) {
        return error_of(
            [&] { gltf::read_floats(model, accessor, Semantic::animation_input, file, "input"); });
    };
    EXPECT_EQ(error(repeated),
              file + ": accessor " + std::to_string(repeated) +
                  " (input): sparse index 1 (entry 1) does not follow 1; expected strictly increasing");
    EXPECT_CONTAINS(error(decreasing),
                    "sparse index 1 (entry 1) does not follow 2; expected strictly increasing");
    EXPECT_CONTAINS(error(out_of_range),
                    "sparse index 4 (entry 1) is out of range; expected below the accessor's count (4)");
    EXPECT_CONTAINS(error(too_many), "sparse count 2; expected 1 to the accessor's count (1)");
    EXPECT_CONTAINS(error(values_past), "sparse values need 8 bytes from byteOffset 0 of buffer view");
    EXPECT_CONTAINS(
        error(bad_index_type),
        "sparse indices have component type BYTE; expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
}

TEST(GltfAccessor, LoadModelReadsExternalBuffersBesideTheFile) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b = triangle();
    b.use_extension("EXT_meshopt_compression", false); // rewritten JSON, relative uri still found
    std::ofstream(dir / "tri.bin", std::ios::binary)
        .write(reinterpret_cast<const char*>(b.buffer().data()), std::streamsize(b.buffer().size()));
    b.json()["buffers"][0]["uri"] = "tri.bin";
    b.json()["buffers"][0]["byteLength"] = b.buffer().size();
    b.json()["buffers"].push_back(
        {{"byteLength", 4}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
    const fs::path path = b.write_gltf(dir / "tri.gltf");
    const tinygltf::Model model = load(path);
    EXPECT_EQ(gltf::read_floats(model, 0, Semantic::position, file_of(path), "p").values,
              (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}));
    EXPECT_TRUE(model.buffers[1].data.empty()); // the fallback's placeholder byte is gone
    EXPECT_CONTAINS(error_of([&] { load(dir / "missing.gltf"); }), "missing.gltf': cannot be read");
}

// ---------------------------------------------------------------------------------------------------------
// Required extensions

TEST(GltfAccessor, RefusesRequiredExtensionsPeltDoesNotHandle) {
    const pelt::test::ScratchDir dir;
    GltfBuilder b = triangle();
    b.use_extension("KHR_mesh_quantization", true);
    b.use_extension("KHR_texture_transform", true);
    b.use_extension("KHR_materials_variants", false); // only used: ignorable
    EXPECT_NO_THROW(load(b.write_gltf(dir / "ok.gltf")));
    b.use_extension("KHR_materials_volume", true);
    const fs::path path = b.write_glb(dir / "volume.glb");
    EXPECT_EQ(error_of([&] { load(path); }),
              file_of(path) +
                  ": requires the glTF extension 'KHR_materials_volume', which Pelt does not support; "
                  "supported: EXT_meshopt_compression, KHR_draco_mesh_compression, "
                  "KHR_mesh_quantization, KHR_texture_transform");
}

// ---------------------------------------------------------------------------------------------------------
// EXT_meshopt_compression

// Views whose data lies compressed in buffer 0 and decompressed in a fallback buffer without uri.
struct MeshoptFile {
    GltfBuilder b;
    int fallback = -1;
    size_t fallback_size = 0;

    MeshoptFile() {
        b.use_extension("EXT_meshopt_compression", true);
        fallback = int(b.json()["buffers"].size());
        b.json()["buffers"].push_back(
            {{"byteLength", 0}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
    }

    // A view of `count` elements of `stride` bytes decoded from `compressed`; its index.
    int view(const std::vector<unsigned char>& compressed, size_t count, size_t stride,
             const std::string& mode, const std::string& filter = "NONE", bool with_stride = false) {
        const size_t offset = b.add_bytes(bytes_of(compressed));
        fallback_size = (fallback_size + 3) / 4 * 4;
        const int index =
            b.add_view_on(fallback, fallback_size, count * stride, with_stride ? int(stride) : 0);
        fallback_size += count * stride;
        b.json()["buffers"][fallback]["byteLength"] = fallback_size;
        nlohmann::json ext = {
            {"buffer", 0},          {"byteOffset", offset}, {"byteLength", compressed.size()},
            {"byteStride", stride}, {"count", count},       {"mode", mode}};
        if (filter != "NONE") {
            ext["filter"] = filter;
        }
        b.json()["bufferViews"][index]["extensions"]["EXT_meshopt_compression"] = ext;
        return index;
    }
};

template <typename T>
std::vector<unsigned char> encode_vertices(const std::vector<T>& v) {
    std::vector<unsigned char> out(meshopt_encodeVertexBufferBound(v.size(), sizeof(T)));
    out.resize(meshopt_encodeVertexBuffer(out.data(), out.size(), v.data(), v.size(), sizeof(T)));
    return out;
}

// A strip of quads: positions, uvs and normals on a bent sheet, and its triangles.
struct Sheet {
    std::vector<glm::vec3> positions, normals;
    std::vector<glm::vec2> uvs;
    std::vector<uint32_t> indices;
};

Sheet sheet(int columns) {
    Sheet s;
    for (int i = 0; i <= columns; ++i) {
        for (int j = 0; j <= 1; ++j) {
            const float u = float(i) / float(columns), v = float(j);
            s.positions.emplace_back(u, v, 0.25f * std::sin(3.0f * u));
            s.normals.push_back(glm::normalize(glm::vec3(-0.75f * std::cos(3.0f * u), 0.0f, 1.0f)));
            s.uvs.emplace_back(u, v);
        }
    }
    for (uint32_t i = 0; i < uint32_t(columns); ++i) {
        const uint32_t a = 2 * i, c = 2 * i + 2;
        s.indices.insert(s.indices.end(), {a, c, a + 1, a + 1, c, c + 1});
    }
    return s;
}

TEST(GltfAccessor, DecodesMeshoptViewsWithEveryModeAndFilter) {
    const pelt::test::ScratchDir dir;
    const Sheet s = sheet(40);
    const size_t n = s.positions.size();
    MeshoptFile f;
    const int positions = f.b.add_accessor(
        f.view(encode_vertices(s.positions), n, 12, "ATTRIBUTES", "NONE", true), kFloat, n, "VEC3", false, 0);
    const int uvs = f.b.add_accessor(f.view(encode_vertices(s.uvs), n, 8, "ATTRIBUTES"), kFloat, n, "VEC2");
    // Triangles (mode TRIANGLES) as 32-bit indices; the same as a sequence (mode INDICES) of 16-bit ones.
    std::vector<unsigned char> triangles(meshopt_encodeIndexBufferBound(s.indices.size(), n));
    triangles.resize(
        meshopt_encodeIndexBuffer(triangles.data(), triangles.size(), s.indices.data(), s.indices.size()));
    const int indices32 = f.b.add_accessor(f.view(triangles, s.indices.size(), 4, "TRIANGLES"), kUnsignedInt,
                                           s.indices.size(), "SCALAR");
    std::vector<unsigned char> sequence(meshopt_encodeIndexSequenceBound(s.indices.size(), n));
    sequence.resize(
        meshopt_encodeIndexSequence(sequence.data(), sequence.size(), s.indices.data(), s.indices.size()));
    const int indices16 = f.b.add_accessor(f.view(sequence, s.indices.size(), 2, "INDICES"), kUnsignedShort,
                                           s.indices.size(), "SCALAR");
    // Normals as 8-bit octahedral (x, y, z, w bytes), read as normalized BYTE VEC3 with stride 4.
    std::vector<float> normals4;
    for (const glm::vec3& v : s.normals) {
        normals4.insert(normals4.end(), {v.x, v.y, v.z, 0.0f});
    }
    std::vector<std::array<int8_t, 4>> oct(n);
    meshopt_encodeFilterOct(oct.data(), n, 4, 8, normals4.data());
    const int normals = f.b.add_accessor(f.view(encode_vertices(oct), n, 4, "ATTRIBUTES", "OCTAHEDRAL", true),
                                         kByte, n, "VEC3", true);
    // Rotations as 12-bit quaternions in normalized SHORT VEC4; times as exponential floats.
    std::vector<float> rotations;
    for (size_t k = 0; k < 16; ++k) {
        const float angle = 0.3f * float(k);
        rotations.insert(rotations.end(), {0.0f, std::sin(angle / 2), 0.0f, std::cos(angle / 2)});
    }
    std::vector<std::array<int16_t, 4>> quat(16);
    meshopt_encodeFilterQuat(quat.data(), 16, 8, 12, rotations.data());
    const int rotation = f.b.add_accessor(f.view(encode_vertices(quat), 16, 8, "ATTRIBUTES", "QUATERNION"),
                                          kShort, 16, "VEC4", true);
    std::vector<float> times;
    for (size_t k = 0; k < 16; ++k) {
        times.push_back(0.125f * float(k) + 1e-3f);
    }
    std::vector<uint32_t> exp(16);
    meshopt_encodeFilterExp(exp.data(), 16, 4, 20, times.data());
    const int time = f.b.add_accessor(f.view(encode_vertices(exp), 16, 4, "ATTRIBUTES", "EXPONENTIAL"),
                                      kFloat, 16, "SCALAR");
    for (const fs::path& path : {f.b.write_glb(dir / "meshopt.glb"), f.b.write_gltf(dir / "meshopt.gltf")}) {
        SCOPED_TRACE(path.string());
        const tinygltf::Model model = load(path);
        const std::string file = file_of(path);
        const gltf::Floats p = gltf::read_floats(model, positions, Semantic::position, file, "p");
        ASSERT_EQ(p.values.size(), 3 * n);
        EXPECT_EQ(std::memcmp(p.values.data(), s.positions.data(), 12 * n), 0); // lossless
        const gltf::Floats t = gltf::read_floats(model, uvs, Semantic::texcoord, file, "t");
        EXPECT_EQ(std::memcmp(t.values.data(), s.uvs.data(), 8 * n), 0);
        // The triangle codec may rotate a triangle's corners (keeping its winding); the sequence codec
        // keeps every index.
        const std::vector<uint32_t> triangles32 =
            gltf::read_uints(model, indices32, Semantic::indices, file, "i", 1);
        ASSERT_EQ(triangles32.size(), s.indices.size());
        for (size_t k = 0; k < s.indices.size(); k += 3) {
            bool rotated = false;
            for (size_t r = 0; r < 3; ++r) {
                rotated = rotated || (triangles32[k] == s.indices[k + r] &&
                                      triangles32[k + 1] == s.indices[k + (r + 1) % 3] &&
                                      triangles32[k + 2] == s.indices[k + (r + 2) % 3]);
            }
            EXPECT_TRUE(rotated) << "triangle " << k / 3;
        }
        EXPECT_EQ(gltf::read_uints(model, indices16, Semantic::indices, file, "i", 1), s.indices);
        const gltf::Floats nn = gltf::read_floats(model, normals, Semantic::normal, file, "n");
        for (size_t k = 0; k < n; ++k) {
            const glm::vec3 got(nn.values[3 * k], nn.values[3 * k + 1], nn.values[3 * k + 2]);
            EXPECT_LT(glm::length(got - s.normals[k]), 0.03f) << "normal " << k; // 8-bit octahedral
        }
        const gltf::Floats r = gltf::read_floats(model, rotation, Semantic::animation_output, file, "r");
        for (size_t k = 0; k < r.values.size(); ++k) {
            EXPECT_NEAR(r.values[k], rotations[k], 2e-3f) << "rotation component " << k; // 12 bits
        }
        const gltf::Floats in = gltf::read_floats(model, time, Semantic::animation_input, file, "in");
        for (size_t k = 0; k < 16; ++k) {
            EXPECT_NEAR(in.values[k], times[k], std::abs(times[k]) * 2e-6f)
                << "time " << k; // 20-bit mantissa
        }
    }
}

TEST(GltfAccessor, MeshoptBoundsAreTheCodecsNotTheHeaders) {
    const pelt::test::ScratchDir dir;
    // Zeros compress best: their ratio must stay under the bound that guards allocation.
    const std::vector<uint32_t> zeros(100000, 0u);
    MeshoptFile f;
    const std::vector<unsigned char> packed = encode_vertices(zeros);
    const int ok =
        f.b.add_accessor(f.view(packed, zeros.size(), 4, "ATTRIBUTES"), kFloat, zeros.size(), "SCALAR");
    const fs::path good = f.b.write_glb(dir / "zeros.glb");
    EXPECT_EQ(gltf::read_floats(load(good), ok, Semantic::animation_input, file_of(good), "in").values,
              std::vector<float>(zeros.size(), 0.0f));

    // The other refusals on 1000 floats that compress less.
    std::vector<float> ramp(1000);
    for (size_t k = 0; k < ramp.size(); ++k) {
        ramp[k] = 0.37f * float(k * k % 101);
    }
    const std::vector<unsigned char> ramp_packed = encode_vertices(ramp);
    const auto broken = [&](const std::function<void(nlohmann::json & ext, nlohmann::json & view)>& edit) {
        MeshoptFile g;
        const int v = g.view(ramp_packed, ramp.size(), 4, "ATTRIBUTES");
        edit(g.b.json()["bufferViews"][v]["extensions"]["EXT_meshopt_compression"],
             g.b.json()["bufferViews"][v]);
        const fs::path path = g.b.write_glb(dir / "broken.glb");
        return error_of([&] { load(path); });
    };
    // A header claiming more than any codec yields from the bytes present.
    EXPECT_CONTAINS(broken([](nlohmann::json& ext, nlohmann::json& view) {
                        ext["count"] = 4000000;
                        view["byteLength"] = 16000000;
                    }),
                    "buffer view 0 (EXT_meshopt_compression): 16000000 bytes cannot come from");
    EXPECT_CONTAINS(broken([](nlohmann::json& ext, nlohmann::json&) { ext["count"] = 999; }),
                    "the buffer view's byteLength 4000 is not byteStride times count");
    EXPECT_CONTAINS(broken([](nlohmann::json& ext, nlohmann::json&) { ext["mode"] = "TRIANGLES"; }),
                    "invalid layout (mode TRIANGLES, filter NONE, byteStride 4, count 1000)");
    EXPECT_CONTAINS(broken([](nlohmann::json& ext, nlohmann::json&) { ext["filter"] = "QUATERNION"; }),
                    "invalid layout (mode ATTRIBUTES, filter QUATERNION");
    EXPECT_CONTAINS(broken([](nlohmann::json& ext, nlohmann::json&) { ext["mode"] = "LINES"; }),
                    "mode 'LINES'; expected ATTRIBUTES, TRIANGLES or INDICES");
    EXPECT_CONTAINS(
        broken([&](nlohmann::json& ext, nlohmann::json&) { ext["byteLength"] = ramp_packed.size() - 8; }),
        "the ATTRIBUTES data does not decode");
    EXPECT_CONTAINS(broken([](nlohmann::json& ext, nlohmann::json&) { ext["byteOffset"] = 1 << 20; }),
                    "compressed bytes from byteOffset 1048576 reach past the end of buffer 0");
    EXPECT_CONTAINS(broken([](nlohmann::json& ext, nlohmann::json&) { ext["byteOffset"] = 1ll << 33; }),
                    "byteOffset 8589934592 is out of range; expected 0 to 2^31 - 1");
    EXPECT_CONTAINS(broken([](nlohmann::json& ext, nlohmann::json&) { ext.erase("byteStride"); }),
                    "(EXT_meshopt_compression) has no byteStride");
    // A view that is not compressed cannot read the fallback buffer, which has no data; without the
    // fallback flag, such a buffer without uri is no fallback at all.
    EXPECT_CONTAINS(
        broken([](nlohmann::json&, nlohmann::json& view) { view.erase("extensions"); }),
        "buffer view 0 is not compressed but lies in buffer 1, an EXT_meshopt_compression fallback "
        "without data");
    MeshoptFile h;
    h.view(packed, zeros.size(), 4, "ATTRIBUTES");
    h.b.json()["bufferViews"][0].erase("extensions");
    h.b.json()["buffers"][1].erase("extensions");
    for (const fs::path& path : {h.b.write_glb(dir / "nouri.glb"), h.b.write_gltf(dir / "nouri.gltf")}) {
        EXPECT_CONTAINS(error_of([&] { load(path); }),
                        file_of(path) + ": not a valid glTF 2.0 file: buffer 1 has no uri");
    }
}

TEST(GltfAccessor, FallbackBufferWithoutUriNeedsLoadModel) {
    // What tinygltf 2.7 alone does with a fallback buffer without uri: refuse the .gltf; in a .glb, copy
    // the BIN chunk into it or refuse it when it is longer.
    const pelt::test::ScratchDir dir;
    MeshoptFile f;
    const std::vector<float> values(1000, 2.5f);
    const int accessor =
        f.b.add_accessor(f.view(encode_vertices(values), 1000, 4, "ATTRIBUTES"), kFloat, 1000, "SCALAR");
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string error, warning;
    EXPECT_FALSE(loader.LoadASCIIFromFile(&model, &error, &warning, f.b.write_gltf(dir / "m.gltf").string()));
    EXPECT_CONTAINS(error, "'uri' is missing from non binary glTF file buffer");
    EXPECT_FALSE(loader.LoadBinaryFromFile(&model, &error, &warning, f.b.write_glb(dir / "m.glb").string()));
    EXPECT_CONTAINS(error, "Invalid `byteLength'");
    for (const char* name : {"m.gltf", "m.glb"}) {
        const tinygltf::Model decoded = load(dir / name);
        EXPECT_EQ(gltf::read_floats(decoded, accessor, Semantic::animation_input, name, "in").values, values);
    }
}

// ---------------------------------------------------------------------------------------------------------
// KHR_draco_mesh_compression

struct DracoSheet {
    std::vector<unsigned char> bytes;
    int position_id = -1, uv_id = -1;
    size_t points = 0, faces = 0;
};

// The sheet as a triangle soup through draco's encoder: positions quantized to 14 bits, uvs to 12.
DracoSheet encode_draco(const Sheet& s) {
    draco::TriangleSoupMeshBuilder builder;
    const int faces = int(s.indices.size() / 3);
    builder.Start(faces);
    const int position = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    const int uv = builder.AddAttribute(draco::GeometryAttribute::TEX_COORD, 2, draco::DT_FLOAT32);
    for (int f = 0; f < faces; ++f) {
        const uint32_t* t = &s.indices[size_t(3 * f)];
        builder.SetAttributeValuesForFace(position, draco::FaceIndex(uint32_t(f)), &s.positions[t[0]],
                                          &s.positions[t[1]], &s.positions[t[2]]);
        builder.SetAttributeValuesForFace(uv, draco::FaceIndex(uint32_t(f)), &s.uvs[t[0]], &s.uvs[t[1]],
                                          &s.uvs[t[2]]);
    }
    std::unique_ptr<draco::Mesh> mesh = builder.Finalize();
    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 14);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, 12);
    draco::EncoderBuffer buffer;
    EXPECT_TRUE(encoder.EncodeMeshToBuffer(*mesh, &buffer).ok());
    DracoSheet out;
    out.bytes.assign(buffer.data(), buffer.data() + buffer.size());
    out.position_id = int(mesh->attribute(position)->unique_id());
    out.uv_id = int(mesh->attribute(uv)->unique_id());
    // The decoder's point count (edgebreaker may split vertices), for the accessors' counts.
    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(out.bytes.data()), out.bytes.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    EXPECT_TRUE(decoded.ok());
    out.points = decoded.value()->num_points();
    out.faces = decoded.value()->num_faces();
    return out;
}

// A document with one draco primitive whose accessors have no buffer view, as encoders write them.
GltfBuilder draco_file(const DracoSheet& d, int index_type = kUnsignedShort) {
    GltfBuilder b;
    b.use_extension("KHR_draco_mesh_compression", true);
    const int view = b.add_view(bytes_of(d.bytes));
    const int position = b.add_accessor(-1, kFloat, d.points, "VEC3", false, 0,
                                        {{"min", {0.0, 0.0, 0.0}}, {"max", {1.0, 1.0, 0.25}}});
    const int uv = b.add_accessor(-1, kFloat, d.points, "VEC2");
    const int indices = b.add_accessor(-1, index_type, 3 * d.faces, "SCALAR");
    const int mesh =
        b.add_mesh({{"attributes", {{"POSITION", position}, {"TEXCOORD_0", uv}}},
                    {"indices", indices},
                    {"extensions",
                     {{"KHR_draco_mesh_compression",
                       {{"bufferView", view},
                        {"attributes", {{"POSITION", d.position_id}, {"TEXCOORD_0", d.uv_id}}}}}}}},
                   "sheet");
    b.add_node({{"mesh", mesh}});
    return b;
}

TEST(GltfAccessor, DecodesDracoPrimitivesWithinTheQuantizationStep) {
    const pelt::test::ScratchDir dir;
    const Sheet s = sheet(12);
    const DracoSheet d = encode_draco(s);
    ASSERT_EQ(d.faces, s.indices.size() / 3);
    // A quantization step: the range over 2^bits - 1, half of it the most a value moves.
    const float position_step = 1.0f / 16383.0f, uv_step = 1.0f / 4095.0f;
    for (int index_type : {kUnsignedShort, kUnsignedInt}) {
        const GltfBuilder b = draco_file(d, index_type);
        for (const fs::path& path : {b.write_glb(dir / "draco.glb"), b.write_gltf(dir / "draco.gltf")}) {
            SCOPED_TRACE(path.string());
            tinygltf::Model model = load(path);
            const std::string file = file_of(path);
            gltf::decode_compression(model, file); // a second time: nothing left to decode
            const tinygltf::Primitive& primitive = model.meshes[0].primitives[0];
            EXPECT_EQ(primitive.extensions.count("KHR_draco_mesh_compression"), 0u);
            const gltf::Floats p =
                gltf::read_floats(model, primitive.attributes.at("POSITION"), Semantic::position, file, "p");
            const gltf::Floats t = gltf::read_floats(model, primitive.attributes.at("TEXCOORD_0"),
                                                     Semantic::texcoord, file, "t");
            const std::vector<uint32_t> idx =
                gltf::read_uints(model, primitive.indices, Semantic::indices, file, "i", 1);
            ASSERT_EQ(idx.size(), s.indices.size());
            // Draco reorders vertices and triangles (and may rotate a triangle's corners): find each
            // decoded triangle among the originals.
            std::vector<bool> found(s.indices.size() / 3, false);
            for (size_t f = 0; f < idx.size(); f += 3) {
                bool matched = false;
                for (size_t o = 0; o < s.indices.size() && !matched; o += 3) {
                    for (size_t r = 0; r < 3 && !matched; ++r) {
                        bool same = true;
                        for (size_t k = 0; k < 3; ++k) {
                            const uint32_t got = idx[f + k], want = s.indices[o + (k + r) % 3];
                            for (int c = 0; c < 3; ++c) {
                                same = same && std::abs(p.values[3 * got + c] - s.positions[want][c]) <=
                                                   position_step;
                            }
                            for (int c = 0; c < 2; ++c) {
                                same = same && std::abs(t.values[2 * got + c] - s.uvs[want][c]) <= uv_step;
                            }
                        }
                        if (same && !found[o / 3]) {
                            found[o / 3] = matched = true;
                        }
                    }
                }
                EXPECT_TRUE(matched) << "decoded triangle " << f / 3 << " is none of the originals";
            }
        }
    }
}

TEST(GltfAccessor, DracoIndicesWithoutViewNeedLoadModel) {
    const pelt::test::ScratchDir dir;
    const DracoSheet d = encode_draco(sheet(4));
    const fs::path path = draco_file(d).write_glb(dir / "draco.glb");
    tinygltf::TinyGLTF loader;
    tinygltf::Model model;
    std::string error, warning;
    EXPECT_FALSE(loader.LoadBinaryFromFile(&model, &error, &warning, path.string()));
    EXPECT_CONTAINS(error, "invalid bufferView");
    EXPECT_NO_THROW(load(path));
}

TEST(GltfAccessor, RefusesBrokenDracoPrimitives) {
    const pelt::test::ScratchDir dir;
    const DracoSheet d = encode_draco(sheet(4));
    const auto error = [&](const std::function<void(nlohmann::json & doc)>& edit) {
        GltfBuilder b = draco_file(d);
        edit(b.json());
        const fs::path path = b.write_glb(dir / "broken.glb");
        return error_of([&] { load(path); });
    };
    const auto primitive = [](nlohmann::json& doc) -> nlohmann::json& {
        return doc["meshes"][0]["primitives"][0];
    };
    const auto ext = [&](nlohmann::json& doc) -> nlohmann::json& {
        return primitive(doc)["extensions"]["KHR_draco_mesh_compression"];
    };
    EXPECT_CONTAINS(
        error([](nlohmann::json& doc) { doc["bufferViews"][0]["byteLength"] = 20; }),
        "mesh 'sheet' primitive 0 (KHR_draco_mesh_compression): buffer view 0 does not decode as a draco "
        "mesh");
    EXPECT_CONTAINS(
        error([](nlohmann::json& doc) { doc["accessors"][0]["count"] = 3; }),
        "mesh 'sheet' primitive 0 (KHR_draco_mesh_compression): attribute POSITION: accessor 0 has "
        "count 3; expected " +
            std::to_string(d.points));
    EXPECT_CONTAINS(error([](nlohmann::json& doc) { doc["accessors"][2]["count"] = 3; }),
                    "indices accessor 2 has count 3; expected " + std::to_string(3 * d.faces));
    EXPECT_CONTAINS(error([&](nlohmann::json& doc) { ext(doc)["attributes"]["POSITION"] = 77; }),
                    "attribute POSITION: the draco data has no attribute with id 77");
    EXPECT_CONTAINS(error([&](nlohmann::json& doc) { ext(doc)["attributes"]["NORMAL"] = 0; }),
                    "attribute NORMAL is compressed but not among the primitive's attributes");
    EXPECT_CONTAINS(error([](nlohmann::json& doc) { doc["accessors"][1]["type"] = "VEC3"; }),
                    "attribute TEXCOORD_0: the accessor's type VEC3 does not match the 2 components");
    EXPECT_CONTAINS(error([&](nlohmann::json& doc) { primitive(doc)["mode"] = 1; }),
                    "mode 1; expected TRIANGLES (4)");
    EXPECT_CONTAINS(error([&](nlohmann::json& doc) { ext(doc).erase("bufferView"); }),
                    "(KHR_draco_mesh_compression) has no bufferView");
}

} // namespace
