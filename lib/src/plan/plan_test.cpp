// SPDX-License-Identifier: Apache-2.0
#include <ssdo/compute.h>
#include <ssdo/plan.h>

#include "analytic_scene.h"

#include <gtest/gtest.h>

using namespace ssdo;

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
    // Same answer within float tolerance: the map path sums N look-ups of 0.5 and divides
    // by N, the shortcut multiplies the open fraction by 0.5 — equal up to rounding.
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
    EXPECT_EQ(c.pixels_estimated, plan.pixels_foreground) << "the counters show the sky was skipped";
    EXPECT_EQ(c.samples, plan.estimated_samples);
    EXPECT_EQ(c.depth_tests <= plan.estimated_depth_tests, true);
}
