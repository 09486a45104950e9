// SPDX-License-Identifier: Apache-2.0
#include "core/parallel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

namespace ssdo {
namespace {

// The chunks parallel_for hands out, sorted by their start.
std::vector<std::pair<int, int>> chunks_of(int n, int grain, int nthreads)
{
    std::vector<std::pair<int, int>> got;
    std::mutex m;
    parallel_for(n, grain, nthreads, [&](int b, int e) {
        std::lock_guard<std::mutex> lock(m);
        got.emplace_back(b, e);
    });
    std::sort(got.begin(), got.end());
    return got;
}

TEST(Parallel, ChunksAreTheGrainAndCoverTheRangeOnce)
{
    for (int nthreads : {1, 2, 5}) {
        const auto c = chunks_of(1080, 8, nthreads);
        ASSERT_EQ(c.size(), 135u) << nthreads;
        for (size_t k = 0; k < c.size(); ++k) {
            EXPECT_EQ(c[k].first, int(8 * k));
            EXPECT_EQ(c[k].second, int(8 * k + 8));
        }
    }
    const auto c = chunks_of(10, 4, 2);  // the last chunk is the rest
    ASSERT_EQ(c.size(), 3u);
    EXPECT_EQ(c[2], std::make_pair(8, 10));
    EXPECT_EQ(chunks_of(3, 0, 2).size(), 3u);  // a grain below 1 is 1
    EXPECT_TRUE(chunks_of(0, 4, 2).empty());
}

// The row loops of a 1080p frame must give a machine of many cores work for every core:
// with a fixed 256-item chunk, 1080 rows were five chunks (at most five threads busy, and
// a table of 108 rows one: serial).
TEST(Parallel, RowGrainGivesManyChunksAFrame)
{
    EXPECT_EQ(row_grain(1920), 8);
    EXPECT_GE(chunks_of(1080, row_grain(1920), 2).size(), 100u);
    EXPECT_EQ(row_grain(100000), 1);
    EXPECT_EQ(row_grain(0), 16384);
    EXPECT_EQ(row_grain(1), 16384);
}

TEST(Parallel, AnExceptionReachesTheCaller)
{
    EXPECT_THROW(parallel_for(100, 1, 2,
                              [](int b, int) {
                                  if (b == 37)
                                      throw std::runtime_error("row 37");
                              }),
                 std::runtime_error);
}

}  // namespace
}  // namespace ssdo
