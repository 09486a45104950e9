// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file reference.h
/// Brute-force ray-traced ground truth for the SSDO layers (needs Embree): the same
/// quantities compute() estimates from the depth buffer, computed by casting rays
/// against the scene's mesh. For tests, the accuracy report and users who want the
/// real thing. Conventions of compute.h apply (dst first, nthreads last, Status,
/// bit-identical results for any nthreads).
///
/// Definitions, per valid pixel with camera-space position p and unit normal n (both
/// from the Frame), over cosine-weighted directions ω of the hemisphere around n, with
/// V_r(ω) = 1 when the ray from p along ω hits nothing within `settings.radius`:
/// - SSAO.Y        = mean of V_r(ω)                       (cosine-weighted visibility)
/// - SSDO_direct   = mean of L_env(ω) · V_r(ω)            = (1/π)∫ L_env V_r cos θ dω,
///                   L_env = env.lookup(world ω, solid angle 0) — unfiltered
/// - SSDO_indirect = mean of L_o(hit) · (1 − V_r(ω))      = (1/π)∫ L_o (1 − V_r) cos θ dω,
///                   L_o(hit) = ρ_hit/π · E_sun · max(0, n_hit·L_sun) · sun shadow: the
///                   hit's outgoing diffuse radiance from the scene's sun (the render's
///                   `direct` AOV there). Meshes are one-sided for this: a ray that hits a
///                   triangle from its back side (see Mesh winding below) gets L_o = 0,
///                   but still occludes.
/// - SSDO_beauty   = albedo × (direct + indirect) [+ frame.direct when
///                   settings.beauty_include_direct], when frame.albedo exists
/// - SSDO_bent     = normalised mean of the unoccluded ω (when settings.bent_normals)
/// Background pixels (frame.valid = 0) get AO = 1, no light and bent = their normal.
/// `settings.effects` selects the layers; settings.multibounce is applied to SSAO as in
/// compute(). The sampling-only settings (samples, interleave, line_steps, blur, bias,
/// range_check, sender_area) do not apply: the reference neither interleaves nor blurs.
/// SSDO_indirect needs no `direct` AOV here — it is computed from the scene.
///
/// Mesh winding: a triangle's front side is the one its vertices run counter-clockwise
/// around ((v1 − v0) × (v2 − v0) points to it); the built-in scenes face every surface
/// towards the space that can see it.
///
/// Rays run in the frame's camera space: the mesh is transformed by
/// frame.camera.world_to_camera once (in double), so a set far from the world origin
/// loses no precision. Ray origins are offset by 1e-4 · max(1, |p|) along the normal.

#include <ssdo/env.h>
#include <ssdo/frame.h>
#include <ssdo/scene.h>
#include <ssdo/settings.h>
#include <ssdo/status.h>

#include <cstdint>

namespace ssdo {

/// Sampling of reference_compute().
struct ReferenceOptions {
    /// Cosine-weighted directions per pixel: a Hammersley set with a per-pixel hashed
    /// toroidal shift, stratified, so the error falls faster than independent samples'
    /// 1/√N. Range [1, 1048576]. Default 256.
    int samples = 256;
    /// Seed of the per-pixel shift (hashed with the pixel's display coordinates):
    /// the same seed gives the same bits on any thread count. Default 0.
    std::uint32_t seed = 0;
};

/// Ray-traces SSAO / SSDO_direct / SSDO_indirect / SSDO_beauty (see the definitions
/// above) for every valid pixel of `frame` against `scene.mesh` (world space; the sun
/// of `scene` lights the bounce) into `dst`. Fails when libssdo was built without Embree.
Status reference_compute(Result& dst, const Frame& frame, const Scene& scene, const Environment& env,
                         const Settings& settings, const ReferenceOptions& opt = {}, int nthreads = 0);

}  // namespace ssdo
