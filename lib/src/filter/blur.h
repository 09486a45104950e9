// SPDX-License-Identifier: Apache-2.0
#pragma once
// The filter stage: a geometry-aware (depth + normal) box blur that merges the M×M
// interleaved sample sets back together without bleeding across silhouettes
// (Ritschel et al. 2009, sec. 4; Segovia et al. 2006 for interleaved sampling).

#include <ssdo/frame.h>

#include <initializer_list>
#include <vector>

namespace ssdo {

/// Blurs `channels`-wide interleaved `buf` over the valid pixels of `frame` with a
/// (2·radius+1)² window. A neighbour contributes only if it is valid, its camera depth
/// is within `depth_tolerance` × the centre's, and its normal is within ~25° of the
/// centre's. Invalid pixels are left as they are. Bit-identical for any nthreads.
void geometry_blur(std::vector<float>& buf, int channels, const Frame& frame, int radius, float depth_tolerance,
                   int nthreads);

/// One buffer of a fused blur: `channels` interleaved floats a pixel (empty: skipped).
struct BlurLayer {
    std::vector<float>* buf;
    int channels;
};

/// geometry_blur() of several buffers over the same frame at once: the neighbour weights
/// are found once per pixel for all of them. Each buffer gets exactly the bits a
/// geometry_blur() of it alone gives.
void geometry_blur(std::initializer_list<BlurLayer> layers, const Frame& frame, int radius, float depth_tolerance,
                   int nthreads);

}  // namespace ssdo
