#pragma once

// glTF models (docs/characters.md): a mesh in bind space with per-vertex joint influences, the node
// hierarchy those joints belong to, and the animations that move the nodes. A pose (the nodes' local
// transforms at one time) gives the joint palette; skinning the bind mesh with the palette gives the mesh
// the renderer draws, on the GPU (engine::Skinner) or on the CPU (skin_cpu, its twin).

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "pelt/core/enum_names.h"
#include "pelt/engine/mesh.h"

namespace pelt::engine {

// One node of the scene: its parent (-1 for a root) and its local transform, either T R S or, for a node
// that gave a matrix, that matrix (glTF does not animate such nodes). Nodes are stored parents first.
struct Node {
    std::string name;
    int32_t parent = -1;
    glm::vec3 translation{0.0f};
    glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f}; // unit
    glm::vec3 scale{1.0f};
    bool has_matrix = false;
    glm::mat4 matrix{1.0f};
};

// One entry of the joint palette: a node and the matrix that takes bind-space positions into that node's
// space (a skin's inverse bind matrix; the identity for a rigid primitive bound to its own node).
struct Joint {
    uint32_t node = 0;
    glm::mat4 inverse_bind{1.0f};
};

// The local transforms of every node at one time, indexed like Model::nodes.
struct Pose {
    std::vector<glm::vec3> translation;
    std::vector<glm::quat> rotation;
    std::vector<glm::vec3> scale;
};

enum class Interpolation { step, linear, cubic_spline };
enum class AnimatedProperty { translation, rotation, scale };

// Key frames: strictly increasing times (seconds) and their values, xyz for translation and scale, a
// quaternion (x, y, z, w) for rotation; cubic_spline stores three values per key (in-tangent, value,
// out-tangent), as glTF does.
struct AnimationSampler {
    Interpolation interpolation = Interpolation::linear;
    std::vector<float> times;
    std::vector<glm::vec4> values;
};

struct AnimationChannel {
    uint32_t sampler = 0;
    uint32_t node = 0;
    AnimatedProperty property = AnimatedProperty::translation;
};

struct Animation {
    std::string name;
    std::vector<AnimationSampler> samplers;
    std::vector<AnimationChannel> channels;
    float start = 0.0f; // the earliest key time over the samplers
    float end = 0.0f;   // the latest
    float duration() const { return end - start; }
};

// What happens to a time outside [start, end]: held at the nearest end, or wrapped into the cycle.
enum class TimeWrap { clamp, loop };
inline constexpr EnumNames<TimeWrap, 2> time_wrap_names{
    {{TimeWrap::loop, "loop"}, {TimeWrap::clamp, "clamp"}}};

struct Model {
    // Bind space: vertex i is skinned by sum_k weights[i][k] * palette[joints[i][k]] (skin_cpu). Every
    // vertex has joints: a primitive without a skin is bound rigidly to its node (weight 1).
    Mesh mesh;
    std::vector<Node> nodes;
    std::vector<Joint> joints;
    std::vector<Animation> animations;
    // Things the loader did not take and said so (a primitive drawn without fur, a blend material drawn
    // opaque), each naming the file and the part.
    std::vector<std::string> warnings;
    // True when a pose can differ from the rest pose: the model has animations.
    bool animated() const { return !animations.empty(); }
};

// Reads a .gltf or .glb (docs/meshes.md, docs/characters.md). Throws pelt::Error naming the file and the
// part at fault.
Model load_model(const std::filesystem::path& path);

// The nodes' own T R S (or matrix) from the file.
Pose rest_pose(const Model& model);

// The value of a sampler at `time` (seconds, inside or outside its keys: held at the first and last
// key): translation and scale in xyz, a unit quaternion (x, y, z, w) for rotation, interpolated on the
// shortest arc. Throws pelt::Error for a sampler without keys or with a values count that does not match.
glm::vec4 sample(const AnimationSampler& sampler, AnimatedProperty property, float time);

// `time` brought into the animation's range: loop wraps it into [start, end) (a time past the end starts
// the cycle again), clamp holds it at the ends. An animation of no duration keeps its start.
float wrap_time(const Animation& animation, float time, TimeWrap wrap);

// Overwrites the animated properties of `pose` with `animation` at wrap_time(animation, time, wrap).
void apply_animation(const Animation& animation, float time, TimeWrap wrap, Pose& pose);

// The animation named `name_or_index` (its name, or its index as a decimal number). Throws pelt::Error
// listing the model's animations when there is none such.
uint32_t find_animation(const Model& model, std::string_view name_or_index);

// Every node's world matrix for `pose`, in Pelt's frame (glTF +y up turned to +z up above the roots).
std::vector<glm::mat4> node_matrices(const Model& model, const Pose& pose);

// The joint palette: node_matrices(node) * inverse_bind per joint.
std::vector<glm::mat4> joint_palette(const Model& model, const Pose& pose);

// The CPU twin of the GPU skinning pass (shaders/render/skin.comp, shaders/common/skinning.h): positions
// by the weighted palette, normals by its cofactor matrix (the inverse transpose up to a positive
// factor, so no inverse is taken), tangents as directions made orthonormal to the normal, handedness
// negated where the blended matrix mirrors. The result carries no joints.
Mesh skin_cpu(const Mesh& bind, std::span<const glm::mat4> palette);

} // namespace pelt::engine
