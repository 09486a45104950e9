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

/// The width of parallel_for_tiles' column blocks, in pixels.
constexpr int kTileBlockPixels = 512;

/// Calls fn(tile) for every tile of a width × height image, on up to nthreads threads.
///
/// Tiles are handed out in column blocks kTileBlockPixels wide (the last block is what
/// is left): the blocks left to right, and in each its tile rows top to bottom. A frame-
/// wide row order would sweep the whole width before coming back below: the estimate's
/// depth tests read texels up to a radius of a few hundred pixels around a tile, and a
/// frame-wide band of them (1080p: ~16 MiB) is out of a few-MiB L3 by the time the next
/// row needs it, where a block's band (~7 MiB) mostly is not. Measured on the estimate
/// against frame-wide rows, 2 cores, 8 MiB L3, AO at 1080p (ssdo_bench, medians): −2 %
/// on cornell, −7 % on spheres, −10 % on pillars; −10 % on cornell at 4K. The order
/// changes no bit: each tile writes its own pixels.
void parallel_for_tiles(int width, int height, int tile_size, int nthreads,
                        const std::function<void(const Tile&)>& fn);

/// Calls fn(begin, end) over [0, n) in contiguous chunks of `grain` items (the last may
/// be shorter; grain < 1 is 1), on up to nthreads threads. The caller chooses the grain
/// by the cost of an item: a chunk should be worth a thread's hand-off (~a microsecond)
/// many times over, and a frame should give many chunks per thread, so that a machine
/// of many cores has work for every one of them (rows: row_grain).
void parallel_for(int n, int grain, int nthreads, const std::function<void(int begin, int end)>& fn);

/// The grain for a loop over the rows of an image `width` pixels wide that does a few
/// operations a pixel: rows of about 16 K pixels a chunk (8 at 1920 wide, 135 chunks a
/// 1080p frame), at least 1.
int row_grain(int width);

}  // namespace ssdo
