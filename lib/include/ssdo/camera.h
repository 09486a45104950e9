// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file camera.h
/// The camera: world ↔ camera transform and the pinhole / orthographic projection.
///
/// Conventions (stated once, used everywhere):
/// - Camera space: +x right, +y up, the camera looks down −z. Units are the scene's.
/// - Pixel space: the display window, x right, y down, pixel (i, j) covers
///   [i, i+1) × [j, j+1), so its centre is (i + 0.5, j + 0.5).
/// - Matrices are row-major and act on column vectors: p_cam = world_to_camera · p_world.
///   (OpenEXR's `worldToCamera` is a row-vector Imath matrix with +z forward; io converts
///   it at the boundary, once.)
/// - All estimation runs in camera space, which is camera-relative: a set placed 1e6
///   units from the origin loses no precision because the transform is applied in double.

#include <ssdo/status.h>

#include <array>
#include <string>

namespace ssdo {

/// 4×4 double matrix, row-major, column-vector convention.
using Mat4d = std::array<double, 16>;

/// The identity matrix.
Mat4d mat4_identity();
/// a · b.
Mat4d mat4_mul(const Mat4d& a, const Mat4d& b);
/// Inverse; returns false (and leaves `out` unchanged) when singular.
bool mat4_inverse(const Mat4d& m, Mat4d& out);

/// A camera for one image.
struct Camera {
    enum class Projection { Perspective, Orthographic };
    Projection projection = Projection::Perspective;
    /// Display window size in pixels.
    int width = 0, height = 0;
    /// Perspective: focal lengths in pixels. Orthographic: pixels per world unit.
    double fx = 0, fy = 0;
    /// Principal point in pixel space (usually the display window centre).
    double cx = 0, cy = 0;
    /// World → camera transform (camera looks down −z).
    Mat4d world_to_camera = mat4_identity();
    /// Where the camera came from ("exr metadata", "built-in scene", "flags", "fit: ...").
    std::string source;

    /// Pinhole camera from a horizontal field of view in degrees, principal point centred.
    static Camera perspective_fov(int width, int height, double hfov_degrees, const Mat4d& world_to_camera);
    /// Checks the intrinsics are finite and positive and the transform is invertible.
    Status validate() const;

    /// Camera space → continuous pixel coordinates. Returns false when the point is
    /// behind a perspective camera (z ≥ 0) or not finite.
    bool project(const float p[3], float& px, float& py) const;
    /// The camera-space point on the view ray through pixel (px, py) at planar depth
    /// `depth` (> 0, distance along −z).
    void unproject_planar(float px, float py, float depth, float p[3]) const;
    /// Unit camera-space direction of the view ray through (px, py) (perspective), or −z.
    void ray_direction(float px, float py, float d[3]) const;
    /// Camera-space position of the camera origin for the ray through (px, py):
    /// (0,0,0) for perspective, on the image plane for orthographic.
    void ray_origin(float px, float py, float o[3]) const;
    /// World point → camera space (computed in double).
    void world_to_camera_point(const double w[3], float p[3]) const;
    /// World direction → camera space (rotation part only, renormalised).
    void world_to_camera_dir(const double w[3], float d[3]) const;
    /// Camera direction → world space (rotation part only, renormalised).
    void camera_to_world_dir(const float d[3], double w[3]) const;
};

}  // namespace ssdo
