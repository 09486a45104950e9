// SPDX-License-Identifier: Apache-2.0
// Hard geometry and cameras: a set 1e6 units from the origin, radius 1e-6 and 1e6, images
// 1×1, 1×N, N×1 and odd sizes, overscan and crop data windows, half-float inputs, an
// all-sky image, a camera inside geometry, an orthographic camera, touching geometry
// (d → 0 senders) and 1e6-bright senders. Each: read_frame → compute under a constant and
// a map environment, the invariants of hard_util.h and the continuity bounds.
#include "hard_util.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace {

using hard::Aovs;

double foreground_mean(const std::vector<float>& v, const std::vector<std::uint8_t>& valid)
{
    double s = 0;
    size_t n = 0;
    for (size_t i = 0; i < valid.size(); ++i)
        if (valid[i])
            s += v[i], ++n;
    return n ? s / double(n) : 0.0;
}

// ---- a set far from the origin ----------------------------------------------------------

// The same set and camera shifted 1e6 units. World positions are stored as float32 in the
// file, whose spacing at 1e6 is 1/16 unit: the positions themselves carry up to ±1/32
// unit of noise (3 % of the radius, more than the 2 % bias), so SSAO cannot be bit-equal.
// The bound: mean |ΔSSAO| over the image ≤ 5e-3 against the set at the origin (the noise
// flips the few samples whose test point lies within 1/32 of a surface; measured 5.9e-4);
// with depth instead of world positions (camera-relative, full precision) ≤ 2e-4
// (measured 0: only the float32 camera translation differs).
TEST(HardGeometry, FarFromOriginMatchesOrigin)
{
    ssdo_test::TempDir dir;
    hard::SceneParams at0, far;
    far.offset[0] = 6e5, far.offset[1] = -8e5, far.offset[2] = 0;  // |offset| = 1e6
    const Aovs a0 = hard::render(at0), a1 = hard::render(far);
    hard::expect_continuous(a1, dir.path(), "1e6 from the origin");
    ASSERT_EQ(hard::write_exr(dir.file("o.exr"), a0), "");
    ASSERT_EQ(hard::write_exr(dir.file("f.exr"), a1), "");
    hard::Run r0 = hard::run_file(dir.file("o.exr"), hard::constant_env());
    hard::Run r1 = hard::run_file(dir.file("f.exr"), hard::constant_env());
    ASSERT_TRUE(r0.status && r1.status) << r1.status.message();
    const double d = hard::mean_abs_diff(r0.result.ao, r1.result.ao);
    RecordProperty("mean_abs_dAO_world_P", std::to_string(d));
    EXPECT_LE(d, 5e-3) << "SSAO of the set at 1e6 differs from the set at the origin";
}

TEST(HardGeometry, FarFromOriginDepthOnlyMatchesOrigin)
{
    ssdo_test::TempDir dir;
    hard::SceneParams at0, far;
    far.offset[0] = 6e5, far.offset[1] = -8e5, far.offset[2] = 0;
    const Aovs a0 = hard::render(at0), a1 = hard::render(far);
    hard::WriteSpec ws;
    ws.P = false;
    hard::expect_continuous(a1, dir.path(), "1e6 from the origin, depth only", ws);
    ASSERT_EQ(hard::write_exr(dir.file("o.exr"), a0, ws), "");
    ASSERT_EQ(hard::write_exr(dir.file("f.exr"), a1, ws), "");
    for (int e = 0; e < 2; ++e) {
        const ssdo::Environment& env = e ? hard::map_env() : hard::constant_env();
        hard::Run r0 = hard::run_file(dir.file("o.exr"), env), r1 = hard::run_file(dir.file("f.exr"), env);
        ASSERT_TRUE(r0.status && r1.status) << r1.status.message();
        const double d = hard::mean_abs_diff(r0.result.ao, r1.result.ao);
        RecordProperty("mean_abs_dAO_depth_only", std::to_string(d));
        EXPECT_LE(d, 2e-4) << "depth-only SSAO at 1e6 differs from the origin";
        EXPECT_LE(hard::mean_abs_diff(r0.result.direct, r1.result.direct), 2e-4 * hard::mean_of(r0.result.direct));
    }
}

// ---- radius extremes --------------------------------------------------------------------

// r = 1e-6: far below a pixel's footprint; nothing but the surface itself lies within
// reach, so the scene is open: mean SSAO ≥ 0.99, no bounce.
TEST(HardGeometry, RadiusTiny)
{
    ssdo_test::TempDir dir;
    const Aovs a = hard::render({});
    ssdo::Settings s;
    s.radius = 1e-6f;
    hard::expect_continuous(a, dir.path(), "radius 1e-6", {}, s);
    ASSERT_EQ(hard::write_exr(dir.file("a.exr"), a), "");
    hard::Run r = hard::run_file(dir.file("a.exr"), hard::constant_env(), s);
    ASSERT_TRUE(r.status) << r.status.message();
    EXPECT_GE(foreground_mean(r.result.ao, r.frame.valid), 0.99);
    EXPECT_LE(hard::max_of(r.result.indirect), 1e-3 * hard::max_of(r.frame.direct));
}

// r = 1e6: every surface on screen is within reach (and within the range check), and
// almost every line step lands far off screen. Sane and continuous. (Not asserted: that
// it is more occluded than at r = 1 — ray-traced AO would be; see hard_cases.md,
// "known limits".)
TEST(HardGeometry, RadiusHuge)
{
    ssdo_test::TempDir dir;
    const Aovs a = hard::render({});
    ssdo::Settings s;
    s.radius = 1e6f;
    hard::expect_continuous(a, dir.path(), "radius 1e6", {}, s);
    ssdo::Settings paper = s;
    paper.sender_mode = ssdo::Settings::SenderArea::Paper;  // A_s = π r² / N = 2e11
    hard::expect_continuous(a, dir.path(), "radius 1e6, paper sender area", {}, paper);
}

// ---- image sizes ------------------------------------------------------------------------

void sized_case(int W, int H, const std::string& label)
{
    ssdo_test::TempDir dir;
    hard::SceneParams sp;
    sp.W = W, sp.H = H;
    const Aovs a = hard::render(sp);
    // Tiny images: a perturbation can flip a whole pixel's sample, so the mean over a
    // handful of pixels is bounded by one sample per pixel per flipped test (1/16), not by
    // the large-image bound.
    hard::Bounds b;
    if (a.pixels() < 200)
        b.ao = b.light = 1.0 / 16;
    hard::expect_continuous(a, dir.path(), label, {}, {}, {}, b);
}

TEST(HardGeometry, Image1x1) { sized_case(1, 1, "1x1"); }
TEST(HardGeometry, Image1xN) { sized_case(1, 37, "1x37"); }
TEST(HardGeometry, ImageNx1) { sized_case(53, 1, "53x1"); }
TEST(HardGeometry, OddSizes)
{
    for (auto [w, h] : {std::pair{3, 5}, {7, 3}, {33, 17}, {97, 13}, {65, 33}}) {
        SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h));
        sized_case(w, h, std::to_string(w) + "x" + std::to_string(h));
    }
}

// Overscan (a data window larger than the display, negative origin) and a crop with an odd
// origin: the interleaving pattern and the projection follow display coordinates.
TEST(HardGeometry, OverscanAndCropDataWindows)
{
    {
        ssdo_test::TempDir dir;
        hard::SceneParams sp;
        sp.x0 = -5, sp.y0 = -3, sp.w = sp.W + 10, sp.h = sp.H + 6;
        hard::expect_continuous(hard::render(sp), dir.path(), "overscan");
    }
    {
        ssdo_test::TempDir dir;
        hard::SceneParams sp;
        sp.x0 = 7, sp.y0 = 5, sp.w = 21, sp.h = 13;
        hard::expect_continuous(hard::render(sp), dir.path(), "crop");
    }
}

// The known answer for a data window: the full frame's pixels. A pixel's estimate depends
// only on the pixels its samples and its blur window reach, so wherever those lie inside
// both windows, a crop's and an overscan's layers are the full frame's at the same display
// pixel, bit for bit (sample pattern, projection and blur all in display coordinates).
// The reach: the blur's half-width plus the largest projected radius r·f/(z − r) over the
// frame's foreground, plus the thickness model's reach (range_check·r projected the same
// way), plus two pixels.
TEST(HardGeometry, CropAndOverscanAreTheFullFramesPixels)
{
    ssdo_test::TempDir dir;
    hard::SceneParams full;
    full.W = 96, full.H = 72;
    ssdo::Settings s;
    s.radius = 0.2f;  // small enough that a 61×47 crop keeps > 400 pixels past the reach
    const int blur = std::max(1, s.interleave / 2);
    hard::Run rf;
    {
        const Aovs a = hard::render(full);
        ASSERT_EQ(hard::write_exr(dir.file("full.exr"), a), "");
        rf = hard::run_file(dir.file("full.exr"), hard::map_env(), s);
        ASSERT_TRUE(rf.status) << rf.status.message();
    }
    double reach = 0, th_reach = 0;
    for (size_t i = 0; i < rf.frame.pixels(); ++i)
        if (rf.frame.valid[i]) {
            const double z = -double(rf.frame.position[3 * i + 2]);
            ASSERT_GT(z, 2 * s.radius);
            reach = std::max(reach, s.radius * rf.frame.camera.fx / (z - s.radius));
            // A sampled texel's thickness (estimate/thickness.h) depends on the pixels
            // within range_check·r of it along its row and column, and the one beyond.
            const double cap = double(s.range_check) * s.radius;
            th_reach = std::max(th_reach, cap * rf.frame.camera.fx / (z - cap));
        }
    const int margin = blur + int(std::ceil(reach)) + int(std::ceil(th_reach)) + 2;
    struct Window {
        const char* name;
        int x0, y0, w, h;
    };
    for (const Window& win : {Window{"overscan", -5, -3, full.W + 10, full.H + 6}, Window{"crop", 17, 11, 61, 47}}) {
        SCOPED_TRACE(win.name);
        hard::SceneParams sp = full;
        sp.x0 = win.x0, sp.y0 = win.y0, sp.w = win.w, sp.h = win.h;
        const Aovs a = hard::render(sp);
        const std::string path = dir.file(std::string(win.name) + ".exr");
        ASSERT_EQ(hard::write_exr(path, a), "");
        hard::Run r = hard::run_file(path, hard::map_env(), s);
        ASSERT_TRUE(r.status) << r.status.message();
        ASSERT_EQ(r.frame.origin_x, win.x0);
        ASSERT_EQ(r.frame.origin_y, win.y0);
        // Display pixels at least `margin` inside both windows.
        const int x0 = std::max(0, win.x0) + margin, x1 = std::min(full.W, win.x0 + win.w) - margin;
        const int y0 = std::max(0, win.y0) + margin, y1 = std::min(full.H, win.y0 + win.h) - margin;
        size_t compared = 0, occluded = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const size_t i = size_t(y) * size_t(full.W) + size_t(x);
                const size_t j = size_t(y - win.y0) * size_t(win.w) + size_t(x - win.x0);
                ASSERT_EQ(r.frame.valid[j], rf.frame.valid[i]) << x << "," << y;
                ASSERT_EQ(r.result.ao[j], rf.result.ao[i]) << "SSAO at display pixel " << x << "," << y;
                for (int c = 0; c < 3; ++c) {
                    ASSERT_EQ(r.result.direct[3 * j + size_t(c)], rf.result.direct[3 * i + size_t(c)]) << x << "," << y;
                    ASSERT_EQ(r.result.indirect[3 * j + size_t(c)], rf.result.indirect[3 * i + size_t(c)]) << x << "," << y;
                }
                ++compared;
                occluded += rf.frame.valid[i] && rf.result.ao[i] < 0.95f;
            }
        RecordProperty(std::string("compared_") + win.name, int(compared));
        EXPECT_GT(compared, 400u) << "margin " << margin;
        EXPECT_GT(occluded, 20u) << "the compared pixels should include occluded ones";
    }
}

// ---- storage ----------------------------------------------------------------------------

// Half-float AOVs (positions quantised to 1/128 unit at depth 4..8 — 40 % of the bias —,
// normals to 5e-4): sane and continuous, and within mean |ΔSSAO| ≤ 1e-3 of the float file
// (measured 3.5e-5: the tangent-plane test absorbs the quantisation).
TEST(HardGeometry, HalfFloatInputs)
{
    ssdo_test::TempDir dir;
    const Aovs a = hard::render({});
    hard::WriteSpec half;
    half.half = true;
    hard::expect_continuous(a, dir.path(), "half inputs", half);
    ASSERT_EQ(hard::write_exr(dir.file("h.exr"), a, half), "");
    ASSERT_EQ(hard::write_exr(dir.file("f.exr"), a), "");
    hard::Run rh = hard::run_file(dir.file("h.exr"), hard::constant_env());
    hard::Run rf = hard::run_file(dir.file("f.exr"), hard::constant_env());
    ASSERT_TRUE(rh.status && rf.status) << rh.status.message();
    const double d = hard::mean_abs_diff(rh.result.ao, rf.result.ao);
    RecordProperty("mean_abs_dAO_half", std::to_string(d));
    EXPECT_LE(d, 1e-3);
}

// Half denormals (6e-8 .. 6e-5) in colours and normals: flushed or kept, never NaN.
TEST(HardGeometry, HalfDenormalColours)
{
    ssdo_test::TempDir dir;
    Aovs a = hard::render({});
    for (size_t i = 0; i < a.pixels(); i += 3)
        for (int k = 0; k < 3; ++k) {
            a.albedo[3 * i + size_t(k)] = 3e-6f;
            a.direct[3 * i + size_t(k)] = 1e-7f;
        }
    hard::WriteSpec half;
    half.half = true;
    hard::expect_continuous(a, dir.path(), "half denormal colours", half);
}

// ---- what the camera sees ---------------------------------------------------------------

// Looking up into the sky: no pixel is foreground. AO 1, no light everywhere.
TEST(HardGeometry, AllSkyImage)
{
    ssdo_test::TempDir dir;
    hard::SceneParams sp;
    sp.eye[0] = 0, sp.eye[1] = -8, sp.eye[2] = 3;
    sp.target[0] = 0, sp.target[1] = -7, sp.target[2] = 10;
    const Aovs a = hard::render(sp);
    for (auto h : a.hit)
        ASSERT_EQ(h, 0);
    hard::expect_continuous(a, dir.path(), "all sky");
    ASSERT_EQ(hard::write_exr(dir.file("s.exr"), a), "");
    hard::Run r = hard::run_file(dir.file("s.exr"), hard::map_env());
    ASSERT_TRUE(r.status) << r.status.message();
    for (size_t i = 0; i < a.pixels(); ++i)
        ASSERT_EQ(r.result.ao[i], 1.0f);
    EXPECT_EQ(hard::max_of(r.result.direct), 0.0);
}

// The camera at the centre of the sphere: every pixel sees its inside, with outward
// (back-facing) normals that get flipped; a closed concave surface, heavily occluded.
TEST(HardGeometry, CameraInsideGeometry)
{
    ssdo_test::TempDir dir;
    hard::SceneParams sp;
    sp.eye[0] = 0, sp.eye[1] = 0, sp.eye[2] = 1;
    sp.target[0] = 1, sp.target[1] = 0.2, sp.target[2] = 0.9;
    const Aovs a = hard::render(sp);
    size_t hits = 0;
    for (auto h : a.hit)
        hits += h;
    ASSERT_EQ(hits, a.pixels());
    hard::expect_continuous(a, dir.path(), "camera inside the sphere");
    ASSERT_EQ(hard::write_exr(dir.file("i.exr"), a), "");
    hard::Run r = hard::run_file(dir.file("i.exr"), hard::constant_env());
    ASSERT_TRUE(r.status) << r.status.message();
    // Every pixel is a surface, its normal flipped to face the camera. (Its occluders, the
    // rest of the sphere, are behind the camera: screen space cannot see them, so SSAO
    // stays near 1 — not asserted either way.)
    size_t facing = 0;
    for (size_t i = 0; i < a.pixels(); ++i) {
        const float* p = &r.frame.position[3 * i];
        const float* n = &r.frame.normal[3 * i];
        facing += r.frame.valid[i] && (p[0] * n[0] + p[1] * n[1] + p[2] * n[2] < 0);
    }
    EXPECT_EQ(facing, a.pixels());
}

// An orthographic camera (worldToNDC without perspective divide).
TEST(HardGeometry, OrthographicCamera)
{
    ssdo_test::TempDir dir;
    hard::SceneParams sp;
    sp.ortho = true;
    const Aovs a = hard::render(sp);
    hard::expect_continuous(a, dir.path(), "orthographic");
    ASSERT_EQ(hard::write_exr(dir.file("o.exr"), a), "");
    hard::Run r = hard::run_file(dir.file("o.exr"), hard::constant_env());
    ASSERT_TRUE(r.status) << r.status.message();
    EXPECT_EQ(r.frame.camera.projection, ssdo::Camera::Projection::Orthographic);
    const double m = foreground_mean(r.result.ao, r.frame.valid);
    EXPECT_GT(m, 0.5);
    EXPECT_LT(m, 1.0);
    // The depth buffer against its closed form: each foreground pixel's camera-space point
    // is the true camera's world_to_camera times the rendered world point (to float
    // precision: 1e-5 of the scene's size), and it projects orthographically onto its own
    // pixel centre (u = cx + fx·x, v = cy − fy·y; 1e-3 px).
    const ssdo::Mat4d& M = a.camera.world_to_camera;
    size_t fg = 0;
    for (size_t i = 0; i < a.pixels(); ++i) {
        if (!a.hit[i])
            continue;
        ASSERT_TRUE(r.frame.valid[i]) << i;
        ++fg;
        const float* P = &a.P[3 * i];
        for (int k = 0; k < 3; ++k) {
            const double want = M[size_t(4 * k)] * P[0] + M[size_t(4 * k + 1)] * P[1] + M[size_t(4 * k + 2)] * P[2] +
                                M[size_t(4 * k + 3)];
            ASSERT_NEAR(r.frame.position[3 * i + size_t(k)], want, 1e-4) << "pixel " << i << " axis " << k;
        }
        const ssdo::Camera& c = r.frame.camera;
        const double u = c.cx + c.fx * r.frame.position[3 * i], v = c.cy - c.fy * r.frame.position[3 * i + 1];
        ASSERT_NEAR(u, double(i % size_t(a.w)) + 0.5, 1e-3) << "pixel " << i;
        ASSERT_NEAR(v, double(i / size_t(a.w)) + 0.5, 1e-3) << "pixel " << i;
    }
    EXPECT_GT(fg, a.pixels() / 4);
    // An open ground plane seen orthographically: nothing can occlude, SSAO exactly 1.
    sp.sphere = sp.wall = false;
    const Aovs g = hard::render(sp);
    ASSERT_EQ(hard::write_exr(dir.file("og.exr"), g), "");
    hard::Run rg = hard::run_file(dir.file("og.exr"), hard::constant_env());
    ASSERT_TRUE(rg.status) << rg.status.message();
    for (size_t i = 0; i < g.pixels(); ++i)
        if (rg.frame.valid[i]) {
            ASSERT_EQ(rg.result.ao[i], 1.0f) << "pixel " << i;
        }
}

// ---- the bounce at its limits ------------------------------------------------------------

// The sphere touches the ground: senders at d → 0. With the default (Auto) sender area
// each occluded sample carries exactly its sender's radiance/N, so SSDO_indirect is a
// weighted mean of sender radiances: ≤ the brightest direct radiance in the frame.
// With the paper's constant area the d → 0 rule caps a sample at one hemisphere of sender
// radiance: ≤ samples_per_pixel × the brightest (finite, bounded, continuous).
TEST(HardGeometry, TouchingGeometryBounded)
{
    ssdo_test::TempDir dir;
    const Aovs a = hard::render({});
    hard::expect_continuous(a, dir.path(), "touching geometry");
    ASSERT_EQ(hard::write_exr(dir.file("t.exr"), a), "");
    hard::Run r = hard::run_file(dir.file("t.exr"), hard::constant_env());
    ASSERT_TRUE(r.status) << r.status.message();
    const double maxL = hard::max_of(r.frame.direct);
    ASSERT_GT(maxL, 0);
    EXPECT_LE(hard::max_of(r.result.indirect), maxL * (1 + 1e-5));
    EXPECT_GT(hard::max_of(r.result.indirect), 0);

    ssdo::Settings paper;
    paper.sender_mode = ssdo::Settings::SenderArea::Paper;
    hard::expect_continuous(a, dir.path(), "touching geometry, paper sender area", {}, paper);
    hard::Run rp = hard::run_file(dir.file("t.exr"), hard::constant_env(), paper);
    ASSERT_TRUE(rp.status);
    EXPECT_LE(hard::max_of(rp.result.indirect), maxL * paper.samples_per_pixel() * (1 + 1e-5));
}

// Senders 1e6 bright (the wall's direct radiance ~1e5..1e6): the bounce scales with them,
// stays finite and bounded by the brightest sender; continuity relative to the level.
TEST(HardGeometry, BrightSenders)
{
    ssdo_test::TempDir dir;
    hard::SceneParams sp;
    sp.wall_gain = 1e6f / 0.2f;
    const Aovs a = hard::render(sp);
    hard::expect_continuous(a, dir.path(), "1e6-bright senders");
    ASSERT_EQ(hard::write_exr(dir.file("b.exr"), a), "");
    hard::Run r = hard::run_file(dir.file("b.exr"), hard::map_env());
    ASSERT_TRUE(r.status) << r.status.message();
    const double maxL = hard::max_of(r.frame.direct);
    EXPECT_GT(maxL, 1e5);
    EXPECT_LE(hard::max_of(r.result.indirect), maxL * (1 + 1e-5));
    EXPECT_GT(hard::max_of(r.result.indirect), 1e3) << "the bright wall lights nothing";
}

// A Frame whose camera is degenerate is refused with a message, not estimated.
TEST(HardGeometry, DegenerateCameraIsAnError)
{
    const Aovs a = hard::render({});
    ssdo_test::TempDir dir;
    ASSERT_EQ(hard::write_exr(dir.file("a.exr"), a), "");
    ssdo::Frame f;
    ASSERT_TRUE(ssdo::read_frame(f, dir.file("a.exr")));
    for (double bad : {0.0, -1.0, double(std::nan("")), double(INFINITY)}) {
        ssdo::Frame g = f;
        g.camera.fx = bad;
        ssdo::Result res;
        ssdo::Status s = ssdo::compute(res, g, hard::constant_env(), {});
        EXPECT_FALSE(s) << "fx = " << bad;
        EXPECT_NE(s.message().find("camera"), std::string::npos) << s.message();
    }
}

}  // namespace
