// SPDX-License-Identifier: Apache-2.0
// Brute-force ray-traced SSAO / SSDO_direct / SSDO_indirect against a mesh (the
// definitions are stated once, in reference.h).
#include <ssdo/compute.h>
#include <ssdo/reference.h>

#include "core/guarded.h"
#include "core/parallel.h"
#include "scene/ray_mesh.h"

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <new>
#include <string>

namespace ssdo {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kTile = 16;  // many rays per pixel: small tiles balance well
constexpr int kMaxSamples = 1 << 20;

// Everything the per-pixel loop reads, resolved once per call.
struct RefContext {
    const Frame& frame;
    const Scene& scene;
    const Environment& env;
    const detail::RayMesh& mesh;  // in the frame's camera space
    const Settings& settings;
    glm::vec3 sun;                // camera space, unit, towards the sun
    int samples;
    std::uint32_t seed;
    bool want_ao, want_direct, want_indirect, want_bent;
};

// Per-pixel sums, in double so that N equal terms average back to that exact value.
struct PixelSums {
    double open = 0;
    double env[3] = {0, 0, 0};
    double bounce[3] = {0, 0, 0};
    glm::dvec3 bent{0.0};
};

// ---- the reference's own sampling ----------------------------------------------------------
// Independent of the estimator's (estimate/sampling.h: Frisvad's float basis, Hammersley
// sets with a toroidal shift, 24-bit hashes): a bug there cannot hide by being shared with
// the ground truth it is measured against. Here, in double: a Gram–Schmidt basis, a
// Fibonacci (golden-ratio rank-1) lattice with a per-pixel Cranley–Patterson shift from
// SplitMix64, lifted to the cosine-weighted hemisphere.
//
// Measured against the estimator-style sampling it replaced (docs/reference_sampling.md):
// the same mean SSAO over the built-in scenes within Monte-Carlo noise, and a per-pixel RMS
// error 3-5 % lower at 256 rays.

// SplitMix64 (Steele, Lea, Flood 2014): a 64-bit mix with full avalanche.
inline std::uint64_t splitmix64(std::uint64_t x)
{
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

// The top 53 bits of h as a double in [0, 1).
inline double unit_double(std::uint64_t h) { return double(h >> 11) * (1.0 / 9007199254740992.0); }

constexpr double kInvGolden = 0.61803398874989484820;  // (√5 − 1)/2

// (a, b) ∈ [0, 1)² to a cosine-distributed direction about +z (Malley's method in polar
// form: a uniform point of the unit disk at radius √a, angle 2πb, lifted to the
// hemisphere). The lattice's a = (k + ½)/N + shift stratifies the elevation
// (cos²θ = 1 − a) into N strata.
inline glm::dvec3 polar_cosine(double a, double b)
{
    const double r = std::sqrt(a), phi = 2 * kPi * b;
    return {r * std::cos(phi), r * std::sin(phi), std::sqrt(std::fmax(0.0, 1 - a))};
}

// A right-handed orthonormal frame (t, b, n) about unit n by Gram–Schmidt against the axis
// least aligned with n.
inline void gram_schmidt_frame(const glm::dvec3& n, glm::dvec3& t, glm::dvec3& b)
{
    const glm::dvec3 a = std::fabs(n.x) <= std::fabs(n.y) && std::fabs(n.x) <= std::fabs(n.z) ? glm::dvec3(1, 0, 0)
                         : std::fabs(n.y) <= std::fabs(n.z)                                    ? glm::dvec3(0, 1, 0)
                                                                                               : glm::dvec3(0, 0, 1);
    t = glm::normalize(a - glm::dot(a, n) * n);
    b = glm::cross(n, t);
}

// Scale-relative offset of a ray origin (float spacing grows with |p|).
inline float ray_offset(const glm::vec3& p)
{
    return 1e-4f * std::fmax(1.0f, glm::length(p));
}

// L_o of a front-side hit: ρ/π · E · max(0, n·L) · shadow, like the render's `direct`
// (same lifted shadow-ray origin). Back-side hits send nothing (reference.h).
void hit_radiance(const RefContext& cx, const detail::RayHit& hit, const glm::vec3& dir, double out[3])
{
    out[0] = out[1] = out[2] = 0;
    const glm::vec3 ng(hit.ng[0], hit.ng[1], hit.ng[2]);
    if (!(glm::dot(ng, dir) < 0))
        return;
    float ns[3];
    cx.mesh.shading_normal(hit, ns);
    const double cos_s = double(ns[0]) * cx.sun.x + double(ns[1]) * cx.sun.y + double(ns[2]) * cx.sun.z;
    if (!(cos_s > 0))
        return;
    double q[3];
    cx.mesh.lifted_point(hit, q);
    const glm::vec3 qf{float(q[0]), float(q[1]), float(q[2])};
    const glm::vec3 org = qf + ray_offset(qf) * ng;
    const float o[3] = {org.x, org.y, org.z}, d[3] = {cx.sun.x, cx.sun.y, cx.sun.z};
    if (cx.mesh.occluded(o, d, 0.0f, std::numeric_limits<float>::infinity()))
        return;
    const float* rho = cx.mesh.albedo(hit.prim);
    for (int c = 0; c < 3; ++c)
        out[c] = double(rho[c]) / kPi * double(cx.scene.sun_irradiance[c]) * cos_s;
}

// One cosine-weighted direction: an unoccluded one collects the environment, an
// occluded one the radiance of what it hit.
void trace_direction(const RefContext& cx, const glm::vec3& org, const glm::vec3& w, PixelSums& sums)
{
    const float o[3] = {org.x, org.y, org.z}, d[3] = {w.x, w.y, w.z};
    const float radius = cx.settings.radius;
    if (!cx.want_indirect) {
        // Visibility alone: the cheaper any-hit query.
        if (cx.mesh.occluded(o, d, 0.0f, radius))
            return;
    } else {
        detail::RayHit hit;
        if (cx.mesh.intersect(o, d, 0.0f, radius, hit)) {
            double L[3];
            hit_radiance(cx, hit, w, L);
            for (int c = 0; c < 3; ++c)
                sums.bounce[c] += L[c];
            return;
        }
    }
    sums.open += 1;
    sums.bent += glm::dvec3(w);
    if (cx.want_direct) {
        double wd[3];
        cx.frame.camera.camera_to_world_dir(d, wd);
        float L[3];
        cx.env.lookup(wd, 0.0f, L);  // unfiltered: the exact integrand
        for (int c = 0; c < 3; ++c)
            sums.env[c] += double(L[c]);
    }
}

// A Fibonacci lattice per pixel, decorrelated between pixels by a shift hashed from the
// display coordinates and the seed.
PixelSums trace_pixel(const RefContext& cx, int x, int y)
{
    const Frame& f = cx.frame;
    const std::size_t i = std::size_t(y) * std::size_t(f.width) + std::size_t(x);
    const glm::vec3 p(f.position[3 * i], f.position[3 * i + 1], f.position[3 * i + 2]);
    const glm::dvec3 n = glm::normalize(glm::dvec3(f.normal[3 * i], f.normal[3 * i + 1], f.normal[3 * i + 2]));
    glm::dvec3 t, b;
    gram_schmidt_frame(n, t, b);
    const glm::vec3 nf(n);
    const glm::vec3 org = p + ray_offset(p) * nf;

    const std::uint64_t h = splitmix64(splitmix64(splitmix64(std::uint64_t(cx.seed) ^ 0x7265666572656e63ull) ^
                                                   std::uint64_t(std::int64_t(x) + f.origin_x)) ^
                                        std::uint64_t(std::int64_t(y) + f.origin_y));
    const double shift1 = unit_double(h), shift2 = unit_double(splitmix64(h));
    PixelSums sums;
    for (int k = 0; k < cx.samples; ++k) {
        double a = (k + 0.5) / cx.samples + shift1, c = k * kInvGolden + shift2;
        a -= std::floor(a), c -= std::floor(c);
        const glm::dvec3 l = polar_cosine(a, c);
        const glm::vec3 w(glm::normalize(l.x * t + l.y * b + l.z * n));
        trace_direction(cx, org, w, sums);
    }
    return sums;
}

// The layers of one pixel from its sums.
void store_pixel(const RefContext& cx, std::size_t i, const PixelSums& s, Result& r)
{
    const double inv = 1.0 / double(cx.samples);
    if (!r.ao.empty()) {
        float ao = float(s.open * inv);
        const Frame& f = cx.frame;
        if (cx.settings.multibounce && !f.albedo.empty())  // as compute() does
            ao = multibounce_ao(ao, (f.albedo[3 * i] + f.albedo[3 * i + 1] + f.albedo[3 * i + 2]) / 3.0f);
        r.ao[i] = ao;
    }
    for (int c = 0; c < 3; ++c) {
        if (!r.direct.empty())
            r.direct[3 * i + std::size_t(c)] = float(s.env[c] * inv);
        if (!r.indirect.empty())
            r.indirect[3 * i + std::size_t(c)] = float(s.bounce[c] * inv);
    }
    if (!r.bent.empty()) {
        const double len = glm::length(s.bent);
        const float* n = &cx.frame.normal[3 * i];
        for (int c = 0; c < 3; ++c)
            r.bent[3 * i + std::size_t(c)] = len > 0 ? float(s.bent[c] / len) : n[c];
    }
}

void compose_beauty(const Frame& f, const Settings& settings, Result& r)
{
    if (f.albedo.empty() || (r.direct.empty() && r.indirect.empty()))
        return;
    const std::size_t n = f.pixels();
    r.beauty.assign(3 * n, 0.0f);
    for (std::size_t i = 0; i < n; ++i) {
        if (!f.valid[i])
            continue;
        for (std::size_t k = 3 * i; k < 3 * i + 3; ++k) {
            const float light = (r.direct.empty() ? 0.0f : r.direct[k]) + (r.indirect.empty() ? 0.0f : r.indirect[k]);
            float v = f.albedo[k] * light;
            if (settings.beauty_include_direct && !f.direct.empty())
                v += f.direct[k];
            r.beauty[k] = v;
        }
    }
}

Status check_inputs(const Frame& frame, const Scene& scene, const Settings& settings, const ReferenceOptions& opt)
{
    if (Status s = settings.validate(); !s)
        return s;
    if (Status s = frame.validate(); !s)
        return s.with_context("frame");
    if (opt.samples < 1 || opt.samples > kMaxSamples)
        return Status::Error("reference samples " + std::to_string(opt.samples) + " is not in [1, " +
                             std::to_string(kMaxSamples) + "]");
    const double* d = scene.sun_direction;
    const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(std::isfinite(len) && len > 0))
        return Status::Error("scene '" + scene.name + "': sun direction is zero or not finite");
    for (float e : scene.sun_irradiance)
        if (!(std::isfinite(e) && e >= 0))
            return Status::Error("scene '" + scene.name + "': sun irradiance must be finite and >= 0");
    return Status::OK();
}

Status reference_impl(Result& dst, const Frame& frame, const Scene& scene, const Environment& env,
                      const Settings& settings, const ReferenceOptions& opt, int nthreads)
{
    if (Status s = check_inputs(frame, scene, settings, opt); !s)
        return s.with_context("reference");
    // Camera space once, in double: rays then run near the origin where floats are dense.
    detail::RayMesh mesh;
    if (Status s = mesh.build(scene.mesh, &frame.camera.world_to_camera); !s)
        return s.with_context("reference: scene '" + scene.name + "'");

    float sun[3];
    frame.camera.world_to_camera_dir(scene.sun_direction, sun);
    const unsigned fx = settings.effects;
    RefContext cx{frame, scene, env, mesh, settings, glm::vec3(sun[0], sun[1], sun[2]), opt.samples, opt.seed,
                  (fx & kEffectAO) != 0, (fx & kEffectDirect) != 0, (fx & kEffectIndirect) != 0,
                  settings.bent_normals};

    const std::size_t n = frame.pixels();
    Result r;
    r.width = frame.width;
    r.height = frame.height;
    if (cx.want_ao)
        r.ao.assign(n, 1.0f);
    if (cx.want_direct)
        r.direct.assign(3 * n, 0.0f);
    if (cx.want_indirect)
        r.indirect.assign(3 * n, 0.0f);
    if (cx.want_bent)
        r.bent = frame.normal;  // background keeps its normal

    parallel_for_tiles(frame.width, frame.height, kTile, nthreads, [&](const Tile& t) {
        detail::DenormalsGuard guard;
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x) {
                const std::size_t i = std::size_t(y) * std::size_t(frame.width) + std::size_t(x);
                if (frame.valid[i])
                    store_pixel(cx, i, trace_pixel(cx, x, y), r);
            }
    });
    compose_beauty(frame, settings, r);
    dst = std::move(r);
    return Status::OK();
}

}  // namespace

Status reference_compute(Result& dst, const Frame& frame, const Scene& scene, const Environment& env,
                         const Settings& settings, const ReferenceOptions& opt, int nthreads)
{
    return detail::guarded("reference", "ray tracing",
                           [&] { return reference_impl(dst, frame, scene, env, settings, opt, nthreads); });
}

}  // namespace ssdo
