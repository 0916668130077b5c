// GPU vs CPU twin of the environment-map SH projection (shaders/render/env_project.comp against
// project_environment_cpu): every coefficient within 1e-5 of the largest coefficient of its channel.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "pelt/core/error.h"
#include "pelt/engine/lighting.h"
#include "vulkan_fixture.h"

namespace pelt::test {
namespace {

using engine::EnvironmentMap;
using engine::ShLighting;

// max_i |a_i - b_i| / max_i |b_i|, worst channel.
double relative_max_difference(const ShLighting& a, const ShLighting& b) {
    EXPECT_EQ(a.bands, b.bands);
    EXPECT_EQ(a.coefficients.size(), b.coefficients.size());
    double worst = 0.0;
    for (int ch = 0; ch < 3; ++ch) {
        double diff = 0.0;
        double scale = 0.0;
        for (size_t i = 0; i < std::min(a.coefficients.size(), b.coefficients.size()); ++i) {
            diff = std::max(diff, std::abs(double(a.coefficients[i][ch]) - double(b.coefficients[i][ch])));
            scale = std::max(scale, std::abs(double(b.coefficients[i][ch])));
        }
        worst = std::max(worst, scale > 0.0 ? diff / scale : diff);
    }
    return worst;
}

// A smooth gradient with a bright spot and per-pixel noise; width not a multiple of the 128-pixel segment.
EnvironmentMap test_map(uint32_t height, uint32_t seed) {
    EnvironmentMap map;
    map.height = height;
    map.width = 2 * height;
    map.pixels.resize(size_t(map.width) * height);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> noise(0.0f, 1.0f);
    for (uint32_t y = 0; y < height; ++y) {
        for (uint32_t x = 0; x < map.width; ++x) {
            const float u = float(x) / float(map.width);
            const float v = float(y) / float(height);
            glm::vec3 p(1.0f + u, 0.5f + v * v, 2.0f - v);
            p *= 0.5f + noise(rng);
            if (std::abs(u - 0.3f) < 0.02f && std::abs(v - 0.2f) < 0.03f) {
                p *= 500.0f; // a small sun
            }
            map.pixels[size_t(y) * map.width + x] = p;
        }
    }
    return map;
}

class EnvProjectTest : public VulkanTest {};

TEST_F(EnvProjectTest, GpuMatchesCpu) {
    struct Case {
        uint32_t height;
        uint32_t bands;
    };
    for (const Case c : {Case{150, 1}, Case{150, 5}, Case{64, 8}, Case{257, 3}, Case{512, 5}}) {
        const EnvironmentMap map = test_map(c.height, c.height * 31 + c.bands);
        const ShLighting cpu = engine::project_environment_cpu(map, c.bands);
        const ShLighting gpu = engine::project_environment_gpu(ctx(), map, c.bands);
        const double rel = relative_max_difference(gpu, cpu);
        std::printf("%ux%u, %u bands: max |gpu - cpu| / max |cpu| = %.2e\n", map.width, map.height, c.bands,
                    rel);
        EXPECT_LE(rel, 1e-5) << map.width << "x" << map.height << ", " << c.bands << " bands";
    }
}

TEST_F(EnvProjectTest, GpuMatchesCpuOnShippedMaps) {
    const std::filesystem::path dir = std::filesystem::path(PELT_SHARED_DIR) / "assets" / "envmaps";
    if (!std::filesystem::is_directory(dir)) {
        GTEST_SKIP() << "no shared environment maps at " << dir << " (../shared/assets is optional)";
    }
    int maps = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        if (entry.path().extension() != ".hdr" && entry.path().extension() != ".exr") {
            continue;
        }
        ++maps;
        const EnvironmentMap map = engine::load_environment(entry.path());
        const ShLighting cpu = engine::project_environment_cpu(map, 5);
        const ShLighting gpu = engine::project_environment_gpu(ctx(), map, 5);
        const double rel = relative_max_difference(gpu, cpu);
        std::printf("%s, 5 bands: max |gpu - cpu| / max |cpu| = %.2e\n", entry.path().filename().c_str(),
                    rel);
        EXPECT_LE(rel, 1e-5) << entry.path();
    }
    EXPECT_GT(maps, 0) << "no .hdr or .exr in " << dir;
}

TEST_F(EnvProjectTest, GpuRejectsBadInput) {
    const EnvironmentMap map = test_map(8, 1);
    for (uint32_t bands : {0u, 9u}) {
        try {
            engine::project_environment_gpu(ctx(), map, bands);
            ADD_FAILURE() << "bands " << bands << " accepted";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find("bands"), std::string::npos) << e.what();
        }
    }
    EnvironmentMap square = map;
    square.width = square.height;
    square.pixels.resize(size_t(square.width) * square.height);
    EXPECT_THROW(engine::project_environment_gpu(ctx(), square, 3), Error);
}

} // namespace
} // namespace pelt::test
