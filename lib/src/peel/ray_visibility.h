// SPDX-License-Identifier: Apache-2.0
#pragma once
// The per-sample ray cast that replaces compute()'s depth-buffer line test when it is
// given Occluders (peel.h). Inline: it runs once per hemisphere sample.

#include <ssdo/frame.h>
#include <ssdo/peel.h>
#include <ssdo/settings.h>

#include "core/derived.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace ssdo {
namespace detail {

/// The sender of an occluded sample is hidden: no pixel shows the surface it hit.
constexpr std::size_t kHiddenSender = ~std::size_t(0);

/// Per-call constants of the ray-cast visibility.
struct RayVisibility {
    const Occluders* occ = nullptr;
    const Frame* frame = nullptr;
    bool ortho = false;
    float fx = 0, fy = 0, cx = 0, cy = 0, width_f = 0, height_f = 0;  // principal point data-window relative
    float radius = 1;
    float bias_dist = 0;  // settings.bias · radius
    float inv_f = 0;      // pixel footprint per unit depth (perspective) or per unit (ortho)

    void init(const Frame& f, const Occluders& o, const Settings& s)
    {
        occ = &o;
        frame = &f;
        const Derived dv = Derived::of(s, f);  // core/derived.h
        ortho = dv.ortho;
        fx = dv.fx, fy = dv.fy, cx = dv.cx, cy = dv.cy;
        width_f = dv.width_f, height_f = dv.height_f;
        radius = dv.radius;
        bias_dist = dv.bias_dist;
        inv_f = float(std::max(1.0 / f.camera.fx, 1.0 / f.camera.fy));
    }

    /// Casts the sample ray from receiver p (unit normal n) along unit w, up to the
    /// radius. Returns true when it is blocked. With `want_sender` the nearest hit is
    /// found and `sender` set to the first-layer pixel that shows it, or kHiddenSender.
    ///
    /// The origin is p + ε·n with ε = 1e-4 · max(1, |p|), the reference's offset
    /// (reference.h): relative to the coordinates' magnitude because float spacing grows
    /// with it. It cannot self-hit on a flat surface (the first layer's quads there lie
    /// in the plane through p, the ray leaves it at once) and is far too small to step
    /// through a wall at a contact.
    ///
    /// The sender (Ritschel et al. 2009, sec. 3.2, eq. 2: the occluder's pixel is a small
    /// area light with that pixel's direct radiance) is the hit point H projected into
    /// the first layer — but only if H lies on that pixel's surface: within
    /// max(bias·r, one pixel footprint) of the pixel's tangent plane. Otherwise H is on a
    /// surface no pixel shows (a back face, a peeled layer, a hidden part of the mesh):
    /// its radiance is unknown, and the sample contributes nothing to the bounce rather
    /// than the radiance of whatever happens to be in front of it.
    bool trace(const glm::vec3& p, const glm::vec3& n, const glm::vec3& w, bool want_sender, std::size_t& sender,
               glm::vec3& hit) const
    {
        const float eps = 1e-4f * std::fmax(1.0f, glm::length(p));
        const glm::vec3 org = p + eps * n;
        const float o[3] = {org.x, org.y, org.z}, d[3] = {w.x, w.y, w.z};
        if (!want_sender)
            return occ->occluded(o, d, 0.0f, radius);
        float t = 0;
        if (!occ->intersect(o, d, 0.0f, radius, t))
            return false;
        hit = org + t * w;
        sender = kHiddenSender;
        const float dq = -hit.z;
        float px, py;
        if (ortho) {
            px = cx + fx * hit.x;
            py = cy - fy * hit.y;
        } else {
            if (!(dq > 0))
                return true;
            px = cx + fx * hit.x / dq;
            py = cy - fy * hit.y / dq;
        }
        if (!(px >= 0 && py >= 0 && px < width_f && py < height_f))
            return true;  // off-screen: hidden
        const Frame& f = *frame;
        const std::size_t j = std::size_t(int(py)) * std::size_t(f.width) + std::size_t(int(px));
        if (!f.valid[j])
            return true;
        const glm::vec3 S(f.position[3 * j], f.position[3 * j + 1], f.position[3 * j + 2]);
        const glm::vec3 NS(f.normal[3 * j], f.normal[3 * j + 1], f.normal[3 * j + 2]);
        const float footprint = ortho ? inv_f : -S.z * inv_f;
        if (std::fabs(glm::dot(hit - S, NS)) <= std::fmax(bias_dist, footprint))
            sender = j;
        return true;
    }
};

}  // namespace detail
}  // namespace ssdo
