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
// Cosines between the normals at a silhouette end and two pixels inside it: above kFlat
// the surface is flat up to its edge, from kCurved down to kCrease it turns as a smooth
// rim does, below kCrease it is a crease between two flat faces (a box's corner).
constexpr float kFlat = 0.9999f, kCurved = 0.99f, kCrease = 0.8f;
// |cos| between the normal and the view at a silhouette end: below kRim the end is a
// rim (the view grazes it), above kGrazing a face seen at an angle.
constexpr float kRim = 0.2f, kGrazing = 0.5f;
// A surface beyond a silhouette is continued behind the run only where the view ray
// meets its tangent plane at more than this |cos|.
constexpr float kHiddenGraze = 0.1f;
// ... only a surface at least this fraction of the cap thick (a broad one: a wall, a
// floor, not another thin thing), and read this many pixels past the silhouette (a
// renderer's filtered edge pixel blends both sides).
constexpr float kBroad = 0.999f;
constexpr int kHiddenSkip = 2;

// One row or column of the frame: pixel k is index base + k·stride. z is the frame's
// camera depth, NaN where the pixel is background (so "valid" is z == z).
struct Line {
    const Frame& f;
    const float* z;
    size_t base, stride;
    int count;
    bool ortho;
    size_t at(int k) const { return base + size_t(k) * stride; }
    float depth(int k) const { return z[at(k)]; }
    bool valid(int k) const { return z[at(k)] == z[at(k)]; }
    bool untrusted(int k) const { return !f.untrusted.empty() && f.untrusted[at(k)]; }
    // The unit direction of pixel k's view ray (from the camera through its point).
    void view_dir(int k, float v[3]) const
    {
        v[0] = 0.0f, v[1] = 0.0f, v[2] = -1.0f;
        if (!ortho) {
            const float* p = &f.position[3 * at(k)];
            const float len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            v[0] = p[0] / len, v[1] = p[1] / len, v[2] = p[2] / len;
        }
    }
    float dist2(int a, int b) const
    {
        const float* pa = &f.position[3 * at(a)];
        const float* pb = &f.position[3 * at(b)];
        const float dx = pb[0] - pa[0], dy = pb[1] - pa[1], dz = pb[2] - pa[2];
        return dx * dx + dy * dy + dz * dz;
    }
    // The camera depth at which pixel j's view ray meets the tangent plane of pixel b
    // (a surface beyond a silhouette of j's run, taken to go on behind it); +inf where
    // the ray meets it at a grazing angle, not behind j's own surface, or b is farther
    // than `reach` from j.
    float hidden_plane(int j, int b, float reach2) const
    {
        if (!valid(b) || dist2(j, b) > reach2)
            return kInf;
        const float* pj = &f.position[3 * at(j)];
        const float* pb = &f.position[3 * at(b)];
        const float* nb = &f.normal[3 * at(b)];
        const float nd = nb[0] * pb[0] + nb[1] * pb[1] + nb[2] * pb[2];
        float depth, cosv;
        if (ortho) {
            cosv = -nb[2];
            depth = (nd - nb[0] * pj[0] - nb[1] * pj[1]) / -nb[2];
        } else {
            const float len = std::sqrt(pj[0] * pj[0] + pj[1] * pj[1] + pj[2] * pj[2]);
            const float nv = (nb[0] * pj[0] + nb[1] * pj[1] + nb[2] * pj[2]) / len;
            cosv = nv;
            depth = nd / nv * (-pj[2] / len);
        }
        // Nearer than an edge's jump behind j it would be j's own surface going on.
        if (!(std::fabs(cosv) > kHiddenGraze) || !(depth > this->depth(j) * (1.0f + kThicknessEdgeJump)))
            return kInf;
        return depth;
    }
    // How deep (in camera depth) pixel j's view ray runs inside the solid before it
    // leaves through the hidden face that starts at the silhouette end e. A flat face
    // that ends at e (the normal at e and two pixels inside it, `inner`, agree) is a
    // box's: its hidden face is taken to be the plane through e's point perpendicular
    // to e's surface, across the line from j to e (a box's back face behind the edge of
    // its top). A surface that turns smoothly towards the view at e (a sphere's or a
    // pole's rim) has no such face: +inf, as where the ray never meets the plane.
    float behind_edge(int j, int e, int inner) const
    {
        const float* pj = &f.position[3 * at(j)];
        const float* pe = &f.position[3 * at(e)];
        const float* ne = &f.normal[3 * at(e)];
        float d[3] = {pe[0] - pj[0], pe[1] - pj[1], pe[2] - pj[2]};
        const float dn = d[0] * ne[0] + d[1] * ne[1] + d[2] * ne[2];
        float m[3] = {d[0] - dn * ne[0], d[1] - dn * ne[1], d[2] - dn * ne[2]};  // outward, in e's surface
        const float dm = d[0] * m[0] + d[1] * m[1] + d[2] * m[2];                 // = |m|², the distance · |m|
        // The view ray's direction v (unit; −v_z is its depth per unit length).
        float v[3];
        view_dir(j, v);
        const float vm = v[0] * m[0] + v[1] * m[1] + v[2] * m[2];
        if (!(vm > 1e-3f * std::sqrt(dm)))
            return kInf;
        // How much e is a smooth rim: the normal turns a little (not flat, not a crease
        // between two faces) and the view grazes it. Between the ramps the bound fades out.
        const float* ni = &f.normal[3 * at(inner)];
        const float c = ne[0] * ni[0] + ne[1] * ni[1] + ne[2] * ni[2];
        float ve[3];
        view_dir(e, ve);
        const float cos_view = std::fabs(ne[0] * ve[0] + ne[1] * ve[1] + ne[2] * ve[2]);
        const float turn = std::clamp((kFlat - c) / (kFlat - kCurved), 0.0f, 1.0f) *
                           std::clamp((c - kCrease) / (kCurved - kCrease), 0.0f, 1.0f) *
                           std::clamp((kGrazing - cos_view) / (kGrazing - kRim), 0.0f, 1.0f);
        return turn >= 1.0f ? kInf : dm / vm * -v[2] / (1.0f - turn);
    }
};

// Neighbours a and b lie on one surface unless the depth jumps between them by more
// than kThicknessEdgeJump of the nearer one. (A surface seen at a grazing angle can
// step by more than that between pixels; such a false edge only ever makes the nearer
// side look like a silhouette and the farther side hidden, so a receding surface keeps
// one open end and stays thick. Only a run that is nearer than both of its neighbours —
// a local minimum of the depth, which is what a thin thing in front of a background
// is — gets a finite width.) Two trusted pixels `pixels` apart (untrusted ones between
// them) may step by that many times as much.
inline bool continuous(float da, float db, int pixels = 1)
{
    return std::fabs(db - da) <= float(pixels) * kThicknessEdgeJump * std::min(da, db);
}

// Calls run(s, e, closed_s, closed_e, first_s, first_e) for every run of one surface along
// the line (pixels s…e, continuous depth), with whether each end is a silhouette: the pixel beyond is
// background or farther. The frame's edge and a nearer pixel (the surface goes on behind
// it) are unknown ends. Untrusted pixels (Frame::untrusted) are background to the
// estimate but not known to be empty: an end is classified by the first trusted pixel
// past them (first_s, first_e).
template <class Run>
void for_each_run(const Line& L, Run&& run)
{
    int k = 0;
    while (k < L.count) {
        if (!L.valid(k)) {
            ++k;
            continue;
        }
        const int s = k;
        float zk = L.depth(k);
        // be: the first trusted pixel past the run's last one (L.count: the frame's edge).
        // Untrusted pixels between two continuous trusted ones are a hole in one surface,
        // not two silhouettes: the run goes on across them (dense garbage would otherwise
        // cut broad surfaces into thin runs). NaN (background) is never continuous.
        int be = k + 1;
        for (;;) {
            while (be < L.count && L.untrusted(be))
                ++be;
            if (be == L.count || !continuous(zk, L.depth(be), be - k))
                break;
            zk = L.depth(be);
            k = be++;
        }
        const int e = k;
        // Untrusted pixels beyond an end are passed over: the end is what the first
        // trusted pixel past them makes it (the frame's edge: unknown).
        int bs = s - 1;
        while (bs >= 0 && L.untrusted(bs))
            --bs;
        run(s, e, bs >= 0 && !(L.depth(bs) <= L.depth(s)), be < L.count && !(L.depth(be) <= L.depth(e)), bs, be);
        k = e + 1;
    }
}

// Writes, for every foreground pixel of the line, through out(i, width, bound): the width
// of its surface along the line (+inf where an end is unknown or farther than `reach`
// from the pixel, in 3D), and how deep its view ray runs inside the solid before the
// hidden face behind a silhouette end within `reach` (behind_edge; +inf where none).
// The reach keeps the model local: a pixel's values depend only on the pixels within
// `reach` of it (and the one beyond each end), so a crop of a frame gets the full
// frame's values wherever that neighbourhood lies inside the crop.
template <class Out>
void line_widths(const Line& L, float reach, Out&& out)
{
    const float reach2 = reach * reach;
    for_each_run(L, [&](int s, int e, bool closed_s, bool closed_e, int, int) {
        const float w = closed_s && closed_e ? std::sqrt(L.dist2(s, e)) : kInf;
        for (int j = s; j <= e; ++j) {
            if (L.untrusted(j))
                continue;
            const bool near_s = L.dist2(s, j) <= reach2, near_e = L.dist2(j, e) <= reach2;
            float bound = kInf;
            if (closed_s && near_s)
                bound = std::min(bound, L.behind_edge(j, s, std::min(s + 2, e)));
            if (closed_e && near_e)
                bound = std::min(bound, L.behind_edge(j, e, std::max(e - 2, s)));
            out(L.at(j), near_s && near_e ? w : kInf, bound);
        }
    });
}

// Writes, for every foreground pixel of the line, through out(i, depth): the depth of the
// nearest broad surface beyond a silhouette end of its run, continued behind it
// (hidden_plane; +inf where none). thick: the finished thickness; a surface beyond an
// end counts only if it is as thick as `broad` (a wall, a floor — not another thin thing).
template <class Out>
void line_hidden(const Line& L, float reach, const float* thick, float broad, Out&& out)
{
    const float reach2 = reach * reach;
    for_each_run(L, [&](int s, int e, bool closed_s, bool closed_e, int first_s, int first_e) {
        // The surface's plane is read kHiddenSkip pixels past the silhouette where that
        // pixel is still on it.
        auto beyond = [&](int b, int dir) {
            const int c = b + dir * kHiddenSkip;
            bool on = c >= 0 && c < L.count;
            for (int k = b; on && k != c; k += dir)
                on = continuous(L.depth(k), L.depth(k + dir));
            return on ? c : b;
        };
        const int bs = closed_s ? beyond(first_s, -1) : -1, be = closed_e ? beyond(first_e, 1) : -1;
        closed_s = closed_s && L.valid(bs) && thick[L.at(bs)] >= broad;
        closed_e = closed_e && L.valid(be) && thick[L.at(be)] >= broad;
        for (int j = s; j <= e; ++j) {
            if (L.untrusted(j))
                continue;
            float hidden = kInf;
            if (closed_s)
                hidden = std::min(hidden, L.hidden_plane(j, bs, reach2));
            if (closed_e)
                hidden = std::min(hidden, L.hidden_plane(j, be, reach2));
            out(L.at(j), hidden);
        }
    });
}

}  // namespace

void infer_thickness(std::vector<float>& dst, std::vector<float>* hidden, const Frame& frame, float constant, float cap,
                     int nthreads)
{
    const int W = frame.width, H = frame.height;
    const size_t n = frame.pixels();
    dst.assign(n, 0.0f);
    if (hidden)
        hidden->assign(n, kInf);
    if (constant > 0) {
        for (size_t i = 0; i < n; ++i)
            if (frame.valid[i])
                dst[i] = constant;
        return;
    }
    float* hid = hidden ? hidden->data() : nullptr;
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
            line_widths(Line{frame, z.data(), size_t(y) * size_t(W), 1, W, ortho}, cap,
                        [&](size_t i, float w, float b) { dst[i] = std::min(w, b) + footprint(i, inv_fx); });
    });
    // Columns: the smaller of the two, clamped to [footprint, cap]. Each column is read
    // and written by one job only; jobs take 16 adjacent columns (a cache line of z and
    // dst a row), so that a column's strided walk finds the lines its neighbours loaded.
    constexpr int kBlock = 16;
    parallel_for((W + kBlock - 1) / kBlock, std::max(1, row_grain(H * kBlock)), nthreads, [&](int b0, int b1) {
        for (int x = b0 * kBlock; x < std::min(W, b1 * kBlock); ++x)
            line_widths(Line{frame, z.data(), size_t(x), size_t(W), H, ortho}, cap, [&](size_t i, float w, float b) {
                const float fpx = footprint(i, inv_fx), fpy = footprint(i, inv_fy);
                const float t = std::min(dst[i], std::min(w, b) + fpy);
                dst[i] = std::min(cap, std::max(std::min(fpx, fpy), t));
            });
    });
    // The hidden surfaces, from the finished thickness: rows, then columns (the nearer).
    if (hid) {
        const float broad = kBroad * cap;
        parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
            for (int y = y0; y < y1; ++y)
                line_hidden(Line{frame, z.data(), size_t(y) * size_t(W), 1, W, ortho}, cap, dst.data(), broad,
                            [&](size_t i, float h) { hid[i] = h; });
        });
        parallel_for((W + kBlock - 1) / kBlock, std::max(1, row_grain(H * kBlock)), nthreads, [&](int b0, int b1) {
            for (int x = b0 * kBlock; x < std::min(W, b1 * kBlock); ++x)
                line_hidden(Line{frame, z.data(), size_t(x), size_t(W), H, ortho}, cap, dst.data(), broad,
                            [&](size_t i, float h) { hid[i] = std::min(hid[i], h); });
        });
        // A test point anywhere in a pixel's footprint compares against it, and a plane
        // seen at an angle changes depth across a pixel by more than the bias: take the
        // farthest of the pixel's and its four foreground neighbours' hidden depths (none
        // where any has none), so that points just in front of the plane stay open.
        std::vector<float> h0(hid, hid + n);
        parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
            for (int y = y0; y < y1; ++y)
                for (int x = 0; x < W; ++x) {
                    const size_t i = size_t(y) * size_t(W) + size_t(x);
                    float m = h0[i];
                    auto take = [&](size_t k) {
                        if (frame.valid[k])  // background (and untrusted) pixels hide nothing
                            m = std::max(m, h0[k]);
                    };
                    if (x > 0)
                        take(i - 1);
                    if (x + 1 < W)
                        take(i + 1);
                    if (y > 0)
                        take(i - size_t(W));
                    if (y + 1 < H)
                        take(i + size_t(W));
                    hid[i] = m;
                }
        });
    }
}

}  // namespace detail
}  // namespace ssdo
