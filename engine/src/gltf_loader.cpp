// glTF 2.0 models (docs/meshes.md "Loading glTF", docs/characters.md): the scene's node tree, its
// primitives in bind space with their joint influences, materials and base colour textures, skins and
// animations, through Debian's shared libtinygltf; accessors through gltf_accessor.h.
#include <tiny_gltf.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <glm/geometric.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <numeric>
#include <string>
#include <unordered_map>

#include "common/cxx.h"
#include "gltf_accessor.h"
#include "pelt/core/error.h"
#include "pelt/engine/model.h"

namespace pelt::engine {

namespace {

using gltf::Semantic;

// A file tangent must leave the normal by at least this sine (0.06 degrees): closer, what is left across
// the surface is under a thousandth of it, a remainder of rounding or of a broken exporter (docs/meshes.md).
constexpr double kMinTangentSine = 1e-3;
// A file quaternion (node rotation, rotation key) may differ from unit length by this much, the rounding of
// an 8-bit normalised component (1/127 < 0.01); farther off it is not a rotation and is refused, not
// repaired (docs/meshes.md).
constexpr float kUnitQuaternionTolerance = 0.01f;
// The largest base colour texture decoded, per side: 16384 texels (a 1 GiB RGBA8 image), checked against
// the image header before any pixel is read.
constexpr uint32_t kMaxTextureSide = 16384;
// The most scene nodes: far above real scenes (the Fox has 26), and the walk is iterative whatever the depth.
constexpr size_t kMaxNodes = size_t(1) << 20;

// tinygltf's image callback: keeps the encoded bytes (image.image) and their size for decode_texture, so
// that only base colour textures are decoded, by OpenImageIO, after their size is checked; a model whose
// other images are missing or undecodable still loads.
bool keep_encoded_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                        const unsigned char* bytes, int size, void*) {
    image->image.assign(bytes, bytes + size);
    image->width = -1; // marks "encoded bytes" for decode_texture
    return true;
}

TextureWrap wrap_mode(int mode) {
    switch (mode) {
    case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE:
        return TextureWrap::clamp_to_edge;
    case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT:
        return TextureWrap::mirrored_repeat;
    default:
        return TextureWrap::repeat;
    }
}

struct Loader {
    const tinygltf::Model& gltf;
    std::string file; // "'<path>'" for messages
    Model out;
    // File node index -> index in out.nodes (-1: not in the scene).
    std::vector<int32_t> node_index;
    // File skin index -> the first palette entry of its joints (-1: not added yet).
    std::vector<int32_t> skin_base;
    // File node index -> its rigid palette entry (-1: none yet).
    std::vector<int32_t> rigid_joint;
    // File material index -> index in out.mesh.materials (-1: not added yet).
    std::vector<int32_t> material_index;
    std::vector<int32_t> texture_index; // file texture index -> out.mesh.textures (-1: not decoded yet)
    std::vector<glm::mat4> rest_world;  // out.nodes' world matrices in the rest pose (read_scene)

    Loader(const tinygltf::Model& model, std::string name) : gltf(model), file(std::move(name)) {
        node_index.assign(gltf.nodes.size(), -1);
        skin_base.assign(gltf.skins.size(), -1);
        rigid_joint.assign(gltf.nodes.size(), -1);
        material_index.assign(gltf.materials.size(), -1);
        texture_index.assign(gltf.textures.size(), -1);
    }

    std::string node_name(int i) const {
        const std::string& name = gltf.nodes[size_t(i)].name;
        return "node " + std::to_string(i) + (name.empty() ? "" : " '" + name + "'");
    }

    Node read_node(int i, int32_t parent) const {
        const tinygltf::Node& n = gltf.nodes[size_t(i)];
        Node node;
        node.name = n.name;
        node.parent = parent;
        const std::string at = file + ": " + node_name(i);
        const auto finite = [&](const std::vector<double>& v, const char* what) {
            for (double x : v) {
                if (!std::isfinite(x)) {
                    throw Error(at + ": its " + what + " holds a NaN or infinite value");
                }
            }
        };
        finite(n.matrix, "matrix");
        finite(n.translation, "translation");
        finite(n.rotation, "rotation");
        finite(n.scale, "scale");
        if (!n.matrix.empty()) {
            if (n.matrix.size() != 16) {
                throw Error(at + ": its matrix has " + std::to_string(n.matrix.size()) +
                            " elements; expected 16");
            }
            node.has_matrix = true;
            for (int k = 0; k < 16; ++k) {
                glm::value_ptr(node.matrix)[k] = float(n.matrix[size_t(k)]); // column-major, as glTF
            }
            return node;
        }
        const auto sized = [&](const std::vector<double>& v, size_t count, const char* what) {
            if (!v.empty() && v.size() != count) {
                throw Error(at + ": its " + what + " has " + std::to_string(v.size()) +
                            " elements; expected " + std::to_string(count));
            }
            return !v.empty();
        };
        if (sized(n.translation, 3, "translation")) {
            node.translation = glm::vec3(n.translation[0], n.translation[1], n.translation[2]);
        }
        if (sized(n.rotation, 4, "rotation")) {
            const glm::quat q(float(n.rotation[3]), float(n.rotation[0]), float(n.rotation[1]),
                              float(n.rotation[2]));
            const float length = glm::length(q);
            if (!(std::abs(length - 1.0f) <= kUnitQuaternionTolerance)) {
                throw Error(at + ": its rotation quaternion has length " + std::to_string(length) +
                            "; expected a unit quaternion (x, y, z, w)");
            }
            node.rotation = q / length;
        }
        if (sized(n.scale, 3, "scale")) {
            node.scale = glm::vec3(n.scale[0], n.scale[1], n.scale[2]);
        }
        return node;
    }

    // The scene's nodes, parents first, by an explicit-stack walk (no recursion: a deep chain cannot
    // overflow the stack). A node met twice has two parents or closes a cycle: glTF's nodes form trees.
    void read_scene(int scene) {
        std::vector<std::pair<int, int32_t>> stack; // (file node, parent in out.nodes)
        const std::vector<int>& roots = gltf.scenes[size_t(scene)].nodes;
        for (auto it = roots.rbegin(); it != roots.rend(); ++it) {
            stack.emplace_back(*it, -1);
        }
        while (!stack.empty()) {
            const auto [i, parent] = stack.back();
            stack.pop_back();
            if (i < 0 || size_t(i) >= gltf.nodes.size()) {
                throw Error(file + ": node " + std::to_string(i) + " does not exist");
            }
            if (node_index[size_t(i)] >= 0) {
                throw Error(
                    file + ": " + node_name(i) +
                    " is reached twice from the scene (a cycle, or two parents); glTF nodes form trees");
            }
            if (out.nodes.size() >= kMaxNodes) {
                throw Error(file + ": the scene has more than " + std::to_string(kMaxNodes) + " nodes");
            }
            node_index[size_t(i)] = int32_t(out.nodes.size());
            out.nodes.push_back(read_node(i, parent));
            const std::vector<int>& children = gltf.nodes[size_t(i)].children;
            for (auto it = children.rbegin(); it != children.rend(); ++it) {
                stack.emplace_back(*it, node_index[size_t(i)]);
            }
        }
    }

    int32_t scene_node(int file_node, const std::string& what) const {
        if (file_node < 0 || size_t(file_node) >= gltf.nodes.size() || node_index[size_t(file_node)] < 0) {
            throw Error(file + ": " + what + " names node " + std::to_string(file_node) +
                        ", which is not in the scene");
        }
        return node_index[size_t(file_node)];
    }

    // The palette entries of skin `s`, added on first use: its joints' nodes and inverse bind matrices.
    int32_t skin_palette(int s) {
        if (s < 0 || size_t(s) >= gltf.skins.size()) {
            throw Error(file + ": skin " + std::to_string(s) + " does not exist");
        }
        if (skin_base[size_t(s)] >= 0) {
            return skin_base[size_t(s)];
        }
        const tinygltf::Skin& skin = gltf.skins[size_t(s)];
        const std::string what = "skin " + std::to_string(s);
        if (skin.joints.empty()) {
            throw Error(file + ": " + what + " has no joints");
        }
        std::vector<float> inverse_bind;
        if (skin.inverseBindMatrices >= 0) {
            const gltf::Floats m =
                gltf::read_floats(gltf, skin.inverseBindMatrices, Semantic::inverse_bind_matrices, file,
                                  what + " inverseBindMatrices");
            if (m.count != skin.joints.size()) {
                throw Error(file + ": " + what + " has " + std::to_string(skin.joints.size()) +
                            " joints and " + std::to_string(m.count) +
                            " inverse bind matrices; expected one per joint");
            }
            inverse_bind = m.values;
        }
        const int32_t base = int32_t(out.joints.size());
        for (size_t j = 0; j < skin.joints.size(); ++j) {
            Joint joint;
            joint.node = uint32_t(scene_node(skin.joints[j], what + " joint " + std::to_string(j)));
            if (!inverse_bind.empty()) {
                std::memcpy(glm::value_ptr(joint.inverse_bind), inverse_bind.data() + 16 * j,
                            16 * sizeof(float));
            }
            out.joints.push_back(joint);
        }
        check_palette_size();
        skin_base[size_t(s)] = base;
        return base;
    }

    int32_t rigid_palette(int file_node) {
        if (rigid_joint[size_t(file_node)] < 0) {
            rigid_joint[size_t(file_node)] = int32_t(out.joints.size());
            out.joints.push_back({uint32_t(node_index[size_t(file_node)]), glm::mat4(1.0f)});
            check_palette_size();
        }
        return rigid_joint[size_t(file_node)];
    }

    void check_palette_size() const {
        if (out.joints.size() > size_t(shader::SKIN_MAX_JOINTS)) {
            throw Error(file + ": the model needs " + std::to_string(out.joints.size()) +
                        " palette entries (skin joints plus one per mesh node without a skin); at most " +
                        std::to_string(shader::SKIN_MAX_JOINTS) + " are supported");
        }
    }

    void read_nodes_meshes();
    void read_primitive(Mesh& part, Submesh& submesh, const tinygltf::Primitive& primitive,
                        const std::string& at, const std::string& use);
    void read_influences(Mesh& part, const tinygltf::Primitive& primitive, int file_node,
                         const std::string& at, const std::string& use);
    void read_colors(Mesh& part, const tinygltf::Primitive& primitive, int material, const std::string& at,
                     const std::string& use);
    int32_t material(int m);
    int32_t texture(int t, const std::string& what);
    void read_animations();
    void append(const Mesh& part, Submesh submesh);
};

template <int N>
std::vector<glm::vec<N, float>> as_vectors(const gltf::Floats& f) {
    std::vector<glm::vec<N, float>> v(f.count);
    for (size_t i = 0; i < f.count; ++i) {
        for (int c = 0; c < N; ++c) {
            v[i][c] = c < int(f.components) ? f.values[i * f.components + size_t(c)] : 1.0f;
        }
    }
    return v;
}

void Loader::read_nodes_meshes() {
    // out.nodes is parents first; walk it in that order so the merged mesh is deterministic.
    std::vector<int> file_of(out.nodes.size());
    for (size_t i = 0; i < node_index.size(); ++i) {
        if (node_index[i] >= 0) {
            file_of[size_t(node_index[i])] = int(i);
        }
    }
    for (const int i : file_of) {
        const tinygltf::Node& node = gltf.nodes[size_t(i)];
        if (node.mesh < 0) {
            continue;
        }
        if (size_t(node.mesh) >= gltf.meshes.size()) {
            throw Error(file + ": " + node_name(i) + " names mesh " + std::to_string(node.mesh) +
                        ", which does not exist");
        }
        const tinygltf::Mesh& mesh = gltf.meshes[size_t(node.mesh)];
        for (size_t p = 0; p < mesh.primitives.size(); ++p) {
            const std::string use = "mesh '" + mesh.name + "' primitive " + std::to_string(p);
            const std::string at = file + ": " + use;
            Mesh part;
            Submesh submesh;
            submesh.name = use;
            read_primitive(part, submesh, mesh.primitives[p], at, use);
            read_influences(part, mesh.primitives[p], i, at, use);
            append(part, std::move(submesh));
        }
    }
}

void Loader::read_primitive(Mesh& part, Submesh& submesh, const tinygltf::Primitive& primitive,
                            const std::string& at, const std::string& use) {
    if (primitive.mode != TINYGLTF_MODE_TRIANGLES && primitive.mode != -1) {
        throw Error(at + " has mode " + std::to_string(primitive.mode) + "; only TRIANGLES (4) is supported");
    }
    if (!primitive.targets.empty()) {
        throw Error(at + " has " + std::to_string(primitive.targets.size()) +
                    " morph targets; Pelt does not support morph targets");
    }
    const auto attribute = [&](const char* key) {
        const auto it = primitive.attributes.find(key);
        return it == primitive.attributes.end() ? -1 : it->second;
    };
    const int position_id = attribute("POSITION");
    const int normal_id = attribute("NORMAL");
    const int tangent_id = attribute("TANGENT");
    const int uv_id = attribute("TEXCOORD_0");
    if (position_id < 0) {
        throw Error(at + " has no POSITION");
    }
    const auto count_check = [&](size_t count, const char* what, size_t n) {
        if (count != n) {
            throw Error(at + ": " + what + " has " + std::to_string(count) + " elements; expected " +
                        std::to_string(n) + " (as POSITION)");
        }
    };
    part.positions =
        as_vectors<3>(gltf::read_floats(gltf, position_id, Semantic::position, file, use + " POSITION"));
    const size_t n = part.positions.size();
    if (uv_id >= 0) {
        part.uvs =
            as_vectors<2>(gltf::read_floats(gltf, uv_id, Semantic::texcoord, file, use + " TEXCOORD_0"));
        count_check(part.uvs.size(), "TEXCOORD_0", n);
    } else {
        // No UVs, no fur coordinates: drawn as bare skin (docs/characters.md "glTF breadth").
        part.uvs.assign(n, glm::vec2(0.0f));
        submesh.fur = false;
        out.warnings.push_back(at + " has no TEXCOORD_0: drawn as skin without fur");
    }
    if (normal_id >= 0) {
        part.normals =
            as_vectors<3>(gltf::read_floats(gltf, normal_id, Semantic::normal, file, use + " NORMAL"));
        count_check(part.normals.size(), "NORMAL", n);
    }
    // glTF 2.0 (3.7.2.1): without NORMAL, the file's tangents must be ignored.
    if (tangent_id >= 0 && normal_id >= 0) {
        part.tangents =
            as_vectors<4>(gltf::read_floats(gltf, tangent_id, Semantic::tangent, file, use + " TANGENT"));
        count_check(part.tangents.size(), "TANGENT", n);
    }
    if (primitive.indices >= 0) {
        part.indices =
            gltf::read_uints(gltf, primitive.indices, Semantic::indices, file, use + " indices", 1);
        for (size_t e = 0; e < part.indices.size(); ++e) {
            if (part.indices[e] >= n) {
                throw Error(file + ": accessor " + std::to_string(primitive.indices) + " (" + use +
                            " indices): index " + std::to_string(part.indices[e]) + " at element " +
                            std::to_string(e) + " is out of range (" + std::to_string(n) + " vertices)");
            }
        }
    } else {
        part.indices.resize(n);
        std::iota(part.indices.begin(), part.indices.end(), 0u);
    }
    if (part.indices.size() % 3 != 0) {
        throw Error(at + ": " + std::to_string(part.indices.size()) +
                    " indices are not a whole number of triangles");
    }
    if (part.normals.empty()) {
        generate_normals(part);
    } else {
        // A zero file normal gives the shells no direction to grow in: refused by vertex rather than
        // replaced by an arbitrary one (docs/meshes.md).
        for (size_t i = 0; i < n; ++i) {
            const float length = glm::length(part.normals[i]);
            if (!(length > 0.0f)) {
                throw Error(file + ": accessor " + std::to_string(normal_id) + " (" + use +
                            " NORMAL): vertex " + std::to_string(i) +
                            " has a zero normal; expected a unit vector (without NORMAL the normals are "
                            "generated from the triangles)");
            }
            part.normals[i] /= length;
        }
    }
    if (part.tangents.empty()) {
        generate_tangents(part);
    } else {
        for (size_t i = 0; i < n; ++i) {
            const glm::vec4 t = part.tangents[i];
            const glm::dvec3 normal = part.normals[i];
            // Gram-Schmidt in double (a tiny but valid tangent must not underflow). A tangent that is zero
            // or lies along the normal gives no direction across the surface: refused by vertex rather than
            // replaced by an arbitrary one (docs/meshes.md).
            const glm::dvec3 across = glm::dvec3(t) - normal * glm::dot(normal, glm::dvec3(t));
            const double length = glm::length(across);
            if (!(length > kMinTangentSine * glm::length(glm::dvec3(t)))) {
                throw Error(file + ": accessor " + std::to_string(tangent_id) + " (" + use +
                            " TANGENT): vertex " + std::to_string(i) + " has tangent (" +
                            std::to_string(t.x) + ", " + std::to_string(t.y) + ", " + std::to_string(t.z) +
                            "), zero or within 0.06 degrees of its normal; expected a unit vector across "
                            "the surface (without TANGENT the tangents are generated from TEXCOORD_0)");
            }
            part.tangents[i] = glm::vec4(glm::vec3(across / length), t.w < 0.0f ? -1.0f : 1.0f);
        }
    }
    submesh.material = primitive.material >= 0 ? material(primitive.material) : -1;
    read_colors(part, primitive, primitive.material, at, use);
}

void Loader::read_influences(Mesh& part, const tinygltf::Primitive& primitive, int file_node,
                             const std::string& at, const std::string& use) {
    const size_t n = part.positions.size();
    const tinygltf::Node& node = gltf.nodes[size_t(file_node)];
    part.joints.assign(n, {});
    part.weights.assign(n, {});
    const auto find = [&](const std::string& key) {
        const auto it = primitive.attributes.find(key);
        return it == primitive.attributes.end() ? -1 : it->second;
    };
    if (node.skin < 0) {
        // A rigid part: bound with weight 1 to its node, whose transform the palette entry carries.
        const uint32_t j = uint32_t(rigid_palette(file_node));
        for (size_t i = 0; i < n; ++i) {
            part.joints[i].fill(j);
            part.weights[i][0] = 1.0f;
        }
        // A mirroring rest transform would turn the triangles clockwise (glTF 2.0 3.7.2.1): two corners
        // of each are swapped, and the skinning negates the handedness where the matrix mirrors.
        const glm::mat4& world = rest_world[size_t(node_index[size_t(file_node)])];
        const float det = glm::determinant(glm::mat3(world));
        if (!(std::abs(det) > 0.0f) || !std::isfinite(det)) {
            throw Error(at + ": its node transform is singular or not finite");
        }
        if (det < 0.0f) {
            for (size_t t = 0; t < part.indices.size(); t += 3) {
                std::swap(part.indices[t + 1], part.indices[t + 2]);
            }
        }
        return;
    }
    // A skinned part: the node's own transform is ignored (glTF 2.0 3.7.3.3), the joints place it.
    const int32_t base = skin_palette(node.skin);
    const size_t skin_joints = gltf.skins[size_t(node.skin)].joints.size();
    if (find("JOINTS_0") < 0 || find("WEIGHTS_0") < 0) {
        throw Error(at + " belongs to a skinned node but has no JOINTS_0 and WEIGHTS_0");
    }
    for (int set = 0; set < 2; ++set) {
        const std::string suffix = "_" + std::to_string(set);
        const int joints_id = find("JOINTS" + suffix);
        const int weights_id = find("WEIGHTS" + suffix);
        if (joints_id < 0 && weights_id < 0) {
            continue;
        }
        if (joints_id < 0 || weights_id < 0) {
            throw Error(at + " has only one of JOINTS" + suffix + " and WEIGHTS" + suffix);
        }
        const std::vector<uint32_t> joints =
            gltf::read_uints(gltf, joints_id, Semantic::joints, file, use + " JOINTS" + suffix, 4);
        const gltf::Floats weights =
            gltf::read_floats(gltf, weights_id, Semantic::weights, file, use + " WEIGHTS" + suffix);
        if (joints.size() != 4 * n || weights.count != n) {
            throw Error(at + ": JOINTS" + suffix + " or WEIGHTS" + suffix +
                        " does not have one element per vertex (" + std::to_string(n) + ")");
        }
        for (size_t i = 0; i < n; ++i) {
            for (int k = 0; k < 4; ++k) {
                const uint32_t j = joints[4 * i + size_t(k)];
                const float w = weights.values[4 * i + size_t(k)];
                if (w < 0.0f) {
                    throw Error(at + ": WEIGHTS" + suffix + " vertex " + std::to_string(i) +
                                " has negative weight " + std::to_string(w));
                }
                if (w > 0.0f && j >= skin_joints) {
                    throw Error(at + ": JOINTS" + suffix + " vertex " + std::to_string(i) + " names joint " +
                                std::to_string(j) + " of a skin with " + std::to_string(skin_joints));
                }
                part.joints[i][size_t(4 * set + k)] = uint32_t(base) + (w > 0.0f ? j : 0u);
                part.weights[i][size_t(4 * set + k)] = w;
            }
        }
    }
    // Weights renormalised to sum 1 (exporters round them); a vertex with none cannot be placed.
    for (size_t i = 0; i < n; ++i) {
        float sum = 0.0f;
        for (float w : part.weights[i]) {
            sum += w;
        }
        if (!(sum > 0.0f)) {
            throw Error(at + ": vertex " + std::to_string(i) + " has no positive skin weight");
        }
        for (float& w : part.weights[i]) {
            w /= sum;
        }
    }
}

void Loader::append(const Mesh& part, Submesh submesh) {
    Mesh& m = out.mesh;
    const uint32_t base = uint32_t(m.positions.size());
    submesh.first_index = uint32_t(m.indices.size());
    submesh.index_count = uint32_t(part.indices.size());
    const auto add = [](auto& to, const auto& from) { to.insert(to.end(), from.begin(), from.end()); };
    add(m.positions, part.positions);
    add(m.normals, part.normals);
    add(m.tangents, part.tangents);
    add(m.uvs, part.uvs);
    add(m.colors, part.colors);
    add(m.color_uvs, part.color_uvs);
    add(m.joints, part.joints);
    add(m.weights, part.weights);
    for (uint32_t i : part.indices) {
        m.indices.push_back(base + i);
    }
    m.submeshes.push_back(std::move(submesh));
}

// The vertex colour: the material's base colour factor times COLOR_0 (both linear in glTF); the texture
// coordinates: the texture's set through KHR_texture_transform.
void Loader::read_colors(Mesh& part, const tinygltf::Primitive& primitive, int material_id,
                         const std::string& at, const std::string& use) {
    const size_t n = part.positions.size();
    glm::vec4 factor(1.0f);
    int tex_coord = 0;
    glm::mat3 transform(1.0f);
    if (material_id >= 0) {
        const tinygltf::PbrMetallicRoughness& pbr = gltf.materials[size_t(material_id)].pbrMetallicRoughness;
        if (pbr.baseColorFactor.size() == 4) {
            factor = glm::vec4(pbr.baseColorFactor[0], pbr.baseColorFactor[1], pbr.baseColorFactor[2],
                               pbr.baseColorFactor[3]);
        }
        const tinygltf::TextureInfo& info = pbr.baseColorTexture;
        tex_coord = info.index >= 0 ? info.texCoord : 0;
        const auto ext = info.extensions.find("KHR_texture_transform");
        if (info.index >= 0 && ext != info.extensions.end()) {
            const tinygltf::Value& v = ext->second;
            const auto number = [&](const char* key, int k, double fallback) {
                const tinygltf::Value& field = v.Get(key);
                return field.IsArray() && field.ArrayLen() > size_t(k) ? field.Get(k).GetNumberAsDouble()
                       : field.IsNumber()                              ? field.GetNumberAsDouble()
                                                                       : fallback;
            };
            // uv' = T R S uv (KHR_texture_transform): the file gives the rotation as an angle.
            const float angle = float(v.Has("rotation") ? v.Get("rotation").GetNumberAsDouble() : 0.0);
            const glm::mat3 translation(1, 0, 0, 0, 1, 0, float(number("offset", 0, 0)),
                                        float(number("offset", 1, 0)), 1);
            const glm::mat3 rotation(std::cos(angle), -std::sin(angle), 0, std::sin(angle), std::cos(angle),
                                     0, 0, 0, 1);
            const glm::mat3 scale(float(number("scale", 0, 1)), 0, 0, 0, float(number("scale", 1, 1)), 0, 0,
                                  0, 1);
            transform = translation * rotation * scale;
            if (v.Has("texCoord")) {
                tex_coord = v.Get("texCoord").GetNumberAsInt();
            }
        }
    }
    // Filled for every glTF primitive (white without a material, glTF's default), so that merged
    // primitives keep one colour per vertex.
    const auto it = primitive.attributes.find("COLOR_0");
    part.colors.assign(n, factor);
    if (it != primitive.attributes.end()) {
        const std::vector<glm::vec4> c =
            as_vectors<4>(gltf::read_floats(gltf, it->second, Semantic::color, file, use + " COLOR_0"));
        if (c.size() != n) {
            throw Error(at + ": COLOR_0 has " + std::to_string(c.size()) + " elements; expected " +
                        std::to_string(n));
        }
        for (size_t i = 0; i < n; ++i) {
            part.colors[i] *= c[i];
        }
    }
    std::vector<glm::vec2> uv = part.uvs;
    if (tex_coord != 0) {
        const auto set = primitive.attributes.find("TEXCOORD_" + std::to_string(tex_coord));
        if (set == primitive.attributes.end()) {
            throw Error(at + ": its base colour texture reads TEXCOORD_" + std::to_string(tex_coord) +
                        ", which the primitive does not have");
        }
        uv = as_vectors<2>(gltf::read_floats(gltf, set->second, Semantic::texcoord, file,
                                             use + " TEXCOORD_" + std::to_string(tex_coord)));
        if (uv.size() != n) {
            throw Error(at + ": TEXCOORD_" + std::to_string(tex_coord) + " has " + std::to_string(uv.size()) +
                        " elements; expected " + std::to_string(n));
        }
    }
    // An affine map of the coordinates, exact per vertex under linear interpolation.
    part.color_uvs.resize(n);
    for (size_t i = 0; i < n; ++i) {
        part.color_uvs[i] = glm::vec2(transform * glm::vec3(uv[i], 1.0f));
    }
}

int32_t Loader::material(int m) {
    if (size_t(m) >= gltf.materials.size()) {
        throw Error(file + ": material " + std::to_string(m) + " does not exist");
    }
    if (material_index[size_t(m)] >= 0) {
        return material_index[size_t(m)];
    }
    const tinygltf::Material& source = gltf.materials[size_t(m)];
    const std::string what =
        "material " + std::to_string(m) + (source.name.empty() ? "" : " '" + source.name + "'");
    Material material;
    material.name = source.name;
    material.double_sided = source.doubleSided;
    if (source.alphaMode == "MASK") {
        material.alpha_mode = AlphaMode::mask;
        material.alpha_cutoff = float(source.alphaCutoff);
        if (!std::isfinite(material.alpha_cutoff) || material.alpha_cutoff < 0.0f) {
            throw Error(file + ": " + what + " has alphaCutoff " + std::to_string(source.alphaCutoff) +
                        "; expected a number >= 0");
        }
    } else if (source.alphaMode == "BLEND") {
        material.alpha_mode = AlphaMode::blend;
        out.warnings.push_back(file + ": " + what +
                               " has alphaMode BLEND: drawn opaque (fur is not blended with "
                               "what lies behind the skin)");
    } else if (source.alphaMode != "OPAQUE" && !source.alphaMode.empty()) {
        throw Error(file + ": " + what + " has alphaMode '" + source.alphaMode +
                    "'; expected OPAQUE, MASK or BLEND");
    }
    for (double c : source.pbrMetallicRoughness.baseColorFactor) {
        if (!std::isfinite(c) || c < 0.0 || c > 1.0) {
            throw Error(file + ": " + what + " has a baseColorFactor component " + std::to_string(c) +
                        "; expected 0 .. 1");
        }
    }
    const int t = source.pbrMetallicRoughness.baseColorTexture.index;
    material.base_color_texture = t >= 0 ? texture(t, what + " baseColorTexture") : -1;
    material_index[size_t(m)] = int32_t(out.mesh.materials.size());
    out.mesh.materials.push_back(std::move(material));
    return material_index[size_t(m)];
}

int32_t Loader::texture(int t, const std::string& what) {
    if (size_t(t) >= gltf.textures.size()) {
        throw Error(file + ": " + what + " names texture " + std::to_string(t) + ", which does not exist");
    }
    if (texture_index[size_t(t)] >= 0) {
        return texture_index[size_t(t)]; // decoded once, however many materials use it
    }
    const tinygltf::Texture& source = gltf.textures[size_t(t)];
    if (source.source < 0 || size_t(source.source) >= gltf.images.size()) {
        throw Error(file + ": texture " + std::to_string(t) + " has no image (image " +
                    std::to_string(source.source) + "); expected a PNG or JPEG image");
    }
    const tinygltf::Image& image = gltf.images[size_t(source.source)];
    const std::string image_name =
        "image " + std::to_string(source.source) + (image.name.empty() ? "" : " '" + image.name + "'") +
        (image.uri.empty() || image.uri.rfind("data:", 0) == 0 ? "" : " ('" + image.uri + "')");
    if (image.image.empty()) {
        throw Error(file + ": " + what + ": " + image_name + " could not be read");
    }
    Texture decoded;
    decoded.name = image.name.empty() ? image.uri : image.name;
    // Decoded by OpenImageIO from memory, its size checked from the header before the pixels are read.
    // OpenImageIO's PNG or JPEG reader alone, by the image's signature: ImageInput::open would try every
    // other reader it has on bytes the first refuses.
    OIIO::Filesystem::IOMemReader reader(image.image.data(), image.image.size());
    const std::vector<unsigned char>& bytes = image.image;
    const bool png =
        bytes.size() >= 4 && bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' && bytes[3] == 'G';
    const bool jpeg = bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
    auto input = png || jpeg ? OIIO::ImageInput::create(png ? "png" : "jpeg") : nullptr;
    OIIO::ImageSpec opened;
    if (!input || !input->set_ioproxy(&reader) || !input->open(png ? "decoded.png" : "decoded.jpg", opened)) {
        const std::string why = !png && !jpeg ? "it has neither signature"
                                : input       ? input->geterror()
                                              : OIIO::geterror();
        throw Error(file + ": " + what + ": " + image_name +
                    " is not a PNG or JPEG image OpenImageIO can read: " + why);
    }
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.width < 1 || spec.height < 1 || uint32_t(spec.width) > kMaxTextureSide ||
        uint32_t(spec.height) > kMaxTextureSide || spec.nchannels < 1 || spec.nchannels > 4) {
        throw Error(file + ": " + what + ": " + image_name + " is " + std::to_string(spec.width) + "x" +
                    std::to_string(spec.height) + " with " + std::to_string(spec.nchannels) +
                    " channels; expected 1 .. " + std::to_string(kMaxTextureSide) +
                    " texels a side and 1 .. 4 channels");
    }
    decoded.width = uint32_t(spec.width);
    decoded.height = uint32_t(spec.height);
    std::vector<uint8_t> pixels(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    if (!input->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data())) {
        throw Error(file + ": " + what + ": " + image_name + " could not be decoded: " + input->geterror());
    }
    // Grey, grey + alpha and RGB become RGBA (alpha 1).
    decoded.rgba.resize(size_t(decoded.width) * decoded.height * 4);
    const size_t c = size_t(spec.nchannels);
    for (size_t p = 0; p < size_t(decoded.width) * decoded.height; ++p) {
        const uint8_t* s = pixels.data() + p * c;
        uint8_t* d = decoded.rgba.data() + p * 4;
        d[0] = s[0];
        d[1] = c >= 3 ? s[1] : s[0];
        d[2] = c >= 3 ? s[2] : s[0];
        d[3] = c == 4 ? s[3] : c == 2 ? s[1] : 255;
    }
    if (source.sampler >= 0 && size_t(source.sampler) < gltf.samplers.size()) {
        const tinygltf::Sampler& sampler = gltf.samplers[size_t(source.sampler)];
        decoded.wrap_u = wrap_mode(sampler.wrapS);
        decoded.wrap_v = wrap_mode(sampler.wrapT);
        decoded.magnify = sampler.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST ? TextureFilter::nearest
                                                                               : TextureFilter::linear;
        decoded.minify = sampler.minFilter == TINYGLTF_TEXTURE_FILTER_NEAREST ||
                                 sampler.minFilter == TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST ||
                                 sampler.minFilter == TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR
                             ? TextureFilter::nearest
                             : TextureFilter::linear;
        decoded.mipmaps = sampler.minFilter != TINYGLTF_TEXTURE_FILTER_NEAREST &&
                          sampler.minFilter != TINYGLTF_TEXTURE_FILTER_LINEAR;
    }
    out.mesh.textures.push_back(std::move(decoded));
    texture_index[size_t(t)] = int32_t(out.mesh.textures.size() - 1);
    return texture_index[size_t(t)];
}

void Loader::read_animations() {
    for (size_t a = 0; a < gltf.animations.size(); ++a) {
        const tinygltf::Animation& source = gltf.animations[a];
        const std::string what =
            "animation " + std::to_string(a) + (source.name.empty() ? "" : " '" + source.name + "'");
        Animation animation;
        animation.name = source.name.empty() ? std::to_string(a) : source.name;
        animation.start = INFINITY;
        animation.end = -INFINITY;
        for (size_t s = 0; s < source.samplers.size(); ++s) {
            const tinygltf::AnimationSampler& from = source.samplers[s];
            const std::string use = what + " sampler " + std::to_string(s);
            AnimationSampler sampler;
            sampler.interpolation = from.interpolation == "STEP"          ? Interpolation::step
                                    : from.interpolation == "CUBICSPLINE" ? Interpolation::cubic_spline
                                                                          : Interpolation::linear;
            if (from.interpolation != "STEP" && from.interpolation != "CUBICSPLINE" &&
                from.interpolation != "LINEAR" && !from.interpolation.empty()) {
                throw Error(file + ": " + use + " has interpolation '" + from.interpolation +
                            "'; expected LINEAR, STEP or CUBICSPLINE");
            }
            sampler.times =
                gltf::read_floats(gltf, from.input, Semantic::animation_input, file, use + " input").values;
            if (sampler.times.empty()) {
                throw Error(file + ": " + use + " has no key times");
            }
            for (size_t k = 1; k < sampler.times.size(); ++k) {
                if (!(sampler.times[k] > sampler.times[k - 1])) {
                    throw Error(file + ": " + use + " input: key time " + std::to_string(k) + " (" +
                                std::to_string(sampler.times[k]) + ") does not follow key " +
                                std::to_string(k - 1) + " (" + std::to_string(sampler.times[k - 1]) +
                                "); expected strictly increasing times");
                }
            }
            sampler.values = as_vectors<4>(
                gltf::read_floats(gltf, from.output, Semantic::animation_output, file, use + " output"));
            animation.start = std::min(animation.start, sampler.times.front());
            animation.end = std::max(animation.end, sampler.times.back());
            animation.samplers.push_back(std::move(sampler));
        }
        for (size_t c = 0; c < source.channels.size(); ++c) {
            const tinygltf::AnimationChannel& from = source.channels[c];
            const std::string use = what + " channel " + std::to_string(c);
            if (from.target_node < 0) {
                continue; // glTF: a channel without a node targets nothing Pelt draws (an extension's)
            }
            AnimationChannel channel;
            channel.node = uint32_t(scene_node(from.target_node, use));
            if (from.sampler < 0 || size_t(from.sampler) >= animation.samplers.size()) {
                throw Error(file + ": " + use + " names sampler " + std::to_string(from.sampler) +
                            ", which does not exist");
            }
            channel.sampler = uint32_t(from.sampler);
            if (from.target_path == "translation") {
                channel.property = AnimatedProperty::translation;
            } else if (from.target_path == "rotation") {
                channel.property = AnimatedProperty::rotation;
            } else if (from.target_path == "scale") {
                channel.property = AnimatedProperty::scale;
            } else if (from.target_path == "weights") {
                throw Error(file + ": " + use +
                            " animates morph target weights; Pelt does not support morph targets");
            } else {
                throw Error(file + ": " + use + " has path '" + from.target_path +
                            "'; expected translation, rotation or scale");
            }
            if (out.nodes[channel.node].has_matrix) {
                throw Error(
                    file + ": " + use + " animates " + node_name(from.target_node) +
                    ", which has a matrix; glTF animates only nodes given by translation, rotation, scale");
            }
            AnimationSampler& sampler = animation.samplers[channel.sampler];
            const size_t per_key = sampler.interpolation == Interpolation::cubic_spline ? 3 : 1;
            if (sampler.values.size() != per_key * sampler.times.size()) {
                throw Error(file + ": " + use + ": its sampler has " + std::to_string(sampler.times.size()) +
                            " key times and " + std::to_string(sampler.values.size()) + " values; expected " +
                            std::to_string(per_key * sampler.times.size()));
            }
            if (channel.property == AnimatedProperty::rotation) {
                for (size_t k = 0; k < sampler.values.size(); ++k) {
                    // Cubic tangents are not rotations; only the values are checked.
                    if (per_key == 3 && k % 3 != 1) {
                        continue;
                    }
                    const float length = glm::length(sampler.values[k]);
                    if (!(std::abs(length - 1.0f) <= kUnitQuaternionTolerance)) {
                        throw Error(file + ": " + use + ": rotation key " + std::to_string(k / per_key) +
                                    " has length " + std::to_string(length) + "; expected a unit quaternion");
                    }
                    sampler.values[k] /= length;
                }
            }
            animation.channels.push_back(channel);
        }
        if (animation.samplers.empty()) {
            animation.start = animation.end = 0.0f;
        }
        out.animations.push_back(std::move(animation));
    }
}

} // namespace

Model load_model(const std::filesystem::path& path) {
    const std::string file = "'" + path.string() + "'";
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        throw Error(file + ": no such file; expected a .gltf or .glb model");
    }
    std::string extension = path.extension().string();
    for (char& c : extension) {
        c = char(std::tolower(static_cast<unsigned char>(c)));
    }
    if (extension != ".gltf" && extension != ".glb") {
        throw Error(file + ": unknown extension '" + extension + "'; expected .gltf or .glb");
    }
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(keep_encoded_image, nullptr);
    tinygltf::Model model;
    // Through gltf_accessor's loader: it gets compressed files past what tinygltf refuses on its own.
    gltf::load_model(loader, model, path, file);
    gltf::check_required_extensions(model, file);
    gltf::decode_compression(model, file);
    if (model.scenes.empty()) {
        throw Error(file + ": has no scene; expected at least one");
    }
    const int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (size_t(scene) >= model.scenes.size()) {
        throw Error(file + ": default scene " + std::to_string(scene) + " does not exist");
    }
    Loader reader(model, file);
    reader.read_scene(scene);
    reader.rest_world = node_matrices(reader.out, rest_pose(reader.out));
    reader.read_nodes_meshes();
    reader.read_animations();
    if (reader.out.mesh.indices.empty()) {
        throw Error(file + ": scene " + std::to_string(scene) + " holds no triangles");
    }
    return std::move(reader.out);
}

Mesh load_gltf(const std::filesystem::path& path) {
    const Model model = load_model(path);
    return skin_cpu(model.mesh, joint_palette(model, rest_pose(model)));
}

} // namespace pelt::engine
