// SPDX-License-Identifier: Apache-2.0
#include "filter/blur.h"

#include "core/parallel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace ssdo {

namespace {

constexpr int kTile = 32;
// Normal similarity: a hard gate at cos 25° keeps creases sharp; inside it the weight is
// the cosine to the 8th power so that slightly tilted neighbours count less.
constexpr float kCosGate = 0.906f;

// Four lanes of the loops over a row's centres (GCC/Clang vector extensions: SSE2 on
// x86-64, plain code elsewhere). Every lane does the scalar definition's IEEE operations
// in its order (no FMA contraction at the project's flags), so the bits are the
// definition's.
typedef float F4 __attribute__((vector_size(16)));
typedef std::int32_t I4 __attribute__((vector_size(16)));
typedef float F2 __attribute__((vector_size(8)));
typedef double D2 __attribute__((vector_size(16)));
typedef std::int64_t L2 __attribute__((vector_size(16)));

template <class V, class T>
inline V load(const T* p)
{
    V v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
template <class V, class T>
inline void store(T* p, V v)
{
    std::memcpy(p, &v, sizeof v);
}
// Lanes 0–1 and 2–3 of a float vector, in double (the generic form compiles to scalar
// conversions: SSE2 has the vector one).
#if defined(__SSE2__)
inline D2 low_d(F4 v) { return (D2)_mm_cvtps_pd((__m128)v); }
inline D2 high_d(F4 v) { return (D2)_mm_cvtps_pd(_mm_movehl_ps((__m128)v, (__m128)v)); }
#else
inline D2 low_d(F4 v) { return __builtin_convertvector(__builtin_shufflevector(v, v, 0, 1), D2); }
inline D2 high_d(F4 v) { return __builtin_convertvector(__builtin_shufflevector(v, v, 2, 3), D2); }
#endif
inline F4 abs4(F4 v) { return (F4)((I4)v & I4{0x7fffffff, 0x7fffffff, 0x7fffffff, 0x7fffffff}); }

// One tile with its halo of `radius` pixels, as planes: the geometry the weights need
// and every channel to blur. A window offset is then the same shift of each plane for a
// whole row of centres. Columns and rows outside the image are zero, with `in` 0 there
// and at invalid pixels: the neighbours the definition never counts.
struct TilePlanes {
    int x0 = 0, y0 = 0;  // the halo's first pixel
    int cols = 0;        // plane row length: the centres rounded up to lanes, plus the halo
    std::vector<float> az, nx, ny, nz, in;
    std::vector<float> values;  // channel c's plane at c · plane_size()

    size_t plane_size(int rows) const { return size_t(cols) * size_t(rows); }
    size_t at(int x, int y) const { return size_t(y - y0) * size_t(cols) + size_t(x - x0); }
};

}  // namespace

void geometry_blur(std::initializer_list<BlurLayer> layers, const Frame& frame, int radius, float depth_tolerance,
                   int nthreads)
{
    if (radius <= 0)
        return;
    std::vector<BlurLayer> todo;
    size_t channels = 0;
    for (const BlurLayer& l : layers)
        if (l.buf && !l.buf->empty()) {
            todo.push_back(l);
            channels += size_t(l.channels);
        }
    if (todo.empty())
        return;
    const int W = frame.width, H = frame.height;
    std::vector<std::vector<float>> outs;  // copies: invalid pixels, and those nothing weighs, keep their values
    outs.reserve(todo.size());
    for (const BlurLayer& l : todo)
        outs.push_back(*l.buf);
    parallel_for_tiles(W, H, kTile, nthreads, [&](const Tile& t) {
        bool any = false;
        for (int y = t.y0; y < t.y1 && !any; ++y)
            for (int x = t.x0; x < t.x1 && !any; ++x)
                any = frame.valid[size_t(y) * size_t(W) + size_t(x)] != 0;
        if (!any)
            return;  // the sky: every pixel keeps its value
        const int n = t.x1 - t.x0, n4 = (n + 3) / 4 * 4;
        const int rows = t.y1 - t.y0 + 2 * radius;
        TilePlanes p;
        p.x0 = t.x0 - radius, p.y0 = t.y0 - radius;
        p.cols = n4 + 2 * radius;
        const size_t ps = p.plane_size(rows);
        for (auto* v : {&p.az, &p.nx, &p.ny, &p.nz, &p.in})
            v->assign(ps, 0.0f);
        p.values.assign(ps * channels, 0.0f);
        for (int j = 0; j < rows; ++j) {
            const int y = p.y0 + j;
            if (y < 0 || y >= H)
                continue;
            const int xa = std::max(0, p.x0), xb = std::min(W, p.x0 + p.cols);
            const size_t k0 = size_t(y) * size_t(W) + size_t(xa), l0 = p.at(xa, y);  // of the first column
            for (int x = 0; x < xb - xa; ++x) {
                const size_t k = k0 + size_t(x), l = l0 + size_t(x);
                if (!frame.valid[k])
                    continue;
                p.in[l] = 1.0f;
                p.az[l] = std::fabs(frame.position[3 * k + 2]);
                p.nx[l] = frame.normal[3 * k], p.ny[l] = frame.normal[3 * k + 1], p.nz[l] = frame.normal[3 * k + 2];
            }
            size_t c = 0;
            for (const BlurLayer& b : todo) {
                const size_t ch = size_t(b.channels);
                const float* src = b.buf->data();
                for (size_t cc = 0; cc < ch; ++cc, ++c) {
                    float* dst = &p.values[c * ps + l0];
                    for (int x = 0; x < xb - xa; ++x)
                        dst[x] = src[(k0 + size_t(x)) * ch + cc];
                }
            }
        }
        // The window's offsets in window order (dy, then dx): their plane shifts, and per
        // offset and centre (a row, padded to whole lanes) the weight in double and its
        // mask, both 0 where the neighbour does not count.
        const int window = (2 * radius + 1) * (2 * radius + 1);
        std::vector<std::ptrdiff_t> shift;
        for (int dy = -radius; dy <= radius; ++dy)
            for (int dx = -radius; dx <= radius; ++dx)
                shift.push_back(std::ptrdiff_t(dy) * p.cols + dx);
        const size_t row = size_t(n4);
        std::vector<double> wk(size_t(window) * row), wsum(row);
        std::vector<std::int64_t> mk(size_t(window) * row);
        const F4 gate = {kCosGate, kCosGate, kCosGate, kCosGate}, tol = F4{1, 1, 1, 1} * depth_tolerance;
        for (int y = t.y0; y < t.y1; ++y) {
            const size_t c0 = p.at(t.x0, y);
            const float *caz = &p.az[c0], *cnx = &p.nx[c0], *cny = &p.ny[c0], *cnz = &p.nz[c0], *cin = &p.in[c0];
            bool row_any = false;
            for (int i = 0; i < n && !row_any; ++i)
                row_any = cin[i] != 0.0f;
            if (!row_any)
                continue;
            // Every sum below is taken over the neighbours in window order, the order the
            // definition (blur.h) takes them in. A neighbour that does not count adds +0,
            // which leaves a sum as it was: no sum is ever −0 (they start at +0, and
            // x + (−x) is +0), and NaN and ±inf stay themselves.
            std::fill(wsum.begin(), wsum.end(), 0.0);
            for (int m = 0; m < window; ++m) {
                const size_t k0 = size_t(std::ptrdiff_t(c0) + shift[size_t(m)]);
                const float *kaz = &p.az[k0], *knx = &p.nx[k0], *kny = &p.ny[k0], *knz = &p.nz[k0], *kin = &p.in[k0];
                double* w = &wk[size_t(m) * row];
                std::int64_t* mask = &mk[size_t(m) * row];
                for (int i = 0; i < n4; i += 4) {
                    const F4 cs = load<F4>(cnx + i) * load<F4>(knx + i) + load<F4>(cny + i) * load<F4>(kny + i) +
                                  load<F4>(cnz + i) * load<F4>(knz + i);
                    const F4 c2 = cs * cs, c4 = c2 * c2, w8 = c4 * c4;
                    // Comparisons that are false for NaN: a NaN depth or cosine counts (its
                    // NaN weight then leaves the centre as it is).
                    const F4 zc = load<F4>(caz + i);
                    const I4 counts = (load<F4>(kin + i) != 0.0f) & ~(abs4(load<F4>(kaz + i) - zc) > tol * zc) & ~(cs < gate);
                    const L2 m0 = __builtin_convertvector(__builtin_shufflevector(counts, counts, 0, 1), L2);
                    const L2 m1 = __builtin_convertvector(__builtin_shufflevector(counts, counts, 2, 3), L2);
                    const D2 w0 = (D2)((L2)low_d(w8) & m0), w1 = (D2)((L2)high_d(w8) & m1);
                    store(w + i, w0), store(w + i + 2, w1);
                    store(mask + i, m0), store(mask + i + 2, m1);
                    store(&wsum[size_t(i)], load<D2>(&wsum[size_t(i)]) + w0);
                    store(&wsum[size_t(i) + 2], load<D2>(&wsum[size_t(i) + 2]) + w1);
                }
            }
            // Each channel: four centres at a time, their sums in registers over the window.
            size_t c = 0;
            for (size_t li = 0; li < todo.size(); ++li) {
                const size_t ch = size_t(todo[li].channels);
                float* dst = outs[li].data() + (size_t(y) * size_t(W) + size_t(t.x0)) * ch;
                for (size_t cc = 0; cc < ch; ++cc, ++c) {
                    const float* v = &p.values[c * ps + c0];
                    for (int i = 0; i < n4; i += 4) {
                        D2 a0 = {0, 0}, a1 = {0, 0};
                        for (int m = 0; m < window; ++m) {
                            const size_t o = size_t(m) * row + size_t(i);
                            const F4 x = load<F4>(v + shift[size_t(m)] + i);
                            // A select, not w·v: a value that does not count may be NaN.
                            a0 += (D2)((L2)(load<D2>(&wk[o]) * low_d(x)) & load<L2>(&mk[o]));
                            a1 += (D2)((L2)(load<D2>(&wk[o + 2]) * high_d(x)) & load<L2>(&mk[o + 2]));
                        }
                        // float(a / wsum) lane by lane; kept where the centre is valid and
                        // something weighs (else the copy's value stays).
                        const D2 q0 = a0 / load<D2>(&wsum[size_t(i)]), q1 = a1 / load<D2>(&wsum[size_t(i) + 2]);
                        const double q[4] = {q0[0], q0[1], q1[0], q1[1]};
                        for (int l = 0; l < 4 && i + l < n; ++l)
                            if (cin[i + l] != 0.0f && wsum[size_t(i + l)] > 0)
                                dst[size_t(i + l) * ch + cc] = float(q[l]);
                    }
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
