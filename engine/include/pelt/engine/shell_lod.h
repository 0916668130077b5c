#pragma once

// The shell LOD (docs/rendering.md "Shell LOD"): how many shells the fur needs for its size on screen.

#include <cstdint>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <vulkan/vulkan.h>

namespace pelt::engine {

// Shell LOD (docs/rendering.md "Shell LOD"): the largest length in pixels that the fur (fur_length along
// the normal, object space) can have on screen for a mesh with object-space bounds [bounds_min,
// bounds_max] under `model`, seen through `view_projection` in a viewport of `extent`: in object space
// (view_projection * model), the fur length laid perpendicular to the view at the point nearest the camera
// of the bounding sphere grown by the fur. Infinite when the camera is inside that sphere. Throws pelt::Error
// for a singular view-projection (camera_eye) or a zero extent.
float projected_fur_pixels(const glm::mat4& view_projection, const glm::mat4& model, glm::vec3 bounds_min,
                           glm::vec3 bounds_max, float fur_length, VkExtent2D extent);

// The shell LOD's defaults: one shell per pixel of the fur's on-screen length keeps neighbouring shells at
// most a pixel apart; at least 4 shells, because each slab is lit with one level's lobes and too few
// thick slabs brighten the fur (measured by `pelt-bench --case render-lod`, docs/rendering.md "Shell LOD").
constexpr float kLodPixelsPerShell = 1.0f;
constexpr uint32_t kLodMinShells = 4;

// The shell count for fur `projected_pixels` long on screen: ceil(projected_pixels / pixels_per_shell),
// at least min(min_shells, max_shells) and at most max_shells (max_shells for an infinite or NaN length).
// With the medium opacity (ShellOpacity::medium) fewer shells keep the fur's opacity: each stands for a
// thicker slab and sums the density of the levels it spans. Throws pelt::Error for pixels_per_shell <= 0
// or not finite.
uint32_t lod_shells(float projected_pixels, uint32_t max_shells, float pixels_per_shell = kLodPixelsPerShell,
                    uint32_t min_shells = kLodMinShells);

} // namespace pelt::engine
