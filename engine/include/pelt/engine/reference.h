#pragma once

// The ground truth the shell renderer is measured against (docs/accuracy.md "Reference renderer"): the
// same scene rendered on the CPU with none of PRT's approximations. Each view ray is marched through the
// fur volume in shell space (height above the skin along the normal, UV tiled); the light arriving at each
// sample is the integral of the unprojected sources (directional lights and an environment map) times the
// transmittance along the exact straight light ray through the same medium, T = exp(-r sum rho l)
// (docs/bake.md "Stage 2"), with no SH truncation, no lobe fit and no shell slicing; the samples are
// composited front to back with the medium's opacity over the opaque skin. The albedo is tinted per hair by
// the bake's tint where it has one (fur_tint, as the shells apply it). Slow by design (seconds for a
// thumbnail, minutes for a full image), multi-threaded.
//
// Only the built-in meshes (make_plane, make_sphere, make_torus) are supported: their shell space has a
// closed form, world point p(u, v, h) = S(u, v) + h * fur_length * N(u, v).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "pelt/bake/bake_result.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/scene_defaults.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::engine {

// A built-in mesh as a closed-form surface, with make_builtin's dimensions by default.
struct ReferenceSurface {
    enum class Kind { plane, sphere, torus };
    Kind kind = Kind::plane;
    float size = 2.0f;         // plane: side length (make_plane)
    float radius = 1.0f;       // sphere (make_sphere)
    float major_radius = 1.0f; // torus (make_torus)
    float minor_radius = 0.4f;
};

// "plane", "sphere" or "torus" with make_builtin's dimensions. Anything else (a glTF file) throws
// pelt::Error: a general mesh has no closed-form map from a world point to shell space.
ReferenceSurface reference_surface(std::string_view mesh_name);

// The lighting as its unprojected sources.
struct ReferenceLighting {
    std::vector<DirectionalSource> lights;
    std::optional<EnvironmentMap> environment; // equirectangular, docs/lighting.md "Orientation"
    // Radiance from direction w is the map's at rotation^T w (rotate_lighting's convention: light that
    // arrived from d arrives from rotation * d). Orthonormal with determinant +1.
    glm::mat3 environment_rotation{1.0f};
};

// The sources of default_lighting() (pelt/engine/scene_defaults.h): default_sun() under builtin_sky().
ReferenceLighting default_reference_lighting();

// The lights the fibres' highlight reflects under these sources (Highlight::lights, docs/rendering.md
// "Highlights"): the directional lights, then with an environment its dominant_light (lighting.h) of the
// map projected to `bands` (on `ctx`'s device when given, else on the CPU) and turned by the rotation.
// Throws pelt::Error when they are more than highlight_max_lights (4).
std::vector<DirectionalSource> highlight_lights(const ReferenceLighting& sources, uint32_t bands,
                                                const gpu::Context* ctx = nullptr);

// How the medium's density is read at a volume point (docs/accuracy.md "Reference renderer").
enum class DensityFilter {
    bilinear, // as the shells sample it: bilinear in x, y (wrapping), the level containing z (the default)
    nearest,  // the voxel containing the point: the medium of the bake's transfer traversal
};

struct ReferenceScene {
    ReferenceSurface surface;
    glm::mat4 view_projection{1.0f};     // world -> Vulkan clip space (y down, depth 0..1), as Frame's
    float fur_length = 0.1f;             // Frame::fur_length (the model matrix is the identity)
    glm::vec2 tiling{1.0f};              // Frame::tiling
    glm::vec3 albedo = default_albedo(); // Frame::albedo, tinted per voxel by the bake's tint if it has one
    ReferenceLighting lighting;
    glm::vec4 background{0.02f, 0.02f, 0.025f, 1.0f}; // opaque, as `pelt render`'s
    // The fibres' highlight (Highlight's strength and exponent, shaders/common/highlight.h): each fur sample
    // adds strength / pi * integral L(w) T(w) S(t, w, v) dw over the same sources as its diffuse light, t the
    // bake's hair direction there (sampled as the tint) taken to world space by the exact shell map. 0: off.
    float highlight_strength = 0.0f;
    float highlight_exponent = 48.0f;
};

struct ReferenceOptions {
    uint32_t directions = 1024;    // Fibonacci directions over the sphere for the environment
    float step = 0.25f;            // a view chord moves at most this many voxels along each volume axis
    float max_optical_step = 0.1f; // and a view chord's optical depth r * integral rho dl is at most this
    // A light ray's chord on the curved meshes moves at most this many voxels along each volume axis (the
    // plane's light rays are one exact chord): a light chord carries no emission, its only error is the
    // sagitta of the curved volume path (docs/accuracy.md "Light chords").
    float light_step = 1.0f;
    float min_transmittance = 1e-6f; // a light ray below this is counted as blocked; a view ray ends there
    DensityFilter density = DensityFilter::bilinear;
    // 0: the reference. n > 0: a diagnostic that composites n shells the way the shell renderer does (shell i
    // at height (i + 1) / n, level shell_level(i, n, Z), alpha = clamp(density, 0, 1), the skin lit as level
    // 0's voxel centre) but lights each with the exact incident light at its level's voxel-centre height
    // instead of the SH lobes: it separates PRT's slicing from its SH approximation (docs/accuracy.md).
    // Plane and sphere only.
    uint32_t shells = 0;
    // The diagnostic's shell opacity (the shell renderer's ShellOpacity): the coverage alpha = clamp(density,
    // 0, 1), or the medium's, 1 - exp(-r density l) with l the view ray's volume path through the shell's
    // 1/n of the fur (measured from the exact local geometry, not shell_medium_opacity's mean anisotropy).
    enum class ShellOpacity { coverage, medium };
    ShellOpacity shell_opacity = ShellOpacity::coverage;
    // With the medium opacity, each shell's density and light taken where the view ray's light through its
    // slab comes from (shell_emission_centre of the path's optical depth at the shell point, along the path
    // at the local rate the ray descends there, capped as the shells cap it), as the shell renderer reads
    // them with Frame::parallax; false (its default too): at the shell point.
    bool shell_parallax = false;
    // With the medium opacity, l is the view ray's exact volume path through the shell's slab (from the
    // shell down to the one below, or, where the ray passes above that one, across the slab and back out
    // through the shell: the climb out; a crossing of the slab on the far side, behind the deeper slabs, is
    // not counted, as the shells do not), instead of the local rate at the shell point times the slab's
    // thickness: the path that shell_curved_path_ratio approximates (docs/accuracy.md "The slab march").
    bool shell_slab_path = false;
    // With the medium opacity, each slab's optical depth is the view ray's exact integral r * integral rho dl
    // through the slab (the reference's own, over the path above), instead of the density at the shell point
    // times the path: the slab's opacity exact, only its light (one point per slab) and its place in the
    // compositing left of the slicing (docs/accuracy.md "The slab march").
    bool shell_slab_depth = false;
    // With the medium opacity, each slab's opacity and light as the shell renderer's slab march takes them
    // (shell.frag's SLAB_MARCH, docs/rendering.md "Slab march"), on the exact geometry: the path from the
    // local rates at the shell point (shell_bent_path of the shell's exact curvature, the flat 1 / cos(theta)
    // where it has none, capped at SHELL_MAX_PATH_RATIO), its image a straight line in the shell's level at
    // the volume point's local rate, shell_slab_taps bilinear taps at the midpoints of its equal pieces
    // composited front to back, and the light where the taps' emission is centred. Against the exact slabs
    // (shell_slab_depth with shell_parallax) it measures the march's own approximations; PRT against it,
    // what the shells' drawing adds (facets, screen derivatives, interpolated frames, storage, fins).
    // Excludes shell_slab_path, shell_slab_depth and shell_parallax (docs/accuracy.md "The slab march").
    bool shell_slab_march = false;
    // Where the diagnostic takes each shell's exact light, to measure the parts of PRT's SH lighting one by
    // one (docs/accuracy.md "The SH lighting's parts"):
    //   shell:         the shell point, raised to its level's voxel-centre height (the default);
    //   voxel_centres: bilinear between the four voxel centres of its level around it, the weights of a
    //                  texture fetch with texel centres at (i + 1/2) cells, as PRT reads its transfer.
    enum class ShellLightPoint { shell, voxel_centres };
    ShellLightPoint shell_light_point = ShellLightPoint::shell;
    // The diagnostic's skin lit at the skin itself (as the reference lights it) instead of at level 0's voxel
    // centre (as PRT's skin reads level 0's transfer).
    bool skin_own_light = false;
    // Whether the mesh's other parts shade a light ray (true, the ground truth): on the torus a ray that
    // leaves the fur is followed across the hole, and the far side's skin blocks it, its fur attenuates it.
    // false: a light ray ends where it first leaves the fur around its start, the most that a transfer baked
    // from the fur's own neighbourhood can know (docs/accuracy.md "The mesh's own shadow"). The CPU's light
    // only (ReferenceLightGpu refuses false). The plane and the sphere read the same either way.
    bool mesh_shadows = true;
    // The medium every light ray crosses (the reference's and the diagnostic's). The flat ones are the bake's
    // medium, a tiled slab of the volume between z = 0 (the skin) and its height, with the surface's
    // curvature taken away: from p's volume point q, the straight volume-space ray q + t d, with
    //   flat:             d = J w, J = d(volume point) / d(world point) at p (the local metric), or
    //   flat_orthonormal: d = (w . T, w . B, w . N) in p's orthonormalised surface frame (T along u, B
    //                     along v, N the normal), as PRT rotates the lighting into the tangent frame and
    //                     reads the bake's transfer there, whatever the metric.
    // On the plane `flat` is the curved medium itself. Two more are no medium but the bake's own SH transfer
    // of the voxel holding the point (the diagnostic's light at voxel centres), T~(w) = sum_lm T_lm Y_lm(w'),
    // w' = J w / |J w| in `flat`'s local metric, integrated against the unprojected sources: PRT's SH
    // product (exactly, for the environment: the integral of T~ L is sum T_lm L_lm) with the exact
    // geometry and none of the lobe fit, storage or interpolation;
    //   baked_sh:         the directional lights too (pi E T~(w), LightNormalization::exact's);
    //   baked_sh_horizon: a directional light as pi E max(0, T~(w)) above the tangent plane and 0 below it,
    //                     where the flat bake's opaque skin makes T exactly 0 and T~ only rings;
    //   baked_lobes:      baked_sh with the bake's ZH lobes in place of its SH (g*_0 Y_00 + sum_l g*_l
    //                     sum_m Y_lm(axis_l) Y_lm(w')): what PRT's textures hold, before their storage;
    //   baked_lobes_map:  baked_lobes for the environment, and for a directional light the bake's
    //                     direct-light map of the voxel (bilinear between its directions, 0 below the
    //                     level's horizon): what PRT reads for the sun (docs/rendering.md "Direct-light
    //                     map"), before the blend between voxels. Needs a bake with a map.
    // The CPU's light only (ReferenceLightGpu refuses all but curved); undefined where the surface frame is
    // singular (the sphere's poles), which throws.
    enum class LightMedium {
        curved,
        flat,
        flat_orthonormal,
        baked_sh,
        baked_sh_horizon,
        baked_lobes,
        baked_lobes_map
    };
    LightMedium light_medium = LightMedium::curved;
    // Which pixels render() lights (docs/accuracy.md "Sampled references"): empty, every pixel; otherwise one
    // entry per pixel of the image (row-major, top row first), nonzero for a pixel to light. Every pixel's
    // view ray is still marched (what it covers and whether it ends on the skin, the background where it
    // covers nothing: a small share of the cost), but the light, nearly all of it, is integrated only at
    // the samples of the pixels named. A covered pixel not named is left (0, 0, 0, 0) and out of
    // compare_with_reference's figures; ReferenceImage::traced records the mask.
    std::vector<uint8_t> traced;
    // Called with the fraction of rows done, from the thread that called render(), after each batch.
    std::function<void(double)> progress;
};

// Linear premultiplied RGBA per pixel, row-major, top row first (alpha 1: the background is opaque),
// which pixels' rays met the fur region or the skin, and which ended on the skin (empty when unknown: an
// image made elsewhere).
struct ReferenceImage {
    uint32_t width = 0;
    uint32_t height = 0;
    std::vector<glm::vec4> rgba;
    std::vector<uint8_t> covered;
    std::vector<uint8_t> skin;
    // ReferenceOptions::traced of the render: empty when every pixel was lit. A pixel's value is known where
    // it was lit or covers nothing (the background); reference_pixel_known.
    std::vector<uint8_t> traced;
};

// Whether pixel p's value in `reference` is the reference's: lit (ReferenceImage::traced) or the background.
inline bool reference_pixel_known(const ReferenceImage& reference, size_t p) {
    return reference.traced.empty() || reference.traced[p] != 0 || reference.covered[p] == 0;
}

// The silhouette band of a reference image (docs/accuracy.md "Three meshes"): the covered pixels within
// `radius` pixels (Chebyshev distance) of the skin's silhouette, i.e. of a pair of horizontally or
// vertically adjacent pixels of which exactly one ended on the skin. Empty when the image has no skin mask.
std::vector<uint8_t> silhouette_band(const ReferenceImage& reference, uint32_t radius);
// The band's radius in compare_with_reference.
inline constexpr uint32_t silhouette_radius = 3;

// Where a world point sits in shell space: (u, v) on the skin below it and the height h above the skin
// in units of fur_length (0 at the skin, 1 at the fur's outer boundary). in_domain is false off the
// plane's square (closed meshes: always true).
struct ShellPoint {
    double u = 0.0;
    double v = 0.0;
    double h = 0.0;
    bool in_domain = true;
};

// What one view ray returns: linear radiance (the background included where the ray reaches it), whether
// it met the fur region or the skin, and whether it ended on the skin.
struct RaySample {
    glm::dvec3 radiance{0.0};
    double transmittance = 1.0; // of the fur along the ray (0 when it ended on the skin)
    bool covered = false;
    bool hit_skin = false;
};

// A point of a view ray whose incident light its pixel needs, and what that light adds to the pixel:
// radiance += weight * incident(position, on_skin) + highlight * the highlight's integral there (fibre:
// the unit hair tangent in world space, view: the unit direction towards the viewer; highlight 0 for the
// skin and without a highlight). A ray's samples come in the order it composites them.
struct EmissionSample {
    glm::dvec3 position{0.0};
    glm::dvec3 weight{0.0};
    bool on_skin = false;
    double highlight = 0.0;
    glm::dvec3 fibre{0.0};
    glm::dvec3 view{0.0};
};

// ReferenceRenderer::incident for many points at once: the renderer's own (on the CPU, in parallel), or
// the GPU's light pass (ReferenceLightGpu, pelt/engine/reference_gpu.h). Throws pelt::Error when it
// cannot integrate a point.
class IncidentLight {
public:
    virtual ~IncidentLight() = default;
    // incident[i] = the light arriving at samples[i].position (on the skin when samples[i].on_skin).
    virtual void evaluate(std::span<const EmissionSample> samples, std::span<glm::dvec3> incident) const = 0;
    // The same, and highlight[i] = (1 / pi) integral L(w) T(w) S(fibre, w, view) dw at samples with a
    // highlight weight (0 elsewhere). This default refuses samples with one (pelt::Error): an
    // implementation that integrates the highlight overrides it.
    virtual void evaluate(std::span<const EmissionSample> samples, std::span<glm::dvec3> incident,
                          std::span<glm::dvec3> highlight) const;
};

// The renderer's medium and sources as a second implementation of the light integral needs them (the
// GPU's, engine/src/reference_gpu.cpp). `density` points into the renderer, which must outlive it.
struct ReferenceMedium {
    ReferenceSurface surface;
    double fur_length = 0.0;
    glm::dvec2 tiling{1.0};
    uint32_t size[3] = {0, 0, 0};
    glm::dvec3 cell{0.0}; // the volume's cell size
    double height = 0.0;  // volume.height
    double extinction = 0.0;
    bool below_open = false;
    bool empty = false;      // every density 0
    int top_empty_level = 0; // the levels from this one up hold no density
    DensityFilter density_filter = DensityFilter::bilinear;
    ReferenceOptions::LightMedium light_medium = ReferenceOptions::LightMedium::curved;
    bool mesh_shadows = true;   // ReferenceOptions::mesh_shadows
    double step = 0.25;         // ReferenceOptions::light_step
    double depth_limit = 0.0;   // optical-depth cut -ln(min_transmittance) / extinction; inf for none
    double nominal_chord = 0.0; // a light march's first chord (world)
    double min_chord = 0.0;     // its shortest (world)
    double bound_radius = 0.0;  // of the fur's bounding sphere about the origin
    std::span<const float> density;
    // Directional lights first (power pi E), then the environment's directions (radiance 4 pi / N).
    std::vector<glm::dvec3> source_directions;
    std::vector<glm::dvec3> source_power;
};

class ReferenceRenderer {
public:
    // Throws pelt::Error naming the field for a malformed bake (arrays not matching its config), a
    // non-positive or non-finite fur length, tiling or option, or a bad environment map or rotation.
    ReferenceRenderer(const ReferenceScene& scene, const bake::BakeResult& bake,
                      const ReferenceOptions& options = {});

    // The closed-form shell space of the surface and its inverse.
    ShellPoint shell_point(glm::dvec3 p) const;
    glm::dvec3 world_point(double u, double v, double h) const;
    // The skin's unit normal under p.
    glm::dvec3 skin_normal(glm::dvec3 p) const;
    // The medium's volume coordinates (x, y unwrapped: u * tiling.x * tile, v * tiling.y * tile;
    // z = clamp(h, 0, 1) * height).
    glm::dvec3 volume_point(const ShellPoint& s) const;

    // T(p, w) along the straight world ray from p towards w (unit): exp(-r integral rho dl) with dl in
    // volume units, 0 where the ray meets the skin (transfer.below = opaque) or falls below
    // min_transmittance. `on_skin`: p is on the skin, and a ray not above its tangent plane is blocked
    // (opaque) as the bake's level 0 assumes.
    double transmittance(glm::dvec3 p, glm::dvec3 w, bool on_skin = false) const;
    // The light arriving at p: integral of L(w) T(p, w) dw over the lights and the environment (RGB), through
    // options.light_medium.
    glm::dvec3 incident(glm::dvec3 p, bool on_skin = false) const;
    // The same integral, and in `highlight` (1 / pi) integral L(w) T(p, w) S(fibre, w, view) dw over the same
    // sources (shaders/common/highlight.h, in double, with scene.highlight_exponent).
    glm::dvec3 incident(glm::dvec3 p, bool on_skin, glm::dvec3 fibre, glm::dvec3 view,
                        glm::dvec3& highlight) const;
    // d(world point) / d(volume point) at p: the columns are the world point's derivatives along the volume
    // axes (central differences of the closed-form shell space; exact on the plane).
    glm::dmat3 volume_to_world(glm::dvec3 p) const;
    // The light ray's transmittance through the flat slab (ReferenceOptions::LightMedium) from volume point q
    // along volume direction d (any length): exp(-r integral rho dl) to the slab's top (or, below open, its
    // bottom), 0 where it meets the skin z = 0 or falls below min_transmittance. `on_skin`: q is on the skin.
    double flat_transmittance(glm::dvec3 q, glm::dvec3 d, bool on_skin = false) const;
    // The bake's SH transfer T~ of the voxel holding volume point q along volume direction d (unit), and
    // as the baked_sh_horizon medium takes it for a directional light (`light`).
    double baked_transfer(glm::dvec3 q, glm::dvec3 d, bool light) const;
    // The map from a world direction at p to the flat slab's volume direction for options.light_medium (J
    // for flat and the baked media, the orthonormal frame for flat_orthonormal, the identity for curved).
    // Throws pelt::Error where the surface frame is singular.
    glm::dmat3 flat_frame(glm::dvec3 p) const;
    // One view ray o + t d (d unit), t in [t_min, t_max].
    RaySample trace(glm::dvec3 origin, glm::dvec3 direction, double t_min, double t_max) const;
    // The view ray's emission samples, appended to `samples`: what trace() returns, except that radiance
    // holds only the background's share, transmittance * background; trace() adds each sample's weight *
    // incident(position, on_skin) in order.
    RaySample trace_emission(glm::dvec3 origin, glm::dvec3 direction, double t_min, double t_max,
                             std::vector<EmissionSample>& samples) const;
    // Every pixel's ray through its centre (the rasterizer's sample point) by unprojecting
    // scene.view_projection, in batches of rows: the batch's view rays traced (rows in parallel,
    // pelt::parallel_for), the light at all their samples evaluated by `light` (null: this renderer's
    // incident(), samples in parallel), then each pixel's samples added in order. The image does not depend
    // on the batching.
    ReferenceImage render(uint32_t width, uint32_t height, const IncidentLight* light = nullptr) const;

    // The medium and sources, for another implementation of the light integral.
    ReferenceMedium medium() const;

    // Exposed for tests: the light march through the general code path (adaptive chords), which the plane
    // otherwise replaces with one exact chord.
    double transmittance_marched(glm::dvec3 p, glm::dvec3 w, bool on_skin = false) const;

private:
    struct Interval {
        double t0;
        double t1;
        bool ends_on_skin;
    };
    struct Chord {
        double depth = 0.0;    // integral rho dl over the chord, volume units
        double centroid = 0.5; // where its emission is centred, as a fraction of the chord
    };
    void intervals(glm::dvec3 o, glm::dvec3 d, double t_min, double t_max, bool stop_at_skin,
                   std::vector<Interval>& out) const;
    void torus_intervals(glm::dvec3 o, glm::dvec3 d, double t_min, double t_max, bool stop_at_skin,
                         std::vector<Interval>& out) const;
    glm::dvec3 chord_end(const ShellPoint& s0, glm::dvec3 q0, const ShellPoint& s1) const;
    double volume_stretch(glm::dvec3 dq) const;
    template <bool Emission>
    Chord chord(glm::dvec3 q0, glm::dvec3 q1, double limit) const;
    double march_depth(glm::dvec3 o, glm::dvec3 d, double t0, double t1, double limit) const;
    double transmittance_impl(glm::dvec3 p, glm::dvec3 w, bool on_skin, bool exact_plane) const;
    RaySample trace_shells(glm::dvec3 origin, glm::dvec3 direction, double t_min, double t_max,
                           std::vector<EmissionSample>& samples) const;
    // The diagnostic's exact slab path (ReferenceOptions::shell_slab_path): where the ray entering shell i
    // of n at t leaves its slab (ending at t_end), and the ray's volume length between two of its points.
    double slab_exit(glm::dvec3 origin, glm::dvec3 direction, double t, double t_end, uint32_t i,
                     uint32_t n) const;
    double slab_path(glm::dvec3 origin, glm::dvec3 direction, double t0, double t1) const;
    // The diagnostic's slab march (ReferenceOptions::shell_slab_march) of the slab below a shell of n,
    // entered at shell point s, volume point q of `level`, along `direction` (whose t runs `dt` from s to
    // `ahead`): the slab's alpha, and s and q moved to where its light is read.
    double slab_march(glm::dvec3 direction, double dt, const ShellPoint& ahead, uint32_t n, uint32_t level,
                      ShellPoint& s, glm::dvec3& q) const;
    // The diagnostic's light samples for a shell (or the skin) at shell point s, volume point q, of `level`,
    // adding `weight` in all (ReferenceOptions::shell_light_point).
    void push_shell_light(const ShellPoint& s, glm::dvec3 q, uint32_t level, glm::dvec3 weight,
                          std::vector<EmissionSample>& samples) const;
    // The four texels (indices within a level) and weights of the bilinear sample at volume point (x, y),
    // wrapping: the shells' sampling of the density and tint textures.
    struct Texels {
        size_t i00, i10, i01, i11;
        double fx, fy;
    };
    Texels texels(double x, double y) const;
    double density_at(double x, double y, uint32_t level) const;
    // A per-voxel pair of floats (the tint, the hair direction) of `level` at volume point (x, y), sampled as
    // density_at.
    glm::dvec2 pair_at(const std::vector<float>& values, double x, double y, uint32_t level) const;
    // The bake's tint (value, hue) of `level` at volume point (x, y), sampled as density_at; exactly (1, 0)
    // for a bake without tint.
    glm::dvec2 tint_at(double x, double y, uint32_t level) const;
    // The bake's hair direction of `level` at volume point (x, y) as a unit volume vector (hair_direction of
    // the (x, y) sampled as density_at); exactly (0, 0, 1) for a bake without one.
    glm::dvec3 direction_at(double x, double y, uint32_t level) const;
    // The scene's albedo tinted by the tint of `level` at volume point q (fur_tint, shaders/common/tint.h);
    // the albedo itself for a bake without tint.
    glm::dvec3 albedo_at(glm::dvec3 q, uint32_t level) const;
    // The level containing volume height z: floor(z / cell), clamped to 0 .. Z - 1.
    uint32_t level_of(double z) const;

    ReferenceScene scene_;
    ReferenceOptions options_;
    uint32_t size_x_ = 0;
    uint32_t size_y_ = 0;
    uint32_t size_z_ = 0;
    glm::dvec3 cell_{0.0};
    double height_ = 0.0;
    double extinction_ = 0.0;
    bool below_open_ = false;
    bool empty_ = false;      // every density 0
    int top_empty_level_ = 0; // the levels from this one up hold no density
    std::vector<float> density_;
    std::vector<float> tint_;      // (value, hue) per voxel; empty: neutral
    std::vector<float> direction_; // the hair direction (x, y) per voxel; empty: straight up
    std::vector<float> sh_;        // the baked media's SH transfer: the bake's, or its lobes' (baked_lobes)
    uint32_t bands_ = 0;
    std::vector<float> direct_map_; // baked_lobes_map: the bake's direct-light map
    uint32_t direct_map_size_ = 0;
    float direct_map_horizon_ = 0.0f;
    std::vector<float> level_horizons_;      // baked_lobes_map: bake::light_horizon per level
    std::vector<glm::dvec3> env_directions_; // Fibonacci directions with non-zero radiance
    std::vector<glm::dvec3> env_radiance_;   // their radiance times 4 pi / N
    std::vector<glm::dvec3> light_directions_;
    std::vector<glm::dvec3> light_power_; // pi * E
    double min_chord_ = 0.0;              // world units
    double nominal_chord_ = 0.0;
    double light_min_chord_ = 0.0; // the same for light rays (ReferenceOptions::light_step)
    double depth_limit_ = 0.0;     // -ln(min_transmittance) / extinction: a light ray past it is blocked
    double light_nominal_chord_ = 0.0;
    glm::dvec3 bound_centre_{0.0};
    double bound_radius_ = 0.0;
};

// ReferenceRenderer(scene, bake, options).render(width, height).
ReferenceImage render_reference(const ReferenceScene& scene, const bake::BakeResult& bake, uint32_t width,
                                uint32_t height, const ReferenceOptions& options = {});

// The reference image as RGBA16F texels (render_to_image's format), for encode_srgb8 and write_exr.
std::vector<std::byte> to_rgba16f(const ReferenceImage& image);

// PSNR of an RGBA16F image (a PRT render of the same size) against the reference, over RGB, on the whole
// image and on the reference's covered pixels: in 8-bit sRGB (encode_srgb8 of both, peak 255) and in
// linear radiance (peak 1). Infinite where identical.
struct ImageComparison {
    double psnr_srgb8 = 0.0;
    double psnr_linear = 0.0;
    double psnr_srgb8_covered = 0.0;
    double psnr_linear_covered = 0.0;
    double max_abs_srgb8 = 0.0; // over covered pixels, 1/255 steps
    // The same two PSNRs over the silhouette band (silhouette_band, silhouette_radius); 0 without pixels.
    double psnr_srgb8_silhouette = 0.0;
    double psnr_linear_silhouette = 0.0;
    size_t silhouette_pixels = 0;
    // The covered pixels outside the band (the fur away from the silhouette, whose share of the covered
    // pixels grows with the image size): their 8-bit PSNR; 0 without pixels.
    double psnr_srgb8_interior = 0.0;
    size_t interior_pixels = 0;
    double mean_linear = 0.0; // mean linear radiance of the covered pixels: image, reference
    double mean_linear_reference = 0.0;
    size_t covered_pixels = 0;
    // Of a sampled reference (ReferenceImage::traced), the covered pixels it lit: every covered figure above
    // is an estimate from these (covered_pixels, silhouette_pixels and interior_pixels still count the whole
    // image's): the silhouette and interior ones over the lit pixels in the band and out of it, the covered
    // ones post-stratified (the band's and the interior's means over their lit pixels, weighted by the two
    // sets' shares of the covered pixels), the whole image's with that mean error for every covered pixel.
    // covered_pixels without a mask.
    size_t lit_pixels = 0;
};
ImageComparison compare_with_reference(std::span<const std::byte> rgba16f, const ReferenceImage& reference);

// |srgb8(image) - srgb8(reference)| * scale per channel, clamped to 255, opaque (RGBA8 for write_png); black
// where a sampled reference has no value (reference_pixel_known).
std::vector<std::byte> error_image(std::span<const std::byte> rgba16f, const ReferenceImage& reference,
                                   float scale);

} // namespace pelt::engine
