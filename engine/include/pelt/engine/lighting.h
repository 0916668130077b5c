#pragma once

// The renderer's lighting as spherical harmonics (docs/lighting.md): directional lights, a constant
// ambient, and equirectangular environment maps projected on the GPU (shaders/render/env_project.comp)
// or by its CPU twin. SH convention: docs/conventions.md "Real spherical harmonics" (Condon-Shortley
// phase, index i = l*l + l + m), the same basis as the bake (shaders/common/sh.h).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "pelt/core/enum_names.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::engine {

// Incident radiance L(w) = sum_i coefficients[i] * Y_i(w), one RGB triple per coefficient,
// bands * bands of them, index i = l*l + l + m. Bands are 1 .. 8.
struct ShLighting {
    uint32_t bands = 0;
    std::vector<glm::vec3> coefficients;
};

// An equirectangular (latitude-longitude) map, width = 2 * height, pixels row-major with row 0 at the top.
// Orientation (docs/lighting.md "Orientation"): +z is up; the centre of pixel (x, y) looks along
//   theta = pi (y + 0.5) / height   (polar angle from +z: row 0 is the zenith),
//   phi   = 2 pi (x + 0.5) / width  (azimuth from +x towards +y),
//   w     = (sin theta cos phi, sin theta sin phi, cos theta).
struct EnvironmentMap {
    uint32_t width = 0;
    uint32_t height = 0;
    std::vector<glm::vec3> pixels; // linear RGB radiance
    std::string name;              // for errors: load_environment's file; empty for a map made in code
};

// The largest environment map load_environment reads (docs/reliability.md "Limits and checks"): 16K x 8K,
// the largest equirectangular HDRIs published. Its pixels take 1.5 GiB as float RGB (2 GiB padded for the
// GPU projection, which is near every device's maxStorageBufferRange), and SH of at most 8 bands need
// nowhere near that resolution. Checked against the file's header, before any pixel is allocated.
inline constexpr uint32_t max_environment_width = 16384;
inline constexpr uint32_t max_environment_height = max_environment_width / 2;

// The clamped-cosine lobe max(0, n.w) truncated to `bands` bands, evaluated on its own axis:
//   CosWtInt(L) = sum_{l<L} A_l Y_l0(+z) = sum_{l<L} (2l+1)/2 * integral_0^1 x P_l(x) dx
// (A_l: the lobe's zonal coefficients, docs/conventions.md "Real spherical harmonics"). 1/4, 3/4, 17/16,
// 17/16, 31/32 (0.96875), 31/32, 261/256, 261/256 for L = 1..8. DirectXMath's XMSHEvalDirectionalLight
// divides by the same sum (it starts at order 2).
double cos_weight_integral(uint32_t bands);

// How a directional light's delta is projected (docs/lighting.md "Directional light").
enum class LightNormalization {
    // c_lm = pi E Y_lm(d): the exact projection of a delta of integral pi E (the irradiance a surface
    // facing it receives; a white Lambertian surface facing it reflects E). Any transfer T then sees
    // pi E T~(d), its own truncation at d, without a bias: what PRT of fur (whose transfer is no clamped
    // cosine) wants, and what the reference renderer's sun is (docs/accuracy.md).
    exact,
    // c_lm = E Y_lm(d) pi / CosWtInt(L), DirectXMath's XMSHEvalDirectionalLight: a surface facing the light,
    // shaded with the clamped-cosine transfer truncated to the same L bands, receives exactly pi E. For any
    // other transfer the light is 1 / CosWtInt(L) too bright (+3.2% at 5 bands, 4x at 1 band).
    clamped_cosine,
};

// A directional light of radiance E arriving from `direction` (towards the light, any length > 0): a delta
// in direction whose integral is pi * E, the irradiance a surface facing it receives, so that a white
// Lambertian surface facing it reflects radiance E (docs/lighting.md "Directional light"; the SH
// projection adds the factor 1 / CosWtInt(L) for its truncation, the reference has none).
struct DirectionalSource {
    glm::vec3 direction{0.0f, 0.0f, 1.0f};
    glm::vec3 radiance{1.0f};
};

// A directional light of radiance E arriving from `direction` (towards the light; normalised here,
// must be finite and non-zero), projected to `bands` bands with `normalization`.
ShLighting directional_light(glm::vec3 direction, glm::vec3 radiance, uint32_t bands,
                             LightNormalization normalization = LightNormalization::exact);

// The directional light that best stands for `lighting` (docs/lighting.md "Dominant light"; what the fibres'
// highlight reflects of an environment, docs/rendering.md "Highlights"): its direction is the gradient of
// band 1 of the lighting's luminance (Rec. 709 weights), the direction band 1 is brightest along; its
// radiance E the least-squares fit of the light's exact projection pi E Y_lm(d) to bands 0 .. 2 of the
// lighting (fewer when it has fewer), per channel:
//   E = sum_{l < B} sum_m L_lm Y_lm(d) / (pi sum_{l < B} sum_m Y_lm(d)^2) = 4 sum_{l < B} sum_m L_lm Y_lm(d)
//   / B^2,
// B = min(bands, 3), since sum_m Y_lm(d)^2 = (2l + 1) / (4 pi). A channel the fit gives a negative radiance
// gets 0. None (nullopt) when band 1 has no direction (a single band, a constant ambient) or every
// channel's fit is <= 0.
std::optional<DirectionalSource> dominant_light(const ShLighting& lighting);

// Radiance constant over the sphere: only the DC term, radiance * sqrt(4 pi).
ShLighting constant_ambient(glm::vec3 radiance, uint32_t bands);

// into += other, coefficient by coefficient (the lighting of both light sources). Throws pelt::Error when
// their band counts differ.
void accumulate(ShLighting& into, const ShLighting& other);

// `lighting` less each of `lights` as directional_light projects it (LightNormalization::exact) in the
// lighting's bands: the rest of the light once those are shaded apart (engine::Frame::direct_lights, the
// highlight's lights). The lights' directions must be finite and non-zero, as directional_light's.
ShLighting without_lights(const ShLighting& lighting, std::span<const DirectionalSource> lights);

// The built-in sky of `pelt render` (docs/lighting.md "Built-in sky"), an equirectangular map of
// width x width / 2 pixels (width even, >= 4): radiance mix(horizon, zenith, z) above the horizon, and below
// it mix(horizon, ground, min(1, -4 z)) for the direction's z, with horizon (0.06, 0.065, 0.07), zenith
// (0.035, 0.05, 0.09) and ground (0.025, 0.02, 0.015): a dim blue sky over a dark brown ground, smooth
// everywhere so its SH rings little.
EnvironmentMap builtin_sky(uint32_t width = 256);

// Reads an equirectangular .hdr or .exr (first three channels as RGB float). Throws pelt::Error naming
// the file when it cannot be read, is not 2:1, is larger than max_environment_width x
// max_environment_height, is a Radiance file shorter than its header's rows need (at least 4 bytes a
// row), has fewer than 3 channels or holds a NaN/Inf pixel (named by its x, y; nothing is clamped).
EnvironmentMap load_environment(const std::filesystem::path& path);

// c_lm = sum_pixels L(w_p) Y_lm(w_p) dOmega_p, with the exact solid angle of each pixel,
// dOmega = (2 pi / W) (cos theta_top - cos theta_bottom). The GPU stage writes one partial sum per
// (row, segment of 128 pixels); both backends compute the same partials with shaders/common/env_project.h
// and add them up on the host in the same order (in double). Throws pelt::Error naming the map (its
// `name`) when a coefficient is not finite as a float: finite radiance can still overflow the projection
// (3.4e38 everywhere, or RGBE exponent 255), and such lighting would render as NaN.
ShLighting project_environment_gpu(const gpu::Context& ctx, const EnvironmentMap& map, uint32_t bands);
ShLighting project_environment_cpu(const EnvironmentMap& map, uint32_t bands);

// The lighting turned by `rotation` (orthonormal with determinant +1, to 1e-4; otherwise pelt::Error):
// L'(w) = L(rotation^T w), so light that arrived from d arrives from rotation * d. Exact for band-limited
// lighting: c'_i = integral L(R^T w) Y_i(w) dw by a product quadrature (Gauss-Legendre in z with `bands`
// nodes, 2 * bands uniform azimuths), exact for the degree <= 2 (bands - 1) integrand
// (docs/lighting.md "Rotation"). Rebuild it when the rotation changes, not per fragment.
ShLighting rotate_lighting(const ShLighting& lighting, const glm::mat3& rotation);

// De-ringing windows, scaling band l by w_l (never applied unless asked; docs/lighting.md "Windows"):
//   hann:    w_l = (1 + cos(pi l / width)) / 2  for l < width, else 0
//   lanczos: w_l = sinc(pi l / width) = sin(pi l / width) / (pi l / width), w_0 = 1, 0 for l >= width
// with width = bands (the default, width <= 0) or the given width.
enum class Window { none, hann, lanczos };
// Their names in the `--window` options.
inline constexpr EnumNames<Window, 3> window_names{
    {{Window::none, "none"}, {Window::hann, "hann"}, {Window::lanczos, "lanczos"}}};
ShLighting apply_window(const ShLighting& lighting, Window window, float width = 0.0f);
// The factors w_0 .. w_{bands-1} of apply_window.
std::vector<float> window_factors(Window window, uint32_t bands, float width = 0.0f);

} // namespace pelt::engine
