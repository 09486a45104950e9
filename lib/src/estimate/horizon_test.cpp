// SPDX-License-Identifier: Apache-2.0
// The horizon-based estimators (GTAO, visibility bitmask; estimate/horizon.h) against
// closed forms on analytic scenes (tests/analytic_scene.h), and their determinism.
#include "estimate/horizon.h"

#include "analytic_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

using namespace ssdo;
using ssdo_test::analytic_frame;
using ssdo_test::Plane;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr Settings::Estimator kHorizonEstimators[] = {Settings::Estimator::GTAO, Settings::Estimator::Bitmask};

const char* name_of(Settings::Estimator e)
{
    return e == Settings::Estimator::GTAO ? "GTAO" : "Bitmask";
}

Frame open_floor(int W = 96, int H = 72)
{
    Plane floor{{0, 1, 0}, -2.0};
    return analytic_frame(W, H, 60, {floor});
}

// The corner scene (tests/analytic_scene.h), and the mean of AO against the closed form
// over the 9 floor pixels at distance h from the wall.
Frame corner(int W = 160, int H = 120)
{
    return ssdo_test::corner_frame(0.0f, W, H);
}

std::pair<double, double> mean_near(const Frame& f, const std::vector<float>& ao, double h, double r)
{
    return ssdo_test::corner_mean_near(f, ao, 1, h, [r](double hh) { return ssdo_test::corner_ao(hh, r); });
}

Settings precise(Settings::Estimator e)
{
    Settings s;
    s.estimator = e;
    s.samples = 32;
    s.interleave = 1;
    s.line_steps = 32;
    s.blur = false;
    return s;
}

}  // namespace

TEST(Horizon, RejectsTheSsdoEstimator)
{
    Frame f = open_floor(16, 12);
    Result r;
    Settings s;
    s.estimator = Settings::Estimator::SSDO;
    EXPECT_FALSE(compute_horizon(r, f, Environment::constant(1, 1, 1), s));
}

TEST(Horizon, OpenPlaneGivesAOOne)
{
    Frame f = open_floor();
    for (auto e : kHorizonEstimators) {
        Settings s;
        s.estimator = e;
        Result r;
        Counters cnt;
        ASSERT_TRUE(compute_horizon(r, f, Environment::constant(0.5f, 1.0f, 2.0f), s, 0, &cnt)) << name_of(e);
        ASSERT_EQ(r.ao.size(), f.pixels());
        EXPECT_TRUE(r.indirect.empty()) << "the horizon estimators produce no bounce";
        // Tolerance 4e-5: every sample lies on the plane, i.e. on the tangent plane, which
        // the bias rejects, so each slice keeps its whole normal hemisphere; the ratio
        // estimator then divides a sum by itself. What is left is float rounding of sums
        // accumulated in float, whose order differs between estimators and slice counts;
        // at values up to 2 that reaches 1e-5 (a few float ulps), hence 4e-5.
        for (size_t i = 0; i < f.pixels(); ++i) {
            if (!f.valid[i]) {
                EXPECT_EQ(r.ao[i], 1.0f);
                continue;
            }
            ASSERT_NEAR(r.ao[i], 1.0f, 4e-5f) << name_of(e) << " pixel " << i;
            ASSERT_NEAR(r.direct[3 * i + 0], 0.5f, 4e-5f) << name_of(e) << " pixel " << i;
            ASSERT_NEAR(r.direct[3 * i + 2], 2.0f, 4e-5f) << name_of(e) << " pixel " << i;
        }
        EXPECT_GT(cnt.pixels_estimated, 0u);
        EXPECT_GT(cnt.depth_tests, 0u);
        EXPECT_EQ(cnt.env_lookups, 0u);
    }
}

TEST(Horizon, CornerMatchesClosedForm)
{
    Frame f = corner();
    for (auto e : kHorizonEstimators) {
        Settings s = precise(e);
        Result r;
        ASSERT_TRUE(compute_horizon(r, f, Environment::constant(1, 1, 1), s)) << name_of(e);
        // Tolerance 0.03 with 32 slices × 32 steps per side, no interleaving or blur.
        // Measured: GTAO +0.004…+0.009, bitmask +0.003…+0.013 — always a little open,
        // because a finite set of steps finds a horizon at or below the true one (the
        // highest wall point within r lies between steps), plus the pixel footprint.
        for (double h : {0.02, 0.25, 0.5, 0.8}) {
            auto [got, expected] = mean_near(f, r.ao, h, s.radius);
            EXPECT_NEAR(got, expected, 0.03) << name_of(e) << " h = " << h;
        }
    }
}

TEST(Horizon, CornerAtDefaultsIsClose)
{
    Frame f = corner();
    for (auto e : kHorizonEstimators) {
        Settings s;
        s.estimator = e;
        Result r;
        ASSERT_TRUE(compute_horizon(r, f, Environment::constant(1, 1, 1), s)) << name_of(e);
        // At the defaults (8 slices per pixel over a 4×4 block, 4 steps per side, a 5×5
        // blur). Measured GTAO +0.009…+0.027, bitmask +0.023…+0.040 for h ≥ 0.25 (the
        // one-sided horizon error), and +0.095 / +0.100 at h = 0.02, where the wall is
        // under a pixel away and the blur also reaches pixels two columns further out
        // (+0.053 / +0.052 at the previous default, 64 slices over 2×2 and a 3×3 blur).
        for (double h : {0.02, 0.25, 0.5, 0.8}) {
            auto [got, expected] = mean_near(f, r.ao, h, s.radius);
            EXPECT_NEAR(got, expected, h < 0.1 ? 0.11 : 0.06) << name_of(e) << " h = " << h;
        }
    }
}

TEST(Horizon, DeterministicForAnyThreadCount)
{
    Frame f = corner(97, 61);  // not a multiple of the tile size
    f.origin_x = 3, f.origin_y = -5;
    f.camera.cx += 3, f.camera.cy -= 5;
    for (auto e : kHorizonEstimators) {
        Settings s;
        s.estimator = e;
        s.bent_normals = true;
        Result a, b, c;
        ASSERT_TRUE(compute_horizon(a, f, Environment::constant(1, 1, 1), s, 1));
        ASSERT_TRUE(compute_horizon(b, f, Environment::constant(1, 1, 1), s, 2));
        ASSERT_TRUE(compute_horizon(c, f, Environment::constant(1, 1, 1), s, 7));
        ASSERT_EQ(a.ao.size(), b.ao.size());
        EXPECT_EQ(0, std::memcmp(a.ao.data(), b.ao.data(), a.ao.size() * sizeof(float))) << name_of(e);
        EXPECT_EQ(0, std::memcmp(a.ao.data(), c.ao.data(), a.ao.size() * sizeof(float))) << name_of(e);
        EXPECT_EQ(0, std::memcmp(a.bent.data(), c.bent.data(), a.bent.size() * sizeof(float))) << name_of(e);
        for (float v : a.ao)
            ASSERT_TRUE(std::isfinite(v) && v >= 0 && v <= 1);
    }
}

TEST(Horizon, OpenPlaneUnderUniformMapAndBentNormals)
{
    Frame f = open_floor(48, 36);
    Environment env;
    ASSERT_TRUE(Environment::from_pixels(16, 8, std::vector<float>(16 * 8 * 3, 0.25f), Environment::Up::Y, 30, env));
    for (auto e : kHorizonEstimators) {
        Settings s;
        s.estimator = e;
        s.bent_normals = true;
        Result r;
        Counters cnt;
        ASSERT_TRUE(compute_horizon(r, f, env, s, 0, &cnt)) << name_of(e);
        EXPECT_GT(cnt.env_lookups, 0u);
        ASSERT_EQ(r.bent.size(), 3 * f.pixels());
        double worst = 0;
        for (size_t i = 0; i < f.pixels(); ++i) {
            if (!f.valid[i])
                continue;
            // A uniform map filtered at any level is the same value (4e-5: float
            // accumulation order, as above).
            ASSERT_NEAR(r.direct[3 * i + 1], 0.25f, 4e-5f) << name_of(e);
            double c = 0;
            for (int k = 0; k < 3; ++k)
                c += double(r.bent[3 * i + size_t(k)]) * double(f.normal[3 * i + size_t(k)]);
            worst = std::max(worst, std::acos(std::min(1.0, c)) * 180.0 / kPi);
        }
        // Tolerance 8°: the slices sample the hemisphere's first moment with 8 directions
        // per pixel (128 per 4×4 block, then blurred); its quadrature error tilts the mean
        // direction (measured worst 4.6°, both estimators, on a floor seen at grazing angle).
        EXPECT_LT(worst, 8.0) << name_of(e);
    }
}
