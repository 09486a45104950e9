// SPDX-License-Identifier: Apache-2.0
#include "filter/blur.h"

#include "core/huge_pages.h"
#include "core/parallel.h"
// The row kernels below also in AVX2, chosen at run time by the estimator's switch
// (core/simd.h says why the bits are the same).
#include "core/simd.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace ssdo {

namespace {

constexpr int kTile = 32;
// Normal similarity: a hard gate at cos 25° keeps creases sharp; inside it the weight is
// the cosine to the 8th power so that slightly tilted neighbours count less.
constexpr float kCosGate = 0.906f;

// Four lanes of the loops over a row's centres (GCC/Clang vector extensions: SSE2 on
// x86-64, plain code elsewhere). Every lane does the scalar definition's IEEE operations
// in its order (no FMA contraction at the project's flags), so the bits are the
// definition's. The sums are in float, as the definition's: a window's mean of at most
// 33² values is good to ~1e-6 of it, far below the estimates' noise.
typedef float F4 __attribute__((vector_size(16)));
typedef std::int32_t I4 __attribute__((vector_size(16)));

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

// A row of pixels' geometry planes (TilePlanes), from its first pixel.
struct RowGeometry {
    const float *az, *nx, *ny, *nz, *in;
};

// The window's weights for a row of centres, centre by centre (a lane group at a time):
// the centres' geometry is loaded once and each offset's neighbours are its planes
// shifted (shift[m]); per offset the weight, and with StoreMask its mask (only the
// masked channel sums read them), both 0 where the neighbour does not count, `row`
// apart; wsum gets the weights' sum, added in window order. nl is a multiple of the
// lanes.
template <bool StoreMask>
void weights_window(const RowGeometry& c, const std::ptrdiff_t* shift, int window, int nl, float depth_tolerance,
                    float* wk, std::int32_t* mk, size_t row, float* wsum)
{
    const F4 gate = {kCosGate, kCosGate, kCosGate, kCosGate}, tol = F4{1, 1, 1, 1} * depth_tolerance;
    for (int i = 0; i < nl; i += 4) {
        const F4 cx = load<F4>(c.nx + i), cy = load<F4>(c.ny + i), cz = load<F4>(c.nz + i), zc = load<F4>(c.az + i);
        F4 ws = {0, 0, 0, 0};
        for (int m = 0; m < window; ++m) {
            const std::ptrdiff_t k = shift[m] + i;
            const F4 cs = cx * load<F4>(c.nx + k) + cy * load<F4>(c.ny + k) + cz * load<F4>(c.nz + k);
            const F4 c2 = cs * cs, c4 = c2 * c2, w8 = c4 * c4;
            // Comparisons that are false for NaN: a NaN depth or cosine counts (its NaN
            // weight then leaves the centre as it is).
            const I4 counts = (load<F4>(c.in + k) != 0.0f) & ~(abs4(load<F4>(c.az + k) - zc) > tol * zc) & ~(cs < gate);
            const F4 wv = (F4)((I4)w8 & counts);
            const size_t o = size_t(m) * row + size_t(i);
            store(wk + o, wv);
            if constexpr (StoreMask)
                store(mk + o, counts);
            ws = ws + wv;
        }
        store(wsum + i, ws);
    }
}

// One channel over G lane groups of centres from centre i: q = (Σ over the window, in
// its order, of w·v where the neighbour counts) / wsum. G groups at once keep G sums in
// flight (one alone waits on each addition's latency); each lane's sum is the same.
// Masked: a neighbour that does not count adds +0 (a select), because its value may be
// NaN or ±inf. Unmasked, for planes whose values are all finite: it adds w·v with w = +0,
// which is ±0 and leaves the sum's bits as they were (a sum is never −0: see the caller),
// so both give the same bits there, and the unmasked loop reads no masks.
template <bool Masked, int G>
inline void channel_groups(const float* v, const std::ptrdiff_t* shift, int window, const float* wk,
                           const std::int32_t* mk, size_t row, const float* wsum, int i, float* q)
{
    F4 a[G];
    for (int g = 0; g < G; ++g)
        a[g] = F4{0, 0, 0, 0};
    for (int m = 0; m < window; ++m) {
        const size_t o = size_t(m) * row + size_t(i);
        const float* vm = v + shift[m] + i;
        for (int g = 0; g < G; ++g) {
            const F4 p = load<F4>(wk + o + size_t(4 * g)) * load<F4>(vm + 4 * g);
            if constexpr (Masked)
                a[g] += (F4)((I4)p & load<I4>(mk + o + size_t(4 * g)));
            else
                a[g] += p;
        }
    }
    for (int g = 0; g < G; ++g)
        store(q + i + 4 * g, a[g] / load<F4>(wsum + i + 4 * g));
}

// channel_groups over a row of nl centres (a multiple of the lanes): v is the channel's
// plane at the row's first centre; wk, mk: the weights and masks of each offset.
template <bool Masked>
void channel_window(const float* v, const std::ptrdiff_t* shift, int window, const float* wk, const std::int32_t* mk,
                    size_t row, const float* wsum, int nl, float* q)
{
    int i = 0;
    for (; i + 16 <= nl; i += 16)
        channel_groups<Masked, 4>(v, shift, window, wk, mk, row, wsum, i, q);
    for (; i < nl; i += 4)
        channel_groups<Masked, 1>(v, shift, window, wk, mk, row, wsum, i, q);
}

#if SSDO_AVX2
// weights_window and channel_window, eight centres a lane group.
template <bool StoreMask>
SSDO_TARGET_AVX2 void weights_window_avx2(const RowGeometry& c, const std::ptrdiff_t* shift, int window, int nl,
                                          float depth_tolerance, float* wk, std::int32_t* mk, size_t row, float* wsum)
{
    const __m256 gate = _mm256_set1_ps(kCosGate), tol = _mm256_set1_ps(depth_tolerance), zero = _mm256_setzero_ps();
    const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    for (int i = 0; i < nl; i += 8) {
        const __m256 cx = _mm256_loadu_ps(c.nx + i), cy = _mm256_loadu_ps(c.ny + i), cz = _mm256_loadu_ps(c.nz + i);
        const __m256 zc = _mm256_loadu_ps(c.az + i), tz = _mm256_mul_ps(tol, zc);
        __m256 ws = zero;
        for (int m = 0; m < window; ++m) {
            const std::ptrdiff_t k = shift[m] + i;
            const __m256 cs = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(cx, _mm256_loadu_ps(c.nx + k)),
                                                          _mm256_mul_ps(cy, _mm256_loadu_ps(c.ny + k))),
                                            _mm256_mul_ps(cz, _mm256_loadu_ps(c.nz + k)));
            const __m256 c2 = _mm256_mul_ps(cs, cs), c4 = _mm256_mul_ps(c2, c2), w8 = _mm256_mul_ps(c4, c4);
            const __m256 far =
                _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(_mm256_loadu_ps(c.az + k), zc), abs_mask), tz, _CMP_GT_OQ);
            const __m256 tilted = _mm256_cmp_ps(cs, gate, _CMP_LT_OQ);
            const __m256 in = _mm256_cmp_ps(_mm256_loadu_ps(c.in + k), zero, _CMP_NEQ_UQ);
            const __m256 counts = _mm256_andnot_ps(tilted, _mm256_andnot_ps(far, in));
            const __m256 wv = _mm256_and_ps(w8, counts);
            const size_t o = size_t(m) * row + size_t(i);
            _mm256_storeu_ps(wk + o, wv);
            if constexpr (StoreMask)
                _mm256_storeu_ps(reinterpret_cast<float*>(mk + o), counts);
            ws = _mm256_add_ps(ws, wv);
        }
        _mm256_storeu_ps(wsum + i, ws);
    }
}

template <bool Masked, int G>
SSDO_TARGET_AVX2 inline void channel_groups_avx2(const float* v, const std::ptrdiff_t* shift, int window,
                                                 const float* wk, const std::int32_t* mk, size_t row,
                                                 const float* wsum, int i, float* q)
{
    __m256 a[G];
    for (int g = 0; g < G; ++g)
        a[g] = _mm256_setzero_ps();
    for (int m = 0; m < window; ++m) {
        const size_t o = size_t(m) * row + size_t(i);
        const float* vm = v + shift[m] + i;
        for (int g = 0; g < G; ++g) {
            __m256 p = _mm256_mul_ps(_mm256_loadu_ps(wk + o + size_t(8 * g)), _mm256_loadu_ps(vm + 8 * g));
            if constexpr (Masked)
                p = _mm256_and_ps(p, _mm256_loadu_ps(reinterpret_cast<const float*>(mk + o + size_t(8 * g))));
            a[g] = _mm256_add_ps(a[g], p);
        }
    }
    for (int g = 0; g < G; ++g)
        _mm256_storeu_ps(q + i + 8 * g, _mm256_div_ps(a[g], _mm256_loadu_ps(wsum + i + 8 * g)));
}

template <bool Masked>
SSDO_TARGET_AVX2 void channel_window_avx2(const float* v, const std::ptrdiff_t* shift, int window, const float* wk,
                                          const std::int32_t* mk, size_t row, const float* wsum, int nl, float* q)
{
    int i = 0;
    for (; i + 32 <= nl; i += 32)
        channel_groups_avx2<Masked, 4>(v, shift, window, wk, mk, row, wsum, i, q);
    for (; i < nl; i += 8)
        channel_groups_avx2<Masked, 1>(v, shift, window, wk, mk, row, wsum, i, q);
}
#endif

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
        outs.push_back(detail::copy_huge(*l.buf));  // on huge pages, as compute() makes its layers
    // The row kernels, chosen once: AVX2 ones when the CPU has them, else SSE2; masked
    // or not by the tile's values (below).
    const bool wide = SSDO_AVX2 && detail::wide_kernels_active();
    auto weights_masked = weights_window<true>, weights_unmasked = weights_window<false>;
    auto channel_masked = channel_window<true>, channel_unmasked = channel_window<false>;
#if SSDO_AVX2
    if (wide)
        weights_masked = weights_window_avx2<true>, weights_unmasked = weights_window_avx2<false>,
        channel_masked = channel_window_avx2<true>, channel_unmasked = channel_window_avx2<false>;
#endif
    parallel_for_tiles(W, H, kTile, nthreads, [&](const Tile& t) {
        bool any = false;
        for (int y = t.y0; y < t.y1 && !any; ++y)
            for (int x = t.x0; x < t.x1 && !any; ++x)
                any = frame.valid[size_t(y) * size_t(W) + size_t(x)] != 0;
        if (!any)
            return;  // the sky: every pixel keeps its value
        // Centres padded to whole lanes (8 with the AVX2 kernels, else 4).
        const int lanes = wide ? 8 : 4;
        const int n = t.x1 - t.x0, nl = (n + lanes - 1) / lanes * lanes;
        const int rows = t.y1 - t.y0 + 2 * radius;
        TilePlanes p;
        p.x0 = t.x0 - radius, p.y0 = t.y0 - radius;
        p.cols = nl + 2 * radius;
        const size_t ps = p.plane_size(rows);
        for (auto* v : {&p.az, &p.nx, &p.ny, &p.nz, &p.in})
            v->assign(ps, 0.0f);
        p.values.assign(ps * channels, 0.0f);
        std::uint32_t bad = 0;  // 1 once a value copied into the planes is NaN or ±inf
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
            // The layers' values, deinterleaved (a layer's channels in one pass over its
            // row), noting whether any is NaN or ±inf: all exponent bits set.
            size_t c = 0;
            for (const BlurLayer& b : todo) {
                const size_t ch = size_t(b.channels);
                const float* src = b.buf->data() + k0 * ch;
                const int nx = xb - xa;
                // width: the channels as a constant the loop unrolls by (1 and 3, the
                // layers' widths), or 0 for any other (then ch).
                auto copy = [&](auto width) {
                    const size_t C = decltype(width)::value ? decltype(width)::value : ch;
                    for (int x = 0; x < nx; ++x)
                        for (size_t cc = 0; cc < C; ++cc) {
                            std::uint32_t bits;
                            std::memcpy(&bits, &src[size_t(x) * C + cc], sizeof bits);
                            std::memcpy(&p.values[(c + cc) * ps + l0 + size_t(x)], &bits, sizeof bits);
                            bad |= std::uint32_t((bits & 0x7f800000u) == 0x7f800000u);
                        }
                };
                if (ch == 1)
                    copy(std::integral_constant<size_t, 1>{});
                else if (ch == 3)
                    copy(std::integral_constant<size_t, 3>{});
                else
                    copy(std::integral_constant<size_t, 0>{});
                c += ch;
            }
        }
        // The masked sums where some value in the planes is NaN or ±inf (channel_groups);
        // only they read the masks, so only then are the masks stored.
        const auto weights = bad != 0 ? weights_masked : weights_unmasked;
        const auto channel = bad != 0 ? channel_masked : channel_unmasked;
        // The window's offsets in window order (dy, then dx): their plane shifts, and per
        // offset and centre (a row, padded to whole lanes) the weight and, for the masked
        // sums only, its mask, both 0 where the neighbour does not count.
        const int window = (2 * radius + 1) * (2 * radius + 1);
        std::vector<std::ptrdiff_t> shift;
        for (int dy = -radius; dy <= radius; ++dy)
            for (int dx = -radius; dx <= radius; ++dx)
                shift.push_back(std::ptrdiff_t(dy) * p.cols + dx);
        const size_t row = size_t(nl);
        std::vector<float> wk(size_t(window) * row), wsum(row), q(row);
        std::vector<std::int32_t> mk(bad != 0 ? size_t(window) * row : 0);
        for (int y = t.y0; y < t.y1; ++y) {
            const size_t c0 = p.at(t.x0, y);
            const float* cin = &p.in[c0];
            bool row_any = false;
            for (int i = 0; i < n && !row_any; ++i)
                row_any = cin[i] != 0.0f;
            if (!row_any)
                continue;
            // Every sum below is taken over the neighbours in window order, the order the
            // definition (blur.h) takes them in. A neighbour that does not count adds +0,
            // which leaves a sum as it was: no sum is ever −0 (they start at +0, and
            // x + (−x) is +0), and NaN and ±inf stay themselves.
            const RowGeometry centre{&p.az[c0], &p.nx[c0], &p.ny[c0], &p.nz[c0], &p.in[c0]};
            weights(centre, shift.data(), window, nl, depth_tolerance, wk.data(), mk.data(), row, wsum.data());
            // Each channel: Σ / wsum, kept where the centre is valid and something
            // weighs (else the copy's value stays).
            size_t c = 0;
            for (size_t li = 0; li < todo.size(); ++li) {
                const size_t ch = size_t(todo[li].channels);
                float* dst = outs[li].data() + (size_t(y) * size_t(W) + size_t(t.x0)) * ch;
                for (size_t cc = 0; cc < ch; ++cc, ++c) {
                    channel(&p.values[c * ps + c0], shift.data(), window, wk.data(), mk.data(), row, wsum.data(), nl,
                            q.data());
                    for (int i = 0; i < n; ++i)
                        if (cin[i] != 0.0f && wsum[size_t(i)] > 0)
                            dst[size_t(i) * ch + cc] = q[size_t(i)];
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
