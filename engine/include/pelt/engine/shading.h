#pragma once

// The per-fragment PRT shading function (docs/rendering.md "Shading function"), run over a list of cases
// by a compute probe (shaders/render/shading_probe.comp) or by its CPU twin; both evaluate the polyglot
// shade_prt of shaders/common/shading.h, the function the shell fragment shader calls.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "pelt/engine/lighting.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::engine {

// One lobe per SH band l = 1 .. 7 (band 0 is the scalar g0); equals shader::SHADING_MAX_LOBES.
inline constexpr uint32_t shading_max_lobes = 7;

// One fragment's inputs:
//   radiance = albedo * max(0, g0 Y_00 L_00 + sum_{l=1}^{bands-1} g*_l sum_m Y_lm(normalize(tbn s_l)) L_lm)
// per channel, L_lm the lighting's coefficients (zero past lighting.bands).
struct ShadingCase {
    std::array<glm::vec4, shading_max_lobes> lobes{}; // lobes[l-1] = (g*_l, s_l): axis in the tangent frame
    float g0 = 0.0f;                                  // band 0's coefficient
    glm::mat3 tbn{1.0f};                              // columns T, B, N in world space, orthonormal
    glm::vec3 albedo{1.0f};
    uint32_t bands = 1; // 1 .. 8: lobes[0 .. bands-2] are used
};

// The radiance of every case under one lighting. Throws pelt::Error for a case's bands outside 1..8 (naming
// the case) and for lighting whose bands are outside 1..8 or whose coefficient count is not bands^2.
std::vector<glm::vec3> shade_probe_gpu(const gpu::Context& ctx, std::span<const ShadingCase> cases,
                                       const ShLighting& lighting);
std::vector<glm::vec3> shade_probe_cpu(std::span<const ShadingCase> cases, const ShLighting& lighting);

} // namespace pelt::engine
