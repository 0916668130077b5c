// C++ view of the polyglot shader headers: the same GLSL math, compiled for the CPU twins and the tests
// inside namespace pelt::shader with GLM standing in for GLSL's types and built-ins.
#pragma once

#include <glm/glm.hpp>

#include <cstddef>

namespace pelt::shader {

using glm::ivec3;
using glm::mat3;
using glm::uvec3;
using glm::uvec4;
using glm::vec2;
using glm::vec3;
using glm::vec4;
using uint = glm::uint;
using namespace glm;

#include "common/bake_interface.h"
#include "common/env_project.h"
#include "common/fin_interface.h"
#include "common/octahedral.h"
#include "common/reference_interface.h"
#include "common/sh.h"
#include "common/shading.h"
#include "common/shading_interface.h"
#include "common/shell_interface.h"
#include "common/skinning.h"
#include "common/tint.h"
#include "common/transfer.h"
#include "common/voxelize.h"
#include "common/zh.h"

// std430 layouts as the shaders see them.
static_assert(sizeof(Hair) == 32 && offsetof(Hair, curl) == 8 && offsetof(Hair, base_radius) == 16 &&
              offsetof(Hair, value) == 24 && offsetof(Hair, hue) == 28);
static_assert(sizeof(VoxelizeParams) == 48 && offsetof(VoxelizeParams, tile) == 16 &&
              offsetof(VoxelizeParams, root_value) == 36 && offsetof(VoxelizeParams, tip_value) == 40);
static_assert(sizeof(TransferParams) == 64 && offsetof(TransferParams, weight) == 48);
static_assert(sizeof(ReferenceLightParams) == 128 && offsetof(ReferenceLightParams, size_x) == 80 &&
              offsetof(ReferenceLightParams, pad1) == 124);
static_assert(sizeof(ReferenceLightPush) == 16);
static_assert(sizeof(Crossing) == 8 && offsetof(Crossing, path) == 4);
static_assert(sizeof(CrossingRange) == 16);
static_assert(sizeof(ZhFitParams) == 32 && offsetof(ZhFitParams, candidate_step) == 16);
static_assert(sizeof(ShadingProbeCase) == 192 && offsetof(ShadingProbeCase, tangent) == 112 &&
              offsetof(ShadingProbeCase, albedo) == 160 && offsetof(ShadingProbeCase, g0) == 176 &&
              offsetof(ShadingProbeCase, bands) == 180);
static_assert(sizeof(ShadingProbeParams) == 16);
static_assert(sizeof(SkinVertex) == 48 && offsetof(SkinVertex, tangent) == 32);
static_assert(sizeof(SkinInfluence) == 48 && offsetof(SkinInfluence, weights1) == 32);
static_assert(sizeof(SkinParams) == 16);

} // namespace pelt::shader
