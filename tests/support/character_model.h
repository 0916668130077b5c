#pragma once

// A small skinned, textured, animated glTF character the tests write themselves (so the suite needs
// nothing outside the repository): a capped tube standing along glTF's +y, two joints (the root at its
// foot, the "upper" joint at mid height) with weights blending linearly across a band around the middle,
// a base colour texture (a 4 x 4 checker of two colours) times a base colour factor, COLOR_0, and three
// animations of the upper joint, one per interpolation mode:
//   0 "Bend"  LINEAR rotation about glTF +z, 0 -> 90 degrees over 0 .. 1 s;
//   1 "Hop"   STEP translation of the root, (0,0,0) at 0 s, (0, 0.5, 0) from 0.5 s, keys at 0, 0.5, 1;
//   2 "Sway"  CUBICSPLINE translation of the upper joint along x, 0 at 0 s to 0.3 at 1 s, zero tangents.
// Options turn parts off or on for the tests that need a variant.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <numbers>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_precision.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "support/gltf_builder.h"

namespace pelt::test {

struct CharacterOptions {
    bool skinned = true;     // false: the tube with no skin (a rigid node), for the unskinned twin
    bool textured = true;    // the checker texture and COLOR_0
    bool animations = true;  // the three animations
    bool second_set = false; // also JOINTS_1/WEIGHTS_1 (zero weights except a tiny one, then renormalised)
    uint32_t rings = 8;      // rows of vertices along the tube, >= 2
    uint32_t segments = 12;  // columns around it, >= 3
    float radius = 0.25f;
    float height = 2.0f;
    glm::vec4 base_color_factor{1.0f, 0.5f, 0.25f, 1.0f};
    // A node transform for the mesh node (rigid variant) or for the root joint (skinned): glTF T, R, S.
    glm::vec3 translation{0.0f};
    glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};
};

// The tube's vertices (glTF space, bind pose, unit outward normals, uv: u around, v up).
struct TubeGeometry {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    std::vector<glm::vec2> uvs;
    std::vector<glm::vec4> colors;
    std::vector<uint32_t> indices;
};

inline TubeGeometry make_tube(const CharacterOptions& o) {
    TubeGeometry g;
    const float two_pi = 2.0f * std::numbers::pi_v<float>;
    for (uint32_t r = 0; r < o.rings; ++r) {
        const float v = float(r) / float(o.rings - 1);
        for (uint32_t s = 0; s <= o.segments; ++s) {
            const float u = float(s) / float(o.segments);
            // The angle runs clockwise seen from +y, so that dp/du x dp/dv points outward.
            const float a = -two_pi * u;
            const glm::vec3 n(std::cos(a), 0.0f, std::sin(a));
            g.positions.push_back(o.radius * n + glm::vec3(0.0f, v * o.height, 0.0f));
            g.normals.push_back(n);
            g.uvs.emplace_back(u, v);
            g.colors.emplace_back(1.0f, 1.0f - 0.5f * v, 1.0f, 1.0f);
        }
    }
    const uint32_t row = o.segments + 1;
    for (uint32_t r = 0; r + 1 < o.rings; ++r) {
        for (uint32_t s = 0; s < o.segments; ++s) {
            const uint32_t a = r * row + s, b = a + 1, c = a + row + 1, d = a + row;
            g.indices.insert(g.indices.end(), {a, b, c, a, c, d});
        }
    }
    return g;
}

// The skin weight of the upper joint at height y: 0 below 40 % of the height, 1 above 60 %, linear between.
inline float upper_weight(float y, float height) {
    return std::clamp((y / height - 0.4f) / 0.2f, 0.0f, 1.0f);
}

inline std::filesystem::path write_character(const std::filesystem::path& path,
                                             const CharacterOptions& o = {}) {
    GltfBuilder b;
    const TubeGeometry g = make_tube(o);
    nlohmann::json attributes = {{"POSITION", b.add_vec3(g.positions)},
                                 {"NORMAL", b.add_vec3(g.normals)},
                                 {"TEXCOORD_0", b.add_vec2(g.uvs)}};
    nlohmann::json primitive = {{"attributes", attributes}, {"indices", b.add_indices(g.indices)}};
    if (o.textured) {
        primitive["attributes"]["COLOR_0"] = b.add_vec4(g.colors);
        std::vector<uint8_t> checker;
        for (int y = 0; y < 4; ++y) {
            for (int x = 0; x < 4; ++x) {
                const bool dark = (x + y) % 2 == 1;
                checker.insert(checker.end(), {uint8_t(dark ? 64 : 255), uint8_t(dark ? 128 : 255),
                                               uint8_t(dark ? 32 : 255), 255});
            }
        }
        const int image = b.add_png_image(4, 4, checker);
        b.json()["samplers"] = nlohmann::json::array({{{"magFilter", 9728}, {"minFilter", 9728}}});
        b.json()["textures"] = nlohmann::json::array({{{"source", image}, {"sampler", 0}}});
        b.json()["materials"] = nlohmann::json::array({{{"name", "coat"},
                                                        {"pbrMetallicRoughness",
                                                         {{"baseColorFactor",
                                                           {o.base_color_factor.r, o.base_color_factor.g,
                                                            o.base_color_factor.b, o.base_color_factor.a}},
                                                          {"baseColorTexture", {{"index", 0}}}}}}});
        primitive["material"] = 0;
    }
    const auto trs = [&](nlohmann::json node) {
        node["translation"] = {o.translation.x, o.translation.y, o.translation.z};
        node["rotation"] = {o.rotation.x, o.rotation.y, o.rotation.z, o.rotation.w};
        return node;
    };
    if (!o.skinned) {
        b.add_node(trs({{"name", "tube"}, {"mesh", b.add_mesh(primitive, "tube")}}));
        return path.extension() == ".glb" ? b.write_glb(path) : b.write_gltf(path);
    }
    std::vector<glm::u16vec4> joints;
    std::vector<glm::vec4> weights;
    for (const glm::vec3& p : g.positions) {
        const float w = upper_weight(p.y, o.height);
        joints.emplace_back(0, 1, 0, 0);
        weights.emplace_back(1.0f - w, w, 0.0f, 0.0f);
    }
    primitive["attributes"]["JOINTS_0"] = b.add_joints(joints);
    primitive["attributes"]["WEIGHTS_0"] = b.add_vec4(weights);
    if (o.second_set) {
        // A second set naming the root with a weight of zero: renormalisation must leave the blend as is.
        primitive["attributes"]["JOINTS_1"] =
            b.add_joints(std::vector<glm::u16vec4>(joints.size(), {0, 0, 0, 0}));
        primitive["attributes"]["WEIGHTS_1"] =
            b.add_vec4(std::vector<glm::vec4>(weights.size(), glm::vec4(0.0f)));
    }
    const int mesh = b.add_mesh(primitive, "tube");
    // Nodes: 0 the skinned mesh node (its own transform must be ignored: give it one), 1 the root joint,
    // 2 the upper joint (child of 1, at mid height).
    b.add_node({{"name", "tube"}, {"mesh", mesh}, {"skin", 0}, {"translation", {5.0, 0.0, 0.0}}});
    b.add_node(trs({{"name", "root"}, {"children", {2}}}));
    b.add_node({{"name", "upper"}, {"translation", {0.0, 0.5 * o.height, 0.0}}}, false);
    // Inverse bind matrices: the joints' world transforms in the bind pose inverted, the bind pose being the
    // root at the origin: the root's T R (options) then moves the whole tube rigidly, as the same node
    // transform moves the unskinned variant.
    const glm::mat4 root_bind(1.0f);
    const glm::mat4 upper_bind = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0.5f * o.height, 0));
    b.json()["skins"] = nlohmann::json::array(
        {{{"joints", {1, 2}},
          {"skeleton", 1},
          {"inverseBindMatrices", b.add_mat4({glm::inverse(root_bind), glm::inverse(upper_bind)})}}});
    if (o.animations) {
        const glm::quat bent = glm::angleAxis(0.5f * std::numbers::pi_v<float>, glm::vec3(0, 0, 1));
        const int times2 = b.add_floats({0.0f, 1.0f});
        const int times3 = b.add_floats({0.0f, 0.5f, 1.0f});
        const int bend = b.add_vec4({glm::vec4(0, 0, 0, 1), glm::vec4(bent.x, bent.y, bent.z, bent.w)});
        const glm::vec3 t = o.translation;
        const int hop = b.add_vec3({t, t + glm::vec3(0, 0.5f, 0), t + glm::vec3(0, 0.5f, 0)});
        const glm::vec3 up(0.0f, 0.5f * o.height, 0.0f);
        // CUBICSPLINE: (in-tangent, value, out-tangent) per key.
        const int sway = b.add_vec3(
            {glm::vec3(0), up, glm::vec3(0), glm::vec3(0), up + glm::vec3(0.3f, 0, 0), glm::vec3(0)});
        b.json()["animations"] = nlohmann::json::array({
            {{"name", "Bend"},
             {"samplers", {{{"input", times2}, {"output", bend}, {"interpolation", "LINEAR"}}}},
             {"channels", {{{"sampler", 0}, {"target", {{"node", 2}, {"path", "rotation"}}}}}}},
            {{"name", "Hop"},
             {"samplers", {{{"input", times3}, {"output", hop}, {"interpolation", "STEP"}}}},
             {"channels", {{{"sampler", 0}, {"target", {{"node", 1}, {"path", "translation"}}}}}}},
            {{"name", "Sway"},
             {"samplers", {{{"input", times2}, {"output", sway}, {"interpolation", "CUBICSPLINE"}}}},
             {"channels", {{{"sampler", 0}, {"target", {{"node", 2}, {"path", "translation"}}}}}}},
        });
    }
    return path.extension() == ".glb" ? b.write_glb(path) : b.write_gltf(path);
}

} // namespace pelt::test
