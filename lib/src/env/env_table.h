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
#include <vector>

namespace ssdo::detail {

class EnvTable {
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
        parallel_for(stride_, nthreads, [&](int y0, int y1) {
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
    /// estimate/ssdo.cpp's tap_open_directions_avx2 does these operations eight lanes at a
    /// time and must stay their copy (Estimate.WideKernelsGiveTheSameBits checks).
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

    void fetch(const Tap& t, float out[3]) const
    {
        const float* a = t.a;
        const float* c = a + 3 * size_t(stride_);
        const float tx = t.tx, ty = t.ty;
        for (int k = 0; k < 3; ++k)
            out[k] = (a[k] * (1 - tx) + a[3 + k] * tx) * (1 - ty) + (c[k] * (1 - tx) + c[3 + k] * tx) * ty;
    }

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

}  // namespace ssdo::detail
