// SPDX-License-Identifier: Apache-2.0
#include "core/parallel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <tuple>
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

// Every pixel of the image in exactly one tile, each tile the grid's cell it names.
void expect_tiles_cover_once(int W, int H, int tile, int nthreads)
{
    std::vector<int> hits(size_t(W) * size_t(H), 0);
    std::mutex m;
    parallel_for_tiles(W, H, tile, nthreads, [&](const Tile& t) {
        std::lock_guard<std::mutex> lock(m);
        EXPECT_EQ(t.x0 % tile, 0);
        EXPECT_EQ(t.y0 % tile, 0);
        EXPECT_EQ(t.x1, std::min(W, t.x0 + tile));
        EXPECT_EQ(t.y1, std::min(H, t.y0 + tile));
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x)
                ++hits[size_t(y) * size_t(W) + size_t(x)];
    });
    EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), std::ptrdiff_t(hits.size()))
        << W << "x" << H << " tile " << tile << " threads " << nthreads;
}

TEST(Parallel, TilesCoverTheImageOnce)
{
    // One block, several (the last narrower, or a single column), one tile, 1-pixel tiles.
    for (int nthreads : {1, 3})
        for (auto [W, H, tile] : {std::tuple{100, 70, 32}, std::tuple{1920, 1080, 32}, std::tuple{1100, 33, 32},
                                  std::tuple{1, 1, 32}, std::tuple{7, 5, 1}, std::tuple{1300, 2, 1}})
            expect_tiles_cover_once(W, H, tile, nthreads);
}

TEST(Parallel, TilesGoDownAColumnBlockBeforeTheNext)
{
    // One thread calls in hand-out order. 1100 wide in 32-pixel tiles: 35 tile columns,
    // blocks of 16, 16 and 3; 3 tile rows.
    std::vector<std::pair<int, int>> order;  // (tile column, tile row)
    parallel_for_tiles(1100, 70, 32, 1, [&](const Tile& t) { order.emplace_back(t.x0 / 32, t.y0 / 32); });
    ASSERT_EQ(order.size(), size_t(35 * 3));
    std::vector<std::pair<int, int>> want;
    for (auto [c0, c1] : {std::pair{0, 16}, std::pair{16, 32}, std::pair{32, 35}})
        for (int j = 0; j < 3; ++j)
            for (int i = c0; i < c1; ++i)
                want.emplace_back(i, j);
    EXPECT_EQ(order, want);
    static_assert(kTileBlockPixels == 16 * 32, "the blocks above are 16 tiles of 32 pixels");
}

TEST(Parallel, ManyRowsOfOnePixelTilesDoNotOverflow)
{
    // One column of 1-pixel tiles, 5 M rows: a block of 512 tile columns would make
    // 512 · 5 M tiles a block, past an int. Every row once, in order on one thread. (The
    // overflow happens to give the right tiles on this compiler; the sanitizer build,
    // scripts/sanitize.sh, stops on it.)
    const int H = 5000000;
    int next = 0;
    bool in_order = true;
    parallel_for_tiles(1, H, 1, 1, [&](const Tile& t) {
        in_order = in_order && t.y0 == next && t.x0 == 0 && t.x1 == 1 && t.y1 == t.y0 + 1;
        ++next;
    });
    EXPECT_TRUE(in_order);
    EXPECT_EQ(next, H);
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
