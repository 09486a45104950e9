// SPDX-License-Identifier: Apache-2.0
// Brute-force ray-traced SSAO / SSDO_direct / SSDO_indirect against a mesh (the
// definitions are stated once, in reference.h).
#include <ssdo/compute.h>
#include <ssdo/reference.h>

#include "core/guarded.h"
#include "core/parallel.h"
#include "estimate/sampling.h"
#include "scene/ray_mesh.h"

#include <glm/glm.hpp>

#include <cmath>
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

// A Hammersley set per pixel: stratified directions, decorrelated between pixels by a
// toroidal shift hashed from the display coordinates and the seed.
PixelSums trace_pixel(const RefContext& cx, int x, int y)
{
    const Frame& f = cx.frame;
    const std::size_t i = std::size_t(y) * std::size_t(f.width) + std::size_t(x);
    const glm::vec3 p(f.position[3 * i], f.position[3 * i + 1], f.position[3 * i + 2]);
    const glm::vec3 n = glm::normalize(glm::vec3(f.normal[3 * i], f.normal[3 * i + 1], f.normal[3 * i + 2]));
    glm::vec3 t, b;
    orthonormal_basis(n, t, b);
    const glm::vec3 org = p + ray_offset(p) * n;

    const std::uint32_t h = hash_combine(hash_combine(cx.seed ^ 0x5eed1234u, std::uint32_t(x + f.origin_x)),
                                         std::uint32_t(y + f.origin_y));
    const float shift1 = hash_to_unit(h), shift2 = hash_to_unit(hash_u32(h ^ 0x68bc21ebu));
    PixelSums sums;
    for (int k = 0; k < cx.samples; ++k) {
        const float u1 = wrap_add((float(k) + 0.5f) / float(cx.samples), shift1);
        const float u2 = wrap_add(radical_inverse2(std::uint32_t(k)), shift2);
        const glm::vec3 l = cosine_hemisphere(u1, u2);
        const glm::vec3 w = glm::normalize(l.x * t + l.y * b + l.z * n);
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
