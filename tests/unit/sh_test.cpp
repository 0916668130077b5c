// Tests of the real SH basis in shaders/common/sh.h (float, Cartesian recurrence) against quadrature
// identities and against an independent double-precision evaluation through angles, the paper's eq. 2.2
// form. The conventions are docs/conventions.md "Real spherical harmonics": Condon-Shortley phase,
// index i = l*l + l + m.
#include "common/cxx.h"
#include "support/directions.h"
#include "support/sh_oracle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

namespace {

namespace ps = pelt::shader;

constexpr double kPi = 3.14159265358979323846;
constexpr int kBands = ps::SH_MAX_BANDS;
constexpr int kCoeffs = ps::SH_MAX_COEFFS;

using namespace pelt::test::sphere;

// The direction the float code actually sees, back in double, so the oracle and the code under test
// evaluate the same point.
Dir as_seen(Dir d) {
    const ps::vec3 f = to_float(d);
    return {double(f.x), double(f.y), double(f.z)};
}

// A unit vector orthogonal to w, uniformly distributed on that great circle.
Dir random_tangent(std::mt19937& rng, Dir w) {
    const Dir r = random_unit(rng);
    const double k = dot(r, w);
    const Dir t{r.x - k * w.x, r.y - k * w.y, r.z - k * w.z};
    return dot(t, t) > 1e-12 ? normalized(t) : random_tangent(rng, w);
}

std::array<float, kCoeffs> eval_float(Dir d, int bands = kBands) {
    float y[kCoeffs];
    std::fill(std::begin(y), std::end(y), 0.0f);
    ps::sh_eval(to_float(d), bands, y);
    std::array<float, kCoeffs> out{};
    std::copy(std::begin(y), std::end(y), out.begin());
    return out;
}

// Legendre polynomial P_l(x) (Bonnet's recurrence).
double legendre(int l, double x) {
    double p_prev = 1.0;
    double p = x;
    if (l == 0) {
        return 1.0;
    }
    for (int k = 2; k <= l; ++k) {
        const double next = ((2.0 * k - 1.0) * x * p - (k - 1.0) * p_prev) / k;
        p_prev = p;
        p = next;
    }
    return p;
}

double sh_oracle(int l, int m, Dir d) {
    return pelt::test::oracle::sh(l, m, d.x, d.y, d.z);
}

// Gauss-Legendre nodes and weights on [-1, 1] (Newton's method on P_n): exact for degree <= 2n - 1.
void gauss_legendre(int n, std::vector<double>& nodes, std::vector<double>& weights) {
    nodes.assign(n, 0.0);
    weights.assign(n, 0.0);
    for (int i = 0; i < n; ++i) {
        double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
        double dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            const double p = legendre(n, x);
            dp = n * (x * p - legendre(n - 1, x)) / (x * x - 1.0);
            const double dx = p / dp;
            x -= dx;
            if (std::abs(dx) < 1e-16) {
                break;
            }
        }
        nodes[i] = x;
        weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
}

// Product rule on the sphere: Gauss-Legendre in z on [z0, z1] times uniform in phi. For a product of two
// SH of band < 8 the phi rule (64 nodes) integrates every cos/sin(k phi), k <= 14, exactly, so terms with
// |m1| != |m2| vanish exactly; what remains is a polynomial in z of degree <= 14, which 32 Gauss nodes
// (degree <= 63) integrate exactly.
struct Node {
    Dir w;
    double weight;
};

std::vector<Node> sphere_rule(int n_z, int n_phi, double z0 = -1.0, double z1 = 1.0) {
    std::vector<double> x;
    std::vector<double> wx;
    gauss_legendre(n_z, x, wx);
    std::vector<Node> rule;
    for (int i = 0; i < n_z; ++i) {
        const double z = 0.5 * (z0 + z1) + 0.5 * (z1 - z0) * x[i];
        const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
        for (int j = 0; j < n_phi; ++j) {
            const double phi = 2.0 * kPi * (j + 0.5) / n_phi;
            rule.push_back(
                {{s * std::cos(phi), s * std::sin(phi), z}, 0.5 * (z1 - z0) * wx[i] * 2.0 * kPi / n_phi});
        }
    }
    return rule;
}

// Agreement of float sh_eval with the double oracle. 1e-6 holds for bands 0-5. Bands 6 and 7 do not
// reach it in float: near the poles |Y_l0| ~ 1 and the l-step recurrence accumulates ~10 ulps (measured
// 1.1e-6 and 1.5e-6 on 2000 random directions, 1.1e-6 and 1.4e-6 even against P_l of the float z itself,
// so it is arithmetic, not the input's rounding). Those two bands get 2e-6, i.e. ~17 ulps of |Y| = 1.
double oracle_tolerance(int l) {
    return l < 6 ? 1e-6 : 2e-6;
}

// Directions where angle-based and Cartesian evaluations are most fragile.
std::vector<Dir> special_directions() {
    const double e = 1e-7;
    return {{0, 0, 1}, {0, 0, -1},  {1, 0, 0},   {-1, 0, 0},  {0, 1, 0},     {0, -1, 0},      {e, 0, 1},
            {0, e, 1}, {-e, e, 1},  {e, -e, -1}, {-e, 0, -1}, {0, -e, -1},   {1, e, 0},       {e, 1, 0},
            {1, 1, 0}, {-1, -1, e}, {1, 0, 1},   {0, -1, 1},  {0.6, 0.8, 0}, {0.6, 0.0, -0.8}};
}

TEST(ShEval, QuadratureRuleIsExactForTheOracle) {
    // The rule itself, checked on the double oracle, so that a failure of the next test is sh_eval's.
    const auto rule = sphere_rule(32, 64);
    double worst = 0.0;
    for (int i = 0; i < kCoeffs; i += 7) {
        for (int j = 0; j < kCoeffs; j += 3) {
            const int li = int(std::sqrt(double(i)));
            const int lj = int(std::sqrt(double(j)));
            double sum = 0.0;
            for (const Node& n : rule) {
                sum += n.weight * sh_oracle(li, i - li * li - li, n.w) * sh_oracle(lj, j - lj * lj - lj, n.w);
            }
            worst = std::max(worst, std::abs(sum - (i == j ? 1.0 : 0.0)));
        }
    }
    EXPECT_LE(worst, 1e-12);
}

TEST(ShEval, Orthonormal) {
    const auto rule = sphere_rule(32, 64);
    std::vector<std::array<float, kCoeffs>> y;
    y.reserve(rule.size());
    for (const Node& n : rule) {
        y.push_back(eval_float(n.w));
    }
    double worst = 0.0;
    for (int i = 0; i < kCoeffs; ++i) {
        for (int j = i; j < kCoeffs; ++j) {
            double sum = 0.0;
            for (std::size_t k = 0; k < rule.size(); ++k) {
                sum += rule[k].weight * double(y[k][i]) * double(y[k][j]);
            }
            const double err = std::abs(sum - (i == j ? 1.0 : 0.0));
            worst = std::max(worst, err);
            EXPECT_LE(err, 1e-5) << "<Y_" << i << ", Y_" << j << "> = " << sum;
        }
    }
    std::printf("[ measured ] orthonormality max |<Yi,Yj> - dij| = %.3g\n", worst);
}

TEST(ShEval, BandSumOfSquares) {
    // Unsoeld's theorem: sum_m Y_lm(w)^2 = (2l+1)/(4 pi) for every unit w.
    std::mt19937 rng(11);
    for (int n = 0; n < 1000; ++n) {
        const Dir w = random_unit(rng);
        const auto y = eval_float(w);
        for (int l = 0; l < kBands; ++l) {
            double sum = 0.0;
            for (int m = -l; m <= l; ++m) {
                sum += double(y[ps::sh_index(l, m)]) * double(y[ps::sh_index(l, m)]);
            }
            const double expected = (2.0 * l + 1.0) / (4.0 * kPi);
            EXPECT_NEAR(sum, expected, 1e-5 * expected) << "l = " << l;
        }
    }
}

TEST(ShEval, BandOneConvention) {
    // Y_1,-1 = -c y, Y_1,0 = c z, Y_1,1 = -c x with c = sqrt(3 / (4 pi)) = 0.488603.
    const double c = std::sqrt(3.0 / (4.0 * kPi));
    EXPECT_NEAR(c, 0.488603, 1e-6);
    std::mt19937 rng(12);
    for (int n = 0; n < 200; ++n) {
        const Dir w = as_seen(random_unit(rng));
        const auto y = eval_float(w);
        EXPECT_NEAR(y[0], 1.0 / std::sqrt(4.0 * kPi), 1e-7);
        EXPECT_NEAR(y[1], -c * w.y, 1e-7);
        EXPECT_NEAR(y[2], c * w.z, 1e-7);
        EXPECT_NEAR(y[3], -c * w.x, 1e-7);
    }
}

TEST(ShEval, ClampedCosineProjection) {
    // max(0, z) vanishes on the lower hemisphere, so integrate the upper one alone, where it is a
    // polynomial and the rule is exact.
    const auto rule = sphere_rule(32, 64, 0.0, 1.0);
    std::array<double, kCoeffs> c{};
    for (const Node& n : rule) {
        const auto y = eval_float(n.w);
        for (int i = 0; i < kCoeffs; ++i) {
            c[i] += n.weight * n.w.z * double(y[i]);
        }
    }
    const double zonal[5] = {0.886227, 1.023327, 0.495416, 0.0, -0.110778};
    for (int l = 0; l < kBands; ++l) {
        for (int m = -l; m <= l; ++m) {
            const double got = c[ps::sh_index(l, m)];
            if (m != 0) {
                EXPECT_NEAR(got, 0.0, 1e-6) << "l = " << l << ", m = " << m;
            } else if (l < 5) {
                EXPECT_NEAR(got, zonal[l], 1e-4) << "l = " << l;
            } else if (l % 2 == 1) {
                EXPECT_NEAR(got, 0.0, 1e-6) << "odd l > 1 vanishes, l = " << l;
            }
        }
    }
}

TEST(ShEval, MatchesIndependentOracle) {
    std::mt19937 rng(13);
    std::vector<Dir> dirs = special_directions();
    for (int n = 0; n < 2000; ++n) {
        dirs.push_back(random_unit(rng));
    }
    std::array<double, kBands> worst{};
    std::array<Dir, kBands> worst_at{};
    std::array<int, kBands> worst_m{};
    for (const Dir& d : dirs) {
        const Dir w = as_seen(normalized(d));
        const auto y = eval_float(w);
        for (int l = 0; l < kBands; ++l) {
            for (int m = -l; m <= l; ++m) {
                const double expected = sh_oracle(l, m, w);
                const double err = std::abs(double(y[ps::sh_index(l, m)]) - expected);
                if (err > worst[l]) {
                    worst[l] = err;
                    worst_at[l] = w;
                    worst_m[l] = m;
                }
            }
        }
    }
    for (int l = 0; l < kBands; ++l) {
        std::printf(
            "[ measured ] band %d: max |sh_eval - oracle| = %.3g (m = %d at %.9f %.9f %.9f, |w|-1 = %.3g)\n",
            l, worst[l], worst_m[l], worst_at[l].x, worst_at[l].y, worst_at[l].z,
            std::sqrt(dot(worst_at[l], worst_at[l])) - 1.0);
        EXPECT_LE(worst[l], oracle_tolerance(l)) << "band " << l;
    }
}

TEST(ShEval, FiniteAtPolesAndAxesAndWritesOnlyItsBands) {
    struct Input {
        ps::vec3 w;
        bool unit;
    };
    std::vector<Input> inputs;
    for (const Dir& d : special_directions()) {
        inputs.push_back({to_float(normalized(d)), true});
    }
    // Signed zeros, where a sign test (x < 0, z >= 0) could take an unexpected branch.
    inputs.push_back({ps::vec3(-0.0f, 0.0f, -1.0f), true});
    inputs.push_back({ps::vec3(0.0f, -0.0f, 1.0f), true});
    inputs.push_back({ps::vec3(-0.0f, -0.0f, 1.0f), true});
    inputs.push_back({ps::vec3(-1.0f, -0.0f, -0.0f), true});
    inputs.push_back({ps::vec3(-0.0f, -1.0f, 0.0f), true});
    // Not a direction at all, but what a normalised zero vector can turn into: must stay finite.
    inputs.push_back({ps::vec3(0.0f, 0.0f, -0.0f), false});
    const float sentinel = 12345.0f;
    for (int bands = 1; bands <= kBands; ++bands) {
        for (const Input& in : inputs) {
            float y[kCoeffs];
            std::fill(std::begin(y), std::end(y), sentinel);
            ps::sh_eval(in.w, bands, y);
            const Dir wd{double(in.w.x), double(in.w.y), double(in.w.z)};
            for (int i = 0; i < kCoeffs; ++i) {
                if (i >= bands * bands) {
                    ASSERT_EQ(y[i], sentinel) << "bands " << bands << " wrote y[" << i << "]";
                    continue;
                }
                ASSERT_TRUE(std::isfinite(y[i])) << "bands " << bands << ", i " << i << " at (" << wd.x
                                                 << ", " << wd.y << ", " << wd.z << ")";
                ASSERT_NE(y[i], sentinel) << "bands " << bands << " left y[" << i << "] unwritten";
                if (in.unit) {
                    const int l = int(std::sqrt(double(i)));
                    EXPECT_NEAR(y[i], sh_oracle(l, i - l * l - l, wd), oracle_tolerance(l))
                        << "i " << i << " at (" << wd.x << ", " << wd.y << ", " << wd.z << ")";
                }
            }
        }
    }
}

TEST(ShEvalBandGrad, ValuesMatchShEval) {
    std::mt19937 rng(14);
    std::vector<Dir> dirs = special_directions();
    for (int n = 0; n < 500; ++n) {
        dirs.push_back(random_unit(rng));
    }
    for (const Dir& d : dirs) {
        const auto y = eval_float(normalized(d));
        for (int l = 0; l < kBands; ++l) {
            float value[ps::SH_MAX_BAND_WIDTH];
            ps::vec3 grad[ps::SH_MAX_BAND_WIDTH];
            ps::sh_eval_band_grad(l, to_float(normalized(d)), value, grad);
            for (int m = -l; m <= l; ++m) {
                ASSERT_NEAR(value[m + l], y[ps::sh_index(l, m)], 1e-6) << "l = " << l << ", m = " << m;
                ASSERT_TRUE(std::isfinite(grad[m + l].x) && std::isfinite(grad[m + l].y) &&
                            std::isfinite(grad[m + l].z));
            }
        }
    }
}

TEST(ShEvalBandGrad, TangentialGradientMatchesCentralDifference) {
    std::mt19937 rng(15);
    const double h = 1e-3;
    std::array<double, kBands> worst{};
    for (int n = 0; n < 300; ++n) {
        const Dir w = random_unit(rng);
        const Dir t1 = random_tangent(rng, w);
        const Dir t2 = cross(w, t1);
        for (int l = 0; l < kBands; ++l) {
            float value[ps::SH_MAX_BAND_WIDTH];
            ps::vec3 grad[ps::SH_MAX_BAND_WIDTH];
            ps::sh_eval_band_grad(l, to_float(w), value, grad);
            // sum_m |grad_tan Y_lm|^2 <= l (l+1) (2l+1) / (4 pi) bounds every function of the band.
            const double scale = std::sqrt((2.0 * l + 1.0) / (4.0 * kPi) * std::max(1.0, l * (l + 1.0)));
            double grad_sq = 0.0;
            for (const Dir& t : {t1, t2}) {
                // Geodesic through w along t: w(e) = cos(e) w + sin(e) t, w'(0) = t.
                const auto at = [&](double e) {
                    return Dir{std::cos(e) * w.x + std::sin(e) * t.x, std::cos(e) * w.y + std::sin(e) * t.y,
                               std::cos(e) * w.z + std::sin(e) * t.z};
                };
                const auto yp = eval_float(at(h));
                const auto ym = eval_float(at(-h));
                for (int m = -l; m <= l; ++m) {
                    const Dir g{grad[m + l].x, grad[m + l].y, grad[m + l].z};
                    // The tangential part: t is orthogonal to w, so (g - (g.w) w) . t = g . t.
                    const double radial = dot(g, w);
                    const Dir g_tan{g.x - radial * w.x, g.y - radial * w.y, g.z - radial * w.z};
                    const double analytic = dot(g_tan, t);
                    grad_sq += analytic * analytic;
                    const int i = ps::sh_index(l, m);
                    const double numeric = (double(yp[i]) - double(ym[i])) / (2.0 * h);
                    const double err = std::abs(analytic - numeric);
                    worst[l] = std::max(worst[l], err / scale);
                    ASSERT_LE(err, 1e-3 * scale) << "l = " << l << ", m = " << m;
                }
            }
            // Differentiating the addition theorem twice: sum_m |grad_tan Y_lm|^2 = l (l+1) (2l+1) / (4 pi).
            const double expected = l * (l + 1.0) * (2.0 * l + 1.0) / (4.0 * kPi);
            EXPECT_NEAR(grad_sq, expected, 1e-5 * std::max(expected, 1.0)) << "l = " << l;
        }
    }
    for (int l = 0; l < kBands; ++l) {
        std::printf("[ measured ] band %d: max |grad - central difference| / scale = %.3g\n", l, worst[l]);
    }
}

TEST(ShEval, AdditionTheorem) {
    // A zonal lobe about axis a, written in SH as Y_lm(a), evaluates at w to (2l+1)/(4 pi) P_l(a . w):
    // rotating the coefficients equals rotating the function.
    std::mt19937 rng(16);
    std::array<double, kBands> worst{};
    for (int n = 0; n < 200; ++n) {
        const Dir a = as_seen(random_unit(rng));
        const auto ya = eval_float(a);
        for (int k = 0; k < 20; ++k) {
            const Dir w = as_seen(random_unit(rng));
            const auto yw = eval_float(w);
            for (int l = 0; l < kBands; ++l) {
                double sum = 0.0;
                for (int m = -l; m <= l; ++m) {
                    sum += double(ya[ps::sh_index(l, m)]) * double(yw[ps::sh_index(l, m)]);
                }
                const double peak = (2.0 * l + 1.0) / (4.0 * kPi);
                const double expected = peak * legendre(l, dot(normalized(a), normalized(w)));
                const double err = std::abs(sum - expected);
                worst[l] = std::max(worst[l], err / peak);
                // 2l+1 float products: measured <= 6.5e-7 of the peak.
                ASSERT_LE(err, 2e-6 * peak) << "l = " << l;
            }
        }
    }
    for (int l = 0; l < kBands; ++l) {
        std::printf("[ measured ] band %d: addition theorem max error / peak = %.3g\n", l, worst[l]);
    }
}

} // namespace
