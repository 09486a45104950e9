// SPDX-License-Identifier: Apache-2.0
#pragma once
// Internal: the two horizon-based alternatives to the SSDO point-sample estimator,
// selected by Settings::estimator (compute() routes here when it is not SSDO).
//
// - GTAO: Jimenez, Wu, Pesce, Jarabo, "Practical Real-Time Strategies for Accurate
//   Indirect Occlusion" (SIGGRAPH 2016 course, tech. report ATVI-TR-16-01).
// - Bitmask: Therrien, Levesque, Gilet, "Screen Space Indirect Lighting with Visibility
//   Bitmask" (The Visual Computer 2023, arXiv:2301.11376).
//
// Both integrate the same quantity as SSAO.Y (cosine-weighted visibility within r_max,
// design.md) over `slices` great half-circles around the view vector, searched in screen
// space. How the Settings fields map onto them:
//   samples      slice directions per M×M interleaving block (each slice is searched on
//                both sides of the pixel); a pixel takes max(1, samples / M²) of them
//   interleave   M: the block's pixels take interleaved slice angles (the block covers
//                samples evenly spread angles), merged back by the blur
//   line_steps   horizon-search steps per side of a slice, jittered and evenly spread
//                from 1 pixel to the projected radius of r
//   blur, blur_radius, blur_depth_tolerance   the same geometry-aware blur as SSDO
//   bias         a sample counts only if it lies more than bias·r above the tangent plane
//   thickness    how deep the solid behind each visible surface is, the thickness model
//                compute()'s test uses (estimate/thickness.h; auto by default, at most
//                range_check·r): the bitmask's thickness, and GTAO's height field made
//                finite (thickness 1e30 with range_check 1e6 is the paper's pure height
//                field)
//   radius       r_max: only the part of a sample's column (its surface point and the
//                thickness behind it) within r of the pixel's point occludes
//   multibounce, bent_normals, beauty_include_direct, seed, effects: as SSDO
// SSDO_indirect is not produced (the layer is left empty); SSDO_direct is AO × the
// environment (exact for a constant one; for a map, AO × the map pre-filtered over a
// cosine lobe's solid angle, π sr, around the bent normal).
//
// Conventions of compute.h: camera-space Frame buffers, background pixels AO = 1 and
// never estimated or occluding, outputs finite and in range, bit-identical for any
// nthreads (fixed 32-pixel tiles), patterns seeded by display pixel coordinates + seed.

#include <ssdo/compute.h>

namespace ssdo {

/// Estimates SSAO (+ SSDO_direct = AO × environment, SSDO_beauty, SSDO_bent) with the
/// estimator `settings.estimator` (GTAO or Bitmask) into `dst`. Fails for
/// Estimator::SSDO (that one is compute()'s own). Counters: `samples` = slices,
/// `depth_tests` = position look-ups of the horizon search.
Status compute_horizon(Result& dst, const Frame& frame, const Environment& env, const Settings& settings,
                       int nthreads = 0, Counters* counters = nullptr);

}  // namespace ssdo
