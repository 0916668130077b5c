#include "direct_fit_case.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "bench_util.h"
#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/direct_map.h"
#include "pelt/core/sphere_points.h"
#include "pelt/engine/direct_light.h"
#include "pelt/engine/fur_layout.h"
#include "pelt/engine/mesh.h"
#include "pelt/engine/reference.h"
#include "pelt/engine/scene_defaults.h"

namespace pelt::bench {
namespace {

constexpr int kBands = 5; // the default fur's
constexpr int kCoeffs = kBands * kBands;
const std::array<float, 7> kWeights{0.0f, 0.02f, 0.05f, 0.1f, 0.2f, 0.3f, 1.0f};

// Sums of (estimate - exact) and its square.
struct Error {
    double sum = 0.0;
    double squares = 0.0;
    double exact = 0.0;
    size_t count = 0;
    void add(double estimate, double truth) {
        sum += estimate - truth;
        squares += (estimate - truth) * (estimate - truth);
        exact += truth;
        ++count;
    }
    double rms() const { return std::sqrt(squares / double(count)); }
    double bias_percent() const { return 100.0 * sum / exact; }
};

// The weighted fit of every m block (the renderer refits m = 0 only): W over `quadrature` (weight 1 above
// the horizon, lambda below) and t solved for c = W^-1 t by Gaussian elimination in double.
struct FullFit {
    std::vector<double> w = std::vector<double>(size_t(kCoeffs) * kCoeffs, 0.0);

    FullFit(float horizon, float lambda, const std::vector<glm::vec3>& quadrature) {
        for (const glm::vec3 d : quadrature) {
            float y[shader::SH_MAX_COEFFS] = {};
            shader::sh_eval(d, kBands, y);
            const double weight =
                (d.z > horizon ? 1.0 : double(lambda)) * 4.0 * std::numbers::pi / double(quadrature.size());
            for (int i = 0; i < kCoeffs; ++i) {
                for (int j = 0; j < kCoeffs; ++j) {
                    w[size_t(i * kCoeffs + j)] += weight * double(y[i]) * double(y[j]);
                }
            }
        }
    }
    std::vector<double> solve(std::vector<double> c) const {
        std::vector<double> a = w;
        for (int p = 0; p < kCoeffs; ++p) {
            for (int r = p + 1; r < kCoeffs; ++r) {
                const double f = a[size_t(r * kCoeffs + p)] / a[size_t(p * kCoeffs + p)];
                for (int k = p; k < kCoeffs; ++k) {
                    a[size_t(r * kCoeffs + k)] -= f * a[size_t(p * kCoeffs + k)];
                }
                c[size_t(r)] -= f * c[size_t(p)];
            }
        }
        for (int p = kCoeffs; p-- > 0;) {
            for (int k = p + 1; k < kCoeffs; ++k) {
                c[size_t(p)] -= a[size_t(p * kCoeffs + k)] * c[size_t(k)];
            }
            c[size_t(p)] /= a[size_t(p * kCoeffs + p)];
        }
        return c;
    }
};

struct Rows {
    Error sh;                                 // the SH transfer at a point, clamped to [0, 1]
    std::array<Error, kWeights.size()> zonal; // the renderer's refit
    Error full;                               // every block refitted, at the default weight
    Error sh_sun;
    Error zonal_sun;                 // the default weight
    std::array<Error, 3> sphere_map; // the exact light on the whole sphere's octahedral grid, interpolated
    std::array<Error, 3> cap_map;    // the exact light on the direct-light map's grid, interpolated
    Error baked_map;                 // the bake's own direct-light map
};
const std::array<int, 3> kMaps{8, 16, 32};

// The whole sphere's octahedral layout (shaders/common/octahedral.h) at texel coordinate of d, for the
// comparison with the cap's.
glm::vec2 sphere_texel(glm::vec3 d, int m) {
    const glm::vec2 t = (shader::oct_encode(d) * 0.5f + 0.5f) * float(m);
    return glm::clamp(t, glm::vec2(0.5f), glm::vec2(float(m) - 0.5f));
}

// The maps' rows for one voxel: the exact light `exact(world direction)` at the texel directions of the
// whole sphere's octahedral grid (0 below the level's horizon) and of the direct-light map's cap grid, each
// interpolated bilinearly towards the test directions, and the bake's own map read the same way.
template <typename Exact>
void add_map_rows(Rows& rows, const bake::BakeResult& bake, size_t voxel, const glm::dmat3& frame,
                  float horizon, const std::vector<glm::vec3>& tests, const Exact& exact) {
    const glm::dmat3 to_world = glm::inverse(frame);
    const float z0 = bake::direct_map_horizon(bake.config);
    const auto world = [&](glm::vec3 d) { return glm::normalize(to_world * glm::dvec3(d)); };
    const auto each_test = [&](const auto& estimate, Error& error) {
        for (const glm::vec3 w : tests) {
            const glm::vec3 d = glm::vec3(glm::normalize(frame * glm::dvec3(w)));
            if (d.z > horizon) {
                error.add(std::clamp(estimate(d), 0.0, 1.0), exact(glm::dvec3(w)));
            }
        }
    };
    for (size_t n = 0; n < kMaps.size(); ++n) {
        const int m = kMaps[n];
        std::vector<double> sphere(size_t(m * m));
        std::vector<double> cap(size_t(m * m));
        for (int b = 0; b < m; ++b) {
            for (int a = 0; a < m; ++a) {
                const glm::vec2 e = 2.0f * (glm::vec2(float(a), float(b)) + 0.5f) / float(m) - 1.0f;
                const glm::vec3 d = shader::oct_decode(e);
                sphere[size_t(b * m + a)] = d.z > horizon ? exact(world(d)) : 0.0;
                cap[size_t(b * m + a)] = exact(world(shader::direct_map_decode(e, z0)));
            }
        }
        each_test(
            [&](glm::vec3 d) { return bake::direct_map_bilinear(sphere, uint32_t(m), sphere_texel(d, m)); },
            rows.sphere_map[n]);
        each_test(
            [&](glm::vec3 d) {
                return bake::direct_map_bilinear(cap, uint32_t(m), shader::direct_map_texel(d, z0, m));
            },
            rows.cap_map[n]);
    }
    const int m = int(bake.config.transfer.direct_map);
    if (m > 0) {
        const float* map = bake.direct_map.data() + voxel * size_t(m * m);
        each_test([&](glm::vec3 d) { return bake::direct_map_lookup(map, uint32_t(m), z0, d); },
                  rows.baked_map);
    }
}

// One mesh's voxels: `surface` "plane" (flat bake, exact light through the flat slab) or "sphere" (the bent
// bake of its default curvature, exact light through the curved medium).
Rows measure(const std::string& surface) {
    const engine::Mesh mesh = engine::make_builtin(surface);
    bake::BakeConfig config = engine::default_fur_config(mesh);
    const bake::BakeResult bake = bake::bake(config, bake::BakeOptions{bake::Backend::cpu});
    engine::ReferenceScene scene;
    scene.surface = engine::reference_surface(surface);
    scene.lighting = engine::default_reference_lighting();
    const engine::FurLayout layout =
        engine::default_fur_layout(mesh, config.volume.tile, config.volume.height);
    scene.fur_length = layout.fur_length;
    scene.tiling = layout.tiling;
    engine::ReferenceOptions options;
    options.light_medium = engine::ReferenceOptions::LightMedium::flat_orthonormal; // the renderer's frame
    const engine::ReferenceRenderer reference(scene, bake, options);
    const std::vector<glm::vec3> tests = fibonacci_sphere(600);
    const std::vector<glm::vec3> quadrature = fibonacci_sphere(100000);
    const glm::vec3 sun = engine::default_sun().direction;
    const auto [X, Y, Z] = config.volume.size;
    const uint32_t lobe_floats = config.lobe_floats();
    Rows rows;
    for (uint32_t k = 0; k < Z; ++k) {
        const float horizon = engine::direct_light_horizon(config, k);
        std::array<shader::vec4[shader::DIRECT_FIT_ROWS], kWeights.size()> fits{};
        for (size_t w = 0; w < kWeights.size(); ++w) {
            const engine::DirectLightFit fit = engine::direct_light_fit(kBands, horizon, kWeights[w]);
            std::copy(fit.begin(), fit.end(), fits[w]);
        }
        const FullFit full(horizon, engine::direct_light_off_cap_weight, quadrature);
        // Voxel centres of one tile near the middle of the surface's uv range (the sphere's 40% latitude).
        for (uint32_t j = 1; j < Y; j += 6) {
            for (uint32_t i = 2; i < X; i += 6) {
                const double u = (double(i) + 0.5) / X / layout.tiling.x;
                const double v =
                    (std::floor(0.4 * layout.tiling.y) + (double(j) + 0.5) / Y) / layout.tiling.y;
                const glm::dvec3 p = reference.world_point(u, v, (double(k) + 0.5) / Z);
                const glm::dvec3 q = reference.volume_point(reference.shell_point(p));
                const size_t voxel = (size_t(k) * Y + j) * X + i;
                const float* l = bake.lobes.data() + voxel * lobe_floats;
                if (bake.density[voxel] <= 0.0f && l[0] == 0.0f) {
                    continue; // a skipped voxel: no shell fetch sees it (docs/bake.md)
                }
                shader::vec4 lobes[shader::SHADING_MAX_LOBES] = {};
                std::vector<double> t(size_t(kCoeffs), 0.0);
                t[0] = double(l[0]) / std::sqrt(4.0 * std::numbers::pi);
                for (int b = 1; b < kBands; ++b) {
                    lobes[b - 1] = shader::vec4(l[1 + 4 * (b - 1)], l[2 + 4 * (b - 1)], l[3 + 4 * (b - 1)],
                                                l[4 + 4 * (b - 1)]);
                    float y[shader::SH_MAX_COEFFS] = {};
                    shader::sh_eval(glm::normalize(glm::vec3(lobes[b - 1].y, lobes[b - 1].z, lobes[b - 1].w)),
                                    kBands, y);
                    for (int m = -b; m <= b; ++m) {
                        t[size_t(b * b + b + m)] = double(lobes[b - 1].x) * double(y[b * b + b + m]);
                    }
                }
                const std::vector<double> c = full.solve(t);
                const glm::dmat3 frame = reference.flat_frame(p);
                const auto exact = [&](glm::dvec3 w) {
                    return surface == "plane" ? reference.flat_transmittance(q, frame * w)
                                              : reference.transmittance(p, w);
                };
                const auto add_direction = [&](glm::dvec3 w, Error& sh, Error* zonal, Error* full_error) {
                    const glm::vec3 d = glm::vec3(glm::normalize(frame * w));
                    if (!(d.z > horizon)) {
                        return;
                    }
                    const double truth = exact(w);
                    sh.add(shader::transfer_toward(lobes, l[0], d, kBands), truth);
                    for (size_t n = 0; n < kWeights.size() && zonal != nullptr; ++n) {
                        zonal[n].add(shader::transfer_fit_toward(lobes, l[0], d, kBands, fits[n]), truth);
                    }
                    if (full_error != nullptr) {
                        float y[shader::SH_MAX_COEFFS] = {};
                        shader::sh_eval(d, kBands, y);
                        double f = 0.0;
                        for (int n = 0; n < kCoeffs; ++n) {
                            f += c[size_t(n)] * double(y[n]);
                        }
                        full_error->add(std::clamp(f, 0.0, 1.0), truth);
                    }
                };
                for (const glm::vec3 w : tests) {
                    add_direction(glm::dvec3(w), rows.sh, rows.zonal.data(), &rows.full);
                }
                add_map_rows(rows, bake, voxel, frame, horizon, tests, exact);
                std::array<Error, kWeights.size()> sun_rows{};
                add_direction(glm::dvec3(sun), rows.sh_sun, sun_rows.data(), nullptr);
                const size_t chosen =
                    size_t(std::find(kWeights.begin(), kWeights.end(), engine::direct_light_off_cap_weight) -
                           kWeights.begin());
                if (sun_rows[chosen].count > 0) {
                    rows.zonal_sun.add(sun_rows[chosen].sum + sun_rows[chosen].exact, sun_rows[chosen].exact);
                }
            }
        }
    }
    return rows;
}

std::string row(const std::string& mesh, const std::string& name, const Error& e) {
    std::ostringstream out;
    out << "| " << mesh << " | " << name << " | " << e.count << " | " << fixed(e.rms(), 4) << " | "
        << fixed(e.bias_percent(), 1) << " |\n";
    return out.str();
}

} // namespace

std::string run_direct_fit_case() {
    std::ostringstream md;
    md << "Directional lights' transmittance against the exact one over the default fur's voxel centres (5 "
          "bands; plane: flat bake, flat slab; sphere: bent bake, curved medium), over 600 Fibonacci "
          "directions above each level's horizon, and at the default sun.\n\n"
       << "| mesh | transmittance | samples | RMS | mean, % of the exact |\n|---|---|---:|---:|---:|\n";
    std::cout << md.str() << std::flush;
    for (const std::string surface : {"plane", "sphere"}) {
        const Rows r = measure(surface);
        std::string rows = row(surface, "SH transfer at a point (clamped to [0, 1])", r.sh);
        for (size_t w = 0; w < kWeights.size(); ++w) {
            rows += row(surface, "zonal refit, off-cap weight " + fixed(kWeights[w], 2), r.zonal[w]);
        }
        rows += row(surface,
                    "every m block refitted, off-cap weight " + fixed(engine::direct_light_off_cap_weight, 2),
                    r.full);
        // The sampled tile of the sphere faces away from the default sun; the plane's every voxel sees it.
        if (r.sh_sun.count > 0) {
            rows += row(surface, "at the default sun: SH transfer at a point", r.sh_sun);
            rows += row(surface,
                        "at the default sun: zonal refit, off-cap weight " +
                            fixed(engine::direct_light_off_cap_weight, 2),
                        r.zonal_sun);
        }
        for (size_t n = 0; n < kMaps.size(); ++n) {
            const std::string m = std::to_string(kMaps[n]);
            rows += row(surface, "exact light on a " + m + " x " + m + " octahedral grid of the sphere",
                        r.sphere_map[n]);
            rows +=
                row(surface, "exact light on a " + m + " x " + m + " direct-light map grid", r.cap_map[n]);
        }
        if (r.baked_map.count > 0) {
            rows += row(surface, "the bake's direct-light map", r.baked_map);
        }
        std::cout << rows << std::flush;
        md << rows;
    }
    return md.str();
}

} // namespace pelt::bench
