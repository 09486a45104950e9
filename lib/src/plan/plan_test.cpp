// SPDX-License-Identifier: Apache-2.0
#include <ssdo/compute.h>
#include <ssdo/plan.h>

#include "analytic_scene.h"
#include "estimate/tile_skip.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

using namespace ssdo;

namespace ssdo_test {
// Turns the open-tile shortcut off for its lifetime (the full path, for comparisons).
struct TileSkipOff {
    TileSkipOff() { ssdo::detail::set_tile_skip_enabled(false); }
    ~TileSkipOff() { ssdo::detail::set_tile_skip_enabled(true); }
};
}  // namespace ssdo_test

namespace {
Frame corner_frame(float wall_radiance)
{
    ssdo_test::Plane floor{{0, 1, 0}, -2.0};
    ssdo_test::Plane wall{{0, 0, 1}, -6.0};
    wall.radiance[0] = wall.radiance[1] = wall.radiance[2] = wall_radiance;
    return ssdo_test::analytic_frame(64, 48, 60, {floor, wall});
}
}  // namespace

TEST(Plan, ConstantEnvironmentShortcutEqualsFullPath)
{
    Frame f = corner_frame(1.0f);
    Settings s;
    Plan plan;
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(0.5f, 0.5f, 0.5f), s));
    EXPECT_TRUE(plan.constant_environment);
    EXPECT_EQ(plan.estimated_env_lookups, 0u);
    // The full path: the same constant as a map (1×1 texel) takes look-ups.
    Environment as_map;
    ASSERT_TRUE(Environment::from_pixels(4, 2, std::vector<float>(4 * 2 * 3, 0.5f), Environment::Up::Y, 0, as_map));
    Result shortcut, full;
    Counters c1, c2;
    ASSERT_TRUE(compute(shortcut, f, Environment::constant(0.5f, 0.5f, 0.5f), s, 0, &c1));
    ASSERT_TRUE(compute(full, f, as_map, s, 0, &c2));
    EXPECT_EQ(c1.env_lookups, 0u) << "the shortcut must not look anything up";
    EXPECT_GT(c2.env_lookups, 0u);
    // Same answer within float tolerance: the map path is 0.5 (the uniform map's cosine-
    // weighted mean) less the occluded directions' 0.5 / N each, the shortcut the open
    // fraction times 0.5 — equal up to rounding.
    for (size_t i = 0; i < shortcut.direct.size(); ++i)
        ASSERT_NEAR(shortcut.direct[i], full.direct[i], 1e-6f);
}

TEST(Plan, NoBounceWithoutDirectLight)
{
    Frame f = corner_frame(0.0f);  // every pixel's direct radiance is zero
    Plan plan;
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(1, 1, 1), Settings{}));
    EXPECT_FALSE(plan.effects & kEffectIndirect);
    f.direct.clear();
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(1, 1, 1), Settings{}));
    EXPECT_FALSE(plan.effects & kEffectIndirect);
    Settings only_bounce;
    only_bounce.effects = kEffectIndirect;
    Status st = make_plan(plan, f, Environment::constant(1, 1, 1), only_bounce);
    EXPECT_FALSE(st);
    EXPECT_NE(st.message().find("direct-light"), std::string::npos) << st.message();
}

TEST(Plan, BackgroundIsNotEstimated)
{
    // Only the floor: the upper half of the image is sky.
    ssdo_test::Plane floor{{0, 1, 0}, -2.0};
    Frame f = ssdo_test::analytic_frame(40, 30, 60, {floor});
    Plan plan;
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(1, 1, 1), Settings{}));
    Result r;
    Counters c;
    ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), Settings{}, 0, &c));
    EXPECT_LT(plan.pixels_foreground, plan.pixels_total);
    // Foreground pixels are estimated by sampling, or shown open without it (tile_skip.cpp).
    EXPECT_EQ(c.pixels_estimated + c.pixels_skipped, plan.pixels_foreground) << "the counters show the sky was skipped";
    EXPECT_EQ(c.samples + c.pixels_skipped * std::uint64_t(Settings{}.samples_per_pixel()), plan.estimated_samples);
    EXPECT_LE(c.depth_tests, plan.estimated_depth_tests);
    // With the open-tile shortcut off, every foreground pixel is sampled: exactly the estimate.
    ssdo_test::TileSkipOff off;
    ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), Settings{}, 0, &c));
    EXPECT_EQ(c.pixels_estimated, plan.pixels_foreground);
    EXPECT_EQ(c.samples, plan.estimated_samples);
    EXPECT_EQ(c.tiles_skipped, 0u);
    // The depth tests: at most one per point on a line (the estimate: samples × K), fewer
    // only by the points that fall off screen or behind the camera (here under a fifth).
    EXPECT_LE(c.depth_tests, plan.estimated_depth_tests);
    EXPECT_GT(c.depth_tests, plan.estimated_depth_tests * 4 / 5);
}

TEST(Plan, ZeroDirectLightBounceShortcutEqualsFullPath)
{
    // The rule drops the bounce when the senders' light is zero: the full path computes an
    // all-zero SSDO_indirect and the same beauty, bit for bit.
    Frame f = corner_frame(0.0f);
    Plan plan;
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(1, 1, 1), Settings{}));
    ASSERT_FALSE(plan.effects & kEffectIndirect);
    Settings planned;
    planned.effects = plan.effects;
    Result shortcut, full;
    Counters c1, c2;
    ASSERT_TRUE(compute(shortcut, f, Environment::constant(1, 1, 1), planned, 0, &c1));
    ASSERT_TRUE(compute(full, f, Environment::constant(1, 1, 1), Settings{}, 0, &c2));
    EXPECT_TRUE(shortcut.indirect.empty());
    EXPECT_EQ(c1.samples, c2.samples) << "AO and direct still run";
    ASSERT_EQ(full.indirect.size(), 3 * f.pixels());
    for (float v : full.indirect)
        ASSERT_EQ(v, 0.0f);
    // The layer was asked for: it is written as the zero it is, not left out.
    EXPECT_EQ(plan.zero_effects, unsigned(kEffectIndirect));
    fill_planned_zeros(shortcut, f, plan, Settings{});
    EXPECT_EQ(shortcut.indirect, full.indirect);
    EXPECT_EQ(shortcut.ao, full.ao);
    EXPECT_EQ(shortcut.direct, full.direct);
    EXPECT_EQ(shortcut.beauty, full.beauty);
}

TEST(Plan, OnlyKnownZerosAreNotEstimated)
{
    // `--effects indirect` on a frame whose direct light is zero: nothing is estimated, and
    // the layers are exactly what the full path computes (beauty with and without the
    // renderer's direct light added).
    Frame f = corner_frame(0.0f);
    for (bool include_direct : {false, true}) {
        Settings s;
        s.effects = kEffectIndirect;
        s.beauty_include_direct = include_direct;
        Plan plan;
        ASSERT_TRUE(make_plan(plan, f, Environment::constant(1, 1, 1), s));
        EXPECT_EQ(plan.effects, 0u);
        EXPECT_EQ(plan.zero_effects, unsigned(kEffectIndirect));
        EXPECT_EQ(plan.estimated_samples, 0u);
        Result shortcut, full;
        fill_planned_zeros(shortcut, f, plan, s);
        ASSERT_TRUE(compute(full, f, Environment::constant(1, 1, 1), s));
        EXPECT_EQ(shortcut.width, full.width);
        EXPECT_EQ(shortcut.height, full.height);
        EXPECT_EQ(shortcut.indirect, full.indirect);
        EXPECT_EQ(shortcut.beauty, full.beauty) << "include_direct " << include_direct;
        EXPECT_TRUE(shortcut.ao.empty());
        EXPECT_TRUE(shortcut.direct.empty());
    }
}

TEST(Plan, BlackConstantEnvironmentSkipsDirect)
{
    Frame f = corner_frame(1.0f);
    Plan plan;
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(0, 0, 0), Settings{}));
    EXPECT_FALSE(plan.effects & kEffectDirect);
    EXPECT_EQ(plan.zero_effects, unsigned(kEffectDirect));
    // Only direct asked for: nothing to estimate, the layer is written as zeros.
    Settings only_direct;
    only_direct.effects = kEffectDirect;
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(0, 0, 0), only_direct));
    EXPECT_EQ(plan.effects, 0u);
    Result zeros;
    fill_planned_zeros(zeros, f, plan, only_direct);
    EXPECT_EQ(zeros.direct, std::vector<float>(3 * f.pixels(), 0.0f));
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(0, 0, 0), Settings{}));
    Settings planned;
    planned.effects = plan.effects;
    Result shortcut, full;
    ASSERT_TRUE(compute(shortcut, f, Environment::constant(0, 0, 0), planned));
    ASSERT_TRUE(compute(full, f, Environment::constant(0, 0, 0), Settings{}));
    for (float v : full.direct)
        ASSERT_EQ(v, 0.0f);
    fill_planned_zeros(shortcut, f, plan, Settings{});
    EXPECT_EQ(shortcut.direct, full.direct);
    EXPECT_EQ(shortcut.ao, full.ao);
    EXPECT_EQ(shortcut.indirect, full.indirect);
    EXPECT_EQ(shortcut.beauty, full.beauty);  // albedo × (0 + indirect) = albedo × indirect
}

// Only an environment black in every channel is known zero: one with any channel lit
// (each channel alone, and a map) runs the direct light, and compute_planned() gives the
// full path's bits.
TEST(Plan, AnyLitChannelRunsTheDirectLight)
{
    Frame f = corner_frame(1.0f);
    for (int c = 0; c < 3; ++c) {
        float rgb[3] = {0, 0, 0};
        rgb[c] = 0.7f;
        const Environment env = Environment::constant(rgb[0], rgb[1], rgb[2]);
        Plan plan;
        ASSERT_TRUE(make_plan(plan, f, env, Settings{}));
        EXPECT_TRUE(plan.effects & kEffectDirect) << "channel " << c;
        EXPECT_EQ(plan.zero_effects, 0u) << "channel " << c;
        Result planned, full;
        ASSERT_TRUE(compute_planned(planned, plan, f, env, Settings{}));
        ASSERT_TRUE(compute(full, f, env, Settings{}));
        EXPECT_EQ(planned.direct, full.direct) << "channel " << c;
        double lit = 0;
        for (size_t i = 0; i < f.pixels(); ++i)
            lit += planned.direct[3 * i + size_t(c)];
        EXPECT_GT(lit, 0) << "channel " << c;
    }
}

TEST(Plan, HorizonEstimatorsHaveNoBounce)
{
    Frame f = corner_frame(1.0f);
    Settings s;
    s.estimator = Settings::Estimator::GTAO;
    Plan plan;
    ASSERT_TRUE(make_plan(plan, f, Environment::constant(1, 1, 1), s));
    EXPECT_FALSE(plan.effects & kEffectIndirect);
    EXPECT_FALSE(plan_read_roles(s) & kReadDirect) << "so the direct light is not even read";
}

TEST(Plan, ReadRolesFollowTheEffects)
{
    Settings s;
    EXPECT_EQ(plan_read_roles(s), unsigned(kReadAll));
    s.effects = kEffectAO;
    EXPECT_EQ(plan_read_roles(s), 0u) << "--effects ao reads neither albedo nor direct light";
    s.multibounce = true;
    EXPECT_EQ(plan_read_roles(s), unsigned(kReadAlbedo));
    s.multibounce = false;
    s.effects = kEffectDirect;
    EXPECT_EQ(plan_read_roles(s), unsigned(kReadAlbedo)) << "the beauty";
    s.beauty_include_direct = true;
    EXPECT_EQ(plan_read_roles(s), unsigned(kReadAll));
    s.effects = kEffectIndirect;
    s.beauty_include_direct = false;
    EXPECT_EQ(plan_read_roles(s), unsigned(kReadAll));
}

// ---- open tiles (estimate/tile_skip.cpp) -------------------------------------------------

namespace {
// Runs compute() with the open-tile shortcut on and off; the results must be identical.
void expect_skip_equals_full(const Frame& f, const Environment& env, const Settings& s, Counters& on,
                             const std::string& what)
{
    Result a, b;
    Counters off;
    ASSERT_TRUE(compute(a, f, env, s, 0, &on)) << what;
    {
        ssdo_test::TileSkipOff guard;
        ASSERT_TRUE(compute(b, f, env, s, 0, &off)) << what;
    }
    EXPECT_EQ(off.tiles_skipped, 0u) << what;
    EXPECT_EQ(a.ao, b.ao) << what;
    EXPECT_EQ(a.direct, b.direct) << what;
    EXPECT_EQ(a.indirect, b.indirect) << what;
    EXPECT_EQ(a.beauty, b.beauty) << what;
    EXPECT_EQ(a.bent, b.bent) << what;
    // The counters show the skipped work: every skipped pixel would have taken spp samples.
    const std::uint64_t spp = std::uint64_t(s.samples_per_pixel());
    EXPECT_EQ(on.pixels_estimated + on.pixels_skipped, off.pixels_estimated) << what;
    EXPECT_EQ(on.samples + on.pixels_skipped * spp, off.samples) << what;
    if (on.tiles_skipped > 0)
        EXPECT_LT(on.depth_tests, off.depth_tests) << what;
    else
        EXPECT_EQ(on.depth_tests, off.depth_tests) << what;
}
}  // namespace

TEST(Plan, OpenTilesAreSkippedAndEqualTheFullPath)
{
    // A flat open floor under a sky: every sample of the floor is open. Tiles near the
    // horizon (far, grazing floor) may be sampled; the rest are skipped — and the result
    // is the same bits as sampling every tile.
    ssdo_test::Plane floor{{0, 1, 0}, -2.0};
    floor.radiance[0] = floor.radiance[1] = floor.radiance[2] = 1.0f;
    const Frame f = ssdo_test::analytic_frame(160, 120, 60, {floor});
    Counters c;
    expect_skip_equals_full(f, Environment::constant(0.5f, 0.7f, 0.9f), Settings{}, c, "floor, defaults");
    EXPECT_GT(c.tiles_skipped, 0u);
    EXPECT_GT(c.pixels_skipped, c.pixels_estimated) << "most of the floor needs no sampling";
    Settings ao;
    ao.effects = kEffectAO;
    expect_skip_equals_full(f, Environment::constant(1, 1, 1), ao, c, "floor, ao");
    EXPECT_GT(c.tiles_skipped, 0u);
}

TEST(Plan, OpenTileRuleHoldsAcrossPlanesRadiiAndBiases)
{
    // Planes at several tilts and distances, radii from small to a third of the camera
    // distance, biases from tight to loose, interleaving on and off: skipping never
    // changes a bit, and it happens somewhere.
    std::vector<std::pair<std::string, ssdo_test::Plane>> planes = {
        {"floor", {{0, 1, 0}, -2.0}},
        {"wall facing the camera", {{0, 0, 1}, -6.0}},
        {"tilted", {{0.3, 0.8, 0.52}, -3.0}},
        {"oblique", {{-0.6, 0.2, 0.775}, -4.0}},
    };
    std::uint64_t skipped = 0;
    for (auto& [name, pl] : planes) {
        double l = std::sqrt(pl.n[0] * pl.n[0] + pl.n[1] * pl.n[1] + pl.n[2] * pl.n[2]);
        for (double& v : pl.n)
            v /= l;
        pl.radiance[0] = pl.radiance[1] = pl.radiance[2] = 0.5f;
        const Frame f = ssdo_test::analytic_frame(96, 72, 55, {pl});
        for (float radius : {0.1f, 0.5f, 1.5f, 1.95f, 2.5f})
            for (float bias : {0.002f, 0.02f, 0.2f})
                for (int interleave : {1, 2}) {
                    Settings s;
                    s.radius = radius, s.bias = bias, s.interleave = interleave, s.samples = 32;
                    Counters c;
                    expect_skip_equals_full(f, Environment::constant(1, 0.5f, 0.25f), s, c,
                                            name + " r=" + std::to_string(radius) + " bias=" + std::to_string(bias) +
                                                " M=" + std::to_string(interleave));
                    skipped += c.tiles_skipped;
                }
    }
    EXPECT_GT(skipped, 0u);
}

TEST(Plan, TilesNearOccludersAreSampled)
{
    // A corner and a sphere on a floor: the tiles whose samples can reach the wall or the
    // sphere are sampled (there is occlusion to find), open floor far from them is not.
    ssdo_test::Plane floor{{0, 1, 0}, -2.0};
    ssdo_test::Plane wall{{0, 0, 1}, -14.0};
    floor.radiance[0] = floor.radiance[1] = floor.radiance[2] = 1.0f;
    ssdo_test::Sphere ball{{0.5, -1.4, -5.0}, 0.6};
    ball.radiance[0] = 2.0f;
    const Frame f = ssdo_test::analytic_frame(192, 144, 60, {floor, wall}, {ball});
    Settings s;
    s.radius = 0.5f;
    Counters c;
    expect_skip_equals_full(f, Environment::constant(1, 1, 1), s, c, "floor, wall and sphere");
    EXPECT_GT(c.tiles_skipped, 0u);
    // Every skipped pixel is open (AO exactly 1 before the blur is what sampling found
    // there, which expect_skip_equals_full compared); and occlusion exists in the frame.
    Result r;
    ASSERT_TRUE(compute(r, f, Environment::constant(1, 1, 1), s));
    float min_ao = 1;
    for (size_t i = 0; i < f.pixels(); ++i)
        if (f.valid[i])
            min_ao = std::min(min_ao, r.ao[i]);
    EXPECT_LT(min_ao, 0.9f) << "the sphere's contact must stay occluded";
}

TEST(Plan, OpenTilesUnderAMapOrWithBentNormalsSkipOnlyTheDepthTests)
{
    // Under an environment map a skipped tile's direct light is the map's cosine-weighted
    // mean about each normal (nothing is occluded), and bent normals need every
    // direction: the tile takes those (as open) but makes no depth test, and the result is
    // the same bits as sampling it. Checked on the open floor and on a scene
    // with occluders (a corner and a sphere), where only some tiles are skipped.
    Environment map;
    std::vector<float> px(8 * 4 * 3);
    for (size_t i = 0; i < px.size(); ++i)
        px[i] = 0.1f + 0.05f * float(i % 7);
    ASSERT_TRUE(Environment::from_pixels(8, 4, px, Environment::Up::Y, 0, map));
    ssdo_test::Plane floor{{0, 1, 0}, -2.0};
    ssdo_test::Plane wall{{0, 0, 1}, -14.0};
    floor.radiance[0] = floor.radiance[1] = floor.radiance[2] = 1.0f;
    ssdo_test::Sphere ball{{0.5, -1.4, -5.0}, 0.6};
    ball.radiance[1] = 2.0f;
    const Frame open = ssdo_test::analytic_frame(128, 96, 60, {floor});
    const Frame busy = ssdo_test::analytic_frame(192, 144, 60, {floor, wall}, {ball});
    for (const Frame* f : {&open, &busy}) {
        const std::string where = f == &open ? "open floor" : "floor, wall and sphere";
        Settings s;
        s.radius = 0.5f;
        Counters c;
        expect_skip_equals_full(*f, map, s, c, where + ", environment map");
        EXPECT_GT(c.tiles_skipped, 0u) << where;
        Counters full;
        {
            ssdo_test::TileSkipOff guard;
            Result r;
            ASSERT_TRUE(compute(r, *f, map, s, 0, &full));
        }
        EXPECT_EQ(c.env_lookups, full.env_lookups)
            << where << ": a skipped pixel makes the look-up a sampled open pixel makes";
        Settings bent = s;
        bent.bent_normals = true;
        expect_skip_equals_full(*f, Environment::constant(1, 1, 1), bent, c, where + ", bent normals");
        EXPECT_GT(c.tiles_skipped, 0u) << where;
        bent.effects = kEffectAO;
        expect_skip_equals_full(*f, map, bent, c, where + ", bent normals, ao only");
        EXPECT_GT(c.tiles_skipped, 0u) << where;
    }
}

TEST(Plan, NoTileSkippingWhereTheShortcutWouldNotBeExact)
{
    ssdo_test::Plane floor{{0, 1, 0}, -2.0};
    const Frame f = ssdo_test::analytic_frame(128, 96, 60, {floor});
    Counters c;
    // No bias, no margin for rounding.
    Settings nobias;
    nobias.bias = 0;
    expect_skip_equals_full(f, Environment::constant(1, 1, 1), nobias, c, "zero bias");
    EXPECT_EQ(c.tiles_skipped, 0u);
    // The camera less than the radius above the plane: the rule needs every sample point
    // below the camera (condition (A) of tile_skip.cpp), so it is not taken.
    Settings big;
    big.radius = 2.5f;
    expect_skip_equals_full(f, Environment::constant(1, 1, 1), big, c, "radius beyond the camera height");
    EXPECT_EQ(c.tiles_skipped, 0u);
}

TEST(Plan, ComputePlannedEqualsTheFullPath)
{
    // The plugins' one call: the same layers and bits as compute() with every requested
    // effect, for a lit frame (all effects run) and a dark one (the bounce is a known zero).
    for (float radiance : {1.0f, 0.0f}) {
        Frame f = corner_frame(radiance);
        Result planned, full;
        Plan plan;
        Counters c;
        ASSERT_TRUE(compute_planned(planned, plan, f, Environment::constant(1, 1, 1), Settings{}, 0, &c));
        ASSERT_TRUE(compute(full, f, Environment::constant(1, 1, 1), Settings{}));
        EXPECT_EQ(plan.zero_effects, radiance > 0 ? 0u : unsigned(kEffectIndirect));
        EXPECT_EQ(c.pixels_total, f.pixels());
        EXPECT_EQ(planned.ao, full.ao);
        EXPECT_EQ(planned.direct, full.direct);
        EXPECT_EQ(planned.indirect, full.indirect);
        EXPECT_EQ(planned.beauty, full.beauty);
    }
}
