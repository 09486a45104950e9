// SPDX-License-Identifier: Apache-2.0
// Imperfect position AOVs on a real render (the Cycles spheres fixture): far points,
// silhouette pixels averaged from two surfaces, random garbage, motion-smeared positions.
// Each corrupted file is written here, at test time, from the fixture's pixels (OIIO,
// uncompressed), then read with read_frame. The camera fitted to it must be within
// 0.01 px of the clean file's camera (the largest distance between the two cameras'
// projections of the clean positions); 60 % garbage must fail naming the inlier share.
// The pixels found untrusted must not darken their neighbours: away from them the result
// equals the clean file's within 0.01 RMSE (docs/camera_fit.md).
#include "hard_util.h"
#include "test_util.h"

#include <ssdo/frame.h>
#include <ssdo/io.h>

#include <OpenImageIO/imageio.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace {

// The fixture's pixels, all channels, float, interleaved.
struct Fixture {
    OIIO::ImageSpec spec;
    std::vector<float> px;
    int P = -1;  // channel of ViewLayer.Position.X (Y, Z follow)
    int Z = -1;  // ViewLayer.Depth.Z
    std::vector<std::uint8_t> fg;  // position not 0 and depth a surface
    size_t npix() const { return size_t(spec.width) * size_t(spec.height); }
    float* pos(size_t i) { return &px[i * size_t(spec.nchannels) + size_t(P)]; }
    const float* pos(size_t i) const { return &px[i * size_t(spec.nchannels) + size_t(P)]; }
};

const Fixture& fixture()
{
    static const Fixture f = [] {
        Fixture r;
        auto in = OIIO::ImageInput::open(ssdo_test::data_path("spheres.exr"));
        if (!in)
            return r;
        r.spec = in->spec();
        r.px.resize(r.npix() * size_t(r.spec.nchannels));
        in->read_image(0, 0, 0, r.spec.nchannels, OIIO::TypeFloat, r.px.data());
        r.P = r.spec.channelindex("ViewLayer.Position.X");
        r.Z = r.spec.channelindex("ViewLayer.Depth.Z");
        r.fg.resize(r.npix());
        for (size_t i = 0; i < r.npix(); ++i) {
            const float* p = r.pos(i);
            const float z = r.px[i * size_t(r.spec.nchannels) + size_t(r.Z)];
            r.fg[i] = (p[0] != 0 || p[1] != 0 || p[2] != 0) && z > 0 && z < 1e9f;
        }
        return r;
    }();
    return f;
}

std::string write(const Fixture& f, const std::string& path)
{
    OIIO::ImageSpec spec = f.spec;
    spec.set_format(OIIO::TypeFloat);
    spec.attribute("compression", "none");
    auto out = OIIO::ImageOutput::create(path);
    if (!out || !out->open(path, spec) || !out->write_image(OIIO::TypeFloat, f.px.data()) || !out->close())
        return "cannot write " + path;
    return "";
}

// The foreground pixels in a fixed pseudo-random order (the same on every machine).
std::vector<size_t> shuffled_foreground(const Fixture& f, std::uint64_t seed)
{
    std::vector<size_t> idx;
    for (size_t i = 0; i < f.npix(); ++i)
        if (f.fg[i])
            idx.push_back(i);
    std::mt19937_64 rng(seed);
    for (size_t k = idx.size(); k > 1; --k)
        std::swap(idx[k - 1], idx[size_t(rng() % k)]);
    return idx;
}

size_t foreground_count(const Fixture& f) { return size_t(std::count(f.fg.begin(), f.fg.end(), 1)); }

// 0.5 % of the foreground positions scaled by 1e7 about the world origin.
Fixture far_points(double share = 0.005)
{
    Fixture f = fixture();
    const std::vector<size_t> idx = shuffled_foreground(f, 1);
    for (size_t k = 0; k < size_t(share * double(idx.size())); ++k)
        for (int c = 0; c < 3; ++c)
            f.pos(idx[k])[c] *= 1e7f;
    return f;
}

// Silhouette pixels (a 4-neighbour on another surface: depth step > 5 %) replaced by the
// mean of their own and that neighbour's position, as a box pixel filter averages the two
// surfaces an edge pixel covers; as many as 5 % of the foreground, in a fixed order.
Fixture silhouette_means(double share = 0.05, size_t* replaced = nullptr)
{
    const Fixture& clean = fixture();
    Fixture f = clean;
    const int W = f.spec.width, H = f.spec.height;
    auto depth = [&](size_t i) { return clean.px[i * size_t(clean.spec.nchannels) + size_t(clean.Z)]; };
    const size_t want = size_t(share * double(foreground_count(clean)));
    size_t n = 0;
    for (size_t i : shuffled_foreground(clean, 2)) {
        if (n >= want)
            break;
        const int x = int(i % size_t(W)), y = int(i / size_t(W));
        const int off[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
        for (const auto& o : off) {
            const int xx = x + o[0], yy = y + o[1];
            if (xx < 0 || yy < 0 || xx >= W || yy >= H)
                continue;
            const size_t j = size_t(yy) * size_t(W) + size_t(xx);
            if (!clean.fg[j] || std::fabs(depth(j) - depth(i)) < 0.05f * depth(i))
                continue;
            for (int c = 0; c < 3; ++c)
                f.pos(i)[c] = 0.5f * (clean.pos(i)[c] + clean.pos(j)[c]);
            ++n;
            break;
        }
    }
    if (replaced)
        *replaced = n;
    return f;
}

// A share of the foreground positions replaced by uniform random points in the box the
// scene spans, twice over.
Fixture garbage(double share)
{
    Fixture f = fixture();
    double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
    for (size_t i = 0; i < f.npix(); ++i)
        if (f.fg[i])
            for (int c = 0; c < 3; ++c)
                lo[c] = std::min(lo[c], double(f.pos(i)[c])), hi[c] = std::max(hi[c], double(f.pos(i)[c]));
    const std::vector<size_t> idx = shuffled_foreground(f, 3);
    std::mt19937_64 rng(4);
    for (size_t k = 0; k < size_t(share * double(idx.size())); ++k)
        for (int c = 0; c < 3; ++c) {
            const double u = double(rng() >> 11) / 9007199254740992.0;
            const double mid = 0.5 * (lo[c] + hi[c]), half = hi[c] - lo[c];
            f.pos(idx[k])[c] = float(mid + (2 * u - 1) * half);
        }
    return f;
}

// Motion blur over the left half of the frame: each foreground pixel's position is the
// mean of the 9 positions a horizontal motion of 9 px sweeps over it, background hits
// (position 0, as Cycles writes them) included, as the Position pass averages its samples.
Fixture motion_smear()
{
    const Fixture& clean = fixture();
    Fixture f = clean;
    const int W = f.spec.width, H = f.spec.height;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W / 2; ++x) {
            const size_t i = size_t(y) * size_t(W) + size_t(x);
            if (!clean.fg[i])
                continue;
            double s[3] = {0, 0, 0};
            for (int k = -4; k <= 4; ++k) {
                const int xx = std::clamp(x + k, 0, W - 1);
                const float* p = clean.pos(size_t(y) * size_t(W) + size_t(xx));
                for (int c = 0; c < 3; ++c)
                    s[c] += p[c];
            }
            for (int c = 0; c < 3; ++c)
                f.pos(i)[c] = float(s[c] / 9);
        }
    return f;
}

// The largest distance, in pixels, between where cameras a and b see the clean positions.
double camera_distance(const ssdo::Camera& a, const ssdo::Camera& b)
{
    const Fixture& f = fixture();
    double worst = 0;
    for (size_t i = 0; i < f.npix(); ++i) {
        if (!f.fg[i])
            continue;
        const double w[3] = {f.pos(i)[0], f.pos(i)[1], f.pos(i)[2]};
        float qa[3], qb[3], ua, va, ub, vb;
        a.world_to_camera_point(w, qa);
        b.world_to_camera_point(w, qb);
        if (!a.project(qa, ua, va) || !b.project(qb, ub, vb))
            return 1e30;
        worst = std::max(worst, std::hypot(double(ua) - ub, double(va) - vb));
    }
    return worst;
}

struct Read {
    ssdo::Status status;
    ssdo::Frame frame;
    ssdo::AovReport report;
};

Read read(const Fixture& f, const ssdo_test::TempDir& dir, const std::string& name)
{
    Read r;
    const std::string path = dir.file(name + ".exr");
    const std::string w = write(f, path);
    if (!w.empty()) {
        r.status = ssdo::Status::Error(w);
        return r;
    }
    r.status = ssdo::read_frame(r.frame, path, {}, &r.report);
    return r;
}

const Read& clean_read()
{
    static ssdo_test::TempDir dir;
    static const Read r = read(fixture(), dir, "clean");
    return r;
}

void expect_camera_kept(const Fixture& f, const std::string& name, double min_fraction)
{
    ASSERT_GE(fixture().P, 0) << "fixture tests/data/spheres.exr not readable";
    const Read& clean = clean_read();
    ASSERT_TRUE(clean.status) << clean.status.message();
    ssdo_test::TempDir dir;
    const Read r = read(f, dir, name);
    ASSERT_TRUE(r.status) << name << ": " << r.status.message();
    const double d = camera_distance(clean.frame.camera, r.frame.camera);
    EXPECT_LT(d, 0.01) << name << ": camera moved by " << d << " px; " << r.report.camera_source;
    EXPECT_GE(r.report.reprojection_inlier_fraction, min_fraction) << name;
    EXPECT_LT(r.report.reprojection_inlier_fraction, 1.0) << name << ": the corruption went unnoticed";
    EXPECT_NE(r.report.to_string().find("camera inliers: "), std::string::npos);
    // Sane numbers: no 1e+29 in what inspect prints.
    EXPECT_EQ(r.report.to_string().find("e+2"), std::string::npos) << r.report.to_string();
    EXPECT_EQ(r.report.to_string().find("e+3"), std::string::npos) << r.report.to_string();
    std::printf("%s: camera within %.2g px of the clean fit; %s\n", name.c_str(), d, r.report.camera_source.c_str());
}

TEST(HardCamera, FarPointsHalfPercent) { expect_camera_kept(far_points(), "far_points", 0.99); }

TEST(HardCamera, SilhouetteMeansFivePercent)
{
    size_t n = 0;
    const Fixture f = silhouette_means(0.05, &n);
    // The fixture's silhouettes against another surface hold fewer pixels than 5 % of
    // the foreground; all of them are replaced then.
    EXPECT_GT(n, 500u);
    expect_camera_kept(f, "silhouette_means", 0.9);
}

TEST(HardCamera, TwentyPercentGarbage) { expect_camera_kept(garbage(0.2), "garbage_20", 0.79); }

// The fit, the untrusted mask and the fill are the same bits on any thread count.
TEST(HardCamera, FitAndUntrustedAcrossThreadCounts)
{
    ssdo_test::TempDir dir;
    const std::string path = dir.file("garbage_20.exr");
    ASSERT_EQ(write(garbage(0.2), path), "");
    ssdo::Frame f1, f3;
    ASSERT_TRUE(ssdo::read_frame(f1, path, {}, nullptr, 1));
    ASSERT_TRUE(ssdo::read_frame(f3, path, {}, nullptr, 3));
    EXPECT_EQ(f1.camera.world_to_camera, f3.camera.world_to_camera);
    EXPECT_EQ(f1.camera.fx, f3.camera.fx);
    EXPECT_EQ(f1.camera.cx, f3.camera.cx);
    EXPECT_EQ(f1.camera.cy, f3.camera.cy);
    EXPECT_EQ(f1.untrusted, f3.untrusted);
    EXPECT_EQ(f1.valid, f3.valid);
    ssdo::Settings s;
    s.samples = 16;
    ssdo::Result r;
    ASSERT_TRUE(ssdo::compute(r, f1, hard::constant_env(), s, 2));
    ssdo::Result a = r, b = r;
    ssdo::fill_untrusted(a, f1, 1);
    ssdo::fill_untrusted(b, f1, 3);
    EXPECT_TRUE(hard::bitwise_equal(a, b));
}

// A scene that is mostly one plane: most minimal samples are degenerate (coplanar) and
// are drawn again, so the fit still finds the camera.
TEST(HardCamera, MostlyOnePlaneStillFits)
{
    hard::SceneParams sp;
    sp.W = 96, sp.H = 72;
    sp.wall = false;
    sp.eye[0] = 0, sp.eye[1] = -14, sp.eye[2] = 9;  // looking down on the ground: the sphere is small
    const hard::Aovs a = hard::render(sp);
    size_t sphere = 0, hits = 0;
    for (size_t i = 0; i < a.pixels(); ++i)
        if (a.hit[i])
            ++hits, sphere += a.P[3 * i + 2] > 1e-4f ? 1 : 0;
    ASSERT_GT(hits, 1000u);
    EXPECT_LT(double(sphere), 0.15 * double(hits));
    ssdo_test::TempDir dir;
    hard::WriteSpec ws;
    ws.matrices = false;
    ASSERT_EQ(hard::write_exr(dir.file("plane.exr"), a, ws), "");
    ssdo::Frame f;
    ssdo::AovReport rep;
    const ssdo::Status s = ssdo::read_frame(f, dir.file("plane.exr"), {}, &rep);
    ASSERT_TRUE(s) << s.message();
    double worst = 0;
    for (size_t i = 0; i < a.pixels(); ++i) {
        if (!a.hit[i])
            continue;
        const double w[3] = {a.P[3 * i], a.P[3 * i + 1], a.P[3 * i + 2]};
        float qa[3], qb[3], ua, va, ub, vb;
        a.camera.world_to_camera_point(w, qa);
        f.camera.world_to_camera_point(w, qb);
        ASSERT_TRUE(a.camera.project(qa, ua, va) && f.camera.project(qb, ub, vb));
        worst = std::max(worst, std::hypot(double(ua) - ub, double(va) - vb));
    }
    EXPECT_LT(worst, 0.01) << rep.camera_source << "; sphere " << sphere << " of " << hits << " px";
    std::printf("mostly one plane: sphere %zu of %zu px; camera within %.2g px\n", sphere, hits, worst);
}

// Camera-space positions (and normals), as RenderMan and V-Ray write them: only the
// intrinsics are fitted. With 20 % garbage they stay within 0.01 px of the clean ones.
TEST(HardCamera, CameraSpacePositionsWithTwentyPercentGarbage)
{
    const Read& clean = clean_read();
    ASSERT_TRUE(clean.status) << clean.status.message();
    const ssdo::Camera& cam = clean.frame.camera;
    auto to_camera_space = [&](Fixture f) {
        const int N = f.spec.channelindex("ViewLayer.Normal.X");
        for (size_t i = 0; i < f.npix(); ++i) {
            float* p = f.pos(i);
            if (p[0] == 0 && p[1] == 0 && p[2] == 0)
                continue;
            const double w[3] = {p[0], p[1], p[2]};
            cam.world_to_camera_point(w, p);
            float* n = &f.px[i * size_t(f.spec.nchannels) + size_t(N)];
            const double wn[3] = {n[0], n[1], n[2]};
            if (n[0] != 0 || n[1] != 0 || n[2] != 0)
                cam.world_to_camera_dir(wn, n);
        }
        return f;
    };
    ssdo::ReadOptions ro;
    ro.aov_overrides = {{"position", "ViewLayer.Position.X,ViewLayer.Position.Y,ViewLayer.Position.Z:camera"},
                        {"normal", "ViewLayer.Normal.X,ViewLayer.Normal.Y,ViewLayer.Normal.Z:camera"}};
    ssdo_test::TempDir dir;
    ssdo::Frame fc, fg;
    ssdo::AovReport rep;
    ASSERT_EQ(write(to_camera_space(fixture()), dir.file("cam.exr")), "");
    ASSERT_EQ(write(to_camera_space(garbage(0.2)), dir.file("cam_garbage.exr")), "");
    ssdo::Status s = ssdo::read_frame(fc, dir.file("cam.exr"), ro);
    ASSERT_TRUE(s) << s.message();
    s = ssdo::read_frame(fg, dir.file("cam_garbage.exr"), ro, &rep);
    ASSERT_TRUE(s) << s.message();
    // Both cameras see camera space (identity pose): compare where they project the clean
    // camera-space positions.
    double worst = 0;
    const Fixture& c = fixture();
    for (size_t i = 0; i < c.npix(); ++i) {
        if (!c.fg[i])
            continue;
        const double w[3] = {c.pos(i)[0], c.pos(i)[1], c.pos(i)[2]};
        float q[3], ua, va, ub, vb;
        cam.world_to_camera_point(w, q);
        ASSERT_TRUE(fc.camera.project(q, ua, va) && fg.camera.project(q, ub, vb));
        worst = std::max(worst, std::hypot(double(ua) - ub, double(va) - vb));
    }
    EXPECT_LT(worst, 0.01) << fg.camera.source;
    EXPECT_NEAR(fc.camera.fx, cam.fx, 1e-3);
    EXPECT_GE(rep.reprojection_inlier_fraction, 0.79);
    EXPECT_GT(rep.untrusted_pixels, size_t(0.19 * double(foreground_count(c))));
    std::printf("camera space, 20%% garbage: intrinsics within %.2g px of the clean fit; %s; %zu untrusted\n", worst,
                fg.camera.source.c_str(), rep.untrusted_pixels);
}

TEST(HardCamera, MotionSmearedPositions) { expect_camera_kept(motion_smear(), "motion_smear", 0.5); }

TEST(HardCamera, SixtyPercentGarbageFailsNamingTheInlierShare)
{
    ssdo_test::TempDir dir;
    const Read r = read(garbage(0.6), dir, "garbage_60");
    ASSERT_FALSE(r.status);
    const std::string& m = r.status.message();
    EXPECT_NE(m.find("garbage_60.exr: no camera"), std::string::npos) << m;
    EXPECT_NE(m.find("of the foreground pixels within"), std::string::npos) << m;
    EXPECT_NE(m.find("50% inliers"), std::string::npos) << m;
    EXPECT_EQ(m.find("e+"), std::string::npos) << m;
    std::printf("%s\n", m.c_str());
}

// Untrusted pixels: found, never occluders or senders, their own result filled in range;
// away from the corrupted pixels the result equals the clean file's within 0.01 RMSE.
// "Away": more than `margin` px from any pixel whose position the corruption changed or
// that read_frame found untrusted. 3 px is the geometry-aware blur's reach (the default
// interleave 4 blurs over 2 px; a missing pixel changes which sample patterns its
// neighbours average). With 20 % garbage no pixel is 3 px from every bad one: there the
// margin is 0, every trusted pixel that kept its position.
void expect_untrusted_harmless(const Fixture& f, const std::string& name, double min_found, int margin = 3,
                               ssdo::Settings::Estimator est = ssdo::Settings::Estimator::SSDO)
{
    const Read& clean = clean_read();
    ASSERT_TRUE(clean.status) << clean.status.message();
    ssdo_test::TempDir dir;
    const Read r = read(f, dir, name);
    ASSERT_TRUE(r.status) << r.status.message();
    ASSERT_EQ(r.frame.untrusted.size(), r.frame.pixels()) << name << ": no untrusted pixel found";
    // The corrupted pixels are found.
    const Fixture& c = fixture();
    std::vector<std::uint8_t> changed(c.npix(), 0);
    size_t corrupted = 0, found = 0;
    for (size_t i = 0; i < c.npix(); ++i) {
        changed[i] = c.fg[i] && (f.pos(i)[0] != c.pos(i)[0] || f.pos(i)[1] != c.pos(i)[1] ||
                                 f.pos(i)[2] != c.pos(i)[2]);
        corrupted += changed[i];
        found += changed[i] && r.frame.untrusted[i];
    }
    EXPECT_GE(double(found), min_found * double(corrupted)) << name << ": " << found << " of " << corrupted;
    ssdo::Settings s;
    s.estimator = est;
    s.effects = est == ssdo::Settings::Estimator::SSDO ? ssdo::kEffectAO | ssdo::kEffectDirect | ssdo::kEffectIndirect
                                                       : ssdo::kEffectAO;  // what the horizon estimators compute
    ssdo::Result a, b;
    ASSERT_TRUE(ssdo::compute(a, clean.frame, hard::constant_env(), s));
    ASSERT_TRUE(ssdo::compute(b, r.frame, hard::constant_env(), s));
    ssdo::fill_untrusted(b, r.frame);
    std::vector<std::uint8_t> away(r.frame.pixels(), 0);
    const int W = r.frame.width, H = r.frame.height;
    size_t nuntrusted = 0, naway = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const size_t i = size_t(y) * size_t(W) + size_t(x);
            if (r.frame.untrusted[i]) {
                ++nuntrusted;
                EXPECT_TRUE(std::isfinite(b.ao[i]) && b.ao[i] >= 0 && b.ao[i] <= 1) << i;
                for (int k = 0; k < 3 && !b.direct.empty(); ++k)
                    EXPECT_TRUE(std::isfinite(b.direct[3 * i + size_t(k)]) && b.direct[3 * i + size_t(k)] >= 0) << i;
                continue;
            }
            bool near = false;
            for (int dy = -margin; dy <= margin; ++dy)
                for (int dx = -margin; dx <= margin; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    const size_t k = size_t(yy) * size_t(W) + size_t(xx);
                    near = near || (xx >= 0 && yy >= 0 && xx < W && yy < H && (r.frame.untrusted[k] || changed[k]));
                }
            away[i] = clean.frame.valid[i] && r.frame.valid[i] && !near;
            naway += away[i];
        }
    EXPECT_GT(naway, 5000u) << name << ": too few pixels to compare";
    const double e_ao = ssdo_test::rmse(a.ao, b.ao, 1, away);
    const double e_direct = a.direct.empty() ? 0.0 : ssdo_test::rmse(a.direct, b.direct, 3, away);
    const double e_ind = a.indirect.empty() ? 0.0 : ssdo_test::rmse(a.indirect, b.indirect, 3, away);
    std::printf("%s: %zu untrusted pixels (%zu of %zu corrupted found); RMSE at %zu pixels away from them: SSAO "
                "%.2g, direct %.2g, indirect %.2g\n",
                name.c_str(), nuntrusted, found, corrupted, naway, e_ao, e_direct, e_ind);
    EXPECT_LT(e_ao, 0.01) << name;
    EXPECT_LT(e_direct, 0.01) << name;
    EXPECT_LT(e_ind, 0.01) << name;
}

TEST(HardCamera, UntrustedFarPointsDoNotDarkenNeighbours) { expect_untrusted_harmless(far_points(), "far_points", 1.0); }

TEST(HardCamera, UntrustedSilhouetteMeansDoNotDarkenNeighbours)
{
    expect_untrusted_harmless(silhouette_means(), "silhouette_means", 0.9);
}

TEST(HardCamera, UntrustedGarbageDoesNotDarkenNeighbours)
{
    expect_untrusted_harmless(garbage(0.2), "garbage_20", 1.0, 0);
}

TEST(HardCamera, MotionSmearDoesNotDarkenTheRest) { expect_untrusted_harmless(motion_smear(), "motion_smear", 0.0); }

// The horizon estimators (SSAO only) see an untrusted sample as its stand-in's surface
// too: before, they passed over it as open, and 20 % garbage read 0.012 (GTAO) and 0.015
// (bitmask) away from the bad pixels.
TEST(HardCamera, UntrustedHarmlessToTheHorizonEstimators)
{
    for (auto e : {ssdo::Settings::Estimator::GTAO, ssdo::Settings::Estimator::Bitmask}) {
        const std::string est = e == ssdo::Settings::Estimator::GTAO ? "GTAO " : "bitmask ";
        expect_untrusted_harmless(far_points(), est + "far_points", 1.0, 3, e);
        expect_untrusted_harmless(silhouette_means(), est + "silhouette_means", 0.9, 3, e);
        expect_untrusted_harmless(garbage(0.2), est + "garbage_20", 1.0, 0, e);
        expect_untrusted_harmless(motion_smear(), est + "motion_smear", 0.0, 3, e);
    }
}

}  // namespace
