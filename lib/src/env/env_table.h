// SPDX-License-Identifier: Apache-2.0
#pragma once
// A direction → radiance table for the estimator's hot loop (lib/src/estimate/ssdo.cpp).
//
// Every open SSDO sample looks the environment up at one and the same solid angle (2π/N
// per interleave block), so the pre-filtered environment is one smooth function of the
// direction per compute() call. The table samples that function — through the public
// Environment::lookup, so it agrees with it by construction — on a lat-long grid in
// world space (+y up) fine enough that bilinear interpolation between its texels cannot
// be told from the look-up itself: its texels are at most 1/8 of the sample cone's
// angular radius across. A sample then costs two float atan2 and one bilinear fetch
// from a table that fits the cache, instead of a call that blends two mip levels.
//
// The table depends on the environment and the solid angle only (not on the frame, its
// size or the thread count), so results stay bit-identical for any nthreads and for any
// crop of a frame.

#include <ssdo/env.h>

#include "core/parallel.h"
#include "env/fast_atan2.h"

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
        w_ = h_ = 0;
        rgb_.clear();
        if (env.is_constant())
            return;
        // The cone's angular radius, from its solid angle (2π(1 − cos θ) ≈ πθ² for small θ,
        // clamped to the hemisphere), and texels of at most θ/8.
        const double sa = std::clamp(double(solid_angle), 1e-8, 2.0 * kPi);
        const double theta = std::acos(std::clamp(1.0 - sa / (2.0 * kPi), -1.0, 1.0));
        const double texel = theta / 8.0;
        w_ = int(std::clamp(std::ceil(2.0 * kPi / texel), 64.0, 4096.0));
        w_ += w_ & 1;
        h_ = w_ / 2;
        rgb_.assign(size_t(w_) * size_t(h_) * 3, 0.0f);
        parallel_for(h_, nthreads, [&](int y0, int y1) {
            for (int y = y0; y < y1; ++y) {
                const double theta_v = kPi * (double(y) + 0.5) / double(h_);  // from +y
                const double sy = std::cos(theta_v), r = std::sin(theta_v);
                for (int x = 0; x < w_; ++x) {
                    // u = 0.5 looks down −z, u grows towards +x (as lookup()'s y-up map).
                    const double phi = 2.0 * kPi * ((double(x) + 0.5) / double(w_) - 0.5);
                    const double d[3] = {r * std::sin(phi), sy, -r * std::cos(phi)};
                    env.lookup(d, solid_angle, &rgb_[3 * (size_t(y) * size_t(w_) + size_t(x))]);
                }
            }
        });
    }

    bool empty() const { return rgb_.empty(); }

    /// Radiance from world direction (x, y, z), any non-zero length. Bilinear; longitude
    /// wraps, latitude clamps. A zero or non-finite direction gives the texel at u = v = ½.
    void lookup(float x, float y, float z, float out[3]) const
    {
        constexpr float kInv2Pi = 0.159154943f, kInvPi = 0.318309886f;
        const float u = 0.5f + fast_atan2(x, -z) * kInv2Pi;          // [0, 1]
        const float v = fast_atan2(std::sqrt(x * x + z * z), y) * kInvPi;  // [0, 1]
        float fx = u * float(w_) - 0.5f, fy = v * float(h_) - 0.5f;
        if (!(fx >= -1.0f && fx <= float(w_)))
            fx = 0.5f * float(w_);
        if (!(fy >= -1.0f && fy <= float(h_)))
            fy = 0.5f * float(h_);
        const float flx = std::floor(fx), fly = std::floor(fy);
        const float ax = fx - flx, ay = fy - fly;
        int x0 = int(flx), y0 = int(fly);
        if (x0 < 0)
            x0 += w_;
        else if (x0 >= w_)
            x0 -= w_;
        const int x1 = x0 + 1 < w_ ? x0 + 1 : 0;
        const int y1 = std::min(y0 + 1, h_ - 1);
        y0 = std::max(y0, 0);
        const float* r0 = &rgb_[3 * size_t(y0) * size_t(w_)];
        const float* r1 = &rgb_[3 * size_t(y1) * size_t(w_)];
        const float *a = r0 + 3 * x0, *b = r0 + 3 * x1, *c = r1 + 3 * x0, *d = r1 + 3 * x1;
        for (int k = 0; k < 3; ++k)
            out[k] = (a[k] * (1 - ax) + b[k] * ax) * (1 - ay) + (c[k] * (1 - ax) + d[k] * ax) * ay;
    }

    int width() const { return w_; }
    int height() const { return h_; }

private:
    static constexpr double kPi = 3.14159265358979323846;
    int w_ = 0, h_ = 0;
    std::vector<float> rgb_;
};

}  // namespace ssdo::detail
