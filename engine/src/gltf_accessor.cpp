// glTF accessors, extensions and compression (gltf_accessor.h).
#include "gltf_accessor.h"

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>
#include <meshoptimizer.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <type_traits>
#include <utility>

#include "pelt/core/error.h"
#include "pelt/core/json_nesting.h"

namespace pelt::engine::gltf {

namespace {

constexpr int kByte = TINYGLTF_COMPONENT_TYPE_BYTE;
constexpr int kUnsignedByte = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
constexpr int kShort = TINYGLTF_COMPONENT_TYPE_SHORT;
constexpr int kUnsignedShort = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
constexpr int kUnsignedInt = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
constexpr int kFloat = TINYGLTF_COMPONENT_TYPE_FLOAT;

constexpr const char* kMeshopt = "EXT_meshopt_compression";
constexpr const char* kDraco = "KHR_draco_mesh_compression";

// Marks, in `extras`, what load_model put in place of data tinygltf would have refused to go without;
// decode_compression drops placeholder buffers' byte and never reads placeholder views.
constexpr const char* kPlaceholder = "pelt_placeholder";

// EXT_meshopt_compression's codecs cannot expand their input more than this: the attribute codec, the
// one that compresses best, spends at least 2 header bits on every 16 bytes (the triangle codec at
// least a byte per triangle, the index codec a byte per index). A view claiming more decoded bytes than
// this times its compressed bytes is refused before its output is allocated.
constexpr size_t kMaxMeshoptRatio = 64;

// ---------------------------------------------------------------------------------------------------------
// Names, for messages

std::string component_name(int component_type) {
    switch (component_type) {
    case kByte:
        return "BYTE";
    case kUnsignedByte:
        return "UNSIGNED_BYTE";
    case kShort:
        return "SHORT";
    case kUnsignedShort:
        return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_INT:
        return "INT";
    case kUnsignedInt:
        return "UNSIGNED_INT";
    case kFloat:
        return "FLOAT";
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
        return "DOUBLE";
    default:
        return "componentType " + std::to_string(component_type);
    }
}

std::string type_name(int type) {
    switch (type) {
    case TINYGLTF_TYPE_SCALAR:
        return "SCALAR";
    case TINYGLTF_TYPE_VEC2:
        return "VEC2";
    case TINYGLTF_TYPE_VEC3:
        return "VEC3";
    case TINYGLTF_TYPE_VEC4:
        return "VEC4";
    case TINYGLTF_TYPE_MAT2:
        return "MAT2";
    case TINYGLTF_TYPE_MAT3:
        return "MAT3";
    case TINYGLTF_TYPE_MAT4:
        return "MAT4";
    default:
        return "type " + std::to_string(type);
    }
}

const char* semantic_name(Semantic semantic) {
    switch (semantic) {
    case Semantic::position:
        return "POSITION";
    case Semantic::normal:
        return "NORMAL";
    case Semantic::tangent:
        return "TANGENT";
    case Semantic::texcoord:
        return "TEXCOORD";
    case Semantic::color:
        return "COLOR";
    case Semantic::joints:
        return "JOINTS";
    case Semantic::weights:
        return "WEIGHTS";
    case Semantic::indices:
        return "indices";
    case Semantic::animation_input:
        return "animation input";
    case Semantic::animation_output:
        return "animation output";
    case Semantic::inverse_bind_matrices:
        return "inverse bind matrices";
    }
    return "?";
}

// Bytes of one component; 0 for types no accessor read here stores.
size_t component_size(int component_type) {
    switch (component_type) {
    case kByte:
    case kUnsignedByte:
        return 1;
    case kShort:
    case kUnsignedShort:
        return 2;
    case kUnsignedInt:
    case kFloat:
        return 4;
    default:
        return 0;
    }
}

// ---------------------------------------------------------------------------------------------------------
// What each semantic accepts (glTF 2.0 3.7.2.1, 3.7.2.2, 3.11, 5.5; KHR_mesh_quantization)

struct Storage {
    int component_type;
    bool normalized;
    bool operator==(const Storage&) const = default;
};

std::string storage_name(Storage s) {
    return (s.normalized ? "normalized " : "") + component_name(s.component_type);
}

std::vector<int> allowed_types(Semantic semantic) {
    switch (semantic) {
    case Semantic::position:
    case Semantic::normal:
        return {TINYGLTF_TYPE_VEC3};
    case Semantic::tangent:
    case Semantic::weights:
    case Semantic::joints:
        return {TINYGLTF_TYPE_VEC4};
    case Semantic::texcoord:
        return {TINYGLTF_TYPE_VEC2};
    case Semantic::color:
        return {TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4};
    case Semantic::indices:
    case Semantic::animation_input:
        return {TINYGLTF_TYPE_SCALAR};
    case Semantic::animation_output:
        return {TINYGLTF_TYPE_SCALAR, TINYGLTF_TYPE_VEC3, TINYGLTF_TYPE_VEC4};
    case Semantic::inverse_bind_matrices:
        return {TINYGLTF_TYPE_MAT4};
    }
    return {};
}

// The storages glTF 2.0 allows for `semantic` with accessor type `type`, widened by KHR_mesh_quantization
// for POSITION, NORMAL, TANGENT and TEXCOORD (accepted whether or not the file names the extension).
std::vector<Storage> allowed_storage(Semantic semantic, int type) {
    const Storage f{kFloat, false};
    const Storage b{kByte, false}, nb{kByte, true}, ub{kUnsignedByte, false}, nub{kUnsignedByte, true};
    const Storage s{kShort, false}, ns{kShort, true}, us{kUnsignedShort, false}, nus{kUnsignedShort, true};
    switch (semantic) {
    case Semantic::position:
    case Semantic::texcoord:
        return {f, b, nb, ub, nub, s, ns, us, nus};
    case Semantic::normal:
    case Semantic::tangent:
        return {f, nb, ns};
    case Semantic::color:
    case Semantic::weights:
        return {f, nub, nus};
    case Semantic::joints:
        return {ub, us};
    case Semantic::indices:
        return {ub, us, {kUnsignedInt, false}};
    case Semantic::animation_input:
    case Semantic::inverse_bind_matrices:
        return {f};
    case Semantic::animation_output:
        // Translations and scales (VEC3) are FLOAT; rotations (VEC4) and morph weights (SCALAR) may be
        // normalized integers.
        if (type == TINYGLTF_TYPE_VEC3) {
            return {f};
        }
        return {f, nb, nub, ns, nus};
    }
    return {};
}

// Refuses an accessor whose type or storage `semantic` does not allow, naming what it does.
void check_storage(const tinygltf::Accessor& a, Semantic semantic, const std::string& name) {
    const std::vector<int> types = allowed_types(semantic);
    if (std::find(types.begin(), types.end(), a.type) == types.end()) {
        std::string expected;
        for (int t : types) {
            expected += (expected.empty() ? "" : " or ") + type_name(t);
        }
        throw Error(name + " has type " + type_name(a.type) + "; expected " + expected + " for " +
                    semantic_name(semantic));
    }
    const std::vector<Storage> storages = allowed_storage(semantic, a.type);
    if (std::find(storages.begin(), storages.end(), Storage{a.componentType, a.normalized}) ==
        storages.end()) {
        std::string expected;
        for (Storage s : storages) {
            expected += (expected.empty() ? "" : ", ") + storage_name(s);
        }
        throw Error(name + " stores " + storage_name({a.componentType, a.normalized}) + "; expected for " +
                    semantic_name(semantic) + " " + type_name(a.type) + " one of: " + expected);
    }
}

// ---------------------------------------------------------------------------------------------------------
// Bounds

// Whether `count` elements of `element` bytes, `stride` apart from `offset`, end within `length` bytes;
// without overflowing whatever the file claims.
bool range_fits(size_t offset, size_t stride, size_t count, size_t element, size_t length) {
    if (count == 0) {
        return offset <= length;
    }
    if (offset > length || element > length - offset) {
        return false;
    }
    const size_t room = length - offset - element;
    return count - 1 == 0 || (stride > 0 && count - 1 <= room / stride);
}

// The bytes of buffer view `index`, checked to lie in its buffer.
std::pair<const unsigned char*, size_t> view_span(const tinygltf::Model& model, int index,
                                                  const std::string& name) {
    if (index < 0 || size_t(index) >= model.bufferViews.size()) {
        throw Error(name + " names buffer view " + std::to_string(index) + ", which does not exist");
    }
    const tinygltf::BufferView& view = model.bufferViews[size_t(index)];
    if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size()) {
        throw Error(name + ": buffer view " + std::to_string(index) + " names buffer " +
                    std::to_string(view.buffer) + ", which does not exist");
    }
    const std::vector<unsigned char>& data = model.buffers[size_t(view.buffer)].data;
    if (!range_fits(view.byteOffset, 0, 1, view.byteLength, data.size())) {
        throw Error(name + ": buffer view " + std::to_string(index) + " (" + std::to_string(view.byteLength) +
                    " bytes from byteOffset " + std::to_string(view.byteOffset) +
                    ") reaches past the end of buffer " + std::to_string(view.buffer) + " (" +
                    std::to_string(data.size()) + " bytes)");
    }
    return {data.data() + view.byteOffset, view.byteLength};
}

// `length` bytes from `offset` in buffer view `view`, checked; `what` names them in messages.
const unsigned char* view_bytes(const tinygltf::Model& model, int view, size_t offset, size_t length,
                                const std::string& name, const std::string& what) {
    const auto [bytes, size] = view_span(model, view, name + " (" + what + ")");
    if (!range_fits(offset, 0, 1, length, size)) {
        throw Error(name + ": " + what + " need " + std::to_string(length) + " bytes from byteOffset " +
                    std::to_string(offset) + " of buffer view " + std::to_string(view) + ", which has " +
                    std::to_string(size));
    }
    return bytes + offset;
}

const tinygltf::Accessor& accessor_at(const tinygltf::Model& model, int index, const std::string& name) {
    if (index < 0 || size_t(index) >= model.accessors.size()) {
        throw Error(name + " does not exist");
    }
    const tinygltf::Accessor& a = model.accessors[size_t(index)];
    if (a.count > kMaxAccessorElements) {
        throw Error(name + " has " + std::to_string(a.count) + " elements; at most " +
                    std::to_string(kMaxAccessorElements) + " (2^26) are accepted");
    }
    return a;
}

// Where an accessor's elements lie in its buffer view, bounds-checked; no bytes without a buffer view.
struct Stored {
    const unsigned char* base = nullptr;
    size_t stride = 0;
};

Stored stored(const tinygltf::Model& model, const tinygltf::Accessor& a, size_t element_size,
              const std::string& name) {
    if (a.bufferView < 0) {
        return {};
    }
    const auto [bytes, size] = view_span(model, a.bufferView, name);
    const tinygltf::BufferView& view = model.bufferViews[size_t(a.bufferView)];
    const size_t stride = view.byteStride != 0 ? view.byteStride : element_size;
    if (stride < element_size) {
        throw Error(name + ": byteStride " + std::to_string(stride) + " of buffer view " +
                    std::to_string(a.bufferView) + " is smaller than an element (" +
                    std::to_string(element_size) + " bytes)");
    }
    if (!range_fits(a.byteOffset, stride, a.count, element_size, size)) {
        throw Error(name + ": " + std::to_string(a.count) + " elements of " + std::to_string(element_size) +
                    " bytes every " + std::to_string(stride) + " bytes from byteOffset " +
                    std::to_string(a.byteOffset) + " reach past the end of buffer view " +
                    std::to_string(a.bufferView) + " (" + std::to_string(size) + " bytes)");
    }
    return {bytes + a.byteOffset, stride};
}

// ---------------------------------------------------------------------------------------------------------
// Sparse accessors (glTF 2.0 3.6.2.3)

struct Sparse {
    std::vector<uint32_t> indices;         // strictly increasing, each < count
    const unsigned char* values = nullptr; // indices.size() tightly packed elements
};

template <typename T>
uint32_t load_uint(const unsigned char* p) {
    T value;
    std::memcpy(&value, p, sizeof(T));
    return uint32_t(value);
}

Sparse sparse_part(const tinygltf::Model& model, const tinygltf::Accessor& a, size_t element_size,
                   const std::string& name) {
    const auto& s = a.sparse;
    if (!s.isSparse) {
        return {};
    }
    if (s.count < 0 || size_t(s.count) > a.count) {
        throw Error(name + ": sparse count " + std::to_string(s.count) +
                    "; expected 1 to the accessor's count (" + std::to_string(a.count) + ")");
    }
    const size_t index_size = s.indices.componentType == kUnsignedByte    ? 1
                              : s.indices.componentType == kUnsignedShort ? 2
                              : s.indices.componentType == kUnsignedInt   ? 4
                                                                          : 0;
    if (index_size == 0) {
        throw Error(name + ": sparse indices have component type " + component_name(s.indices.componentType) +
                    "; expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
    }
    if (s.indices.byteOffset < 0 || s.values.byteOffset < 0) {
        throw Error(name + ": sparse byteOffset " +
                    std::to_string(std::min(s.indices.byteOffset, s.values.byteOffset)) + " is negative");
    }
    const size_t count = size_t(s.count);
    const unsigned char* index_bytes = view_bytes(model, s.indices.bufferView, size_t(s.indices.byteOffset),
                                                  count * index_size, name, "sparse indices");
    Sparse sparse;
    sparse.values = view_bytes(model, s.values.bufferView, size_t(s.values.byteOffset), count * element_size,
                               name, "sparse values");
    sparse.indices.resize(count);
    for (size_t k = 0; k < count; ++k) {
        const unsigned char* p = index_bytes + k * index_size;
        const uint32_t i = index_size == 1   ? p[0]
                           : index_size == 2 ? load_uint<uint16_t>(p)
                                             : load_uint<uint32_t>(p);
        if (i >= a.count) {
            throw Error(name + ": sparse index " + std::to_string(i) + " (entry " + std::to_string(k) +
                        ") is out of range; expected below the accessor's count (" + std::to_string(a.count) +
                        ")");
        }
        if (k > 0 && i <= sparse.indices[k - 1]) {
            throw Error(name + ": sparse index " + std::to_string(i) + " (entry " + std::to_string(k) +
                        ") does not follow " + std::to_string(sparse.indices[k - 1]) +
                        "; expected strictly increasing");
        }
        sparse.indices[k] = i;
    }
    return sparse;
}

// ---------------------------------------------------------------------------------------------------------
// Conversion

template <typename T>
float component_value(const unsigned char* p, bool normalized) {
    T c;
    std::memcpy(&c, p, sizeof(T));
    if constexpr (std::is_same_v<T, float>) {
        return c;
    } else if constexpr (std::is_signed_v<T>) {
        // The most negative value would be below -1: glTF clamps it (3.11).
        return normalized ? std::max(float(c) / float(std::numeric_limits<T>::max()), -1.0f) : float(c);
    } else {
        return normalized ? float(c) / float(std::numeric_limits<T>::max()) : float(c);
    }
}

template <typename T>
void convert_as(const unsigned char* base, size_t stride, size_t count, size_t components, bool normalized,
                float* out) {
    for (size_t e = 0; e < count; ++e) {
        const unsigned char* p = base + e * stride;
        for (size_t c = 0; c < components; ++c) {
            out[e * components + c] = component_value<T>(p + c * sizeof(T), normalized);
        }
    }
}

// `count` elements of `components` components of `component_type` (checked allowed) into floats.
void convert(int component_type, const unsigned char* base, size_t stride, size_t count, size_t components,
             bool normalized, float* out) {
    switch (component_type) {
    case kByte:
        return convert_as<int8_t>(base, stride, count, components, normalized, out);
    case kUnsignedByte:
        return convert_as<uint8_t>(base, stride, count, components, normalized, out);
    case kShort:
        return convert_as<int16_t>(base, stride, count, components, normalized, out);
    case kUnsignedShort:
        return convert_as<uint16_t>(base, stride, count, components, normalized, out);
    default:
        return convert_as<float>(base, stride, count, components, normalized, out);
    }
}

void convert_uints(int component_type, const unsigned char* base, size_t stride, size_t count,
                   size_t components, uint32_t* out) {
    const size_t size = component_size(component_type);
    for (size_t e = 0; e < count; ++e) {
        for (size_t c = 0; c < components; ++c) {
            const unsigned char* p = base + e * stride + c * size;
            out[e * components + c] = size == 1   ? p[0]
                                      : size == 2 ? load_uint<uint16_t>(p)
                                                  : load_uint<uint32_t>(p);
        }
    }
}

} // namespace

Floats read_floats(const tinygltf::Model& model, int accessor, Semantic semantic, const std::string& file,
                   const std::string& use) {
    const std::string name = file + ": accessor " + std::to_string(accessor) + " (" + use + ")";
    if (semantic == Semantic::indices || semantic == Semantic::joints) {
        throw Error(name + ": " + semantic_name(semantic) + " are integers; read them with read_uints");
    }
    const tinygltf::Accessor& a = accessor_at(model, accessor, name);
    check_storage(a, semantic, name);
    const size_t components = size_t(tinygltf::GetNumComponentsInType(uint32_t(a.type)));
    const size_t element_size = components * component_size(a.componentType);
    // Everything the file claims is checked against the bytes present before anything is allocated.
    const Stored base = stored(model, a, element_size, name);
    const Sparse sparse = sparse_part(model, a, element_size, name);

    Floats out;
    out.components = uint32_t(components);
    out.count = a.count;
    out.values.assign(a.count * components, 0.0f);
    if (base.base != nullptr) {
        convert(a.componentType, base.base, base.stride, a.count, components, a.normalized,
                out.values.data());
    }
    if (!sparse.indices.empty()) {
        std::vector<float> values(sparse.indices.size() * components);
        convert(a.componentType, sparse.values, element_size, sparse.indices.size(), components, a.normalized,
                values.data());
        for (size_t k = 0; k < sparse.indices.size(); ++k) {
            std::copy_n(values.begin() + std::ptrdiff_t(k * components), components,
                        out.values.begin() + std::ptrdiff_t(sparse.indices[k] * components));
        }
    }
    for (size_t i = 0; i < out.values.size(); ++i) {
        if (!std::isfinite(out.values[i])) {
            throw Error(name + " holds a NaN or infinite value at element " + std::to_string(i / components));
        }
    }
    return out;
}

std::vector<uint32_t> read_uints(const tinygltf::Model& model, int accessor, Semantic semantic,
                                 const std::string& file, const std::string& use,
                                 uint32_t components_expected) {
    const std::string name = file + ": accessor " + std::to_string(accessor) + " (" + use + ")";
    if (semantic != Semantic::indices && semantic != Semantic::joints) {
        throw Error(name + ": " + semantic_name(semantic) + " are not integers; read them with read_floats");
    }
    const tinygltf::Accessor& a = accessor_at(model, accessor, name);
    check_storage(a, semantic, name);
    const size_t components = size_t(tinygltf::GetNumComponentsInType(uint32_t(a.type)));
    if (components != components_expected) {
        throw Error(name + " has type " + type_name(a.type) + "; expected " +
                    std::to_string(components_expected) + " components");
    }
    const size_t element_size = components * component_size(a.componentType);
    const Stored base = stored(model, a, element_size, name);
    const Sparse sparse = sparse_part(model, a, element_size, name);

    std::vector<uint32_t> out(a.count * components, 0u);
    if (base.base != nullptr) {
        convert_uints(a.componentType, base.base, base.stride, a.count, components, out.data());
    }
    if (!sparse.indices.empty()) {
        std::vector<uint32_t> values(sparse.indices.size() * components);
        convert_uints(a.componentType, sparse.values, element_size, sparse.indices.size(), components,
                      values.data());
        for (size_t k = 0; k < sparse.indices.size(); ++k) {
            std::copy_n(values.begin() + std::ptrdiff_t(k * components), components,
                        out.begin() + std::ptrdiff_t(sparse.indices[k] * components));
        }
    }
    return out;
}

// ---------------------------------------------------------------------------------------------------------
// Extensions

namespace {

// Extensions a file may require: what read_floats (quantization), decode_compression (meshopt, draco)
// and the material loader (texture transforms) handle.
const std::array<const char*, 4> kSupportedRequired = {kMeshopt, kDraco, "KHR_mesh_quantization",
                                                       "KHR_texture_transform"};

} // namespace

void check_required_extensions(const tinygltf::Model& model, const std::string& file) {
    for (const std::string& required : model.extensionsRequired) {
        if (std::find(kSupportedRequired.begin(), kSupportedRequired.end(), required) !=
            kSupportedRequired.end()) {
            continue;
        }
        std::string supported;
        for (const char* s : kSupportedRequired) {
            supported += (supported.empty() ? "" : ", ") + std::string(s);
        }
        throw Error(file + ": requires the glTF extension '" + required + "', which Pelt does not support; " +
                    "supported: " + supported);
    }
}

// ---------------------------------------------------------------------------------------------------------
// Loading through tinygltf

namespace {

std::vector<unsigned char> read_file(const std::filesystem::path& path, const std::string& file) {
    std::ifstream in(path, std::ios::binary);
    std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) {
        throw Error(file + ": cannot be read");
    }
    return bytes;
}

bool has_extension(const nlohmann::json& object, const char* extension) {
    return object.is_object() && object.contains("extensions") && object["extensions"].is_object() &&
           object["extensions"].contains(extension) && object["extensions"][extension].is_object();
}

void mark_placeholder(nlohmann::json& object, const char* what) {
    if (!object.contains("extras") || !object["extras"].is_object()) {
        object["extras"] = nlohmann::json::object();
    }
    object["extras"][kPlaceholder] = what;
}

// Buffers without uri: a meshopt fallback buffer gets a one-byte placeholder (tinygltf 2.7 cannot load a
// buffer with neither uri nor BIN chunk, nor an empty data URI); any other is an error, except buffer 0
// of a .glb, the BIN chunk. True when something changed.
bool patch_buffers(nlohmann::json& doc, bool glb, const std::string& file) {
    if (!doc.contains("buffers") || !doc["buffers"].is_array()) {
        return false;
    }
    bool changed = false;
    for (size_t i = 0; i < doc["buffers"].size(); ++i) {
        nlohmann::json& buffer = doc["buffers"][i];
        if (!buffer.is_object() || buffer.contains("uri") || (glb && i == 0)) {
            continue;
        }
        const bool flagged =
            has_extension(buffer, kMeshopt) && buffer["extensions"][kMeshopt].value("fallback", false);
        size_t uses = 0, compressed = 0;
        if (doc.contains("bufferViews") && doc["bufferViews"].is_array()) {
            for (const nlohmann::json& view : doc["bufferViews"]) {
                if (view.is_object() && view.value("buffer", -1) == int(i)) {
                    ++uses;
                    compressed += has_extension(view, kMeshopt) ? 1 : 0;
                }
            }
        }
        if (!flagged && (uses == 0 || compressed != uses)) {
            throw Error(file + ": not a valid glTF 2.0 file: buffer " + std::to_string(i) + " has no uri" +
                        (glb ? "; in a .glb only buffer 0 refers to the BIN chunk" : "") +
                        " (without uri a buffer can only be an EXT_meshopt_compression fallback, used by "
                        "compressed buffer views alone)");
        }
        buffer["uri"] = "data:application/octet-stream;base64,AA==";
        buffer["byteLength"] = 1;
        mark_placeholder(buffer, kMeshopt);
        changed = true;
    }
    return changed;
}

// A URI with its percent-escapes decoded, as tinygltf decodes it before opening the file.
std::string percent_decoded(const std::string& uri) {
    std::string out;
    for (size_t i = 0; i < uri.size(); ++i) {
        if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
            out += char(std::stoi(uri.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            out += uri[i];
        }
    }
    return out;
}

// The buffers' and images' URIs: a data: URI, or a path relative to the model's file (glTF's relative
// references). An absolute path, or any other scheme (file:, http:, a drive letter), would let a model
// read whatever file it names; refused with the URI (docs/reliability.md "Limits and checks").
void check_uris(const nlohmann::json& doc, const std::string& file) {
    for (const char* array : {"buffers", "images"}) {
        if (!doc.contains(array) || !doc[array].is_array()) {
            continue;
        }
        for (size_t i = 0; i < doc[array].size(); ++i) {
            const nlohmann::json& item = doc[array][i];
            if (!item.is_object() || !item.contains("uri") || !item["uri"].is_string()) {
                continue;
            }
            const std::string uri = item["uri"].get<std::string>();
            if (uri.rfind("data:", 0) == 0) {
                continue;
            }
            const std::string path = percent_decoded(uri);
            const size_t colon = path.find(':');
            const size_t slash = path.find_first_of("/\\");
            const bool scheme = colon != std::string::npos && (slash == std::string::npos || colon < slash);
            const bool absolute = !path.empty() && (path[0] == '/' || path[0] == '\\');
            if (scheme || absolute) {
                throw Error(file + ": " + array + "[" + std::to_string(i) + "].uri '" + uri.substr(0, 200) +
                            "' is " + (scheme ? "a URI with a scheme" : "an absolute path") +
                            "; Pelt reads data: URIs and paths relative to the model's file");
            }
        }
    }
}

// tinygltf 2.7 keeps integers inside extension objects as int: larger ones would wrap silently.
void check_meshopt_integers(const nlohmann::json& doc, const std::string& file) {
    if (!doc.contains("bufferViews") || !doc["bufferViews"].is_array()) {
        return;
    }
    for (size_t i = 0; i < doc["bufferViews"].size(); ++i) {
        const nlohmann::json& view = doc["bufferViews"][i];
        if (!has_extension(view, kMeshopt)) {
            continue;
        }
        for (const auto& [key, value] : view["extensions"][kMeshopt].items()) {
            if (value.is_number() &&
                !(value.get<double>() >= 0.0 && value.get<double>() <= double(INT_MAX))) {
                throw Error(file + ": buffer view " + std::to_string(i) + " (EXT_meshopt_compression): " +
                            key + " " + value.dump() + " is out of range; expected 0 to 2^31 - 1");
            }
        }
    }
}

// Draco primitives' indices accessors without a buffer view, which tinygltf 2.7 refuses ("invalid
// bufferView"), get an empty placeholder view. True when something changed.
bool patch_draco_indices(nlohmann::json& doc) {
    if (!doc.contains("meshes") || !doc["meshes"].is_array() || !doc.contains("accessors") ||
        !doc["accessors"].is_array()) {
        return false;
    }
    bool changed = false;
    for (nlohmann::json& mesh : doc["meshes"]) {
        if (!mesh.is_object() || !mesh.contains("primitives") || !mesh["primitives"].is_array()) {
            continue;
        }
        for (nlohmann::json& primitive : mesh["primitives"]) {
            if (!has_extension(primitive, kDraco) || !primitive.contains("indices") ||
                !primitive["indices"].is_number_unsigned()) {
                continue;
            }
            const size_t index = primitive["indices"].get<size_t>();
            if (index >= doc["accessors"].size() || !doc["accessors"][index].is_object() ||
                doc["accessors"][index].contains("bufferView")) {
                continue;
            }
            if (!doc.contains("bufferViews") || !doc["bufferViews"].is_array()) {
                doc["bufferViews"] = nlohmann::json::array();
            }
            nlohmann::json view = {{"buffer", 0}, {"byteLength", 0}};
            mark_placeholder(view, kDraco);
            doc["bufferViews"].push_back(std::move(view));
            doc["accessors"][index]["bufferView"] = doc["bufferViews"].size() - 1;
            changed = true;
        }
    }
    return changed;
}

// Refuses JSON text nested deeper than kMaxJsonDepth, found without parsing (strings skipped, brackets
// counted), so that no input reaches tinygltf's recursive reader.
void check_nesting(const unsigned char* text, size_t size, size_t offset, const std::string& file) {
    const JsonNesting nesting =
        scan_json_nesting(std::string_view(reinterpret_cast<const char*>(text), size), kMaxJsonDepth);
    if (nesting.too_deep_at != std::string_view::npos) {
        throw Error(file + ": JSON nested more than " + std::to_string(kMaxJsonDepth) +
                    " levels deep at byte " + std::to_string(offset + nesting.too_deep_at) +
                    " (the limit is " + std::to_string(kMaxJsonDepth) + " levels of arrays and objects)");
    }
}

// The JSON chunk of a GLB as its header declares it, clipped to the file (tinygltf checks the rest).
std::pair<size_t, size_t> declared_json_chunk(const std::vector<unsigned char>& bytes) {
    if (bytes.size() < 20) {
        return {0, 0};
    }
    uint32_t length = 0;
    std::memcpy(&length, bytes.data() + 12, 4);
    return {20, std::min<size_t>(length, bytes.size() - 20)};
}

// The JSON chunk of a well-formed GLB: its offset and length; {0, 0} otherwise (tinygltf then says why).
std::pair<size_t, size_t> glb_json_chunk(const std::vector<unsigned char>& bytes) {
    uint32_t length = 0, type = 0;
    if (bytes.size() < 20) {
        return {0, 0};
    }
    std::memcpy(&length, bytes.data() + 12, 4);
    std::memcpy(&type, bytes.data() + 16, 4);
    if (type != 0x4E4F534Au || length > bytes.size() - 20) {
        return {0, 0};
    }
    return {20, length};
}

} // namespace

void load_model(tinygltf::TinyGLTF& loader, tinygltf::Model& model, const std::filesystem::path& path,
                const std::string& file) {
    std::vector<unsigned char> bytes = read_file(path, file);
    const bool glb = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    const auto [scan_offset, scan_length] =
        glb ? declared_json_chunk(bytes) : std::pair<size_t, size_t>{0, bytes.size()};
    check_nesting(bytes.data() + scan_offset, scan_length, scan_offset, file);
    const auto [json_offset, json_length] =
        glb ? glb_json_chunk(bytes) : std::pair<size_t, size_t>{0, bytes.size()};
    nlohmann::json doc =
        nlohmann::json::parse(bytes.begin() + std::ptrdiff_t(json_offset),
                              bytes.begin() + std::ptrdiff_t(json_offset + json_length), nullptr, false);
    if (doc.is_object()) {
        check_uris(doc, file);
        check_meshopt_integers(doc, file);
        const bool buffers_changed = patch_buffers(doc, glb, file);
        const bool views_changed = patch_draco_indices(doc);
        if (buffers_changed || views_changed) {
            std::string text = doc.dump();
            if (glb) {
                text.resize((text.size() + 3) / 4 * 4, ' '); // chunks are 4-byte aligned
                const uint32_t text_length = uint32_t(text.size());
                std::vector<unsigned char> out(bytes.begin(), bytes.begin() + 20);
                out.insert(out.end(), text.begin(), text.end());
                out.insert(out.end(), bytes.begin() + std::ptrdiff_t(json_offset + json_length), bytes.end());
                const uint32_t total = uint32_t(out.size());
                std::memcpy(out.data() + 8, &total, 4);
                std::memcpy(out.data() + 12, &text_length, 4);
                bytes = std::move(out);
            } else {
                bytes.assign(text.begin(), text.end());
            }
        }
    }
    if (bytes.size() > std::numeric_limits<unsigned int>::max()) {
        throw Error(file + ": " + std::to_string(bytes.size()) + " bytes; tinygltf reads at most 4 GiB");
    }
    std::string error, warning;
    const std::string base_dir = path.parent_path().string();
    const bool ok = glb ? loader.LoadBinaryFromMemory(&model, &error, &warning, bytes.data(),
                                                      static_cast<unsigned int>(bytes.size()), base_dir)
                        : loader.LoadASCIIFromString(&model, &error, &warning,
                                                     reinterpret_cast<const char*>(bytes.data()),
                                                     static_cast<unsigned int>(bytes.size()), base_dir);
    if (!ok) {
        throw Error(file + ": not a valid glTF 2.0 file: " + (error.empty() ? warning : error));
    }
}

// ---------------------------------------------------------------------------------------------------------
// EXT_meshopt_compression

namespace {

bool is_placeholder(const tinygltf::Value& extras) {
    return extras.IsObject() && extras.Has(kPlaceholder);
}

// A non-negative integer member of an extension object; `fallback` when absent, or an error when it is
// negative (no default).
size_t integer_member(const tinygltf::Value& object, const char* key, long long fallback,
                      const std::string& name) {
    if (!object.Has(key)) {
        if (fallback < 0) {
            throw Error(name + " has no " + key + "; expected a non-negative integer");
        }
        return size_t(fallback);
    }
    const tinygltf::Value& value = object.Get(key);
    const double number = value.IsNumber() ? value.GetNumberAsDouble() : -1.0;
    if (!(number >= 0.0) || number != std::floor(number)) {
        throw Error(name + ": " + key + " is not a non-negative integer");
    }
    return size_t(number);
}

std::string string_member(const tinygltf::Value& object, const char* key, const char* fallback,
                          const std::string& name) {
    if (!object.Has(key)) {
        if (fallback == nullptr) {
            throw Error(name + " has no " + key);
        }
        return fallback;
    }
    const tinygltf::Value& value = object.Get(key);
    if (!value.IsString()) {
        throw Error(name + ": " + key + " is not a string");
    }
    return value.Get<std::string>();
}

int add_buffer(tinygltf::Model& model, std::vector<unsigned char> data, const std::string& name) {
    tinygltf::Buffer buffer;
    buffer.name = name;
    buffer.data = std::move(data);
    model.buffers.push_back(std::move(buffer));
    return int(model.buffers.size() - 1);
}

// Checks the extension object against its bufferView (EXT_meshopt_compression "For the extension object
// to be valid") so that the decoders' own assertions can never fire.
void check_meshopt_layout(const tinygltf::BufferView& view, size_t stride, size_t count,
                          const std::string& mode, const std::string& filter, const std::string& name) {
    if (mode != "ATTRIBUTES" && mode != "TRIANGLES" && mode != "INDICES") {
        throw Error(name + ": mode '" + mode + "'; expected ATTRIBUTES, TRIANGLES or INDICES");
    }
    if (filter != "NONE" && filter != "OCTAHEDRAL" && filter != "QUATERNION" && filter != "EXPONENTIAL") {
        throw Error(name + ": filter '" + filter + "'; expected NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL");
    }
    const std::string layout = " (mode " + mode + ", filter " + filter + ", byteStride " +
                               std::to_string(stride) + ", count " + std::to_string(count) + ")";
    if (view.byteStride != 0 && view.byteStride != stride) {
        throw Error(name + ": byteStride " + std::to_string(stride) + " differs from the buffer view's " +
                    std::to_string(view.byteStride));
    }
    if (count > kMaxAccessorElements) {
        throw Error(name + ": count " + std::to_string(count) + "; at most " +
                    std::to_string(kMaxAccessorElements) + " (2^26) elements are accepted");
    }
    if (stride == 0 || stride > 256 || view.byteLength != stride * count) {
        throw Error(name + ": the buffer view's byteLength " + std::to_string(view.byteLength) +
                    " is not byteStride times count" + layout);
    }
    const bool indices = mode != "ATTRIBUTES";
    const bool ok =
        indices ? (stride == 2 || stride == 4) && filter == "NONE" && (mode == "INDICES" || count % 3 == 0)
                : stride % 4 == 0 && (filter != "OCTAHEDRAL" || stride == 4 || stride == 8) &&
                      (filter != "QUATERNION" || stride == 8);
    if (!ok) {
        throw Error(
            name + ": invalid layout" + layout +
            "; expected ATTRIBUTES with byteStride a multiple of 4 (OCTAHEDRAL 4 or 8, QUATERNION 8), "
            "or TRIANGLES (count a multiple of 3) / INDICES with byteStride 2 or 4 and filter NONE");
    }
}

void decode_meshopt_view(tinygltf::Model& model, size_t index, const std::string& file) {
    const std::string name = file + ": buffer view " + std::to_string(index) + " (EXT_meshopt_compression)";
    tinygltf::BufferView& view = model.bufferViews[index];
    const tinygltf::Value& ext = view.extensions.at(kMeshopt);
    const size_t source = integer_member(ext, "buffer", -1, name);
    const size_t offset = integer_member(ext, "byteOffset", 0, name);
    const size_t length = integer_member(ext, "byteLength", -1, name);
    const size_t stride = integer_member(ext, "byteStride", -1, name);
    const size_t count = integer_member(ext, "count", -1, name);
    const std::string mode = string_member(ext, "mode", nullptr, name);
    const std::string filter = string_member(ext, "filter", "NONE", name);
    check_meshopt_layout(view, stride, count, mode, filter, name);
    if (source >= model.buffers.size() || is_placeholder(model.buffers[source].extras)) {
        throw Error(name + ": buffer " + std::to_string(source) + " does not exist or holds no data");
    }
    const std::vector<unsigned char>& data = model.buffers[source].data;
    if (!range_fits(offset, 0, 1, length, data.size())) {
        throw Error(name + ": " + std::to_string(length) + " compressed bytes from byteOffset " +
                    std::to_string(offset) + " reach past the end of buffer " + std::to_string(source) +
                    " (" + std::to_string(data.size()) + " bytes)");
    }
    if (stride * count > kMaxMeshoptRatio * length) {
        throw Error(name + ": " + std::to_string(stride * count) + " bytes cannot come from " +
                    std::to_string(length) + " compressed bytes (at most " +
                    std::to_string(kMaxMeshoptRatio) + " times as many)");
    }
    std::vector<unsigned char> decoded(stride * count);
    const unsigned char* compressed = data.data() + offset;
    const int status = mode == "ATTRIBUTES"
                           ? meshopt_decodeVertexBuffer(decoded.data(), count, stride, compressed, length)
                       : mode == "TRIANGLES"
                           ? meshopt_decodeIndexBuffer(decoded.data(), count, stride, compressed, length)
                           : meshopt_decodeIndexSequence(decoded.data(), count, stride, compressed, length);
    if (status != 0) {
        throw Error(name + ": the " + mode + " data does not decode (meshoptimizer error " +
                    std::to_string(status) + "); the file is damaged or uses a newer bitstream version");
    }
    if (filter == "OCTAHEDRAL") {
        meshopt_decodeFilterOct(decoded.data(), count, stride);
    } else if (filter == "QUATERNION") {
        meshopt_decodeFilterQuat(decoded.data(), count, stride);
    } else if (filter == "EXPONENTIAL") {
        meshopt_decodeFilterExp(decoded.data(), count, stride);
    }
    view.buffer = add_buffer(model, std::move(decoded), "decoded buffer view " + std::to_string(index));
    view.byteOffset = 0;
    view.extensions.erase(kMeshopt);
}

// ---------------------------------------------------------------------------------------------------------
// KHR_draco_mesh_compression

std::string primitive_name(const tinygltf::Model& model, size_t mesh, size_t primitive) {
    const std::string& mesh_name = model.meshes[mesh].name;
    return (mesh_name.empty() ? "mesh " + std::to_string(mesh) : "mesh '" + mesh_name + "'") + " primitive " +
           std::to_string(primitive);
}

template <typename T>
bool append_values(const draco::PointAttribute& attribute, size_t points, int components,
                   std::vector<unsigned char>& out) {
    std::vector<T> values(points * size_t(components));
    for (size_t p = 0; p < points; ++p) {
        const draco::AttributeValueIndex value = attribute.mapped_index(draco::PointIndex(uint32_t(p)));
        if (!attribute.ConvertValue<T>(value, int8_t(components), values.data() + p * size_t(components))) {
            return false;
        }
    }
    const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
    out.insert(out.end(), bytes, bytes + values.size() * sizeof(T));
    return true;
}

// A decoded attribute in the accessor's own storage (as the extension requires the accessor to describe
// the decoded data), appended 4-byte aligned to `out`; its byte offset there.
size_t append_attribute(const draco::PointAttribute& attribute, const tinygltf::Accessor& a, size_t points,
                        std::vector<unsigned char>& out, const std::string& name) {
    const int components = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    if (components != attribute.num_components() || components > 4) {
        throw Error(name + ": the accessor's type " + type_name(a.type) + " does not match the " +
                    std::to_string(attribute.num_components()) + " components of the decoded attribute");
    }
    out.resize((out.size() + 3) / 4 * 4);
    const size_t offset = out.size();
    bool ok = false;
    switch (a.componentType) {
    case kByte:
        ok = append_values<int8_t>(attribute, points, components, out);
        break;
    case kUnsignedByte:
        ok = append_values<uint8_t>(attribute, points, components, out);
        break;
    case kShort:
        ok = append_values<int16_t>(attribute, points, components, out);
        break;
    case kUnsignedShort:
        ok = append_values<uint16_t>(attribute, points, components, out);
        break;
    case kUnsignedInt:
        ok = append_values<uint32_t>(attribute, points, components, out);
        break;
    case kFloat:
        ok = append_values<float>(attribute, points, components, out);
        break;
    default:
        throw Error(name + ": the accessor's component type " + component_name(a.componentType) +
                    " cannot hold decoded data");
    }
    if (!ok) {
        throw Error(name + ": the decoded values do not fit the accessor's component type " +
                    component_name(a.componentType));
    }
    return offset;
}

// The triangles' corners as the indices accessor stores them, appended 4-byte aligned; their offset.
size_t append_indices(const draco::Mesh& mesh, const tinygltf::Accessor& a, std::vector<unsigned char>& out,
                      const std::string& name) {
    const size_t size = component_size(a.componentType);
    if (a.type != TINYGLTF_TYPE_SCALAR || a.componentType == kFloat || size == 0 ||
        a.componentType == kByte || a.componentType == kShort) {
        throw Error(name + ": indices accessor stores " + component_name(a.componentType) + " " +
                    type_name(a.type) + "; expected SCALAR UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
    }
    if (size < 4 && mesh.num_points() > (size_t(1) << (8 * size))) {
        throw Error(name + ": " + std::to_string(mesh.num_points()) +
                    " decoded vertices do not fit the indices' " + component_name(a.componentType));
    }
    out.resize((out.size() + 3) / 4 * 4);
    const size_t offset = out.size();
    out.resize(offset + size_t(mesh.num_faces()) * 3 * size);
    unsigned char* p = out.data() + offset;
    for (draco::FaceIndex f(0); f < mesh.num_faces(); ++f) {
        for (const draco::PointIndex& corner : mesh.face(f)) {
            const uint32_t v = corner.value();
            if (size == 1) {
                *p = uint8_t(v);
            } else if (size == 2) {
                const uint16_t s = uint16_t(v);
                std::memcpy(p, &s, 2);
            } else {
                std::memcpy(p, &v, 4);
            }
            p += size;
        }
    }
    return offset;
}

// The compressed bytes of a draco primitive, decoded; errors name the primitive.
std::unique_ptr<draco::Mesh> decode_draco_bytes(const tinygltf::Model& model, int view,
                                                const std::string& name) {
    const auto [bytes, size] = view_span(model, view, name);
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bytes), size);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok()) {
        throw Error(name + ": buffer view " + std::to_string(view) +
                    " does not decode as a draco mesh: " + decoded.status().error_msg_string());
    }
    std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
    if (mesh == nullptr) {
        throw Error(name + ": buffer view " + std::to_string(view) + " does not decode as a draco mesh");
    }
    return mesh;
}

// Which draco data each accessor was filled from (buffer view, attribute id; -1 for indices), so that an
// accessor two primitives share is decoded once and one that two draco sources claim is refused.
using DracoSources = std::map<int, std::pair<int, int>>;

bool claim(DracoSources& sources, int accessor, std::pair<int, int> source, const std::string& name) {
    const auto [it, inserted] = sources.try_emplace(accessor, source);
    if (!inserted && it->second != source) {
        throw Error(name + ": accessor " + std::to_string(accessor) +
                    " is also decoded from other draco data; expected each accessor filled from one source");
    }
    return inserted;
}

void decode_draco_primitive(tinygltf::Model& model, size_t mesh_index, size_t p, DracoSources& sources,
                            const std::string& file) {
    const std::string name =
        file + ": " + primitive_name(model, mesh_index, p) + " (KHR_draco_mesh_compression)";
    tinygltf::Primitive& primitive = model.meshes[mesh_index].primitives[p];
    const tinygltf::Value& ext = primitive.extensions.at(kDraco);
    const int view = int(integer_member(ext, "bufferView", -1, name));
    if (primitive.mode != TINYGLTF_MODE_TRIANGLES && primitive.mode != -1) {
        throw Error(name + ": mode " + std::to_string(primitive.mode) +
                    "; expected TRIANGLES (4), as draco decodes");
    }
    if (primitive.indices < 0) {
        throw Error(name + " has no indices; expected an accessor for the decoded triangles");
    }
    const tinygltf::Value& attributes = ext.Get("attributes");
    const tinygltf::Accessor& indices = accessor_at(model, primitive.indices, name + ": indices accessor");
    // Draco sizes its output by its own header; the accessors' counts are checked against it after.
    const std::unique_ptr<draco::Mesh> mesh = decode_draco_bytes(model, view, name);
    std::vector<unsigned char> data;
    struct Placed {
        int accessor;
        size_t offset, length; // in `data`
    };
    std::vector<Placed> placed;
    const auto place = [&](int accessor, size_t offset) {
        placed.push_back({accessor, offset, data.size() - offset});
    };
    if (indices.count != size_t(mesh->num_faces()) * 3) {
        throw Error(name + ": indices accessor " + std::to_string(primitive.indices) + " has count " +
                    std::to_string(indices.count) + "; expected " +
                    std::to_string(size_t(mesh->num_faces()) * 3) + " (3 per decoded triangle)");
    }
    if (claim(sources, primitive.indices, {view, -1}, name)) {
        place(primitive.indices, append_indices(*mesh, indices, data, name));
    }
    for (const std::string& semantic :
         attributes.IsObject() ? attributes.Keys() : std::vector<std::string>{}) {
        const std::string at = name + ": attribute " + semantic;
        const auto it = primitive.attributes.find(semantic);
        if (it == primitive.attributes.end()) {
            throw Error(at + " is compressed but not among the primitive's attributes");
        }
        const int id = int(integer_member(attributes, semantic.c_str(), -1, at));
        const draco::PointAttribute* attribute = mesh->GetAttributeByUniqueId(uint32_t(id));
        if (attribute == nullptr) {
            throw Error(at + ": the draco data has no attribute with id " + std::to_string(id));
        }
        const tinygltf::Accessor& a = accessor_at(model, it->second, at + " accessor");
        if (a.count != mesh->num_points() || a.sparse.isSparse) {
            throw Error(at + ": accessor " + std::to_string(it->second) + " has count " +
                        std::to_string(a.count) + (a.sparse.isSparse ? " and is sparse" : "") +
                        "; expected " + std::to_string(mesh->num_points()) +
                        " (the decoded vertices), not sparse");
        }
        if (claim(sources, it->second, {view, id}, at)) {
            place(it->second, append_attribute(*attribute, a, mesh->num_points(), data, at));
        }
    }
    const int buffer = add_buffer(model, std::move(data), "decoded " + primitive_name(model, mesh_index, p));
    for (const Placed& decoded : placed) {
        tinygltf::BufferView decoded_view;
        decoded_view.buffer = buffer;
        decoded_view.byteOffset = decoded.offset;
        decoded_view.byteLength = decoded.length;
        model.bufferViews.push_back(std::move(decoded_view));
        tinygltf::Accessor& a = model.accessors[size_t(decoded.accessor)];
        a.bufferView = int(model.bufferViews.size() - 1);
        a.byteOffset = 0;
    }
    primitive.extensions.erase(kDraco);
}

} // namespace

void decode_compression(tinygltf::Model& model, const std::string& file) {
    for (tinygltf::Buffer& buffer : model.buffers) {
        if (is_placeholder(buffer.extras)) {
            buffer.data.clear(); // load_model's placeholder byte
        }
    }
    for (size_t i = 0; i < model.bufferViews.size(); ++i) {
        if (model.bufferViews[i].extensions.count(kMeshopt) != 0) {
            decode_meshopt_view(model, i, file);
        }
    }
    for (size_t i = 0; i < model.bufferViews.size(); ++i) {
        const tinygltf::BufferView& view = model.bufferViews[i];
        if (view.buffer >= 0 && size_t(view.buffer) < model.buffers.size() && view.byteLength > 0 &&
            is_placeholder(model.buffers[size_t(view.buffer)].extras)) {
            throw Error(file + ": buffer view " + std::to_string(i) +
                        " is not compressed but lies in buffer " + std::to_string(view.buffer) +
                        ", an EXT_meshopt_compression fallback without data; expected compressed views only");
        }
    }
    DracoSources sources;
    for (size_t m = 0; m < model.meshes.size(); ++m) {
        for (size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
            if (model.meshes[m].primitives[p].extensions.count(kDraco) != 0) {
                decode_draco_primitive(model, m, p, sources, file);
            }
        }
    }
}

} // namespace pelt::engine::gltf
