#pragma once

#include <cmath>
#include <span>
#include <vector>

#include <gtest/gtest.h>

#include "common/cxx.h"
#include "pelt/bake/config.h"

namespace pelt::test {

inline double relative_rms(std::span<const float> a, std::span<const float> b) {
    EXPECT_EQ(a.size(), b.size());
    double num = 0.0;
    double den = 0.0;
    for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
        num += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
        den += double(b[i]) * b[i];
    }
    // An all-zero reference: compare absolutely.
    return den > 0.0 ? std::sqrt(num / den) : std::sqrt(num / std::max<size_t>(1, a.size()));
}

// |f_l - g* Y_l(axis)| for band l >= 1 of one voxel, in double.
inline double lobe_residual(std::span<const float> f_voxel, std::span<const float> lobe_voxel, int l) {
    const float* lobe = &lobe_voxel[1 + 4 * (l - 1)];
    float y[shader::SH_MAX_COEFFS];
    shader::sh_eval(shader::vec3(lobe[1], lobe[2], lobe[3]), l + 1, y);
    double r2 = 0.0;
    for (int m = -l; m <= l; ++m) {
        const int i = l * l + l + m;
        const double d = double(f_voxel[i]) - double(lobe[0]) * y[i];
        r2 += d * d;
    }
    return std::sqrt(r2);
}

inline double band_norm(std::span<const float> f_voxel, int l) {
    double n2 = 0.0;
    for (int i = l * l; i < (l + 1) * (l + 1); ++i) {
        n2 += double(f_voxel[i]) * f_voxel[i];
    }
    return std::sqrt(n2);
}

// For every voxel and band l >= 1: |residual_a - residual_b| <= tolerance * |f_l| (+ 1e-7 absolute), and
// every axis of `a` is a unit vector on the upper hemisphere; band 0 equal to 1e-5 relative.
inline void expect_same_lobe_residuals(const bake::BakeConfig& config, std::span<const float> sh,
                                       std::span<const float> a, std::span<const float> b, double tolerance) {
    const uint32_t coeffs = config.coeff_count();
    const uint32_t lobe_floats = config.lobe_floats();
    ASSERT_EQ(a.size(), config.voxel_count() * lobe_floats);
    ASSERT_EQ(b.size(), a.size());
    int failures = 0;
    for (size_t v = 0; v < config.voxel_count() && failures < 10; ++v) {
        const auto f = sh.subspan(v * coeffs, coeffs);
        const auto la = a.subspan(v * lobe_floats, lobe_floats);
        const auto lb = b.subspan(v * lobe_floats, lobe_floats);
        if (std::abs(la[0] - lb[0]) > 1e-5 * std::abs(lb[0]) + 1e-7) {
            ADD_FAILURE() << "voxel " << v << " band 0: " << la[0] << " vs " << lb[0];
            ++failures;
        }
        for (int l = 1; l < int(config.transfer.bands); ++l) {
            const double ra = lobe_residual(f, la, l);
            const double rb = lobe_residual(f, lb, l);
            const double norm = band_norm(f, l);
            const float* axis = &la[1 + 4 * (l - 1) + 1];
            const double len =
                std::sqrt(double(axis[0]) * axis[0] + double(axis[1]) * axis[1] + double(axis[2]) * axis[2]);
            if (std::abs(ra - rb) > tolerance * norm + 1e-7 || std::abs(len - 1.0) > 1e-5 || axis[2] < 0.0f) {
                ADD_FAILURE() << "voxel " << v << " band " << l << ": residuals " << ra << " vs " << rb
                              << ", |f_l| " << norm << ", axis length " << len << ", axis z " << axis[2];
                ++failures;
            }
        }
    }
}

} // namespace pelt::test
