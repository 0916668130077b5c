#pragma once

// What `pelt render` shows when the user names nothing: the fur's reflectance and the built-in lighting.
// Each is defined here once; the shell renderer's Frame and the reference renderer's scene default to them.

#include <cstdint>

#include <glm/vec3.hpp>

#include "pelt/engine/lighting.h"
#include "pelt/engine/mesh.h"

namespace pelt::engine {

// The fur's reflectance over pi, rho / pi with rho = (0.8, 0.6, 0.4): a light brown (docs/rendering.md).
glm::vec3 default_albedo();

// The Frame::albedo a mesh is drawn with by default: default_albedo() for a mesh without base colours (the
// built-ins), white (1 / pi) for one with them (a glTF model, whose materials colour the fur).
glm::vec3 albedo_for(const Mesh& mesh);

// The built-in sun: radiance (1, 0.96, 0.9), a slightly warm white, from the unit direction of
// (-0.4, -0.6, 0.7): above and to the left of the default camera, so the fur shows its self-shadowing.
DirectionalSource default_sun();

// The built-in lighting of `pelt render`: default_sun() under the built-in sky (builtin_sky(), projected
// on the CPU), truncated to `bands`.
ShLighting default_lighting(uint32_t bands = 5);

} // namespace pelt::engine
