// Bakes with known answers, on both backends: empty volumes, a homogeneous layer, pure rotated lobes,
// refined vs paper ZH, and the tile's seams.
#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "common/cxx.h"
#include "pelt/bake/bake.h"
#include "pelt/bake/hairs.h"
#include "pelt/bake/sampling.h"
#include "pelt/bake/stages.h"
#include "stage_compare.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

using bake::BakeConfig;
constexpr double pi = std::numbers::pi;

// SH of a zonal function h(z) by Gauss-Legendre quadrature in z (double; n nodes on [lo, hi]).
std::vector<double> zonal_projection(int bands, double lo, double hi,
                                     const std::function<double(double)>& h) {
    // Gauss-Legendre nodes by Newton's method on P_n.
    const int n = 200;
    std::vector<double> coeffs(size_t(bands * bands), 0.0);
    for (int i = 0; i < n; ++i) {
        double x = std::cos(pi * (i + 0.75) / (n + 0.5));
        double dp = 0.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0;
            double p1 = x;
            for (int k = 2; k <= n; ++k) {
                const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1.0);
            const double dx = p1 / dp;
            x -= dx;
            if (std::abs(dx) < 1e-15) {
                break;
            }
        }
        const double w = 2.0 / ((1.0 - x * x) * dp * dp) * 0.5 * (hi - lo);
        const double z = 0.5 * (hi - lo) * x + 0.5 * (hi + lo);
        // Y_l0(z) = sqrt((2l+1)/(4 pi)) P_l(z); the phi integral gives 2 pi.
        for (int l = 0; l < bands; ++l) {
            double legendre = 1.0;
            if (l == 1) {
                legendre = z;
            } else if (l >= 2) {
                double a = 1.0;
                double b = z;
                for (int k = 2; k <= l; ++k) {
                    const double c = ((2.0 * k - 1.0) * z * b - (k - 1.0) * a) / k;
                    a = b;
                    b = c;
                }
                legendre = b;
            }
            coeffs[size_t(l * l + l)] +=
                w * 2.0 * pi * h(z) * std::sqrt((2.0 * l + 1.0) / (4.0 * pi)) * legendre;
        }
    }
    return coeffs;
}

BakeConfig small_config(std::array<uint32_t, 3> size, uint32_t bands, uint32_t directions) {
    BakeConfig config = bake::default_config();
    config.volume.size = size;
    config.transfer.bands = bands;
    config.transfer.directions = directions;
    config.transfer.min_transmittance = 0.0f;
    config.transfer.max_distance = 100.0f; // far beyond where any of these rays matters
    config.hair.coats.clear();
    return config;
}

class AnalyticTest : public VulkanTest {
protected:
    // Both backends' transfer for a density volume.
    std::pair<std::vector<float>, std::vector<float>> transfer_both(const BakeConfig& config,
                                                                    const std::vector<float>& density) {
        return {bake::transfer::run_gpu(ctx(), config, density), bake::transfer::run_cpu(config, density)};
    }
};

TEST_F(AnalyticTest, EmptyVolumeIsTheHemisphereIndicatorOrOne) {
    for (const bake::Below below : {bake::Below::opaque, bake::Below::open}) {
        BakeConfig config = small_config({3, 2, 4}, 6, 4096);
        config.transfer.below = below;
        // Every voxel traced: an empty volume hides every level above the skin from the shells.
        config.transfer.skip_hidden = false;
        const std::vector<float> density(config.voxel_count(), 0.0f);
        const auto [gpu, cpu] = transfer_both(config, density);
        // Exactly the direction-set quadrature of the indicator (or of 1), evaluated here in double.
        const auto directions = bake::transfer_directions(config);
        const auto basis = bake::basis_table(directions, config.transfer.bands);
        const uint32_t coeffs = config.coeff_count();
        std::vector<double> expected(coeffs, 0.0);
        for (size_t n = 0; n < directions.size(); ++n) {
            const double t = (below == bake::Below::open || directions[n].z > 0.0f) ? 1.0 : 0.0;
            for (uint32_t i = 0; i < coeffs; ++i) {
                expected[i] += 4.0 * pi / double(directions.size()) * t * basis[n * coeffs + i];
            }
        }
        // And the analytic projection, to the accuracy of 4096 Fibonacci directions on the indicator's hard
        // edge (measured 2.6e-3 at most here).
        const auto analytic =
            zonal_projection(int(config.transfer.bands), below == bake::Below::open ? -1.0 : 0.0, 1.0,
                             [](double) { return 1.0; });
        for (size_t v = 0; v < config.voxel_count(); ++v) {
            for (uint32_t i = 0; i < coeffs; ++i) {
                // float32 sums of 4096 terms: 3e-5 relative to the DC term.
                const double tolerance = 3e-5 * expected[0];
                EXPECT_NEAR(gpu[v * coeffs + i], expected[i], tolerance)
                    << "voxel " << v << " coefficient " << i;
                EXPECT_NEAR(cpu[v * coeffs + i], expected[i], tolerance)
                    << "voxel " << v << " coefficient " << i;
                EXPECT_NEAR(gpu[v * coeffs + i], analytic[i], 4e-3) << "voxel " << v << " coefficient " << i;
            }
        }
        if (below == bake::Below::open) {
            EXPECT_NEAR(gpu[0], std::sqrt(4.0 * pi), 3e-5 * std::sqrt(4.0 * pi));
        } else {
            EXPECT_NEAR(gpu[0], std::sqrt(pi), 1e-3); // 2 pi Y_00 = sqrt(pi)
        }
    }
}

TEST_F(AnalyticTest, HomogeneousLayerMatchesExponentialAttenuation) {
    BakeConfig config = small_config({2, 3, 5}, 5, 8192);
    config.transfer.extinction = 7.0f;
    const float rho = 0.6f;
    const std::vector<float> density(config.voxel_count(), rho);
    const auto [gpu, cpu] = transfer_both(config, density);
    const auto directions = bake::transfer_directions(config);
    const auto basis = bake::basis_table(directions, config.transfer.bands);
    const uint32_t coeffs = config.coeff_count();
    const double dz = config.volume.height / config.volume.size[2];
    for (uint32_t k = 0; k < config.volume.size[2]; ++k) {
        // Path to the top from the centre of level k: d / w_z.
        const double d = config.volume.height - (k + 0.5) * dz;
        const double a = double(config.transfer.extinction) * rho * d;
        auto transmittance = [a](double wz) { return wz > 0.0 ? std::exp(-a / wz) : 0.0; };
        std::vector<double> quadrature(coeffs, 0.0);
        for (size_t n = 0; n < directions.size(); ++n) {
            const double t = transmittance(directions[n].z);
            for (uint32_t i = 0; i < coeffs; ++i) {
                quadrature[i] += 4.0 * pi / double(directions.size()) * t * basis[n * coeffs + i];
            }
        }
        const auto exact = zonal_projection(int(config.transfer.bands), 0.0, 1.0, transmittance);
        for (uint32_t j = 0; j < config.volume.size[1]; ++j) {
            for (uint32_t i = 0; i < config.volume.size[0]; ++i) {
                const size_t v = (size_t(k) * config.volume.size[1] + j) * config.volume.size[0] + i;
                for (uint32_t c = 0; c < coeffs; ++c) {
                    SCOPED_TRACE("level " + std::to_string(k) + " coefficient " + std::to_string(c));
                    EXPECT_NEAR(gpu[v * coeffs + c], quadrature[c], 1e-5 * std::abs(quadrature[0]) + 1e-7);
                    EXPECT_NEAR(cpu[v * coeffs + c], quadrature[c], 1e-5 * std::abs(quadrature[0]) + 1e-7);
                    EXPECT_NEAR(gpu[v * coeffs + c], exact[c], 2e-3 * std::abs(exact[0]) + 1e-6);
                }
            }
        }
    }
}

TEST_F(AnalyticTest, PureRotatedLobesAreRecovered) {
    BakeConfig config = small_config({4, 4, 2}, 8, 16);
    config.zh.mode = bake::ZhMode::refined;
    const uint32_t coeffs = config.coeff_count();
    std::mt19937 rng(7);
    std::normal_distribution<float> normal;
    std::vector<float> sh(config.voxel_count() * coeffs, 0.0f);
    std::vector<glm::vec3> axes(config.voxel_count() * config.transfer.bands);
    std::vector<float> gains(axes.size());
    for (size_t v = 0; v < config.voxel_count(); ++v) {
        sh[v * coeffs] = normal(rng);
        for (int l = 1; l < int(config.transfer.bands); ++l) {
            const glm::vec3 a = glm::normalize(glm::vec3(normal(rng), normal(rng), normal(rng)));
            const float g = 0.5f + std::abs(normal(rng));
            axes[v * config.transfer.bands + l] = a;
            gains[v * config.transfer.bands + l] = g;
            float y[shader::SH_MAX_COEFFS];
            shader::sh_eval(a, l + 1, y);
            for (int m = -l; m <= l; ++m) {
                sh[v * coeffs + l * l + l + m] = g * y[l * l + l + m];
            }
        }
    }
    for (int backend = 0; backend < 2; ++backend) {
        SCOPED_TRACE(backend == 0 ? "gpu" : "cpu");
        const auto lobes =
            backend == 0 ? bake::zh_fit::run_gpu(ctx(), config, sh) : bake::zh_fit::run_cpu(config, sh);
        for (size_t v = 0; v < config.voxel_count(); ++v) {
            const float* lobe = &lobes[v * config.lobe_floats()];
            EXPECT_NEAR(lobe[0], std::sqrt(4.0 * pi) * sh[v * coeffs], 1e-5);
            for (int l = 1; l < int(config.transfer.bands); ++l) {
                const float* o = lobe + 1 + 4 * (l - 1);
                const glm::vec3 axis(o[1], o[2], o[3]);
                const glm::vec3 a = axes[v * config.transfer.bands + l];
                const float g = gains[v * config.transfer.bands + l];
                // The axis comes back on the upper hemisphere; for odd l flipping it flips g*.
                const float side = glm::dot(axis, a) >= 0.0f ? 1.0f : -1.0f;
                EXPECT_LT(glm::length(axis - side * a), 1e-4f) << "voxel " << v << " band " << l;
                const float expected_g = (l % 2 == 1) ? side * g : g;
                EXPECT_NEAR(o[0], expected_g, 1e-4f * g) << "voxel " << v << " band " << l;
            }
        }
    }
}

TEST_F(AnalyticTest, RefinedIsNeverWorseThanPaper) {
    BakeConfig config = bake::default_config();
    config.volume.size = {16, 16, 8};
    const auto density = bake::voxelize::run_cpu(config);
    const auto sh = bake::transfer::run_cpu(config, density);
    BakeConfig paper = config;
    paper.zh.mode = bake::ZhMode::paper;
    const auto refined_lobes = bake::zh_fit::run_gpu(ctx(), config, sh);
    const auto paper_lobes = bake::zh_fit::run_gpu(ctx(), paper, sh);
    const uint32_t coeffs = config.coeff_count();
    double refined_total = 0.0;
    double paper_total = 0.0;
    for (size_t v = 0; v < config.voxel_count(); ++v) {
        const auto f = std::span(sh).subspan(v * coeffs, coeffs);
        for (int l = 1; l < int(config.transfer.bands); ++l) {
            const double r = lobe_residual(f, std::span(refined_lobes).subspan(v * config.lobe_floats()), l);
            const double p = lobe_residual(f, std::span(paper_lobes).subspan(v * config.lobe_floats()), l);
            EXPECT_LE(r, p + 1e-6 * band_norm(f, l) + 1e-9) << "voxel " << v << " band " << l;
            refined_total += r * r;
            paper_total += p * p;
        }
    }
    EXPECT_LT(refined_total, paper_total); // strictly better overall
}

TEST_F(AnalyticTest, HalfTileShiftEqualsShiftedBake) {
    BakeConfig config = bake::default_config();
    config.volume.size = {16, 12, 6};
    config.transfer.directions = 128;
    const auto hairs = bake::generate_hairs(config);
    auto shifted = hairs;
    for (auto& h : shifted) {
        h.root.x += 0.5f * config.volume.tile;
        h.root.y += 0.5f * config.volume.tile;
    }
    const uint32_t nx = config.volume.size[0];
    const uint32_t ny = config.volume.size[1];
    const uint32_t nz = config.volume.size[2];
    const auto density = bake::voxelize::run_gpu(ctx(), config, hairs);
    const auto density_shifted = bake::voxelize::run_gpu(ctx(), config, shifted);
    const auto sh = bake::transfer::run_gpu(ctx(), config, density);
    const auto sh_shifted = bake::transfer::run_gpu(ctx(), config, density_shifted);
    const uint32_t coeffs = config.coeff_count();
    std::vector<float> moved(density.size());
    std::vector<float> moved_sh(sh.size());
    for (uint32_t k = 0; k < nz; ++k) {
        for (uint32_t j = 0; j < ny; ++j) {
            for (uint32_t i = 0; i < nx; ++i) {
                const size_t from = (size_t(k) * ny + j) * nx + i;
                const size_t to = (size_t(k) * ny + (j + ny / 2) % ny) * nx + (i + nx / 2) % nx;
                moved[to] = density[from];
                std::copy_n(&sh[from * coeffs], coeffs, &moved_sh[to * coeffs]);
            }
        }
    }
    EXPECT_LE(relative_rms(density_shifted, moved), 1e-5);
    EXPECT_LE(relative_rms(sh_shifted, moved_sh), 1e-5);
    // Hairs really cross the edges here, so the check has something to catch.
    size_t crossing = 0;
    for (const auto& h : hairs) {
        crossing += (h.root.x < h.base_radius || h.root.x > config.volume.tile - h.base_radius) ? 1 : 0;
    }
    EXPECT_GT(crossing, 0u);
}

} // namespace
} // namespace pelt::test
