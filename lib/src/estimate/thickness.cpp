// SPDX-License-Identifier: Apache-2.0
// The thickness prior of the depth-buffer occluders (thickness.h; docs/thickness.md).
#include "estimate/thickness.h"

#include "core/parallel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ssdo {
namespace detail {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// One row or column of the frame: pixel k is index base + k·stride. z is the frame's
// camera depth, NaN where the pixel is background (so "valid" is z == z).
struct Line {
    const Frame& f;
    const float* z;
    size_t base, stride;
    int count;
    size_t at(int k) const { return base + size_t(k) * stride; }
    float depth(int k) const { return z[at(k)]; }
    bool valid(int k) const { return z[at(k)] == z[at(k)]; }
    float dist2(int a, int b) const
    {
        const float* pa = &f.position[3 * at(a)];
        const float* pb = &f.position[3 * at(b)];
        const float dx = pb[0] - pa[0], dy = pb[1] - pa[1], dz = pb[2] - pa[2];
        return dx * dx + dy * dy + dz * dz;
    }
};

// Neighbours a and b lie on one surface unless the depth jumps between them by more
// than kThicknessEdgeJump of the nearer one. (A surface seen at a grazing angle can
// step by more than that between pixels; such a false edge only ever makes the nearer
// side look like a silhouette and the farther side hidden, so a receding surface keeps
// one open end and stays thick. Only a run that is nearer than both of its neighbours —
// a local minimum of the depth, which is what a thin thing in front of a background
// is — gets a finite width.)
inline bool continuous(float da, float db)
{
    return std::fabs(db - da) <= kThicknessEdgeJump * std::min(da, db);
}

// Writes, for every foreground pixel of the line, the width of its surface along the
// line (+inf where an end is unknown or farther than `reach` from the pixel, in 3D),
// through out(i, width). The reach keeps the model local: a pixel's width depends only
// on the pixels within `reach` of it (and the one beyond each end), so a crop of a frame
// gets the full frame's widths wherever that neighbourhood lies inside the crop.
template <class Out>
void line_widths(const Line& L, float reach, Out&& out)
{
    const float reach2 = reach * reach;
    int k = 0;
    while (k < L.count) {
        if (!L.valid(k)) {
            ++k;
            continue;
        }
        const int s = k;
        float zk = L.depth(k);
        while (k + 1 < L.count) {
            const float zn = L.depth(k + 1);  // NaN (background) is never continuous
            if (!continuous(zk, zn))
                break;
            zk = zn;
            ++k;
        }
        const int e = k;
        // An end is a silhouette where the pixel beyond is background or farther; the
        // frame's edge and a nearer pixel (the surface goes on behind it) are unknown ends.
        const bool closed_s = s > 0 && !(L.depth(s - 1) <= L.depth(s));
        const bool closed_e = e + 1 < L.count && !(L.depth(e + 1) <= L.depth(e));
        if (!(closed_s && closed_e)) {
            for (int j = s; j <= e; ++j)
                out(L.at(j), kInf);
        } else {
            const float w = std::sqrt(L.dist2(s, e));
            for (int j = s; j <= e; ++j)
                out(L.at(j), L.dist2(s, j) <= reach2 && L.dist2(j, e) <= reach2 ? w : kInf);
        }
        k = e + 1;
    }
}

}  // namespace

void infer_thickness(std::vector<float>& dst, const Frame& frame, float constant, float cap, int nthreads)
{
    const int W = frame.width, H = frame.height;
    const size_t n = frame.pixels();
    dst.assign(n, 0.0f);
    if (constant > 0) {
        for (size_t i = 0; i < n; ++i)
            if (frame.valid[i])
                dst[i] = constant;
        return;
    }
    const bool ortho = frame.camera.projection == Camera::Projection::Orthographic;
    const float inv_fx = float(1.0 / frame.camera.fx), inv_fy = float(1.0 / frame.camera.fy);
    // The depths, packed (4 bytes a pixel instead of a position and a flag: the column
    // pass strides through them).
    std::vector<float> z(n);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
        for (size_t i = size_t(y0) * size_t(W); i < size_t(y1) * size_t(W); ++i)
            z[i] = frame.valid[i] ? -frame.position[3 * i + 2] : nan;
    });
    // A pixel's footprint on a surface facing the camera, along x and y.
    auto footprint = [&](size_t i, float inv_f) { return ortho ? inv_f : z[i] * inv_f; };

    // Rows: the row's width plus the pixel's footprint along x.
    parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y)
            line_widths(Line{frame, z.data(), size_t(y) * size_t(W), 1, W}, cap,
                        [&](size_t i, float w) { dst[i] = w + footprint(i, inv_fx); });
    });
    // Columns: the smaller of the two, clamped to [footprint, cap]. Each column is read
    // and written by one job only; jobs take 16 adjacent columns (a cache line of z and
    // dst a row), so that a column's strided walk finds the lines its neighbours loaded.
    constexpr int kBlock = 16;
    parallel_for((W + kBlock - 1) / kBlock, std::max(1, row_grain(H * kBlock)), nthreads, [&](int b0, int b1) {
        for (int x = b0 * kBlock; x < std::min(W, b1 * kBlock); ++x)
            line_widths(Line{frame, z.data(), size_t(x), size_t(W), H}, cap, [&](size_t i, float w) {
                const float fpx = footprint(i, inv_fx), fpy = footprint(i, inv_fy);
                const float t = std::min(dst[i], w + fpy);
                dst[i] = std::min(cap, std::max(std::min(fpx, fpy), t));
            });
    });
}

}  // namespace detail
}  // namespace ssdo
