// Fuzz target: glTF models as `pelt render --mesh` and the viewer read and pose them: load_model (tinygltf,
// then Pelt's accessors, compression, nodes, skins, materials, textures and animations), the rest pose and
// every animation at its start, middle and end through the joint palette and the CPU skinning, and the
// mesh's bounds, uv scale and open boundary (open_edges: its walls and every vertex's two in range). The
// input is the file: a .glb when it starts with "glTF", else a .gltf.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_input.h"
#include "pelt/core/error.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/model.h"

namespace {

void pose_and_skin(const pelt::engine::Model& model) {
    pelt::engine::Pose pose = pelt::engine::rest_pose(model);
    const pelt::engine::Mesh rest =
        pelt::engine::skin_cpu(model.mesh, pelt::engine::joint_palette(model, pose));
    pelt::fuzz::require(rest.positions.size() == model.mesh.positions.size(), "skinning keeps every vertex");
    (void)pelt::engine::mesh_bounds(rest);
    (void)pelt::engine::uv_scale(rest);
    const pelt::engine::OpenEdges open = pelt::engine::open_edges(rest);
    pelt::fuzz::require(open.walls.empty() ? open.nearest.empty() && open.distance.empty()
                                           : open.nearest.size() == rest.positions.size() &&
                                                 open.distance.size() == rest.positions.size(),
                        "a vertex's walls for every vertex of an open mesh");
    for (const auto& wall : open.walls) {
        pelt::fuzz::require(wall[0] < rest.positions.size() && wall[1] < rest.positions.size(),
                            "a wall's ends are vertices");
    }
    for (const auto& two : open.nearest) {
        for (const uint32_t w : two) {
            pelt::fuzz::require(w == pelt::engine::kNoWall || w < open.walls.size(),
                                "a vertex's walls exist");
        }
    }
    for (const pelt::engine::Animation& animation : model.animations) {
        for (const float time : {animation.start, 0.5f * (animation.start + animation.end), animation.end}) {
            pelt::engine::apply_animation(animation, time, pelt::engine::TimeWrap::loop, pose);
            (void)pelt::engine::skin_cpu(model.mesh, pelt::engine::joint_palette(model, pose));
        }
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
    const std::filesystem::path path =
        pelt::fuzz::input_file(binary ? "model.glb" : "model.gltf", data, size);
    try {
        pose_and_skin(pelt::engine::load_model(path));
    } catch (const pelt::Error&) {
    }
    return 0;
}
