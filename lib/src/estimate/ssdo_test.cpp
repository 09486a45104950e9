// SPDX-License-Identifier: Apache-2.0
// Estimator tests against closed forms on analytic scenes (tests/analytic_scene.h).
#include <ssdo/compute.h>
#include <ssdo/scene.h>

#include "analytic_scene.h"
#include "estimate/kernels.h"
#include "estimate/tile_skip.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

using namespace ssdo;
using ssdo_test::analytic_frame;
// The corner scene and its closed form: tests/analytic_scene.h.
using ssdo_test::corner_ao;
using ssdo_test::corner_frame;
using ssdo_test::Plane;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A floor y = -2 seen by a camera at the origin (nothing else in the scene).
Frame open_floor(int W = 96, int H = 72)
{
    Plane floor{{0, 1, 0}, -2.0};
    return analytic_frame(W, H, 60, {floor});
}

Settings precise()
{
    Settings s;
    s.samples = 256;
    s.interleave = 1;
    s.line_steps = 16;
    s.blur = false;
    return s;
}

}  // namespace

TEST(Estimate, OpenPlaneGivesAOOneAndFullEnvironment)
{
    Frame f = open_floor();
    Result r;
    Counters cnt;
    ASSERT_TRUE(compute(r, f, Environment::constant(0.5f, 1.0f, 2.0f), Settings{}, 0, &cnt));
    ASSERT_EQ(r.ao.size(), f.pixels());
    // Exact: every sample point lies above the plane, on the camera's side of it, so no
    // depth test can call it occluded (the tangent-plane reconstruction is exact on a
    // plane). 1e-6 allows for float rounding in the blur's weighted mean only.
    for (size_t i = 0; i < f.pixels(); ++i) {
        if (!f.valid[i])
            continue;
        EXPECT_NEAR(r.ao[i], 1.0f, 1e-6f) << "pixel " << i;
        EXPECT_NEAR(r.direct[3 * i + 0], 0.5f, 1e-6f);
        EXPECT_NEAR(r.direct[3 * i + 2], 2.0f, 1e-6f);
        EXPECT_EQ(r.indirect[3 * i], 0.0f);
    }
    EXPECT_GT(cnt.pixels_estimated, 0u);
    EXPECT_EQ(cnt.env_lookups, 0u) << "a constant environment needs no look-ups";
}

TEST(Estimate, OpenPlaneUnderUniformMapEqualsTheMapValue)
{
    Frame f = open_floor(48, 36);
    Environment env;
    ASSERT_TRUE(Environment::from_pixels(16, 8, std::vector<float>(16 * 8 * 3, 0.25f), Environment::Up::Y, 30, env));
    Result r;
    Counters cnt;
    ASSERT_TRUE(compute(r, f, env, Settings{}, 0, &cnt));
    EXPECT_GT(cnt.env_lookups, 0u);
    // A uniform map filtered at any level is the same value: exact up to float rounding.
    for (size_t i = 0; i < f.pixels(); ++i)
        if (f.valid[i]) {
            ASSERT_NEAR(r.direct[3 * i + 1], 0.25f, 1e-5f);
        }
}

// Under a map, the direct light of a surface that nothing shadows is the map's cosine-
// weighted mean about its normal, with no sampling noise (the control variate of
// add_light, ssdo.cpp): for L = 1 + 0.5·ω_y that is 1 + (2/3)·0.5·n_y — 4/3 on a floor
// (n = +y), 1 on a wall facing the camera (n = +z) — at the defaults, blurred or not.
TEST(Estimate, OpenPlaneUnderALinearMapIsItsCosineWeightedMean)
{
    const int W = 256, H = 128;
    std::vector<float> px(size_t(W) * size_t(H) * 3);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i)
            for (int c = 0; c < 3; ++c)
                px[3 * (size_t(j) * W + size_t(i)) + size_t(c)] = 1.0f + 0.5f * float(std::cos(kPi * (j + 0.5) / H));
    Environment env;
    ASSERT_TRUE(Environment::from_pixels(W, H, std::move(px), Environment::Up::Y, 0, env));
    Plane wall{{0, 0, 1}, -6.0};
    const struct {
        Frame f;
        float expected;
    } cases[] = {{open_floor(64, 48), 4.0f / 3.0f}, {analytic_frame(64, 48, 60, {wall}), 1.0f}};
    for (const auto& cs : cases)
        for (bool blur : {true, false}) {
            Settings s;
            s.blur = blur;
            Result r;
            ASSERT_TRUE(compute(r, cs.f, env, s, 0));
            // 3e-3: the irradiance table's own error (env_test.cpp); the open plane adds
            // nothing (every direction is open, none is looked up).
            for (size_t i = 0; i < cs.f.pixels(); ++i)
                if (cs.f.valid[i]) {
                    ASSERT_EQ(r.ao[i], 1.0f);
                    ASSERT_NEAR(r.direct[3 * i], cs.expected, 3e-3f) << "pixel " << i << " blur " << blur;
                }
        }
}

TEST(Estimate, CornerMatchesClosedFormWithManySamples)
{
    Frame f = corner_frame(0.0f);
    Result r;
    Settings s = precise();
    ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
    // Tolerance 0.03: 256 stratified cosine-weighted directions averaged over 5×5 pixels
    // leave a Monte-Carlo error well under 0.01; the rest is the K = 16 line discretisation
    // (an occluder beyond the last jittered step is missed: ≤ 1/16 of the radius) and the
    // pixel footprint of h.
    for (double h : {0.02, 0.25, 0.5, 0.8}) {
        auto [got, expected] = ssdo_test::corner_mean_near(f, r.ao, 1, h, [&](double hh) { return corner_ao(hh, s.radius); });
        EXPECT_NEAR(got, expected, 0.03) << "h = " << h;
    }
}

TEST(Estimate, CornerAtDefaultsIsClose)
{
    Frame f = corner_frame(0.0f);
    Result r;
    Settings s;
    ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
    // Defaults trade accuracy for speed: 8 directions per pixel, 128 per 4×4 block merged
    // by a 5×5 blur, 4 steps per line. Measured |error| 0.075 at h = 0.02 (the wall under
    // a pixel away: the blur reaches pixels two columns further out, where the corner's
    // AO is higher), ≤ 0.01 elsewhere (0.052 and ≤ 0.014 at the previous default, 64
    // samples at M = 2). 0.08 at the contact is the budget the defaults are held to (64
    // samples at M = 4 missed it: 0.089); 0.03 elsewhere.
    for (double h : {0.02, 0.25, 0.5, 0.8}) {
        auto [got, expected] = ssdo_test::corner_mean_near(f, r.ao, 1, h, [&](double hh) { return corner_ao(hh, s.radius); });
        EXPECT_NEAR(got, expected, h < 0.1 ? 0.08 : 0.03) << "h = " << h;
    }
}

// A constant environment's SSDO_direct against its closed form (eq. 1 with L constant:
// L times the cosine-weighted visibility), per channel, on the corner: L·corner_ao(h), with
// the tolerance of CornerMatchesClosedFormWithManySamples scaled by L. (That it equals the
// map path's answer is Plan.ConstantEnvironmentShortcutEqualsFullPath.)
TEST(Estimate, ConstantEnvironmentDirectIsAOTimesL)
{
    Frame f = corner_frame(0.0f);
    Result r;
    Settings s = precise();
    const float L[3] = {0.3f, 0.6f, 0.9f};
    ASSERT_TRUE(compute(r, f, Environment::constant(L[0], L[1], L[2]), s));
    for (int c = 0; c < 3; ++c)
        for (double h : {0.02, 0.25, 0.5, 0.8}) {
            std::vector<float> channel(f.pixels());
            for (size_t i = 0; i < f.pixels(); ++i)
                channel[i] = r.direct[3 * i + size_t(c)];
            auto [got, expected] = ssdo_test::corner_mean_near(
                f, channel, 1, h, [&](double hh) { return L[c] * corner_ao(hh, s.radius); });
            EXPECT_NEAR(got, expected, 0.03 * L[c]) << "channel " << c << " h = " << h;
        }
}

TEST(Estimate, LitWallBounceMatchesFormFactor)
{
    // A wall of uniform radiance L seen from the floor: the irradiance from the part of
    // the wall within r is L·π·(1 − AO), so the albedo-free bounce is L·(1 − AO).
    const float L = 1.0f;
    Frame f = corner_frame(L);
    Result r;
    Settings s = precise();
    ASSERT_TRUE(compute(r, f, Environment::constant(0, 0, 0), s));
    // Tolerance 0.03 (L = 1): the AO test's line discretisation, plus the sender being
    // the surface on the view ray through the first occluded step rather than the exact
    // hit of ω (measured errors 0.01–0.015).
    for (double h : {0.05, 0.25, 0.5}) {
        auto [got, expected] =
            ssdo_test::corner_mean_near(f, r.indirect, 3, h, [&](double hh) { return L * (1.0 - corner_ao(hh, s.radius)); });
        EXPECT_NEAR(got, expected, 0.03) << "h = " << h;
    }
}

TEST(Estimate, BounceStaysBoundedAsSendersTouch)
{
    // d → 0: receivers right at the foot of a bright wall (L = 1e6). Auto mode's term is
    // π/N per sample; the constant-area modes use the disk form-factor rule, whose term
    // is ≤ π. Either way each sample adds at most L/N... and the paper's mode at most
    // N·L/N: the layer is bounded by L (auto) and N·L (paper) and stays finite.
    const float L = 1e6f;
    Frame f = corner_frame(L);
    for (auto mode : {Settings::SenderArea::Auto, Settings::SenderArea::Paper}) {
        Settings s;
        s.sender_mode = mode;
        Result r;
        ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
        const float bound = mode == Settings::SenderArea::Auto ? L * 1.0001f : L * float(s.samples_per_pixel());
        for (float v : r.indirect)
            ASSERT_TRUE(std::isfinite(v) && v >= 0 && v <= bound) << v;
    }
    // Continuity in d: a receiver moved towards the wall changes its bounce smoothly.
    Settings s = precise();
    Frame g = corner_frame(1.0f);
    Result r;
    ASSERT_TRUE(compute(r, g, Environment::constant(0, 0, 0), s));
    double prev = -1;
    for (double h = 0.6; h >= 0.05; h -= 0.05) {
        auto [got, expected] = ssdo_test::corner_mean_near(g, r.indirect, 3, h, [](double) { return 0.0; });
        if (prev >= 0) {
            EXPECT_LT(std::fabs(got - prev), 0.08) << "jump at h = " << h;
        }
        prev = got;
    }
}

TEST(Estimate, SphereOnPlaneMatchesClosedForm)
{
    // A unit sphere resting on the floor y = -2 at z = -6; receivers on the floor between
    // the camera and the contact point, at horizontal distance x from it. The sphere is
    // tangent to the receiver's horizon, so its projected solid angle is
    // π sin²α cos θ_c with sin α = cos θ_c = R/D, D = sqrt(x² + R²): AO = 1 − (R/D)³
    // whenever r_max reaches past the tangent length (= x).
    Plane floor{{0, 1, 0}, -2.0};
    ssdo_test::Sphere ball{{0, -1, -6}, 1.0};
    Frame f = analytic_frame(160, 120, 60, {floor}, {ball});
    Settings s = precise();
    s.radius = 1.5f;
    Result r;
    ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
    auto ao = [](double x) { return 1.0 - std::pow(1.0 / std::sqrt(x * x + 1.0), 3.0); };
    for (double x : {0.3, 0.6, 1.0}) {
        float p[3] = {0.0f, -2.0f, float(-6.0 + x)};
        size_t c = ssdo_test::pixel_of(f, p);
        double got = 0, want = 0;
        for (int dx = -2; dx <= 2; ++dx) {
            size_t i = c + size_t(dx);
            got += r.ao[i];
            double px = f.position[3 * i], pz = f.position[3 * i + 2] + 6.0;
            want += ao(std::sqrt(px * px + pz * pz));
        }
        got /= 5, want /= 5;
        // Tolerance 0.03 (measured errors 0.004–0.017): besides the sampling error of the
        // corner test, rays that pass beside the ball but end behind it in screen space are
        // called occluded (the depth buffer's thickness model): the known halo, which
        // only ever darkens.
        EXPECT_NEAR(got, want, 0.03) << "x = " << x;
    }
}

TEST(Estimate, BitIdenticalOnAnyThreadCount)
{
    Frame f = corner_frame(1.0f, 100, 75);
    Settings s;
    Result a, b, c;
    ASSERT_TRUE(compute(a, f, Environment::constant(1, 1, 1), s, 1));
    ASSERT_TRUE(compute(b, f, Environment::constant(1, 1, 1), s, 2));
    ASSERT_TRUE(compute(c, f, Environment::constant(1, 1, 1), s, 7));
    EXPECT_EQ(a.ao, b.ao);
    EXPECT_EQ(a.ao, c.ao);
    EXPECT_EQ(a.indirect, b.indirect);
    EXPECT_EQ(a.direct, c.direct);
    // Under a map: its tables (the pre-filtered map, the cosine-weighted mean) are built in
    // parallel too, by the first call that needs them, and kept with the environment — so
    // two environments of the same pixels, one built on 1 thread and one on 7.
    std::vector<float> px(32 * 16 * 3);
    for (size_t i = 0; i < px.size(); ++i)
        px[i] = 0.2f + 0.1f * float((i * 7) % 11);
    Environment map1, map7;
    ASSERT_TRUE(Environment::from_pixels(32, 16, std::vector<float>(px), Environment::Up::Y, 10, map1));
    ASSERT_TRUE(Environment::from_pixels(32, 16, std::move(px), Environment::Up::Y, 10, map7));
    ASSERT_TRUE(compute(a, f, map1, s, 1));
    ASSERT_TRUE(compute(c, f, map7, s, 7));
    EXPECT_EQ(a.direct, c.direct);
    EXPECT_EQ(a.beauty, c.beauty);
    ASSERT_TRUE(compute(b, f, map7, s, 2));  // map7's kept tables, another thread count
    EXPECT_EQ(a.direct, b.direct);
}

// SSDO_beauty is albedo × (SSDO_direct + SSDO_indirect), plus the renderer's direct light
// when asked, clamped to ≥ 0, background 0 (design.md) — computed here from the result's
// own layers, for compute()'s compose (which makes it row by row with the other layers).
TEST(Estimate, BeautyIsAlbedoTimesTheLight)
{
    Frame f = corner_frame(0.0f, 64, 48);
    f.albedo.assign(3 * f.pixels(), 0.0f);
    f.direct.assign(3 * f.pixels(), 0.0f);
    for (size_t i = 0; i < f.pixels(); ++i)
        for (size_t c = 0; c < 3; ++c) {
            f.albedo[3 * i + c] = 0.2f + 0.25f * float(c) + 0.001f * float(i % 97);
            f.direct[3 * i + c] = 0.5f + 0.1f * float((i * 3 + c) % 7);
        }
    // A map dark but for a bright band just above the horizon, where the wall hides the
    // floor's low directions: unblurred, a pixel's occluded look-ups then often outweigh
    // its E(n), and the compose's clamp of SSDO_direct to ≥ 0 matters (the beauty must be
    // made from the clamped layer).
    const int mw = 32, mh = 16;
    std::vector<float> px(size_t(mw) * size_t(mh) * 3, 0.01f);
    for (int y = 6; y < 8; ++y)  // rows 6–7 of 16: elevations 0°–22.5° above the horizon
        for (int x = 0; x < mw; ++x)
            for (int c = 0; c < 3; ++c)
                px[3 * (size_t(y) * size_t(mw) + size_t(x)) + size_t(c)] = 20.0f + float(c);
    Environment map;
    ASSERT_TRUE(Environment::from_pixels(mw, mh, std::move(px), Environment::Up::Y, 0, map));
    for (const Environment* env : {static_cast<const Environment*>(&map), static_cast<const Environment*>(nullptr)})
        for (bool include_direct : {false, true})
            for (unsigned effects : {unsigned(kEffectAO | kEffectDirect), unsigned(kEffectAll)}) {
                Settings s;
                s.effects = effects;
                s.beauty_include_direct = include_direct;
                s.blur = false;
                s.samples = 4;  // 4 directions a pixel: one bright occluded look-up outweighs E(n)
                s.interleave = 1;
                Result r;
                ASSERT_TRUE(compute(r, f, env ? *env : Environment::constant(0.3f, 0.6f, 0.9f), s, 0));
                ASSERT_EQ(r.beauty.size(), 3 * f.pixels());
                size_t foreground = 0;
                for (size_t i = 0; i < f.pixels(); ++i)
                    for (size_t c = 0; c < 3; ++c) {
                        const size_t k = 3 * i + c;
                        float want = 0.0f;
                        if (f.valid[i]) {
                            const float light = r.direct[k] + (r.indirect.empty() ? 0.0f : r.indirect[k]);
                            want = std::max(0.0f, f.albedo[k] * light + (include_direct ? f.direct[k] : 0.0f));
                            foreground += c == 0;
                        }
                        ASSERT_EQ(r.beauty[k], want) << "pixel " << i << " channel " << c << (env ? " map" : " sky")
                                                     << " include_direct " << include_direct << " effects " << effects;
                    }
                EXPECT_GT(foreground, f.pixels() / 2);
            }
}

// The AVX2 kernels promise the SSE2 kernels' bits (estimate/kernels.h): every layer,
// every counter, perspective and orthographic, at sample and step counts that fill their
// eight-lane groups and ones that leave them partial.
TEST(Estimate, WideKernelsGiveTheSameBits)
{
    if (!detail::wide_kernels_active())
        GTEST_SKIP() << "this CPU has no AVX2: only the SSE2 kernels run";
    Scene scene;
    SceneRender render;
    Frame persp;
    ASSERT_TRUE(make_builtin_scene(scene, "cornell", 96, 72));
    ASSERT_TRUE(render_scene(render, scene));
    ASSERT_TRUE(scene_frame(persp, render, scene));
    Frame ortho = persp;  // the same buffers read through an orthographic camera
    ortho.camera.projection = Camera::Projection::Orthographic;
    ortho.camera.fx = ortho.camera.fy = 20.0;
    std::vector<float> px(32 * 16 * 3);
    for (size_t i = 0; i < px.size(); ++i)
        px[i] = 0.1f + float(i % 97) / 50.0f;
    Environment map;
    ASSERT_TRUE(Environment::from_pixels(32, 16, std::move(px), Environment::Up::Y, 0, map));

    auto same = [](const std::vector<float>& a, const std::vector<float>& b) {
        return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
    };
    struct Case {
        int samples, interleave, line_steps;
    };
    for (const Case c : {Case{64, 2, 4}, Case{28, 2, 3}, Case{7, 1, 1}, Case{256, 1, 8}, Case{50, 1, 5}})
        for (const Frame* f : {&persp, &ortho})
            for (const bool use_map : {true, false}) {
                Settings s;
                s.samples = c.samples, s.interleave = c.interleave, s.line_steps = c.line_steps;
                s.radius = 0.8f;
                s.bent_normals = true;
                const Environment sky = use_map ? map : Environment::constant(0.6f, 0.7f, 0.9f);
                Result wide, narrow;
                Counters cw, cn;
                detail::allow_wide_kernels(true);
                ASSERT_TRUE(compute(wide, *f, sky, s, 2, &cw));
                detail::allow_wide_kernels(false);
                const Status st = compute(narrow, *f, sky, s, 2, &cn);
                detail::allow_wide_kernels(true);
                ASSERT_TRUE(st) << st.message();
                const std::string what = "samples " + std::to_string(c.samples) + ", steps " +
                                         std::to_string(c.line_steps) + (f == &ortho ? ", ortho" : ", persp") +
                                         (use_map ? ", map" : ", constant");
                EXPECT_TRUE(same(wide.ao, narrow.ao)) << what;
                EXPECT_TRUE(same(wide.direct, narrow.direct)) << what;
                EXPECT_TRUE(same(wide.indirect, narrow.indirect)) << what;
                EXPECT_TRUE(same(wide.bent, narrow.bent)) << what;
                EXPECT_TRUE(same(wide.beauty, narrow.beauty)) << what;
                EXPECT_EQ(cw.depth_tests, cn.depth_tests) << what;
                EXPECT_EQ(cw.env_lookups, cn.env_lookups) << what;
                EXPECT_GT(cw.depth_tests, 0u) << what;
            }
}

// Jimenez et al. 2016, eq. 10 and fig. 9: the fit never darkens single-bounce AO (f ≥ x),
// keeps the ends (f(0) = 0, f(1) = 1 up to the fit's rounding), brightens more with a
// brighter albedo, and with ρ = 0 (nothing to bounce) stays within the fit's error of x.
// Properties of the definition, not its constants.
TEST(Estimate, MultibounceFitMatchesPaper)
{
    for (float rho : {0.0f, 0.3f, 0.6f, 0.9f, 1.0f}) {
        EXPECT_EQ(multibounce_ao(0.0f, rho), 0.0f);
        EXPECT_NEAR(multibounce_ao(1.0f, rho), 1.0f, 2e-3f) << rho;
        for (float x = 0; x <= 1.0f; x += 0.0625f) {
            EXPECT_GE(multibounce_ao(x, rho), x) << x << " " << rho;
            EXPECT_LE(multibounce_ao(x, rho), 1.0f);
            EXPECT_GE(multibounce_ao(x, std::min(1.0f, rho + 0.1f)), multibounce_ao(x, rho)) << x << " " << rho;
        }
    }
    for (float x = 0; x <= 1.0f; x += 0.125f)
        EXPECT_NEAR(multibounce_ao(x, 0.0f), x, 0.05f) << x;
    // Out of range inputs are clamped: ρ > 1 as 1, x outside [0, 1] to its end.
    EXPECT_EQ(multibounce_ao(0.5f, 1.7f), multibounce_ao(0.5f, 1.0f));
    EXPECT_EQ(multibounce_ao(1.5f, 0.5f), multibounce_ao(1.0f, 0.5f));
}

// --multibounce is applied by compute(): its SSAO is the fit of the plain SSAO at each
// pixel's mean albedo, bit for bit (the fit runs after the blur and the clamp).
TEST(Estimate, MultibounceIsAppliedByComputeWithTheMeanAlbedo)
{
    Frame f = corner_frame(0.0f, 64, 48);
    for (size_t i = 0; i < f.pixels(); ++i)
        f.albedo[3 * i] = 0.9f, f.albedo[3 * i + 1] = 0.5f, f.albedo[3 * i + 2] = 0.1f;
    Settings s;
    Result plain, mb;
    ASSERT_TRUE(compute(plain, f, Environment::constant(1, 1, 1), s));
    s.multibounce = true;
    ASSERT_TRUE(compute(mb, f, Environment::constant(1, 1, 1), s));
    size_t changed = 0;
    for (size_t i = 0; i < f.pixels(); ++i) {
        const float rho = (0.9f + 0.5f + 0.1f) / 3.0f;
        ASSERT_EQ(mb.ao[i], f.valid[i] ? multibounce_ao(plain.ao[i], rho) : plain.ao[i]) << i;
        changed += mb.ao[i] != plain.ao[i];
    }
    EXPECT_GT(changed, f.pixels() / 10) << "the corner's occluded pixels should brighten";
}

namespace {

// A floor z = −D seen straight down, with a step: for x < 0 a platform top at height h
// (z = −(D − h)). From above the step's side is edge-on (invisible). A floor point at
// height 0 near the step sends samples Q (heights t·cos θ in [0, r]) under the platform's
// pixels, whose tangent plane lies h − height(Q) in front of Q: the depth test calls Q
// occluded iff bias·r < h − height(Q) < range_check·r (design.md, the depth test).
Frame step_frame(double h, double D = 5.0, int W = 96, int H = 64)
{
    Plane floor{{0, 0, 1}, -D};
    Plane top{{0, 0, 1}, -(D - h)};
    top.clipped = true;
    top.clip_n[0] = 1, top.clip_d = 0;  // x ≤ 0
    return analytic_frame(W, H, 60, {top, floor});
}

double min_ao(const Frame& f, const Result& r)
{
    double m = 1;
    for (size_t i = 0; i < f.pixels(); ++i)
        if (f.valid[i])
            m = std::min(m, double(r.ao[i]));
    return m;
}

}  // namespace

// The bias is the stated fraction of the radius: a step lower than bias·r never occludes
// (SSAO exactly 1 everywhere: every Q is at most h < bias·r behind a surface), one a
// little higher does (the floor at its foot darkens).
TEST(Estimate, BiasIsTheStatedFraction)
{
    for (float bias : {0.02f, 0.1f}) {
        Settings s;
        s.radius = 0.5f;
        s.bias = bias;
        const double br = double(bias) * s.radius;
        Result low, high;
        Frame fl = step_frame(0.9 * br), fh = step_frame(4.0 * br);
        ASSERT_TRUE(compute(low, fl, Environment::constant(1, 1, 1), s));
        ASSERT_TRUE(compute(high, fh, Environment::constant(1, 1, 1), s));
        EXPECT_EQ(min_ao(fl, low), 1.0) << "a step of 0.9 bias·r occluded; bias " << bias;
        EXPECT_LT(min_ao(fh, high), 0.995) << "a step of 4 bias·r did not occlude; bias " << bias;
    }
}

// The range check is the stated fraction of the radius: a step higher than
// (range_check + 1)·r is too far in front of every Q (SSAO exactly 1), a step of half
// range_check·r occludes.
TEST(Estimate, RangeCheckIsTheStatedFraction)
{
    for (float range : {0.5f, 1.0f}) {
        Settings s;
        s.radius = 0.5f;
        s.range_check = range;
        Result far, near;
        Frame ff = step_frame(1.1 * (range + 1.0) * s.radius), fn = step_frame(0.5 * range * s.radius);
        ASSERT_TRUE(compute(far, ff, Environment::constant(1, 1, 1), s));
        ASSERT_TRUE(compute(near, fn, Environment::constant(1, 1, 1), s));
        EXPECT_EQ(min_ao(ff, far), 1.0) << "a step beyond the range check occluded; range " << range;
        EXPECT_LT(min_ao(fn, near), 0.95) << "a step within the range check did not occlude; range " << range;
    }
}

// SSDO_bent against its definition: the normalised mean of the open directions. On an
// open floor every direction is open, and the cosine-weighted directions' mean is the
// normal (their tangential parts cancel over a stratified set): the bent normal is the
// normal to within the set's residual (measured at most 3.3° at the defaults; held to 5°). Beside a wall the
// open directions lean away from it: the bent normal tilts towards the camera (+z).
TEST(Estimate, BentNormalIsTheMeanOpenDirection)
{
    Settings s;
    s.bent_normals = true;
    {
        Frame f = open_floor(64, 48);
        Result r;
        ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
        ASSERT_EQ(r.bent.size(), 3 * f.pixels());
        for (size_t i = 0; i < f.pixels(); ++i)
            if (f.valid[i]) {
                const float* b = &r.bent[3 * i];
                ASSERT_NEAR(std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]), 1.0f, 1e-5f);
                ASSERT_GT(b[1], std::cos(5 * kPi / 180)) << "pixel " << i << ": " << b[0] << " " << b[1] << " " << b[2];
            }
    }
    {
        Frame f = corner_frame(0.0f, 160, 120);
        Result r;
        ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
        // A floor point at h = 0.1 from the wall (r = 1): the open directions' mean, under
        // Malley's method (the disk projection uniform; the wall blocks u > h/r towards
        // it), leans away from the wall by atan(E[u; open] / E[cos θ; open]), here ~17°.
        const double a = 0.1;
        double su = 0, sz = 0;
        const int n = 800;
        for (int iy = 0; iy < n; ++iy)
            for (int ix = 0; ix < n; ++ix) {
                const double u = -1 + 2 * (ix + 0.5) / n, v = -1 + 2 * (iy + 0.5) / n;
                if (u * u + v * v >= 1 || u > a)
                    continue;
                su += u, sz += std::sqrt(1 - u * u - v * v);
            }
        const double tilt = std::atan2(-su, sz);  // towards the camera (+z), away from the wall
        const float p[3] = {0.0f, -2.0f, float(-6.0 + a)};
        const size_t c = ssdo_test::pixel_of(f, p);
        double got = 0;
        int m = 0;
        for (int dx = -4; dx <= 4; ++dx) {
            const float* b = &r.bent[3 * (c + size_t(dx))];
            got += std::atan2(double(b[2]), double(b[1]));
            ++m;
        }
        got /= m;
        EXPECT_NEAR(got, tilt, 6 * kPi / 180) << "expected tilt " << tilt * 180 / kPi << " deg";
    }
}

// The constant-area bounce (--sender-area paper or a number) against its definition on the
// lit wall: per occluded direction ω (hitting the wall at distance t ≤ r) the sender adds
// A_s cos θ_r cos θ_s / (t² + A_s/π) · L, summed over the N directions and divided by π
// (eq. 2 with the disk's d → 0 rule; ssdo.cpp add_bounce). Its expectation under the
// cosine-weighted directions is integrated here by Malley's method on a fine grid.
TEST(Estimate, ConstantAreaBounceMatchesItsDefinitionOnTheLitWall)
{
    const float L = 1.0f;
    Frame f = corner_frame(L);
    // The paper's A_s = π r²/N at N = 256 and at N = 64 (where A_s/π is a quarter of the
    // nearest d², so the d → 0 rule's A_s/π shows), and a fixed A_s.
    for (auto [area, samples] : {std::pair{0.0f, 256}, std::pair{0.0f, 64}, std::pair{0.01f, 256}}) {
        Settings s = precise();
        s.samples = samples;
        s.sender_mode = area > 0 ? Settings::SenderArea::Fixed : Settings::SenderArea::Paper;
        s.sender_area = area;
        const double A = s.effective_sender_area(), N = s.samples_per_pixel();
        Result r;
        ASSERT_TRUE(compute(r, f, Environment::constant(0, 0, 0), s));
        auto expected = [&](double h) {
            const int n = 600;
            double sum = 0;
            for (int iy = 0; iy < n; ++iy)
                for (int ix = 0; ix < n; ++ix) {
                    const double u = -1 + 2 * (ix + 0.5) / n, v = -1 + 2 * (iy + 0.5) / n;  // u: towards the wall
                    const double q = 1 - u * u - v * v;
                    if (q <= 0 || u <= 0)
                        continue;
                    const double t = h / u;  // |ω| = 1: the wall is h away along u
                    if (t > s.radius)
                        continue;
                    sum += A * std::sqrt(q) * u / (t * t + A / kPi);
                }
            // the disk's area is π, the grid cell's (2/n)²: E = sum·(2/n)²/π; N directions, / π.
            return N * sum * (4.0 / (double(n) * n)) / kPi / kPi * L;
        };
        // From h = 0.25 on: nearer the wall the sender's distance is that of the first
        // occluded step (up to r/16 past the hit), which the 1/d² term amplifies (at
        // h = 0.1 the estimate is half the definition's value).
        for (double h : {0.25, 0.5, 0.75}) {
            auto [got, want] = ssdo_test::corner_mean_near(f, r.indirect, 3, h, expected);
            // The same 0.03 as the auto mode's (LitWallBounceMatchesFormFactor), plus 10 %
            // of the level (the line's discretisation of d).
            EXPECT_NEAR(got, want, 0.03 + 0.1 * want) << "area " << A << " h = " << h;
            EXPECT_GT(want, 0.02) << "area " << A << " h = " << h;
        }
    }
}

// The blur's half-width: 0 means max(1, interleave / 2) (settings.h), bit for bit the
// same as asking for it; another width is another result.
TEST(Estimate, BlurRadiusDefaultIsHalfTheInterleave)
{
    Frame f = corner_frame(1.0f, 64, 48);
    for (int M : {2, 4}) {
        Settings s;
        s.interleave = M;
        s.samples = 8 * M * M;
        Result def, half, other;
        ASSERT_TRUE(compute(def, f, Environment::constant(1, 1, 1), s));
        s.blur_radius = std::max(1, M / 2);
        ASSERT_TRUE(compute(half, f, Environment::constant(1, 1, 1), s));
        s.blur_radius = M;
        ASSERT_TRUE(compute(other, f, Environment::constant(1, 1, 1), s));
        EXPECT_EQ(def.ao, half.ao) << "M = " << M;
        EXPECT_EQ(def.indirect, half.indirect) << "M = " << M;
        EXPECT_NE(def.ao, other.ao) << "M = " << M << ": blur_radius = M gave the default's result";
    }
}

// An open floor seen at grazing angles (the camera 0.1 above it, a 9° field of view: N·V
// below 0.07 everywhere), with every tile sampled (an open plane's tiles are otherwise
// skipped as provably open, and no depth test would run): the grazing branch of the
// depth test (only which side of the tangent plane) must keep every point above the plane
// open. SSAO exactly 1, the blur's rounding aside.
TEST(Estimate, GrazingOpenPlaneIsOpenWithEveryTileSampled)
{
    Plane floor{{0, 1, 0}, -0.1};
    Frame f = analytic_frame(96, 64, 9, {floor});
    detail::set_tile_skip_enabled(false);
    Result r;
    Counters cnt;
    const bool ok = bool(compute(r, f, Environment::constant(1, 1, 1), Settings{}, 0, &cnt));
    detail::set_tile_skip_enabled(true);
    ASSERT_TRUE(ok);
    EXPECT_EQ(cnt.tiles_skipped, 0u);
    size_t n = 0;
    double max_nv = 0;
    for (size_t i = 0; i < f.pixels(); ++i)
        if (f.valid[i]) {
            const float* p = &f.position[3 * i];
            const double nv = 0.1 / std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]);
            max_nv = std::max(max_nv, nv);
            ++n;
            ASSERT_NEAR(r.ao[i], 1.0f, 1e-6f) << "pixel " << i << ", N·V " << nv;
        }
    EXPECT_GT(n, f.pixels() / 3);
    EXPECT_LT(max_nv, 0.1) << "the view is not grazing";
}

TEST(Estimate, RejectsBadSettingsAndFrames)
{
    Frame f = open_floor(8, 8);
    Result r;
    Settings s;
    s.radius = std::nanf("");
    Status st = compute(r, f, Environment::constant(1, 1, 1), s);
    EXPECT_FALSE(st);
    EXPECT_NE(st.message().find("radius"), std::string::npos);
    Frame empty;
    EXPECT_FALSE(compute(r, empty, Environment::constant(1, 1, 1), Settings{}));
}
