// Tests of the ZH fit in shaders/common/zh.h: one rotated zonal lobe g* Y_lm(s) per band. The float code
// is checked against exact lobes, against a dense double-precision search for the best axis, and against
// the paper's candidate-only mode. Oracles here are double and do not use the header's SH code.
#include "common/cxx.h"
#include "support/directions.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

namespace {

namespace ps = pelt::shader;

constexpr double kPi = 3.14159265358979323846;
constexpr int kBands = ps::SH_MAX_BANDS;
constexpr int kCoeffs = ps::SH_MAX_COEFFS;
constexpr int kWidth = ps::SH_MAX_BAND_WIDTH;

using namespace pelt::test::sphere;

// ---- Double oracle of one SH band through angles: Y_lm = K_l^m P_l^|m|(cos theta) trig(m phi). ----

double factorial(int n) {
    double f = 1.0;
    for (int k = 2; k <= n; ++k) {
        f *= k;
    }
    return f;
}

struct BandOracle {
    int l;
    std::array<double, kWidth> k{}; // K_l^|m| (times sqrt 2 for m != 0), indexed m + l

    explicit BandOracle(int band) : l(band) {
        for (int m = -l; m <= l; ++m) {
            const int am = std::abs(m);
            k[m + l] = std::sqrt((2.0 * l + 1.0) / (4.0 * kPi) * factorial(l - am) / factorial(l + am)) *
                       (m == 0 ? 1.0 : std::sqrt(2.0));
        }
    }

    // y[m + l] = Y_lm(d) for m = -l..l.
    void eval(Dir d, double* y) const {
        const Dir w = normalized(d);
        const double ct = w.z;
        const double st = std::hypot(w.x, w.y);
        const double phi = std::atan2(w.y, w.x);
        double p_mm = 1.0; // P_m^m with the Condon-Shortley phase
        for (int m = 0; m <= l; ++m) {
            if (m > 0) {
                p_mm *= -(2.0 * m - 1.0) * st;
            }
            double p_prev = 0.0;
            double p = p_mm;
            for (int j = m + 1; j <= l; ++j) {
                const double next = ((2.0 * j - 1.0) * ct * p - (j + m - 1.0) * p_prev) / (j - m);
                p_prev = p;
                p = next;
            }
            if (m == 0) {
                y[l] = k[l] * p;
            } else {
                y[l + m] = k[l + m] * std::cos(m * phi) * p;
                y[l - m] = k[l - m] * std::sin(m * phi) * p;
            }
        }
    }

    double p(Dir d, const double* f) const {
        double y[kWidth];
        eval(d, y);
        double sum = 0.0;
        for (int i = 0; i < 2 * l + 1; ++i) {
            sum += y[i] * f[i];
        }
        return sum;
    }

    // |f - g Y(s)| for a lobe (s, g).
    double residual(Dir s, double g, const double* f) const {
        double y[kWidth];
        eval(s, y);
        double sum = 0.0;
        for (int i = 0; i < 2 * l + 1; ++i) {
            sum += (f[i] - g * y[i]) * (f[i] - g * y[i]);
        }
        return std::sqrt(sum);
    }
};

double norm(int l, const double* f) {
    double sum = 0.0;
    for (int i = 0; i < 2 * l + 1; ++i) {
        sum += f[i] * f[i];
    }
    return std::sqrt(sum);
}

// The fit's inputs: K hemisphere candidates on a spherical Fibonacci spiral and their basis table.
struct Candidates {
    std::vector<ps::vec4> dirs;
    std::vector<float> basis;
    ps::ZhFitParams params{};

    explicit Candidates(int count) {
        const double golden = kPi * (3.0 - std::sqrt(5.0));
        for (int k = 0; k < count; ++k) {
            const double z = 1.0 - (k + 0.5) / count;
            const double r = std::sqrt(1.0 - z * z);
            const ps::vec3 w = to_float({r * std::cos(k * golden), r * std::sin(k * golden), z});
            dirs.push_back(ps::vec4(w, 0.0f));
            float y[kCoeffs];
            ps::sh_eval(w, kBands, y);
            basis.insert(basis.end(), std::begin(y), std::end(y));
        }
        params.candidate_count = uint32_t(count);
        params.mode = ps::ZH_MODE_REFINED;
        params.candidate_step = float(std::sqrt(2.0 * kPi / count));
    }

    ps::vec4 fit(int l, const float (&f)[kWidth], uint32_t mode) const {
        ps::ZhFitParams p = params;
        p.mode = mode;
        return ps::zh_fit_band(dirs.data(), basis.data(), p, kCoeffs, l, f);
    }
};

const Candidates& candidates_512() {
    static const Candidates c(512);
    return c;
}

// Random band coefficients, in float for the code and double for the oracles (the same values).
void random_band(std::mt19937& rng, int l, float (&f)[kWidth], double (&fd)[kWidth]) {
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < kWidth; ++i) {
        f[i] = i < 2 * l + 1 ? float(n(rng)) : 0.0f;
        fd[i] = double(f[i]);
    }
}

// The best axis by brute force in double: the best of `dirs` (precomputed band values), then a pattern
// search on the sphere with a shrinking step. |p| is smooth, so this converges to the local maximum of
// the best sample's basin; with 200000 samples (spacing ~0.008 rad, far below the ~0.3 rad width of a
// band-7 peak) that is the global one.
struct BruteForce {
    const BandOracle& oracle;
    std::vector<Dir> dirs;
    std::vector<double> table; // dirs.size() x (2l+1)

    BruteForce(const BandOracle& o, int count, std::mt19937& rng) : oracle(o) {
        const int w = 2 * o.l + 1;
        dirs.reserve(count);
        table.resize(std::size_t(count) * w);
        for (int i = 0; i < count; ++i) {
            dirs.push_back(random_unit(rng));
            o.eval(dirs.back(), &table[std::size_t(i) * w]);
        }
    }

    Dir best_axis(const double* f) const {
        const int w = 2 * oracle.l + 1;
        double best = -1.0;
        Dir s{0, 0, 1};
        for (std::size_t i = 0; i < dirs.size(); ++i) {
            double p = 0.0;
            for (int m = 0; m < w; ++m) {
                p += table[i * w + m] * f[m];
            }
            if (std::abs(p) > best) {
                best = std::abs(p);
                s = dirs[i];
            }
        }
        return polish(s, f);
    }

    Dir polish(Dir s, const double* f) const {
        double best = std::abs(oracle.p(s, f));
        for (double step = 1e-2; step > 1e-13;) {
            // Tangent frame at s from any vector not parallel to it.
            const Dir helper = std::abs(s.z) < 0.9 ? Dir{0, 0, 1} : Dir{1, 0, 0};
            const Dir t1 = normalized(cross(s, helper));
            const Dir t2 = cross(s, t1);
            bool improved = false;
            for (int k = 0; k < 8; ++k) {
                const double a = 2.0 * kPi * k / 8.0;
                const double u = step * std::cos(a);
                const double v = step * std::sin(a);
                const Dir c = normalized(
                    {s.x + u * t1.x + v * t2.x, s.y + u * t1.y + v * t2.y, s.z + u * t1.z + v * t2.z});
                const double pc = std::abs(oracle.p(c, f));
                if (pc > best) {
                    best = pc;
                    s = c;
                    improved = true;
                }
            }
            if (!improved) {
                step *= 0.5;
            }
        }
        return s;
    }
};

// ---- zh_tangent_frame ----

TEST(ZhTangentFrame, OrthonormalAndRightHanded) {
    std::mt19937 rng(21);
    std::vector<Dir> normals = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}, {1e-4, 0, -1}, {0, -1e-4, 1}};
    for (int i = 0; i < 2000; ++i) {
        normals.push_back(random_unit(rng));
    }
    for (const Dir& nd : normals) {
        const ps::vec3 n = to_float(normalized(nd));
        ps::vec3 t1;
        ps::vec3 t2;
        ps::zh_tangent_frame(n, t1, t2);
        const Dir a = to_double(t1);
        const Dir b = to_double(t2);
        const Dir c = to_double(n);
        EXPECT_NEAR(length(a), 1.0, 1e-6);
        EXPECT_NEAR(length(b), 1.0, 1e-6);
        EXPECT_NEAR(dot(a, b), 0.0, 1e-6);
        EXPECT_NEAR(dot(a, c), 0.0, 1e-6);
        EXPECT_NEAR(dot(b, c), 0.0, 1e-6);
        // Right-handed: t1 x t2 = n (not -n).
        const Dir x = cross(a, b);
        EXPECT_NEAR(x.x, c.x, 1e-6);
        EXPECT_NEAR(x.y, c.y, 1e-6);
        EXPECT_NEAR(x.z, c.z, 1e-6);
    }
}

// ---- Pure lobes are recovered ----

TEST(ZhFitBand, RecoversAPureRotatedLobe) {
    std::mt19937 rng(22);
    std::uniform_real_distribution<double> u(0.5, 2.0);
    const Candidates& cand = candidates_512();
    for (int l = 1; l < kBands; ++l) {
        double worst_cross = 0.0;
        double worst_dot = 0.0;
        double worst_lobe = 0.0;
        for (int trial = 0; trial < 50; ++trial) {
            const Dir a = random_unit(rng);
            const double g = (trial % 2 == 0 ? 1.0 : -1.0) * u(rng);
            float y[kCoeffs];
            ps::sh_eval(to_float(a), kBands, y);
            float f[kWidth] = {};
            for (int m = -l; m <= l; ++m) {
                f[m + l] = float(g * double(y[ps::sh_index(l, m)]));
            }
            const ps::vec4 fit = cand.fit(l, f, ps::ZH_MODE_REFINED);
            const Dir s = to_double(ps::vec3(fit));
            // The axis is canonical (upper hemisphere), so it is a or -a: measure |s x a| (the sine of the
            // angle between the lines) and 1 - |s . a|.
            const double sin_angle = length(cross(s, a));
            const double one_minus_dot = 1.0 - std::abs(dot(s, a));
            worst_cross = std::max(worst_cross, sin_angle);
            worst_dot = std::max(worst_dot, one_minus_dot);
            EXPECT_LE(sin_angle, 1e-4) << "l = " << l << ", trial " << trial;
            EXPECT_NEAR(length(s), 1.0, 1e-6);
            // g* flips sign with the axis for odd l; the lobe's coefficients are what must match.
            const bool flipped = dot(s, a) < 0.0;
            const double expected_g = (flipped && l % 2 == 1) ? -g : g;
            EXPECT_NEAR(fit.w, expected_g, 1e-4 * std::abs(g)) << "l = " << l;
            float ys[kCoeffs];
            ps::sh_eval(ps::vec3(fit), kBands, ys);
            for (int m = -l; m <= l; ++m) {
                const double lobe = double(fit.w) * double(ys[ps::sh_index(l, m)]);
                worst_lobe = std::max(worst_lobe, std::abs(lobe - f[m + l]) / std::abs(g));
                EXPECT_NEAR(lobe, f[m + l], 1e-4 * std::abs(g)) << "l = " << l << ", m = " << m;
            }
        }
        std::printf("[ measured ] band %d pure lobe: max |s x a| = %.3g, max 1 - |s . a| = %.3g, "
                    "max lobe error / |g| = %.3g\n",
                    l, worst_cross, worst_dot, worst_lobe);
    }
}

TEST(ZhCanonicalAxis, UpperHemisphereAndSameLobe) {
    std::mt19937 rng(23);
    std::vector<Dir> axes = {{0, 0, -1}, {0, 0, 1},      {1, 0, 0},      {-1, 0, 0},      {0, -1, 0},
                             {0, 1, 0},  {0.6, -0.8, 0}, {-0.6, 0.8, 0}, {0.6, 0.0, -0.8}};
    for (int i = 0; i < 500; ++i) {
        axes.push_back(random_unit(rng));
    }
    for (const Dir& ad : axes) {
        const ps::vec3 a = to_float(ad);
        const ps::vec3 c = ps::zh_canonical_axis(a);
        // Exactly a or -a.
        ASSERT_TRUE(c == a || c == -a);
        const bool upper = c.z > 0.0f || (c.z == 0.0f && (c.y > 0.0f || (c.y == 0.0f && c.x > 0.0f)));
        EXPECT_TRUE(upper) << "(" << c.x << ", " << c.y << ", " << c.z << ")";
        for (int l = 1; l < kBands; ++l) {
            float f[kWidth];
            double fd[kWidth];
            random_band(rng, l, f, fd);
            // The best lobe for a fixed axis, g(s) Y(s) with g(s) = 4 pi/(2l+1) p(s), is even in s.
            float ya[kCoeffs];
            float yc[kCoeffs];
            ps::sh_eval(a, kBands, ya);
            ps::sh_eval(c, kBands, yc);
            const double ga = 4.0 * kPi / (2 * l + 1) * double(ps::zh_band_value(l, a, f));
            const double gc = 4.0 * kPi / (2 * l + 1) * double(ps::zh_band_value(l, c, f));
            for (int m = -l; m <= l; ++m) {
                EXPECT_NEAR(ga * ya[ps::sh_index(l, m)], gc * yc[ps::sh_index(l, m)], 1e-5 * norm(l, fd));
            }
        }
    }
    // The equator's tie-breaks, spelled out.
    EXPECT_TRUE(ps::zh_canonical_axis(ps::vec3(-1, 0, 0)) == ps::vec3(1, 0, 0));
    EXPECT_TRUE(ps::zh_canonical_axis(ps::vec3(0.6f, -0.8f, 0)) == ps::vec3(-0.6f, 0.8f, 0));
    EXPECT_TRUE(ps::zh_canonical_axis(ps::vec3(0.6f, -0.8f, -0.0f)) == ps::vec3(-0.6f, 0.8f, 0));
    EXPECT_TRUE(ps::zh_canonical_axis(ps::vec3(0, 0, -1)) == ps::vec3(0, 0, 1));
}

// ---- Closed forms (bands 1 and 2) are global optima ----

void expect_closed_form_optimal(int l, std::uint32_t seed) {
    std::mt19937 rng(seed);
    const BandOracle oracle(l);
    std::vector<Dir> probes;
    for (int i = 0; i < 20000; ++i) {
        probes.push_back(random_unit(rng));
    }
    std::vector<std::array<double, kWidth>> cases;
    for (int trial = 0; trial < 40; ++trial) {
        float f[kWidth];
        double fd[kWidth];
        random_band(rng, l, f, fd);
        std::array<double, kWidth> c{};
        std::copy(std::begin(fd), std::end(fd), c.begin());
        cases.push_back(c);
    }
    // Structured cases: a single coefficient, degenerate eigenvalues for band 2 (zonal, +-lambda pairs).
    for (int i = 0; i < 2 * l + 1; ++i) {
        std::array<double, kWidth> c{};
        c[i] = i % 2 == 0 ? 1.0 : -0.7;
        cases.push_back(c);
    }
    for (const auto& c : cases) {
        float f[kWidth];
        for (int i = 0; i < kWidth; ++i) {
            f[i] = float(c[i]);
        }
        const ps::vec3 s = l == 1 ? ps::zh_band1_axis(f) : ps::zh_band2_axis(f);
        EXPECT_NEAR(length(to_double(s)), 1.0, 1e-6);
        const double at_s = std::abs(oracle.p(to_double(s), c.data()));
        double best_probe = 0.0;
        for (const Dir& w : probes) {
            best_probe = std::max(best_probe, std::abs(oracle.p(w, c.data())));
        }
        EXPECT_GE(at_s, best_probe * (1.0 - 1e-6)) << "l = " << l;
        // zh_fit_band in refined mode uses the same closed form.
        const ps::vec4 fit = candidates_512().fit(l, f, ps::ZH_MODE_REFINED);
        EXPECT_GE(std::abs(oracle.p(to_double(ps::vec3(fit)), c.data())), best_probe * (1.0 - 1e-6));
    }
}

TEST(ZhFitBand, BandOneClosedFormIsOptimal) {
    expect_closed_form_optimal(1, 24);
}

TEST(ZhFitBand, BandTwoClosedFormIsOptimal) {
    expect_closed_form_optimal(2, 25);
}

// ---- Refined mode vs the paper's mode vs brute force ----

// Residuals |f - g* Y(s)| (double) of one random band's fits, each from the lobe the code returned.
struct FitResiduals {
    double norm_f;
    double refined;
    double paper;
    double local;  // the refined axis polished further in double: its basin's true maximum
    double global; // the brute-force optimum
};

std::vector<FitResiduals> compare_fits(int l, int trials, std::uint32_t seed) {
    std::mt19937 rng(seed);
    const Candidates& cand = candidates_512();
    const BandOracle oracle(l);
    const BruteForce brute(oracle, 200000, rng);
    const double c = 4.0 * kPi / (2 * l + 1);
    std::vector<FitResiduals> out;
    for (int trial = 0; trial < trials; ++trial) {
        float f[kWidth];
        double fd[kWidth];
        random_band(rng, l, f, fd);
        const ps::vec4 refined = cand.fit(l, f, ps::ZH_MODE_REFINED);
        const ps::vec4 paper = cand.fit(l, f, ps::ZH_MODE_PAPER);
        const Dir s_refined = to_double(ps::vec3(refined));
        const Dir s_local = brute.polish(s_refined, fd);
        const Dir s_global = brute.best_axis(fd);
        out.push_back({norm(l, fd), oracle.residual(s_refined, refined.w, fd),
                       oracle.residual(to_double(ps::vec3(paper)), paper.w, fd),
                       oracle.residual(s_local, c * oracle.p(s_local, fd), fd),
                       oracle.residual(s_global, c * oracle.p(s_global, fd), fd)});
    }
    return out;
}

// Within 1e-5 of a reference residual; the 1e-6 |f| floor is float rounding where the residual is ~0
// (band 1, whose every coefficient vector is exactly a lobe).
bool close_to_optimum(double residual, double reference, double norm_f) {
    return residual <= reference * (1.0 + 1e-5) + 1e-6 * norm_f;
}

TEST(ZhFitBand, RefinedNeverWorseThanPaperAndLocallyOptimal) {
    for (int l = 1; l < kBands; ++l) {
        const auto fits = compare_fits(l, 40, 26 + std::uint32_t(l));
        int missed_global = 0;
        double worst_global = 0.0;
        double gain = 0.0;
        for (std::size_t t = 0; t < fits.size(); ++t) {
            const FitResiduals& r = fits[t];
            EXPECT_LE(r.refined, r.paper + 1e-6 * r.norm_f) << "l = " << l << ", trial " << t;
            // Newton's method must reach the maximum of the basin it starts in.
            EXPECT_TRUE(close_to_optimum(r.refined, r.local, r.norm_f))
                << "l = " << l << ", trial " << t << ": " << r.refined << " vs local optimum " << r.local;
            if (l <= 2) {
                // Closed forms: the global optimum.
                EXPECT_TRUE(close_to_optimum(r.refined, r.global, r.norm_f))
                    << "l = " << l << ", trial " << t << ": " << r.refined << " vs " << r.global;
            }
            missed_global += close_to_optimum(r.refined, r.global, r.norm_f) ? 0 : 1;
            worst_global = std::max(worst_global, (r.refined - r.global) / r.norm_f);
            gain += (r.paper - r.refined) / r.norm_f / double(fits.size());
        }
        std::printf("[ measured ] band %d: refined misses the global optimum in %d/%zu (worst (refined - "
                    "optimum) / |f| = %.3g), "
                    "mean (paper - refined) / |f| = %.3g\n",
                    l, missed_global, fits.size(), worst_global, gain);
    }
}

// Refining only the best of the K candidates converges to the wrong peak when another basin holds the
// global maximum but its best sample is lower (measured: 19 of 500 random bands, l = 3..7, residual up to
// 4.5% above the optimum; the best 2 peaks missed 1/500, the best 3 none). zh_fit_band therefore refines
// the best candidate of each of its ZH_PEAKS highest peaks; this checks it reaches the global optimum.
TEST(ZhFitBand, RefinedMatchesGlobalBruteForce) {
    for (int l = 3; l < kBands; ++l) {
        const auto fits = compare_fits(l, 40, 26 + std::uint32_t(l));
        for (std::size_t t = 0; t < fits.size(); ++t) {
            EXPECT_TRUE(close_to_optimum(fits[t].refined, fits[t].global, fits[t].norm_f))
                << "l = " << l << ", trial " << t << ": " << fits[t].refined << " vs " << fits[t].global;
        }
    }
}

TEST(ZhFitBand, ZeroCoefficients) {
    const Candidates& cand = candidates_512();
    for (int l = 1; l < kBands; ++l) {
        for (const std::uint32_t mode : {ps::ZH_MODE_PAPER, ps::ZH_MODE_REFINED}) {
            const float f[kWidth] = {};
            const ps::vec4 fit = cand.fit(l, f, mode);
            ASSERT_TRUE(std::isfinite(fit.x) && std::isfinite(fit.y) && std::isfinite(fit.z));
            EXPECT_NEAR(length(to_double(ps::vec3(fit))), 1.0, 1e-6) << "l = " << l << ", mode " << mode;
            EXPECT_EQ(fit.w, 0.0f) << "l = " << l << ", mode " << mode;
        }
    }
}

} // namespace
