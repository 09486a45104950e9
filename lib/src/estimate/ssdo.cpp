// SPDX-License-Identifier: Apache-2.0
// The estimators of Ritschel, Grosch, Seidel, "Approximating Dynamic Global
// Illumination in Image Space" (I3D 2009): SSAO, directional occlusion (sec. 3.1) and
// one indirect bounce (sec. 3.2), with interleaved sampling and samples on a line.
#include <ssdo/compute.h>
#include <ssdo/peel.h>

#include "core/guarded.h"
#include "core/parallel.h"
#include "env/env_table.h"
#include "estimate/horizon.h"
#include "estimate/sampling.h"
#include "estimate/tile_skip.h"
#include "filter/blur.h"
#include "peel/ray_visibility.h"
#include "scene/ray_mesh.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <new>
#include <optional>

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

// What one hemisphere sample found.
struct SampleHit {
    bool occluded = false;
    size_t sender = 0;  // pixel index of the occluder (valid when occluded), or detail::kHiddenSender
    glm::vec3 hit{0.0f};  // ray-cast visibility only: the hit point, the sender's position
};

// One pixel as the depth test reads it, packed so that a test touches one cache line
// instead of three (valid flag, position, normal: the tests land all over the radius,
// and on a 1080p frame those arrays are far larger than the caches). sz is the camera
// z of the pixel's point (NaN for background: every comparison with it fails, so the
// test needs no valid flag), n its normal, d = dot(S, n) its tangent plane's offset.
struct DepthTexel {
    float sz, nx, ny, nz, d;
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
    const DepthTexel* texels = nullptr;  // the frame packed for test_point (not with rays)
    float cam_to_world[9];  // row-major rotation (+scale) of directions, for env look-ups
    const detail::EnvTable* env_table = nullptr;  // the map pre-filtered to env_solid_angle
    const detail::RayVisibility* rays = nullptr;  // set: ray casts against Occluders (peel.h)
};

// The depth test of one point Q on a sample segment (sec. 3.1: "a sample is occluded if
// the surface at its pixel lies in front of it"). The surface is taken as the tangent
// plane of the pixel's point, intersected with Q's own view ray, so that flat surfaces
// are reconstructed exactly between pixel centres (no self-occlusion on planes, even at
// grazing angles). Distances are camera depths (−z): an occluder counts only if Q lies
// more than bias·r behind it and the pixel's point is less than range_check·r in front
// of Q — nearer is noise, farther is a distant surface (the range check / thickness).
// Kept branch-light and in float: it runs samples × line steps times per pixel.
// Where Q's depth test looks: the pixel index, or −1 when the depth buffer knows nothing
// there (behind the camera, off-screen or NaN: call it open).
inline std::int64_t project_point(const Context& cx, const glm::vec3& q)
{
    const float dq = -q.z;  // Q's depth
    float px, py;
    if (cx.ortho) {
        px = cx.cx + cx.fx * q.x;
        py = cx.cy - cx.fy * q.y;
    } else {
        if (!(dq > 0))
            return -1;  // behind the camera: nothing on screen can hide it
        float inv = 1.0f / dq;
        px = cx.cx + cx.fx * q.x * inv;
        py = cx.cy - cx.fy * q.y * inv;
    }
    if (!(px >= 0 && py >= 0 && px < cx.width_f && py < cx.height_f))
        return -1;
    return std::int64_t(int(py)) * std::int64_t(cx.frame.width) + std::int64_t(int(px));
}

// The test itself, at the pixel project_point() found.
inline bool test_at(const Context& cx, const glm::vec3& q, std::int64_t idx)
{
    const float dq = -q.z;
    const DepthTexel& st = cx.texels[size_t(idx)];
    const float gap = dq + st.sz;  // how far the pixel's point lies in front of Q, in depth
    if (!(gap < cx.range_dist && gap > -cx.range_dist))
        return false;  // out of range, or a background pixel (sz is NaN)
    // The bias never drops below float precision at this depth (~80 ulp of dq): with a
    // tiny radius the tests would otherwise compare rounding noise, and a 1e-4 change of
    // the input would flip them at random.
    const float bias = std::max(cx.bias_dist, 1e-5f * std::fabs(dq));
    // q·n − d: the signed distance of Q from the tangent plane (times |n|).
    const float qn = q.x * st.nx + q.y * st.ny + q.z * st.nz;
    if (cx.ortho) {
        if (st.nz * st.nz > 0.01f) {
            // Q's ray is (q.x, q.y, z): it meets the tangent plane at depth ds.
            float ds = -(st.d - st.nx * q.x - st.ny * q.y) / st.nz;
            return dq - ds > bias;
        }
        return qn - st.d < -bias;
    }
    if (qn * qn > 0.01f * (q.x * q.x + q.y * q.y + q.z * q.z)) {
        // Q's ray is t·q (Q at t = 1): it meets the tangent plane at t_s.
        float ts = st.d / qn;
        return (1.0f - ts) * dq > bias;
    }
    // Grazing tangent plane (near a horizon or a silhouette): the intersection is
    // ill-conditioned, so ask only which side of the plane Q is on.
    return qn - st.d < -bias;
}

// Samples on a line (K steps per direction): the segment [0, r] along ω is tested at K
// points; the first occluded one decides and names the sender pixel. The last point is
// the segment's end, r: under the depth buffer's thickness model (everything behind a
// visible surface is solid, up to the range check) a ray that meets a surface within r
// ends behind it, so that one test finds every thick occluder. The K − 1 earlier points,
// jittered within their strata, find the thin occluders a ray passes through.
//
// The tests land all over the radius, so their cost is the memory access, not the
// arithmetic: the points of a batch of directions are projected first and their texels
// prefetched, then tested in order (the same arithmetic in the same order as one
// direction at a time, so the same bits; only the loads overlap).
constexpr int kProbeBatch = 64;  // points per batch (directions × line steps)

struct Probe {
    glm::vec3 q;
    std::int64_t idx;  // pixel to test, or −1 (open)
};

// Projects direction w's K points into probes[0, K) and prefetches their texels.
inline void probe_direction(const Context& cx, const glm::vec3& p, const glm::vec3& w, float jitter, Probe* probes)
{
    const int K = cx.s.line_steps;
    const float r = cx.s.radius;
    for (int k = 0; k < K; ++k) {
        float t = k + 1 < K ? r * (float(k) + jitter) / float(K) : r;
        Probe& pr = probes[k];
        pr.q = p + t * w;
        pr.idx = project_point(cx, pr.q);
        if (pr.idx >= 0)
            __builtin_prefetch(&cx.texels[size_t(pr.idx)]);
    }
}

// The first occluded point of a direction's probes decides.
inline SampleHit test_probes(const Context& cx, const Probe* probes, std::uint64_t& tests)
{
    SampleHit h;
    const int K = cx.s.line_steps;
    for (int k = 0; k < K; ++k) {
        ++tests;
        if (probes[k].idx >= 0 && test_at(cx, probes[k].q, probes[k].idx)) {
            h.occluded = true;
            h.sender = size_t(probes[k].idx);
            return h;
        }
    }
    return h;
}

struct PixelOut {
    float ao = 1, direct[3] = {0, 0, 0}, indirect[3] = {0, 0, 0}, bent[3] = {0, 0, 0};
};

void estimate_pixel(const Context& cx, int x, int y, PixelOut& out, Counters& cnt)
{
    const Frame& f = cx.frame;
    const size_t i = size_t(y) * size_t(f.width) + size_t(x);
    const glm::vec3 P(f.position[3 * i], f.position[3 * i + 1], f.position[3 * i + 2]);
    const glm::vec3 N(f.normal[3 * i], f.normal[3 * i + 1], f.normal[3 * i + 2]);
    glm::vec3 T0, B0;
    orthonormal_basis(N, T0, B0);

    // The pattern depends on the pixel's place in its M×M block (interleaving) and on a
    // per-block rotation about the normal hashed from the block's display coordinates and
    // the seed (a toroidal shift of the azimuth): fixed along a sequence (no flicker),
    // independent of threads.
    const int gx = x + f.origin_x, gy = y + f.origin_y;
    const int M = cx.M;
    const int set = ((gx % M + M) % M) + M * ((gy % M + M) % M);
    const int bx = gx >= 0 ? gx / M : -((-gx + M - 1) / M);
    const int by = gy >= 0 ? gy / M : -((-gy + M - 1) / M);
    const std::uint32_t bh = hash_combine(hash_combine(cx.s.seed, std::uint32_t(bx)), std::uint32_t(by));
    const float angle = 6.28318530717958647692f * hash_to_unit(bh);
    const float ca = std::cos(angle), sa = std::sin(angle);
    const glm::vec3 T = ca * T0 + sa * B0, B = ca * B0 - sa * T0;
    const std::uint32_t ph = hash_combine(hash_combine(cx.s.seed ^ 0x2545f491u, std::uint32_t(gx)), std::uint32_t(gy));

    // The frame in world space, for the environment look-ups: a sample's world direction
    // is then a combination of three vectors (not a matrix product and a normalisation
    // per sample; the look-up does not need unit length).
    const bool env_map = cx.want_direct && !cx.env_constant;
    glm::vec3 Tw(0.0f), Bw(0.0f), Nw(0.0f);
    if (env_map) {
        const float* R = cx.cam_to_world;
        auto to_world = [R](const glm::vec3& v) {
            return glm::vec3(R[0] * v.x + R[1] * v.y + R[2] * v.z, R[3] * v.x + R[4] * v.y + R[5] * v.z,
                             R[6] * v.x + R[7] * v.y + R[8] * v.z);
        };
        Tw = to_world(T), Bw = to_world(B), Nw = to_world(N);
    }

    const glm::vec3* pat = &cx.pattern[size_t(set) * size_t(cx.spp)];
    int open = 0;
    glm::vec3 bent(0.0f), dir_sum(0.0f), ind_sum(0.0f);
    std::uint64_t tests = 0, lookups = 0, rays = 0;
    const int K = cx.s.line_steps;
    const int batch = std::max(1, kProbeBatch / K);  // directions per batch
    Probe probes[kProbeBatch > 0 ? kProbeBatch : 1];
    glm::vec3 dirs[kProbeBatch];
    for (int k = 0; k < cx.spp; ++k) {
        const int b = k % batch;
        if (b == 0 && !cx.rays) {
            // Project the next batch of directions, prefetching what their tests read.
            for (int j = k; j < std::min(cx.spp, k + batch); ++j) {
                const glm::vec3& lj = pat[j];
                dirs[j - k] = lj.x * T + lj.y * B + lj.z * N;
                float jitter = hash_to_unit(hash_combine(ph, std::uint32_t(j)));
                probe_direction(cx, P, dirs[j - k], jitter, &probes[size_t(j - k) * size_t(K)]);
            }
        }
        const glm::vec3& l = pat[k];
        const glm::vec3 w = cx.rays ? l.x * T + l.y * B + l.z * N : dirs[b];
        SampleHit h;
        if (cx.rays) {
            ++rays;
            h.occluded = cx.rays->trace(P, N, w, cx.want_indirect, h.sender, h.hit);
        } else {
            h = test_probes(cx, &probes[size_t(b) * size_t(K)], tests);
        }
        if (!h.occluded) {
            ++open;
            bent += w;
            if (env_map) {
                // Cosine-weighted sampling (pdf cos θ/π) turns eq. (1)'s
                // Σ ρ/π L_in V cos θ Δω into the mean of L_in·V; ρ is left out
                // (albedo-free layer). L_in is pre-filtered to one sample's solid angle.
                const glm::vec3 ww = l.x * Tw + l.y * Bw + l.z * Nw;
                float L[3];
                cx.env_table->lookup(ww.x, ww.y, ww.z, L);
                ++lookups;
                dir_sum += glm::vec3(L[0], L[1], L[2]);
            }
        } else if (cx.want_indirect && h.sender != detail::kHiddenSender) {
            // Eq. (2): the occluder's pixel is a small area light of area A_s with that
            // pixel's direct radiance. Back-facing senders (cos θ_s ≤ 0) and senders
            // below the receiver's horizon (cos θ_r ≤ 0) give nothing.
            const size_t j = h.sender;
            const glm::vec3 S =
                cx.rays ? h.hit : glm::vec3(f.position[3 * j], f.position[3 * j + 1], f.position[3 * j + 2]);
            const glm::vec3 NS(f.normal[3 * j], f.normal[3 * j + 1], f.normal[3 * j + 2]);
            glm::vec3 v = S - P;
            float d2 = glm::dot(v, v);
            float d = std::sqrt(d2);
            if (d > 0) {
                float cos_r = glm::dot(N, v) / d;
                float cos_s = -glm::dot(NS, v) / d;
                if (cos_r > 0 && cos_s > 0) {
                    float g;
                    if (cx.sender_area <= 0) {
                        // Auto: A_s,i = π d² / (N cos θ_s cos θ_r) cancels the geometry
                        // term, leaving π/N per sample (the 1/N is applied below).
                        g = kPi;
                    } else {
                        // Constant A_s. The d → 0 rule: A_s cos θ_s cos θ_r / d² becomes
                        // A_s cos θ_s cos θ_r / (d² + A_s/π), the on-axis form factor of a
                        // disk of area A_s (F = r²/(d² + r²)): exact far away, bounded by π
                        // (a hemisphere of sender radiance) as d → 0, continuous in d.
                        g = cx.spp * cx.sender_area * cos_r * cos_s / (d2 + cx.sender_area / kPi);
                    }
                    ind_sum += g * glm::vec3(f.direct[3 * j], f.direct[3 * j + 1], f.direct[3 * j + 2]);
                }
            }
        }
    }
    const float inv = 1.0f / float(cx.spp);
    out.ao = float(open) * inv;
    if (cx.want_direct) {
        if (cx.env_constant)  // constant environment: L_dir = AO · L, no look-ups
            for (int c = 0; c < 3; ++c)
                out.direct[c] = out.ao * cx.env_mean[c];
        else
            for (int c = 0; c < 3; ++c)
                out.direct[c] = dir_sum[c] * inv;
    }
    if (cx.want_indirect)
        for (int c = 0; c < 3; ++c)
            out.indirect[c] = ind_sum[c] * inv / kPi;  // irradiance / π: albedo-free radiance
    if (cx.want_bent) {
        float bl = glm::length(bent);
        glm::vec3 bn = bl > 1e-12f ? bent / bl : N;
        out.bent[0] = bn.x, out.bent[1] = bn.y, out.bent[2] = bn.z;
    }
    cnt.samples += std::uint64_t(cx.spp);
    cnt.depth_tests += tests;
    cnt.env_lookups += lookups;
    cnt.rays += rays;
    cnt.pixels_estimated += 1;
}

// Sanitises one output value: finite and within [lo, hi].
inline float clamp_finite(float v, float lo, float hi)
{
    if (!(v >= lo))  // NaN too
        return lo;
    return v > hi ? hi : v;
}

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
               false, 0, 0, 0, 0, 0, 0, {}, nullptr, {}, nullptr, nullptr};
    cx.want_ao = (s.effects & kEffectAO) != 0;
    cx.want_direct = (s.effects & kEffectDirect) != 0;
    // The bounce needs the senders' direct radiance: without the AOV there is no effect.
    cx.want_indirect = (s.effects & kEffectIndirect) != 0 && !frame.direct.empty();
    cx.want_bent = s.bent_normals;
    cx.env_constant = env.is_constant();
    env.mean(cx.env_mean);
    cx.M = s.interleave;
    cx.spp = s.samples_per_pixel();
    cx.sender_area = s.effective_sender_area();
    // One sample's solid angle, 2π/N, with N the directions of a whole interleave block:
    // the blur merges the block, so that is the count each output pixel stands on.
    cx.env_solid_angle = 2.0f * kPi / float(cx.spp * cx.M * cx.M);
    cx.bias_dist = s.bias * s.radius;
    cx.range_dist = s.range_check * s.radius;
    cx.ortho = frame.camera.projection == Camera::Projection::Orthographic;
    cx.fx = float(frame.camera.fx), cx.fy = float(frame.camera.fy);
    cx.cx = float(frame.camera.cx - frame.origin_x), cx.cy = float(frame.camera.cy - frame.origin_y);
    cx.width_f = float(frame.width), cx.height_f = float(frame.height);
    cx.rays = occluders ? &rays : nullptr;
    // The environment pre-filtered to that solid angle, as a table (env_table.h).
    detail::EnvTable env_table;
    if (cx.want_direct && !cx.env_constant) {
        env_table.build(env, cx.env_solid_angle, nthreads);
        cx.env_table = &env_table;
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

    const int W = frame.width, H = frame.height;
    const size_t n = frame.pixels();

    // The frame packed for the depth tests (20 bytes a pixel; the ray-cast path does not
    // test depths).
    std::vector<DepthTexel> texels;
    if (!cx.rays) {
        texels.resize(n);
        parallel_for(H, nthreads, [&](int y0, int y1) {
            const float nan = std::numeric_limits<float>::quiet_NaN();
            for (size_t i = size_t(y0) * size_t(W); i < size_t(y1) * size_t(W); ++i) {
                DepthTexel& t = texels[i];
                if (!frame.valid[i]) {
                    t = DepthTexel{nan, 0, 0, 0, 0};
                    continue;
                }
                const glm::vec3 S(frame.position[3 * i], frame.position[3 * i + 1], frame.position[3 * i + 2]);
                const glm::vec3 NS(frame.normal[3 * i], frame.normal[3 * i + 1], frame.normal[3 * i + 2]);
                t = DepthTexel{S.z, NS.x, NS.y, NS.z, glm::dot(S, NS)};
            }
        });
        cx.texels = texels.data();
    }
    std::vector<float> ao(n, 1.0f), direct, indirect, bent;
    if (cx.want_direct)
        direct.assign(3 * n, 0.0f);
    if (cx.want_indirect)
        indirect.assign(3 * n, 0.0f);
    if (cx.want_bent)
        bent.assign(3 * n, 0.0f);

    // Per-tile counters, summed in tile order afterwards: deterministic totals.
    const int tile = 32;
    const int tiles_x = (W + tile - 1) / tile, tiles_y = (H + tile - 1) / tile;
    std::vector<Counters> tile_counts(size_t(tiles_x) * size_t(tiles_y));
    // Plan rule: a tile where no occluder can lie within r_max is not sampled; its open
    // result is written directly (the rule and its proof: estimate/tile_skip.cpp).
    detail::TileSkip skip;
    skip.init(frame, s, env, cx.want_direct, cx.want_bent, cx.rays != nullptr, tile, nthreads);
    parallel_for_tiles(W, H, tile, nthreads, [&](const Tile& t) {
        Counters& cnt = tile_counts[size_t(t.y0 / tile) * size_t(tiles_x) + size_t(t.x0 / tile)];
        if (skip.open(t)) {
            skip.fill(t, ao, direct, cnt);
            return;
        }
        // Embree traversal slows down by orders of magnitude on denormals, and workers do
        // not inherit the caller's FP mode; the plain path keeps its mode (and bits).
        std::optional<detail::DenormalsGuard> guard;
        if (cx.rays)
            guard.emplace();
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x) {
                size_t i = size_t(y) * size_t(W) + size_t(x);
                if (!frame.valid[i])
                    continue;  // background: AO 1, no light, never estimated
                PixelOut o;
                estimate_pixel(cx, x, y, o, cnt);
                ao[i] = o.ao;
                for (int c = 0; c < 3; ++c) {
                    if (cx.want_direct && !cx.env_constant)  // constant: from the blurred AO below
                        direct[3 * i + size_t(c)] = o.direct[c];
                    if (cx.want_indirect)
                        indirect[3 * i + size_t(c)] = o.indirect[c];
                    if (cx.want_bent)
                        bent[3 * i + size_t(c)] = o.bent[c];
                }
            }
    });
    std::vector<DepthTexel>().swap(texels);  // not needed past the estimate: lower peak memory
    cx.texels = nullptr;

    if (s.blur && (cx.M > 1 || s.blur_radius > 0)) {
        int radius = s.blur_radius > 0 ? s.blur_radius : std::max(1, cx.M / 2);
        geometry_blur(ao, 1, frame, radius, s.blur_depth_tolerance, nthreads);
        if (!cx.env_constant)
            geometry_blur(direct, 3, frame, radius, s.blur_depth_tolerance, nthreads);
        geometry_blur(indirect, 3, frame, radius, s.blur_depth_tolerance, nthreads);
        geometry_blur(bent, 3, frame, radius, s.blur_depth_tolerance, nthreads);
    }

    // A constant environment's direct light is AO · L (the blur is linear, so blurring
    // AO · L is AO's blur times L): made from the blurred AO, one blur fewer.
    if (cx.want_direct && cx.env_constant)
        for (size_t i = 0; i < n; ++i)
            if (frame.valid[i])
                for (int c = 0; c < 3; ++c)
                    direct[3 * i + size_t(c)] = ao[i] * cx.env_mean[c];

    // Compose: clamp to the layers' ranges (finite, AO in [0,1], light ≥ 0), bent
    // normals renormalised after the blur, beauty from albedo.
    for (size_t i = 0; i < n; ++i) {
        float a = clamp_finite(ao[i], 0.0f, 1.0f);
        if (s.multibounce && !frame.albedo.empty() && frame.valid[i]) {
            float rho = (frame.albedo[3 * i] + frame.albedo[3 * i + 1] + frame.albedo[3 * i + 2]) / 3.0f;
            a = multibounce_ao(a, rho);
        }
        ao[i] = a;
    }
    for (auto* buf : {&direct, &indirect})
        for (float& v : *buf)
            v = clamp_finite(v, 0.0f, 3.0e38f);
    for (size_t i = 0; i < bent.size() / 3; ++i) {
        glm::vec3 b(bent[3 * i], bent[3 * i + 1], bent[3 * i + 2]);
        float l = glm::length(b);
        b = (std::isfinite(l) && l > 1e-12f) ? b / l : glm::vec3(0.0f);
        bent[3 * i] = b.x, bent[3 * i + 1] = b.y, bent[3 * i + 2] = b.z;
    }

    Result r;
    r.width = W;
    r.height = H;
    if (!frame.albedo.empty() && (cx.want_direct || cx.want_indirect)) {
        r.beauty.assign(3 * n, 0.0f);
        for (size_t i = 0; i < n; ++i) {
            if (!frame.valid[i])
                continue;
            for (int c = 0; c < 3; ++c) {
                size_t k = 3 * i + size_t(c);
                float light = (direct.empty() ? 0.0f : direct[k]) + (indirect.empty() ? 0.0f : indirect[k]);
                float v = frame.albedo[k] * light;
                if (s.beauty_include_direct && !frame.direct.empty())
                    v += frame.direct[k];
                r.beauty[k] = clamp_finite(v, 0.0f, 3.0e38f);
            }
        }
    }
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
