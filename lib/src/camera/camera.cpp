// SPDX-License-Identifier: Apache-2.0
#include <ssdo/camera.h>

#include <cmath>

namespace ssdo {

Mat4d mat4_identity()
{
    return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
}

Mat4d mat4_mul(const Mat4d& a, const Mat4d& b)
{
    Mat4d r{};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            double s = 0;
            for (int k = 0; k < 4; ++k)
                s += a[size_t(i * 4 + k)] * b[size_t(k * 4 + j)];
            r[size_t(i * 4 + j)] = s;
        }
    return r;
}

bool mat4_inverse(const Mat4d& m, Mat4d& out)
{
    // Gauss-Jordan with partial pivoting, in double.
    double a[4][8];
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 8; ++j)
            a[i][j] = j < 4 ? m[size_t(i * 4 + j)] : (j - 4 == i ? 1.0 : 0.0);
    for (int c = 0; c < 4; ++c) {
        int piv = c;
        for (int r = c + 1; r < 4; ++r)
            if (std::fabs(a[r][c]) > std::fabs(a[piv][c]))
                piv = r;
        if (!(std::fabs(a[piv][c]) > 1e-300))
            return false;
        if (piv != c)
            for (int j = 0; j < 8; ++j)
                std::swap(a[c][j], a[piv][j]);
        double inv = 1.0 / a[c][c];
        for (int j = 0; j < 8; ++j)
            a[c][j] *= inv;
        for (int r = 0; r < 4; ++r)
            if (r != c) {
                double f = a[r][c];
                for (int j = 0; j < 8; ++j)
                    a[r][j] -= f * a[c][j];
            }
    }
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            out[size_t(i * 4 + j)] = a[i][j + 4];
    for (double v : out)
        if (!std::isfinite(v))
            return false;
    return true;
}

Camera Camera::perspective_fov(int width, int height, double hfov_degrees, const Mat4d& w2c)
{
    Camera c;
    c.projection = Projection::Perspective;
    c.width = width;
    c.height = height;
    double half = hfov_degrees * 0.5 * 3.14159265358979323846 / 180.0;
    c.fx = c.fy = 0.5 * width / std::tan(half);
    c.cx = 0.5 * width;
    c.cy = 0.5 * height;
    c.world_to_camera = w2c;
    return c;
}

Status Camera::validate() const
{
    if (width <= 0 || height <= 0)
        return Status::Error("camera has an empty display window");
    if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0 && fy > 0))
        return Status::Error("camera focal length / scale is not finite and positive");
    if (!(std::isfinite(cx) && std::isfinite(cy)))
        return Status::Error("camera principal point is not finite");
    Mat4d inv;
    if (!mat4_inverse(world_to_camera, inv))
        return Status::Error("camera world-to-camera matrix is singular or not finite");
    return Status::OK();
}

bool Camera::project(const float p[3], float& px, float& py) const
{
    if (projection == Projection::Perspective) {
        double z = -double(p[2]);
        if (!(z > 0))
            return false;
        px = float(cx + fx * double(p[0]) / z);
        py = float(cy - fy * double(p[1]) / z);
    } else {
        px = float(cx + fx * double(p[0]));
        py = float(cy - fy * double(p[1]));
    }
    return std::isfinite(px) && std::isfinite(py);
}

void Camera::unproject_planar(float px, float py, float depth, float p[3]) const
{
    if (projection == Projection::Perspective) {
        p[0] = float((double(px) - cx) / fx * depth);
        p[1] = float(-(double(py) - cy) / fy * depth);
    } else {
        p[0] = float((double(px) - cx) / fx);
        p[1] = float(-(double(py) - cy) / fy);
    }
    p[2] = -depth;
}

void Camera::ray_direction(float px, float py, float d[3]) const
{
    if (projection == Projection::Orthographic) {
        d[0] = 0, d[1] = 0, d[2] = -1;
        return;
    }
    double x = (double(px) - cx) / fx, y = -(double(py) - cy) / fy;
    double n = std::sqrt(x * x + y * y + 1.0);
    d[0] = float(x / n), d[1] = float(y / n), d[2] = float(-1.0 / n);
}

void Camera::ray_origin(float px, float py, float o[3]) const
{
    if (projection == Projection::Orthographic) {
        o[0] = float((double(px) - cx) / fx);
        o[1] = float(-(double(py) - cy) / fy);
    } else {
        o[0] = o[1] = 0;
    }
    o[2] = 0;
}

void Camera::world_to_camera_point(const double w[3], float p[3]) const
{
    const Mat4d& m = world_to_camera;
    for (int i = 0; i < 3; ++i)
        p[i] = float(m[size_t(i * 4)] * w[0] + m[size_t(i * 4 + 1)] * w[1] + m[size_t(i * 4 + 2)] * w[2] +
                     m[size_t(i * 4 + 3)]);
}

void Camera::world_to_camera_dir(const double w[3], float d[3]) const
{
    const Mat4d& m = world_to_camera;
    double v[3];
    for (int i = 0; i < 3; ++i)
        v[i] = m[size_t(i * 4)] * w[0] + m[size_t(i * 4 + 1)] * w[1] + m[size_t(i * 4 + 2)] * w[2];
    double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; ++i)
        d[i] = n > 0 ? float(v[i] / n) : 0.0f;
}

void Camera::camera_to_world_dir(const float d[3], double w[3]) const
{
    // The rotation part of world_to_camera may carry scale; use the inverse transpose
    // free form: for a rigid transform the inverse rotation is the transpose.
    const Mat4d& m = world_to_camera;
    double v[3];
    for (int j = 0; j < 3; ++j)
        v[j] = m[size_t(j)] * d[0] + m[size_t(4 + j)] * d[1] + m[size_t(8 + j)] * d[2];
    double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; ++i)
        w[i] = n > 0 ? v[i] / n : 0.0;
}

}  // namespace ssdo
