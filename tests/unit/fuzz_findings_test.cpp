// What fuzzing the loaders found (docs/reliability.md "Fuzzing"), one test per fix: OpenEXR headers that
// declare more than the file holds, readers that let OpenImageIO try every format it knows, and pixel
// arrays allocated to a header's word before the pixels were there.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pelt/bake/bake_file.h"
#include "pelt/bake/config.h"
#include "pelt/core/error.h"
#include "pelt/core/exr_header.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/model.h"
#include "support/gltf_builder.h"
#include "support/hostile_inputs.h"
#include "support/scratch_dir.h"
#include "support/synthetic_bake.h"

namespace {

namespace fs = std::filesystem;
using pelt::test::error_of;
using pelt::test::ScratchDir;

#define EXPECT_CONTAINS(text, part)                                                                          \
    EXPECT_NE(std::string(text).find(part), std::string::npos) << "'" << (part) << "' not in: " << (text)

std::string read_bytes(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
}

std::string le32(uint32_t v) {
    return {char(v & 0xff), char(v >> 8 & 0xff), char(v >> 16 & 0xff), char(v >> 24 & 0xff)};
}

// An OpenEXR attribute as the file stores it: name, type, size, value.
std::string attribute(const std::string& name, const std::string& type, const std::string& value) {
    return name + '\0' + type + '\0' + le32(uint32_t(value.size())) + value;
}

// A single-part scanline header of `width` x `height` pixels with one HALF channel `channel`, no
// compression, the attributes in `extra`, then `tail` (where the offset table and pixels would be).
std::string exr_file(int32_t width, int32_t height, const std::string& extra, const std::string& tail,
                     const std::string& channel = "Y") {
    const std::string channels = channel + '\0' + le32(1) + std::string(4, '\0') + le32(1) + le32(1) + '\0';
    const std::string window = le32(0) + le32(0) + le32(uint32_t(width - 1)) + le32(uint32_t(height - 1));
    return std::string("\x76\x2f\x31\x01", 4) + le32(2) + attribute("channels", "chlist", channels) +
           attribute("compression", "compression", std::string(1, '\0')) +
           attribute("dataWindow", "box2i", window) + extra + '\0' + tail;
}

std::vector<std::byte> as_bytes(const std::string& text) {
    const auto* data = reinterpret_cast<const std::byte*>(text.data());
    return {data, data + text.size()};
}

std::string header_error(const std::string& file) {
    return error_of([&] { (void)pelt::read_exr_headers(as_bytes(file), "'x.exr'"); });
}

// fuzz_bake_file, fuzz_density_volume and fuzz_env_map: a 150-byte file whose string attribute declared
// 2 GB made OpenEXR allocate and zero-fill it; at a few hundred executions the fuzzer ran out of memory.
TEST(FuzzFindings, ExrAttributeLargerThanTheFileIsRefused) {
    const ScratchDir dir;
    const fs::path good = dir / "good.exr";
    pelt::test::write_bake_with_config(good, "{}");
    std::string bytes = read_bytes(good);
    const std::string key = std::string("pelt:config") + '\0' + "string" + '\0';
    const size_t at = bytes.find(key);
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at + key.size(), 4, le32(0x7fffff00));
    const fs::path bad = dir / "bad.exr";
    write_bytes(bad, bytes);
    const std::string claim = "attribute 'pelt:config' (string) declares 2147483392 bytes, but ";
    EXPECT_CONTAINS(error_of([&] { (void)pelt::bake::read_bake_file(bad); }),
                    "'" + bad.string() + "': part 0 " + claim);
    EXPECT_CONTAINS(error_of([&] { (void)pelt::bake::read_bake_file(as_bytes(bytes), "cached.exr"); }),
                    "'cached.exr': part 0 " + claim);
    EXPECT_CONTAINS(error_of([&] { (void)pelt::bake::read_density_volume(bad); }), claim);
    EXPECT_CONTAINS(error_of([&] { (void)pelt::engine::load_environment(bad); }),
                    "environment map '" + bad.string() + "': part 0 " + claim);
}

// fuzz_config: a number beyond double (3E999999999) made nlohmann throw json::out_of_range, which
// parse_json_input did not turn into a pelt::Error: `pelt bake CONFIG.json` ended in std::terminate. The
// same for a bake file's pelt:config.
TEST(FuzzFindings, NumberBeyondDoubleIsAnErrorNamingTheFile) {
    const ScratchDir dir;
    const fs::path config = dir.write("huge.json", "{\n  \"volume\": {\"tile\": 3E999999999}}");
    EXPECT_CONTAINS(error_of([&] { (void)pelt::bake::load_config(config, {}); }),
                    "config: '" + config.string() +
                        "': invalid JSON at line 2, column 22: the number 3E999999999 is out of range");
    const fs::path bake = dir / "huge.exr";
    pelt::test::write_bake_with_config(bake, "{\"hair\": {\"seed\": -1e400}}");
    EXPECT_CONTAINS(error_of([&] { (void)pelt::bake::read_bake_file(bake); }),
                    "pelt:config: invalid JSON at line 1, column 19: the number -1e400 is out of range");
    // A --set value that does not parse is taken as a string, as before.
    EXPECT_CONTAINS(error_of([&] { (void)pelt::bake::load_config({}, {{"volume.tile=1e999"}}); }),
                    "volume.tile: expected a finite number > 0, got \"1e999\"");
}

// The checks of pelt/core/exr_header.h on hand-made headers, each naming what is wrong.
TEST(FuzzFindings, ExrHeadersAreCheckedBeforeOpenExrReadsThem) {
    const std::vector<pelt::ExrPartHeader> parts =
        pelt::read_exr_headers(as_bytes(exr_file(4, 3, "", std::string(24, '\0'))), "'x.exr'");
    ASSERT_EQ(parts.size(), 1u);
    EXPECT_EQ(parts[0].width, 4);
    EXPECT_EQ(parts[0].height, 3);
    EXPECT_EQ(parts[0].channels, 1u);
    EXPECT_CONTAINS(header_error("GIF89a..."), "'x.exr': not an OpenEXR file (no OpenEXR magic number)");
    EXPECT_CONTAINS(header_error(std::string("\x76\x2f\x31\x01", 4) + le32(2) + std::string(40, 'a')),
                    "an attribute name at byte 8 is longer than 31 characters");
    // 100000 rows of one row a chunk need an 800000-byte offset table.
    EXPECT_CONTAINS(header_error(exr_file(4, 100000, "", std::string(32, '\0'))),
                    "part 0 has 100000 chunks; with the parts before it, more than the 32 bytes");
    EXPECT_CONTAINS(
        header_error(exr_file(4, 1, attribute("names", "stringvector", le32(1000000) + "ab"), "")),
        "attribute 'names' (stringvector) of 6 bytes holds a string of 1000000 bytes, past its end");
    EXPECT_CONTAINS(
        header_error(exr_file(4, 1, attribute("preview", "preview", le32(65536) + le32(65536)), "")),
        "declares a preview of 65536 x 65536 pixels");
    const std::string tiles =
        attribute("type", "string", "tiledimage") +
        attribute("tiles", "tiledesc", le32(65536) + le32(65536) + std::string(1, '\0'));
    EXPECT_CONTAINS(
        header_error(exr_file(4, 4, tiles, std::string(8, '\0'))),
        "part 0 has chunks of 65536 x 65536 pixels of 2 bytes (1 channels); the limit is 67108864");
    // fuzz_density_volume: OpenEXR reads a box2i as 16 bytes whatever size is declared; declared as 4, it
    // read on into the next attribute and took a 1.7 GB size from there.
    EXPECT_CONTAINS(header_error(exr_file(4, 1, attribute("displayWindow", "box2i", le32(0)), "")),
                    "part 0 attribute 'displayWindow' (box2i) has 4 bytes; expected 16");
    std::string deep = exr_file(4, 1, "", std::string(8, '\0'));
    deep[5] = char(0x08); // the version field's non-image (deep) bit
    EXPECT_CONTAINS(header_error(deep), "part 0 is a deep image");
}

// fuzz_env_map, fuzz_bake_file: a file the OpenEXR reader refused went to every other reader OpenImageIO
// has, DICOM's among them (its dictionaries alone took tens of megabytes, never freed).
TEST(FuzzFindings, OnlyTheExpectedReaderSeesAFile) {
    const ScratchDir dir;
    const fs::path png = dir / "picture.exr";
    {
        auto output = OIIO::ImageOutput::create("png");
        ASSERT_TRUE(output);
        ASSERT_TRUE(output->open(png.string(), OIIO::ImageSpec(4, 2, 3, OIIO::TypeDesc::UINT8)));
        const std::vector<unsigned char> pixels(4 * 2 * 3, 100);
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
        ASSERT_TRUE(output->close());
    }
    EXPECT_CONTAINS(error_of([&] { (void)pelt::bake::read_bake_file(png); }),
                    "'" + png.string() + "': not an OpenEXR file (no OpenEXR magic number)");
    EXPECT_CONTAINS(error_of([&] { (void)pelt::engine::load_environment(png); }),
                    "not a Radiance .hdr or an OpenEXR .exr file");
    // The format is the file's, not its name's: a Radiance file named .exr reads as one.
    const fs::path radiance = dir / "radiance.exr";
    pelt::test::write_hdr(radiance, 4, 2, std::vector<std::array<uint8_t, 4>>(8, {128, 128, 128, 129}));
    EXPECT_EQ(pelt::engine::load_environment(radiance).width, 4u);
}

// A density volume of `levels` parts, `width` x `height`, density = the voxel's index (tiled when `tile`).
void write_indexed_volume(const fs::path& path, int width, int height, int levels, int tile) {
    auto output = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(output);
    std::vector<OIIO::ImageSpec> specs(size_t(levels),
                                       OIIO::ImageSpec(width, height, 1, OIIO::TypeDesc::FLOAT));
    for (OIIO::ImageSpec& spec : specs) {
        spec.channelnames = {"density"};
        spec.tile_width = spec.tile_height = tile;
    }
    ASSERT_TRUE(output->open(path.string(), levels, specs.data())) << output->geterror();
    for (int k = 0; k < levels; ++k) {
        std::vector<float> pixels(size_t(width) * size_t(height));
        for (size_t i = 0; i < pixels.size(); ++i) {
            pixels[i] = float(size_t(k) * pixels.size() + i);
        }
        ASSERT_TRUE(k == 0 ||
                    output->open(path.string(), specs[size_t(k)], OIIO::ImageOutput::AppendSubimage));
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, pixels.data())) << output->geterror();
    }
    ASSERT_TRUE(output->close());
}

// The readers now read a strip of rows at a time (a row of tiles for tiled files), growing the arrays as
// the pixels arrive instead of allocating what the header declares: the strips must add up to the image.
TEST(FuzzFindings, StripsAddUpToTheWholeImage) {
    const ScratchDir dir;
    for (const int tile : {0, 4}) {
        SCOPED_TRACE(tile);
        const fs::path path = dir / ("volume" + std::to_string(tile) + ".exr");
        write_indexed_volume(path, 3, 150, 2, tile); // 150 rows: several strips, the last one short
        const pelt::bake::DensityVolume volume = pelt::bake::read_density_volume(path);
        ASSERT_EQ(volume.density.size(), 3u * 150u * 2u);
        for (size_t i = 0; i < volume.density.size(); ++i) {
            ASSERT_EQ(volume.density[i], float(i)) << i;
        }
    }
    const pelt::engine::EnvironmentMap sky = pelt::engine::builtin_sky(256);
    for (const int tile : {0, 16}) {
        OIIO::ImageSpec spec(int(sky.width), int(sky.height), 3, OIIO::TypeDesc::FLOAT);
        spec.tile_width = spec.tile_height = tile;
        const fs::path path = dir / ("sky" + std::to_string(tile) + ".exr");
        auto output = OIIO::ImageOutput::create(path.string());
        ASSERT_TRUE(output && output->open(path.string(), spec));
        ASSERT_TRUE(output->write_image(OIIO::TypeDesc::FLOAT, sky.pixels.data()) && output->close());
        EXPECT_TRUE(pelt::engine::load_environment(path).pixels == sky.pixels) << tile;
    }
}

// A header declaring 4096 x 4096 pixels over a file that holds none: refused cleanly, naming the file,
// with no array of what the header declares allocated first (what made the fuzzer slow: every such input
// zero-filled 64 MiB or more).
TEST(FuzzFindings, DeclaredButMissingPixelsFailCleanly) {
    const ScratchDir dir;
    const fs::path path = dir / "empty.exr";
    write_bytes(path, exr_file(4096, 4096, "", std::string(4096 * 8, '\0'), "density"));
    EXPECT_CONTAINS(error_of([&] { (void)pelt::bake::read_density_volume(path); }),
                    "'" + path.string() + "': ");
}

// Found beside fuzz_gltf (its inputs are too short to reach it): tinygltf's JSON reader recurses once a
// level, and 200,000 levels of `extras` overflowed the stack (exit by SIGSEGV) in .gltf and .glb alike.
TEST(FuzzFindings, GltfNestedDeeperThanTheLimitIsRefused) {
    const ScratchDir dir;
    pelt::test::GltfBuilder b;
    b.add_node(
        {{"mesh", b.add_mesh({{"attributes", {{"POSITION", b.add_vec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}})}}},
                              {"indices", b.add_indices({0, 1, 2})}})}});
    b.json()["extras"] = nlohmann::json::parse(pelt::test::nested_json(64 - 1)); // 64 levels with the root
    EXPECT_NO_THROW((void)pelt::engine::load_model(b.write_gltf(dir / "deep_enough.gltf")));
    b.json()["extras"] = "@";
    const std::string deep = pelt::test::nested_json(200000);
    for (const bool glb : {false, true}) {
        const fs::path path = glb ? b.write_glb(dir / "deep.glb") : b.write_gltf(dir / "deep.gltf");
        std::string text = read_bytes(path);
        const size_t at = text.find("\"@\"");
        ASSERT_NE(at, std::string::npos);
        uint32_t total = 0, json_length = 0;
        std::memcpy(&total, text.data() + 8, 4);
        std::memcpy(&json_length, text.data() + 12, 4);
        text.replace(at, 3, deep);
        if (glb) { // the file's and the JSON chunk's lengths grow with it
            const uint32_t grown = uint32_t(deep.size() - 3);
            std::memcpy(text.data() + 8, le32(total + grown).data(), 4);
            std::memcpy(text.data() + 12, le32(json_length + grown).data(), 4);
        }
        write_bytes(path, text);
        EXPECT_CONTAINS(error_of([&] { (void)pelt::engine::load_model(path); }),
                        "JSON nested more than 64 levels deep at byte ");
    }
}

// fuzz_gltf: a base colour texture that was neither PNG nor JPEG went to every reader OpenImageIO has.
// Beside the fuzzer: a buffer or image URI is a data: URI or a path relative to the model; an absolute path
// or another scheme would read any file it names (tinygltf opens what it is given).
TEST(FuzzFindings, GltfUriOutsideTheModelIsRefused) {
    const ScratchDir dir;
    pelt::test::GltfBuilder b;
    b.add_node(
        {{"mesh", b.add_mesh({{"attributes", {{"POSITION", b.add_vec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}})}}},
                              {"indices", b.add_indices({0, 1, 2})}})}});
    const fs::path good = b.write_gltf(dir / "good.gltf");
    EXPECT_NO_THROW((void)pelt::engine::load_model(good));
    // The same bytes as a file beside the model, named relatively: read.
    nlohmann::json doc = nlohmann::json::parse(read_bytes(good));
    const std::string data = doc["buffers"][0]["uri"].get<std::string>();
    {
        nlohmann::json copy = doc;
        copy["buffers"][0]["uri"] = "sub/../good.gltf.bin";
        fs::create_directories(dir / "sub");
        write_bytes(dir / "good.gltf.bin", std::string(data.size(), '\0')); // wrong bytes, right place
        write_bytes(dir / "relative.gltf", copy.dump());
        EXPECT_EQ(error_of([&] { (void)pelt::engine::load_model(dir / "relative.gltf"); }).find("uri '"),
                  std::string::npos);
    }
    for (const std::string uri : {"/etc/hostname", "%2Fetc%2Fhostname", "file:///etc/hostname",
                                  "http://example.com/x.bin", "C:/x.bin", "\\\\server\\x.bin"}) {
        nlohmann::json copy = doc;
        copy["buffers"][0]["uri"] = uri;
        write_bytes(dir / "outside.gltf", copy.dump());
        EXPECT_CONTAINS(error_of([&] { (void)pelt::engine::load_model(dir / "outside.gltf"); }),
                        "buffers[0].uri '" + uri + "' is ");
    }
    nlohmann::json image = doc;
    image["images"] = nlohmann::json::array({{{"uri", "/etc/hostname"}}});
    write_bytes(dir / "image.gltf", image.dump());
    EXPECT_CONTAINS(error_of([&] { (void)pelt::engine::load_model(dir / "image.gltf"); }),
                    "images[0].uri '/etc/hostname' is an absolute path");
}

TEST(FuzzFindings, TextureOtherThanPngOrJpegIsRefused) {
    const ScratchDir dir;
    pelt::test::GltfBuilder b;
    const int position = b.add_vec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    const int uv = b.add_vec2({{0, 0}, {1, 0}, {0, 1}});
    const int indices = b.add_indices({0, 1, 2});
    const std::string gif = "GIF89a\x01\x00\x01\x00";
    const int view = b.add_view(pelt::test::bytes_of(std::vector<char>(gif.begin(), gif.end())));
    b.json()["images"] = {{{"bufferView", view}, {"mimeType", "image/gif"}}};
    b.json()["textures"] = {{{"source", 0}}};
    b.json()["materials"] = {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
    b.add_node({{"mesh", b.add_mesh({{"attributes", {{"POSITION", position}, {"TEXCOORD_0", uv}}},
                                     {"indices", indices},
                                     {"material", 0}})}});
    const fs::path path = b.write_glb(dir / "gif.glb");
    EXPECT_CONTAINS(error_of([&] { (void)pelt::engine::load_model(path); }),
                    "image 0 is not a PNG or JPEG image OpenImageIO can read: it has neither signature");
}

} // namespace
