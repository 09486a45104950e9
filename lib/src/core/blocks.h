// SPDX-License-Identifier: Apache-2.0
#pragma once
// Passes over [0, n) in fixed blocks, for the readers (aov/, exr/): each item belongs to
// one block whatever the thread count, so what a pass writes per item does not depend on
// it; passes that sum or count collect per-block results and combine them in block order
// (block_results).

#include "core/parallel.h"

#include <algorithm>
#include <cstddef>
#include <functional>
#include <vector>

namespace ssdo::detail {

constexpr std::size_t kBlock = std::size_t(1) << 14;  // items per block of the passes

/// fn(begin, end) over [0, n) in blocks of `block` items, the blocks spread over up to
/// `nthreads` threads (0 = all cores).
inline void for_blocks(std::size_t n, int nthreads, const std::function<void(std::size_t, std::size_t)>& fn,
                       std::size_t block = kBlock)
{
    if (n == 0)
        return;
    block = std::max(block, n / (std::size_t(1) << 24) + 1);  // the block count fits an int
    const std::size_t nb = (n + block - 1) / block;
    if (nb == 1)
        return fn(0, n);
    parallel_for_tiles(int(nb), 1, 1, nthreads, [&](const Tile& t) {
        fn(std::size_t(t.x0) * block, std::min(n, std::size_t(t.x1) * block));
    });
}

/// One T per block of `block` items, in block order: fn(begin, end, T&) fills it.
template <class T, class F>
std::vector<T> block_results(std::size_t n, std::size_t block, int nthreads, F fn)
{
    const std::size_t nb = n ? (n + block - 1) / block : 0;
    std::vector<T> out(nb);
    for_blocks(
        nb, nthreads,
        [&](std::size_t b0, std::size_t b1) {
            for (std::size_t b = b0; b < b1; ++b)
                fn(b * block, std::min(n, (b + 1) * block), out[b]);
        },
        1);
    return out;
}

}  // namespace ssdo::detail
