// SPDX-License-Identifier: Apache-2.0
#pragma once
// The beauty composition every estimator ends with (and the planner's zero layers, which
// must match it bit for bit): SSDO_beauty = albedo × (direct + indirect) [+ the renderer's
// direct light], clamped finite and ≥ 0, background black (design.md, "Output layers").

#include <ssdo/frame.h>

#include "core/clamp.h"
#include "core/huge_pages.h"
#include "core/parallel.h"

#include <glm/glm.hpp>

#include <cmath>
#include <vector>

namespace ssdo::detail {

/// Bent normal i of `bent` (3 floats a pixel) made unit again after the blur, or 0 where
/// it has no direction (zero, NaN or inf length): SSDO_bent's rule in every estimator.
inline void normalize_bent(std::vector<float>& bent, size_t i)
{
    glm::vec3 b(bent[3 * i], bent[3 * i + 1], bent[3 * i + 2]);
    const float l = glm::length(b);
    b = (std::isfinite(l) && l > 1e-12f) ? b / l : glm::vec3(0.0f);
    bent[3 * i] = b.x, bent[3 * i + 1] = b.y, bent[3 * i + 2] = b.z;
}

/// compose_beauty's pixels [i0, i1) into `beauty` (3 floats a pixel, sized by the caller;
/// background pixels are left as they are). For a caller that composes the beauty row by
/// row while the light layers' rows are still in cache (estimate/ssdo.cpp).
inline void compose_beauty_pixels(const Frame& frame, const std::vector<float>& direct,
                                  const std::vector<float>& indirect, bool include_direct, float* beauty, size_t i0,
                                  size_t i1)
{
    const bool add_direct = include_direct && !frame.direct.empty();
    for (size_t i = i0; i < i1; ++i) {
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
}

/// Albedo × (direct + indirect) per foreground pixel, plus `frame.direct` when
/// `include_direct` (and the frame has it); an empty light layer counts as zero. Empty
/// when the frame has no albedo. Rows on up to `nthreads` threads (0 = all cores): pixel
/// by pixel, the same bits for any count.
inline std::vector<float> compose_beauty(const Frame& frame, const std::vector<float>& direct,
                                         const std::vector<float>& indirect, bool include_direct, int nthreads = 1)
{
    std::vector<float> beauty;
    if (frame.albedo.empty())
        return beauty;
    assign_huge(beauty, 3 * frame.pixels(), 0.0f);
    const size_t W = size_t(frame.width);
    parallel_for(frame.height, row_grain(frame.width), nthreads, [&](int y0, int y1) {
        compose_beauty_pixels(frame, direct, indirect, include_direct, beauty.data(), size_t(y0) * W, size_t(y1) * W);
    });
    return beauty;
}

}  // namespace ssdo::detail
