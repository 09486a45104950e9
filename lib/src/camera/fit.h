// SPDX-License-Identifier: Apache-2.0
#pragma once
// Cameras from EXR metadata and cameras fitted to world-space position AOVs (internal to io).

#include <ssdo/camera.h>
#include <ssdo/status.h>

#include <cmath>
#include <string>
#include <vector>

namespace ssdo {
namespace io {

/// A world point and the display-window pixel coordinates it is seen at.
struct Correspondence {
    double X[3];
    double u, v;
};

/// Builds `cam` from the OpenEXR `worldToCamera` and `worldToNDC` attributes (Imath
/// matrices, row vectors, m[4*r + c]). The projection is solved from
/// camToNDC = inverse(worldToCamera) · worldToNDC and must be a pinhole (w ∝ z, no skew,
/// centre of projection at the camera origin) or an orthographic projection; NDC (0,0) is
/// the top-left, (1,1) the bottom-right corner of the `display_w` × `display_h` window.
/// `samples` (optional) are world points known to be visible, used to tell in front of the
/// camera from behind it when the axes are not the expected ones. Notes go to `notes`.
Status camera_from_exr_matrices(Camera& cam, const double world_to_camera[16], const double world_to_ndc[16],
                                int display_w, int display_h, const std::vector<Correspondence>* samples,
                                std::vector<std::string>& notes);

struct FitReport {
    double mean_px = -1, max_px = -1;  ///< reprojection error over the points used to fit
    std::string model;                 ///< "square pixels, zero skew" / "zero skew"
    std::vector<std::string> notes;
};

/// Fits a pinhole camera to `points` (≥ 12, not coplanar): DLT with Hartley
/// normalisation in double, K[R|t] by RQ (Cholesky of M·Mᵀ), then Levenberg–Marquardt on
/// the reprojection error with zero skew, and square pixels when that costs (almost)
/// nothing. Fails when the points are too few or degenerate.
Status fit_pinhole(Camera& cam, const std::vector<Correspondence>& points, int display_w, int display_h,
                   FitReport& report);

/// Fits an orthographic camera to `points` (≥ 8, not collinear): the affine projection by
/// linear least squares in double, then split into pixels-per-unit scales and a rotation.
/// The principal point is the display centre (an orthographic image cannot tell it from a
/// shift of the camera). The distance along the view axis is not observable either: the
/// camera plane is put one point-cloud extent in front of the nearest point. When
/// `fixed_scale` > 0 (pixels per world unit, from the caller) the scale is not fitted.
/// Fails when the points are too few or degenerate.
Status fit_orthographic(Camera& cam, const std::vector<Correspondence>& points, int display_w, int display_h,
                        FitReport& report, double fixed_scale = 0.0);

/// Fits only the pose of `cam` (its intrinsics fixed) to `points`.
Status fit_pose(Camera& cam, const std::vector<Correspondence>& points, FitReport& report);

/// The length of the pixel offset (du, dv). Not std::hypot, which avoids overflow in the
/// squares at several times the cost (a pass over a 1080p frame's pixels spent ~35 ms in
/// it); here an offset past ~1e154 px (a point on the camera plane) gives +inf, which
/// callers treat as the worst error, as they do a point behind the camera.
inline double pixel_distance(double du, double dv) { return std::sqrt(du * du + dv * dv); }

/// Distance in pixels between where `cam` projects world point X and (u, v), in double;
/// < 0 when X is behind a perspective camera.
double reprojection_distance(const Camera& cam, const double X[3], double u, double v);

/// Mean and max reprojection error of `points` through `cam`, in pixels (double precision);
/// points behind the camera count as `behind`.
void reprojection_error(const Camera& cam, const std::vector<Correspondence>& points, double& mean_px,
                        double& max_px, std::size_t* behind = nullptr);

}  // namespace io
}  // namespace ssdo
