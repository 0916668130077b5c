// The seed corpora of the fuzz targets (docs/reliability.md "Fuzzing"), made by the project itself so that
// nothing is committed but the crashers kept in tests/fuzz/regressions/: for each target a folder of small
// valid inputs of the kinds its loader reads.
//
//   pelt_fuzz_seeds DIR   writes DIR/config, DIR/bake_file, DIR/density_volume, DIR/env_map, DIR/gltf
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/triangle_soup_mesh_builder.h>
#include <meshoptimizer.h>

#include "pelt/bake/bake.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/engine/lighting.h"
#include "support/character_model.h"
#include "support/gltf_builder.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void write_bytes(const fs::path& path, const std::string& bytes) {
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    if (!out) {
        throw pelt::Error("cannot write " + path.string());
    }
}

// A config file's text, then each assignment after a NUL byte (fuzz_config.cpp's input).
std::string config_input(const std::string& file_text, const std::vector<std::string>& assignments) {
    std::string input = file_text;
    for (const std::string& assignment : assignments) {
        input += '\0' + assignment;
    }
    return input;
}

void config_seeds(const fs::path& dir) {
    const json partial = {{"volume", {{"size", {8, 8, 4}}}},
                          {"transfer", {{"bands", 3}, {"directions", 64}}}};
    write_bytes(dir / "default.json", pelt::bake::to_json(pelt::bake::default_config()).dump(2));
    write_bytes(dir / "partial.json", partial.dump());
    write_bytes(dir / "partial_and_sets",
                config_input(partial.dump(2), {"hair.coats.1.count=50", "transfer.sampling=random",
                                               "volume.size=[8,8,4]", "hair.coats.0.radius=[0.001, 0.002]"}));
    write_bytes(dir / "sets_only",
                config_input("", {"hair.seed=7", "zh.mode=paper", "hair.tint.hue_jitter=0.1",
                                  "transfer.skip_hidden=false", "transfer.below=open"}));
    const json coats = {{"hair",
                         {{"coats",
                           {{{"name", "moss"},
                             {"count", 10},
                             {"radius", {0.01, 0.02}},
                             {"length", {0.1, 0.2}},
                             {"curl", {0.0, 0.05}}}}},
                          {"tint", {{"value_jitter", 0.5}, {"root_value", 0.5}, {"tip_value", 2.0}}}}},
                        {"zh", {{"mode", "refined"}, {"candidates", 32}}}};
    write_bytes(dir / "coats_and_sets", config_input(coats.dump(1), {"transfer.max_distance=2.5"}));
}

// A CPU bake of the default coats at `size` with an M x M direct-light map (0: none), as `pelt bake
// --backend cpu --set volume.size=[...] --set transfer.direct_map=M` makes it; a small map keeps the file,
// its direct.<k> parts included, within the fuzzer's input length.
pelt::bake::BakeResult small_bake(const std::string& size, uint32_t bands, uint32_t direct_map) {
    const std::vector<std::string> sets{"volume.size=" + size, "transfer.bands=" + std::to_string(bands),
                                        "transfer.directions=32", "zh.candidates=32",
                                        "transfer.direct_map=" + std::to_string(direct_map)};
    pelt::bake::BakeOptions options;
    options.backend = pelt::bake::Backend::cpu;
    return pelt::bake::bake(pelt::bake::load_config({}, sets), options);
}

void bake_seeds(const fs::path& dir) {
    pelt::bake::write_bake_file(dir / "bake_8x8x4.exr", small_bake("[8,8,4]", 3, 2));
    pelt::bake::BakeResult tiny = small_bake("[2,2,2]", 1, 2);
    pelt::bake::write_bake_file(dir / "bake_2x2x2.exr", tiny);
    tiny.tint.clear(); // no tint channels: read as neutral
    pelt::bake::write_bake_file(dir / "bake_2x2x2_untinted.exr", tiny);
    pelt::bake::write_bake_file(dir / "bake_2x2x2_no_map.exr", small_bake("[2,2,2]", 1, 0));
}

// A density volume: one part per level with a `density` channel (and `extra`, which the reader ignores).
void write_density_volume(const fs::path& path, int width, int height, int levels, bool extra) {
    auto output = OIIO::ImageOutput::create(path.string());
    std::vector<OIIO::ImageSpec> specs;
    for (int k = 0; k < levels; ++k) {
        OIIO::ImageSpec spec(width, height, extra ? 2 : 1, OIIO::TypeDesc::FLOAT);
        spec.channelnames =
            extra ? std::vector<std::string>{"density", "extra"} : std::vector<std::string>{"density"};
        spec.attribute("name", "level." + std::to_string(k));
        specs.push_back(spec);
    }
    if (!output || !output->open(path.string(), levels, specs.data())) {
        throw pelt::Error("cannot write " + path.string() + ": " + OIIO::geterror());
    }
    for (int k = 0; k < levels; ++k) {
        std::vector<float> pixels(size_t(width) * size_t(height) * size_t(specs[size_t(k)].nchannels));
        for (size_t i = 0; i < pixels.size(); ++i) {
            pixels[i] = float((i * 7 + size_t(k)) % 5) * 2.0f;
        }
        if ((k > 0 && !output->open(path.string(), specs[size_t(k)], OIIO::ImageOutput::AppendSubimage)) ||
            !output->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) {
            throw pelt::Error("cannot write " + path.string() + ": " + output->geterror());
        }
    }
    if (!output->close()) {
        throw pelt::Error("cannot write " + path.string() + ": " + output->geterror());
    }
}

void density_volume_seeds(const fs::path& dir) {
    write_density_volume(dir / "volume_8x8x4.exr", 8, 8, 4, false);
    write_density_volume(dir / "volume_2x2x1.exr", 2, 2, 1, true);
    pelt::bake::write_bake_file(dir / "bake_2x2x2.exr",
                                small_bake("[2,2,2]", 1, 2)); // a bake file is one too
}

// The built-in sky at `width` x width / 2 pixels, stored as `type` (and tiled when `tile` > 0).
void write_environment(const fs::path& path, uint32_t width, OIIO::TypeDesc type, int tile = 0) {
    const pelt::engine::EnvironmentMap map = pelt::engine::builtin_sky(width);
    OIIO::ImageSpec spec(int(map.width), int(map.height), 3, type);
    if (tile > 0) {
        spec.tile_width = spec.tile_height = tile;
    }
    auto output = OIIO::ImageOutput::create(path.string());
    if (!output || !output->open(path.string(), spec) ||
        !output->write_image(OIIO::TypeDesc::FLOAT, map.pixels.data()) || !output->close()) {
        throw pelt::Error("cannot write " + path.string() + ": " +
                          (output ? output->geterror() : OIIO::geterror()));
    }
}

void env_map_seeds(const fs::path& dir) {
    write_environment(dir / "sky_16x8.hdr", 16, OIIO::TypeDesc::FLOAT);
    write_environment(dir / "sky_4x2.hdr", 4, OIIO::TypeDesc::FLOAT);
    write_environment(dir / "sky_16x8_half.exr", 16, OIIO::TypeDesc::HALF);
    write_environment(dir / "sky_8x4_float.exr", 8, OIIO::TypeDesc::FLOAT);
    write_environment(dir / "sky_16x8_tiled.exr", 16, OIIO::TypeDesc::HALF, 8);
}

// A strip of two quads, its positions and uvs EXT_meshopt_compression-encoded, indices plain.
void write_meshopt_model(const fs::path& path) {
    using pelt::test::bytes_of;
    const std::vector<glm::vec3> positions{{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1, 0}, {2, 0, 0}, {2, 1, 0}};
    const std::vector<glm::vec2> uvs{{0, 0}, {0, 1}, {0.5, 0}, {0.5, 1}, {1, 0}, {1, 1}};
    pelt::test::GltfBuilder b;
    b.use_extension("EXT_meshopt_compression", true);
    const int fallback = int(b.json()["buffers"].size());
    b.json()["buffers"].push_back(
        {{"byteLength", 0}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
    size_t fallback_size = 0;
    const auto view = [&](const auto& values) {
        using T = typename std::decay_t<decltype(values)>::value_type;
        std::vector<unsigned char> encoded(meshopt_encodeVertexBufferBound(values.size(), sizeof(T)));
        encoded.resize(meshopt_encodeVertexBuffer(encoded.data(), encoded.size(), values.data(),
                                                  values.size(), sizeof(T)));
        const size_t offset = b.add_bytes(bytes_of(encoded));
        const int index = b.add_view_on(fallback, fallback_size, values.size() * sizeof(T));
        fallback_size += values.size() * sizeof(T);
        b.json()["buffers"][fallback]["byteLength"] = fallback_size;
        b.json()["bufferViews"][index]["extensions"]["EXT_meshopt_compression"] = {
            {"buffer", 0},
            {"byteOffset", offset},
            {"byteLength", encoded.size()},
            {"byteStride", sizeof(T)},
            {"count", values.size()},
            {"mode", "ATTRIBUTES"}};
        return index;
    };
    const int position = b.add_accessor(view(positions), 5126, positions.size(), "VEC3", false, 0,
                                        {{"min", {0.0, 0.0, 0.0}}, {"max", {2.0, 1.0, 0.0}}});
    const int uv = b.add_accessor(view(uvs), 5126, uvs.size(), "VEC2");
    const int indices = b.add_indices({0, 2, 1, 1, 2, 3, 2, 4, 3, 3, 4, 5}, 5123);
    b.add_node({{"mesh", b.add_mesh({{"attributes", {{"POSITION", position}, {"TEXCOORD_0", uv}}},
                                     {"indices", indices}})}});
    path.extension() == ".glb" ? b.write_glb(path) : b.write_gltf(path);
}

// The same strip as one KHR_draco_mesh_compression primitive whose accessors have no buffer view.
void write_draco_model(const fs::path& path) {
    const std::vector<glm::vec3> positions{{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1, 0}};
    const std::vector<glm::vec2> uvs{{0, 0}, {0, 1}, {1, 0}, {1, 1}};
    const uint32_t triangles[2][3] = {{0, 2, 1}, {1, 2, 3}};
    draco::TriangleSoupMeshBuilder builder;
    builder.Start(2);
    const int position = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
    const int uv = builder.AddAttribute(draco::GeometryAttribute::TEX_COORD, 2, draco::DT_FLOAT32);
    for (uint32_t f = 0; f < 2; ++f) {
        const uint32_t* t = triangles[f];
        builder.SetAttributeValuesForFace(position, draco::FaceIndex(f), &positions[t[0]], &positions[t[1]],
                                          &positions[t[2]]);
        builder.SetAttributeValuesForFace(uv, draco::FaceIndex(f), &uvs[t[0]], &uvs[t[1]], &uvs[t[2]]);
    }
    const std::unique_ptr<draco::Mesh> mesh = builder.Finalize();
    draco::Encoder encoder;
    encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 14);
    encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, 12);
    draco::EncoderBuffer encoded;
    if (!encoder.EncodeMeshToBuffer(*mesh, &encoded).ok()) {
        throw pelt::Error("draco cannot encode the seed mesh");
    }
    // The decoder's point count (edgebreaker may split vertices), for the accessors' counts.
    draco::DecoderBuffer in;
    in.Init(encoded.data(), encoded.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    if (!decoded.ok()) {
        throw pelt::Error("draco cannot decode the seed mesh");
    }
    const size_t points = decoded.value()->num_points();
    pelt::test::GltfBuilder b;
    b.use_extension("KHR_draco_mesh_compression", true);
    const int view = b.add_view(std::as_bytes(std::span(encoded.data(), encoded.size())));
    const int p = b.add_accessor(-1, 5126, points, "VEC3", false, 0,
                                 {{"min", {0.0, 0.0, 0.0}}, {"max", {1.0, 1.0, 0.0}}});
    const int t = b.add_accessor(-1, 5126, points, "VEC2");
    const int i = b.add_accessor(-1, 5123, 6, "SCALAR");
    const json draco = {{"bufferView", view},
                        {"attributes",
                         {{"POSITION", mesh->attribute(position)->unique_id()},
                          {"TEXCOORD_0", mesh->attribute(uv)->unique_id()}}}};
    b.add_node({{"mesh", b.add_mesh({{"attributes", {{"POSITION", p}, {"TEXCOORD_0", t}}},
                                     {"indices", i},
                                     {"extensions", {{"KHR_draco_mesh_compression", draco}}}})}});
    path.extension() == ".glb" ? b.write_glb(path) : b.write_gltf(path);
}

void gltf_seeds(const fs::path& dir) {
    pelt::test::CharacterOptions small;
    small.rings = 2;
    small.segments = 3;
    pelt::test::write_character(dir / "character.gltf", small);
    pelt::test::write_character(dir / "character.glb", small);
    pelt::test::CharacterOptions rigid = small;
    rigid.skinned = false;
    rigid.textured = false;
    rigid.animations = false;
    pelt::test::write_character(dir / "rigid.gltf", rigid);
    pelt::test::CharacterOptions two_sets = small;
    two_sets.second_set = true;
    two_sets.textured = false;
    pelt::test::write_character(dir / "two_sets.glb", two_sets);
    write_meshopt_model(dir / "meshopt.glb");
    write_draco_model(dir / "draco.gltf");
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
        return 2;
    }
    try {
        const fs::path root = argv[1];
        const std::pair<const char*, void (*)(const fs::path&)> targets[] = {
            {"config", config_seeds},
            {"bake_file", bake_seeds},
            {"density_volume", density_volume_seeds},
            {"env_map", env_map_seeds},
            {"gltf", gltf_seeds}};
        for (const auto& [name, make] : targets) {
            fs::remove_all(root / name);
            fs::create_directories(root / name);
            make(root / name);
        }
        std::printf("pelt_fuzz_seeds: seeds in %s\n", root.c_str());
    } catch (const std::exception& error) {
        std::fprintf(stderr, "pelt_fuzz_seeds: %s\n", error.what());
        return 1;
    }
    return 0;
}
