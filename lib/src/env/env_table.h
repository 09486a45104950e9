// SPDX-License-Identifier: Apache-2.0
#pragma once
// A direction → radiance table for the estimator's hot loop (lib/src/estimate/ssdo.cpp).
//
// Every open SSDO sample looks the environment up at one and the same solid angle (2π/N
// per interleave block), so the pre-filtered environment is one smooth function of the
// direction per compute() call. The table samples that function — through the public
// Environment::lookup, so it agrees with it by construction — on an octahedral map of
// world directions (+y at the centre, −y at the corners), fine enough that bilinear
// interpolation between its texels cannot be told from the look-up itself: its texels
// are at most 1/8 of the sample cone's angular radius across. A look-up is then one
// division and one bilinear fetch from a table that fits the cache (no trigonometry, no
// wrap: a one-texel border, mirrored across the map's edges, keeps every fetch inside),
// instead of a call that blends two mip levels of a lat-long map. Measured against
// Environment::lookup on tests/data/spheres_env.exr: relative RMS error 1.5e-3 at 64
// samples per block, 4.5e-4 at 256.
//
// The table depends on the environment and the solid angle only (not on the frame, its
// size or the thread count), so results stay bit-identical for any nthreads and for any
// crop of a frame.

#include <ssdo/env.h>

#include "core/parallel.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <memory>
#include <vector>

namespace ssdo::detail {

// Bilinear RGB between texel a, the next one, and the two a row (`stride` texels) below,
// at fractions (tx, ty): the fetch of both tables below.
inline void bilinear_rgb(const float* a, size_t stride, float tx, float ty, float out[3])
{
    const float* c = a + 3 * stride;
    for (int k = 0; k < 3; ++k)
        out[k] = (a[k] * (1 - tx) + a[3 + k] * tx) * (1 - ty) + (c[k] * (1 - tx) + c[3 + k] * tx) * ty;
}

class EnvTable {
    friend class IrradianceTable;  // its source directions are this map's

public:
    /// Samples `env` pre-filtered to `solid_angle` (sr). A constant environment gives an
    /// empty table (look up its mean instead).
    void build(const Environment& env, float solid_angle, int nthreads)
    {
        r_ = 0;
        rgb_.clear();
        if (env.is_constant())
            return;
        // The cone's angular radius, from its solid angle (2π(1 − cos θ), clamped to the
        // hemisphere), and texels of at most θ/8 across: an octahedral texel is at most
        // π/R radians across (next to the poles ±y), so R = 8π/θ.
        const double sa = std::clamp(double(solid_angle), 1e-8, 2.0 * kPi);
        const double theta = std::acos(std::clamp(1.0 - sa / (2.0 * kPi), -1.0, 1.0));
        r_ = int(std::clamp(std::ceil(8.0 * kPi / theta), 16.0, 2048.0));
        stride_ = r_ + 2;  // one texel of border all round: bilinear never leaves the table
        rgb_.assign(size_t(stride_) * size_t(stride_) * 3, 0.0f);
        parallel_for(stride_, 1, nthreads, [&](int y0, int y1) {  // a row: ~200 look-ups
            for (int j = y0; j < y1; ++j)
                for (int i = 0; i < stride_; ++i) {
                    double d[3];
                    decode((double(i) - 0.5) / r_ * 2.0 - 1.0, (double(j) - 0.5) / r_ * 2.0 - 1.0, d);
                    env.lookup(d, solid_angle, &rgb_[3 * (size_t(j) * size_t(stride_) + size_t(i))]);
                }
        });
    }

    bool empty() const { return rgb_.empty(); }

    /// Where a look-up reads: its texel block's first texel and the bilinear weights.
    struct Tap {
        const float* a = nullptr;
        float tx = 0, ty = 0;
    };

    /// Radiance from world direction (x, y, z), any non-zero finite length. Bilinear in
    /// the octahedral map (no trigonometry: one division). A zero or non-finite
    /// direction gives the texel at the map's centre (+y).
    void lookup(float x, float y, float z, float out[3]) const { fetch(tap(x, y, z), out); }

    /// lookup() in two halves, for a caller that finds the taps of many look-ups first
    /// and prefetches them (the table is larger than the first two cache levels).
    /// estimate/ssdo.cpp's tap_occluded_directions_avx2 does these operations eight lanes
    /// at a time and must stay their copy (Estimate.WideKernelsGiveTheSameBits checks).
    Tap tap(float x, float y, float z) const
    {
        const float ax = std::fabs(x), ay = std::fabs(y), az = std::fabs(z);
        const float l1 = ax + ay + az;
        float u = x / l1, v = z / l1;
        if (!(l1 > 0 && l1 < 3.0e38f))
            u = v = 0;
        if (y < 0) {  // lower hemisphere: fold the corners over the diamond's edges
            const float fu = (1.0f - std::fabs(v)) * (u < 0 ? -1.0f : 1.0f);
            const float fv = (1.0f - std::fabs(u)) * (v < 0 ? -1.0f : 1.0f);
            u = fu, v = fv;
        }
        // [-1, 1] → texel coordinates of the bordered table (centres at k + ½ − ½ + 1).
        const float half = 0.5f * float(r_);
        float fx = (u + 1.0f) * half + 0.5f, fy = (v + 1.0f) * half + 0.5f;
        fx = std::clamp(fx, 0.0f, float(r_) + 0.999f);  // also NaN-safe below
        fy = std::clamp(fy, 0.0f, float(r_) + 0.999f);
        if (!(fx >= 0))
            fx = half;
        if (!(fy >= 0))
            fy = half;
        const int x0 = int(fx), y0 = int(fy);
        return {&rgb_[3 * (size_t(y0) * size_t(stride_) + size_t(x0))], fx - float(x0), fy - float(y0)};
    }

    /// Asks the cache for the texels a tap reads (two rows of two RGB texels).
    void prefetch(const Tap& t) const
    {
        const float* c = t.a + 3 * size_t(stride_);
        __builtin_prefetch(t.a);
        __builtin_prefetch(t.a + 5);
        __builtin_prefetch(c);
        __builtin_prefetch(c + 5);
    }

    void fetch(const Tap& t, float out[3]) const { bilinear_rgb(t.a, size_t(stride_), t.tx, t.ty, out); }

    int resolution() const { return r_; }
    /// The bordered table's row length in texels, and its RGB floats (for a vector form
    /// of tap(): estimate/ssdo.cpp).
    int stride() const { return stride_; }
    const float* data() const { return rgb_.data(); }

private:
    static constexpr double kPi = 3.14159265358979323846;

    // The direction of octahedral coordinates (u, v), also outside [-1, 1]² (the border):
    // the map's edges are mirrored about their midpoints, so a point beyond an edge is
    // the mirror image across it, and the bilinear weights stay continuous over the seam.
    static void decode(double u, double v, double d[3])
    {
        if (u > 1)
            u = 2 - u, v = -v;
        else if (u < -1)
            u = -2 - u, v = -v;
        if (v > 1)
            v = 2 - v, u = -u;
        else if (v < -1)
            v = -2 - v, u = -u;
        double y = 1 - std::fabs(u) - std::fabs(v);
        double x = u, z = v;
        if (y < 0) {  // lower hemisphere: unfold
            x = (1 - std::fabs(v)) * (u < 0 ? -1 : 1);
            z = (1 - std::fabs(u)) * (v < 0 ? -1 : 1);
        }
        const double l = std::sqrt(x * x + y * y + z * z);
        d[0] = x / l, d[1] = y / l, d[2] = z / l;
    }

    int r_ = 0, stride_ = 0;
    std::vector<float> rgb_;
};

/// The cosine-weighted mean of an environment about each normal n,
/// E(n) = (1/π) ∫ L(ω) max(0, n·ω) dω — the irradiance over π, the direct light of a
/// surface that nothing shadows — as a cube map of world directions. It is the control
/// variate of the estimator's direct light under a map (estimate/ssdo.cpp: add_light).
///
/// E is smooth on the sphere, and a cube map's faces parametrise it smoothly (each face
/// stores one texel of border beyond its edges, evaluated there, so that bilinear
/// interpolation never crosses a crease: an octahedral map has creases along its axes,
/// where bilinear interpolation of a smooth function errs to first order — measured 1.2 %
/// of the map's range at 32×32). E is summed from the map pre-filtered to a 64×64
/// octahedral grid of directions, each weighed by its solid angle (du dv / |p|³ for the
/// octahedron's point p, normalised to 4π), with the cosine averaged across each texel
/// and the cosine weights normalised per normal, so that a uniform map gives its value
/// exactly. Depends on the environment only: the same bits for any frame and nthreads.
class IrradianceTable {
public:
    /// Texels a face that compute() uses (EnvCache): within 1.6e-3 of the closed form on a
    /// linear map (env_test.cpp).
    static constexpr int kFaceResolution = 16;

    /// A constant environment gives an empty table (its E is its mean). `skip` = false
    /// sums every source, also those wholly below a normal's horizon (for the test that
    /// passing them over changes no bit).
    void build(const Environment& env, int face_resolution, int nthreads, bool skip = true)
    {
        f_ = 0;
        rgb_.clear();
        if (env.is_constant())
            return;
        // The source directions as planes (the loop below reads them two at a time): each
        // direction, its solid angle wsa, its radiance times wsa (wr, wg, wb), its texel's
        // angular half-width (a cap of its solid angle) and 1/(4·half).
        constexpr int kSrc = 64;
        const size_t ns = size_t(kSrc) * size_t(kSrc);
        std::vector<double> dx(ns), dy(ns), dz(ns), wsa(ns), wr(ns), wg(ns), wb(ns), half(ns), inv4h(ns);
        double total = 0;
        for (int j = 0; j < kSrc; ++j)
            for (int i = 0; i < kSrc; ++i) {
                const size_t s = size_t(j) * size_t(kSrc) + size_t(i);
                double d[3];
                EnvTable::decode((i + 0.5) / kSrc * 2.0 - 1.0, (j + 0.5) / kSrc * 2.0 - 1.0, d);
                dx[s] = d[0], dy[s] = d[1], dz[s] = d[2];
                const double l1 = std::fabs(d[0]) + std::fabs(d[1]) + std::fabs(d[2]);
                wsa[s] = l1 * l1 * l1;  // 1/|p|³ with p = d / l1
                total += wsa[s];
            }
        const float src_solid_angle = float(4.0 * kPi / double(ns));
        for (size_t s = 0; s < ns; ++s) {
            const double d[3] = {dx[s], dy[s], dz[s]};
            float L[3];
            env.lookup(d, src_solid_angle, L);
            wsa[s] *= 4.0 * kPi / total;
            wr[s] = double(L[0]) * wsa[s], wg[s] = double(L[1]) * wsa[s], wb[s] = double(L[2]) * wsa[s];
            half[s] = std::sqrt(wsa[s] / kPi);
            inv4h[s] = 1.0 / (4.0 * half[s]);
        }
        // The sources in strips of kStrip, in the order the sums below take them: each
        // strip's centre and its reach, the farthest of its directions from the centre
        // plus its largest half-width. A strip with n·centre + reach ≤ 0 lies wholly
        // below the horizon of normal n (n·ω + h ≤ 0 for each of its sources, as
        // |n·(ω − centre)| ≤ |ω − centre|), where every term the loop would add is an
        // exact zero (max(0, ·)² of a non-positive number, times finite weights: the map
        // is clamped to [0, 1e20] when it is made), so the loop passes it over: the same
        // bits, and ~40 % of the terms never computed. The 1e-9 covers the rounding of
        // the loop's n·ω (~1e-16).
        constexpr size_t kStrip = 8;  // within a row of the 64 × 64 grid; even, as the lanes
        const size_t nstrip = ns / kStrip;
        std::vector<double> strip_c(3 * nstrip), strip_reach(nstrip);
        for (size_t m = 0; m < nstrip; ++m) {
            double c[3] = {0, 0, 0};
            for (size_t t = m * kStrip; t < (m + 1) * kStrip; ++t)
                c[0] += dx[t], c[1] += dy[t], c[2] += dz[t];
            for (double& v : c)
                v /= double(kStrip);
            double far2 = 0, hmax = 0;
            for (size_t t = m * kStrip; t < (m + 1) * kStrip; ++t) {
                const double ex = dx[t] - c[0], ey = dy[t] - c[1], ez = dz[t] - c[2];
                far2 = std::max(far2, ex * ex + ey * ey + ez * ez);
                hmax = std::max(hmax, half[t]);
            }
            std::memcpy(&strip_c[3 * m], c, sizeof c);
            strip_reach[m] = std::sqrt(far2) + hmax + 1e-9;
        }
        f_ = face_resolution;
        stride_ = f_ + 2;  // one texel of border all round
        const int rows = 6 * stride_;
        rgb_.assign(size_t(rows) * size_t(stride_) * 3, 0.0f);
        parallel_for(rows, 1, nthreads, [&](int y0, int y1) {  // a row: ~70 K terms
            for (int row = y0; row < y1; ++row) {
                const int face = row / stride_, j = row % stride_;
                for (int i = 0; i < stride_; ++i) {
                    double n[3];
                    face_direction(face, (i - 0.5) * 2.0 / f_ - 1.0, (j - 0.5) * 2.0 / f_ - 1.0, n);
                    // Two lanes of partial sums (GCC / Clang vector extensions; ns is
                    // even), added in a fixed order: the bits do not depend on the threads.
                    // max(0, n·ω) averaged across the texel (its offsets from the centre
                    // taken as uniform in ±h): exact away from n's horizon, and smooth
                    // across it, where a texel centre's cosine would be a step.
                    typedef double V2 __attribute__((vector_size(16)));
                    auto ld = [](const std::vector<double>& v, size_t k) {
                        V2 r;
                        std::memcpy(&r, &v[k], sizeof r);
                        return r;
                    };
                    const V2 zero = {0, 0};
                    V2 ws = zero, e0 = zero, e1 = zero, e2 = zero;
                    for (size_t m = 0; m < nstrip; ++m) {
                        const double* sc = &strip_c[3 * m];
                        if (skip && n[0] * sc[0] + n[1] * sc[1] + n[2] * sc[2] + strip_reach[m] <= 0)
                            continue;  // below the horizon: zeros only
                        for (size_t t = m * kStrip; t < (m + 1) * kStrip; t += 2) {
                            const V2 c = n[0] * ld(dx, t) + n[1] * ld(dy, t) + n[2] * ld(dz, t);
                            const V2 h = ld(half, t);
                            V2 ch = c + h;
                            ch = ch > zero ? ch : zero;
                            const V2 k = c >= h ? c : ch * ch * ld(inv4h, t);
                            ws += k * ld(wsa, t);
                            e0 += k * ld(wr, t), e1 += k * ld(wg, t), e2 += k * ld(wb, t);
                        }
                    }
                    const double wsum = ws[0] + ws[1];
                    const double e[3] = {e0[0] + e0[1], e1[0] + e1[1], e2[0] + e2[1]};
                    float* out = &rgb_[3 * (size_t(row) * size_t(stride_) + size_t(i))];
                    for (int q = 0; q < 3; ++q)
                        out[q] = wsum > 0 ? float(e[q] / wsum) : 0.0f;
                }
            }
        });
    }

    bool empty() const { return rgb_.empty(); }

    /// E about world direction (x, y, z), any non-zero finite length (else about +y).
    void lookup(float x, float y, float z, float out[3]) const
    {
        const float d[3] = {x, y, z};
        const float ax = std::fabs(x), ay = std::fabs(y), az = std::fabs(z);
        const int a = ax >= ay ? (ax >= az ? 0 : 2) : (ay >= az ? 1 : 2);  // the major axis
        const float m = std::fabs(d[a]);
        int face = 2;  // +y
        float su = 0, sv = 0;
        if (m > 0 && m < 3.0e38f && std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) {
            face = 2 * a + (d[a] < 0 ? 1 : 0);
            su = d[(a + 1) % 3] / m, sv = d[(a + 2) % 3] / m;
        }
        // [-1, 1] → bordered texel coordinates (texel i's centre at i − ½ of the face).
        const float half = 0.5f * float(f_);
        const float fx = std::clamp((su + 1.0f) * half + 0.5f, 0.0f, float(f_) + 0.999f);
        const float fy = std::clamp((sv + 1.0f) * half + 0.5f, 0.0f, float(f_) + 0.999f);
        const int x0 = int(fx), y0 = int(fy);
        const float tx = fx - float(x0), ty = fy - float(y0);
        bilinear_rgb(&rgb_[3 * ((size_t(face) * size_t(stride_) + size_t(y0)) * size_t(stride_) + size_t(x0))],
                     size_t(stride_), tx, ty, out);
    }

private:
    static constexpr double kPi = 3.14159265358979323846;

    // The unit direction of face `face` (axis face/2, sign by face%2) at face coordinates
    // (s, t), also beyond ±1 (the border).
    static void face_direction(int face, double s, double t, double n[3])
    {
        const int a = face / 2;
        n[a] = face % 2 ? -1.0 : 1.0;
        n[(a + 1) % 3] = s;
        n[(a + 2) % 3] = t;
        const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int k = 0; k < 3; ++k)
            n[k] /= l;
    }

    int f_ = 0, stride_ = 0;
    std::vector<float> rgb_;
};

/// What compute() derives from an environment map and keeps with it (the Environment's
/// shared state, thread-safe; the Environment stays immutable to its users): its
/// irradiance table, the same for every frame and every setting, and its table
/// pre-filtered to the last solid angle asked for, so a sequence (one setting) builds
/// each once instead of once a frame.
struct EnvCache {
    /// The map's IrradianceTable at IrradianceTable::kFaceResolution, built on the
    /// first call with `nthreads` (the bits do not depend on it). Empty for a constant
    /// environment.
    static const IrradianceTable& irradiance(const Environment& env, int nthreads);

    /// The map's EnvTable at `solid_angle`: the one kept when it was built for the same
    /// solid angle (to the bit), else built now with `nthreads` (the bits do not depend
    /// on it) and kept instead. The table a caller holds stays valid whatever later
    /// calls keep. Empty for a constant environment.
    static std::shared_ptr<const EnvTable> table(const Environment& env, float solid_angle, int nthreads);
};

}  // namespace ssdo::detail
