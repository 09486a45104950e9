// SPDX-License-Identifier: Apache-2.0
// Determinism: the same input gives the same bits with 1, 2 and all threads, with odd
// thread counts on odd image sizes, and across two independent read → compute runs.
#include "hard_util.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>

namespace {

ssdo::Settings all_layers()
{
    ssdo::Settings s;
    s.bent_normals = true;
    return s;
}

TEST(HardDeterminism, BitwiseAcrossThreadCounts)
{
    ssdo_test::TempDir dir;
    hard::SceneParams sp;
    sp.W = 100, sp.H = 75;  // 4 × 3 tiles of 32
    ASSERT_EQ(hard::write_exr(dir.file("a.exr"), hard::render(sp)), "");
    for (int e = 0; e < 2; ++e) {
        const ssdo::Environment& env = e ? hard::map_env() : hard::constant_env();
        hard::Run r1 = hard::run_file(dir.file("a.exr"), env, all_layers(), {}, 1);
        hard::Run r2 = hard::run_file(dir.file("a.exr"), env, all_layers(), {}, 2);
        hard::Run r0 = hard::run_file(dir.file("a.exr"), env, all_layers(), {}, 0);
        hard::expect_sane(r1, "1 thread");
        ASSERT_TRUE(r2.status && r0.status);
        EXPECT_TRUE(hard::bitwise_equal(r1.result, r2.result)) << "1 vs 2 threads";
        EXPECT_TRUE(hard::bitwise_equal(r1.result, r0.result)) << "1 vs all threads";
        EXPECT_FALSE(r1.result.bent.empty());
        EXPECT_FALSE(r1.result.indirect.empty());
    }
}

TEST(HardDeterminism, BitwiseWithOddThreadCountsOnOddSizes)
{
    ssdo_test::TempDir dir;
    hard::SceneParams sp;
    sp.W = 67, sp.H = 45;
    sp.x0 = -3, sp.y0 = 1, sp.w = 71, sp.h = 43;
    ASSERT_EQ(hard::write_exr(dir.file("a.exr"), hard::render(sp)), "");
    hard::Run ref = hard::run_file(dir.file("a.exr"), hard::map_env(), all_layers(), {}, 1);
    ASSERT_TRUE(ref.status) << ref.status.message();
    for (int t : {3, 5, 7, 64}) {
        hard::Run r = hard::run_file(dir.file("a.exr"), hard::map_env(), all_layers(), {}, t);
        ASSERT_TRUE(r.status);
        EXPECT_TRUE(hard::bitwise_equal(ref.result, r.result)) << t << " threads";
    }
}

TEST(HardDeterminism, BitwiseAcrossTwoRuns)
{
    ssdo_test::TempDir dir;
    ASSERT_EQ(hard::write_exr(dir.file("a.exr"), hard::render({})), "");
    hard::Run a = hard::run_file(dir.file("a.exr"), hard::map_env(), all_layers());
    hard::Run b = hard::run_file(dir.file("a.exr"), hard::map_env(), all_layers());
    ASSERT_TRUE(a.status && b.status);
    EXPECT_TRUE(hard::bitwise_equal(a.result, b.result));
    // And the same frame computed twice in one process, concurrently.
    ssdo::Result c, d;
    std::thread t1([&] { ssdo::compute(c, a.frame, hard::map_env(), all_layers(), 2); });
    std::thread t2([&] { ssdo::compute(d, a.frame, hard::map_env(), all_layers(), 2); });
    t1.join(), t2.join();
    EXPECT_TRUE(hard::bitwise_equal(a.result, c));
    EXPECT_TRUE(hard::bitwise_equal(a.result, d));
}

// Hard inputs keep the property: NaN-riddled AOVs give the same bits on any thread count.
TEST(HardDeterminism, BitwiseWithNonFiniteInputs)
{
    ssdo_test::TempDir dir;
    hard::Aovs a = hard::render({});
    for (size_t i = 0; i < a.pixels(); i += 5) {
        a.P[3 * i + i % 3] = NAN;
        a.direct[3 * i] = INFINITY;
        a.albedo[3 * i + 1] = -0.0f;
    }
    ASSERT_EQ(hard::write_exr(dir.file("a.exr"), a), "");
    hard::Run r1 = hard::run_file(dir.file("a.exr"), hard::map_env(), all_layers(), {}, 1);
    hard::Run r0 = hard::run_file(dir.file("a.exr"), hard::map_env(), all_layers(), {}, 0);
    hard::expect_sane(r1, "nonfinite, 1 thread");
    ASSERT_TRUE(r0.status);
    EXPECT_TRUE(hard::bitwise_equal(r1.result, r0.result));
}

}  // namespace
