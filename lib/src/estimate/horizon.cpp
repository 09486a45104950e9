// SPDX-License-Identifier: Apache-2.0
// Horizon-based alternatives to the SSDO point-sample estimator (see horizon.h):
// Ground-Truth AO (Jimenez et al. 2016) and visibility bitmasks (Therrien et al. 2023).
//
// Both rest on the slice form of the AO integral (Jimenez et al. 2016, eqs. 2–3): with
// V the unit view vector (surface → camera) and, for a slice angle φ ∈ [0, π), the
// half-plane through V and the screen direction (cos φ, sin φ), a direction ω of the
// slice is ω(θ) = cos θ·V + sin θ·O (O the slice direction made orthogonal to V,
// θ ∈ (−π, π]), and
//     A = (1/π) ∫_0^π ‖n_p‖ ∫ V(θ) cos(θ − n) |sin θ| dθ dφ,
// where n_p is the normal projected into the slice plane and n its signed angle from V.
// (N·ω = ‖n_p‖ cos(θ − n) on the slice, |sin θ| dθ dφ is the solid angle.) The two
// estimators differ in how they find V(θ) from the depth buffer: GTAO assumes a height
// field (everything below the highest sample, the horizon, is occluded); the bitmask
// gives every surface a thickness (the paper's is constant; here it is the thickness
// model compute() uses, estimate/thickness.h) and marks the occluded part of the slice
// in 32 sectors, so light passes behind thin occluders. Both see a sample as its
// view-ray column of that thickness clipped to the ball of radius r (see the horizon
// search).
// Equation numbers are those of the ATVI-TR-16-01 technical report as we read it: eq. 2–3
// the slice form, eq. 4 the horizon search, eq. 5 the clamp to the normal hemisphere,
// eq. 7 the inner integral, eq. 10 the multibounce fit (compute.h).
#include "core/clamp.h"
#include "core/derived.h"
#include "core/guarded.h"
#include "core/huge_pages.h"
#include "core/compose.h"
#include "estimate/horizon.h"
#include "estimate/thickness.h"

#include "core/parallel.h"
#include "estimate/sampling.h"
#include "filter/blur.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <new>
#include <vector>

namespace ssdo {

namespace {

constexpr float kPi = 3.14159265358979323846f;
constexpr float kHalfPi = 0.5f * kPi;
constexpr int kSectors = 32;  // Therrien et al. 2023: one 32-bit word per slice
// GTAO's distance falloff (Jimenez et al. 2016, sec. 4): a sample's horizon is blended
// towards the tangent-plane horizon as its distance d goes from (1 − f)·r to r, so that
// occlusion fades out instead of stopping dead. Measured on the analytic corner
// (horizon_test.cpp, 32 slices × 32 steps), the AO bias against the closed form — a hard
// cut at r, the ray-traced definition — is +0.03…0.04 with f = 0.2, +0.02 with f = 0.05 and
// +0.01 with no band: the horizon is a maximum, so any fade lowers it. Offline there is no
// temporal popping to hide, so the band is 0 (a hard cut); the code keeps the ramp.
constexpr float kGtaoFalloff = 0.0f;

// acos with |error| < 7e-5 rad (Abramowitz & Stegun 4.4.45), branch-free but for the
// sign: the hot loops take 2–4 of these per slice, libm's acos would dominate them.
inline float fast_acos(float x)
{
    x = std::clamp(x, -1.0f, 1.0f);
    const float ax = std::fabs(x);
    float r = std::sqrt(1.0f - ax) * (1.5707288f + ax * (-0.2121144f + ax * (0.0742610f - 0.0187293f * ax)));
    return x >= 0 ? r : kPi - r;
}

// An angle of the slice with its cosine and sine (so that the closed forms below need no
// further trigonometry).
struct Angle {
    float t, c, s;
};

// The cosine-weighted slice measure, integrated from 0 to θ:
//   G(θ) = ∫_0^θ cos(t − n) |sin t| dt.
// For θ ≥ 0 it is Jimenez et al.'s closed form of the inner integral (eq. 7; one half of
// â = ¼(−cos(2h₁ − n) + cos n + 2h₁ sin n) + ¼(−cos(2h₂ − n) + cos n + 2h₂ sin n)),
// F(θ) = ¼(−cos(2θ − n) + cos n + 2θ sin n); for θ < 0, |sin t| = −sin t gives −F(θ).
// The measure of an arc [a, b] is G(b) − G(a); of the whole normal hemisphere in the
// slice, [n − π/2, n + π/2], it is cos n + n sin n. cos(2θ − n) is expanded with the
// double-angle formulas.
inline float arc_F(const Angle& a, float cos_n, float sin_n)
{
    const float c2 = a.c * a.c - a.s * a.s, s2 = 2.0f * a.s * a.c;
    return 0.25f * (-(c2 * cos_n + s2 * sin_n) + cos_n + 2.0f * a.t * sin_n);
}
inline float arc_G(const Angle& a, float cos_n, float sin_n)
{
    float f = arc_F(a, cos_n, sin_n);
    return a.t >= 0 ? f : -f;
}

// The first moment of the same measure, for bent normals: ∫_0^θ ω(t) cos(t − n)|sin t| dt
// = BA(θ)·V + BB(θ)·O with, for t ≥ 0 (expanding cos(t − n) = cos t cos n + sin t sin n),
//   ∫ cos t cos(t − n) sin t dt = −cos n cos³t / 3 + sin n sin³t / 3,
//   ∫ sin t cos(t − n) sin t dt =  cos n sin³t / 3 + sin n (cos³t / 3 − cos t),
// taken from 0, and negated for θ < 0 as G is.
inline glm::vec2 arc_moment(const Angle& a, float cos_n, float sin_n)
{
    const float c = a.c, s = a.s;
    const float c3 = c * c * c, s3 = s * s * s;
    float ma = (-cos_n * c3 + sin_n * s3) / 3.0f + cos_n / 3.0f;
    float mb = (cos_n * s3) / 3.0f + sin_n * (c3 / 3.0f - c) + 2.0f * sin_n / 3.0f;
    return a.t >= 0 ? glm::vec2(ma, mb) : -glm::vec2(ma, mb);
}

// cos and sin of kπ/32, k = 0…32: the bitmask's sector boundaries are n − π/2 + kπ/32.
struct SectorTable {
    float c[kSectors + 1], s[kSectors + 1];
    SectorTable()
    {
        for (int k = 0; k <= kSectors; ++k) {
            double a = 3.14159265358979323846 * k / kSectors;
            c[k] = float(std::cos(a)), s[k] = float(std::sin(a));
        }
    }
};
const SectorTable kSectorTable;

struct Context {
    const Frame& frame;
    const Settings& s;
    bool bitmask;
    bool need_bent;
    int spp, M;
    float radius, search, search2, bias_dist;
    const float* thick = nullptr;   // per pixel: the thickness model (thickness.h)
    const float* hidden = nullptr;  // per pixel: the depth of the surface hidden behind it (thickness.h)
    float falloff_end, falloff_inv;  // GTAO: weight = clamp((falloff_end − d)·falloff_inv, 0, 1)
    bool ortho;
    float fx, fy, cx, cy, width_f, height_f;
    // Screen directions (cos φ, sin φ) of the unrotated slices, M² sets × spp; a pixel
    // rotates its set by its own angle δ.
    std::vector<glm::vec2> dirs;
};

struct PixelOut {
    float ao = 1.0f;
    glm::vec3 bent{0.0f};
};

// One slice of one pixel: what it found, in the measure of the slice form above.
struct SliceResult {
    float visible = 0;    // ‖n_p‖ ∫ V cos(θ − n)|sin θ| dθ over the slice
    float total = 0;      // the same with V = 1 (the unoccluded slice)
    glm::vec3 bent{0.0f};
};

// The border rule: where the view ray through screen point (qx, qy), past the frame's
// edge, meets the tangent plane of border pixel q. False where the ray grazes the plane
// or meets it behind the camera.
bool border_point(const Context& cx, const Frame& f, size_t q, float qx, float qy, glm::vec3& out)
{
    const glm::vec3 S(f.position[3 * q], f.position[3 * q + 1], f.position[3 * q + 2]);
    const glm::vec3 Nq(f.normal[3 * q], f.normal[3 * q + 1], f.normal[3 * q + 2]);
    const float u = (qx - cx.cx) / cx.fx, v = (cx.cy - qy) / cx.fy;
    // The ray o + t·dir: from the camera's centre (perspective) or the image plane (ortho).
    const glm::vec3 o = cx.ortho ? glm::vec3(u, v, 0.0f) : glm::vec3(0.0f);
    const glm::vec3 dir = cx.ortho ? glm::vec3(0.0f, 0.0f, -1.0f) : glm::vec3(u, v, -1.0f);
    const float den = glm::dot(Nq, dir);
    if (!(den * den > 0.01f * glm::dot(dir, dir) * glm::dot(Nq, Nq)))
        return false;
    const float t = glm::dot(Nq, S - o) / den;
    if (!(t > 0) || !std::isfinite(t))
        return false;
    out = o + t * dir;
    return true;
}

void estimate_pixel(const Context& cx, int x, int y, PixelOut& out, Counters& cnt)
{
    const Frame& f = cx.frame;
    const size_t W = size_t(f.width);
    const size_t i = size_t(y) * W + size_t(x);
    const glm::vec3 P(f.position[3 * i], f.position[3 * i + 1], f.position[3 * i + 2]);
    const glm::vec3 N(f.normal[3 * i], f.normal[3 * i + 1], f.normal[3 * i + 2]);
    // View vector, surface → camera.
    glm::vec3 V = cx.ortho ? glm::vec3(0, 0, 1) : -P;
    {
        float l = glm::length(V);
        V = l > 0 ? V / l : glm::vec3(0, 0, 1);
    }
    // Camera-space length of a one-pixel screen step, per unit of depth (perspective) or
    // absolute (orthographic): the projected radius of r in pixels is r / (depth · that).
    const float depth = cx.ortho ? 1.0f : -P.z;
    const float px_c = float(x) + 0.5f, py_c = float(y) + 0.5f;

    // Slice angles: the pixel's place in its M×M block picks an interleaved subset of the
    // block's spp·M² evenly spread angles; a per-pixel rotation δ ∈ [0, π/(spp·M²)), hashed
    // from the display coordinates and the seed, shifts them within their strata (fixed
    // along a sequence: no flicker; independent of threads).
    const int gx = x + f.origin_x, gy = y + f.origin_y;
    const int M = cx.M, M2 = M * M;
    const int set = ((gx % M + M) % M) + M * ((gy % M + M) % M);
    const std::uint32_t ph =
        hash_combine(hash_combine(cx.s.seed ^ 0x68e31da4u, std::uint32_t(gx)), std::uint32_t(gy));
    const int S = cx.spp, K = cx.s.line_steps;
    const float delta = kPi * hash_to_unit(ph) / float(S * M2);
    const float cd = std::cos(delta), sd = std::sin(delta);
    const glm::vec2* dirs = &cx.dirs[size_t(set) * size_t(S)];

    float vis_sum = 0, total_sum = 0;
    glm::vec3 bent_sum(0.0f);
    std::uint64_t tests = 0;
    for (int k = 0; k < S; ++k) {
        const float dx = dirs[k].x * cd - dirs[k].y * sd, dy = dirs[k].y * cd + dirs[k].x * sd;  // y down
        // The slice plane holds V and the camera-space direction of the screen line
        // (dx/fx, −dy/fy, 0); O is that direction made orthogonal to V.
        const float tx = dx / cx.fx, ty = -dy / cx.fy;
        const float step_len = std::sqrt(tx * tx + ty * ty);
        glm::vec3 O = glm::vec3(tx, ty, 0.0f) / step_len;
        O -= glm::dot(O, V) * V;
        const float ol = glm::length(O);
        if (!(ol > 1e-6f))
            continue;
        O /= ol;
        // Projected normal (Jimenez et al. 2016, sec. 3: n_p, its length ‖n_p‖ weighs the
        // slice, eq. 3) and its angle n from V, signed towards O; clamped to the view
        // hemisphere as XeGTAO does (a normal facing away from the camera in a slice).
        const glm::vec3 A = glm::cross(V, O);
        const glm::vec3 np = N - A * glm::dot(N, A);
        const float npl = glm::length(np);
        if (!(npl > 1e-6f))
            continue;
        const float cos_n = std::clamp(glm::dot(np, V) / npl, 0.0f, 1.0f);
        const float sign_n = glm::dot(np, O) >= 0 ? 1.0f : -1.0f;
        const float n = sign_n * fast_acos(cos_n);
        const float sin_n = sign_n * std::sqrt(std::max(0.0f, 1.0f - cos_n * cos_n));
        const float lo = n - kHalfPi;  // the slice's normal hemisphere is [n − π/2, n + π/2]

        const float r_px = std::min(cx.search / (depth * step_len), 4.0f * (cx.width_f + cx.height_f));
        const float jitter = hash_to_unit(hash_combine(ph, std::uint32_t(k)));

        // Horizon search, both sides (σ = +1 along +d, θ > 0; σ = −1, θ < 0). The start is
        // the tangent plane: cos(n + π/2) = −sin n, cos(n − π/2) = sin n.
        float horizon_cos[2] = {-sin_n, sin_n};
        std::uint32_t occluded = 0;
        // The stretch [t_front, t_back] of a sample's view-ray column (D = S − P, the column
        // S − tV) occludes: it raises the horizon (GTAO) or sets the sectors of its arc
        // (bitmask).
        auto occlude = [&](const glm::vec3& D, float t_front, float t_back, int side, float sigma, float low) {
            if (!(t_back >= t_front))
                return;  // the stretch ends before it reaches the ball
            const glm::vec3 F = D - t_front * V;  // the stretch's first point within r
            if (!(glm::dot(F, N) > cx.bias_dist))
                return;  // on or below the (biased) tangent plane: no occlusion
            const float f2 = glm::dot(F, F);
            const float inv_dist = 1.0f / std::sqrt(std::max(f2, 1e-30f));
            const float c = glm::dot(F, V) * inv_dist;  // cos of its angle from V
            if (!cx.bitmask) {
                // Eq. 4: the horizon is the maximum of the samples' cosines, each faded
                // towards the tangent plane by the falloff.
                float w = 1.0f;
                if (kGtaoFalloff > 0)
                    w = std::clamp((cx.falloff_end - f2 * inv_dist) * cx.falloff_inv, 0.0f, 1.0f);
                horizon_cos[side] = std::max(horizon_cos[side], low + (c - low) * w);
            } else {
                // Therrien et al. 2023, sec. 3: the sample's surface spans from its front
                // point to a back point `thickness` farther from the camera (both clipped
                // to the ball, above); the angles of the two bound the occluded arc, which
                // sets the sectors whose centres it covers (rounding, not the paper's
                // floor/ceil, so a plane's sliver sets no sector: unbiased on average).
                const glm::vec3 Bk = D - t_back * V;
                const float cb = glm::dot(Bk, V) / std::max(glm::length(Bk), 1e-30f);
                float ta = sigma * fast_acos(c);
                float tb = sigma * fast_acos(cb);
                float a = std::min(ta, tb), b = std::max(ta, tb);
                int ia = int(std::clamp((a - lo) / kPi, 0.0f, 1.0f) * kSectors + 0.5f);
                int ib = int(std::clamp((b - lo) / kPi, 0.0f, 1.0f) * kSectors + 0.5f);
                if (ib > ia) {
                    std::uint32_t bits = ib - ia >= 32 ? 0xffffffffu : ((1u << (ib - ia)) - 1u);
                    occluded |= bits << ia;
                }
            }
        };
        if (r_px >= 1.0f) {
            for (int side = 0; side < 2; ++side) {
                const float sigma = side == 0 ? 1.0f : -1.0f;
                const float low = horizon_cos[side];
                for (int j = 0; j < K; ++j) {
                    // Jittered steps, evenly spread from 1 px to the projected radius
                    // r_px. (XeGTAO spreads them quadratically, denser near the pixel; on
                    // the analytic corner at the default 4 steps that leaves the far part
                    // of the horizon — the highest occluder within r — undersampled: AO
                    // errors 0.02–0.065 against 0.017–0.053 evenly spread.)
                    float u = (float(j) + jitter) / float(K);
                    float off = 1.0f + u * (r_px - 1.0f);
                    float qx = px_c + sigma * off * dx, qy = py_c + sigma * off * dy;
                    if (!(qx == qx && qy == qy))
                        break;
                    // Past the frame's edge, the nearest border pixel's surface goes on as
                    // its tangent plane (the border rule, docs/thickness.md): the sample
                    // is where the step's view ray meets that plane.
                    const bool inside = qx >= 0 && qy >= 0 && qx < cx.width_f && qy < cx.height_f;
                    const float bx = std::clamp(qx, 0.0f, cx.width_f - 1.0f), by = std::clamp(qy, 0.0f, cx.height_f - 1.0f);
                    size_t q = size_t(by) * W + size_t(bx);
                    ++tests;
                    if (!f.valid[q])  // an untrusted pixel: its stand-in's surface (thickness.h)
                        q = detail::untrusted_stand_in(f, q);
                    if (q == i || q == size_t(-1))
                        continue;  // the background never occludes
                    glm::vec3 Sp(f.position[3 * q], f.position[3 * q + 1], f.position[3 * q + 2]);
                    if (!inside && !border_point(cx, f, q, qx, qy, Sp))
                        continue;
                    const glm::vec3 D = Sp - P;
                    // The sample stands for its view-ray column: the surface point and,
                    // behind it (away from the camera, along −V), the solid the depth buffer
                    // cannot see, as deep as the thickness model says (thickness.h, plus
                    // the bias, as compute()'s test: the bitmask's thickness, and GTAO's
                    // height field made finite). What occludes within r is the part of that
                    // column inside the ball of radius r around P: with D = S − P,
                    // a = D·V and p² = |D|² − a² (the column's squared distance from P),
                    // the column point S − tV lies within r for t ∈ [a − w, a + w],
                    // w = sqrt(r² − p²). A sample nearer than r is its own front point
                    // (t = 0); a farther one in front of P (a > 0, p < r) still occludes
                    // from t = a − w on, where the column enters the ball — a box whose
                    // front face is more than r in front of a wall still shadows the wall
                    // behind it, as the ray-traced definition (and compute()'s range
                    // check) has it.
                    const float d2 = glm::dot(D, D);
                    const float a_v = glm::dot(D, V);
                    const float p2 = std::max(0.0f, d2 - a_v * a_v);
                    if (!(p2 < cx.search2))
                        continue;  // the column passes farther than r: not a neighbour
                    const float w_ball = std::sqrt(cx.search2 - p2);
                    float t_front = 0.0f;
                    if (!(d2 <= cx.search2)) {
                        if (!(a_v > 0))
                            continue;  // beyond r and behind P: its column leaves the ball
                        t_front = a_v - w_ball;
                    }
                    // Two stretches of the column occlude: the slab [t_front, the
                    // thickness], and, past the surface hidden behind the sample's pixel
                    // (thickness.h; as deep behind S as hz is behind S's depth), the rest
                    // of the column within the ball.
                    const float t_end = a_v + w_ball;
                    occlude(D, t_front, std::min(cx.thick[q] + cx.bias_dist, t_end), side, sigma, low);
                    const float t_hidden = cx.hidden[q] + Sp.z + cx.bias_dist;  // hz − depth(S), plus the bias
                    occlude(D, std::max(t_front, t_hidden), t_end, side, sigma, low);
                }
            }
        }

        SliceResult sr;
        sr.total = npl * (cos_n + n * sin_n);
        if (!cx.bitmask && horizon_cos[0] == -sin_n && horizon_cos[1] == sin_n) {
            // No sample rose above the tangent plane: the whole hemisphere of the slice is
            // open (the closed form below would give the same up to rounding).
            sr.visible = sr.total;
            if (cx.need_bent) {
                const Angle e0{n + kHalfPi, -sin_n, cos_n}, e1{n - kHalfPi, sin_n, -cos_n};
                glm::vec2 m = arc_moment(e0, cos_n, sin_n) - arc_moment(e1, cos_n, sin_n);
                sr.bent = npl * (m.x * V + m.y * O);
            }
        } else if (!cx.bitmask) {
            // Horizon angles (eq. 4: h₁ = −acos(cos h₁), h₂ = +acos(cos h₂)), clamped to
            // the normal hemisphere (eq. 5), then the analytic inner integral (eq. 7).
            Angle h[2];
            for (int side = 0; side < 2; ++side) {
                const float sigma = side == 0 ? 1.0f : -1.0f;
                const float c = std::clamp(horizon_cos[side], -1.0f, 1.0f);
                const float t = sigma * fast_acos(c);
                if (sigma * (t - n) > kHalfPi)  // beyond the normal hemisphere: its edge
                    h[side] = {n + sigma * kHalfPi, -sigma * sin_n, sigma * cos_n};
                else
                    h[side] = {t, c, sigma * std::sqrt(std::max(0.0f, 1.0f - c * c))};
            }
            sr.visible = npl * (arc_F(h[1], cos_n, sin_n) + arc_F(h[0], cos_n, sin_n));
            if (cx.need_bent) {
                glm::vec2 m = arc_moment(h[0], cos_n, sin_n) - arc_moment(h[1], cos_n, sin_n);
                sr.bent = npl * (m.x * V + m.y * O);
            }
        } else {
            // AO of the slice = the cosine-weighted measure of its unoccluded sectors
            // (sector k spans [lo + kπ/32, lo + (k+1)π/32]); runs of free sectors are
            // integrated in closed form, so the result is the exact cosine-weighted
            // fraction of what the bitmask leaves open. The boundary lo + kπ/32 has
            // cos = sin n·cos(kπ/32) + cos n·sin(kπ/32), sin = sin n·sin(kπ/32) − cos n·cos(kπ/32).
            auto boundary = [&](int b) {
                const float ck = kSectorTable.c[b], sk = kSectorTable.s[b];
                return Angle{lo + kPi * float(b) / kSectors, sin_n * ck + cos_n * sk, sin_n * sk - cos_n * ck};
            };
            float vis = 0;
            glm::vec2 mom(0.0f);
            if (occluded == 0) {
                vis = cos_n + n * sin_n;
                if (cx.need_bent)
                    mom = arc_moment(boundary(kSectors), cos_n, sin_n) - arc_moment(boundary(0), cos_n, sin_n);
            } else {
                int k0 = -1;
                for (int b = 0; b <= kSectors; ++b) {
                    bool free_b = b < kSectors && !((occluded >> b) & 1u);
                    if (free_b && k0 < 0)
                        k0 = b;
                    if (!free_b && k0 >= 0) {
                        const Angle ta = boundary(k0), tb = boundary(b);
                        vis += arc_G(tb, cos_n, sin_n) - arc_G(ta, cos_n, sin_n);
                        if (cx.need_bent)
                            mom += arc_moment(tb, cos_n, sin_n) - arc_moment(ta, cos_n, sin_n);
                        k0 = -1;
                    }
                }
            }
            sr.visible = npl * vis;
            if (cx.need_bent)
                sr.bent = npl * (mom.x * V + mom.y * O);
        }
        vis_sum += sr.visible;
        total_sum += sr.total;
        bent_sum += sr.bent;
    }
    // Eq. 3's outer integral by the slices: the mean of ‖n_p‖·â over φ. It is divided by
    // the same quadrature of the unoccluded slices (whose exact mean is 1) rather than by
    // the slice count: a ratio estimator with the same limit, exact (AO = 1) on an open
    // plane for any slice count, and with less variance from the slice directions.
    out.ao = total_sum > 0 ? std::clamp(vis_sum / total_sum, 0.0f, 1.0f) : 1.0f;
    if (cx.need_bent) {
        float bl = glm::length(bent_sum);
        out.bent = (std::isfinite(bl) && bl > 1e-12f) ? bent_sum / bl : N;
    }
    cnt.samples += std::uint64_t(S);
    cnt.depth_tests += tests;
    cnt.pixels_estimated += 1;
}

Status compute_horizon_impl(Result& dst, const Frame& frame, const Environment& env, const Settings& s,
                            int nthreads, Counters* counters)
{
    if (s.estimator == Settings::Estimator::SSDO)
        return Status::Error("compute_horizon: estimator SSDO is compute()'s own");
    if (Status st = s.validate(); !st)
        return st;
    if (Status st = frame.validate(); !st)
        return st;

    const bool want_ao = (s.effects & kEffectAO) != 0;
    const bool want_direct = (s.effects & kEffectDirect) != 0;
    const bool want_bent = s.bent_normals;
    const bool env_constant = env.is_constant();
    float env_mean[3];
    env.mean(env_mean);

    Context cx{frame, s, s.estimator == Settings::Estimator::Bitmask, false, 0, 0, 0, 0, 0, 0, nullptr, nullptr,
               0, 0, false, 0, 0, 0, 0, 0, 0, {}};
    // The bent normal also aims the environment look-up of SSDO_direct under a map.
    cx.need_bent = want_bent || (want_direct && !env_constant);
    const detail::Derived dv = detail::Derived::of(s, frame);  // core/derived.h
    cx.spp = dv.spp;
    cx.M = dv.M;
    cx.radius = s.radius;
    cx.search = s.radius;
    cx.search2 = cx.search * cx.search;
    cx.falloff_end = cx.search;
    cx.falloff_inv = kGtaoFalloff > 0 ? 1.0f / (kGtaoFalloff * s.radius) : 3.0e38f;
    cx.bias_dist = dv.bias_dist;
    std::vector<float> thick, hidden;
    detail::infer_thickness(thick, &hidden, frame, s.thickness, dv.range_dist, nthreads);
    cx.thick = thick.data();
    cx.hidden = hidden.data();
    cx.ortho = dv.ortho;
    cx.fx = dv.fx, cx.fy = dv.fy, cx.cx = dv.cx, cx.cy = dv.cy;
    cx.width_f = dv.width_f, cx.height_f = dv.height_f;
    if (!(cx.fx > 0 && cx.fy > 0))
        return Status::Error("compute_horizon: camera has no focal length");

    // Unrotated slice directions: set `m` of the M² interleaved sets takes the angles
    // φ = π (k·M² + m)/(spp·M²), k = 0…spp−1.
    const int M2 = cx.M * cx.M;
    cx.dirs.resize(size_t(M2) * size_t(cx.spp));
    for (int m = 0; m < M2; ++m)
        for (int k = 0; k < cx.spp; ++k) {
            double phi = 3.14159265358979323846 * double(k * M2 + m) / double(cx.spp * M2);
            cx.dirs[size_t(m) * size_t(cx.spp) + size_t(k)] = glm::vec2(float(std::cos(phi)), float(std::sin(phi)));
        }

    const int W = frame.width, H = frame.height;
    const size_t n = frame.pixels();
    std::vector<float> ao, bent;  // on huge pages where the kernel allows (core/huge_pages.h)
    detail::assign_huge(ao, n, 1.0f);
    if (cx.need_bent)
        detail::assign_huge(bent, 3 * n, 0.0f);

    const int tile = 32;
    const int tiles_x = (W + tile - 1) / tile, tiles_y = (H + tile - 1) / tile;
    std::vector<Counters> tile_counts(size_t(tiles_x) * size_t(tiles_y));
    parallel_for_tiles(W, H, tile, nthreads, [&](const Tile& t) {
        Counters cnt;  // on the stack, stored once (as in ssdo.cpp: no false sharing)
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x) {
                size_t i = size_t(y) * size_t(W) + size_t(x);
                if (!frame.valid[i]) {
                    if (cx.need_bent)
                        for (int c = 0; c < 3; ++c)
                            bent[3 * i + size_t(c)] = frame.normal[3 * i + size_t(c)];
                    continue;  // background: AO 1, never estimated
                }
                PixelOut o;
                estimate_pixel(cx, x, y, o, cnt);
                ao[i] = o.ao;
                if (cx.need_bent)
                    for (int c = 0; c < 3; ++c)
                        bent[3 * i + size_t(c)] = o.bent[c];
            }
        tile_counts[size_t(t.y0 / tile) * size_t(tiles_x) + size_t(t.x0 / tile)] = cnt;
    });

    if (dv.blur_radius > 0) {
        // One pass for both layers (the weights are the geometry's; each gets the bits
        // a blur of it alone gives; an empty bent layer is passed over).
        geometry_blur({{&ao, 1}, {&bent, 3}}, frame, dv.blur_radius, s.blur_depth_tolerance, nthreads);
    }
    // Per pixel, rows in parallel (the same bits on any count): AO clamped, the bent normal
    // renormalised after the blur, the direct light from both, then the multibounce fit,
    // which applies to the SSAO layer only (as in compute()): SSDO_direct used the
    // single-bounce visibility.
    std::vector<float> direct;
    if (want_direct)
        detail::assign_huge(direct, 3 * n, 0.0f);
    const bool multibounce = s.multibounce && !frame.albedo.empty();
    std::vector<std::uint64_t> row_lookups(size_t(H), 0);
    parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            const size_t i0 = size_t(y) * size_t(W), i1 = i0 + size_t(W);
            std::uint64_t row_count = 0;  // stored once: neighbouring rows' counters share lines
            for (size_t i = i0; i < i1; ++i)
                ao[i] = frame.valid[i] ? detail::clamp_finite(ao[i], 0.0f, 1.0f) : 1.0f;
            if (!bent.empty())
                for (size_t i = i0; i < i1; ++i)
                    detail::normalize_bent(bent, i);
            if (want_direct)
                for (size_t i = i0; i < i1; ++i) {
                    if (!frame.valid[i])
                        continue;
                    float L[3] = {env_mean[0], env_mean[1], env_mean[2]};
                    if (!env_constant) {
                        // AO × the map pre-filtered over a cosine lobe's solid angle (π sr)
                        // about the bent normal: the unoccluded directions' mean light, to
                        // first order.
                        const float b[3] = {bent[3 * i], bent[3 * i + 1], bent[3 * i + 2]};
                        if (b[0] != 0 || b[1] != 0 || b[2] != 0) {
                            double wd[3];
                            frame.camera.camera_to_world_dir(b, wd);
                            env.lookup(wd, kPi, L);
                            ++row_count;
                        }
                    }
                    for (int c = 0; c < 3; ++c)
                        direct[3 * i + size_t(c)] = detail::clamp_finite(ao[i] * L[c], 0.0f, detail::kMaxLight);
                }
            if (multibounce)
                for (size_t i = i0; i < i1; ++i)
                    if (frame.valid[i]) {
                        float rho = (frame.albedo[3 * i] + frame.albedo[3 * i + 1] + frame.albedo[3 * i + 2]) / 3.0f;
                        ao[i] = multibounce_ao(ao[i], rho);
                    }
            row_lookups[size_t(y)] = row_count;
        }
    });
    std::uint64_t lookups = 0;
    for (std::uint64_t c : row_lookups)
        lookups += c;

    Result r;
    r.width = W;
    r.height = H;
    if (want_direct)  // no bounce: albedo × direct
        r.beauty = detail::compose_beauty(frame, direct, {}, s.beauty_include_direct, nthreads);
    if (want_ao)
        r.ao = std::move(ao);
    r.direct = std::move(direct);
    if (want_bent)
        r.bent = std::move(bent);
    dst = std::move(r);

    if (counters) {
        Counters total;
        total.pixels_total = n;
        for (const Counters& c : tile_counts) {
            total.pixels_estimated += c.pixels_estimated;
            total.samples += c.samples;
            total.depth_tests += c.depth_tests;
        }
        total.env_lookups = lookups;
        *counters = total;
    }
    return Status::OK();
}

}  // namespace

Status compute_horizon(Result& dst, const Frame& frame, const Environment& env, const Settings& settings,
                       int nthreads, Counters* counters)
{
    return detail::guarded("", "estimating",
                           [&] { return compute_horizon_impl(dst, frame, env, settings, nthreads, counters); });
}

}  // namespace ssdo
