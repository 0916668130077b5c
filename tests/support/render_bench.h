#pragma once

// The frame the renderer tests draw a mesh with (tests/gpu/shell_renderer_test.cpp, fur_asset_test.cpp,
// tests/stress/gltf_frames_test.cpp): the orbit camera on the mesh's bounds, the default lighting, and
// fur of the given length, tiling and shell count.

#include <cstdint>

#include <glm/vec2.hpp>

#include "pelt/engine/camera.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/scene_defaults.h"
#include "pelt/engine/shell_renderer.h"

namespace pelt::test {

inline engine::Frame orbit_frame(const engine::MeshGpu& mesh, uint32_t width, uint32_t height, uint32_t bands,
                                 float fur_length, glm::vec2 tiling, uint32_t shells = 8) {
    engine::Frame frame;
    frame.view_projection =
        engine::orbit_view_projection(mesh.bounds_min(), mesh.bounds_max(), float(width) / float(height));
    frame.lighting = engine::default_lighting(bands);
    frame.shells = shells;
    frame.fur_length = fur_length;
    frame.tiling = tiling;
    return frame;
}

} // namespace pelt::test
