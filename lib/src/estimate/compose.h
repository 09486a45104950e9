// SPDX-License-Identifier: Apache-2.0
#pragma once
// The beauty composition every estimator ends with (and the planner's zero layers, which
// must match it bit for bit): SSDO_beauty = albedo × (direct + indirect) [+ the renderer's
// direct light], clamped finite and ≥ 0, background black (design.md, "Output layers").

#include <ssdo/frame.h>

#include "core/clamp.h"

#include <vector>

namespace ssdo::detail {

/// Albedo × (direct + indirect) per foreground pixel, plus `frame.direct` when
/// `include_direct` (and the frame has it); an empty light layer counts as zero. Empty
/// when the frame has no albedo.
inline std::vector<float> compose_beauty(const Frame& frame, const std::vector<float>& direct,
                                         const std::vector<float>& indirect, bool include_direct)
{
    std::vector<float> beauty;
    if (frame.albedo.empty())
        return beauty;
    const size_t n = frame.pixels();
    beauty.assign(3 * n, 0.0f);
    const bool add_direct = include_direct && !frame.direct.empty();
    for (size_t i = 0; i < n; ++i) {
        if (!frame.valid[i])
            continue;
        for (size_t c = 0; c < 3; ++c) {
            const size_t k = 3 * i + c;
            const float light = (direct.empty() ? 0.0f : direct[k]) + (indirect.empty() ? 0.0f : indirect[k]);
            float v = frame.albedo[k] * light;
            if (add_direct)
                v += frame.direct[k];
            beauty[k] = clamp_finite(v, 0.0f, kMaxLight);
        }
    }
    return beauty;
}

}  // namespace ssdo::detail
