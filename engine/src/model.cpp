// Poses, animation sampling and the CPU twin of the skinning pass (docs/characters.md).
#include "pelt/engine/model.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "common/cxx.h"
#include "pelt/core/error.h"

namespace pelt::engine {

namespace {

// glTF's +y up to Pelt's +z up: (x, y, z) -> (x, -z, y), a rotation of +90 degrees about x (columns are the
// images of the glTF axes). Determinant +1, so windings and tangent handedness are unchanged.
const glm::mat4 kGltfToPelt(glm::vec4(1, 0, 0, 0), glm::vec4(0, 0, 1, 0), glm::vec4(0, -1, 0, 0),
                            glm::vec4(0, 0, 0, 1));

glm::quat to_quat(glm::vec4 xyzw) {
    return glm::quat(xyzw.w, xyzw.x, xyzw.y, xyzw.z);
}

glm::vec4 from_quat(glm::quat q) {
    return {q.x, q.y, q.z, q.w};
}

// Spherical linear interpolation on the shortest arc (q and -q are one rotation: b is negated when the
// two lie more than 90 degrees apart in the 4D sense), falling back to a normalised lerp where the two
// are so close that sin(theta) would lose its digits.
glm::quat slerp_shortest(glm::quat a, glm::quat b, float s) {
    float cosine = glm::dot(a, b);
    if (cosine < 0.0f) {
        b = -b;
        cosine = -cosine;
    }
    if (cosine > 0.9995f) {
        return glm::normalize(a * (1.0f - s) + b * s);
    }
    const float theta = std::acos(cosine);
    const float sine = std::sin(theta);
    return glm::normalize(a * (std::sin((1.0f - s) * theta) / sine) + b * (std::sin(s * theta) / sine));
}

glm::mat4 local_matrix(const Node& node, const Pose& pose, size_t i) {
    if (node.has_matrix) {
        return node.matrix;
    }
    // T * R * S (glTF 2.0 3.5.3).
    glm::mat4 m = glm::translate(glm::mat4(1.0f), pose.translation[i]) * glm::mat4_cast(pose.rotation[i]);
    m[0] *= pose.scale[i].x;
    m[1] *= pose.scale[i].y;
    m[2] *= pose.scale[i].z;
    return m;
}

} // namespace

Pose rest_pose(const Model& model) {
    Pose pose;
    for (const Node& node : model.nodes) {
        pose.translation.push_back(node.translation);
        pose.rotation.push_back(node.rotation);
        pose.scale.push_back(node.scale);
    }
    return pose;
}

glm::vec4 sample(const AnimationSampler& sampler, AnimatedProperty property, float time) {
    const size_t keys = sampler.times.size();
    const size_t per_key = sampler.interpolation == Interpolation::cubic_spline ? 3 : 1;
    if (keys == 0 || sampler.values.size() != keys * per_key) {
        throw Error("animation sampler: " + std::to_string(keys) + " key times and " +
                    std::to_string(sampler.values.size()) + " values; expected at least one key and " +
                    std::to_string(per_key) + " value(s) per key");
    }
    const bool rotation = property == AnimatedProperty::rotation;
    const auto value = [&](size_t k) { return sampler.values[k * per_key + (per_key == 3 ? 1 : 0)]; };
    if (!(time > sampler.times.front())) {
        return value(0);
    }
    if (!(time < sampler.times.back())) {
        return value(keys - 1);
    }
    // The key interval [t_k, t_k+1) holding time.
    const size_t k =
        size_t(std::upper_bound(sampler.times.begin(), sampler.times.end(), time) - sampler.times.begin()) -
        1;
    const float t0 = sampler.times[k];
    const float t1 = sampler.times[k + 1];
    const float dt = t1 - t0;
    const float s = (time - t0) / dt;
    switch (sampler.interpolation) {
    case Interpolation::step:
        return value(k);
    case Interpolation::linear:
        if (rotation) {
            return from_quat(slerp_shortest(to_quat(value(k)), to_quat(value(k + 1)), s));
        }
        return value(k) + (value(k + 1) - value(k)) * s;
    case Interpolation::cubic_spline: {
        // glTF 2.0 Appendix C: the Hermite spline with tangents b_k (out of key k) and a_k+1 (into k + 1),
        // both scaled by the interval length.
        const float s2 = s * s, s3 = s2 * s;
        const glm::vec4 p0 = value(k), p1 = value(k + 1);
        const glm::vec4 m0 = dt * sampler.values[k * 3 + 2];
        const glm::vec4 m1 = dt * sampler.values[(k + 1) * 3];
        const glm::vec4 v =
            (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1;
        return rotation ? from_quat(glm::normalize(to_quat(v))) : v;
    }
    }
    return value(k);
}

float wrap_time(const Animation& animation, float time, TimeWrap wrap) {
    const float length = animation.duration();
    if (wrap == TimeWrap::clamp || !(length > 0.0f)) {
        return std::clamp(time, animation.start, animation.end);
    }
    const float t = animation.start + std::fmod(time - animation.start, length);
    return t < animation.start ? t + length : t;
}

void apply_animation(const Animation& animation, float time, TimeWrap wrap, Pose& pose) {
    const float t = wrap_time(animation, time, wrap);
    for (const AnimationChannel& channel : animation.channels) {
        if (channel.sampler >= animation.samplers.size() || channel.node >= pose.translation.size()) {
            throw Error("animation '" + animation.name + "': a channel names sampler " +
                        std::to_string(channel.sampler) + " of node " + std::to_string(channel.node) +
                        ", which do not exist");
        }
        const glm::vec4 v = sample(animation.samplers[channel.sampler], channel.property, t);
        switch (channel.property) {
        case AnimatedProperty::translation:
            pose.translation[channel.node] = glm::vec3(v);
            break;
        case AnimatedProperty::rotation:
            pose.rotation[channel.node] = to_quat(v);
            break;
        case AnimatedProperty::scale:
            pose.scale[channel.node] = glm::vec3(v);
            break;
        }
    }
}

uint32_t find_animation(const Model& model, std::string_view name_or_index) {
    for (size_t i = 0; i < model.animations.size(); ++i) {
        if (model.animations[i].name == name_or_index) {
            return uint32_t(i);
        }
    }
    uint32_t index = 0;
    const char* end = name_or_index.data() + name_or_index.size();
    const auto [ptr, ec] = std::from_chars(name_or_index.data(), end, index);
    if (ec == std::errc() && ptr == end && !name_or_index.empty() && index < model.animations.size()) {
        return index;
    }
    std::string list;
    for (size_t i = 0; i < model.animations.size(); ++i) {
        list += (i ? ", " : "") + std::to_string(i) + " '" + model.animations[i].name + "'";
    }
    throw Error("no animation '" + std::string(name_or_index) + "'; expected a name or an index of: " +
                (list.empty() ? std::string("(the model has no animations)") : list));
}

std::vector<glm::mat4> node_matrices(const Model& model, const Pose& pose) {
    const size_t n = model.nodes.size();
    if (pose.translation.size() != n || pose.rotation.size() != n || pose.scale.size() != n) {
        throw Error("node_matrices: the pose has " + std::to_string(pose.translation.size()) +
                    " nodes; the model " + std::to_string(n));
    }
    std::vector<glm::mat4> world(n);
    for (size_t i = 0; i < n; ++i) {
        const int32_t parent = model.nodes[i].parent;
        // Parents come first (Model::nodes), so one pass in order suffices and no recursion is needed.
        if (parent >= int32_t(i)) {
            throw Error("node_matrices: node " + std::to_string(i) + " comes before its parent " +
                        std::to_string(parent));
        }
        world[i] = (parent < 0 ? kGltfToPelt : world[size_t(parent)]) * local_matrix(model.nodes[i], pose, i);
    }
    return world;
}

std::vector<glm::mat4> joint_palette(const Model& model, const Pose& pose) {
    const std::vector<glm::mat4> world = node_matrices(model, pose);
    std::vector<glm::mat4> palette;
    palette.reserve(model.joints.size());
    for (const Joint& joint : model.joints) {
        palette.push_back(world.at(joint.node) * joint.inverse_bind);
    }
    return palette;
}

Mesh skin_cpu(const Mesh& bind, std::span<const glm::mat4> palette) {
    const size_t n = bind.positions.size();
    if (bind.joints.size() != n || bind.weights.size() != n || bind.normals.size() != n ||
        bind.tangents.size() != n) {
        throw Error("skin_cpu: the mesh needs one normal, tangent, joint set and weight set per vertex");
    }
    Mesh out = bind;
    out.joints.clear();
    out.weights.clear();
    for (size_t i = 0; i < n; ++i) {
        // The same sum, in the same order, as skin.comp.
        glm::mat4 m(0.0f);
        for (uint32_t k = 0; k < kMaxInfluences; ++k) {
            const uint32_t j = bind.joints[i][k];
            if (j >= palette.size()) {
                throw Error("skin_cpu: vertex " + std::to_string(i) + " names joint " + std::to_string(j) +
                            " of a palette of " + std::to_string(palette.size()));
            }
            m += bind.weights[i][k] * palette[j];
        }
        const shader::SkinVertex v{glm::vec4(bind.positions[i], 1.0f), glm::vec4(bind.normals[i], 0.0f),
                                   bind.tangents[i]};
        const shader::SkinVertex o = shader::skin_vertex(v, m);
        out.positions[i] = glm::vec3(o.position);
        out.normals[i] = glm::vec3(o.normal);
        out.tangents[i] = o.tangent;
    }
    return out;
}

} // namespace pelt::engine
