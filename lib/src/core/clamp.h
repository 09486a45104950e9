// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one output sanitiser of the estimators' compose steps (and of the planner's zero
// layers, which must match them bit for bit).

namespace ssdo::detail {

/// `v` within [lo, hi], and finite: NaN becomes `lo`, +inf `hi`, -inf `lo`.
inline float clamp_finite(float v, float lo, float hi)
{
    if (!(v >= lo))  // NaN too
        return lo;
    return v > hi ? hi : v;
}

/// The largest light value a layer holds (finite, far from float's overflow).
constexpr float kMaxLight = 3.0e38f;

}  // namespace ssdo::detail
