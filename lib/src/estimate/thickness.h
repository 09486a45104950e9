// SPDX-License-Identifier: Apache-2.0
#pragma once
// The depth buffer's thickness model, shared by every estimator (SSDO's point tests,
// GTAO, the visibility bitmask): how far the solid behind each visible surface point
// reaches along the view ray. A depth-buffer surface occludes a test point only where
// the point lies behind it by more than the bias and less than the bias plus this
// thickness. Derivation, constants and failure modes: docs/thickness.md.
#include <ssdo/frame.h>

#include <cstddef>
#include <limits>
#include <vector>

namespace ssdo {
namespace detail {

/// A jump of the depth between neighbouring pixels by more than this fraction of the
/// nearer depth is an edge: the nearer side is a silhouette (the surface ends there),
/// the farther side is hidden (its surface goes on behind the nearer one).
constexpr float kThicknessEdgeJump = 0.025f;

/// The trusted foreground 4-neighbour of untrusted pixel i nearest the camera (the
/// occluder side of the silhouette an untrusted pixel usually straddles), or size_t(-1)
/// where i is plain background or has none. Where a test lands on an untrusted pixel,
/// every estimator tests against this pixel's surface (docs/camera_fit.md).
inline std::size_t untrusted_stand_in(const Frame& f, std::size_t i)
{
    if (f.untrusted.empty() || !f.untrusted[i])
        return std::size_t(-1);
    const std::size_t W = std::size_t(f.width), x = i % W, y = i / W;
    std::size_t best = std::size_t(-1);
    float best_z = -std::numeric_limits<float>::infinity();
    auto consider = [&](std::size_t k) {
        if (f.valid[k] && f.position[3 * k + 2] > best_z)  // camera z: larger is nearer
            best = k, best_z = f.position[3 * k + 2];
    };
    if (x > 0)
        consider(i - 1);
    if (x + 1 < W)
        consider(i + 1);
    if (y > 0)
        consider(i - W);
    if (y + 1 < std::size_t(f.height))
        consider(i + W);
    return best;
}

/// Per-pixel thickness in camera depth units (background pixels: 0), written to dst over
/// the frame's data window.
/// - constant > 0: every surface is `constant` thick (`--thickness W`).
/// - constant == 0 (auto): a surface is taken to be as thick as it is wide. Along each
///   row and column the surface a pixel belongs to is followed to its ends; where both
///   ends are silhouettes (the neighbour beyond is farther, or background) it is a thin
///   thing — a pole, a slat, a leg — and its width is the 3D distance between its ends
///   plus a pixel's footprint. The thickness is the smaller of the row's and the
///   column's width. A surface that leaves the frame or goes behind something nearer
///   has no known end in that direction: as wide as the cap. A flat face that ends at
///   a silhouette is taken to end there as a box does: at most as deep as its view ray
///   runs before it leaves through the face perpendicular to it at that edge.
/// The result is at most `cap` (Settings::range_check · radius) and at least one pixel's
/// footprint. An end farther than `cap` from the pixel (in 3D) counts as unknown, so a
/// pixel's thickness depends only on the pixels within `cap` of it along its row and
/// column: a crop gets the full frame's values wherever that reach lies inside it.
/// Deterministic on any thread count (each row and column is its own job).
/// With `hidden`, also the camera depth of the surface taken to go on behind each pixel
/// (+inf where none): the surface beyond a silhouette of the pixel's row or column run
/// (within `cap`), continued as its tangent plane; the nearest of them.
void infer_thickness(std::vector<float>& dst, std::vector<float>* hidden, const Frame& frame, float constant, float cap,
                     int nthreads);

}  // namespace detail
}  // namespace ssdo
