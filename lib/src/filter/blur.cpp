// SPDX-License-Identifier: Apache-2.0
#include "filter/blur.h"

#include "core/parallel.h"

#include <algorithm>
#include <cmath>

namespace ssdo {

void geometry_blur(std::vector<float>& buf, int channels, const Frame& frame, int radius, float depth_tolerance,
                   int nthreads)
{
    if (radius <= 0 || buf.empty())
        return;
    const int W = frame.width, H = frame.height;
    std::vector<float> out(buf);
    // Normal similarity: a hard gate at cos 25° keeps creases sharp; inside it the weight
    // is the cosine to the 8th power so that slightly tilted neighbours count less.
    const float cos_gate = 0.906f;
    parallel_for_tiles(W, H, 32, nthreads, [&](const Tile& t) {
        std::vector<double> acc(static_cast<size_t>(channels));
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x) {
                size_t c = size_t(y) * size_t(W) + size_t(x);
                if (!frame.valid[c])
                    continue;
                const float* pc = &frame.position[3 * c];
                const float* nc = &frame.normal[3 * c];
                float zc = std::fabs(pc[2]);
                float ztol = depth_tolerance * zc;
                std::fill(acc.begin(), acc.end(), 0.0);
                double wsum = 0;
                for (int dy = -radius; dy <= radius; ++dy) {
                    int yy = y + dy;
                    if (yy < 0 || yy >= H)
                        continue;
                    for (int dx = -radius; dx <= radius; ++dx) {
                        int xx = x + dx;
                        if (xx < 0 || xx >= W)
                            continue;
                        size_t k = size_t(yy) * size_t(W) + size_t(xx);
                        if (!frame.valid[k])
                            continue;
                        const float* pk = &frame.position[3 * k];
                        if (std::fabs(std::fabs(pk[2]) - zc) > ztol)
                            continue;
                        const float* nk = &frame.normal[3 * k];
                        float cs = nc[0] * nk[0] + nc[1] * nk[1] + nc[2] * nk[2];
                        if (cs < cos_gate)
                            continue;
                        float c2 = cs * cs, c4 = c2 * c2;
                        double w = double(c4 * c4);
                        for (int ch = 0; ch < channels; ++ch)
                            acc[size_t(ch)] += w * double(buf[k * size_t(channels) + size_t(ch)]);
                        wsum += w;
                    }
                }
                if (wsum > 0)
                    for (int ch = 0; ch < channels; ++ch)
                        out[c * size_t(channels) + size_t(ch)] = float(acc[size_t(ch)] / wsum);
            }
    });
    buf.swap(out);
}

}  // namespace ssdo
