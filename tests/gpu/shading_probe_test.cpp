// GPU vs CPU twin of the PRT shading function (shaders/render/shading_probe.comp against shade_probe_cpu,
// both running shade_prt of shaders/common/shading.h): thousands of random cases, each within 1e-5 of
// the case's magnitude (albedo * sum of |band terms|) plus 1e-7.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "pelt/core/error.h"
#include "pelt/engine/lighting.h"
#include "pelt/engine/shading.h"
#include "support/shading_cases.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

constexpr uint32_t kMaxBands = 8;

// 1..4 directional lights and an ambient term.
engine::ShLighting random_lighting(std::mt19937& rng, uint32_t bands) {
    std::uniform_int_distribution<int> count(1, 4);
    std::uniform_real_distribution<float> e(0.0f, 5.0f);
    engine::ShLighting out = engine::constant_ambient(glm::vec3(e(rng), e(rng), e(rng)) * 0.1f, bands);
    for (int k = count(rng); k > 0; --k) {
        const engine::ShLighting d =
            engine::directional_light(random_unit(rng), glm::vec3(e(rng), e(rng), e(rng)), bands);
        for (size_t i = 0; i < out.coefficients.size(); ++i) {
            out.coefficients[i] += d.coefficients[i];
        }
    }
    return out;
}

// albedo * (|g0 Y00 L00| + sum_l |g*_l| sqrt((2l+1) / 4 pi) |L_l|): by Cauchy-Schwarz, a bound on every
// band term, so the scale of the case's rounding error.
glm::dvec3 magnitude(const engine::ShadingCase& c, const engine::ShLighting& lighting) {
    const double pi = 3.14159265358979323846;
    glm::dvec3 sum =
        std::abs(double(c.g0)) / std::sqrt(4.0 * pi) * glm::abs(glm::dvec3(lighting.coefficients[0]));
    for (uint32_t l = 1; l < std::min(c.bands, lighting.bands); ++l) {
        glm::dvec3 norm2(0.0);
        for (uint32_t i = l * l; i < (l + 1) * (l + 1); ++i) {
            const glm::dvec3 v(lighting.coefficients[i]);
            norm2 += v * v;
        }
        sum +=
            std::abs(double(c.lobes[l - 1].x)) * std::sqrt((2.0 * l + 1.0) / (4.0 * pi)) * glm::sqrt(norm2);
    }
    return glm::dvec3(c.albedo) * sum;
}

class ShadingProbeTest : public VulkanTest {};

TEST_F(ShadingProbeTest, GpuMatchesCpu) {
    std::mt19937 rng(17);
    double worst = 0.0;
    size_t total = 0;
    for (uint32_t light_bands = 1; light_bands <= kMaxBands; ++light_bands) {
        const engine::ShLighting lighting = random_lighting(rng, light_bands);
        std::vector<engine::ShadingCase> cases;
        // 1000 cases (not a multiple of the 64-wide workgroup): mostly the lighting's bands, some others.
        for (int i = 0; i < 1000; ++i) {
            cases.push_back(random_case(rng, i % 4 == 3 ? uint32_t(1 + i % kMaxBands) : light_bands));
        }
        const std::vector<glm::vec3> cpu = engine::shade_probe_cpu(cases, lighting);
        const std::vector<glm::vec3> gpu = engine::shade_probe_gpu(ctx(), cases, lighting);
        ASSERT_EQ(cpu.size(), cases.size());
        ASSERT_EQ(gpu.size(), cases.size());
        double band_worst = 0.0;
        for (size_t i = 0; i < cases.size(); ++i) {
            const glm::dvec3 scale = magnitude(cases[i], lighting);
            for (int ch = 0; ch < 3; ++ch) {
                const double diff = std::abs(double(gpu[i][ch]) - double(cpu[i][ch]));
                band_worst = std::max(band_worst, diff / (scale[ch] + 1e-2));
                EXPECT_LE(diff, 1e-5 * scale[ch] + 1e-7)
                    << "lighting bands " << light_bands << ", case " << i << " (bands " << cases[i].bands
                    << "), channel " << ch << ": gpu " << gpu[i][ch] << ", cpu " << cpu[i][ch];
            }
        }
        std::printf("lighting bands %u, %zu cases: max |gpu - cpu| / magnitude = %.2e\n", light_bands,
                    cases.size(), band_worst);
        worst = std::max(worst, band_worst);
        total += cases.size();
    }
    std::printf("%zu cases: max |gpu - cpu| / magnitude = %.2e\n", total, worst);
}

TEST_F(ShadingProbeTest, GpuHandlesEmptyAndRejectsBadInput) {
    const engine::ShLighting lighting = engine::constant_ambient(glm::vec3(1.0f), 3);
    EXPECT_TRUE(engine::shade_probe_gpu(ctx(), {}, lighting).empty());
    for (uint32_t bands : {0u, 9u}) {
        engine::ShadingCase c;
        c.bands = bands;
        const engine::ShadingCase cases[] = {c};
        try {
            engine::shade_probe_gpu(ctx(), cases, lighting);
            ADD_FAILURE() << "bands " << bands << " accepted";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("bands"), std::string::npos) << e.what();
        }
    }
    engine::ShLighting bad = lighting;
    bad.coefficients.pop_back();
    EXPECT_THROW(engine::shade_probe_gpu(ctx(), {}, bad), Error);
}

} // namespace
} // namespace pelt::test
