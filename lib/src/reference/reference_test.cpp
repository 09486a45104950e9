// SPDX-License-Identifier: Apache-2.0
#include <ssdo/compute.h>
#include <ssdo/reference.h>

#include "scene/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Prepared {
    ssdo::Scene scene;
    ssdo::SceneRender render;
    ssdo::Frame frame;
};

Prepared prepare(const ssdo::Scene& scene)
{
    Prepared p;
    p.scene = scene;
    ssdo::Status st = ssdo::render_scene(p.render, scene);
    EXPECT_TRUE(st.ok()) << st.message();
    st = ssdo::scene_frame(p.frame, p.render, scene);
    EXPECT_TRUE(st.ok()) << st.message();
    return p;
}

ssdo::Result reference(const Prepared& p, const ssdo::Environment& env, const ssdo::Settings& s, int samples,
                       int nthreads = 0, std::uint32_t seed = 0)
{
    ssdo::ReferenceOptions opt;
    opt.samples = samples;
    opt.seed = seed;
    ssdo::Result r;
    ssdo::Status st = ssdo::reference_compute(r, p.frame, p.scene, env, s, opt, nthreads);
    EXPECT_TRUE(st.ok()) << st.message();
    return r;
}

// The cosine-weighted fraction of the hemisphere above a floor point at distance h from
// an infinite vertical wall whose rays hit the wall within r: by Malley's method the
// projected directions are uniform on the unit disk, and a direction with disk
// coordinate x (towards the wall) hits within r iff x > h/r — a circular segment.
double corner_blocked_fraction(double h, double r)
{
    const double a = h / r;
    if (a >= 1)
        return 0;
    return (std::acos(a) - a * std::sqrt(1 - a * a)) / kPi;
}

// A floor (x ≥ 0) meeting a wall x = 0 that faces +x, both much larger than the
// radius, lit by a horizontal sun straight onto the wall.
ssdo::Scene corner_scene(bool flipped_wall)
{
    ssdo::Mesh mesh;
    ssdo_test::add_floor(mesh, 0, 30, -30, 30, {0.5f, 0.5f, 0.5f});
    ssdo_test::add_wall_x0(mesh, 30, -30, 30, {0.6f, 0.3f, 0.15f}, flipped_wall);
    ssdo::Scene s = ssdo_test::make_scene(mesh, 96, 72, 70.0, {5, 3, 3}, {0.8, 0.5, -0.5});
    s.sun_direction[0] = 1, s.sun_direction[1] = 0, s.sun_direction[2] = 0;
    s.sun_irradiance[0] = 2, s.sun_irradiance[1] = 3, s.sun_irradiance[2] = 4;
    return s;
}

}  // namespace

// Nothing within the radius: every sample is open, so AO is 1 and the direct light the
// constant radiance, both exactly (the mean of N equal terms summed in double), and
// there is no bounce at all.
TEST(Reference, OpenPlaneIsFullyVisibleExactly)
{
    ssdo::Mesh mesh;
    ssdo_test::add_floor(mesh, -60, 60, -60, 60, {0.5f, 0.25f, 0.8f});
    Prepared p = prepare(ssdo_test::make_scene(mesh, 64, 48, 60.0, {0, 2, 4}, {0, 0, 0}));
    const ssdo::Environment env = ssdo::Environment::constant(0.3f, 0.6f, 1.7f);
    ssdo::Settings s;
    s.radius = 1.0f;
    ssdo::Result r = reference(p, env, s, 64);
    const std::size_t n = p.frame.pixels();
    ASSERT_EQ(r.ao.size(), n);
    ASSERT_EQ(r.direct.size(), 3 * n);
    ASSERT_EQ(r.indirect.size(), 3 * n);
    ASSERT_EQ(r.beauty.size(), 3 * n);
    EXPECT_TRUE(r.bent.empty()) << "bent normals are off by default";
    std::size_t valid = 0;
    const float L[3] = {0.3f, 0.6f, 1.7f};
    for (std::size_t i = 0; i < n; ++i) {
        valid += p.frame.valid[i];
        ASSERT_EQ(r.ao[i], 1.0f);
        for (int c = 0; c < 3; ++c) {
            const float want = p.frame.valid[i] ? L[c] : 0.0f;
            ASSERT_EQ(r.direct[3 * i + c], want);
            ASSERT_EQ(r.indirect[3 * i + c], 0.0f);
            ASSERT_EQ(r.beauty[3 * i + c], p.frame.valid[i] ? p.frame.albedo[3 * i + c] * (want + 0.0f) : 0.0f);
        }
    }
    EXPECT_EQ(valid, n) << "the plane fills the view";
}

// The 90° corner against its closed form (corner_blocked_fraction) on floor and wall
// pixels (the geometry is symmetric under swapping them). Tolerance per pixel: 3σ of a
// Bernoulli estimate with N samples, plus 1/N for the quantisation of a count — our
// stratified samples do better than independent ones, so this is a safe bound.
TEST(Reference, CornerMatchesClosedForm)
{
    Prepared p = prepare(corner_scene(false));
    ssdo::Settings s;
    s.radius = 2.0f;
    const int N = 1024;
    ssdo::Result r = reference(p, ssdo::Environment::constant(1, 1, 1), s, N);
    int tested = 0, near_wall = 0;
    double worst = 0;
    for (std::size_t i = 0; i < p.frame.pixels(); ++i) {
        if (!p.frame.valid[i])
            continue;
        const float* P = &p.render.P[3 * i];
        const float* Nw = &p.render.N[3 * i];
        double h;
        if (Nw[1] > 0.999f)  // floor: distance to the wall
            h = P[0];
        else if (Nw[0] > 0.999f)  // wall: height above the floor
            h = P[1];
        else
            continue;
        if (std::fabs(P[2]) > 20 || P[0] > 20 || P[1] > 20)
            continue;  // keep the radius well inside the finite quads
        const double want = 1.0 - corner_blocked_fraction(h, s.radius);
        const double tol = 3.0 * std::sqrt(want * (1 - want) / N) + 1.0 / N;
        EXPECT_NEAR(r.ao[i], want, tol) << "h = " << h;
        worst = std::max(worst, std::fabs(r.ao[i] - want));
        ++tested;
        near_wall += h < 0.5;
    }
    EXPECT_GT(tested, 1000);
    EXPECT_GT(near_wall, 50) << "pixels close to the foot of the wall, where AO → 0.5";
    // With a constant white environment SSDO_direct is the same count: AO exactly.
    for (std::size_t i = 0; i < p.frame.pixels(); ++i)
        if (p.frame.valid[i]) {
            ASSERT_EQ(r.direct[3 * i], r.ao[i]);
        }
}

// --multibounce in the reference, as compute() applies it: the fit of the plain SSAO at
// each pixel's mean albedo, bit for bit (the same samples: the same seed).
TEST(Reference, MultibounceIsTheFitOfThePlainSsao)
{
    Prepared p = prepare(corner_scene(false));
    ssdo::Settings s;
    s.radius = 2.0f;
    const ssdo::Result plain = reference(p, ssdo::Environment::constant(1, 1, 1), s, 64);
    s.multibounce = true;
    const ssdo::Result mb = reference(p, ssdo::Environment::constant(1, 1, 1), s, 64);
    std::size_t brighter = 0;
    for (std::size_t i = 0; i < p.frame.pixels(); ++i) {
        if (!p.frame.valid[i]) {
            ASSERT_EQ(mb.ao[i], plain.ao[i]);
            continue;
        }
        const float* a = &p.frame.albedo[3 * i];
        ASSERT_EQ(mb.ao[i], ssdo::multibounce_ao(plain.ao[i], (a[0] + a[1] + a[2]) / 3.0f)) << "pixel " << i;
        brighter += mb.ao[i] > plain.ao[i];
    }
    EXPECT_GT(brighter, 100u);
}

// The bounce in the corner: every occluded floor sample hits the sunlit wall, whose
// outgoing radiance is ρ/π · E (the sun is straight on it, nothing shadows it), so
// indirect = ρ/π · E · (1 − AO) with the very same samples: relative 1e-5 (the sum of
// N float-rounded terms). The wall's occluder is the floor, which the horizontal sun
// does not light: no bounce there. A wall turned the other way (the floor sees its back)
// still occludes identically but sends nothing.
TEST(Reference, CornerBounceComesFromTheLitWallOnly)
{
    Prepared p = prepare(corner_scene(false));
    Prepared back = prepare(corner_scene(true));
    ssdo::Settings s;
    s.radius = 2.0f;
    const ssdo::Environment env = ssdo::Environment::constant(1, 1, 1);
    ssdo::Result r = reference(p, env, s, 256);
    ssdo::Result rb = reference(back, env, s, 256);
    const float rho[3] = {0.6f, 0.3f, 0.15f};
    int floor_px = 0, wall_px = 0;
    for (std::size_t i = 0; i < p.frame.pixels(); ++i) {
        if (!p.frame.valid[i])
            continue;
        const float* Nw = &p.render.N[3 * i];
        // Occlusion does not depend on the winding; a sample may flip where a hit lies
        // right at the radius (the same triangle, wound the other way, rounds t differently).
        if (Nw[1] > 0.999f) {
            EXPECT_NEAR(r.ao[i], rb.ao[i], 2.0 / 256);
        }
        for (int c = 0; c < 3; ++c) {
            const double Lo = rho[c] / kPi * p.scene.sun_irradiance[c];
            if (Nw[1] > 0.999f) {
                EXPECT_NEAR(r.indirect[3 * i + c], Lo * (1.0 - r.ao[i]), 1e-5 * Lo);
                EXPECT_EQ(rb.indirect[3 * i + c], 0.0f);
                floor_px += c == 0;
            } else if (Nw[0] > 0.999f) {
                EXPECT_NEAR(r.indirect[3 * i + c], 0.0f, 1e-6 * Lo);
                wall_px += c == 0;
            }
        }
    }
    EXPECT_GT(floor_px, 500);
    EXPECT_GT(wall_px, 500);
}

// SSDO_direct turns the environment with the camera: a wall facing +z (world) under a
// sky that is bright above the horizon and black below sees half of it (cosine-weighted),
// although the camera looks down at it so that its camera-space "up" is tilted. The
// tolerance (0.03) covers the bilinear blend of the map's rows at the horizon (one row
// of 32 is 1/32 of π) and the sampling noise.
TEST(Reference, DirectLooksUpTheEnvironmentInWorldSpace)
{
    const int W = 64, H = 32;
    std::vector<float> px(std::size_t(W) * H * 3, 0.0f);
    for (int y = 0; y < H / 2; ++y)
        for (int x = 0; x < W; ++x)
            for (int c = 0; c < 3; ++c)
                px[(std::size_t(y) * W + x) * 3 + c] = 1.0f;
    ssdo::Environment env;
    ssdo::Status st = ssdo::Environment::from_pixels(W, H, px, ssdo::Environment::Up::Y, 0.0f, env);
    ASSERT_TRUE(st.ok()) << st.message();

    ssdo::Mesh mesh;  // the plane z = 0 facing +z
    ssdo_test::add_quad(mesh, {-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}, {0.8f, 0.8f, 0.8f});
    Prepared p = prepare(ssdo_test::make_scene(mesh, 48, 36, 40.0, {0, 3, 3}, {0, 0, 0}));
    ssdo::Settings s;
    s.effects = ssdo::kEffectDirect;
    ssdo::Result r = reference(p, env, s, 512);
    EXPECT_TRUE(r.ao.empty() && r.indirect.empty()) << "only the requested layer";
    ASSERT_EQ(r.direct.size(), 3 * p.frame.pixels());
    for (std::size_t i = 0; i < p.frame.pixels(); ++i) {
        ASSERT_TRUE(p.frame.valid[i]);
        EXPECT_NEAR(r.direct[3 * i], 0.5f, 0.03f);
    }
}

// Seeded from pixel coordinates only: the same bits for any thread count, other bits
// for another seed.
TEST(Reference, DeterministicAcrossThreadCountsAndSeeded)
{
    Prepared p = prepare(corner_scene(false));
    ssdo::Settings s;
    s.radius = 2.0f;
    s.bent_normals = true;
    const ssdo::Environment env = ssdo::Environment::constant(0.5f, 0.7f, 1.0f);
    ssdo::Result a = reference(p, env, s, 32, 1), b = reference(p, env, s, 32, 3);
    ssdo::Result c = reference(p, env, s, 32, 2, /*seed*/ 7);
    auto same = [](const std::vector<float>& x, const std::vector<float>& y) {
        return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
    };
    EXPECT_TRUE(same(a.ao, b.ao));
    EXPECT_TRUE(same(a.direct, b.direct));
    EXPECT_TRUE(same(a.indirect, b.indirect));
    EXPECT_TRUE(same(a.beauty, b.beauty));
    EXPECT_TRUE(same(a.bent, b.bent));
    EXPECT_FALSE(same(a.ao, c.ao));
    ASSERT_EQ(a.bent.size(), 3 * p.frame.pixels());
    for (std::size_t i = 0; i < p.frame.pixels(); ++i) {
        const float* v = &a.bent[3 * i];
        EXPECT_NEAR(v[0] * v[0] + v[1] * v[1] + v[2] * v[2], 1.0f, 1e-5f);
    }
}

TEST(Reference, RejectsBadInputs)
{
    Prepared p = prepare(corner_scene(false));
    const ssdo::Environment env = ssdo::Environment::constant(1, 1, 1);
    ssdo::Settings s;
    ssdo::ReferenceOptions opt;
    ssdo::Result r;
    opt.samples = 0;
    EXPECT_FALSE(ssdo::reference_compute(r, p.frame, p.scene, env, s, opt).ok());
    opt.samples = 8;
    s.radius = -1;
    EXPECT_FALSE(ssdo::reference_compute(r, p.frame, p.scene, env, s, opt).ok());
    s = ssdo::Settings();
    ssdo::Frame bad = p.frame;
    bad.normal.pop_back();
    EXPECT_FALSE(ssdo::reference_compute(r, bad, p.scene, env, s, opt).ok());
    ssdo::Scene broken = p.scene;
    broken.mesh.indices.push_back(0);
    EXPECT_FALSE(ssdo::reference_compute(r, p.frame, broken, env, s, opt).ok());
}
