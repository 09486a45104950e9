// SPDX-License-Identifier: Apache-2.0
#pragma once
// atan2 in float for the environment look-ups (env.cpp, env_table.h).

#include <algorithm>
#include <cmath>

namespace ssdo::detail {

/// atan2(y, x) in float, max error 2e-6 rad (a degree-11 odd minimax polynomial for atan
/// on [0, 1] and the octant reduction): 1/400 of a texel of an 8192-wide lat-long map,
/// and several times faster than libm's double atan2/acos it replaces. A pure function
/// of its arguments (no FMA contraction at the project's flags): the same bits on every
/// thread. atan2(±0, 0) = ±0, atan2(±0, x < 0) = ±π, as libm.
inline float fast_atan2(float y, float x)
{
    const float ax = std::fabs(x), ay = std::fabs(y);
    const float mx = std::max(ax, ay), mn = std::min(ax, ay);
    const float a = mn / (mx > 0 ? mx : 1.0f);
    const float s = a * a;
    float r = ((((-0.0117212f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s - 0.33262347f) * s +
              0.99997723f;
    r *= a;
    // The octant reduction without branches (the directions come in random order, so a
    // branch here would be mispredicted half the time): flags as 0/1 factors.
    const float swap = float(ay > ax), neg_x = float(x < 0);
    r += swap * (1.57079637f - 2.0f * r);
    r += neg_x * (3.14159274f - 2.0f * r);
    return std::copysign(r, y);
}

}  // namespace ssdo::detail
