// SPDX-License-Identifier: Apache-2.0
// The estimators of Ritschel, Grosch, Seidel, "Approximating Dynamic Global
// Illumination in Image Space" (I3D 2009): SSAO, directional occlusion (sec. 3.1) and
// one indirect bounce (sec. 3.2), with interleaved sampling and samples on a line.
#include <ssdo/compute.h>
#include <ssdo/peel.h>

#include "core/parallel.h"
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
inline bool test_point(const Context& cx, const glm::vec3& q, size_t& sender)
{
    const Frame& f = cx.frame;
    const float dq = -q.z;  // Q's depth
    float px, py;
    if (cx.ortho) {
        px = cx.cx + cx.fx * q.x;
        py = cx.cy - cx.fy * q.y;
    } else {
        if (!(dq > 0))
            return false;  // behind the camera: nothing on screen can hide it
        float inv = 1.0f / dq;
        px = cx.cx + cx.fx * q.x * inv;
        py = cx.cy - cx.fy * q.y * inv;
    }
    if (!(px >= 0 && py >= 0 && px < cx.width_f && py < cx.height_f))
        return false;  // off-screen (or NaN): the depth buffer knows nothing, call it open
    const size_t idx = size_t(int(py)) * size_t(f.width) + size_t(int(px));
    if (!f.valid[idx])
        return false;
    const float* sp = &f.position[3 * idx];
    const float* sn = &f.normal[3 * idx];
    const glm::vec3 S(sp[0], sp[1], sp[2]), NS(sn[0], sn[1], sn[2]);
    const float gap = dq + S.z;  // how far the pixel's point lies in front of Q, in depth
    if (!(gap < cx.range_dist && gap > -cx.range_dist))
        return false;
    // The bias never drops below float precision at this depth (~80 ulp of dq): with a
    // tiny radius the tests would otherwise compare rounding noise, and a 1e-4 change of
    // the input would flip them at random.
    const float bias = std::max(cx.bias_dist, 1e-5f * std::fabs(dq));
    bool behind;
    if (cx.ortho) {
        if (NS.z * NS.z > 0.01f) {
            // Q's ray is (q.x, q.y, z): it meets the tangent plane at depth ds.
            float ds = -(S.z - (NS.x * (q.x - S.x) + NS.y * (q.y - S.y)) / NS.z);
            behind = dq - ds > bias;
        } else {
            behind = glm::dot(q - S, NS) < -bias;
        }
    } else {
        const float qn = glm::dot(q, NS);
        if (qn * qn > 0.01f * glm::dot(q, q)) {
            // Q's ray is t·q (Q at t = 1): it meets the tangent plane at t_s.
            float ts = glm::dot(S, NS) / qn;
            behind = (1.0f - ts) * dq > bias;
        } else {
            // Grazing tangent plane (near a horizon or a silhouette): the intersection is
            // ill-conditioned, so ask only which side of the plane Q is on.
            behind = glm::dot(q - S, NS) < -bias;
        }
    }
    if (behind)
        sender = idx;
    return behind;
}

// Samples on a line (K steps per direction): the segment [0, r] along ω is tested at K
// points; the first occluded one decides and names the sender pixel. The last point is
// the segment's end, r: under the depth buffer's thickness model (everything behind a
// visible surface is solid, up to the range check) a ray that meets a surface within r
// ends behind it, so that one test finds every thick occluder. The K − 1 earlier points,
// jittered within their strata, find the thin occluders a ray passes through.
inline SampleHit test_direction(const Context& cx, const glm::vec3& p, const glm::vec3& w, float jitter,
                                std::uint64_t& tests)
{
    SampleHit h;
    const int K = cx.s.line_steps;
    const float r = cx.s.radius;
    for (int k = 0; k < K; ++k) {
        float t = k + 1 < K ? r * (float(k) + jitter) / float(K) : r;
        ++tests;
        if (test_point(cx, p + t * w, h.sender)) {
            h.occluded = true;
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

    const glm::vec3* pat = &cx.pattern[size_t(set) * size_t(cx.spp)];
    int open = 0;
    glm::vec3 bent(0.0f), dir_sum(0.0f), ind_sum(0.0f);
    std::uint64_t tests = 0, lookups = 0, rays = 0;
    for (int k = 0; k < cx.spp; ++k) {
        const glm::vec3& l = pat[k];
        const glm::vec3 w = l.x * T + l.y * B + l.z * N;
        float jitter = hash_to_unit(hash_combine(ph, std::uint32_t(k)));
        SampleHit h;
        if (cx.rays) {
            ++rays;
            h.occluded = cx.rays->trace(P, N, w, cx.want_indirect, h.sender, h.hit);
        } else {
            h = test_direction(cx, P, w, jitter, tests);
        }
        if (!h.occluded) {
            ++open;
            bent += w;
            if (cx.want_direct && !cx.env_constant) {
                // Cosine-weighted sampling (pdf cos θ/π) turns eq. (1)'s
                // Σ ρ/π L_in V cos θ Δω into the mean of L_in·V; ρ is left out
                // (albedo-free layer). L_in is pre-filtered to one sample's solid angle.
                float wa[3] = {w.x, w.y, w.z};
                double wd[3];
                f.camera.camera_to_world_dir(wa, wd);
                float L[3];
                cx.env.lookup(wd, cx.env_solid_angle, L);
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
               false, 0, 0, 0, 0, 0, 0, {}};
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
                    if (cx.want_direct)
                        direct[3 * i + size_t(c)] = o.direct[c];
                    if (cx.want_indirect)
                        indirect[3 * i + size_t(c)] = o.indirect[c];
                    if (cx.want_bent)
                        bent[3 * i + size_t(c)] = o.bent[c];
                }
            }
    });

    if (s.blur && (cx.M > 1 || s.blur_radius > 0)) {
        int radius = s.blur_radius > 0 ? s.blur_radius : std::max(1, cx.M / 2);
        geometry_blur(ao, 1, frame, radius, s.blur_depth_tolerance, nthreads);
        geometry_blur(direct, 3, frame, radius, s.blur_depth_tolerance, nthreads);
        geometry_blur(indirect, 3, frame, radius, s.blur_depth_tolerance, nthreads);
        geometry_blur(bent, 3, frame, radius, s.blur_depth_tolerance, nthreads);
    }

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
    try {
        return compute_impl(dst, frame, env, settings, nthreads, counters, nullptr);
    } catch (const std::bad_alloc&) {
        return Status::Error("out of memory while estimating");
    } catch (const std::exception& e) {
        return Status::Error(std::string("estimation failed: ") + e.what());
    }
}

Status compute(Result& dst, const Frame& frame, const Environment& env, const Settings& settings,
               const Occluders& occluders, int nthreads, Counters* counters)
{
    if (settings.estimator != Settings::Estimator::SSDO)  // the rays replace SSDO's per-sample depth test only
        return Status::Error(std::string("the depth-peel correction (Occluders) works with the SSDO estimator only, not ") +
                             (settings.estimator == Settings::Estimator::GTAO ? "GTAO" : "the visibility bitmask"));
    try {
        return compute_impl(dst, frame, env, settings, nthreads, counters, &occluders);
    } catch (const std::bad_alloc&) {
        return Status::Error("out of memory while estimating");
    } catch (const std::exception& e) {
        return Status::Error(std::string("estimation failed: ") + e.what());
    }
}

}  // namespace ssdo
