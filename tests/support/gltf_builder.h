#pragma once

// glTF 2.0 documents built in memory for the loader's tests: binary data appended to one buffer, buffer
// views and accessors added by index, written as .gltf (buffer 0 as a base64 data URI) or .glb (buffer 0
// as the BIN chunk). The JSON is open (json()) so that a test can add anything, valid or not.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <glm/gtc/type_precision.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>
#include <nlohmann/json.hpp>

namespace pelt::test {

// The bytes of a vector of trivially copyable values, for GltfBuilder::add_view.
template <typename T>
std::span<const std::byte> bytes_of(const std::vector<T>& values) {
    return std::as_bytes(std::span<const T>(values));
}

// RFC 4648 base64 with padding, as data URIs carry it.
inline std::string base64(std::span<const std::byte> bytes) {
    static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (size_t i = 0; i < bytes.size(); i += 3) {
        const size_t n = std::min<size_t>(3, bytes.size() - i);
        uint32_t group = 0;
        for (size_t k = 0; k < 3; ++k) {
            group = group << 8 | (k < n ? uint32_t(bytes[i + k]) : 0u);
        }
        // n bytes fill n + 1 sextets; the rest of the quad is padding.
        for (size_t k = 0; k < 4; ++k) {
            out += k <= n ? kAlphabet[(group >> (18 - 6 * k)) & 63u] : '=';
        }
    }
    return out;
}

class GltfBuilder {
public:
    // asset.version "2.0", one buffer (index 0), scene 0 with no nodes yet.
    GltfBuilder() {
        json_ = {{"asset", {{"version", "2.0"}, {"generator", "pelt::test::GltfBuilder"}}},
                 {"scene", 0},
                 {"scenes", nlohmann::json::array({{{"nodes", nlohmann::json::array()}}})},
                 {"buffers", nlohmann::json::array({{{"byteLength", 0}}})},
                 {"bufferViews", nlohmann::json::array()},
                 {"accessors", nlohmann::json::array()}};
    }

    // The document, to add nodes, meshes, materials, skins, animations, extensions...
    nlohmann::json& json() { return json_; }
    const nlohmann::json& json() const { return json_; }
    // Buffer 0 as it will be written.
    const std::vector<std::byte>& buffer() const { return buffer_; }

    // Appends bytes to buffer 0, 4-byte aligned, without a view (compressed data an extension points to);
    // their byte offset.
    size_t add_bytes(std::span<const std::byte> bytes) {
        buffer_.resize((buffer_.size() + 3) / 4 * 4, std::byte{0});
        const size_t offset = buffer_.size();
        buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
        return offset;
    }

    // Appends bytes to buffer 0 (each view starts 4-byte aligned, as accessors of any component type
    // need) and returns the new bufferView index. target 0 writes no target.
    int add_view(std::span<const std::byte> bytes, int byte_stride = 0, int target = 0) {
        const size_t offset = add_bytes(bytes);
        nlohmann::json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes.size()}};
        if (byte_stride != 0) {
            view["byteStride"] = byte_stride;
        }
        if (target != 0) {
            view["target"] = target;
        }
        return append("bufferViews", std::move(view));
    }

    // A new accessor on `view` (a negative view writes none: the accessor is zeros, or only its sparse
    // values); component_type is the glTF number (5126 FLOAT...), type "SCALAR", "VEC2", ..., "MAT4".
    // `extra` is merged into the accessor object last (min/max, sparse, or a key to overwrite). Its index.
    int add_accessor(int view, int component_type, size_t count, const std::string& type,
                     bool normalized = false, size_t byte_offset = 0, const nlohmann::json& extra = {}) {
        nlohmann::json accessor = {{"componentType", component_type}, {"count", count}, {"type", type}};
        if (view >= 0) {
            accessor["bufferView"] = view;
        }
        if (normalized) {
            accessor["normalized"] = true;
        }
        if (byte_offset != 0) {
            accessor["byteOffset"] = byte_offset;
        }
        if (extra.is_object()) {
            accessor.update(extra);
        }
        return append("accessors", std::move(accessor));
    }

    // Tightly packed FLOAT data in a new view and accessor.
    int add_floats(const std::vector<float>& v) {
        return add_accessor(add_view(bytes_of(v)), 5126, v.size(), "SCALAR");
    }
    int add_vec2(const std::vector<glm::vec2>& v) {
        return add_accessor(add_view(bytes_of(v)), 5126, v.size(), "VEC2");
    }
    // With min/max, which glTF 2.0 requires of POSITION accessors.
    int add_vec3(const std::vector<glm::vec3>& v) {
        nlohmann::json min = nlohmann::json::array(), max = nlohmann::json::array();
        for (int c = 0; c < 3; ++c) {
            float lo = v.empty() ? 0.0f : v[0][c], hi = lo;
            for (const glm::vec3& p : v) {
                lo = std::min(lo, p[c]);
                hi = std::max(hi, p[c]);
            }
            min.push_back(lo);
            max.push_back(hi);
        }
        return add_accessor(add_view(bytes_of(v)), 5126, v.size(), "VEC3", false, 0,
                            {{"min", min}, {"max", max}});
    }
    int add_vec4(const std::vector<glm::vec4>& v) {
        return add_accessor(add_view(bytes_of(v)), 5126, v.size(), "VEC4");
    }
    // Column-major, as glTF and glm both store matrices.
    int add_mat4(const std::vector<glm::mat4>& v) {
        return add_accessor(add_view(bytes_of(v)), 5126, v.size(), "MAT4");
    }

    // SCALAR indices as UNSIGNED_BYTE (5121), UNSIGNED_SHORT (5123) or UNSIGNED_INT (5125); values that
    // do not fit are truncated, so a test can also write broken files.
    int add_indices(const std::vector<uint32_t>& v, int component_type = 5125) {
        return add_accessor(add_view(narrowed(std::span<const uint32_t>(v), component_type)), component_type,
                            v.size(), "SCALAR");
    }
    // VEC4 joints as UNSIGNED_BYTE (5121) or UNSIGNED_SHORT (5123).
    int add_joints(const std::vector<glm::u16vec4>& v, int component_type = 5123) {
        std::vector<uint32_t> flat;
        flat.reserve(v.size() * 4);
        for (const glm::u16vec4& j : v) {
            flat.insert(flat.end(), {j.x, j.y, j.z, j.w});
        }
        return add_accessor(add_view(narrowed(std::span<const uint32_t>(flat), component_type)),
                            component_type, v.size(), "VEC4");
    }

    // An RGBA8 image (rows top first), encoded as PNG in memory through OpenImageIO and stored in a buffer
    // view with mimeType image/png; the image index.
    int add_png_image(uint32_t width, uint32_t height, const std::vector<uint8_t>& rgba) {
        if (rgba.size() != size_t(width) * height * 4) {
            throw std::invalid_argument("GltfBuilder::add_png_image: expected width * height * 4 bytes");
        }
        std::vector<unsigned char> png;
        OIIO::Filesystem::IOVecOutput proxy(png);
        auto output = OIIO::ImageOutput::create("png");
        const OIIO::ImageSpec spec(int(width), int(height), 4, OIIO::TypeDesc::UINT8);
        if (!output || !output->set_ioproxy(&proxy) || !output->open("memory.png", spec) ||
            !output->write_image(OIIO::TypeDesc::UINT8, rgba.data()) || !output->close()) {
            throw std::runtime_error("GltfBuilder::add_png_image: cannot encode PNG: " +
                                     (output ? output->geterror() : OIIO::geterror()));
        }
        const int view = add_view(bytes_of(png));
        return append("images", {{"bufferView", view}, {"mimeType", "image/png"}});
    }

    // Convenience for the common shapes. A mesh of one primitive (an object with "attributes", ...); its
    // index.
    int add_mesh(const nlohmann::json& primitive, const std::string& name = "") {
        nlohmann::json mesh = {{"primitives", nlohmann::json::array({primitive})}};
        if (!name.empty()) {
            mesh["name"] = name;
        }
        return append("meshes", std::move(mesh));
    }
    // A node; with `root`, also one of scene 0's root nodes. Its index.
    int add_node(const nlohmann::json& node, bool root = true) {
        const int index = append("nodes", node.is_object() ? node : nlohmann::json::object());
        if (root) {
            json_["scenes"][0]["nodes"].push_back(index);
        }
        return index;
    }
    // Names an extension in extensionsUsed and, with `required`, in extensionsRequired.
    void use_extension(const std::string& name, bool required) {
        json_["extensionsUsed"].push_back(name);
        if (required) {
            json_["extensionsRequired"].push_back(name);
        }
    }
    // A further buffer, always embedded as a base64 data URI (a GLB has one BIN chunk only); its index.
    int add_buffer(std::span<const std::byte> bytes) {
        return append("buffers", {{"byteLength", bytes.size()},
                                  {"uri", "data:application/octet-stream;base64," + base64(bytes)}});
    }
    // A buffer view on any buffer, without touching buffer 0's bytes; its index.
    int add_view_on(int buffer, size_t byte_offset, size_t byte_length, int byte_stride = 0) {
        nlohmann::json view = {{"buffer", buffer}, {"byteOffset", byte_offset}, {"byteLength", byte_length}};
        if (byte_stride != 0) {
            view["byteStride"] = byte_stride;
        }
        return append("bufferViews", std::move(view));
    }

    // The document with buffer 0 embedded as a base64 data URI (unless the test gave it a uri of its own,
    // such as an external .bin it wrote from buffer()); path.
    std::filesystem::path write_gltf(const std::filesystem::path& path) const {
        nlohmann::json doc = document();
        if (doc.contains("buffers") && !buffer_.empty() && !doc["buffers"][0].contains("uri")) {
            doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(buffer_);
        }
        write_file(path, doc.dump(1));
        return path;
    }

    // The document as GLB: the JSON chunk (padded with spaces) and buffer 0 as the BIN chunk (padded with
    // zeros), omitted when buffer 0 is empty; path.
    std::filesystem::path write_glb(const std::filesystem::path& path) const {
        std::string text = document().dump();
        text.resize((text.size() + 3) / 4 * 4, ' ');
        std::vector<std::byte> bin = buffer_;
        bin.resize((bin.size() + 3) / 4 * 4, std::byte{0});
        const uint32_t length = uint32_t(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size()));
        std::string out;
        const auto u32 = [&out](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
        out += "glTF";
        u32(2);
        u32(length);
        u32(uint32_t(text.size()));
        u32(0x4E4F534Au); // "JSON"
        out += text;
        if (!bin.empty()) {
            u32(uint32_t(bin.size()));
            u32(0x004E4942u); // "BIN\0"
            out.append(reinterpret_cast<const char*>(bin.data()), bin.size());
        }
        write_file(path, out);
        return path;
    }

private:
    int append(const char* key, nlohmann::json value) {
        nlohmann::json& array = json_[key];
        if (!array.is_array()) {
            array = nlohmann::json::array();
        }
        array.push_back(std::move(value));
        return int(array.size() - 1);
    }

    // The values as 1, 2 or 4 byte unsigned integers for the glTF component type.
    static std::vector<std::byte> narrowed(std::span<const uint32_t> values, int component_type) {
        const size_t size = component_type == 5121 ? 1 : component_type == 5123 ? 2 : 4;
        std::vector<std::byte> out(values.size() * size);
        for (size_t i = 0; i < values.size(); ++i) {
            const uint32_t v = values[i];
            if (size == 1) {
                out[i] = std::byte(uint8_t(v));
            } else if (size == 2) {
                const uint16_t s = uint16_t(v);
                std::memcpy(out.data() + 2 * i, &s, 2);
            } else {
                std::memcpy(out.data() + 4 * i, &v, 4);
            }
        }
        return out;
    }

    // The JSON with buffer 0's byteLength filled in; without it when nothing was stored and it is the
    // only buffer (glTF requires byteLength >= 1).
    nlohmann::json document() const {
        nlohmann::json doc = json_;
        if (doc.contains("buffers") && doc["buffers"].is_array() && !doc["buffers"].empty()) {
            if (buffer_.empty() && doc["buffers"].size() == 1 && !doc["buffers"][0].contains("uri")) {
                doc.erase("buffers");
            } else if (!doc["buffers"][0].contains("byteLength") || doc["buffers"][0]["byteLength"] == 0) {
                doc["buffers"][0]["byteLength"] = buffer_.size();
            }
        }
        for (const char* key : {"bufferViews", "accessors"}) {
            if (doc.contains(key) && doc[key].empty()) {
                doc.erase(key); // glTF requires these arrays, when present, to be non-empty
            }
        }
        return doc;
    }

    static void write_file(const std::filesystem::path& path, const std::string& bytes) {
        std::ofstream out(path, std::ios::binary);
        out.write(bytes.data(), std::streamsize(bytes.size()));
        if (!out) {
            throw std::runtime_error("GltfBuilder: cannot write " + path.string());
        }
    }

    nlohmann::json json_;
    std::vector<std::byte> buffer_;
};

} // namespace pelt::test
