// SPDX-License-Identifier: Apache-2.0
// The thickness model (thickness.h) and the border rule against closed forms: a thin
// plank standing off a wall, a thick block, a corner cut by the frame, and the
// estimator's convergence as its samples and line steps grow.
#include <ssdo/compute.h>

#include "analytic_scene.h"
#include "estimate/thickness.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

using namespace ssdo;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A wall z = −6 facing the camera (at the origin, looking down −z, 60° horizontal fov)
// and in front of it a plank: the box x ∈ [−b/2, b/2], z ∈ [−6 + gap, −6 + gap + w],
// infinite in y. The camera sees the plank's front face only (its sides face away from
// the camera, which lies between them in x).
struct PlankScene {
    double b, w, gap;
};

Frame plank_frame(const PlankScene& sc, int W = 320, int H = 240)
{
    Frame f;
    f.width = W, f.height = H;
    f.camera = Camera::perspective_fov(W, H, 60, mat4_identity());
    const size_t n = f.pixels();
    f.position.assign(3 * n, 0), f.normal.assign(3 * n, 0), f.albedo.assign(3 * n, 0.8f), f.direct.assign(3 * n, 0);
    f.valid.assign(n, 1);
    const double zf = -6 + sc.gap + sc.w;  // the plank's front face
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            float d[3];
            f.camera.ray_direction(float(x + 0.5), float(y + 0.5), d);
            double t = -6.0 / d[2];      // the wall
            const double tf = zf / d[2];  // the plank's front face
            if (std::fabs(tf * d[0]) <= 0.5 * sc.b)
                t = tf;
            const size_t i = size_t(y) * size_t(W) + size_t(x);
            for (int k = 0; k < 3; ++k)
                f.position[3 * i + size_t(k)] = float(t * d[k]);
            f.normal[3 * i + 2] = 1.0f;  // both face the camera (+z)
        }
    f.classify_background();
    return f;
}

// Ray-traced AO (rays of length r, cosine-weighted) of the wall point at distance g from
// the plank's side (x = b/2 + g), by quadrature. Under cosine weighting the direction's
// projection (u, v) onto the wall is uniform on the unit disk (Malley), the height gain
// per unit of travel is s = sqrt(1 − u² − v²). A ray towards the plank (u < 0) meets the
// side plane x = b/2 at t1 = g/(−u), height t1·s: on the side face if that is within
// [gap, gap + w]; below it, the ray is under the plank and meets its back face z = gap at
// t = gap/s if it rises to that height before x = −b/2 (t2 = (g + b)/(−u)). Hit when that
// t ≤ r. A 1200 × 1200 midpoint grid over the disk: error ~1e-4.
double plank_ao(const PlankScene& sc, double g, double r)
{
    const int n = 1200;
    double blocked = 0;
    for (int a = 0; a < n; ++a) {
        const double u = -1.0 + (a + 0.5) * 2.0 / n;
        if (u >= 0)
            continue;
        for (int c = 0; c < n; ++c) {
            const double v = -1.0 + (c + 0.5) * 2.0 / n;
            const double s2 = 1 - u * u - v * v;
            if (s2 <= 0)
                continue;
            const double s = std::sqrt(s2);
            const double t1 = g / -u, z1 = t1 * s;
            double th = std::numeric_limits<double>::infinity();
            if (z1 >= sc.gap && z1 <= sc.gap + sc.w)
                th = t1;
            else if (z1 < sc.gap && (g + sc.b) / -u * s >= sc.gap)
                th = sc.gap / s;
            if (th <= r)
                blocked += 1;
        }
    }
    return 1.0 - blocked * (4.0 / (double(n) * n)) / kPi;
}

// The mean SSAO and the mean closed form over the wall pixels at distance g from the
// plank's right side (a 9-row column at the image's middle, each pixel against the value
// at its own x).
std::pair<double, double> plank_mean(const Frame& f, const std::vector<float>& ao, const PlankScene& sc, double g,
                                     double r)
{
    const float p[3] = {float(0.5 * sc.b + g), 0.0f, -6.0f};
    const size_t c = ssdo_test::pixel_of(f, p);
    const int cx = int(c % size_t(f.width)), cy = int(c / size_t(f.width));
    const double gx = double(f.position[3 * c]) - 0.5 * sc.b;
    const double want = plank_ao(sc, gx, r);
    double got = 0;
    for (int y = cy - 4; y <= cy + 4; ++y)
        got += ao[size_t(y) * size_t(f.width) + size_t(cx)];
    return {got / 9, want};
}

Settings precise(int samples = 512, int steps = 32)
{
    Settings s;
    s.samples = samples;
    s.interleave = 1;
    s.line_steps = steps;
    s.blur = false;
    return s;
}

const PlankScene kPlank{0.2, 0.2, 0.3};  // 20 cm square, 30 cm off the wall

}  // namespace

TEST(Thickness, InferredFromWidth)
{
    const Frame f = plank_frame(kPlank);
    std::vector<float> th;
    detail::infer_thickness(th, nullptr, f, 0.0f, 1.0f, 0);
    ASSERT_EQ(th.size(), f.pixels());
    // The plank's front: closed at both ends in x (the wall beyond is farther), open in
    // y (it leaves the frame): as thick as it is wide, b, to within a pixel's footprint
    // (6 · tan 30° · 2 / 320 = 0.022 at the wall; the plank's pixels cover b to ±1).
    // The wall: goes behind the plank and leaves the frame: the cap.
    const size_t mid = size_t(120) * 320 + 160;
    EXPECT_NEAR(th[mid], kPlank.b, 0.025);
    const size_t wall = size_t(120) * 320 + 40;
    EXPECT_EQ(th[wall], 1.0f);
    // Constant: every foreground pixel that thick.
    detail::infer_thickness(th, nullptr, f, 0.25f, 1.0f, 0);
    EXPECT_EQ(th[mid], 0.25f);
    EXPECT_EQ(th[wall], 0.25f);
}

// Untrusted pixels (Frame::untrusted, read_frame's garbage) inside a surface are a hole
// in it, not two silhouettes: with every fifth column and every fifth row untrusted (a
// grid of holes, 36 % of the pixels), the wall keeps the cap and the plank its width
// (before, each hole cut the wall into thin runs, and 20 % garbage lightened the Cycles
// fixture's SSAO by 0.011 on average).
TEST(Thickness, UntrustedHolesDoNotCutASurface)
{
    const Frame clean = plank_frame(kPlank);
    Frame f = clean;
    f.untrusted.assign(f.pixels(), 0);
    for (size_t i = 0; i < f.pixels(); ++i)
        if ((i % 5 == 2 || (i / 320) % 5 == 3) && f.valid[i]) {
            f.untrusted[i] = 1, f.valid[i] = 0;
            for (int k = 0; k < 3; ++k)
                f.position[3 * i + size_t(k)] = 1e7f;  // what read_frame found: garbage
        }
    std::vector<float> a, b;
    detail::infer_thickness(a, nullptr, clean, 0.0f, 1.0f, 0);
    detail::infer_thickness(b, nullptr, f, 0.0f, 1.0f, 0);
    size_t wall = 0, plank = 0;
    for (size_t i = 0; i < f.pixels(); ++i) {
        if (!f.valid[i])
            continue;
        // A hole at the plank's edge moves that end by a pixel: a footprint (0.022).
        ASSERT_NEAR(b[i], a[i], 0.025) << "pixel " << i % 320 << ", " << i / 320;
        wall += a[i] == 1.0f, plank += a[i] < 0.5f;
    }
    EXPECT_GT(wall, 10000u);
    EXPECT_GT(plank, 1000u);
}

TEST(Thickness, SameBitsOnAnyThreadCount)
{
    // The corner with a sphere in front of it, for some thin-and-closed runs.
    const Frame f = ssdo_test::analytic_frame(97, 61, 60, {{{0, 1, 0}, -2.0}, {{0, 0, 1}, -6.0}}, {{{0.5, -1.0, -4.5}, 0.4}});
    std::vector<float> a, b;
    detail::infer_thickness(a, nullptr, f, 0.0f, 1.0f, 1);
    detail::infer_thickness(b, nullptr, f, 0.0f, 1.0f, 3);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
    // The sphere is 0.8 across: its pixels get about that, capped at 1 elsewhere.
    float lo = 1.0f;
    for (size_t i = 0; i < a.size(); ++i) {
        ASSERT_TRUE(std::isfinite(a[i]));
        if (f.valid[i])
            lo = std::min(lo, a[i]);
    }
    EXPECT_LT(lo, 0.9f);
}

TEST(Thickness, ThinPlankMatchesItsClosedForm)
{
    const Frame f = plank_frame(kPlank);
    for (Settings::Estimator est : {Settings::Estimator::SSDO, Settings::Estimator::Bitmask}) {
        Settings s = precise(256, 16);
        s.estimator = est;
        if (est == Settings::Estimator::Bitmask)
            s.samples = 32;
        Result r, old;
        ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
        Settings o = s;
        o.thickness = o.range_check * o.radius;  // the model before: every surface r thick
        ASSERT_TRUE(compute(old, f, Environment::constant(1, 1, 1), o));
        for (double g : {0.15, 0.3, 0.6}) {
            auto [got, want] = plank_mean(f, r.ao, kPlank, g, s.radius);
            auto [was, want2] = plank_mean(f, old.ao, kPlank, g, s.radius);
            std::printf("[ plank    ] %s g %.2f: closed form %.4f, auto %.4f, old (thickness r) %.4f\n",
                        est == Settings::Estimator::SSDO ? "ssdo" : "bitmask", g, want, got, was);
            // 0.025: Monte-Carlo error of 256 directions (32 slices) over 9 pixels is under
            // 0.01; the rest is the model's bias·r (the slab starts 0.02 behind the plank's
            // front, so its back face sits 0.02 high), the pixel footprint (±0.022 of b) and
            // the 16 line steps' reach. The model before (every surface r thick) is off by
            // 0.02–0.12 here: the 30 cm gap behind the plank counted as solid.
            EXPECT_NEAR(got, want, 0.025) << "g = " << g;
            if (g < 0.5) {
                EXPECT_LT(was, want - 0.02) << "g = " << g;
            }
            (void)want2;
        }
    }
}

TEST(Thickness, ThickBlockKeepsTheCapAndEndsAtItsSideFaces)
{
    // A block 1.5 wide, 0.3 in front of the wall: wider than the cap (range_check·r =
    // 1). Its front face is flat up to its edges, so the solid is taken to end at side
    // faces perpendicular to it through the edges (a box). At the centre the view ray
    // runs straight back: the cap. Right of the centre the ray leans outwards and leaves
    // through the right side face x = x_e after a depth of (x_e − x)·|z|/x.
    const PlankScene block{1.5, 1.5, 0.3};
    const Frame f = plank_frame(block);
    std::vector<float> th, hidden;
    detail::infer_thickness(th, &hidden, f, 0.0f, 1.0f, 0);
    const size_t centre = size_t(120) * 320 + 160;
    EXPECT_EQ(th[centre], 1.0f);
    // The edge as the image has it: the last block pixel's point (the true edge lies up
    // to a pixel beyond it; at these grazing rays a pixel is worth ~0.15 of depth).
    const float* row = &f.position[3 * size_t(120) * 320];
    int last = 160;
    while (last + 1 < 320 && std::fabs(row[3 * (last + 1) + 2] + 6.0f) > 0.01f)
        ++last;
    const double x_edge = row[3 * last];
    int checked = 0;
    for (int x = 200; x < last; ++x) {
        const float* P = &row[3 * x];
        const double bound = (x_edge - P[0]) * -P[2] / P[0];
        if (bound > 1.0)
            continue;
        // Plus one pixel's footprint (depth · tan 30° · 2 / 320: 0.015), as every width.
        const double footprint = -P[2] * std::tan(3.14159265358979 / 6) * 2 / 320;
        EXPECT_NEAR(th[size_t(120) * 320 + size_t(x)], bound + footprint, 1e-4) << "x " << x;
        ++checked;
    }
    EXPECT_GT(checked, 5);
}

TEST(Thickness, HiddenSurfaceIsTheWallBehindTheThinThing)
{
    // The wall beyond the plank's silhouettes goes on behind it as its plane: every
    // plank pixel's hidden depth is the wall's depth on its ray, 6 (camera depth), and
    // the wall, with nothing nearer beyond it, hides nothing. With a constant thickness
    // (the bitmask paper's model) there are no hidden surfaces.
    const Frame f = plank_frame(kPlank);
    std::vector<float> th, hidden;
    detail::infer_thickness(th, &hidden, f, 0.0f, 1.0f, 0);
    ASSERT_EQ(hidden.size(), f.pixels());
    const size_t mid = size_t(120) * 320 + 160, wall = size_t(120) * 320 + 40;
    EXPECT_NEAR(hidden[mid], 6.0f, 1e-4f);
    EXPECT_EQ(hidden[wall], std::numeric_limits<float>::infinity());
    detail::infer_thickness(th, &hidden, f, 0.25f, 1.0f, 0);
    EXPECT_EQ(hidden[mid], std::numeric_limits<float>::infinity());
}

// More samples and more line steps never take the estimate further from the closed
// form: the error of the thin plank's receivers at K = 2, 4, 8, 16, 32 steps (and 4×
// the samples at each doubling of K past 4) falls or stays within noise.
TEST(Thickness, ConvergesWithSamplesAndSteps)
{
    const Frame f = plank_frame(kPlank, 240, 180);
    double prev = 1e9;
    auto error = [&](const Settings& s) {
        Result r;
        EXPECT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
        double err = 0;
        int n = 0;
        for (double g : {0.1, 0.2, 0.3, 0.45, 0.6, 0.8}) {
            auto [got, want] = plank_mean(f, r.ao, kPlank, g, s.radius);
            err += std::fabs(got - want);
            ++n;
        }
        return err / n;
    };
    for (int K : {2, 4, 8, 16, 32}) {
        Settings s = precise(K <= 4 ? 64 : 64 * K / 4, K);
        const double err = error(s);
        Settings o = s;
        o.thickness = o.range_check * o.radius;
        std::printf("[ converge ] N %d K %d: mean |error| %.4f (every surface r thick: %.4f)\n", s.samples, K, err,
                    K == 4 || K == 32 ? error(o) : -1.0);
        // 0.005: the Monte-Carlo noise of the mean over 54 pixels at 64 directions, and
        // the floor the model's bias·r leaves (measured 0.003–0.007 from K = 16 on). The
        // model before (every surface r thick) rises from 0.047 at K = 4 to 0.067 at K = 32.
        EXPECT_LE(err, prev + 0.005) << "K = " << K;
        prev = std::min(prev, err);
    }
    EXPECT_LT(prev, 0.01);
}

// The border rule: the floor–wall corner of analytic_scene.h, at the frame's left edge.
// Half of a border pixel's hemisphere lies past the edge; the floor and the wall go on
// there as their tangent planes, so the corner's closed form holds to the same tolerance
// as at the image's centre (CornerMatchesClosedFormWithManySamples).
TEST(Thickness, CornerCutByTheFrameMatchesClosedForm)
{
    const Frame f = ssdo_test::corner_frame(0.0f);
    Settings s;
    s.samples = 256, s.interleave = 1, s.line_steps = 16, s.blur = false;
    Result r;
    ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
    for (double h : {0.25, 0.5, 0.8}) {
        const float p[3] = {0.0f, -2.0f, float(-6.0 + h)};
        const size_t c = ssdo_test::pixel_of(f, p);
        const int cy = int(c / size_t(f.width));
        double got = 0, want = 0;
        for (int x = 0; x < 3; ++x) {
            const size_t i = size_t(cy) * size_t(f.width) + size_t(x);
            ASSERT_TRUE(f.valid[i]);
            got += r.ao[i];
            want += ssdo_test::corner_ao(double(f.position[3 * i + 2]) + 6.0, s.radius);
        }
        std::printf("[ border   ] h %.2f: closed form %.4f, left columns %.4f\n", h, want / 3, got / 3);
        EXPECT_NEAR(got / 3, want / 3, 0.03) << "h = " << h;
    }
}
