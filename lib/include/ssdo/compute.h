// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file compute.h
/// The estimators.
///
/// Calling convention (as OpenImageIO's ImageBufAlgo, stated once here for every
/// operation of libssdo): the destination comes first, then the sources, then the
/// settings, then `nthreads` (0 = all cores, 1 = the calling thread only). Every call
/// returns a Status; on failure `dst` is left in a valid but unspecified state. Results
/// are bit-identical for any `nthreads`: work is split into fixed tiles whose results
/// do not depend on the order they run in.

#include <ssdo/env.h>
#include <ssdo/frame.h>
#include <ssdo/settings.h>
#include <ssdo/status.h>

#include <cstdint>

namespace ssdo {

/// Work done by one compute() call (for the plan report and tests).
struct Counters {
    std::uint64_t pixels_total = 0;      ///< pixels in the data window
    std::uint64_t pixels_estimated = 0;  ///< foreground pixels that were estimated
    std::uint64_t samples = 0;           ///< hemisphere samples taken
    std::uint64_t depth_tests = 0;       ///< depth-buffer look-ups (samples × line steps)
    std::uint64_t env_lookups = 0;       ///< environment look-ups
    std::uint64_t rays = 0;              ///< visibility rays cast against Occluders (peel.h)
    /// 32×32 tiles whose foreground was shown open without sampling (no occluder can lie
    /// within r_max of any pixel: the rule is in estimate/tile_skip.cpp), and their
    /// foreground pixels. Those pixels are not in `pixels_estimated` and took no samples;
    /// their result equals what sampling gives.
    std::uint64_t tiles_skipped = 0;
    std::uint64_t pixels_skipped = 0;
};

class Occluders;  // peel.h

/// Estimates SSAO / SSDO_direct / SSDO_indirect (as enabled in `settings.effects`)
/// for every pixel of `frame` into `dst`. Effects whose inputs are missing are
/// skipped (SSDO_indirect needs `direct`; SSDO_beauty needs `albedo`).
Status compute(Result& dst, const Frame& frame, const Environment& env, const Settings& settings,
               int nthreads = 0, Counters* counters = nullptr);

/// As above, with the depth-peel correction (peel.h): each sample's visibility is a ray
/// cast from the pixel's point along ω up to settings.radius against `occluders`
/// (built for this frame: same data window and camera) instead of the depth-buffer line
/// test; line_steps and range_check then do not apply (the occluders' thickness model
/// does), and a bounce sender is the hit point where the first layer shows it, nothing
/// where it is hidden. Fails when `occluders` is empty or was built for another frame,
/// and when settings.estimator is not SSDO: the rays replace the SSDO estimator's
/// per-sample depth test, and the horizon-based GTAO / visibility bitmask have none to
/// replace (they are never silently swapped for SSDO).
Status compute(Result& dst, const Frame& frame, const Environment& env, const Settings& settings,
               const Occluders& occluders, int nthreads = 0, Counters* counters = nullptr);

/// The multibounce AO fit of Jimenez et al. 2016, eq. 10:
/// f(x) = max(x, ((x·a + b)·x + c)·x), a = 2.0404ρ − 0.3324, b = −4.7951ρ + 0.6417,
/// c = 2.7552ρ + 0.6903, for visibility x and albedo ρ.
float multibounce_ao(float visibility, float albedo);

}  // namespace ssdo
