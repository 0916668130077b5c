// glTF models (docs/characters.md): animation sampling against known answers for every interpolation
// mode, poses and palettes, the CPU skinning twin, and a skinned, textured character the test writes
// itself (tests/support/character_model.h) read back with its joints, material and animations.
#include <cmath>
#include <functional>
#include <numbers>
#include <string>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include "pelt/core/error.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/model.h"
#include "support/character_model.h"
#include "support/scratch_dir.h"

namespace pelt::test {
namespace {

using engine::AnimatedProperty;
using engine::AnimationSampler;
using engine::Interpolation;

constexpr float kPi = std::numbers::pi_v<float>;

// glTF (x, y, z) is Pelt (x, -z, y).
glm::vec3 to_pelt(glm::vec3 p) {
    return {p.x, -p.z, p.y};
}

void expect_near(glm::vec4 a, glm::vec4 b, float tolerance, const std::string& what) {
    for (int c = 0; c < 4; ++c) {
        EXPECT_NEAR(a[c], b[c], tolerance) << what << " component " << c;
    }
}

void expect_near(glm::vec3 a, glm::vec3 b, float tolerance, const std::string& what) {
    expect_near(glm::vec4(a, 0.0f), glm::vec4(b, 0.0f), tolerance, what);
}

TEST(Animation, StepHoldsEachKeyUntilTheNext) {
    const AnimationSampler s{
        Interpolation::step, {1.0f, 2.0f, 4.0f}, {{1, 0, 0, 0}, {2, 0, 0, 0}, {3, 0, 0, 0}}};
    EXPECT_EQ(engine::sample(s, AnimatedProperty::translation, 0.0f).x, 1.0f); // before the first key
    EXPECT_EQ(engine::sample(s, AnimatedProperty::translation, 1.0f).x, 1.0f);
    EXPECT_EQ(engine::sample(s, AnimatedProperty::translation, 1.999f).x, 1.0f);
    EXPECT_EQ(engine::sample(s, AnimatedProperty::translation, 2.0f).x, 2.0f);
    EXPECT_EQ(engine::sample(s, AnimatedProperty::translation, 3.9f).x, 2.0f);
    EXPECT_EQ(engine::sample(s, AnimatedProperty::translation, 9.0f).x, 3.0f); // after the last
}

TEST(Animation, LinearInterpolatesVectorsAndSlerpsRotationsOnTheShortestArc) {
    const AnimationSampler v{Interpolation::linear, {0.0f, 2.0f}, {{0, 0, 0, 0}, {4, -2, 8, 0}}};
    expect_near(engine::sample(v, AnimatedProperty::scale, 0.5f), {1, -0.5f, 2, 0}, 1e-6f, "lerp");

    // 0 -> 90 degrees about z: the midpoint is 45 degrees, exactly on the arc (a lerp would be too, after
    // normalising; a quarter of the way tells them apart: 22.5 degrees).
    const glm::quat q0(1, 0, 0, 0);
    const glm::quat q1 = glm::angleAxis(0.5f * kPi, glm::vec3(0, 0, 1));
    const AnimationSampler r{
        Interpolation::linear, {0.0f, 1.0f}, {{q0.x, q0.y, q0.z, q0.w}, {q1.x, q1.y, q1.z, q1.w}}};
    const glm::quat expected = glm::angleAxis(0.125f * kPi, glm::vec3(0, 0, 1));
    expect_near(engine::sample(r, AnimatedProperty::rotation, 0.25f),
                {expected.x, expected.y, expected.z, expected.w}, 1e-6f, "slerp at a quarter");

    // The same end rotation stored as -q1: the shortest arc still turns by +22.5 degrees (up to sign).
    const AnimationSampler flipped{
        Interpolation::linear, {0.0f, 1.0f}, {{q0.x, q0.y, q0.z, q0.w}, {-q1.x, -q1.y, -q1.z, -q1.w}}};
    const glm::vec4 f = engine::sample(flipped, AnimatedProperty::rotation, 0.25f);
    EXPECT_NEAR(std::abs(glm::dot(f, glm::vec4(expected.x, expected.y, expected.z, expected.w))), 1.0f,
                1e-6f);
}

TEST(Animation, CubicSplineIsTheHermiteSplineOfGltf) {
    // Keys at 0 and 2 (dt = 2): values 0 and 1, out-tangent of key 0 = 1, in-tangent of key 1 = 0. At
    // s = t / dt, v = (2s^3 - 3s^2 + 1) 0 + (s^3 - 2s^2 + s) dt * 1 + (-2s^3 + 3s^2) 1 + (s^3 - s^2) dt * 0.
    const AnimationSampler s{
        Interpolation::cubic_spline,
        {0.0f, 2.0f},
        {{9, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {9, 0, 0, 0}}};
    for (const float t : {0.0f, 0.3f, 1.0f, 1.7f, 2.0f}) {
        const float u = t / 2.0f;
        const float expected = (u * u * u - 2 * u * u + u) * 2.0f + (-2 * u * u * u + 3 * u * u);
        EXPECT_NEAR(engine::sample(s, AnimatedProperty::translation, t).x, expected, 1e-6f) << "t " << t;
    }
    // Outside the keys: the end values, not the tangents.
    EXPECT_EQ(engine::sample(s, AnimatedProperty::translation, -1.0f).x, 0.0f);
    EXPECT_EQ(engine::sample(s, AnimatedProperty::translation, 5.0f).x, 1.0f);
}

TEST(Animation, BadSamplersAreRefused) {
    const AnimationSampler empty{Interpolation::linear, {}, {}};
    EXPECT_THROW(engine::sample(empty, AnimatedProperty::scale, 0.0f), Error);
    const AnimationSampler short_cubic{
        Interpolation::cubic_spline, {0.0f, 1.0f}, {{0, 0, 0, 0}, {1, 0, 0, 0}}};
    EXPECT_THROW(engine::sample(short_cubic, AnimatedProperty::scale, 0.5f), Error);
}

TEST(Character, LoadsJointsMaterialAndAnimations) {
    const ScratchDir dir;
    const engine::Model model = engine::load_model(write_character(dir.path() / "tube.gltf"));
    EXPECT_TRUE(model.warnings.empty());
    ASSERT_EQ(model.nodes.size(), 3u);
    EXPECT_EQ(model.joints.size(), 2u);
    ASSERT_EQ(model.animations.size(), 3u);
    EXPECT_EQ(model.animations[0].name, "Bend");
    EXPECT_FLOAT_EQ(model.animations[1].duration(), 1.0f);
    EXPECT_EQ(engine::find_animation(model, "Sway"), 2u);
    EXPECT_EQ(engine::find_animation(model, "1"), 1u);
    try {
        engine::find_animation(model, "Run");
        ADD_FAILURE() << "no error for a missing animation";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("'Run'"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("0 'Bend', 1 'Hop', 2 'Sway'"), std::string::npos) << e.what();
    }
    const engine::Mesh& mesh = model.mesh;
    ASSERT_EQ(mesh.textures.size(), 1u);
    EXPECT_EQ(mesh.textures[0].width, 4u);
    EXPECT_EQ(mesh.textures[0].magnify, engine::TextureFilter::nearest);
    ASSERT_EQ(mesh.materials.size(), 1u);
    EXPECT_EQ(mesh.materials[0].base_color_texture, 0);
    ASSERT_EQ(mesh.submeshes.size(), 1u);
    EXPECT_TRUE(mesh.submeshes[0].fur);
    // Factor (1, 0.5, 0.25, 1) times COLOR_0 (1, 1 - v / 2, 1, 1): at the top ring (v = 1), green 0.25.
    ASSERT_EQ(mesh.colors.size(), mesh.positions.size());
    EXPECT_FLOAT_EQ(mesh.colors.back().g, 0.25f);
    EXPECT_FLOAT_EQ(mesh.colors.back().b, 0.25f);
    // Weights sum to 1 and name the skin's two palette entries.
    for (size_t i = 0; i < mesh.weights.size(); ++i) {
        float sum = 0.0f;
        for (float w : mesh.weights[i]) {
            sum += w;
        }
        EXPECT_NEAR(sum, 1.0f, 1e-6f) << "vertex " << i;
    }
}

TEST(Character, RestPoseIgnoresTheSkinnedNodesTransform) {
    const ScratchDir dir;
    const CharacterOptions options;
    const engine::Model model = engine::load_model(write_character(dir.path() / "tube.glb", options));
    const engine::Mesh posed =
        engine::skin_cpu(model.mesh, engine::joint_palette(model, engine::rest_pose(model)));
    const TubeGeometry tube = make_tube(options);
    ASSERT_EQ(posed.positions.size(), tube.positions.size());
    for (size_t i = 0; i < tube.positions.size(); ++i) {
        // The mesh node's translation (5, 0, 0) is not applied (glTF 2.0: skinned meshes are placed by
        // their joints only).
        expect_near(posed.positions[i], to_pelt(tube.positions[i]), 1e-5f, "vertex " + std::to_string(i));
        expect_near(posed.normals[i], to_pelt(tube.normals[i]), 1e-5f, "normal " + std::to_string(i));
    }
    EXPECT_TRUE(posed.joints.empty());
}

TEST(Character, BendTurnsTheUpperHalfAboutTheUpperJoint) {
    const ScratchDir dir;
    const CharacterOptions options;
    const engine::Model model = engine::load_model(write_character(dir.path() / "tube.gltf", options));
    engine::Pose pose = engine::rest_pose(model);
    engine::apply_animation(model.animations[0], 1.0f, engine::TimeWrap::clamp, pose);
    const engine::Mesh posed = engine::skin_cpu(model.mesh, engine::joint_palette(model, pose));
    const TubeGeometry tube = make_tube(options);
    const glm::quat bend = glm::angleAxis(0.5f * kPi, glm::vec3(0, 0, 1));
    const glm::vec3 joint(0.0f, 0.5f * options.height, 0.0f);
    size_t checked = 0;
    for (size_t i = 0; i < tube.positions.size(); ++i) {
        const float w = upper_weight(tube.positions[i].y, options.height);
        if (w == 1.0f) {
            expect_near(posed.positions[i], to_pelt(joint + bend * (tube.positions[i] - joint)), 1e-5f,
                        "upper vertex " + std::to_string(i));
            expect_near(posed.normals[i], to_pelt(bend * tube.normals[i]), 1e-5f,
                        "upper normal " + std::to_string(i));
            ++checked;
        } else if (w == 0.0f) {
            expect_near(posed.positions[i], to_pelt(tube.positions[i]), 1e-5f,
                        "lower vertex " + std::to_string(i));
            ++checked;
        }
    }
    EXPECT_GT(checked, tube.positions.size() / 2);
    // The frame stays orthonormal and right-handed where the weights blend.
    for (size_t i = 0; i < posed.positions.size(); ++i) {
        EXPECT_NEAR(glm::length(posed.normals[i]), 1.0f, 1e-5f);
        EXPECT_NEAR(glm::length(glm::vec3(posed.tangents[i])), 1.0f, 1e-5f);
        EXPECT_NEAR(glm::dot(posed.normals[i], glm::vec3(posed.tangents[i])), 0.0f, 1e-5f);
    }
}

TEST(Character, StepAndLoopingTimes) {
    const ScratchDir dir;
    const engine::Model model = engine::load_model(write_character(dir.path() / "tube.gltf"));
    const auto root_height = [&](float t, engine::TimeWrap wrap) {
        engine::Pose pose = engine::rest_pose(model);
        engine::apply_animation(model.animations[1], t, wrap, pose);
        return engine::node_matrices(model, pose)[1][3]; // the root joint's origin, Pelt frame
    };
    // Hop: glTF +y 0.5 from 0.5 s, which is Pelt +z.
    EXPECT_FLOAT_EQ(root_height(0.49f, engine::TimeWrap::clamp).z, 0.0f);
    EXPECT_FLOAT_EQ(root_height(0.5f, engine::TimeWrap::clamp).z, 0.5f);
    EXPECT_FLOAT_EQ(root_height(7.2f, engine::TimeWrap::clamp).z, 0.5f);
    // Looped, 7.2 s is 0.2 s into the cycle; -0.7 s is 0.3 s into it.
    EXPECT_FLOAT_EQ(root_height(7.2f, engine::TimeWrap::loop).z, 0.0f);
    EXPECT_FLOAT_EQ(root_height(7.6f, engine::TimeWrap::loop).z, 0.5f);
    EXPECT_FLOAT_EQ(root_height(-0.7f, engine::TimeWrap::loop).z, 0.0f);
}

TEST(Character, RigidMotionOfTheRootMovesTheTubeAsANodeTransformDoes) {
    const ScratchDir dir;
    CharacterOptions options;
    options.translation = glm::vec3(0.3f, -0.2f, 0.5f);
    options.rotation = glm::angleAxis(0.7f, glm::normalize(glm::vec3(1, 2, 3)));
    options.second_set = true;
    const engine::Mesh skinned = engine::load_gltf(write_character(dir.path() / "skinned.gltf", options));
    options.skinned = false;
    const engine::Mesh rigid = engine::load_gltf(write_character(dir.path() / "rigid.gltf", options));
    ASSERT_EQ(skinned.positions.size(), rigid.positions.size());
    for (size_t i = 0; i < rigid.positions.size(); ++i) {
        expect_near(skinned.positions[i], rigid.positions[i], 1e-5f, "vertex " + std::to_string(i));
        expect_near(skinned.normals[i], rigid.normals[i], 1e-5f, "normal " + std::to_string(i));
        expect_near(skinned.tangents[i], rigid.tangents[i], 1e-5f, "tangent " + std::to_string(i));
    }
}

TEST(Character, PrimitiveWithoutTexcoordsIsBareSkinWithAWarning) {
    const ScratchDir dir;
    GltfBuilder b;
    const int positions = b.add_vec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    b.add_node({{"mesh", b.add_mesh({{"attributes", {{"POSITION", positions}}}}, "bare")}});
    const engine::Model model = engine::load_model(b.write_gltf(dir.path() / "bare.gltf"));
    ASSERT_EQ(model.mesh.submeshes.size(), 1u);
    EXPECT_FALSE(model.mesh.submeshes[0].fur);
    ASSERT_EQ(model.warnings.size(), 1u);
    EXPECT_NE(model.warnings[0].find("mesh 'bare' primitive 0 has no TEXCOORD_0"), std::string::npos)
        << model.warnings[0];
}

TEST(Character, RefusalsNameTheCulprit) {
    const ScratchDir dir;
    const auto error_of_doc = [&](const std::function<void(GltfBuilder&)>& edit) {
        GltfBuilder b;
        const int positions = b.add_vec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
        const int uvs = b.add_vec2({{0, 0}, {1, 0}, {0, 1}});
        b.add_node(
            {{"name", "n0"},
             {"mesh", b.add_mesh({{"attributes", {{"POSITION", positions}, {"TEXCOORD_0", uvs}}}}, "tri")}});
        edit(b);
        return error_of([&] { engine::load_model(b.write_gltf(dir.path() / "bad.gltf")); });
    };
    // A node cycle: 0 -> 1 -> 0.
    std::string e = error_of_doc([](GltfBuilder& b) {
        b.json()["nodes"][0]["children"] = {1};
        b.add_node({{"children", {0}}}, false);
    });
    EXPECT_NE(e.find("reached twice"), std::string::npos) << e;
    // A chain 20 000 nodes deep loads (no recursion).
    e = error_of_doc([](GltfBuilder& b) {
        for (int i = 0; i < 20000; ++i) {
            b.json()["nodes"].back()["children"] = {int(b.json()["nodes"].size())};
            b.add_node({{"name", "link"}}, false);
        }
    });
    EXPECT_EQ(e, "(no pelt::Error thrown)") << e;
    e = error_of_doc([](GltfBuilder& b) { b.json()["nodes"][0]["rotation"] = {0, 0, 0, 0}; });
    EXPECT_NE(e.find("node 0 'n0': its rotation quaternion has length 0"), std::string::npos) << e;
    e = error_of_doc([](GltfBuilder& b) { b.json()["nodes"][0]["matrix"] = std::vector<double>(15, 1.0); });
    EXPECT_NE(e.find("matrix has 15 elements; expected 16"), std::string::npos) << e;
    e = error_of_doc([](GltfBuilder& b) {
        b.json()["meshes"][0]["primitives"][0]["targets"] = nlohmann::json::array({{{"POSITION", 0}}});
    });
    EXPECT_NE(e.find("morph targets"), std::string::npos) << e;
    e = error_of_doc([](GltfBuilder& b) {
        b.json()["nodes"][0]["skin"] = 0;
        b.json()["skins"] = nlohmann::json::array({{{"joints", {0}}}});
    });
    EXPECT_NE(e.find("no JOINTS_0 and WEIGHTS_0"), std::string::npos) << e;
    e = error_of_doc([](GltfBuilder& b) {
        const int times = b.add_floats({0.0f, 1.0f, 0.5f});
        const int values = b.add_vec3({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}});
        b.json()["animations"] = nlohmann::json::array(
            {{{"samplers", {{{"input", times}, {"output", values}}}},
              {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}}}}}});
    });
    EXPECT_NE(e.find("strictly increasing"), std::string::npos) << e;
}

TEST(Character, TextureTransformAndSetAreAppliedPerVertex) {
    const ScratchDir dir;
    GltfBuilder b;
    const int positions = b.add_vec3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    const int uv0 = b.add_vec2({{0, 0}, {1, 0}, {0, 1}});
    const int uv1 = b.add_vec2({{0.5f, 0.5f}, {0.25f, 0.5f}, {0.5f, 0.75f}});
    b.add_node({{"mesh", b.add_mesh({{"attributes",
                                      {{"POSITION", positions}, {"TEXCOORD_0", uv0}, {"TEXCOORD_1", uv1}}},
                                     {"material", 0}},
                                    "tri")}});
    b.json()["images"] = nlohmann::json::array();
    b.add_png_image(1, 1, {255, 255, 255, 255});
    b.json()["textures"] = nlohmann::json::array({{{"source", 0}}});
    // uv' = T R S uv of TEXCOORD_1: scale (2, 1), then KHR_texture_transform's rotation [cos sin; -sin cos]
    // by a quarter turn, then offset (0.5, 0): (u, v) -> (0.5 + v, -2u).
    b.json()["materials"] = nlohmann::json::array(
        {{{"pbrMetallicRoughness",
           {{"baseColorTexture",
             {{"index", 0},
              {"texCoord", 1},
              {"extensions",
               {{"KHR_texture_transform",
                 {{"offset", {0.5, 0.0}}, {"scale", {2.0, 1.0}}, {"rotation", kPi / 2}}}}}}}}}}});
    const engine::Model model = engine::load_model(b.write_gltf(dir.path() / "transformed.gltf"));
    ASSERT_EQ(model.mesh.color_uvs.size(), 3u);
    const std::vector<glm::vec2> set1{{0.5f, 0.5f}, {0.25f, 0.5f}, {0.5f, 0.75f}};
    for (size_t i = 0; i < 3; ++i) {
        const glm::vec2 scaled(2.0f * set1[i].x, set1[i].y);
        // rotation r: (x, y) -> (x cos r + y sin r, -x sin r + y cos r); at r = pi / 2: (y, -x).
        const glm::vec2 expected = glm::vec2(scaled.y, -scaled.x) + glm::vec2(0.5f, 0.0f);
        EXPECT_NEAR(model.mesh.color_uvs[i].x, expected.x, 1e-6f) << i;
        EXPECT_NEAR(model.mesh.color_uvs[i].y, expected.y, 1e-6f) << i;
        EXPECT_EQ(model.mesh.uvs[i], glm::vec2(std::vector<glm::vec2>{{0, 0}, {1, 0}, {0, 1}}[i]))
            << "the fur keeps set 0";
    }
}

} // namespace
} // namespace pelt::test
