// The shells' parallax (shell_parallax_shift in shaders/common/shell_interface.h, docs/rendering.md
// "Parallax"): the uv shift to the middle of the view ray's path through a shell's slab, against the
// geometry it stands for on flat and convex slabs, and where it is not defined.
#include <cmath>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

#include "common/cxx.h"
#include "support/convex_slab.h"

namespace pelt::test {
namespace {

// A flat patch in the z = 0 plane whose tiled uv is `scale` per object unit, seen at elevation `e` (the
// view's angle above the plane) from the +x side: the ray descends the slab `thickness` thick over
// thickness / tan(e) across, so its middle is half that back towards the viewer, along -x.
TEST(Parallax, FlatSlabShiftsHalfTheRaysTraverse) {
    const glm::vec3 dx(0.02f, 0.0f, 0.0f);
    const glm::vec3 dy(0.0f, 0.03f, 0.0f);
    const float scale = 7.0f;
    const glm::vec2 duv_dx(scale * dx.x, 0.0f);
    const glm::vec2 duv_dy(0.0f, scale * dy.y);
    const glm::vec3 n(0.0f, 0.0f, 1.0f);
    const float thickness = 0.004f;
    for (const float degrees : {10.0f, 30.0f, 60.0f, 90.0f}) {
        const float e = glm::radians(degrees);
        const glm::vec3 view = 3.0f * glm::vec3(std::cos(e), 0.0f, std::sin(e)); // any length
        const glm::vec2 shift =
            shader::shell_parallax_shift(dx, dy, duv_dx, duv_dy, n, view, thickness, 0.0f, 0.0f);
        EXPECT_NEAR(shift.x, -scale * 0.5f * thickness * std::cos(e) / std::sin(e), 1e-6f) << degrees;
        EXPECT_NEAR(shift.y, 0.0f, 1e-7f) << degrees;
    }
    // The same view turned about the normal turns the shift with it, whatever the screen axes.
    const glm::vec3 ex(0.01f, 0.01f, 0.0f);
    const glm::vec3 ey(-0.02f, 0.01f, 0.0f);
    const glm::vec2 uv_x(scale * ex.x, scale * ex.y);
    const glm::vec2 uv_y(scale * ey.x, scale * ey.y);
    const glm::vec3 view(0.0f, std::cos(0.5f), std::sin(0.5f));
    const glm::vec2 shift = shader::shell_parallax_shift(ex, ey, uv_x, uv_y, n, view, thickness, 0.0f, 0.0f);
    EXPECT_NEAR(shift.x, 0.0f, 1e-6f);
    EXPECT_NEAR(shift.y, -scale * 0.5f * thickness / std::tan(0.5f), 1e-6f);
}

// At a grazing view the path is capped as the opacity's is (SHELL_MAX_PATH_RATIO slab thicknesses); a view
// not above the shell, and screen axes whose derivatives are parallel, give no shift.
TEST(Parallax, GrazingCappedAndUndefinedGiveNoBlowUp) {
    const glm::vec3 dx(0.02f, 0.0f, 0.0f);
    const glm::vec3 dy(0.0f, 0.02f, 0.0f);
    const glm::vec2 duv_dx(0.02f, 0.0f);
    const glm::vec2 duv_dy(0.0f, 0.02f);
    const glm::vec3 n(0.0f, 0.0f, 1.0f);
    const glm::vec3 grazing = glm::normalize(glm::vec3(1.0f, 0.0f, 1e-4f));
    const glm::vec2 capped =
        shader::shell_parallax_shift(dx, dy, duv_dx, duv_dy, n, grazing, 1.0f, 0.0f, 0.0f);
    EXPECT_NEAR(capped.x, -0.5f * shader::SHELL_MAX_PATH_RATIO * grazing.x, 1e-4f);
    EXPECT_EQ(shader::shell_parallax_shift(dx, dy, duv_dx, duv_dy, n, glm::vec3(1, 0, 0), 1.0f, 0.0f, 0.0f),
              glm::vec2(0.0f));
    EXPECT_EQ(shader::shell_parallax_shift(dx, dy, duv_dx, duv_dy, n, glm::vec3(1, 0, -1), 1.0f, 0.0f, 0.0f),
              glm::vec2(0.0f));
    EXPECT_EQ(shader::shell_parallax_shift(dx, dx, duv_dx, duv_dx, n, glm::vec3(1, 0, 1), 1.0f, 0.0f, 0.0f),
              glm::vec2(0.0f));
}

// On a convex slab (outer radius R slab thicknesses, inner R - 1) the path is the chord's: to the inner
// sphere, R cos(theta) - sqrt((R - 1)^2 - R^2 sin^2(theta)) (longer than the flat 1 / cos(theta): the
// inner sphere curves away), or, for a ray passing above it, the whole chord 2 R cos(theta), across the
// slab and out again: the path the opacity counts (shell_curved_path_ratio). The shift is half of it.
TEST(Parallax, ConvexSlabShiftsHalfTheChord) {
    const glm::vec3 dx(1.0f, 0.0f, 0.0f);
    const glm::vec3 dy(0.0f, 1.0f, 0.0f);
    const glm::vec2 duv_dx(1.0f, 0.0f);
    const glm::vec2 duv_dy(0.0f, 1.0f);
    const glm::vec3 n(0.0f, 0.0f, 1.0f);
    const double radius = 4.0;
    // 20 degrees meets the inner sphere, 50, 70 and 85 pass above it.
    for (const double degrees : {20.0, 50.0, 70.0, 85.0}) {
        const double theta = degrees * 3.14159265358979323846 / 180.0;
        const glm::vec3 view(float(std::sin(theta)), 0.0f, float(std::cos(theta)));
        const double path = convex_slab_path(radius, std::cos(theta));
        const glm::vec2 shift =
            shader::shell_parallax_shift(dx, dy, duv_dx, duv_dy, n, view, 1.0f, float(1.0 / radius), 0.0f);
        EXPECT_NEAR(shift.x, -0.5 * path * std::sin(theta), 1e-4) << degrees;
    }
}

// The emission's centre along a homogeneous path against a midpoint-rule integral, on both sides of where
// the series hands over, 1 / depth for a thick path; the shift scales with it.
TEST(Parallax, EmissionCentreOfAHomogeneousPath) {
    for (const double depth : {1e-4, 0.01, 0.02, 0.3, 1.0, 1.999, 2.0, 3.0, 10.0}) {
        double weighted = 0.0;
        double total = 0.0;
        const int steps = 200000;
        for (int i = 0; i < steps; ++i) {
            const double x = (i + 0.5) / steps;
            const double w = std::exp(-depth * x);
            weighted += x * w;
            total += w;
        }
        EXPECT_NEAR(shader::shell_emission_centre(float(depth)), weighted / total, 2e-6) << depth;
    }
    EXPECT_EQ(shader::shell_emission_centre(0.0f), 0.5f);
    EXPECT_NEAR(shader::shell_emission_centre(200.0f), 1.0f / 200.0f, 1e-9f);
    EXPECT_EQ(shader::shell_emission_centre(1e30f), 1e-30f);
    const glm::vec3 dx(1.0f, 0.0f, 0.0f);
    const glm::vec3 dy(0.0f, 1.0f, 0.0f);
    const glm::vec2 duv_dx(1.0f, 0.0f);
    const glm::vec2 duv_dy(0.0f, 1.0f);
    const glm::vec3 n(0.0f, 0.0f, 1.0f);
    const glm::vec3 view = glm::normalize(glm::vec3(1.0f, 0.0f, 1.0f));
    const glm::vec2 clear = shader::shell_parallax_shift(dx, dy, duv_dx, duv_dy, n, view, 1.0f, 0.0f, 0.0f);
    const glm::vec2 dense = shader::shell_parallax_shift(dx, dy, duv_dx, duv_dy, n, view, 1.0f, 0.0f, 4.0f);
    EXPECT_NEAR(clear.x, -0.5f, 1e-6f);
    EXPECT_NEAR(dense.x / clear.x, shader::shell_emission_centre(4.0f) / 0.5f, 1e-5f);
}

} // namespace
} // namespace pelt::test
