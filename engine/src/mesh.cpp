// Mesh loading and generation (docs/meshes.md).
#include "pelt/engine/mesh.h"

#include <tiny_gltf.h>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <numbers>
#include <string>
#include <unordered_map>

#include "pelt/core/error.h"

namespace pelt::engine {

namespace {

// glTF's +y up to Pelt's +z up: (x, y, z) -> (x, -z, y), a rotation of +90 degrees about x (columns are the
// images of the glTF axes). Determinant +1, so windings and tangent handedness are unchanged.
const glm::dmat4 kGltfToPelt(glm::dvec4(1, 0, 0, 0), glm::dvec4(0, 0, 1, 0), glm::dvec4(0, -1, 0, 0),
                             glm::dvec4(0, 0, 0, 1));

} // namespace

namespace {

// Used when a vertex touches no triangle of non-zero area, so no normal can be formed from the surface.
// Such a vertex draws nothing of its own; any unit vector keeps the frame valid.
constexpr glm::vec3 kFallbackNormal{0.0f, 0.0f, 1.0f};

// A file tangent must leave the normal by at least this sine (0.06 degrees): closer, what is left across
// the surface is under a thousandth of it, a remainder of rounding or of a broken exporter (docs/meshes.md).
constexpr double kMinTangentSine = 1e-3;

// A unit vector orthogonal to the unit vector n without a branch on its direction: the first vector of
// the orthonormal basis of Duff et al., "Building an Orthonormal Basis, Revisited" (JCGT 2017).
glm::vec3 any_orthogonal(glm::vec3 n) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    return {1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x};
}

// Gram-Schmidt of t against the unit normal n, with the handedness of b (the direction of +v). Falls back
// to any_orthogonal(n), w = +1, when t has no component off the normal.
glm::vec4 orthonormal_tangent(glm::vec3 n, glm::vec3 t, glm::vec3 b) {
    glm::vec3 t_perp = t - n * glm::dot(n, t);
    const float length = glm::length(t_perp);
    if (!(length > 1e-12f) || !std::isfinite(length)) {
        return {any_orthogonal(n), 1.0f};
    }
    t_perp /= length;
    const float w = glm::dot(glm::cross(n, t_perp), b) < 0.0f ? -1.0f : 1.0f;
    return {t_perp, w};
}

// Hash of the exact bit pattern of a float vector: generated normals are shared between vertices at the
// same position, generated tangents between vertices with the same position, uv and normal.
template <size_t N>
struct BitsHash {
    size_t operator()(const std::array<uint32_t, N>& key) const {
        size_t h = 0;
        for (uint32_t k : key) {
            h = h * 0x9e3779b97f4a7c15ull + k;
        }
        return h;
    }
};

uint32_t bits(float f) {
    return std::bit_cast<uint32_t>(f == 0.0f ? 0.0f : f);
} // -0 welds with +0

void check_triangles(const Mesh& mesh, const char* what) {
    if (mesh.indices.size() % 3 != 0) {
        throw Error(std::string(what) + ": index count " + std::to_string(mesh.indices.size()) +
                    " is not a multiple of 3");
    }
    for (uint32_t i : mesh.indices) {
        if (i >= mesh.positions.size()) {
            throw Error(std::string(what) + ": index " + std::to_string(i) + " out of range (" +
                        std::to_string(mesh.positions.size()) + " vertices)");
        }
    }
}

} // namespace

void generate_normals(Mesh& mesh) {
    check_triangles(mesh, "generate_normals");
    // Welding by position: an unindexed mesh (Fox.glb) would otherwise get flat normals and its shells,
    // offset along them, would split apart along every edge.
    std::unordered_map<std::array<uint32_t, 3>, uint32_t, BitsHash<3>> weld;
    std::vector<uint32_t> group(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3 p = mesh.positions[i];
        group[i] = weld.try_emplace({bits(p.x), bits(p.y), bits(p.z)}, uint32_t(weld.size())).first->second;
    }
    std::vector<glm::dvec3> sum(weld.size(), glm::dvec3(0.0));
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const glm::dvec3 p0 = mesh.positions[mesh.indices[t]];
        const glm::dvec3 p1 = mesh.positions[mesh.indices[t + 1]];
        const glm::dvec3 p2 = mesh.positions[mesh.indices[t + 2]];
        // |cross| = twice the area: area weighting for free; a zero-area triangle adds zero.
        const glm::dvec3 area_normal = glm::cross(p1 - p0, p2 - p0);
        for (int k = 0; k < 3; ++k) {
            sum[group[mesh.indices[t + k]]] += area_normal;
        }
    }
    mesh.normals.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::dvec3 s = sum[group[i]];
        const double length = glm::length(s);
        mesh.normals[i] = length > 0.0 ? glm::vec3(s / length) : kFallbackNormal;
    }
}

void generate_tangents(Mesh& mesh) {
    check_triangles(mesh, "generate_tangents");
    if (mesh.normals.size() != mesh.positions.size() || mesh.uvs.size() != mesh.positions.size()) {
        throw Error("generate_tangents: needs one normal and one uv per position");
    }
    // Vertices split only by a normal or a UV seam share one tangent, as they share one surface point.
    std::unordered_map<std::array<uint32_t, 8>, uint32_t, BitsHash<8>> weld;
    std::vector<uint32_t> group(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const glm::vec3 p = mesh.positions[i];
        const glm::vec3 n = mesh.normals[i];
        const glm::vec2 uv = mesh.uvs[i];
        group[i] = weld.try_emplace({bits(p.x), bits(p.y), bits(p.z), bits(n.x), bits(n.y), bits(n.z),
                                     bits(uv.x), bits(uv.y)},
                                    uint32_t(weld.size()))
                       .first->second;
    }
    // Per triangle, [e1 e2] = [dp/du dp/dv] [du1 du2; dv1 dv2] gives dp/du and dp/dv; each vertex sums
    // their directions weighted by the triangle's area, so small or badly parameterised triangles do
    // not dominate through the 1/det scale of the raw derivatives.
    std::vector<glm::dvec3> sum_u(weld.size(), glm::dvec3(0.0));
    std::vector<glm::dvec3> sum_v(weld.size(), glm::dvec3(0.0));
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const uint32_t i0 = mesh.indices[t], i1 = mesh.indices[t + 1], i2 = mesh.indices[t + 2];
        const glm::dvec3 e1 = glm::dvec3(mesh.positions[i1]) - glm::dvec3(mesh.positions[i0]);
        const glm::dvec3 e2 = glm::dvec3(mesh.positions[i2]) - glm::dvec3(mesh.positions[i0]);
        const glm::dvec2 d1 = glm::dvec2(mesh.uvs[i1]) - glm::dvec2(mesh.uvs[i0]);
        const glm::dvec2 d2 = glm::dvec2(mesh.uvs[i2]) - glm::dvec2(mesh.uvs[i0]);
        const double det = d1.x * d2.y - d2.x * d1.y;
        const double area = 0.5 * glm::length(glm::cross(e1, e2));
        if (det == 0.0 || area == 0.0) {
            continue; // zero UV area or zero area: no derivative to contribute
        }
        const glm::dvec3 dp_du = (e1 * d2.y - e2 * d1.y) / det;
        const glm::dvec3 dp_dv = (e2 * d1.x - e1 * d2.x) / det;
        const double lu = glm::length(dp_du), lv = glm::length(dp_dv);
        if (!(lu > 0.0) || !(lv > 0.0) || !std::isfinite(lu) || !std::isfinite(lv)) {
            continue;
        }
        for (uint32_t i : {i0, i1, i2}) {
            sum_u[group[i]] += dp_du * (area / lu);
            sum_v[group[i]] += dp_dv * (area / lv);
        }
    }
    mesh.tangents.resize(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        mesh.tangents[i] =
            orthonormal_tangent(mesh.normals[i], glm::vec3(sum_u[group[i]]), glm::vec3(sum_v[group[i]]));
    }
}

// ---------------------------------------------------------------------------------------------------------
// glTF

namespace {

struct GltfReader {
    const tinygltf::Model& model;
    std::string file; // "'<path>'" for messages

    std::string where(const std::string& mesh, size_t primitive) const {
        return file + ": mesh '" + mesh + "' primitive " + std::to_string(primitive);
    }

    // The bytes of element 0 of an accessor and the stride between elements, bounds-checked.
    const unsigned char* elements(int index, size_t element_size, size_t& stride,
                                  const std::string& what) const {
        const std::string name = file + ": accessor " + std::to_string(index) + " (" + what + ")";
        if (index < 0 || size_t(index) >= model.accessors.size()) {
            throw Error(name + " does not exist");
        }
        const tinygltf::Accessor& accessor = model.accessors[size_t(index)];
        if (accessor.sparse.isSparse) {
            throw Error(name + " is sparse; sparse accessors are not supported");
        }
        if (accessor.bufferView < 0 || size_t(accessor.bufferView) >= model.bufferViews.size()) {
            throw Error(name + " has no buffer view; expected stored data");
        }
        const tinygltf::BufferView& view = model.bufferViews[size_t(accessor.bufferView)];
        if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size()) {
            throw Error(name + ": buffer view " + std::to_string(accessor.bufferView) + " has no buffer");
        }
        const std::vector<unsigned char>& data = model.buffers[size_t(view.buffer)].data;
        stride = view.byteStride != 0 ? view.byteStride : element_size;
        if (stride < element_size) {
            throw Error(name + ": byteStride " + std::to_string(stride) + " is smaller than an element (" +
                        std::to_string(element_size) + " bytes)");
        }
        const size_t count = accessor.count;
        const size_t extent = count == 0 ? 0 : accessor.byteOffset + stride * (count - 1) + element_size;
        if (extent > view.byteLength || view.byteOffset + view.byteLength > data.size()) {
            throw Error(name + " reaches past the end of its buffer view or buffer");
        }
        return data.data() + view.byteOffset + accessor.byteOffset;
    }

    const tinygltf::Accessor& accessor(int index) const { return model.accessors.at(size_t(index)); }

    // FLOAT vectors of `components` components (VEC2/3/4); texcoords may also be normalized unsigned
    // byte/short. Every value must be finite.
    template <int N>
    std::vector<glm::vec<N, float>> read_floats(int index, const std::string& what,
                                                bool allow_normalized) const {
        const std::string name = file + ": accessor " + std::to_string(index) + " (" + what + ")";
        if (index < 0 || size_t(index) >= model.accessors.size()) {
            throw Error(name + " does not exist");
        }
        const tinygltf::Accessor& a = accessor(index);
        const int expected_type = N == 2   ? TINYGLTF_TYPE_VEC2
                                  : N == 3 ? TINYGLTF_TYPE_VEC3
                                           : TINYGLTF_TYPE_VEC4;
        if (a.type != expected_type) {
            throw Error(name + " has type " + std::to_string(a.type) + "; expected VEC" + std::to_string(N));
        }
        size_t component_size = 4;
        if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
            component_size = 4;
        } else if (allow_normalized && a.normalized &&
                   a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) {
            component_size = 1;
        } else if (allow_normalized && a.normalized &&
                   a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
            component_size = 2;
        } else {
            throw Error(name + " has component type " + std::to_string(a.componentType) +
                        (allow_normalized ? "; expected FLOAT or normalized UNSIGNED_BYTE/UNSIGNED_SHORT"
                                          : "; expected FLOAT"));
        }
        size_t stride = 0;
        const unsigned char* base = elements(index, component_size * N, stride, what);
        std::vector<glm::vec<N, float>> out(a.count);
        for (size_t e = 0; e < a.count; ++e) {
            const unsigned char* p = base + e * stride;
            for (int c = 0; c < N; ++c) {
                float value = 0.0f;
                if (component_size == 4) {
                    std::memcpy(&value, p + 4 * c, 4);
                } else if (component_size == 2) {
                    uint16_t raw = 0;
                    std::memcpy(&raw, p + 2 * c, 2);
                    value = float(raw) / 65535.0f;
                } else {
                    value = float(p[c]) / 255.0f;
                }
                if (!std::isfinite(value)) {
                    throw Error(name + " holds a NaN or infinite value at element " + std::to_string(e));
                }
                out[e][c] = value;
            }
        }
        return out;
    }

    std::vector<uint32_t> read_indices(int index, size_t vertex_count, const std::string& what) const {
        const std::string name = file + ": accessor " + std::to_string(index) + " (" + what + ")";
        if (index < 0 || size_t(index) >= model.accessors.size()) {
            throw Error(name + " does not exist");
        }
        const tinygltf::Accessor& a = accessor(index);
        if (a.type != TINYGLTF_TYPE_SCALAR) {
            throw Error(name + " has type " + std::to_string(a.type) + "; expected SCALAR");
        }
        size_t size = 0;
        switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            size = 1;
            break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
            size = 2;
            break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
            size = 4;
            break;
        default:
            throw Error(name + " has component type " + std::to_string(a.componentType) +
                        "; expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
        }
        size_t stride = 0;
        const unsigned char* base = elements(index, size, stride, what);
        std::vector<uint32_t> out(a.count);
        for (size_t e = 0; e < a.count; ++e) {
            const unsigned char* p = base + e * stride;
            uint32_t value = 0;
            if (size == 1) {
                value = p[0];
            } else if (size == 2) {
                uint16_t raw = 0;
                std::memcpy(&raw, p, 2);
                value = raw;
            } else {
                std::memcpy(&value, p, 4);
            }
            if (value >= vertex_count) {
                throw Error(name + ": index " + std::to_string(value) + " at element " + std::to_string(e) +
                            " is out of range (" + std::to_string(vertex_count) + " vertices)");
            }
            out[e] = value;
        }
        return out;
    }

    // Moves a primitive's positions into world space and its frames with them: normals by the inverse
    // transpose, tangents as directions re-orthogonalised against the normals, missing ones generated.
    void place_in_world(Mesh& part, const glm::dmat4& world, const std::string& at, const std::string& use,
                        int normal_id, int tangent_id) const {
        const size_t n = part.positions.size();
        // A mirroring transform (det < 0) turns counter-clockwise triangles clockwise
        // (glTF 2.0 3.7.2.1): swapping two corners restores the winding, and it flips the handedness.
        const glm::dmat3 linear(world);
        const glm::dmat3 normal_matrix = glm::transpose(glm::inverse(linear));
        const double det = glm::determinant(linear);
        if (!(std::abs(det) > 0.0) || !std::isfinite(det)) {
            throw Error(at + ": its node transform is singular or not finite");
        }
        for (glm::vec3& position : part.positions) {
            position = glm::vec3(world * glm::dvec4(position, 1.0));
        }
        if (det < 0.0) {
            for (size_t t = 0; t < part.indices.size(); t += 3) {
                std::swap(part.indices[t + 1], part.indices[t + 2]);
            }
        }
        if (part.normals.empty()) {
            generate_normals(part);
        } else {
            // A zero file normal gives the shells no direction to grow in: refused by vertex rather than
            // replaced by an arbitrary one (docs/meshes.md). The normal matrix is invertible (det != 0
            // above), so only a zero normal maps to zero.
            for (size_t i = 0; i < part.normals.size(); ++i) {
                const glm::dvec3 transformed = normal_matrix * glm::dvec3(part.normals[i]);
                const double length = glm::length(transformed);
                if (!(length > 0.0)) {
                    throw Error(file + ": accessor " + std::to_string(normal_id) + " (" + use +
                                " NORMAL): vertex " + std::to_string(i) +
                                " has a zero normal; expected a unit vector (without NORMAL the normals are "
                                "generated from the triangles)");
                }
                part.normals[i] = glm::vec3(transformed / length);
            }
        }
        if (part.tangents.empty()) {
            generate_tangents(part);
        } else {
            const float flip = det < 0.0 ? -1.0f : 1.0f;
            for (size_t i = 0; i < n; ++i) {
                const glm::vec4 t = part.tangents[i];
                const glm::dvec3 n_i = part.normals[i];
                const float w = (t.w < 0.0f ? -1.0f : 1.0f) * flip;
                // Gram-Schmidt in double (a tiny but valid tangent must not underflow). A tangent that is
                // zero or lies along the normal gives no direction across the surface: refused by vertex
                // rather than replaced by an arbitrary one (docs/meshes.md). A transform cannot make an
                // orthogonal tangent degenerate: M t stays orthogonal to M^-T n.
                const glm::dvec3 transformed = linear * glm::dvec3(t);
                const glm::dvec3 across = transformed - n_i * glm::dot(n_i, transformed);
                const double length = glm::length(across);
                if (!(length > kMinTangentSine * glm::length(transformed))) {
                    throw Error(file + ": accessor " + std::to_string(tangent_id) + " (" + use +
                                " TANGENT): vertex " + std::to_string(i) + " has tangent (" +
                                std::to_string(t.x) + ", " + std::to_string(t.y) + ", " +
                                std::to_string(t.z) +
                                "), zero or within 0.06 degrees of its normal; expected a unit vector across "
                                "the surface (without TANGENT the tangents are generated from TEXCOORD_0)");
                }
                // w is the file's handedness (negated under a mirroring transform).
                part.tangents[i] = glm::vec4(glm::vec3(across / length), w);
            }
        }
    }

    void append_primitive(Mesh& out, const tinygltf::Mesh& mesh, size_t p, const glm::dmat4& world) const {
        const tinygltf::Primitive& primitive = mesh.primitives[p];
        const std::string at = where(mesh.name, p);
        // What an accessor is used for, in its errors (which name the file themselves).
        const std::string use = "mesh '" + mesh.name + "' primitive " + std::to_string(p);
        if (primitive.mode != TINYGLTF_MODE_TRIANGLES && primitive.mode != -1) {
            throw Error(at + " has mode " + std::to_string(primitive.mode) +
                        "; only TRIANGLES (4) is supported");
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
        if (uv_id < 0) {
            throw Error(at + " has no TEXCOORD_0 (fur needs UVs)");
        }
        Mesh part;
        part.positions = read_floats<3>(position_id, use + " POSITION", false);
        const size_t n = part.positions.size();
        part.uvs = read_floats<2>(uv_id, use + " TEXCOORD_0", true);
        if (part.uvs.size() != n) {
            throw Error(at + ": TEXCOORD_0 has " + std::to_string(part.uvs.size()) + " elements; expected " +
                        std::to_string(n) + " (as POSITION)");
        }
        if (normal_id >= 0) {
            part.normals = read_floats<3>(normal_id, use + " NORMAL", false);
            if (part.normals.size() != n) {
                throw Error(at + ": NORMAL has " + std::to_string(part.normals.size()) +
                            " elements; expected " + std::to_string(n) + " (as POSITION)");
            }
        }
        // glTF 2.0 (3.7.2.1): without NORMAL, the file's tangents must be ignored.
        if (tangent_id >= 0 && normal_id >= 0) {
            part.tangents = read_floats<4>(tangent_id, use + " TANGENT", false);
            if (part.tangents.size() != n) {
                throw Error(at + ": TANGENT has " + std::to_string(part.tangents.size()) +
                            " elements; expected " + std::to_string(n) + " (as POSITION)");
            }
        }
        if (primitive.indices >= 0) {
            part.indices = read_indices(primitive.indices, n, use + " indices");
        } else {
            part.indices.resize(n);
            for (size_t i = 0; i < n; ++i) {
                part.indices[i] = uint32_t(i);
            }
        }
        if (part.indices.size() % 3 != 0) {
            throw Error(at + ": " + std::to_string(part.indices.size()) +
                        " indices are not a whole number of triangles");
        }

        place_in_world(part, world, at, use, normal_id, tangent_id);

        const uint32_t base = uint32_t(out.positions.size());
        out.positions.insert(out.positions.end(), part.positions.begin(), part.positions.end());
        out.normals.insert(out.normals.end(), part.normals.begin(), part.normals.end());
        out.tangents.insert(out.tangents.end(), part.tangents.begin(), part.tangents.end());
        out.uvs.insert(out.uvs.end(), part.uvs.begin(), part.uvs.end());
        for (uint32_t i : part.indices) {
            out.indices.push_back(base + i);
        }
    }

    glm::dmat4 local_matrix(const tinygltf::Node& node) const {
        if (node.matrix.size() == 16) {
            glm::dmat4 m(1.0);
            for (int c = 0; c < 4; ++c) {
                for (int r = 0; r < 4; ++r) {
                    m[c][r] = node.matrix[size_t(4 * c + r)]; // glTF matrices are column-major
                }
            }
            return m;
        }
        // T * R * S (glTF 2.0 3.5.3), each part the identity when absent.
        glm::dmat4 translation(1.0), rotation(1.0), scale(1.0);
        if (node.translation.size() == 3) {
            translation[3] = glm::dvec4(node.translation[0], node.translation[1], node.translation[2], 1.0);
        }
        if (node.rotation.size() == 4) {
            // glTF stores x, y, z, w; glm::dquat's constructor takes w first.
            const glm::dquat q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
            rotation = glm::dmat4(glm::mat3_cast(glm::normalize(q)));
        }
        if (node.scale.size() == 3) {
            scale[0][0] = node.scale[0];
            scale[1][1] = node.scale[1];
            scale[2][2] = node.scale[2];
        }
        const glm::dmat4 m = translation * rotation * scale;
        return m;
    }

    void visit(Mesh& out, int node_index, const glm::dmat4& parent, size_t depth) const {
        if (node_index < 0 || size_t(node_index) >= model.nodes.size()) {
            throw Error(file + ": node " + std::to_string(node_index) + " does not exist");
        }
        if (depth > model.nodes.size()) {
            throw Error(file + ": node " + std::to_string(node_index) + " is part of a cycle");
        }
        const tinygltf::Node& node = model.nodes[size_t(node_index)];
        const glm::dmat4 world = parent * local_matrix(node);
        if (node.mesh >= 0) {
            if (size_t(node.mesh) >= model.meshes.size()) {
                throw Error(file + ": node " + std::to_string(node_index) + " names mesh " +
                            std::to_string(node.mesh) + ", which does not exist");
            }
            const tinygltf::Mesh& mesh = model.meshes[size_t(node.mesh)];
            for (size_t p = 0; p < mesh.primitives.size(); ++p) {
                append_primitive(out, mesh, p, world);
            }
        }
        for (int child : node.children) {
            visit(out, child, world, depth + 1);
        }
    }
};

// The renderer reads no textures from the model; skipping their decoding also lets a model load whose
// images are missing.
bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                void*) {
    return true;
}

} // namespace

glm::vec2 uv_scale(const Mesh& mesh) {
    glm::dvec2 sum(0.0);
    double weight = 0.0;
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const uint32_t i0 = mesh.indices[t], i1 = mesh.indices[t + 1], i2 = mesh.indices[t + 2];
        if (i0 >= mesh.positions.size() || i1 >= mesh.positions.size() || i2 >= mesh.positions.size() ||
            i0 >= mesh.uvs.size() || i1 >= mesh.uvs.size() || i2 >= mesh.uvs.size()) {
            continue;
        }
        const glm::dvec3 e1 = glm::dvec3(mesh.positions[i1]) - glm::dvec3(mesh.positions[i0]);
        const glm::dvec3 e2 = glm::dvec3(mesh.positions[i2]) - glm::dvec3(mesh.positions[i0]);
        const glm::dvec2 d1 = glm::dvec2(mesh.uvs[i1]) - glm::dvec2(mesh.uvs[i0]);
        const glm::dvec2 d2 = glm::dvec2(mesh.uvs[i2]) - glm::dvec2(mesh.uvs[i0]);
        const double det = d1.x * d2.y - d1.y * d2.x;
        const double area = 0.5 * glm::length(glm::cross(e1, e2));
        if (!(std::abs(det) > 0.0) || !(area > 0.0) || !std::isfinite(det) || !std::isfinite(area)) {
            continue;
        }
        // [e1 e2] = [dp/du dp/dv] [d1 d2]: solve for the two columns.
        const glm::dvec3 dp_du = (e1 * d2.y - e2 * d1.y) / det;
        const glm::dvec3 dp_dv = (e2 * d1.x - e1 * d2.x) / det;
        sum += area * glm::dvec2(glm::length(dp_du), glm::length(dp_dv));
        weight += area;
    }
    return weight > 0.0 ? glm::vec2(sum / weight) : glm::vec2(0.0f);
}

Mesh load_gltf(const std::filesystem::path& path) {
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
    loader.SetImageLoader(skip_image, nullptr);
    tinygltf::Model model;
    std::string error, warning;
    const bool ok = extension == ".glb" ? loader.LoadBinaryFromFile(&model, &error, &warning, path.string())
                                        : loader.LoadASCIIFromFile(&model, &error, &warning, path.string());
    if (!ok) {
        throw Error(file + ": not a valid glTF 2.0 file: " + (error.empty() ? warning : error));
    }
    if (model.scenes.empty()) {
        throw Error(file + ": has no scene; expected at least one");
    }
    const int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
    if (size_t(scene) >= model.scenes.size()) {
        throw Error(file + ": default scene " + std::to_string(scene) + " does not exist");
    }
    const GltfReader reader{model, file};
    Mesh mesh;
    for (int node : model.scenes[size_t(scene)].nodes) {
        reader.visit(mesh, node, kGltfToPelt, 0);
    }
    if (mesh.indices.empty()) {
        throw Error(file + ": scene " + std::to_string(scene) + " holds no triangles");
    }
    return mesh;
}

// ---------------------------------------------------------------------------------------------------------
// Built-ins

namespace {

constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;

// A (columns + 1) x (rows + 1) grid of vertices over (u, v) in [0,1]^2, filled by `vertex`, and two
// triangles per cell, counter-clockwise in (u, v): with T along +u and B along +v that is
// counter-clockwise seen from N = cross(T, B). Where a row's outer edge collapses to a point (the sphere's
// poles), its cells keep only the triangle that is not degenerate.
Mesh make_grid(uint32_t columns, uint32_t rows, bool collapsed_first_row, bool collapsed_last_row,
               const std::function<void(float u, float v, Mesh&)>& vertex) {
    Mesh mesh;
    const size_t count = size_t(columns + 1) * (rows + 1);
    mesh.positions.reserve(count);
    mesh.normals.reserve(count);
    mesh.tangents.reserve(count);
    mesh.uvs.reserve(count);
    for (uint32_t i = 0; i <= rows; ++i) {
        for (uint32_t j = 0; j <= columns; ++j) {
            vertex(float(j) / float(columns), float(i) / float(rows), mesh);
        }
    }
    const auto id = [&](uint32_t i, uint32_t j) { return i * (columns + 1) + j; };
    for (uint32_t i = 0; i < rows; ++i) {
        for (uint32_t j = 0; j < columns; ++j) {
            const uint32_t a = id(i, j), b = id(i, j + 1), c = id(i + 1, j + 1), d = id(i + 1, j);
            if (!(collapsed_first_row && i == 0)) {
                mesh.indices.insert(mesh.indices.end(), {a, b, c});
            }
            if (!(collapsed_last_row && i + 1 == rows)) {
                mesh.indices.insert(mesh.indices.end(), {a, c, d});
            }
        }
    }
    return mesh;
}

void require(bool ok, const std::string& message) {
    if (!ok) {
        throw Error(message);
    }
}

} // namespace

Mesh make_plane(float size, uint32_t subdivisions) {
    require(std::isfinite(size) && size > 0.0f, "make_plane: size must be finite and > 0");
    require(subdivisions >= 1, "make_plane: subdivisions must be >= 1");
    return make_grid(subdivisions, subdivisions, false, false, [size](float u, float v, Mesh& m) {
        m.positions.emplace_back((u - 0.5f) * size, (v - 0.5f) * size, 0.0f);
        m.normals.emplace_back(0.0f, 0.0f, 1.0f);
        m.tangents.emplace_back(1.0f, 0.0f, 0.0f, 1.0f);
        m.uvs.emplace_back(u, v);
    });
}

Mesh make_sphere(float radius, uint32_t segments, uint32_t rings) {
    require(std::isfinite(radius) && radius > 0.0f, "make_sphere: radius must be finite and > 0");
    require(segments >= 3, "make_sphere: segments must be >= 3");
    require(rings >= 2, "make_sphere: rings must be >= 2");
    return make_grid(segments, rings, true, true, [radius](float u, float v, Mesh& m) {
        const float phi = kTwoPi * u;
        const float theta = std::numbers::pi_v<float> * (1.0f - v); // from +z: v = 0 is the south pole
        const glm::vec3 n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
        m.positions.push_back(radius * n);
        m.normals.push_back(n);
        // dp/du = 2 pi r sin(theta) (-sin phi, cos phi, 0); its direction is kept at the poles, where
        // each column has its own pole vertex, as the limit along that column.
        m.tangents.emplace_back(-std::sin(phi), std::cos(phi), 0.0f, 1.0f);
        m.uvs.emplace_back(u, v);
    });
}

Mesh make_torus(float major_radius, float minor_radius, uint32_t segments, uint32_t sides) {
    require(std::isfinite(major_radius) && std::isfinite(minor_radius) && minor_radius > 0.0f &&
                minor_radius < major_radius,
            "make_torus: radii must be finite with 0 < minor_radius < major_radius");
    require(segments >= 3, "make_torus: segments must be >= 3");
    require(sides >= 3, "make_torus: sides must be >= 3");
    return make_grid(segments, sides, false, false, [major_radius, minor_radius](float u, float v, Mesh& m) {
        const float phi = kTwoPi * u; // around the major circle
        const float psi = kTwoPi * v; // around the tube
        const glm::vec3 radial(std::cos(phi), std::sin(phi), 0.0f);
        const glm::vec3 n = std::cos(psi) * radial + glm::vec3(0.0f, 0.0f, std::sin(psi));
        m.positions.push_back(major_radius * radial + minor_radius * n);
        m.normals.push_back(n);
        m.tangents.emplace_back(-std::sin(phi), std::cos(phi), 0.0f, 1.0f);
        m.uvs.emplace_back(u, v);
    });
}

Mesh make_builtin(std::string_view name) {
    if (name == "plane") {
        return make_plane();
    }
    if (name == "sphere") {
        return make_sphere();
    }
    if (name == "torus") {
        return make_torus();
    }
    throw Error("unknown built-in mesh '" + std::string(name) + "'; expected one of: plane, sphere, torus");
}

Bounds mesh_bounds(const Mesh& mesh) {
    if (mesh.positions.empty()) {
        throw Error("mesh_bounds: the mesh has no positions");
    }
    Bounds bounds{mesh.positions[0], mesh.positions[0]};
    for (const glm::vec3& p : mesh.positions) {
        bounds.min = glm::min(bounds.min, p);
        bounds.max = glm::max(bounds.max, p);
    }
    return bounds;
}

} // namespace pelt::engine
