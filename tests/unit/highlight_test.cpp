// The hair fibres' highlight (docs/rendering.md "Highlights"): Kajiya and Kay's lobe highlight_lobe, the
// per-voxel hair direction hair_direction and the transfer towards a light transfer_toward
// (shaders/common/highlight.h), each against an independent computation in double, and the directional
// light that stands for an environment, engine::dominant_light (engine/src/lighting.cpp), on lightings
// whose dominant light is known in closed form.
#include "common/cxx.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <string>

#include "pelt/core/error.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/shell_renderer.h"

namespace {

namespace ps = pelt::shader;
namespace engine = pelt::engine;

constexpr double kPi = 3.14159265358979323846;

// One float ulp of 1 (2^-23): the scale of a float rounding step in the quantities below, all of size <= 1.
constexpr double kUlp = 1.1920928955078125e-7;

// Uniform on the sphere: a normalised Gaussian vector.
glm::dvec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    for (;;) {
        const glm::dvec3 d(n(rng), n(rng), n(rng));
        if (glm::dot(d, d) > 1e-12) {
            return glm::normalize(d);
        }
    }
}

// Two unit vectors completing the unit t to an orthonormal frame (t, u, w).
void frame_of(glm::dvec3 t, glm::dvec3& u, glm::dvec3& w) {
    const glm::dvec3 other = std::abs(t.x) < 0.8 ? glm::dvec3(1.0, 0.0, 0.0) : glm::dvec3(0.0, 1.0, 0.0);
    u = glm::normalize(glm::cross(t, other));
    w = glm::cross(t, u);
}

// The unit vector at polar angle `angle` from t and azimuth `azimuth` about it, in the frame (t, u, w).
glm::dvec3 at_angle(glm::dvec3 t, glm::dvec3 u, glm::dvec3 w, double angle, double azimuth) {
    return std::cos(angle) * t + std::sin(angle) * (std::cos(azimuth) * u + std::sin(azimuth) * w);
}

// The cosine to the mirror cone, sin_l sin_v - (t . l)(t . v), in double from the float inputs as given.
double cone_cosine(ps::vec3 t, ps::vec3 l, ps::vec3 v) {
    const double tl = glm::dot(glm::dvec3(t), glm::dvec3(l));
    const double tv = glm::dot(glm::dvec3(t), glm::dvec3(v));
    return std::sqrt(std::max(1.0 - tl * tl, 0.0)) * std::sqrt(std::max(1.0 - tv * tv, 0.0)) - tl * tv;
}

// How far the float sine sqrt(max(1 - (t . x)^2, 0)) may be from the true sine s of unit float vectors:
// t . x is within 1.5 ulps (of 1) of its value, so 1 - (t . x)^2 within 5 ulps e, and sqrt(s^2 + e) - s is at
// most min(e / (2 s), sqrt(e)); plus the sqrt's own ulp. Near s = 0 this is sqrt(5 ulps) = 7.7e-4: the sine
// of a vector's angle to itself is only known to that.
double sine_error(double s) {
    const double e = 5.0 * kUlp;
    return (s > 0.0 ? std::min(e / (2.0 * s), std::sqrt(e)) : std::sqrt(e)) + kUlp;
}

// How far the float cosine to the cone may be from c: the sines' errors (each times a sine <= 1), the two
// dots' 1.5 ulps (each times a |t . x| <= 1), the product's and the difference's roundings: 5 ulps.
double cosine_error(double sin_l, double sin_v) {
    return sine_error(sin_l) + sine_error(sin_v) + 5.0 * kUlp;
}

// How far the float lobe may be from the double c^p for a cosine off by at most delta: c^p is increasing and
// convex for p >= 1, so (c + delta)^p - c^p bounds the change either way; plus 1e-5 relative for the float
// pow's own error, and float's least normal number, below which pow underflows to a subnormal or 0 (c^200
// does for c < 0.65).
double lobe_tolerance(double c, double p, double delta) {
    const double expected = std::pow(std::max(c, 0.0), p);
    return 1e-5 * expected + (std::pow(std::max(c + delta, 0.0), p) - expected) +
           double(std::numeric_limits<float>::min());
}

// The sine of x's angle to t, in double.
double sine_of(ps::vec3 t, ps::vec3 x) {
    const double c = glm::dot(glm::dvec3(t), glm::dvec3(x));
    return std::sqrt(std::max(1.0 - c * c, 0.0));
}

// The exponents the tests use: a broad lobe, non-integer ones, the renderer's default (48) and a sharp one.
constexpr float kExponents[] = {1.0f, 2.5f, 8.0f, 48.0f, 200.0f};

// On the cone t . v = -t . l the cosine is sin^2 + cos^2 = 1: the lobe peaks at exactly 1, whatever the
// exponent, the angle of l to t and the azimuths of l and v about t.
TEST(HighlightLobe, IsOneOnTheMirrorCone) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> azimuth(0.0, 2.0 * kPi);
    double worst = 0.0;
    for (int trial = 0; trial < 50; ++trial) {
        const glm::dvec3 t = random_unit(rng);
        glm::dvec3 u;
        glm::dvec3 w;
        frame_of(t, u, w);
        for (const double angle : {0.05, 0.4, 1.0, kPi / 2.0, 2.2, 3.1}) {
            const glm::dvec3 l = at_angle(t, u, w, angle, azimuth(rng));
            // cos(pi - angle) = -cos(angle): v's angle to t mirrors l's.
            const glm::dvec3 v = at_angle(t, u, w, kPi - angle, azimuth(rng));
            ASSERT_NEAR(glm::dot(t, v), -glm::dot(t, l), 1e-12);
            for (const float p : kExponents) {
                const float s = ps::highlight_lobe(ps::vec3(t), ps::vec3(l), ps::vec3(v), p);
                worst = std::max(worst, std::abs(double(s) - 1.0));
                // The cosine is at its maximum on the cone, so the inputs' rounding to float moves it only
                // to second order; what is left is the float arithmetic's few ulps of 1, which the power
                // multiplies by p: 1e-6, or 4 ulps per unit of exponent for the sharp lobes.
                EXPECT_NEAR(s, 1.0f, std::max(1e-6, 4.0 * kUlp * p))
                    << "angle " << angle << ", exponent " << p;
            }
        }
    }
    std::printf("[ measured ] highlight lobe on the mirror cone: worst |S - 1| %.2e\n", worst);
}

// A hair has no preferred end: negating t negates both dot products exactly (rounding is symmetric about
// 0), and the lobe uses only their squares and their product, so the result is bit for bit the same.
TEST(HighlightLobe, IsSymmetricUnderReversingTheTangent) {
    std::mt19937 rng(12);
    int lit = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        const ps::vec3 t(random_unit(rng));
        const ps::vec3 l(random_unit(rng));
        const ps::vec3 v(random_unit(rng));
        for (const float p : kExponents) {
            const float s = ps::highlight_lobe(t, l, v, p);
            EXPECT_EQ(ps::highlight_lobe(-t, l, v, p), s) << trial;
            lit += s > 0.0f ? 1 : 0;
        }
    }
    EXPECT_GT(lit, 1000); // the lobes compared are not all 0
}

// A negative cosine to the cone is no reflection: the lobe is exactly 0, not a power of a negative number.
TEST(HighlightLobe, IsZeroAwayFromTheCone) {
    const glm::dvec3 t = glm::normalize(glm::dvec3(0.3, -0.5, 0.8));
    glm::dvec3 u;
    glm::dvec3 w;
    frame_of(t, u, w);
    // l and v on the same side of the hair at 30 degrees to it: cos = sin^2 - cos^2 = 1/4 - 3/4 = -1/2.
    const ps::vec3 l(at_angle(t, u, w, kPi / 6.0, 0.3));
    const ps::vec3 v(at_angle(t, u, w, kPi / 6.0, 0.3));
    ASSERT_NEAR(cone_cosine(ps::vec3(t), l, v), -0.5, 1e-6);
    for (const float p : kExponents) {
        EXPECT_EQ(ps::highlight_lobe(ps::vec3(t), l, v, p), 0.0f) << p;
    }
    // And everywhere a random triple's cosine, in double, is clearly negative (a margin of 1e-5 beyond the
    // float cosine's few-ulp error, so the two cannot disagree on its sign).
    std::mt19937 rng(13);
    int negative = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        const ps::vec3 tr(random_unit(rng));
        const ps::vec3 lr(random_unit(rng));
        const ps::vec3 vr(random_unit(rng));
        if (cone_cosine(tr, lr, vr) < -1e-5) {
            ++negative;
            for (const float p : kExponents) {
                EXPECT_EQ(ps::highlight_lobe(tr, lr, vr, p), 0.0f) << trial << ", exponent " << p;
            }
        }
    }
    EXPECT_GT(negative, 200); // random triples land on the dark side often
}

// For random unit vectors the lobe is max(0, sin_l sin_v - (t . l)(t . v))^p in double.
TEST(HighlightLobe, MatchesTheDoublePrecisionLobe) {
    std::mt19937 rng(14);
    int compared = 0;
    double worst = 0.0;
    for (int trial = 0; trial < 5000; ++trial) {
        const ps::vec3 t(random_unit(rng));
        const ps::vec3 l(random_unit(rng));
        const ps::vec3 v(random_unit(rng));
        const double c = cone_cosine(t, l, v);
        for (const float p : kExponents) {
            const double expected = c > 0.0 ? std::pow(c, double(p)) : 0.0;
            const double s = ps::highlight_lobe(t, l, v, p);
            const double tolerance = lobe_tolerance(c, double(p), cosine_error(sine_of(t, l), sine_of(t, v)));
            EXPECT_NEAR(s, expected, tolerance) << trial << ", exponent " << p << ", cosine " << c;
            worst = std::max(worst, std::abs(s - expected) / tolerance);
            ++compared;
        }
    }
    EXPECT_EQ(compared, 25000);
    std::printf("[ measured ] highlight lobe against double: worst error / tolerance %.3f\n", worst);
}

// l or v exactly along the hair (or against it): the sines are 0, and 1 - (t . x)^2 may round a step below 0
// (a float unit vector's t . t can be 1 + ulp), which the max keeps from a sqrt's NaN. With sin_l = 0 the
// cosine is -(t . l)(t . v), so the lobe is max(0, -(t . l)(t . v))^p: 1 for l = t, v = -t. When t . t rounds
// a step below 1 instead, the float sine of l's zero angle is sqrt(2 ulps) (sine_error), not 0; measured
// with v perpendicular to t and exponent 1, where the lobe is that sine itself.
TEST(HighlightLobe, IsFiniteAlongTheHair) {
    std::mt19937 rng(15);
    int past_one = 0;
    int short_of_one = 0;
    double worst_sine = 0.0;
    for (int trial = 0; trial < 200; ++trial) {
        const ps::vec3 t(random_unit(rng));
        const ps::vec3 v(random_unit(rng));
        past_one += glm::dot(t, t) > 1.0f ? 1 : 0;
        short_of_one += glm::dot(t, t) < 1.0f ? 1 : 0;
        for (const float p : kExponents) {
            for (const float sign : {1.0f, -1.0f}) {
                const ps::vec3 l = sign * t;
                const double c = -double(sign) * glm::dot(glm::dvec3(t), glm::dvec3(v));
                const double expected = c > 0.0 ? std::pow(c, double(p)) : 0.0;
                const double tolerance = lobe_tolerance(c, double(p), cosine_error(0.0, sine_of(t, v)));
                for (const float s : {ps::highlight_lobe(t, l, v, p), ps::highlight_lobe(t, v, l, p)}) {
                    ASSERT_TRUE(std::isfinite(s)) << trial << ", exponent " << p << ", sign " << sign;
                    EXPECT_NEAR(s, expected, tolerance) << trial << ", exponent " << p << ", sign " << sign;
                }
                // Along and against the hair at once: the cosine is (1 - (t . t)^2) + (t . t)^2 = 1 whichever
                // way t . t rounds, so the lobe is 1 as on the mirror cone (IsOneOnTheMirrorCone's bound).
                EXPECT_NEAR(ps::highlight_lobe(t, l, -l, p), 1.0f, std::max(1e-6, 4.0 * kUlp * p)) << trial;
                EXPECT_TRUE(std::isfinite(ps::highlight_lobe(t, l, l, p))) << trial;
            }
        }
        glm::dvec3 u;
        glm::dvec3 w;
        frame_of(glm::normalize(glm::dvec3(t)), u, w);
        const float along = ps::highlight_lobe(t, t, ps::vec3(u), 1.0f);
        EXPECT_LE(along, sine_error(0.0) + cosine_error(0.0, 1.0)) << trial; // a zero sine's error, at most
        worst_sine = std::max(worst_sine, double(along));
    }
    // Tangents a rounding step past unit length and short of it: the max's guard and the sine's error both
    // exercised.
    EXPECT_GT(past_one, 0);
    EXPECT_GT(short_of_one, 0);
    std::printf("[ measured ] highlight lobe at l = t: %d of 200 tangents with t . t > 1, %d with t . t < 1; "
                "worst float sine of a zero angle %.2e\n",
                past_one, short_of_one, worst_sine);
}

// The stored (x, y) back to a unit vector: x and y as stored, z = sqrt(1 - x^2 - y^2) >= 0.
TEST(HairDirection, IsTheUnitVectorAboveTheStoredXy) {
    // (0, 0) is straight up, exactly.
    EXPECT_EQ(ps::hair_direction(ps::vec2(0.0f, 0.0f)), ps::vec3(0.0f, 0.0f, 1.0f));
    int count = 0;
    for (int i = -40; i <= 40; ++i) {
        for (int j = -40; j <= 40; ++j) {
            const ps::vec2 xy(float(i) / 40.0f, float(j) / 40.0f);
            const double r2 = double(xy.x) * xy.x + double(xy.y) * xy.y;
            if (r2 > 1.0) {
                continue;
            }
            ++count;
            const ps::vec3 h = ps::hair_direction(xy);
            EXPECT_EQ(h.x, xy.x);
            EXPECT_EQ(h.y, xy.y);
            ASSERT_TRUE(std::isfinite(h.z)) << xy.x << ", " << xy.y;
            EXPECT_GE(h.z, 0.0f);
            // z^2 is 1 - r^2 up to 1 - x^2 - y^2's rounding in float (2 ulps of 1) and the sqrt's (1 ulp of
            // z^2): 4 ulps.
            EXPECT_NEAR(double(h.z) * h.z, 1.0 - r2, 4.0 * kUlp) << xy.x << ", " << xy.y;
            const double length = glm::length(glm::dvec3(h));
            EXPECT_NEAR(length, 1.0, 4.0 * kUlp) << xy.x << ", " << xy.y; // the same, halved by the sqrt
        }
    }
    EXPECT_GT(count, 4000); // pi 40^2 grid points inside the circle
}

// A filtered texel's (x, y) can lie a rounding step past the unit circle: z is then 0, not a NaN.
TEST(HairDirection, IsFinitePastTheUnitCircle) {
    for (const ps::vec2 xy : {ps::vec2(1.0f + 4e-7f, 0.0f), ps::vec2(0.0f, -1.0f - 4e-7f),
                              ps::vec2(0.6f, 0.8000002f), ps::vec2(-0.7071072f, 0.7071072f)}) {
        ASSERT_GT(double(xy.x) * xy.x + double(xy.y) * xy.y, 1.0); // really past the circle
        const ps::vec3 h = ps::hair_direction(xy);
        EXPECT_EQ(h.x, xy.x);
        EXPECT_EQ(h.y, xy.y);
        EXPECT_EQ(h.z, 0.0f) << xy.x << ", " << xy.y;
    }
}

// A voxel's lobes (g*_l, axis a_l), l = 1 .. 7, and g0.
struct Transfer {
    ps::vec4 lobes[ps::SHADING_MAX_LOBES];
    float g0;
};

// The transfer at d the long way: the lobes expanded to SH coefficients c_lm = g*_l Y_lm(a_l) (c_00 =
// g0 Y_00) with sh_eval, the series sum_lm c_lm Y_lm(d) summed in double, clamped to [0, 1]. Lobes
// l >= bands are left out, and so is a lobe with a zero axis; `unclamped` gets the sum before the clamp.
double transfer_reference(const Transfer& x, ps::vec3 d, int bands, double* unclamped = nullptr) {
    float yd[ps::SH_MAX_COEFFS];
    ps::sh_eval(d, bands, yd);
    double sum = double(x.g0) * yd[0] * yd[0];
    for (int l = 1; l < bands; ++l) {
        const glm::dvec3 axis(x.lobes[l - 1].y, x.lobes[l - 1].z, x.lobes[l - 1].w);
        if (glm::dot(axis, axis) == 0.0) {
            continue;
        }
        float ya[ps::SH_MAX_COEFFS];
        ps::sh_eval(ps::vec3(glm::normalize(axis)), bands, ya);
        for (int m = -l; m <= l; ++m) {
            const int i = ps::sh_index(l, m);
            sum += double(x.lobes[l - 1].x) * ya[i] * yd[i];
        }
    }
    if (unclamped != nullptr) {
        *unclamped = sum;
    }
    return std::clamp(sum, 0.0, 1.0);
}

// Random lobes: g0 = 4 pi g0_mean (+- g0_spread), and band l's peak contribution g*_l (2l + 1) / (4 pi)
// within
// +- band_amplitude, every lobe filled whatever the band count (those past it must be ignored).
Transfer random_transfer(std::mt19937& rng, double g0_mean, double g0_spread, double band_amplitude) {
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    Transfer x{};
    x.g0 = float(4.0 * kPi * (g0_mean + g0_spread * unit(rng)));
    for (int l = 1; l <= ps::SHADING_MAX_LOBES; ++l) {
        const ps::vec3 a(random_unit(rng));
        x.lobes[l - 1] = ps::vec4(float(4.0 * kPi * band_amplitude * unit(rng) / (2 * l + 1)), a.x, a.y, a.z);
    }
    return x;
}

// transfer_toward is the voxel's SH transfer at d, through the addition theorem and Bonnet's recursion
// instead of the basis functions: both against the expansion in SH coefficients, for every band count.
// Mild lobes keep most of the sums inside (0, 1), where nothing is clamped; strong ones ring past 1 and
// below 0, where the clamp must hold.
TEST(TransferToward, IsTheShTransferAtTheDirection) {
    std::mt19937 rng(21);
    int inside = 0;
    int above = 0;
    int below = 0;
    double worst = 0.0;
    for (int bands = 1; bands <= ps::SH_MAX_BANDS; ++bands) {
        for (int trial = 0; trial < 400; ++trial) {
            const bool strong = trial % 2 == 1;
            const Transfer x =
                strong ? random_transfer(rng, 0.5, 0.9, 0.5) : random_transfer(rng, 0.5, 0.3, 0.05);
            const ps::vec3 d(random_unit(rng));
            double unclamped = 0.0;
            const double expected = transfer_reference(x, d, bands, &unclamped);
            const float t = ps::transfer_toward(x.lobes, x.g0, d, bands);
            ASSERT_TRUE(std::isfinite(t));
            // Both sides add g0 / (4 pi) <= 1.4 and up to 7 bands of <= 0.5 each (the strong lobes), so
            // |sum| <= 4.9, from float basis functions and Legendre polynomials a few ulps off each: 1e-5 is
            // ~20 ulps of 4.9.
            EXPECT_NEAR(t, expected, 1e-5) << "bands " << bands << ", trial " << trial;
            worst = std::max(worst, std::abs(double(t) - expected));
            // Clear of the clamp's corners by more than the tolerance, so the classification is the code's.
            if (unclamped > 1e-4 && unclamped < 1.0 - 1e-4) {
                ++inside;
            } else if (unclamped > 1.0 + 1e-4) {
                ++above;
                EXPECT_EQ(t, 1.0f);
            } else if (unclamped < -1e-4) {
                ++below;
                EXPECT_EQ(t, 0.0f);
            }
        }
    }
    std::printf(
        "[ measured ] transfer_toward against the SH expansion: worst |error| %.2e; %d inside (0, 1), "
        "%d clamped at 1, %d at 0\n",
        worst, inside, above, below);
    EXPECT_GT(inside, 1200); // the mild half, nearly all of it
    EXPECT_GT(above, 100);
    EXPECT_GT(below, 100);
}

// A lobe whose axis is zero (a voxel with no preferred direction in that band) adds nothing, rather than a
// 0 / 0 NaN that the clamp would pass on.
TEST(TransferToward, ZeroAxisAddsNothing) {
    std::mt19937 rng(22);
    for (int bands = 2; bands <= ps::SH_MAX_BANDS; ++bands) {
        for (int trial = 0; trial < 50; ++trial) {
            Transfer x = random_transfer(rng, 0.5, 0.3, 0.05);
            const int zeroed = 1 + trial % (bands - 1); // some lobe l < bands
            x.lobes[zeroed - 1] = ps::vec4(0.3f, 0.0f, 0.0f, 0.0f);
            const ps::vec3 d(random_unit(rng));
            const float t = ps::transfer_toward(x.lobes, x.g0, d, bands);
            ASSERT_TRUE(std::isfinite(t)) << "bands " << bands << ", lobe " << zeroed;
            EXPECT_NEAR(t, transfer_reference(x, d, bands), 1e-5) << "bands " << bands; // as above
        }
    }
}

// A quantised axis is unit only to its storage's precision: the axes are normalised, so scaling them all
// by 0.9 changes nothing beyond rounding.
TEST(TransferToward, NormalisesTheAxes) {
    std::mt19937 rng(23);
    double worst = 0.0;
    for (int bands = 2; bands <= ps::SH_MAX_BANDS; ++bands) {
        for (int trial = 0; trial < 200; ++trial) {
            const Transfer x = random_transfer(rng, 0.5, 0.3, 0.05);
            Transfer scaled = x;
            for (ps::vec4& lobe : scaled.lobes) {
                lobe = ps::vec4(lobe.x, 0.9f * lobe.y, 0.9f * lobe.z, 0.9f * lobe.w);
            }
            const ps::vec3 d(random_unit(rng));
            const float t = ps::transfer_toward(x.lobes, x.g0, d, bands);
            const float s = ps::transfer_toward(scaled.lobes, scaled.g0, d, bands);
            // The cosine a_l . d moves by a couple of ulps; P_l's slope (<= l (l + 1) / 2 = 28) times the
            // mild lobes' peak contributions (<= 0.05 a band) keeps that under 1e-6 in all.
            EXPECT_NEAR(s, t, 1e-6) << "bands " << bands << ", trial " << trial;
            worst = std::max(worst, std::abs(double(s) - double(t)));
        }
    }
    std::printf("[ measured ] transfer_toward with the axes scaled by 0.9: worst change %.2e\n", worst);
}

// Rec. 709 luminance, the weights dominant_light takes the direction from.
double luminance(glm::dvec3 c) {
    return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b;
}

void expect_direction(glm::vec3 got, glm::dvec3 expected, const std::string& what) {
    for (int c = 0; c < 3; ++c) {
        // The gradient from float SH of unit size, normalised in float: a few ulps; 1e-5 is ~80.
        EXPECT_NEAR(got[c], expected[c], 1e-5) << what << ", component " << c;
    }
}

void expect_radiance(glm::vec3 got, glm::dvec3 expected, const std::string& what) {
    for (int c = 0; c < 3; ++c) {
        // A sum of B^2 <= 9 float products of the light's own float coefficients: 1e-5 relative.
        EXPECT_NEAR(got[c], expected[c], 1e-5 * std::abs(expected[c])) << what << ", channel " << c;
    }
}

// A single exactly normalised light, L_lm = pi E Y_lm(d): band 1 is pi E (3 / (4 pi)) d's, brightest along
// d, and the fit over bands 0 .. B-1 gives pi E sum Y_lm(d)^2 = E B^2 / 4, times 4 / B^2: E. For 2 bands
// the fit takes B = 2 and still gives E.
TEST(DominantLight, RecoversASingleLight) {
    std::mt19937 rng(31);
    std::uniform_real_distribution<double> radiance(0.1, 5.0);
    for (uint32_t bands = 2; bands <= uint32_t(ps::SH_MAX_BANDS); ++bands) {
        for (int trial = 0; trial < 20; ++trial) {
            const glm::dvec3 d = random_unit(rng);
            const glm::dvec3 e(radiance(rng), radiance(rng), radiance(rng));
            const std::string what = "bands " + std::to_string(bands) + ", trial " + std::to_string(trial);
            // The direction is normalised by directional_light: pass it at another length.
            const engine::ShLighting lighting =
                engine::directional_light(glm::vec3(2.5 * d), glm::vec3(e), bands);
            const std::optional<engine::DirectionalSource> light = engine::dominant_light(lighting);
            ASSERT_TRUE(light.has_value()) << what;
            expect_direction(light->direction, d, what);
            expect_radiance(light->radiance, glm::dvec3(glm::vec3(e)), what);
        }
    }
}

// No direction, no light: a single band has no band 1, and a constant ambient has a zero band 1.
TEST(DominantLight, NoneWithoutADirection) {
    for (uint32_t bands = 1; bands <= uint32_t(ps::SH_MAX_BANDS); ++bands) {
        EXPECT_FALSE(engine::dominant_light(engine::constant_ambient(glm::vec3(0.3f, 0.5f, 0.9f), bands)))
            << "ambient, bands " << bands;
    }
    const engine::ShLighting one_band =
        engine::directional_light(glm::vec3(0.2f, -0.4f, 0.9f), glm::vec3(1.0f, 2.0f, 3.0f), 1);
    ASSERT_EQ(one_band.coefficients.size(), 1u);
    EXPECT_FALSE(engine::dominant_light(one_band));
}

// An ambient lies in band 0 only: the direction stays the light's, and the fit's band 0 adds
// Y_00 A sqrt(4 pi) = A, times 4 / B^2, to the radiance. An ambient negative enough in a channel drives that
// channel's fit below 0, which reads as 0.
TEST(DominantLight, AmbientKeepsTheLightsDirection) {
    const glm::dvec3 d = glm::normalize(glm::dvec3(-0.3, 0.6, 0.74));
    const glm::dvec3 e(1.5, 1.0, 0.5);
    const glm::dvec3 a(0.05, 0.1, 0.02);
    for (uint32_t bands = 2; bands <= uint32_t(ps::SH_MAX_BANDS); ++bands) {
        const std::string what = "bands " + std::to_string(bands);
        engine::ShLighting lighting = engine::directional_light(glm::vec3(d), glm::vec3(e), bands);
        engine::accumulate(lighting, engine::constant_ambient(glm::vec3(a), bands));
        const std::optional<engine::DirectionalSource> light = engine::dominant_light(lighting);
        ASSERT_TRUE(light.has_value()) << what;
        expect_direction(light->direction, d, what);
        const double b = double(std::min(bands, 3u));
        expect_radiance(light->radiance,
                        glm::dvec3(glm::vec3(e)) + glm::dvec3(glm::vec3(a)) * (4.0 / (b * b)), what);

        // Green: 1 - 4 * 3 / B^2 < 0 for B = 2 and 3.
        engine::ShLighting dark_green = engine::directional_light(glm::vec3(d), glm::vec3(e), bands);
        engine::accumulate(dark_green, engine::constant_ambient(glm::vec3(0.0f, -3.0f, 0.0f), bands));
        const std::optional<engine::DirectionalSource> clipped = engine::dominant_light(dark_green);
        ASSERT_TRUE(clipped.has_value()) << what;
        expect_direction(clipped->direction, d, what);
        EXPECT_EQ(clipped->radiance.g, 0.0f) << what;
        EXPECT_NEAR(clipped->radiance.r, e.r, 1e-5 * e.r) << what; // as expect_radiance
    }
}

// Two lights E_1 from d_1 and E_2 from d_2: band 1 is (3 / 4) (E_1 d_1 + E_2 d_2)'s, so the direction is
// normalize(lum(E_1) d_1 + lum(E_2) d_2): on the arc between them, nearer the brighter.
TEST(DominantLight, TwoLightsGiveADirectionBetweenNearerTheBrighter) {
    struct Pair {
        glm::dvec3 d1;
        glm::dvec3 e1;
        glm::dvec3 d2;
        glm::dvec3 e2;
    };
    const Pair pairs[] = {
        {{1.0, 0.0, 0.3}, {2.0, 2.0, 2.0}, {-0.2, 1.0, 0.5}, {0.5, 0.5, 0.5}},
        {{1.0, 0.0, 0.0}, {1.0, 0.9, 0.8}, {0.0, 0.0, 1.0}, {0.3, 0.3, 0.3}},
        {{0.5, -0.5, 0.7}, {4.0, 3.0, 1.0}, {-0.6, 0.1, -0.2}, {1.0, 1.0, 3.0}},
    };
    for (uint32_t bands = 2; bands <= uint32_t(ps::SH_MAX_BANDS); ++bands) {
        int index = 0;
        for (const Pair& p : pairs) {
            const std::string what = "bands " + std::to_string(bands) + ", pair " + std::to_string(index++);
            const glm::dvec3 d1 = glm::normalize(p.d1);
            const glm::dvec3 d2 = glm::normalize(p.d2);
            engine::ShLighting lighting = engine::directional_light(glm::vec3(d1), glm::vec3(p.e1), bands);
            engine::accumulate(lighting, engine::directional_light(glm::vec3(d2), glm::vec3(p.e2), bands));
            const std::optional<engine::DirectionalSource> light = engine::dominant_light(lighting);
            ASSERT_TRUE(light.has_value()) << what;
            const glm::dvec3 d(light->direction);
            const double l1 = luminance(p.e1);
            const double l2 = luminance(p.e2);
            ASSERT_GT(l1, l2) << what; // the first light is the brighter
            expect_direction(light->direction, glm::normalize(l1 * d1 + l2 * d2), what);
            // Between them: in their plane (to the direction's 1e-5), and nearer each than they are to each
            // other; nearer the brighter.
            EXPECT_NEAR(glm::dot(d, glm::normalize(glm::cross(d1, d2))), 0.0, 1e-5) << what;
            EXPECT_GT(glm::dot(d, d1), glm::dot(d1, d2)) << what;
            EXPECT_GT(glm::dot(d, d2), glm::dot(d1, d2)) << what;
            EXPECT_GT(glm::dot(d, d1), glm::dot(d, d2)) << what;
        }
    }
}

} // namespace

namespace {

// The environment's highlight (shaders/common/highlight.h, engine::highlight_kernel): the integral of an
// SH radiance against the lobe, by a fine quadrature over the sphere, equals sum_l k_l(t . v) times band l
// of the radiance along the fibre (Funk-Hecke), for fibres and views at several angles.
TEST(HighlightKernel, IsTheLobesZonalConvolution) {
    constexpr int kBands = 5;
    std::mt19937 rng(11);
    std::normal_distribution<float> gauss(0.0f, 1.0f);
    float radiance[kBands * kBands];
    for (float& c : radiance) {
        c = gauss(rng);
    }
    const auto unit = [&] { return glm::normalize(glm::vec3(gauss(rng), gauss(rng), gauss(rng))); };
    // Fibonacci directions, each of solid angle 4 pi / N.
    constexpr size_t kDirections = 400000;
    const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
    for (const float exponent : {4.0f, 16.0f, 48.0f}) {
        for (int trial = 0; trial < 3; ++trial) {
            const glm::vec3 t = unit();
            const glm::vec3 v = unit();
            double integral = 0.0;
            double integral_abs = 0.0; // of |L| S: what the error is relative to
            float y[ps::SH_MAX_COEFFS];
            for (size_t i = 0; i < kDirections; ++i) {
                const double z = 1.0 - (2.0 * double(i) + 1.0) / double(kDirections);
                const double r = std::sqrt(1.0 - z * z);
                const glm::vec3 w(float(r * std::cos(golden * double(i))),
                                  float(r * std::sin(golden * double(i))), float(z));
                const float s = ps::highlight_lobe(t, w, v, exponent);
                if (s == 0.0f) {
                    continue;
                }
                ps::sh_eval(w, kBands, y);
                double l = 0.0;
                for (int j = 0; j < kBands * kBands; ++j) {
                    l += double(y[j]) * radiance[j];
                }
                integral += l * s;
                integral_abs += std::abs(l) * s;
            }
            integral *= 4.0 * std::numbers::pi / double(kDirections);
            integral_abs *= 4.0 * std::numbers::pi / double(kDirections);
            const std::array<float, 8> k = engine::highlight_kernel(glm::dot(t, v), exponent);
            ps::sh_eval(t, kBands, y);
            double sum = 0.0;
            for (int l = 0; l < kBands; ++l) {
                for (int m = -l; m <= l; ++m) {
                    sum += double(k[size_t(l)]) * y[l * l + l + m] * radiance[l * l + l + m];
                }
            }
            EXPECT_NEAR(sum, integral, 2e-3 * integral_abs) << "exponent " << exponent << ", trial " << trial;
        }
    }
}

TEST(HighlightKernel, IsOddInTheViewForOddBandsAndRefusesBadInput) {
    for (const float c : {0.0f, 0.3f, 0.8f, 1.0f}) {
        const std::array<float, 8> a = engine::highlight_kernel(c, 16.0f);
        const std::array<float, 8> b = engine::highlight_kernel(-c, 16.0f);
        for (size_t l = 0; l < 8; ++l) {
            EXPECT_NEAR(b[l], (l % 2 == 0 ? 1.0f : -1.0f) * a[l], 1e-5f * std::abs(a[0]))
                << c << ", band " << l;
        }
    }
    // k_0 is the lobe's solid angle: positive, and smaller for a sharper lobe.
    EXPECT_GT(engine::highlight_kernel(0.5f, 4.0f)[0], engine::highlight_kernel(0.5f, 64.0f)[0]);
    EXPECT_GT(engine::highlight_kernel(0.5f, 64.0f)[0], 0.0f);
    EXPECT_THROW(engine::highlight_kernel(1.5f, 16.0f), pelt::Error);
    EXPECT_THROW(engine::highlight_kernel(std::nanf(""), 16.0f), pelt::Error);
    EXPECT_THROW(engine::highlight_kernel(0.5f, 0.0f), pelt::Error);
    EXPECT_THROW(engine::highlight_kernel(0.5f, std::numeric_limits<float>::infinity()), pelt::Error);
}

} // namespace
