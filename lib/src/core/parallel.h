// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one parallel helper of libssdo: a parallel-for over fixed tiles.
//
// Tiles are fixed by the image size alone, never by the thread count, and each tile
// writes only its own pixels, so results are bit-identical for any nthreads. Workers
// take tiles from an atomic counter (dynamic balance, no ordering dependence).
// Exceptions thrown in a worker are captured and rethrown on the calling thread, where
// the public boundary turns them into a Status.

#include <functional>

namespace ssdo {

struct Tile {
    int x0, y0, x1, y1;  // [x0, x1) × [y0, y1)
};

/// Resolves nthreads (0 = hardware concurrency) to a count ≥ 1.
int resolve_threads(int nthreads);

/// Calls fn(tile) for every tile of a width × height image, on up to nthreads threads.
void parallel_for_tiles(int width, int height, int tile_size, int nthreads,
                        const std::function<void(const Tile&)>& fn);

/// Calls fn(i) for i in [0, n) in contiguous chunks, on up to nthreads threads.
void parallel_for(int n, int nthreads, const std::function<void(int begin, int end)>& fn);

}  // namespace ssdo
