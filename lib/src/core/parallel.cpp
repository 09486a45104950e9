// SPDX-License-Identifier: Apache-2.0
#include "core/parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace ssdo {

int resolve_threads(int nthreads)
{
    if (nthreads > 0)
        return nthreads;
    unsigned hw = std::thread::hardware_concurrency();
    return hw ? int(hw) : 1;
}

namespace {

// Runs job(k) for k in [0, count) on up to nthreads threads (the caller is one of them).
void run_jobs(int count, int nthreads, const std::function<void(int)>& job)
{
    if (count <= 0)
        return;
    int threads = std::min(resolve_threads(nthreads), count);
    std::atomic<int> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    auto worker = [&]() {
        for (;;) {
            int k = next.fetch_add(1);
            if (k >= count)
                return;
            try {
                job(k);
            } catch (...) {
                std::lock_guard<std::mutex> lock(error_mutex);
                if (!error)
                    error = std::current_exception();
                next.store(count);  // stop handing out work
            }
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(size_t(threads - 1));
    for (int t = 1; t < threads; ++t)
        pool.emplace_back(worker);
    worker();
    for (auto& th : pool)
        th.join();
    if (error)
        std::rethrow_exception(error);
}

}  // namespace

void parallel_for_tiles(int width, int height, int tile_size, int nthreads,
                        const std::function<void(const Tile&)>& fn)
{
    if (width <= 0 || height <= 0)
        return;
    tile_size = std::max(1, tile_size);
    int tx = (width + tile_size - 1) / tile_size;
    int ty = (height + tile_size - 1) / tile_size;
    // Tile k of the order parallel.h states: blocks of bw tile columns, left to right;
    // in a block, its tile rows top to bottom, each left to right. Every block but the
    // last is bw wide. At most tx: then bw · ty ≤ tx · ty, which is an int (a narrow image
    // of many 1-pixel tiles would overflow 512 · ty).
    const int bw = std::min(tx, std::max(1, kTileBlockPixels / tile_size));
    run_jobs(tx * ty, nthreads, [&](int k) {
        const int block = k / (bw * ty), r = k % (bw * ty);
        const int w = std::min(bw, tx - block * bw);  // this block's width in tiles
        const int i = block * bw + r % w, j = r / w;
        Tile t{i * tile_size, j * tile_size, std::min(width, (i + 1) * tile_size),
               std::min(height, (j + 1) * tile_size)};
        fn(t);
    });
}

void parallel_for(int n, int grain, int nthreads, const std::function<void(int, int)>& fn)
{
    if (n <= 0)
        return;
    const int chunk = std::max(1, grain);
    const int chunks = n / chunk + (n % chunk != 0);
    run_jobs(chunks, nthreads, [&](int k) { fn(k * chunk, k + 1 < chunks ? (k + 1) * chunk : n); });
}

int row_grain(int width) { return std::max(1, 16384 / std::max(1, width)); }

}  // namespace ssdo
