// SPDX-License-Identifier: Apache-2.0
#pragma once
// Analytic test scenes for the estimator tests: a camera-space Frame ray-cast against
// a few infinite planes and spheres in closed form (no Embree), so the expected values
// are exact and the tests do not depend on the scene renderer.

#include <ssdo/frame.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

namespace ssdo_test {

struct Plane {
    double n[3];    // unit normal (the lit side)
    double d;       // plane: n·x = d
    float radiance[3] = {0, 0, 0};  // outgoing direct radiance of its pixels
    float albedo[3] = {0.8f, 0.8f, 0.8f};
    // optional half-space clip: only points with clip_n·x ≤ clip_d exist
    bool clipped = false;
    double clip_n[3] = {0, 0, 0};
    double clip_d = 0;
};

struct Sphere {
    double c[3];
    double r;
    float radiance[3] = {0, 0, 0};
};

/// Ray-casts the planes and spheres from a pinhole camera at the camera-space origin
/// (looking down −z, horizontal fov `hfov`) into a Frame. Pixels that hit nothing are
/// background. Camera space is the world (identity transform).
inline ssdo::Frame analytic_frame(int W, int H, double hfov_deg, const std::vector<Plane>& planes,
                                  const std::vector<Sphere>& spheres = {})
{
    ssdo::Frame f;
    f.width = W, f.height = H;
    f.camera = ssdo::Camera::perspective_fov(W, H, hfov_deg, ssdo::mat4_identity());
    const size_t n = f.pixels();
    f.position.assign(3 * n, 0), f.normal.assign(3 * n, 0), f.albedo.assign(3 * n, 0), f.direct.assign(3 * n, 0);
    f.valid.assign(n, 1);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            float d[3];
            f.camera.ray_direction(float(x + 0.5), float(y + 0.5), d);
            double best = std::numeric_limits<double>::infinity();
            double nrm[3] = {0, 0, 0};
            const float *rad = nullptr, *alb = nullptr;
            for (const Plane& p : planes) {
                double den = p.n[0] * d[0] + p.n[1] * d[1] + p.n[2] * d[2];
                if (std::fabs(den) < 1e-12)
                    continue;
                double t = p.d / den;
                if (!(t > 1e-9 && t < best))
                    continue;
                double X[3] = {t * d[0], t * d[1], t * d[2]};
                if (p.clipped && p.clip_n[0] * X[0] + p.clip_n[1] * X[1] + p.clip_n[2] * X[2] > p.clip_d)
                    continue;
                best = t;
                for (int k = 0; k < 3; ++k)
                    nrm[k] = p.n[k];
                rad = p.radiance, alb = p.albedo;
            }
            for (const Sphere& s : spheres) {
                double b = s.c[0] * d[0] + s.c[1] * d[1] + s.c[2] * d[2];
                double cc = s.c[0] * s.c[0] + s.c[1] * s.c[1] + s.c[2] * s.c[2] - s.r * s.r;
                double disc = b * b - cc;
                if (disc < 0)
                    continue;
                double t = b - std::sqrt(disc);
                if (!(t > 1e-9 && t < best))
                    continue;
                best = t;
                for (int k = 0; k < 3; ++k)
                    nrm[k] = (t * d[k] - s.c[k]) / s.r;
                rad = s.radiance;
                static const float grey[3] = {0.8f, 0.8f, 0.8f};
                alb = grey;
            }
            size_t i = size_t(y) * size_t(W) + size_t(x);
            if (!std::isfinite(best)) {
                f.valid[i] = 0;
                continue;
            }
            for (int k = 0; k < 3; ++k) {
                f.position[3 * i + size_t(k)] = float(best * d[k]);
                f.normal[3 * i + size_t(k)] = float(nrm[k]);
                f.direct[3 * i + size_t(k)] = rad[k];
                f.albedo[3 * i + size_t(k)] = alb[k];
            }
        }
    f.classify_background();
    return f;
}

/// Index of the pixel whose centre ray passes closest to camera-space point p.
inline size_t pixel_of(const ssdo::Frame& f, const float p[3])
{
    float px, py;
    f.camera.project(p, px, py);
    int x = int(std::floor(px)), y = int(std::floor(py));
    return size_t(y) * size_t(f.width) + size_t(x);
}

/// Floor y = −2 meeting a wall z = −6 that faces the camera: a 90° corner along the line
/// y = −2, z = −6, seen with a 60° horizontal fov. The wall's pixels carry direct radiance
/// `wall_radiance` (the floor's none).
inline ssdo::Frame corner_frame(float wall_radiance = 0.0f, int W = 160, int H = 120)
{
    Plane floor{{0, 1, 0}, -2.0};
    Plane wall{{0, 0, 1}, -6.0};
    wall.radiance[0] = wall.radiance[1] = wall.radiance[2] = wall_radiance;
    return analytic_frame(W, H, 60, {floor, wall});
}

/// Cosine-weighted visibility of a point on a floor at distance h from a perpendicular
/// infinite wall, rays of length r. Under cosine weighting the projection of ω onto the
/// floor is uniform on the unit disk (Malley), and the ray reaches the wall within r iff
/// that projection's component towards the wall exceeds a = h/r: AO = 1 − (disk segment
/// beyond a)/π = 1 − (acos a − a·sqrt(1 − a²))/π.
inline double corner_ao(double h, double r)
{
    const double kPi = 3.14159265358979323846;
    const double a = std::min(1.0, h / r);
    return 1.0 - (std::acos(a) - a * std::sqrt(1 - a * a)) / kPi;
}

/// Mean of a layer (its first channel of `channels`), and of the closed form
/// `expected(h)` at each pixel's own distance h from the wall, over 9 floor pixels of the
/// corner_frame() row through the floor point at distance h. (A pixel spans ~0.14 units
/// of h there — the floor is seen at a grazing angle — so each pixel is compared with the
/// value at its own centre, not at the nominal h.)
template <class F>
std::pair<double, double> corner_mean_near(const ssdo::Frame& f, const std::vector<float>& layer, int channels,
                                           double h, F expected)
{
    const float p[3] = {0.0f, -2.0f, float(-6.0 + h)};
    const size_t c = pixel_of(f, p);
    const int cx = int(c % size_t(f.width)), cy = int(c / size_t(f.width));
    double got = 0, want = 0;
    int n = 0;
    for (int x = cx - 4; x <= cx + 4; ++x) {
        const size_t i = size_t(cy) * size_t(f.width) + size_t(x);
        got += layer[i * size_t(channels)];
        want += expected(double(f.position[3 * i + 2]) + 6.0);
        ++n;
    }
    return {got / n, want / n};
}

}  // namespace ssdo_test
