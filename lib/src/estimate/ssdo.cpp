// SPDX-License-Identifier: Apache-2.0
// The estimators of Ritschel, Grosch, Seidel, "Approximating Dynamic Global
// Illumination in Image Space" (I3D 2009): SSAO, directional occlusion (sec. 3.1) and
// one indirect bounce (sec. 3.2), with interleaved sampling and samples on a line.
#include <ssdo/compute.h>
#include <ssdo/peel.h>

#include "core/clamp.h"
#include "core/derived.h"
#include "core/guarded.h"
#include "core/huge_pages.h"
#include "core/parallel.h"
#include "env/env_table.h"
#include "core/compose.h"
#include "estimate/horizon.h"
#include "estimate/kernels.h"
#include "estimate/sampling.h"
#include "estimate/thickness.h"
#include "estimate/tile_skip.h"
#include "filter/blur.h"
#include "peel/ray_visibility.h"
#include "scene/ray_mesh.h"

#include <glm/glm.hpp>

// SSDO_SSE2, SSDO_AVX2 and SSDO_TARGET_AVX2: estimate/kernels.h.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <new>

namespace ssdo {

float multibounce_ao(float x, float rho)
{
    // Jimenez et al. 2016, "Practical Real-Time Strategies for Accurate Indirect
    // Occlusion", eq. 10: a cubic fit of multi-bounce AO against single-bounce AO.
    x = std::clamp(x, 0.0f, 1.0f);
    rho = std::clamp(rho, 0.0f, 1.0f);
    float a = 2.0404f * rho - 0.3324f;
    float b = -4.7951f * rho + 0.6417f;
    float c = 2.7552f * rho + 0.6903f;
    return std::clamp(std::max(x, ((x * a + b) * x + c) * x), 0.0f, 1.0f);
}

namespace {

constexpr float kPi = 3.14159265358979323846f;

// One pixel as the depth test reads it, packed so that a test touches one cache line
// instead of three (valid flag, position, normal: the tests land all over the radius,
// and on a 1080p frame those arrays are far larger than the caches). sz is the camera
// z of the pixel's point (NaN for background: every comparison with it fails, so the
// test needs no valid flag), n its normal, d = dot(S, n) its tangent plane's offset,
// th the depth the solid behind it reaches past the bias (its thickness, thickness.h,
// plus bias·r), hz the camera depth of the surface hidden behind it (thickness.h; +inf
// where none, NaN for background), pad to 32 bytes (two aligned 16-byte halves).
struct DepthTexel {
    float sz, nx, ny, nz, d, th, hz, pad;
};

// What the bounce reads of a sender pixel besides its DepthTexel (which holds its S.z and
// normal, and was just read by the test that found it): the rest of its position and its
// direct radiance, in one cache line instead of three arrays' lines.
struct SenderTexel {
    float sx, sy, r, g, b;
};

// The texels of a frame, in memory the kernel may back with 2 MiB pages: the tests land
// all over a radius of ~200 pixels at 1080p, ~1000 distinct 4 KiB pages a tile, more than
// the first-level TLB holds (measured: a few per cent of the estimate's time).
template <class T>
class TexelBuffer {
public:
    TexelBuffer() = default;
    TexelBuffer(const TexelBuffer&) = delete;
    TexelBuffer& operator=(const TexelBuffer&) = delete;
    ~TexelBuffer() { release(); }
    void allocate(size_t n)
    {
        release();
        constexpr size_t kHuge = size_t(2) << 20;
        const size_t bytes = (n * sizeof(T) + kHuge - 1) / kHuge * kHuge;
        p_ = static_cast<T*>(std::aligned_alloc(kHuge, bytes));
        if (!p_)
            throw std::bad_alloc();
        detail::advise_huge_pages(p_, bytes);  // a hint: without it (or refused) 4 KiB pages, same results
    }
    void release()
    {
        std::free(p_);
        p_ = nullptr;
    }
    T* data() { return p_; }
    T& operator[](size_t i) { return p_[i]; }

private:
    T* p_ = nullptr;
};

// Everything the per-pixel loop reads, resolved once per call.
struct Context {
    const Frame& frame;
    const Settings& s;
    const Environment& env;
    bool want_ao, want_direct, want_indirect, want_bent;
    bool env_constant;
    float env_mean[3];
    int spp;             // directions per pixel
    int M;               // interleave block size
    float sender_area;   // constant A_s, or 0 for the density-matched (Auto) rule
    float env_solid_angle;
    float bias_dist, range_dist;
    // The projection, in float and relative to the data window (the hot loop's copy).
    bool ortho;
    float fx, fy, cx, cy, width_f, height_f;
    std::vector<glm::vec3> pattern;  // M² interleaved sets × spp local directions (z = normal)
    std::vector<std::uint32_t> jitter_hash;  // hash_u32(k) + φ: direction k's half of hash_combine(ph, k)
    const DepthTexel* texels = nullptr;  // the frame packed for the depth tests (not with rays)
    const SenderTexel* senders = nullptr;  // with texels and the bounce
    float cam_to_world[9];  // row-major rotation (+scale) of directions, for env look-ups
    const detail::EnvTable* env_table = nullptr;  // the map pre-filtered to env_solid_angle
    const detail::IrradianceTable* irradiance = nullptr;  // the map's cosine-weighted mean about each normal
    const detail::RayVisibility* rays = nullptr;  // set: ray casts against Occluders (peel.h)
    bool wide = false;  // the AVX2 kernels (kernels.h)
    // The pattern again as x, y, z arrays, it and jitter_hash with 8 entries of padding: the AVX2
    // kernel loads eight directions at a time (the ones past a set's end are ignored).
    std::vector<float> pat_x, pat_y, pat_z;
#if SSDO_SSE2
    __m128 last_lane{};  // lane 3 set: the last point of a direction, at t = r
#endif
};

// The depth test of one point Q on a sample segment (sec. 3.1: "a sample is occluded if
// the surface at its pixel lies in front of it"). The surface is taken as the tangent
// plane of the pixel's point, intersected with Q's own view ray, so that flat surfaces
// are reconstructed exactly between pixel centres (no self-occlusion on planes, even at
// grazing angles). Distances are camera depths (−z): an occluder counts only if Q lies
// more than bias·r behind it but less than bias·r + its thickness (th: the solid behind
// a depth-buffer surface ends there, thickness.h), and the pixel's point is less than
// range_check·r in front of Q (farther is a distant surface). Q is also occluded where it
// lies more than the bias (and less than range_check·r) behind the surface hidden behind
// the pixel (hz: a wall or floor going on behind a thin thing). Where the tangent plane
// is grazing, Q's depth behind the pixel's point stands for its depth behind the plane.
// Kept in float and free of branches (both sides of every choice are computed, then
// selected): it runs samples × line steps times per pixel, and its outcomes are close to
// random, so branches would mostly mispredict.
template <bool Ortho>
inline bool test_at(const Context& cx, float qx, float qy, float qz, const DepthTexel& st)
{
    const float dq = -qz;
    const float gap = dq + st.sz;  // how far the pixel's point lies in front of Q, in depth
    // Out of range, or a background pixel (sz is NaN: both comparisons fail).
    const bool in_range = gap < cx.range_dist && gap > -cx.range_dist;
    // The bias never drops below float precision at this depth (~80 ulp of dq): with a
    // tiny radius the tests would otherwise compare rounding noise, and a 1e-4 change of
    // the input would flip them at random.
    const float bias = std::max(cx.bias_dist, 1e-5f * std::fabs(dq));
    // q·n − d: the signed distance of Q from the tangent plane (times |n|).
    const float qn = qx * st.nx + qy * st.ny + qz * st.nz;
    // Grazing tangent plane (near a horizon or a silhouette): the intersection is
    // ill-conditioned, so ask only which side of the plane Q is on.
    const bool side = qn - st.d < -bias;
    bool cond;
    float behind;
    if constexpr (Ortho) {
        // Q's ray is (q.x, q.y, z): it meets the tangent plane at depth ds.
        const float ds = -(st.d - st.nx * qx - st.ny * qy) / st.nz;
        cond = st.nz * st.nz > 0.01f;
        behind = dq - ds;
    } else {
        // Q's ray is t·q (Q at t = 1): it meets the tangent plane at t_s.
        const float ts = st.d / qn;
        cond = qn * qn > 0.01f * (qx * qx + qy * qy + qz * qz);
        behind = (1.0f - ts) * dq;
    }
    const bool hit = cond ? behind > bias : side;
    const bool within = (cond ? behind : gap) < st.th;
    // Behind the surface that goes on hidden behind the pixel (thickness.h), within range.
    const float past = dq - st.hz;
    const bool hidden = (past > bias) & (past < cx.range_dist);
    return (in_range & hit & within) | hidden;
}

// Samples on a line (K steps per direction): the segment [0, r] along ω is tested at K
// points; the first occluded one decides and names the sender pixel. The last point is
// the segment's end, r: under the depth buffer's thickness model (everything behind a
// visible surface is solid, up to the range check) a ray that meets a surface within r
// ends behind it, so that one test finds every thick occluder. The K − 1 earlier points,
// jittered within their strata, find the thin occluders a ray passes through.
//
// The tests land all over the radius, so much of their cost is the memory access: a tile's
// valid pixels are streamed as chunks of directions (a whole pixel at the defaults, at
// most kChunkProbes points) through a three-stage software pipeline — chunk m is
// projected and its texels prefetched, chunk m − 1 is tested and its senders
// prefetched, chunk m − 2 is shaded — so that every load has a chunk's work to arrive
// in. Each stage does the same arithmetic in the same order as one point at a time, so
// the bits are the same; a direction's points are all tested (branch-free), the first
// occluded one still decides.
constexpr int kChunkProbes = 64;  // one bit each in a 64-bit mask

// The n lowest bits set (n in [0, 64]).
constexpr std::uint64_t low_bits(int n)
{
    return n >= 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << n) - 1;
}

// One pixel's estimate in progress.
struct PixelState {
    size_t i = 0;  // pixel index
    glm::vec3 P{0.0f}, N{0.0f}, T{0.0f}, B{0.0f};
    const glm::vec3* pat = nullptr;           // its set of local directions (z = normal)
    size_t pat_i = 0;                         // the set's first entry in Context::pattern
    std::uint32_t ph = 0;                     // its jitter hash
    int open = 0;
    glm::vec3 bent{0.0f}, occ_light{0.0f}, ind_sum{0.0f};  // occ_light: Σ L_in of the occluded directions (a map)
    std::uint64_t tests = 0, lookups = 0, rays = 0;
};

// Where the estimates go.
struct Outputs {
    float* ao;
    float* direct;    // null unless it is estimated per sample (an environment map)
    float* indirect;  // null without the bounce
    float* bent;      // null without bent normals
};

// What a pixel's sample pattern depends on: its place in its M×M block (interleaving)
// and a per-block rotation about the normal hashed from the block's display coordinates
// and the seed (a toroidal shift of the azimuth) — fixed along a sequence (no flicker),
// independent of threads — and its own jitter hash.
struct PatternParams {
    int set = 0;         // which of the M² interleaved sets
    float ca = 1, sa = 0;  // the block's rotation
    std::uint32_t ph = 0;  // the pixel's jitter hash
};

inline int floor_mod(int g, int M) { return (g % M + M) % M; }
inline int floor_div(int g, int M) { return g >= 0 ? g / M : -((-g + M - 1) / M); }
inline std::uint32_t block_hash(const Context& cx, int bx) { return hash_combine(cx.s.seed, std::uint32_t(bx)); }
inline std::uint32_t pixel_hash(const Context& cx, int gx) { return hash_combine(cx.s.seed ^ 0x2545f491u, std::uint32_t(gx)); }

inline void block_rotation(std::uint32_t bxh, int by, float& ca, float& sa)
{
    const std::uint32_t bh = hash_combine(bxh, std::uint32_t(by));
    const float angle = 6.28318530717958647692f * hash_to_unit(bh);
    ca = std::cos(angle), sa = std::sin(angle);
}

// One pixel's parameters from scratch (display coordinates gx, gy).
PatternParams pattern_params(const Context& cx, int gx, int gy)
{
    PatternParams pp;
    pp.set = floor_mod(gx, cx.M) + cx.M * floor_mod(gy, cx.M);
    block_rotation(block_hash(cx, floor_div(gx, cx.M)), floor_div(gy, cx.M), pp.ca, pp.sa);
    pp.ph = hash_combine(pixel_hash(cx, gx), std::uint32_t(gy));
    return pp;
}

// The same for a tile's pixels row by row, with what columns, rows and blocks share
// found once (the block's sine and cosine once per block, not per pixel): the same
// functions of the same integers, so the same bits.
class TilePattern {
public:
    TilePattern(const Context& cx, const Tile& t) : cx_(cx), x0_(t.x0)
    {
        const int M = cx.M, n = t.x1 - t.x0;
        col_.resize(size_t(n));
        for (int i = 0; i < n; ++i) {
            const int gx = t.x0 + i + cx.frame.origin_x;
            Column& c = col_[size_t(i)];
            c.set = floor_mod(gx, M);
            c.bx = floor_div(gx, M);
            c.bxh = block_hash(cx, c.bx);
            c.pxh = pixel_hash(cx, gx);
        }
    }
    // Pixel (x, y) of the tile, any order; row by row the row's work is done once.
    PatternParams at(int x, int y)
    {
        const int gy = y + cx_.frame.origin_y;
        if (gy != gy_ || !row_valid_) {
            gy_ = gy;
            row_valid_ = true;
            set_y_ = cx_.M * floor_mod(gy, cx_.M);
            const int by = floor_div(gy, cx_.M);
            if (by != by_ || !rot_valid_) {
                by_ = by;
                rot_valid_ = true;
                for (size_t i = 0; i < col_.size(); ++i) {
                    Column& c = col_[i];
                    if (i > 0 && c.bx == col_[i - 1].bx)
                        c.ca = col_[i - 1].ca, c.sa = col_[i - 1].sa;
                    else
                        block_rotation(c.bxh, by, c.ca, c.sa);
                }
            }
        }
        const Column& c = col_[size_t(x - x0_)];
        PatternParams pp;
        pp.set = c.set + set_y_;
        pp.ca = c.ca, pp.sa = c.sa;
        pp.ph = hash_combine(c.pxh, std::uint32_t(gy));
        return pp;
    }

private:
    struct Column {
        int set = 0, bx = 0;
        std::uint32_t bxh = 0, pxh = 0;
        float ca = 1, sa = 0;
    };
    const Context& cx_;
    int x0_;
    std::vector<Column> col_;
    int gy_ = 0, set_y_ = 0, by_ = 0;
    bool row_valid_ = false, rot_valid_ = false;
};

void begin_pixel(const Context& cx, int x, int y, const PatternParams& pp, PixelState& ps)
{
    const Frame& f = cx.frame;
    const size_t i = size_t(y) * size_t(f.width) + size_t(x);
    ps = PixelState{};
    ps.i = i;
    ps.P = glm::vec3(f.position[3 * i], f.position[3 * i + 1], f.position[3 * i + 2]);
    ps.N = glm::vec3(f.normal[3 * i], f.normal[3 * i + 1], f.normal[3 * i + 2]);
    glm::vec3 T0, B0;
    orthonormal_basis(ps.N, T0, B0);
    const float ca = pp.ca, sa = pp.sa;
    ps.T = ca * T0 + sa * B0, ps.B = ca * B0 - sa * T0;
    ps.ph = pp.ph;
    ps.pat_i = size_t(pp.set) * size_t(cx.spp);
    ps.pat = &cx.pattern[ps.pat_i];
}

// Local direction l (z = normal) in camera space, in the pixel's rotated frame.
inline glm::vec3 camera_dir(const PixelState& ps, const glm::vec3& l) { return l.x * ps.T + l.y * ps.B + l.z * ps.N; }

// Camera-space direction v in world space (not normalised: the look-ups do not need unit
// length), each row's products added left to right. Taken per occluded direction from the
// camera-space direction the depth tests already use, not per pixel from a world-space
// frame: only the few occluded directions are looked up (tap_occluded_directions_avx2
// does these operations eight lanes at a time).
inline glm::vec3 to_world(const Context& cx, const glm::vec3& v)
{
    const float* R = cx.cam_to_world;
    return glm::vec3(R[0] * v.x + R[1] * v.y + R[2] * v.z, R[3] * v.x + R[4] * v.y + R[5] * v.z,
                     R[6] * v.x + R[7] * v.y + R[8] * v.z);
}

// The environment table's tap of camera-space direction w (environment map only).
inline detail::EnvTable::Tap env_tap(const Context& cx, const glm::vec3& w)
{
    const glm::vec3 ww = to_world(cx, w);
    return cx.env_table->tap(ww.x, ww.y, ww.z);
}

// Eq. (1) under a map: cosine-weighted sampling (pdf cos θ/π) turns Σ ρ/π L_in V cos θ Δω
// into the mean of L_in·V over the directions; ρ is left out (albedo-free layer). It is
// taken with a control variate: the mean of L_in·V is the mean of L_in over all the
// directions, less that over the occluded ones, and the first has a known expectation —
// the cosine-weighted mean E(n) of the map about the normal (env_table.h: IrradianceTable).
// So L_dir = E(n) − (1/N) Σ_occluded L_in: the same expectation, exact where nothing is
// occluded (no sampling noise on open surfaces), and only the occluded directions — the
// few, usually — are looked up. L_in is pre-filtered to one sample's solid angle; tap is
// where the direction's look-up reads.
inline void add_light(const Context& cx, PixelState& ps, const detail::EnvTable::Tap& tap)
{
    float L[3];
    cx.env_table->fetch(tap, L);
    ++ps.lookups;
    ps.occ_light += glm::vec3(L[0], L[1], L[2]);
}

// Eq. (2) for one occluded direction: what its sender (the occluder's pixel; its hit
// point instead with ray-cast visibility) adds to the bounce.
inline void add_bounce(const Context& cx, PixelState& ps, size_t sender, const glm::vec3& hit)
{
    // The occluder's pixel is a small area light of area A_s with that pixel's direct
    // radiance. Back-facing senders (cos θ_s ≤ 0) and senders below the receiver's
    // horizon (cos θ_r ≤ 0) give nothing.
    const Frame& f = cx.frame;
    const size_t j = sender;
    glm::vec3 S, NS, Ls;
    if (cx.senders) {  // the same floats, packed (a sender is a valid pixel)
        const DepthTexel& st = cx.texels[j];
        const SenderTexel& se = cx.senders[j];
        S = glm::vec3(se.sx, se.sy, st.sz), NS = glm::vec3(st.nx, st.ny, st.nz), Ls = glm::vec3(se.r, se.g, se.b);
    } else {
        S = cx.rays ? hit : glm::vec3(f.position[3 * j], f.position[3 * j + 1], f.position[3 * j + 2]);
        NS = glm::vec3(f.normal[3 * j], f.normal[3 * j + 1], f.normal[3 * j + 2]);
        Ls = glm::vec3(f.direct[3 * j], f.direct[3 * j + 1], f.direct[3 * j + 2]);
    }
    const glm::vec3 v = S - ps.P;
    const float d2 = glm::dot(v, v);
    if (!(d2 > 0))  // the receiver itself (or NaN): no direction
        return;
    if (cx.sender_area <= 0) {
        // Auto: A_s,i = π d² / (N cos θ_s cos θ_r) cancels the geometry term, leaving
        // π/N per sample (the 1/N is applied at the end of the pixel). Only the cosines'
        // signs count, and with d > 0 they are those of N·v and −NS·v, so no root or
        // division is taken (−8 to −12 CPU-ms a 1080p frame, all effects). The one
        // difference from testing the cosines themselves: where N·v / d underflows to 0
        // (|N·v| below 1.4e-45·d, a sender within ~1e-45 rad of the horizon) this adds it.
        if (glm::dot(ps.N, v) > 0 && -glm::dot(NS, v) > 0)
            ps.ind_sum += kPi * Ls;
        return;
    }
    // Constant A_s. The d → 0 rule: A_s cos θ_s cos θ_r / d² becomes
    // A_s cos θ_s cos θ_r / (d² + A_s/π), the on-axis form factor of a disk of area A_s
    // (F = r²/(d² + r²)): exact far away, bounded by π (a hemisphere of sender radiance)
    // as d → 0, continuous in d.
    const float d = std::sqrt(d2);
    const float cos_r = glm::dot(ps.N, v) / d;
    const float cos_s = -glm::dot(NS, v) / d;
    if (cos_r > 0 && cos_s > 0)
        ps.ind_sum += (cx.spp * cx.sender_area * cos_r * cos_s / (d2 + cx.sender_area / kPi)) * Ls;
}

// Adds what one direction found: l its local direction, w the same in camera space, tap
// (occluded directions under a map; else null) where its environment look-up reads.
inline void shade_sample(const Context& cx, PixelState& ps, const glm::vec3& l, const glm::vec3& w, bool occluded,
                         size_t sender, const glm::vec3& hit, const detail::EnvTable::Tap* tap)
{
    if (!occluded) {
        ++ps.open;
        if (cx.want_bent)
            ps.bent += w;
        return;
    }
    if (cx.want_direct && !cx.env_constant)
        add_light(cx, ps, tap ? *tap : env_tap(cx, w));
    if (cx.want_indirect && sender != detail::kHiddenSender)
        add_bounce(cx, ps, sender, hit);
}

// The last E(n) a tile's loop looked up, and its normal (camera space, as read): the
// pixels of a flat surface share one normal to the bit, and E is a function of it alone,
// so a pixel whose normal is the last one's takes its E (the same bits). The look-up
// costs ~20 ns a pixel; walls, floors and ground planes are most of many frames
// (AO + direct under a map: −3.5 to −4 % on the built-in scenes at 1080p).
struct IrradianceMemo {
    float N[3] = {0, 0, 0};
    float E[3] = {0, 0, 0};
    bool valid = false;
};

// Writes a finished pixel's estimates and counts (E(n) looked up counts as a look-up,
// memo or not).
void end_pixel(const Context& cx, const PixelState& ps, const Outputs& out, Counters& cnt, IrradianceMemo& memo)
{
    const size_t i = ps.i;
    const float inv = 1.0f / float(cx.spp);
    out.ao[i] = float(ps.open) * inv;
    if (out.direct) {  // an environment map (constant: L_dir = AO · L, from the blurred AO)
        // E(n) − (1/N) Σ_occluded L_in (add_light). It may dip below 0 where the occluded
        // directions happen to be the bright ones; the blur averages that out, and the
        // compose clamps what is left to ≥ 0.
        const float N[3] = {ps.N.x, ps.N.y, ps.N.z};
        if (!(memo.valid && std::memcmp(N, memo.N, sizeof N) == 0)) {
            const glm::vec3 Nw = to_world(cx, ps.N);
            cx.irradiance->lookup(Nw.x, Nw.y, Nw.z, memo.E);
            std::memcpy(memo.N, N, sizeof N);
            memo.valid = true;
        }
        const float* E = memo.E;
        for (int c = 0; c < 3; ++c)
            out.direct[3 * i + size_t(c)] = E[c] - ps.occ_light[c] * inv;
    }
    if (out.indirect)
        for (int c = 0; c < 3; ++c)
            out.indirect[3 * i + size_t(c)] = ps.ind_sum[c] * inv / kPi;  // irradiance / π: albedo-free radiance
    if (out.bent) {
        float bl = glm::length(ps.bent);
        glm::vec3 bn = bl > 1e-12f ? ps.bent / bl : ps.N;
        out.bent[3 * i] = bn.x, out.bent[3 * i + 1] = bn.y, out.bent[3 * i + 2] = bn.z;
    }
    cnt.samples += std::uint64_t(cx.spp);
    cnt.depth_tests += ps.tests;
    cnt.env_lookups += ps.lookups + (out.direct ? 1 : 0);
    cnt.rays += ps.rays;
    cnt.pixels_estimated += 1;
}

// The pixels of an open tile (TileSkip::open: every sample is provably open) whose
// outputs are not AO alone: an environment map's direct light (E(n) there: nothing is
// occluded) and bent normals (which need the sample directions). No depth test is made;
// each pixel's directions are shaded as open in the order sampling shades them, so the
// result is the same bits. Counted as skipped (no samples taken), with the look-ups it
// made.
void shade_open_tile(const Context& cx, const Tile& t, const Outputs& out, Counters& cnt)
{
    const Frame& f = cx.frame;
    TilePattern pattern(cx, t);
    Counters made;
    std::uint64_t n = 0;
    const glm::vec3 no_hit(0.0f);
    PixelState ps;
    IrradianceMemo memo;
    for (int y = t.y0; y < t.y1; ++y)
        for (int x = t.x0; x < t.x1; ++x) {
            if (!f.valid[size_t(y) * size_t(f.width) + size_t(x)])
                continue;
            begin_pixel(cx, x, y, pattern.at(x, y), ps);
            if (cx.want_bent)
                for (int j = 0; j < cx.spp; ++j) {
                    const glm::vec3& l = ps.pat[j];
                    shade_sample(cx, ps, l, camera_dir(ps, l), false, 0, no_hit, nullptr);
                }
            else
                ps.open = cx.spp;  // all that shading them as open would add
            end_pixel(cx, ps, out, made, memo);
            ++n;
        }
    cnt.env_lookups += made.env_lookups;
    cnt.tiles_skipped += 1;
    cnt.pixels_skipped += n;
}

// One pixel with ray-cast visibility (peel): one ray per direction, nothing to pipeline.
// `memo`: the tile loop's (IrradianceMemo).
void estimate_pixel_rays(const Context& cx, int x, int y, const Outputs& out, Counters& cnt, IrradianceMemo& memo)
{
    PixelState ps;
    begin_pixel(cx, x, y, pattern_params(cx, x + cx.frame.origin_x, y + cx.frame.origin_y), ps);
    for (int k = 0; k < cx.spp; ++k) {
        const glm::vec3& l = ps.pat[k];
        const glm::vec3 w = camera_dir(ps, l);
        size_t sender = 0;
        glm::vec3 hit(0.0f);
        ++ps.rays;
        const bool occluded = cx.rays->trace(ps.P, ps.N, w, cx.want_indirect, sender, hit);
        shade_sample(cx, ps, l, w, occluded, sender, hit, nullptr);
    }
    end_pixel(cx, ps, out, cnt, memo);
}

// A run of directions [j0, j1) of one pixel, with their points.
struct Chunk {
    int slot = 0;        // the pixel's PixelState in the ring
    int j0 = 0, j1 = 0;  // its directions
    int n = 0;           // its points, (j1 − j0)·K
    bool last = false;   // the pixel's last chunk
    std::uint64_t on_screen = 0;  // bit p: point p has a pixel to test (else it is open)
    std::uint64_t occluded = 0;   // bit p: point p's depth test found an occluder
    std::uint64_t open = 0;       // bit d: direction j0 + d is open
    // The points: direction-major (point p = d·K + k) from the SSE2 kernels, step-major
    // (p = k·(j1 − j0) + d) from the AVX2 ones. 8 entries of padding: vector stores past
    // the last point.
    alignas(32) float qx[kChunkProbes + 8], qy[kChunkProbes + 8], qz[kChunkProbes + 8];
    alignas(32) std::int64_t idx[kChunkProbes + 8];  // the pixel each point tests (0 where off screen)
    float wx[kChunkProbes + 8], wy[kChunkProbes + 8], wz[kChunkProbes + 8];  // the directions, camera space
    std::int64_t sender[kChunkProbes];           // per direction: the first occluded point's pixel, or −1
    detail::EnvTable::Tap tap[kChunkProbes];     // per occluded direction under a map: its look-up's tap
};

#if SSDO_SSE2
// ---- Thin vector types for the depth-test kernels ---------------------------------------
// locate_points_v and test_points_v below are written once over V = F4 (SSE2, four lanes)
// or F8 (AVX2, eight lanes): every lane does the same IEEE operations in the same order
// whichever width runs, which is what makes the two kernels give the same bits. Only
// what differs between the widths is here: the loads, the compares' encodings, the 64-bit
// pixel index (SSE2 has no 32-bit lane product) and the texel gather.
struct F4 {
    __m128 v;
    static constexpr int N = 4;
    static F4 set1(float x) { return {_mm_set1_ps(x)}; }
    static F4 load(const float* p) { return {_mm_load_ps(p)}; }
};
inline F4 operator+(F4 a, F4 b) { return {_mm_add_ps(a.v, b.v)}; }
inline F4 operator-(F4 a, F4 b) { return {_mm_sub_ps(a.v, b.v)}; }
inline F4 operator*(F4 a, F4 b) { return {_mm_mul_ps(a.v, b.v)}; }
inline F4 operator/(F4 a, F4 b) { return {_mm_div_ps(a.v, b.v)}; }
inline F4 operator&(F4 a, F4 b) { return {_mm_and_ps(a.v, b.v)}; }
inline F4 operator|(F4 a, F4 b) { return {_mm_or_ps(a.v, b.v)}; }
inline F4 operator^(F4 a, F4 b) { return {_mm_xor_ps(a.v, b.v)}; }
inline F4 and_not(F4 a, F4 b) { return {_mm_andnot_ps(a.v, b.v)}; }  // ~a & b
inline F4 max_of(F4 a, F4 b) { return {_mm_max_ps(a.v, b.v)}; }      // a > b ? a : b (b if NaN)
inline F4 min_of(F4 a, F4 b) { return {_mm_min_ps(a.v, b.v)}; }      // a < b ? a : b (b if NaN)
inline F4 operator<(F4 a, F4 b) { return {_mm_cmplt_ps(a.v, b.v)}; }
inline F4 operator>(F4 a, F4 b) { return {_mm_cmpgt_ps(a.v, b.v)}; }
inline F4 operator>=(F4 a, F4 b) { return {_mm_cmpge_ps(a.v, b.v)}; }
inline unsigned lane_mask(F4 a) { return unsigned(_mm_movemask_ps(a.v)); }
// iy·W + ix of the lanes (truncated; 0 where !ok), as 64-bit pixel indices.
inline void store_pixel_index(std::int64_t* dst, F4 ok, F4 px, F4 py, int W)
{
    const __m128i vW = _mm_set1_epi32(W), zero = _mm_setzero_si128();
    const __m128i ix = _mm_cvttps_epi32(_mm_and_ps(ok.v, px.v)), iy = _mm_cvttps_epi32(_mm_and_ps(ok.v, py.v));
    const __m128i row02 = _mm_mul_epu32(iy, vW), row13 = _mm_mul_epu32(_mm_srli_epi64(iy, 32), vW);
    _mm_store_si128(reinterpret_cast<__m128i*>(dst), _mm_add_epi64(_mm_unpacklo_epi64(row02, row13), _mm_unpacklo_epi32(ix, zero)));
    _mm_store_si128(reinterpret_cast<__m128i*>(dst + 2),
                    _mm_add_epi64(_mm_unpackhi_epi64(row02, row13), _mm_unpackhi_epi32(ix, zero)));
}
// The lanes' texels as (sz, nx, ny, nz), d, th and hz vectors: two 16-byte loads a
// texel, each four transposed.
inline void load_texels(const DepthTexel* const* t, F4& sz, F4& nx, F4& ny, F4& nz, F4& d, F4& th, F4& hz)
{
    static_assert(sizeof(DepthTexel) == 32 && offsetof(DepthTexel, d) == 16, "two 16-byte halves");
    __m128 r0 = _mm_loadu_ps(&t[0]->sz), r1 = _mm_loadu_ps(&t[1]->sz);
    __m128 r2 = _mm_loadu_ps(&t[2]->sz), r3 = _mm_loadu_ps(&t[3]->sz);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    sz = {r0}, nx = {r1}, ny = {r2}, nz = {r3};
    __m128 s0 = _mm_loadu_ps(&t[0]->d), s1 = _mm_loadu_ps(&t[1]->d);
    __m128 s2 = _mm_loadu_ps(&t[2]->d), s3 = _mm_loadu_ps(&t[3]->d);
    _MM_TRANSPOSE4_PS(s0, s1, s2, s3);
    d = {s0}, th = {s1}, hz = {s2};
}
#endif

#if SSDO_AVX2
struct F8 {
    __m256 v;
    static constexpr int N = 8;
    SSDO_TARGET_AVX2 static F8 set1(float x) { return {_mm256_set1_ps(x)}; }
    SSDO_TARGET_AVX2 static F8 load(const float* p) { return {_mm256_load_ps(p)}; }
};
SSDO_TARGET_AVX2 inline F8 operator+(F8 a, F8 b) { return {_mm256_add_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 operator-(F8 a, F8 b) { return {_mm256_sub_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 operator*(F8 a, F8 b) { return {_mm256_mul_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 operator/(F8 a, F8 b) { return {_mm256_div_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 operator&(F8 a, F8 b) { return {_mm256_and_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 operator|(F8 a, F8 b) { return {_mm256_or_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 operator^(F8 a, F8 b) { return {_mm256_xor_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 and_not(F8 a, F8 b) { return {_mm256_andnot_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 max_of(F8 a, F8 b) { return {_mm256_max_ps(a.v, b.v)}; }
SSDO_TARGET_AVX2 inline F8 min_of(F8 a, F8 b) { return {_mm256_min_ps(a.v, b.v)}; }
// The SSE2 compares' predicates: ordered, false when either side is NaN.
SSDO_TARGET_AVX2 inline F8 operator<(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LT_OS)}; }
SSDO_TARGET_AVX2 inline F8 operator>(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OS)}; }
SSDO_TARGET_AVX2 inline F8 operator>=(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OS)}; }
SSDO_TARGET_AVX2 inline unsigned lane_mask(F8 a) { return unsigned(_mm256_movemask_ps(a.v)); }
SSDO_TARGET_AVX2 inline void store_pixel_index(std::int64_t* dst, F8 ok, F8 px, F8 py, int W)
{
    const __m256i vW = _mm256_set1_epi64x(W);
    const __m256i ix = _mm256_cvttps_epi32(_mm256_and_ps(ok.v, px.v)), iy = _mm256_cvttps_epi32(_mm256_and_ps(ok.v, py.v));
    const __m128i ix0 = _mm256_castsi256_si128(ix), ix1 = _mm256_extracti128_si256(ix, 1);
    const __m128i iy0 = _mm256_castsi256_si128(iy), iy1 = _mm256_extracti128_si256(iy, 1);
    _mm256_store_si256(reinterpret_cast<__m256i*>(dst),
                       _mm256_add_epi64(_mm256_mul_epu32(_mm256_cvtepu32_epi64(iy0), vW), _mm256_cvtepu32_epi64(ix0)));
    _mm256_store_si256(reinterpret_cast<__m256i*>(dst + 4),
                       _mm256_add_epi64(_mm256_mul_epu32(_mm256_cvtepu32_epi64(iy1), vW), _mm256_cvtepu32_epi64(ix1)));
}
// Four floats at offset `at` of each lane's texel, transposed: lanes 0–3 in the low
// halves, 4–7 in the high halves.
SSDO_TARGET_AVX2 inline void load_quarter(const DepthTexel* const* t, size_t at, F8& a, F8& b, F8& c, F8& e)
{
    auto q = [&](int l) { return _mm_loadu_ps(reinterpret_cast<const float*>(t[l]) + at); };
    const __m256 r0 = _mm256_set_m128(q(4), q(0)), r1 = _mm256_set_m128(q(5), q(1));
    const __m256 r2 = _mm256_set_m128(q(6), q(2)), r3 = _mm256_set_m128(q(7), q(3));
    const __m256 u0 = _mm256_unpacklo_ps(r0, r1), u1 = _mm256_unpackhi_ps(r0, r1);
    const __m256 u2 = _mm256_unpacklo_ps(r2, r3), u3 = _mm256_unpackhi_ps(r2, r3);
    a = {_mm256_shuffle_ps(u0, u2, _MM_SHUFFLE(1, 0, 1, 0))};
    b = {_mm256_shuffle_ps(u0, u2, _MM_SHUFFLE(3, 2, 3, 2))};
    c = {_mm256_shuffle_ps(u1, u3, _MM_SHUFFLE(1, 0, 1, 0))};
    e = {_mm256_shuffle_ps(u1, u3, _MM_SHUFFLE(3, 2, 3, 2))};
}
SSDO_TARGET_AVX2 inline void load_texels(const DepthTexel* const* t, F8& sz, F8& nx, F8& ny, F8& nz, F8& d, F8& th, F8& hz)
{
    F8 pad;
    load_quarter(t, 0, sz, nx, ny, nz);
    load_quarter(t, 4, d, th, hz, pad);
}
#endif

#if SSDO_SSE2
// Where each point's depth test looks: its pixel, or off screen when the depth buffer
// knows nothing there (behind the camera or NaN: call it open). A point past the frame's
// edge looks at the nearest border pixel, whose surface is taken to go on as its tangent
// plane (the border rule, docs/thickness.md: the test intersects Q's own ray with that
// plane). Returns the on-screen bits (past c.n: garbage) and prefetches the texels. Lanes
// past the chunk's end hold an earlier point's pixel: a harmless prefetch.
template <class V, bool Ortho>
std::uint64_t locate_points_v(const Context& cx, Chunk& c)
{
    std::uint64_t on = 0;
    const V sign = V::set1(-0.0f), zero = V::set1(0.0f), one = V::set1(1.0f);
    const V vcx = V::set1(cx.cx), vcy = V::set1(cx.cy), vfx = V::set1(cx.fx), vfy = V::set1(cx.fy);
    const V vw1 = V::set1(cx.width_f - 1.0f), vh1 = V::set1(cx.height_f - 1.0f);
    for (int p = 0; p < c.n; p += V::N) {
        const V qx = V::load(&c.qx[p]), qy = V::load(&c.qy[p]), qz = V::load(&c.qz[p]);
        const V dq = qz ^ sign;
        V px, py, ok;
        if constexpr (Ortho) {
            px = vcx + vfx * qx;
            py = vcy - vfy * qy;
            ok = px >= px;  // not NaN
        } else {
            const V inv = one / dq;
            px = vcx + (vfx * qx) * inv;
            py = vcy - (vfy * qy) * inv;
            ok = (dq > zero) & (px >= px);  // dq > 0: in front of the camera
        }
        ok = ok & (py >= py);
        px = min_of(max_of(px, zero), vw1);  // the border rule
        py = min_of(max_of(py, zero), vh1);
        on |= std::uint64_t(lane_mask(ok)) << p;
        store_pixel_index(&c.idx[p], ok, px, py, cx.frame.width);  // off screen: pixel 0, masked
        for (int l = 0; l < V::N; ++l)
            __builtin_prefetch(&cx.texels[size_t(c.idx[p + l])]);
    }
    return on;
}

// The depth tests of a chunk's points (test_at's operations, lane by lane): bit p set
// where point p is occluded (off-screen points and those past c.n: garbage, masked by the
// caller).
template <class V, bool Ortho>
std::uint64_t test_points_v(const Context& cx, const Chunk& c)
{
    std::uint64_t occ = 0;
    const V sign = V::set1(-0.0f);
    const V range = V::set1(cx.range_dist), neg_range = V::set1(-cx.range_dist);
    const V bias_dist = V::set1(cx.bias_dist), ulp = V::set1(1e-5f);
    const V one = V::set1(1.0f), graze = V::set1(0.01f);
    for (int p = 0; p < c.n; p += V::N) {
        const DepthTexel* t[V::N];
        for (int l = 0; l < V::N; ++l)
            t[l] = &cx.texels[size_t(c.idx[p + l])];
        V sz, nx, ny, nz, d, th, hz;
        load_texels(t, sz, nx, ny, nz, d, th, hz);
        const V qx = V::load(&c.qx[p]), qy = V::load(&c.qy[p]), qz = V::load(&c.qz[p]);
        const V dq = qz ^ sign;
        const V gap = dq + sz;
        const V in_range = (gap < range) & (gap > neg_range);
        // std::max(bias_dist, x) is (bias_dist < x ? x : bias_dist), which max_of(x, bias_dist) is.
        const V bias = max_of(ulp * and_not(sign, dq), bias_dist);
        const V qn = ((qx * nx) + (qy * ny)) + (qz * nz);
        const V side = (qn - d) < (bias ^ sign);
        V cond, behind;
        if constexpr (Ortho) {
            const V ds = (((d - (nx * qx)) - (ny * qy)) ^ sign) / nz;
            cond = (nz * nz) > graze;
            behind = dq - ds;
        } else {
            const V ts = d / qn;
            const V q2 = ((qx * qx) + (qy * qy)) + (qz * qz);
            cond = (qn * qn) > (graze * q2);
            behind = (one - ts) * dq;
        }
        const V hit = behind > bias;
        const V within = ((cond & (behind < th)) | and_not(cond, gap < th));
        const V past = dq - hz;
        const V hidden = (past > bias) & (past < range);
        const V o = ((in_range & within) & ((cond & hit) | and_not(cond, side))) | hidden;
        occ |= std::uint64_t(lane_mask(o)) << p;
    }
    return occ;
}
#endif

// The kernels at the width the build has (the scalar forms without SSE2).
template <bool Ortho>
std::uint64_t locate_points(const Context& cx, Chunk& c)
{
#if SSDO_SSE2
    return locate_points_v<F4, Ortho>(cx, c);
#else
    const std::int64_t W = cx.frame.width;
    std::uint64_t on = 0;
    for (int p = 0; p < c.n; ++p) {
        const float dq = -c.qz[p];
        float px, py;
        bool ok;
        if constexpr (Ortho) {
            px = cx.cx + cx.fx * c.qx[p];
            py = cx.cy - cx.fy * c.qy[p];
            ok = true;
        } else {
            const float inv = 1.0f / dq;
            px = cx.cx + cx.fx * c.qx[p] * inv;
            py = cx.cy - cx.fy * c.qy[p] * inv;
            ok = dq > 0;  // behind the camera: nothing on screen can hide it
        }
        ok = ok && px == px && py == py;
        px = std::min(std::max(px, 0.0f), cx.width_f - 1.0f);  // the border rule
        py = std::min(std::max(py, 0.0f), cx.height_f - 1.0f);
        const int ix = int(ok ? px : 0.0f), iy = int(ok ? py : 0.0f);
        c.idx[p] = std::int64_t(iy) * W + std::int64_t(ix);
        on |= std::uint64_t(ok) << p;
    }
    for (int p = 0; p < c.n; ++p)
        __builtin_prefetch(&cx.texels[size_t(c.idx[p])]);
    return on;
#endif
}

template <bool Ortho>
std::uint64_t test_points(const Context& cx, const Chunk& c)
{
#if SSDO_SSE2
    return test_points_v<F4, Ortho>(cx, c);
#else
    std::uint64_t occ = 0;
    for (int p = 0; p < c.n; ++p)
        occ |= std::uint64_t(test_at<Ortho>(cx, c.qx[p], c.qy[p], c.qz[p], cx.texels[size_t(c.idx[p])])) << p;
    return occ;
#endif
}

#if SSDO_AVX2
template <bool Ortho>
SSDO_TARGET_AVX2 std::uint64_t locate_points_avx2(const Context& cx, Chunk& c)
{
    return locate_points_v<F8, Ortho>(cx, c);
}

template <bool Ortho>
SSDO_TARGET_AVX2 std::uint64_t test_points_avx2(const Context& cx, const Chunk& c)
{
    return test_points_v<F8, Ortho>(cx, c);
}
#endif

#if SSDO_AVX2
// Stage 1's points, eight directions at a time, step-major: the same operations as the
// SSE2 form below, per lane. The directions are done last group first, so that a partial
// group's lanes past the chunk's directions (written into the next step's first entries)
// are overwritten by the full groups after it.
SSDO_TARGET_AVX2 void project_points_avx2(const Context& cx, const PixelState& ps, Chunk& c)
{
    const int K = cx.s.line_steps, nd = c.j1 - c.j0;
    const bool pow2 = (K & (K - 1)) == 0;  // as in project_chunk: then x·(1/K) is x/K
    const __m256 vr = _mm256_set1_ps(cx.s.radius), vK = _mm256_set1_ps(float(K));
    const __m256 vinvK = _mm256_set1_ps(1.0f / float(K)), unit = _mm256_set1_ps(1.0f / 16777216.0f);
    const __m256 Tx = _mm256_set1_ps(ps.T.x), Ty = _mm256_set1_ps(ps.T.y), Tz = _mm256_set1_ps(ps.T.z);
    const __m256 Bx = _mm256_set1_ps(ps.B.x), By = _mm256_set1_ps(ps.B.y), Bz = _mm256_set1_ps(ps.B.z);
    const __m256 Nx = _mm256_set1_ps(ps.N.x), Ny = _mm256_set1_ps(ps.N.y), Nz = _mm256_set1_ps(ps.N.z);
    const __m256 Px = _mm256_set1_ps(ps.P.x), Py = _mm256_set1_ps(ps.P.y), Pz = _mm256_set1_ps(ps.P.z);
    const __m256i ph = _mm256_set1_epi32(int(ps.ph)), phc = _mm256_set1_epi32(int((ps.ph << 6) + (ps.ph >> 2)));
    const __m256i m1 = _mm256_set1_epi32(int(0x7feb352du)), m2 = _mm256_set1_epi32(int(0x846ca68bu));
    const float *lxp = &cx.pat_x[ps.pat_i], *lyp = &cx.pat_y[ps.pat_i], *lzp = &cx.pat_z[ps.pat_i];
    for (int g = (nd - 1) / 8 * 8; g >= 0; g -= 8) {
        const int j = c.j0 + g;
        const __m256 lx = _mm256_loadu_ps(lxp + j), ly = _mm256_loadu_ps(lyp + j), lz = _mm256_loadu_ps(lzp + j);
        // w = l.x·T + l.y·B + l.z·N, summed left to right as glm does.
        const __m256 wx = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(lx, Tx), _mm256_mul_ps(ly, Bx)), _mm256_mul_ps(lz, Nx));
        const __m256 wy = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(lx, Ty), _mm256_mul_ps(ly, By)), _mm256_mul_ps(lz, Ny));
        const __m256 wz = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(lx, Tz), _mm256_mul_ps(ly, Bz)), _mm256_mul_ps(lz, Nz));
        _mm256_storeu_ps(&c.wx[g], wx);
        _mm256_storeu_ps(&c.wy[g], wy);
        _mm256_storeu_ps(&c.wz[g], wz);
        // hash_combine(ph, j) = hash_u32(ph ^ (jitter_hash[j] + (ph << 6) + (ph >> 2))),
        // in 32-bit lanes (the low half of a lane product is the unsigned product).
        __m256i h = _mm256_xor_si256(ph, _mm256_add_epi32(
                                             _mm256_loadu_si256(reinterpret_cast<const __m256i*>(&cx.jitter_hash[size_t(j)])), phc));
        h = _mm256_xor_si256(h, _mm256_srli_epi32(h, 16));
        h = _mm256_mullo_epi32(h, m1);
        h = _mm256_xor_si256(h, _mm256_srli_epi32(h, 15));
        h = _mm256_mullo_epi32(h, m2);
        h = _mm256_xor_si256(h, _mm256_srli_epi32(h, 16));
        const __m256 jitter = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_srli_epi32(h, 8)), unit);  // hash_to_unit
        for (int k = 0; k < K; ++k) {
            __m256 t = vr;  // the segment's end: t = r exactly
            if (k + 1 < K) {
                const __m256 rk = _mm256_mul_ps(vr, _mm256_add_ps(_mm256_set1_ps(float(k)), jitter));
                t = pow2 ? _mm256_mul_ps(rk, vinvK) : _mm256_div_ps(rk, vK);
            }
            const int p = k * nd + g;
            _mm256_storeu_ps(&c.qx[p], _mm256_add_ps(Px, _mm256_mul_ps(t, wx)));
            _mm256_storeu_ps(&c.qy[p], _mm256_add_ps(Py, _mm256_mul_ps(t, wy)));
            _mm256_storeu_ps(&c.qz[p], _mm256_add_ps(Pz, _mm256_mul_ps(t, wz)));
        }
    }
}
#endif

// Stage 1: the chunk's points, projected, their texels prefetched.
template <bool Ortho, bool Wide>
void project_chunk(const Context& cx, const PixelState& ps, Chunk& c)
{
#if SSDO_AVX2
    if constexpr (Wide) {
        project_points_avx2(cx, ps, c);
        c.on_screen = locate_points_avx2<Ortho>(cx, c) & low_bits(c.n);
        return;
    }
#endif
    const int K = cx.s.line_steps;
    const float r = cx.s.radius;
    int p = 0;
#if SSDO_SSE2
    // K a multiple of 4: a direction's points fill whole vectors (the default K = 4: one).
    const bool by_vectors = K % 4 == 0;
    const __m128 vr = _mm_set1_ps(r), vK = _mm_set1_ps(float(K));
    // K a power of two: x / K and x · (1/K) are both the correctly rounded x·2^−m, the
    // same float; the product is much cheaper than the division.
    const bool pow2 = (K & (K - 1)) == 0;
    const __m128 vinvK = _mm_set1_ps(1.0f / float(K));
#else
    const bool by_vectors = false;
#endif
    for (int j = c.j0; j < c.j1; ++j) {
        const glm::vec3& l = ps.pat[j];
        const glm::vec3 w = camera_dir(ps, l);
        c.wx[j - c.j0] = w.x, c.wy[j - c.j0] = w.y, c.wz[j - c.j0] = w.z;
        // hash_combine(ph, j), with the pixel-independent half hash_u32(j) + φ tabled.
        const std::uint32_t h = hash_u32(ps.ph ^ (cx.jitter_hash[size_t(j)] + (ps.ph << 6) + (ps.ph >> 2)));
        const float jitter = hash_to_unit(h);
        if (by_vectors) {
#if SSDO_SSE2
            const __m128 vj = _mm_set1_ps(jitter);
            const __m128 wx = _mm_set1_ps(w.x), wy = _mm_set1_ps(w.y), wz = _mm_set1_ps(w.z);
            const __m128 Px = _mm_set1_ps(ps.P.x), Py = _mm_set1_ps(ps.P.y), Pz = _mm_set1_ps(ps.P.z);
            for (int k = 0; k < K; k += 4, p += 4) {
                const __m128 kf = _mm_setr_ps(float(k), float(k + 1), float(k + 2), float(k + 3));
                const __m128 rk = _mm_mul_ps(vr, _mm_add_ps(kf, vj));
                __m128 t = pow2 ? _mm_mul_ps(rk, vinvK) : _mm_div_ps(rk, vK);
                if (k + 4 == K)  // the segment's end: t = r exactly
                    t = _mm_or_ps(_mm_and_ps(cx.last_lane, vr), _mm_andnot_ps(cx.last_lane, t));
                _mm_store_ps(&c.qx[p], _mm_add_ps(Px, _mm_mul_ps(t, wx)));
                _mm_store_ps(&c.qy[p], _mm_add_ps(Py, _mm_mul_ps(t, wy)));
                _mm_store_ps(&c.qz[p], _mm_add_ps(Pz, _mm_mul_ps(t, wz)));
            }
#endif
        } else {
            for (int k = 0; k < K; ++k, ++p) {
                const float t = k + 1 < K ? r * (float(k) + jitter) / float(K) : r;
                c.qx[p] = ps.P.x + t * w.x;
                c.qy[p] = ps.P.y + t * w.y;
                c.qz[p] = ps.P.z + t * w.z;
            }
        }
    }
    c.on_screen = locate_points<Ortho>(cx, c) & low_bits(c.n);
}

// Under an environment map, the occluded directions' look-ups (add_light) are found here
// and their texels prefetched, and read a chunk later in stage 3: the table is ~1 MB at
// the defaults, and the look-ups land all over it.
inline std::uint64_t occluded_directions(const Chunk& c) { return low_bits(c.j1 - c.j0) & ~c.open; }

inline void tap_occluded_directions(const Context& cx, Chunk& c)
{
    if (!cx.env_table)
        return;
    for (std::uint64_t m = occluded_directions(c); m; m &= m - 1) {
        const int d = __builtin_ctzll(m);
        c.tap[d] = env_tap(cx, glm::vec3(c.wx[d], c.wy[d], c.wz[d]));
        cx.env_table->prefetch(c.tap[d]);
    }
}

#if SSDO_AVX2
// tap_occluded_directions for the AVX2 kernels: the taps of eight directions at a time,
// without branches (the fold to the lower hemisphere is taken at random), by env_tap's
// and EnvTable::tap's operations per lane: the same bits. A group of eight with no
// occluded direction is passed over (most are, as most directions are open); of the
// others only the occluded directions' taps are kept and prefetched (and read).
SSDO_TARGET_AVX2 void tap_occluded_directions_avx2(const Context& cx, Chunk& c)
{
    const std::uint64_t occ = occluded_directions(c);
    if (!cx.env_table || !occ)
        return;
    const detail::EnvTable& et = *cx.env_table;
    const int nd = c.j1 - c.j0;
    const float R = float(et.resolution());
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f), minus_one = _mm256_set1_ps(-1.0f);
    const __m256 half = _mm256_set1_ps(0.5f * R), hi = _mm256_set1_ps(R + 0.999f), point5 = _mm256_set1_ps(0.5f);
    const __m256 big = _mm256_set1_ps(3.0e38f), abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256i stride = _mm256_set1_epi32(et.stride()), three = _mm256_set1_epi32(3);
    const float* Rm = cx.cam_to_world;
    __m256 Rw[9];
    for (int k = 0; k < 9; ++k)
        Rw[k] = _mm256_set1_ps(Rm[k]);
    alignas(32) std::int32_t off[8];
    alignas(32) float txs[8], tys[8];
    for (int g = 0; g < nd; g += 8) {
        const unsigned group = unsigned(occ >> g) & 0xffu;
        if (!group)
            continue;
        const __m256 wx = _mm256_loadu_ps(&c.wx[g]), wy = _mm256_loadu_ps(&c.wy[g]), wz = _mm256_loadu_ps(&c.wz[g]);
        // env_tap: to_world(w), each row left to right.
        const __m256 x = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(Rw[0], wx), _mm256_mul_ps(Rw[1], wy)), _mm256_mul_ps(Rw[2], wz));
        const __m256 y = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(Rw[3], wx), _mm256_mul_ps(Rw[4], wy)), _mm256_mul_ps(Rw[5], wz));
        const __m256 z = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(Rw[6], wx), _mm256_mul_ps(Rw[7], wy)), _mm256_mul_ps(Rw[8], wz));
        // EnvTable::tap.
        const __m256 l1 = _mm256_add_ps(_mm256_add_ps(_mm256_and_ps(x, abs_mask), _mm256_and_ps(y, abs_mask)),
                                        _mm256_and_ps(z, abs_mask));
        const __m256 good = _mm256_and_ps(_mm256_cmp_ps(l1, zero, _CMP_GT_OQ), _mm256_cmp_ps(l1, big, _CMP_LT_OQ));
        __m256 u = _mm256_and_ps(_mm256_div_ps(x, l1), good), v = _mm256_and_ps(_mm256_div_ps(z, l1), good);
        const __m256 su = _mm256_blendv_ps(one, minus_one, _mm256_cmp_ps(u, zero, _CMP_LT_OQ));
        const __m256 sv = _mm256_blendv_ps(one, minus_one, _mm256_cmp_ps(v, zero, _CMP_LT_OQ));
        const __m256 fu = _mm256_mul_ps(_mm256_sub_ps(one, _mm256_and_ps(v, abs_mask)), su);
        const __m256 fv = _mm256_mul_ps(_mm256_sub_ps(one, _mm256_and_ps(u, abs_mask)), sv);
        const __m256 lower = _mm256_cmp_ps(y, zero, _CMP_LT_OQ);
        u = _mm256_blendv_ps(u, fu, lower), v = _mm256_blendv_ps(v, fv, lower);
        __m256 fx = _mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(u, one), half), point5);
        __m256 fy = _mm256_add_ps(_mm256_mul_ps(_mm256_add_ps(v, one), half), point5);
        // std::clamp(f, 0, hi) is (f < 0 ? 0 : hi < f ? hi : f), NaN passing through; then
        // a NaN becomes the centre.
        fx = _mm256_blendv_ps(fx, hi, _mm256_cmp_ps(hi, fx, _CMP_LT_OQ));
        fx = _mm256_blendv_ps(fx, zero, _mm256_cmp_ps(fx, zero, _CMP_LT_OQ));
        fy = _mm256_blendv_ps(fy, hi, _mm256_cmp_ps(hi, fy, _CMP_LT_OQ));
        fy = _mm256_blendv_ps(fy, zero, _mm256_cmp_ps(fy, zero, _CMP_LT_OQ));
        fx = _mm256_blendv_ps(half, fx, _mm256_cmp_ps(fx, zero, _CMP_GE_OQ));
        fy = _mm256_blendv_ps(half, fy, _mm256_cmp_ps(fy, zero, _CMP_GE_OQ));
        const __m256i ix = _mm256_cvttps_epi32(fx), iy = _mm256_cvttps_epi32(fy);
        _mm256_store_ps(txs, _mm256_sub_ps(fx, _mm256_cvtepi32_ps(ix)));
        _mm256_store_ps(tys, _mm256_sub_ps(fy, _mm256_cvtepi32_ps(iy)));
        _mm256_store_si256(reinterpret_cast<__m256i*>(off),
                           _mm256_mullo_epi32(_mm256_add_epi32(_mm256_mullo_epi32(iy, stride), ix), three));
        for (unsigned m = group; m; m &= m - 1) {
            const int l = __builtin_ctz(m);
            c.tap[g + l] = detail::EnvTable::Tap{et.data() + off[l], txs[l], tys[l]};
            et.prefetch(c.tap[g + l]);
        }
    }
}
#endif

// Whether stage 3 reads each direction's sender (shade_sample: the bounce, and bent
// normals, which take a direction's outcome from it); without them it takes c.open alone.
inline bool reads_senders(const Context& cx) { return cx.want_bent || cx.want_indirect; }

// Stage 2: the depth tests; per direction, the first occluded point names the sender,
// whose data the bounce will read (prefetched), and the open ones' environment look-ups.
template <bool Ortho, bool Wide>
void test_chunk(const Context& cx, PixelState& ps, Chunk& c)
{
    std::uint64_t occ;
#if SSDO_AVX2
    if constexpr (Wide)
        occ = test_points_avx2<Ortho>(cx, c);
    else
#endif
        occ = test_points<Ortho>(cx, c);
    c.occluded = occ & c.on_screen;
    const int K = cx.s.line_steps;
    if constexpr (Wide) {
        // Step-major points: step k's bits are the directions' row k. Direction by
        // direction the first occluded step is the lowest row with its bit set.
        const int nd = c.j1 - c.j0;
        std::uint64_t open = low_bits(nd);  // the directions no step has occluded yet
        // When no sender is read, the tests are counted row by row, without a
        // data-dependent loop over the directions a row occludes.
        const bool want_senders = reads_senders(cx);
        if (want_senders)
            for (int d = 0; d < nd; ++d)
                c.sender[d] = -1;
        for (int k = 0; k < K && open; ++k) {
            std::uint64_t first = (c.occluded >> (k * nd)) & open;
            open &= ~first;
            if (!want_senders) {
                ps.tests += std::uint64_t(k + 1) * std::uint64_t(__builtin_popcountll(first));
                continue;
            }
            for (; first; first &= first - 1) {
                const int d = __builtin_ctzll(first);
                ps.tests += std::uint64_t(k + 1);  // as below: up to the first hit
                const std::int64_t j = c.idx[k * nd + d];
                c.sender[d] = j;
                if (cx.senders)
                    __builtin_prefetch(&cx.senders[size_t(j)]);
            }
        }
        ps.tests += std::uint64_t(K) * std::uint64_t(__builtin_popcountll(open));
        c.open = open;
#if SSDO_AVX2
        tap_occluded_directions_avx2(cx, c);
#endif
        return;
    }
    const std::uint64_t per_dir = low_bits(K);
    c.open = 0;
    for (int d = 0, p = 0; d < c.j1 - c.j0; ++d, p += K) {
        const std::uint64_t bits = (c.occluded >> p) & per_dir;
        if (!bits) {
            ps.tests += std::uint64_t(K);
            c.sender[d] = -1;
            c.open |= std::uint64_t(1) << d;
            continue;
        }
        const int k = __builtin_ctzll(bits);
        ps.tests += std::uint64_t(k + 1);  // the tests a one-at-a-time loop makes: up to the first hit
        const std::int64_t j = c.idx[p + k];
        c.sender[d] = j;
        if (cx.senders)
            __builtin_prefetch(&cx.senders[size_t(j)]);
    }
    tap_occluded_directions(cx, c);
}

// Stage 3: what each direction found, added in direction order.
void shade_chunk(const Context& cx, PixelState& ps, const Chunk& c)
{
    if (!reads_senders(cx)) {
        // AO, and the direct light of a map: shade_sample() would only count the open
        // directions and add the occluded ones' look-ups, in direction order — as here,
        // without a branch on each direction's outcome.
        ps.open += __builtin_popcountll(c.open);
        if (cx.want_direct && !cx.env_constant)
            for (std::uint64_t m = occluded_directions(c); m; m &= m - 1)
                add_light(cx, ps, c.tap[__builtin_ctzll(m)]);
        return;
    }
    const glm::vec3 no_hit(0.0f);
    if (!cx.want_bent) {
        // The bounce without bent normals: likewise only the occluded directions are
        // visited, in direction order (their look-ups and their bounce have sums of
        // their own). Kept apart from the block above: one loop for both, with the bounce
        // behind a test, made the map's direct light 2–4 % slower (3 alternating pairs).
        ps.open += __builtin_popcountll(c.open);
        for (std::uint64_t m = occluded_directions(c); m; m &= m - 1) {
            const int d = __builtin_ctzll(m);
            if (cx.want_direct && !cx.env_constant)
                add_light(cx, ps, c.tap[d]);
            add_bounce(cx, ps, size_t(c.sender[d]), no_hit);
        }
        return;
    }
    for (int j = c.j0; j < c.j1; ++j) {
        const std::int64_t s = c.sender[j - c.j0];
        const int d = j - c.j0;
        shade_sample(cx, ps, ps.pat[j], glm::vec3(c.wx[d], c.wy[d], c.wz[d]), s >= 0, s >= 0 ? size_t(s) : 0, no_hit,
                     &c.tap[d]);
    }
}

// Every valid pixel of tile t, through the pipeline.
template <bool Ortho, bool Wide>
void estimate_tile(const Context& cx, const Tile& t, const Outputs& out, Counters& cnt)
{
    const Frame& f = cx.frame;
    const int K = cx.s.line_steps;
    const int per_chunk = std::max(1, kChunkProbes / K);  // directions per chunk
    // At most three chunks are in flight, so at most three pixels: a ring of four states
    // never reuses one that is still being shaded.
    PixelState ring[4];
    IrradianceMemo memo;
    TilePattern pattern(cx, t);
    Chunk chunks[3]{};  // zeroed: the vector loops read up to 7 points past a chunk's end (ignored)
    int pixels = 0;                  // pixels begun
    int x = t.x0, y = t.y0, j = 0;  // the next chunk starts at direction j of pixel (x, y)
    auto next_chunk = [&](Chunk& c) {
        if (j == 0) {  // a new pixel: the next valid one
            for (;;) {
                if (x >= t.x1)
                    x = t.x0, ++y;
                if (y >= t.y1)
                    return false;
                if (f.valid[size_t(y) * size_t(f.width) + size_t(x)])
                    break;
                ++x;  // background: AO 1, no light, never estimated
            }
            begin_pixel(cx, x, y, pattern.at(x, y), ring[pixels % 4]);
            ++pixels;
        }
        c.slot = (pixels - 1) % 4;
        c.j0 = j;
        c.j1 = std::min(cx.spp, j + per_chunk);
        c.n = (c.j1 - c.j0) * K;
        c.last = c.j1 == cx.spp;
        project_chunk<Ortho, Wide>(cx, ring[c.slot], c);
        j = c.last ? 0 : c.j1;
        if (c.last)
            ++x;
        return true;
    };
    int made = 0, tested = 0, shaded = 0;
    bool more = true;
    for (;;) {
        if (more && next_chunk(chunks[made % 3]))
            ++made;
        else
            more = false;
        while (tested < made - (more ? 1 : 0)) {
            Chunk& c = chunks[tested++ % 3];
            test_chunk<Ortho, Wide>(cx, ring[c.slot], c);
        }
        while (shaded < tested - (more ? 1 : 0)) {
            const Chunk& c = chunks[shaded++ % 3];
            shade_chunk(cx, ring[c.slot], c);
            if (c.last)
                end_pixel(cx, ring[c.slot], out, cnt, memo);
        }
        if (!more)
            return;
    }
}

#if SSDO_AVX2
// The tile loop with the AVX2 kernels, and everything it calls inlined here (flatten) and
// so compiled for AVX2 too: three-operand VEX forms instead of register copies.
template <bool Ortho>
SSDO_TARGET_AVX2 __attribute__((flatten)) void estimate_tile_avx2(const Context& cx, const Tile& t,
                                                                  const Outputs& out, Counters& cnt)
{
    estimate_tile<Ortho, true>(cx, t, out, cnt);
}
#endif

template <bool Ortho>
void estimate_tile_any(const Context& cx, const Tile& t, const Outputs& out, Counters& cnt)
{
#if SSDO_AVX2
    if (cx.wide)
        return estimate_tile_avx2<Ortho>(cx, t, out, cnt);
#endif
    estimate_tile<Ortho, false>(cx, t, out, cnt);
}

std::atomic<bool> g_allow_wide{true};

using detail::clamp_finite;
using detail::kMaxLight;

Status compute_impl(Result& dst, const Frame& frame, const Environment& env, const Settings& s, int nthreads,
                    Counters* counters, const Occluders* occluders)
{
    if (Status st = s.validate(); !st)
        return st;
    if (Status st = frame.validate(); !st)
        return st;
    detail::RayVisibility rays;
    if (occluders) {
        if (occluders->empty())
            return Status::Error("peel: the occluders are empty (not built, or their build failed)");
        if (!occluders->matches(frame))
            return Status::Error("peel: the occluders were built for another frame (data window or camera differ)");
        rays.init(frame, *occluders, s);
    }

    Context cx{frame, s, env, false, false, false, false, false, {0, 0, 0}, 0, 0, 0, 0, 0, 0,
               false, 0, 0, 0, 0, 0, 0, {}, {}, nullptr, nullptr, {}, nullptr, nullptr, nullptr, false, {}, {}, {}};
    cx.want_ao = (s.effects & kEffectAO) != 0;
    cx.want_direct = (s.effects & kEffectDirect) != 0;
    // The bounce needs the senders' direct radiance: without the AOV there is no effect.
    cx.want_indirect = (s.effects & kEffectIndirect) != 0 && !frame.direct.empty();
    cx.want_bent = s.bent_normals;
    cx.env_constant = env.is_constant();
    env.mean(cx.env_mean);
    const detail::Derived dv = detail::Derived::of(s, frame);  // core/derived.h
    cx.M = dv.M;
    cx.spp = dv.spp;
    cx.sender_area = dv.sender_area;
    cx.env_solid_angle = dv.env_solid_angle;
    cx.bias_dist = dv.bias_dist;
    cx.range_dist = dv.range_dist;
    cx.ortho = dv.ortho;
    cx.fx = dv.fx, cx.fy = dv.fy, cx.cx = dv.cx, cx.cy = dv.cy;
    cx.width_f = dv.width_f, cx.height_f = dv.height_f;
    cx.rays = occluders ? &rays : nullptr;
    cx.wide = detail::wide_kernels_active();
    // The environment pre-filtered to that solid angle, as a table (env_table.h), and the
    // map's cosine-weighted mean about each normal: both kept with the environment
    // (EnvCache), so the frames of a sequence build them once.
    std::shared_ptr<const detail::EnvTable> env_table;
    if (cx.want_direct && !cx.env_constant) {
        env_table = detail::EnvCache::table(env, cx.env_solid_angle, nthreads);
        cx.env_table = env_table.get();
        cx.irradiance = &detail::EnvCache::irradiance(env, nthreads);
    }
    {
        // Directions go to world space with the transpose of world_to_camera's rotation
        // part, as Camera::camera_to_world_dir does (it also normalises; the look-up
        // does not need that).
        const Mat4d& m = frame.camera.world_to_camera;
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 3; ++i)
                cx.cam_to_world[3 * j + i] = float(m[size_t(4 * i + j)]);
    }

    // Each pixel gets a whole stratified set of its own — a Hammersley set of spp points
    // (u1 = (k + ξ)/spp radial, u2 = radical inverse azimuthal) — so that its own estimate
    // has low variance even where the blur cannot merge it with its block (silhouettes).
    // Interleaving offsets the sets of the M² pixels of a block against each other by
    // ξ = (set + ½)/M² in both coordinates: the block's union is spp·M² distinct,
    // evenly spread directions, which the blur then merges.
    const int M2 = cx.M * cx.M;
    cx.pattern.resize(size_t(cx.spp) * size_t(M2));
    for (int set = 0; set < M2; ++set) {
        const float xi = (float(set) + 0.5f) / float(M2);
        for (int k = 0; k < cx.spp; ++k)
            cx.pattern[size_t(set) * size_t(cx.spp) + size_t(k)] =
                cosine_hemisphere((float(k) + xi) / float(cx.spp), wrap_add(radical_inverse2(std::uint32_t(k)), xi));
    }

#if SSDO_SSE2
    cx.last_lane = _mm_castsi128_ps(_mm_setr_epi32(0, 0, 0, -1));
#endif
    cx.jitter_hash.assign(size_t(cx.spp) + 8, 0u);
    for (int k = 0; k < cx.spp; ++k)
        cx.jitter_hash[size_t(k)] = hash_u32(std::uint32_t(k)) + 0x9e3779b9u;
    for (auto* v : {&cx.pat_x, &cx.pat_y, &cx.pat_z})
        v->assign(cx.pattern.size() + 8, 0.0f);
    for (size_t i = 0; i < cx.pattern.size(); ++i)
        cx.pat_x[i] = cx.pattern[i].x, cx.pat_y[i] = cx.pattern[i].y, cx.pat_z[i] = cx.pattern[i].z;

    const int W = frame.width, H = frame.height;
    const size_t n = frame.pixels();

    // compute()'s tiles (the estimate's loop below).
    const int tile = 32;
    const int tiles_x = (W + tile - 1) / tile, tiles_y = (H + tile - 1) / tile;
    // Plan rule: a tile where no occluder can lie within r_max is not sampled; its open
    // result is written directly (the rule and its proof: estimate/tile_skip.cpp).
    detail::TileSkip skip;
    skip.init(frame, s, env, cx.want_direct, cx.rays != nullptr, tile);

    // The frame packed for the depth tests (32 bytes a pixel; the ray-cast path does not
    // test depths), in rows; after each band of a tile's height, its tiles' skip
    // statistics, from the positions and normals just read (in cache: a pass of their
    // own read them from memory again, ~11 ms a 1080p frame on one core). Each band is
    // gathered by the chunk its first row is in.
    TexelBuffer<DepthTexel> texels;
    TexelBuffer<SenderTexel> senders;
    std::vector<float> thick, hidden;  // the thickness model (thickness.h), folded into the texels
    if (!cx.rays) {
        detail::infer_thickness(thick, &hidden, frame, s.thickness, dv.range_dist, nthreads);
        skip.set_hidden(hidden.data());
        texels.allocate(n);
        if (cx.want_indirect)
            senders.allocate(n);
        parallel_for(H, tile, nthreads, [&](int ya, int yb) {  // a band a chunk
            const float nan = std::numeric_limits<float>::quiet_NaN();
            for (int y0 = ya; y0 < yb;) {
                const int y1 = std::min(yb, (y0 / tile + 1) * tile);  // to the end of y0's band
                for (size_t i = size_t(y0) * size_t(W); i < size_t(y1) * size_t(W); ++i) {
                    DepthTexel& t = texels[i];
                    // An untrusted pixel (Frame::untrusted: its own point is never used) is
                    // not known to be empty: its texel is its nearest trusted 4-neighbour's,
                    // which a test point there then meets (not an open hole).
                    const size_t j = frame.valid[i] ? i : detail::untrusted_stand_in(frame, i);
                    if (j == size_t(-1)) {
                        t = DepthTexel{nan, 0, 0, 0, 0, 0, nan, 0};
                        continue;
                    }
                    const glm::vec3 S(frame.position[3 * j], frame.position[3 * j + 1], frame.position[3 * j + 2]);
                    const glm::vec3 NS(frame.normal[3 * j], frame.normal[3 * j + 1], frame.normal[3 * j + 2]);
                    t = DepthTexel{S.z, NS.x, NS.y, NS.z, glm::dot(S, NS), thick[j] + cx.bias_dist, hidden[j], 0};
                    if (cx.want_indirect)
                        senders[i] =
                            SenderTexel{S.x, S.y, frame.direct[3 * j], frame.direct[3 * j + 1], frame.direct[3 * j + 2]};
                }
                if (y0 % tile == 0)
                    skip.gather_band(y0 / tile);
                y0 = y1;
            }
        });
        cx.texels = texels.data();
        cx.senders = cx.want_indirect ? senders.data() : nullptr;
        // Folded into the texels and read by the tile skip's gather_band() only: not
        // needed past the packing (8 bytes a pixel off the estimate's peak memory).
        skip.set_hidden(nullptr);
        std::vector<float>().swap(thick);
        std::vector<float>().swap(hidden);
    }
    // The layers on huge pages where the kernel allows (core/huge_pages.h): fewer faults.
    std::vector<float> ao, direct, indirect, bent;
    detail::assign_huge(ao, n, 1.0f);
    if (cx.want_direct && !cx.env_constant)  // constant: made after the blur (lower peak memory)
        detail::assign_huge(direct, 3 * n, 0.0f);
    if (cx.want_indirect)
        detail::assign_huge(indirect, 3 * n, 0.0f);
    if (cx.want_bent)
        detail::assign_huge(bent, 3 * n, 0.0f);

    // Per-tile counters, summed in tile order afterwards: deterministic totals.
    std::vector<Counters> tile_counts(size_t(tiles_x) * size_t(tiles_y));
    parallel_for_tiles(W, H, tile, nthreads, [&](const Tile& t) {
        // Counted on the stack, stored once: the tiles' counters share cache lines (64
        // bytes each, at the vector's alignment), and the other thread's tile is often the
        // neighbour, so counting in place — five updates a pixel — made those lines
        // ping-pong between the cores (the estimate 20 % slower, depending on the heap
        // address the vector got).
        Counters cnt;
        const Outputs out{ao.data(), cx.want_direct && !cx.env_constant ? direct.data() : nullptr,
                          cx.want_indirect ? indirect.data() : nullptr, cx.want_bent ? bent.data() : nullptr};
        if (skip.open(t)) {
            if (out.direct || out.bent)
                shade_open_tile(cx, t, out, cnt);
            else
                skip.fill(t, ao, direct, cnt);
        } else if (!cx.rays) {
            if (cx.ortho)
                estimate_tile_any<true>(cx, t, out, cnt);
            else
                estimate_tile_any<false>(cx, t, out, cnt);
        } else {
            // Embree traversal slows down by orders of magnitude on denormals, and workers do
            // not inherit the caller's FP mode; the plain path keeps its mode (and bits).
            detail::DenormalsGuard guard;
            IrradianceMemo memo;
            for (int y = t.y0; y < t.y1; ++y)
                for (int x = t.x0; x < t.x1; ++x)
                    if (frame.valid[size_t(y) * size_t(W) + size_t(x)])  // background: AO 1, never estimated
                        estimate_pixel_rays(cx, x, y, out, cnt, memo);
        }
        tile_counts[size_t(t.y0 / tile) * size_t(tiles_x) + size_t(t.x0 / tile)] = cnt;
    });
    texels.release();  // not needed past the estimate: lower peak memory
    senders.release();
    cx.senders = nullptr;
    cx.texels = nullptr;

    if (dv.blur_radius > 0) {
        // One pass for every layer (the weights are the geometry's); a constant
        // environment's direct light is made from the blurred AO below.
        std::vector<float> no_layer;
        geometry_blur({{&ao, 1}, {cx.env_constant ? &no_layer : &direct, 3}, {&indirect, 3}, {&bent, 3}}, frame,
                      dv.blur_radius, s.blur_depth_tolerance, nthreads);
    }

    // A constant environment's direct light is AO · L (the blur is linear, so blurring
    // AO · L is AO's blur times L): made from the blurred AO (in the compose loop below,
    // before AO's clamp), one blur fewer.
    const bool direct_from_ao = cx.want_direct && cx.env_constant;
    if (direct_from_ao)
        detail::assign_huge(direct, 3 * n, 0.0f);
    std::vector<float> beauty;
    if ((cx.want_direct || cx.want_indirect) && !frame.albedo.empty())
        detail::assign_huge(beauty, 3 * n, 0.0f);

    // Compose: clamp to the layers' ranges (finite, AO in [0,1], light ≥ 0), bent
    // normals renormalised after the blur, beauty from albedo. Pixel by pixel, so rows
    // in parallel give the same bits; row by row, so the beauty reads the light layers'
    // rows while they are in cache (one pass over memory instead of two).
    const bool multibounce = s.multibounce && !frame.albedo.empty();
    parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            const size_t i0 = size_t(y) * size_t(W), i1 = i0 + size_t(W);
            if (direct_from_ao)  // clamped as it is made (background: 0)
                for (size_t i = i0; i < i1; ++i)
                    if (frame.valid[i])
                        for (int c = 0; c < 3; ++c)
                            direct[3 * i + size_t(c)] = clamp_finite(ao[i] * cx.env_mean[c], 0.0f, kMaxLight);
            for (size_t i = i0; i < i1; ++i) {
                float a = clamp_finite(ao[i], 0.0f, 1.0f);
                if (multibounce && frame.valid[i]) {
                    float rho = (frame.albedo[3 * i] + frame.albedo[3 * i + 1] + frame.albedo[3 * i + 2]) / 3.0f;
                    a = multibounce_ao(a, rho);
                }
                ao[i] = a;
            }
            for (auto* buf : {direct_from_ao ? nullptr : &direct, &indirect})
                if (buf && !buf->empty())
                    for (size_t k = 3 * i0; k < 3 * i1; ++k)
                        (*buf)[k] = clamp_finite((*buf)[k], 0.0f, kMaxLight);
            if (!bent.empty())
                for (size_t i = i0; i < i1; ++i)
                    detail::normalize_bent(bent, i);
            if (!beauty.empty())
                detail::compose_beauty_pixels(frame, direct, indirect, s.beauty_include_direct, beauty.data(), i0, i1);
        }
    });

    Result r;
    r.width = W;
    r.height = H;
    r.beauty = std::move(beauty);
    if (cx.want_ao)
        r.ao = std::move(ao);
    r.direct = std::move(direct);
    r.indirect = std::move(indirect);
    r.bent = std::move(bent);
    dst = std::move(r);

    if (counters) {
        Counters total_count;
        total_count.pixels_total = n;
        for (const Counters& c : tile_counts) {
            total_count.pixels_estimated += c.pixels_estimated;
            total_count.samples += c.samples;
            total_count.depth_tests += c.depth_tests;
            total_count.env_lookups += c.env_lookups;
            total_count.rays += c.rays;
            total_count.tiles_skipped += c.tiles_skipped;
            total_count.pixels_skipped += c.pixels_skipped;
        }
        *counters = total_count;
    }
    return Status::OK();
}

}  // namespace

namespace detail {

void allow_wide_kernels(bool allow) { g_allow_wide = allow; }

bool wide_kernels_active()
{
#if SSDO_AVX2
    static const bool has_avx2 = __builtin_cpu_supports("avx2");
    return has_avx2 && g_allow_wide;
#else
    return false;
#endif
}

}  // namespace detail

Status compute(Result& dst, const Frame& frame, const Environment& env, const Settings& settings, int nthreads,
               Counters* counters)
{
    // The horizon-based alternatives (GTAO, visibility bitmask) have their own loop.
    if (settings.estimator != Settings::Estimator::SSDO)
        return compute_horizon(dst, frame, env, settings, nthreads, counters);
    return detail::guarded("", "estimating",
                           [&] { return compute_impl(dst, frame, env, settings, nthreads, counters, nullptr); });
}

Status compute(Result& dst, const Frame& frame, const Environment& env, const Settings& settings,
               const Occluders& occluders, int nthreads, Counters* counters)
{
    if (settings.estimator != Settings::Estimator::SSDO)  // the rays replace SSDO's per-sample depth test only
        return Status::Error(std::string("the depth-peel correction (Occluders) works with the SSDO estimator only, not ") +
                             (settings.estimator == Settings::Estimator::GTAO ? "GTAO" : "the visibility bitmask"));
    return detail::guarded("", "estimating",
                           [&] { return compute_impl(dst, frame, env, settings, nthreads, counters, &occluders); });
}

}  // namespace ssdo
