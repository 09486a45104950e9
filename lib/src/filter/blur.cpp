// SPDX-License-Identifier: Apache-2.0
#include "filter/blur.h"

#include "core/parallel.h"
#include "estimate/kernels.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

namespace ssdo {

namespace {

// Normal similarity: a hard gate at cos 25° keeps creases sharp; inside it the weight is
// the cosine to the 8th power so that slightly tilted neighbours count less.
constexpr float kCosGate = 0.906f;
constexpr int kTile = 32;
constexpr int kLanes = 4;  // pixels of a row at a time

// Four pixels of a row: GCC / Clang vector extensions, two SSE2 registers for the doubles
// (one AVX register in the AVX2 clone below). Per lane the same IEEE operations in the
// same order as one pixel at a time (no FMA in either target, so nothing is contracted).
typedef float F4 __attribute__((vector_size(16)));
typedef std::int32_t I4 __attribute__((vector_size(16)));
typedef double D4 __attribute__((vector_size(32)));
typedef std::int64_t L4 __attribute__((vector_size(32)));

inline F4 load4(const float* p)
{
    F4 v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

// A tile's geometry and the layers' values with a radius-wide apron, as contiguous
// planes: |z|, the normal, 1 where the pixel is valid and inside the image (else 0 and
// zeros), so that every window offset of every pixel reads in bounds and the loops have
// no branch. Rows are padded to whole groups of kLanes centres.
struct Apron {
    int x0 = 0, y0 = 0, w = 0, h = 0, r = 0;
    std::vector<float> z, nx, ny, nz, ok;

    void load(const Frame& f, const Tile& t, int radius, int padded_width)
    {
        r = radius;
        x0 = t.x0 - r, y0 = t.y0 - r;
        w = padded_width + 2 * r, h = t.y1 - t.y0 + 2 * r;
        const size_t n = size_t(w) * size_t(h);
        for (auto* v : {&z, &nx, &ny, &nz, &ok})
            v->assign(n, 0.0f);
        for_each_row(f, [&](size_t a, size_t k, int len) {
            for (int j = 0; j < len; ++j) {  // selects, not branches: the loop vectorises
                const size_t kk = k + size_t(j);
                const bool v = f.valid[kk] != 0;
                z[a + size_t(j)] = v ? std::fabs(f.position[3 * kk + 2]) : 0.0f;
                nx[a + size_t(j)] = v ? f.normal[3 * kk] : 0.0f;
                ny[a + size_t(j)] = v ? f.normal[3 * kk + 1] : 0.0f;
                nz[a + size_t(j)] = v ? f.normal[3 * kk + 2] : 0.0f;
                ok[a + size_t(j)] = v ? 1.0f : 0.0f;
            }
        });
    }
    // Channels c0 … c0 + nc − 1 (nc ≤ 3) of a ch-wide layer over the apron, plane by
    // plane, in double (each value is read by every pixel of its window: converted once),
    // 0 outside the image. Returns whether every value is finite.
    bool load_layer(const Frame& f, const float* src, int ch, int c0, int nc, std::vector<double>& out) const
    {
        const size_t n = size_t(w) * size_t(h);
        out.assign(n * size_t(nc), 0.0);
        double* p0 = out.data();
        bool finite = true;
        for_each_row(f, [&](size_t a, size_t k, int len) {
            const float* s = src + k * size_t(ch) + size_t(c0);
            for (int c = 0; c < nc; ++c)
                for (int j = 0; j < len; ++j) {
                    const float v = s[size_t(j) * size_t(ch) + size_t(c)];
                    p0[size_t(c) * n + a + size_t(j)] = double(v);
                    finite &= std::fabs(v) <= std::numeric_limits<float>::max();
                }
        });
        return finite;
    }
    // fn(apron index, frame index, length) for each apron row's run of pixels inside the image.
    template <class Fn>
    void for_each_row(const Frame& f, Fn&& fn) const
    {
        const int ax0 = std::max(0, -x0), ax1 = std::min(w, f.width - x0);
        if (ax0 >= ax1)
            return;
        for (int ay = std::max(0, -y0); ay < h && y0 + ay < f.height; ++ay)
            fn(size_t(ay) * size_t(w) + size_t(ax0), size_t(y0 + ay) * size_t(f.width) + size_t(x0 + ax0), ax1 - ax0);
    }
};

struct Job {
    const std::vector<BlurLayer>& layers;
    std::vector<std::vector<float>>& outs;
    const Frame& frame;
    int radius;
    float tol;
};

// One tile. For each row: every centre's weight for each window offset, in window order
// (0 where the neighbour does not count; one that counts weighs at least 0.906⁸ ≈ 0.45,
// or NaN / inf from unnormalised normals — never 0, so w ≠ 0 says it counts), and their
// sum; then each channel's weighted sum in window order, in double: the same sums
// whichever layers are blurred together. The comparisons are written so that a NaN passes
// them as it would a "skip if" test.
template <int Variant>  // one instantiation per target (below)
inline void blur_tile(const Job& job, const Tile& t)
{
    const Frame& f = job.frame;
    const int R = job.radius, side = 2 * R + 1, window = side * side;
    const int tw = t.x1 - t.x0, tw4 = (tw + kLanes - 1) / kLanes * kLanes;
    Apron ap;
    ap.load(f, t, R, tw4);
    const size_t n4 = static_cast<size_t>(tw4);
    std::vector<double> w(size_t(window) * n4), wsum(n4);
    std::vector<float> out(3 * n4);
    // Each layer over the apron, in groups of up to three channels summed side by side.
    const size_t plane_size = size_t(ap.w) * size_t(ap.h);
    std::vector<std::vector<double>> groups;
    std::vector<char> finite;
    for (const BlurLayer& l : job.layers)
        for (int c0 = 0; c0 < l.channels; c0 += 3) {
            groups.emplace_back();
            finite.push_back(ap.load_layer(f, l.buf->data(), l.channels, c0, std::min(3, l.channels - c0), groups.back()));
        }
    const F4 tol = F4{} + job.tol, gate = F4{} + kCosGate, zero = F4{};
    const I4 abs_mask = I4{} + 0x7fffffff;
    for (int y = t.y0; y < t.y1; ++y) {
        const size_t crow = size_t(y - ap.y0) * size_t(ap.w) + size_t(R);  // the row's first centre
        for (int i = 0; i < tw4; i += kLanes) {
            const size_t c = crow + size_t(i);
            const F4 zc = load4(&ap.z[c]), ncx = load4(&ap.nx[c]), ncy = load4(&ap.ny[c]), ncz = load4(&ap.nz[c]);
            const F4 ztol = tol * zc;
            D4 ws = D4{};
            for (int dy = -R, o = 0; dy <= R; ++dy)
                for (int dx = -R; dx <= R; ++dx, ++o) {
                    const size_t k = c + size_t(std::ptrdiff_t(dy) * ap.w + dx);
                    const F4 zk = load4(&ap.z[k]);
                    const F4 cs = ncx * load4(&ap.nx[k]) + ncy * load4(&ap.ny[k]) + ncz * load4(&ap.nz[k]);
                    const F4 diff = F4(I4(zk - zc) & abs_mask);
                    const I4 use = (load4(&ap.ok[k]) != zero) & ~(diff > ztol) & ~(cs < gate);
                    const F4 c2 = cs * cs, c4 = c2 * c2;
                    const D4 wi = __builtin_convertvector(c4 * c4, D4);
                    const L4 m = __builtin_convertvector(use, L4);
                    const D4 wo = m ? wi : D4{};
                    std::memcpy(&w[size_t(o) * n4 + size_t(i)], &wo, sizeof wo);
                    ws = m ? ws + wi : ws;
                }
            std::memcpy(&wsum[size_t(i)], &ws, sizeof ws);
        }
        size_t group = 0;
        for (size_t li = 0; li < job.layers.size(); ++li) {
            const int ch = job.layers[li].channels;
            for (int c0 = 0; c0 < ch; c0 += 3, ++group) {
                const int nc = std::min(3, ch - c0);
                const double* v0 = groups[group].data();
                const double* v1 = v0 + (nc > 1 ? plane_size : 0);
                const double* v2 = v0 + (nc > 2 ? 2 * plane_size : 0);
                // A neighbour that does not count weighs +0, and a + (+0 · v) = a for a
                // finite v (a is never −0): without a non-finite value the sums need no
                // select. With one, the select keeps it out.
                auto sums = [&](auto all_finite) {
                    for (int i = 0; i < tw4; i += kLanes) {
                        const size_t c = crow + size_t(i);
                        D4 a0 = D4{}, a1 = D4{}, a2 = D4{};
                        for (int dy = -R, o = 0; dy <= R; ++dy)
                            for (int dx = -R; dx <= R; ++dx, ++o) {
                                D4 wo;
                                std::memcpy(&wo, &w[size_t(o) * n4 + size_t(i)], sizeof wo);
                                const size_t k = c + size_t(std::ptrdiff_t(dy) * ap.w + dx);
                                auto add = [&](D4& acc_c, const double* v) {
                                    D4 x;
                                    std::memcpy(&x, &v[k], sizeof x);
                                    if constexpr (decltype(all_finite)::value)
                                        acc_c = acc_c + wo * x;
                                    else
                                        acc_c = wo != D4{} ? acc_c + wo * x : acc_c;
                                };
                                add(a0, v0);
                                if (nc > 1)
                                    add(a1, v1);
                                if (nc > 2)
                                    add(a2, v2);
                            }
                        // float(acc / wsum), four lanes at a time (a lane whose wsum is 0
                        // is not written).
                        D4 ws;
                        std::memcpy(&ws, &wsum[size_t(i)], sizeof ws);
                        const F4 q0 = __builtin_convertvector(a0 / ws, F4), q1 = __builtin_convertvector(a1 / ws, F4),
                                 q2 = __builtin_convertvector(a2 / ws, F4);
                        std::memcpy(&out[0 * n4 + size_t(i)], &q0, sizeof q0);
                        std::memcpy(&out[1 * n4 + size_t(i)], &q1, sizeof q1);
                        std::memcpy(&out[2 * n4 + size_t(i)], &q2, sizeof q2);
                    }
                };
                if (finite[group])
                    sums(std::true_type{});
                else
                    sums(std::false_type{});
                float* dst = job.outs[li].data();
                for (int i = 0; i < tw; ++i) {
                    const size_t k = size_t(y) * size_t(f.width) + size_t(t.x0 + i);
                    if (!f.valid[k] || !(wsum[size_t(i)] > 0))
                        continue;  // left as it is
                    for (int cc = 0; cc < nc; ++cc)
                        dst[k * size_t(ch) + size_t(c0 + cc)] = out[size_t(cc) * n4 + size_t(i)];
                }
            }
        }
    }
}

void blur_tile_generic(const Job& job, const Tile& t) { blur_tile<0>(job, t); }

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define SSDO_BLUR_AVX2 1
// The same tile compiled for AVX2 (four doubles a register): the same operations, the
// same bits (blur_test.cpp checks both against the definition).
__attribute__((target("avx2"), flatten)) void blur_tile_avx2(const Job& job, const Tile& t) { blur_tile<1>(job, t); }
#else
#define SSDO_BLUR_AVX2 0
#endif

}  // namespace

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
    std::vector<std::vector<float>> outs;
    outs.reserve(todo.size());
    for (const BlurLayer& l : todo)
        outs.push_back(*l.buf);
    const Job job{todo, outs, frame, radius, depth_tolerance};
#if SSDO_BLUR_AVX2
    const bool wide = detail::wide_kernels_active();
#else
    const bool wide = false;
#endif
    parallel_for_tiles(frame.width, frame.height, kTile, nthreads, [&](const Tile& t) {
#if SSDO_BLUR_AVX2
        if (wide)
            return blur_tile_avx2(job, t);
#endif
        blur_tile_generic(job, t);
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
