// SPDX-License-Identifier: Apache-2.0
#include "filter/blur.h"

#include "core/parallel.h"

#include <algorithm>
#include <cmath>

namespace ssdo {

void geometry_blur(std::initializer_list<BlurLayer> layers, const Frame& frame, int radius, float depth_tolerance,
                   int nthreads)
{
    if (radius <= 0)
        return;
    std::vector<BlurLayer> todo;
    for (const BlurLayer& l : layers)
        if (l.buf && !l.buf->empty())
            todo.push_back(l);
    if (todo.empty())
        return;
    const int W = frame.width, H = frame.height;
    std::vector<std::vector<float>> outs;
    outs.reserve(todo.size());
    for (const BlurLayer& l : todo)
        outs.push_back(*l.buf);
    // Normal similarity: a hard gate at cos 25° keeps creases sharp; inside it the weight
    // is the cosine to the 8th power so that slightly tilted neighbours count less.
    const float cos_gate = 0.906f;
    const int window = (2 * radius + 1) * (2 * radius + 1);
    parallel_for_tiles(W, H, 32, nthreads, [&](const Tile& t) {
        // The weights depend on the geometry only: found once per pixel for every layer.
        std::vector<size_t> nb(static_cast<size_t>(window));
        std::vector<double> nw(static_cast<size_t>(window));
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x) {
                size_t c = size_t(y) * size_t(W) + size_t(x);
                if (!frame.valid[c])
                    continue;
                const float* pc = &frame.position[3 * c];
                const float* nc = &frame.normal[3 * c];
                float zc = std::fabs(pc[2]);
                float ztol = depth_tolerance * zc;
                size_t count = 0;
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
                        nb[count] = k;
                        nw[count] = w;
                        ++count;
                        wsum += w;
                    }
                }
                if (!(wsum > 0))
                    continue;
                // Each channel sums its neighbours in window order, in double: the same
                // sums whichever layers are blurred together.
                for (size_t li = 0; li < todo.size(); ++li) {
                    const size_t ch = size_t(todo[li].channels);
                    const float* src = todo[li].buf->data();
                    float* dst = outs[li].data();
                    if (ch == 3) {  // the channels' sums side by side: three independent chains
                        double a0 = 0, a1 = 0, a2 = 0;
                        for (size_t m = 0; m < count; ++m) {
                            const float* v = &src[nb[m] * 3];
                            a0 += nw[m] * double(v[0]);
                            a1 += nw[m] * double(v[1]);
                            a2 += nw[m] * double(v[2]);
                        }
                        dst[c * 3] = float(a0 / wsum), dst[c * 3 + 1] = float(a1 / wsum), dst[c * 3 + 2] = float(a2 / wsum);
                        continue;
                    }
                    for (size_t cc = 0; cc < ch; ++cc) {
                        double acc = 0;
                        for (size_t m = 0; m < count; ++m)
                            acc += nw[m] * double(src[nb[m] * ch + cc]);
                        dst[c * ch + cc] = float(acc / wsum);
                    }
                }
            }
    });
    for (size_t li = 0; li < todo.size(); ++li)
        todo[li].buf->swap(outs[li]);
}

void geometry_blur(std::vector<float>& buf, int channels, const Frame& frame, int radius, float depth_tolerance,
                   int nthreads)
{
    geometry_blur({BlurLayer{&buf, channels}}, frame, radius, depth_tolerance, nthreads);
}

}  // namespace ssdo
