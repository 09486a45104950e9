// SPDX-License-Identifier: Apache-2.0
// Ray-casting a Scene into the world-space AOVs a renderer writes, and turning such a
// render into a camera-space Frame.
#include <ssdo/scene.h>

#include "core/guarded.h"
#include "core/parallel.h"
#include "scene/ray_mesh.h"
#include "scene/scene_internal.h"

#include <cmath>
#include <exception>
#include <limits>
#include <new>

namespace ssdo {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kTile = 32;

inline double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

// Offset of secondary-ray origins along the normal, relative to the coordinates'
// magnitude: float spacing grows with |p|, so a fixed epsilon would either be too small
// far from the origin (self-hits) or needlessly large near it.
inline double ray_offset(const double p[3])
{
    return 1e-4 * std::fmax(1.0, std::sqrt(dot3(p, p)));
}

// What the per-pixel loop reads, resolved once per call.
struct RenderContext {
    const Scene& scene;
    const detail::RayMesh& mesh;
    Mat4d camera_to_world;
    double sun[3];
    SceneRender& out;
};

Status check_scene(const Scene& scene, double sun[3])
{
    if (Status s = scene.camera.validate(); !s)
        return s.with_context("scene '" + scene.name + "': camera");
    double len = std::sqrt(dot3(scene.sun_direction, scene.sun_direction));
    if (!(std::isfinite(len) && len > 0))
        return Status::Error("scene '" + scene.name + "': sun direction is zero or not finite");
    for (int k = 0; k < 3; ++k) {
        sun[k] = scene.sun_direction[k] / len;
        if (!(std::isfinite(scene.sun_irradiance[k]) && scene.sun_irradiance[k] >= 0))
            return Status::Error("scene '" + scene.name + "': sun irradiance must be finite and >= 0");
    }
    return Status::OK();
}

// The world-space primary ray through the centre of pixel (x, y).
void primary_ray(const RenderContext& cx, int x, int y, float org[3], float dir[3])
{
    const Camera& cam = cx.scene.camera;
    float o[3], d[3];
    cam.ray_origin(float(x) + 0.5f, float(y) + 0.5f, o);
    cam.ray_direction(float(x) + 0.5f, float(y) + 0.5f, d);
    const double* m = cx.camera_to_world.data();
    double dw[3];
    for (int i = 0; i < 3; ++i) {
        const double* row = m + 4 * i;
        org[i] = float(row[0] * o[0] + row[1] * o[1] + row[2] * o[2] + row[3]);
        dw[i] = row[0] * d[0] + row[1] * d[1] + row[2] * d[2];
    }
    const double n = std::sqrt(dot3(dw, dw));
    for (int i = 0; i < 3; ++i)
        dir[i] = float(dw[i] / n);
}

// Turns the geometric and shading normals towards the viewer (two-sided shading, as
// renderers do) and nudges a smooth normal that grazes away from the viewer at a
// silhouette back onto the visible side: readers must be able to trust "faces the camera".
// Returns true when the camera sees the back side.
bool face_viewer(const float dir[3], float ng[3], float ns[3])
{
    const bool back = ng[0] * dir[0] + ng[1] * dir[1] + ng[2] * dir[2] > 0;
    if (back)
        for (int k = 0; k < 3; ++k)
            ng[k] = -ng[k], ns[k] = -ns[k];
    const double towards = -(double(ns[0]) * dir[0] + double(ns[1]) * dir[1] + double(ns[2]) * dir[2]);
    if (towards >= 1e-3)
        return back;
    double v[3];
    for (int k = 0; k < 3; ++k)
        v[k] = double(ns[k]) - (1e-3 - towards) * double(dir[k]);
    const double n = std::sqrt(dot3(v, v));
    for (int k = 0; k < 3; ++k)
        ns[k] = n > 0 ? float(v[k] / n) : ng[k];
    return back;
}

// albedo/π · E · max(0, N·L) · shadow, the shadow ray leaving from the hit lifted onto
// the smooth surface (no faceted self-shadowing along a sphere's terminator). The lift
// is outwards of the front side, so a back side seen by the camera starts on the triangle.
void sun_light(const RenderContext& cx, const detail::RayHit& hit, bool back, const float ng[3],
               const float ns[3], const float* albedo, float direct[3])
{
    direct[0] = direct[1] = direct[2] = 0;
    const double* L = cx.sun;
    const double cos_s = ns[0] * L[0] + ns[1] * L[1] + ns[2] * L[2];
    if (!(cos_s > 0))
        return;
    double p[3];
    if (back)
        cx.mesh.hit_point(hit, p);
    else
        cx.mesh.lifted_point(hit, p);
    const double eps = ray_offset(p);
    float org[3], dir[3];
    for (int k = 0; k < 3; ++k) {
        org[k] = float(p[k] + eps * ng[k]);
        dir[k] = float(L[k]);
    }
    if (cx.mesh.occluded(org, dir, 0.0f, std::numeric_limits<float>::infinity()))
        return;
    for (int k = 0; k < 3; ++k)
        direct[k] = float(double(albedo[k]) / kPi * double(cx.scene.sun_irradiance[k]) * cos_s);
}

void shade_pixel(const RenderContext& cx, int x, int y)
{
    SceneRender& r = cx.out;
    const std::size_t i = std::size_t(y) * std::size_t(r.width) + std::size_t(x);
    float* P = &r.P[3 * i];
    float* N = &r.N[3 * i];
    float* A = &r.albedo[3 * i];
    float* D = &r.direct[3 * i];
    float org[3], dir[3];
    primary_ray(cx, x, y, org, dir);
    detail::RayHit hit;
    if (!cx.mesh.intersect(org, dir, 0.0f, std::numeric_limits<float>::infinity(), hit)) {
        for (int k = 0; k < 3; ++k)
            P[k] = N[k] = A[k] = D[k] = 0;
        r.Z[i] = std::numeric_limits<float>::infinity();
        r.alpha[i] = 0;
        return;
    }
    double p[3];
    cx.mesh.hit_point(hit, p);
    float ng[3] = {hit.ng[0], hit.ng[1], hit.ng[2]}, ns[3];
    cx.mesh.shading_normal(hit, ns);
    const bool back = face_viewer(dir, ng, ns);
    const float* albedo = cx.mesh.albedo(hit.prim);
    for (int k = 0; k < 3; ++k) {
        P[k] = float(p[k]);
        N[k] = ns[k];
        A[k] = albedo[k];
    }
    // Z from the stored P, so the AOVs agree with each other to the last bit of rounding.
    const double pf[3] = {P[0], P[1], P[2]};
    const double* row_z = cx.scene.camera.world_to_camera.data() + 8;
    r.Z[i] = float(-(row_z[0] * pf[0] + row_z[1] * pf[1] + row_z[2] * pf[2] + row_z[3]));
    sun_light(cx, hit, back, ng, ns, albedo, D);
    r.alpha[i] = 1;
}

Status render_impl(SceneRender& dst, const Scene& scene, int nthreads)
{
    double sun[3];
    if (Status s = check_scene(scene, sun); !s)
        return s;
    detail::RayMesh mesh;
    if (Status s = mesh.build(scene.mesh); !s)
        return s.with_context("scene '" + scene.name + "'");

    SceneRender out;
    out.width = scene.camera.width;
    out.height = scene.camera.height;
    const std::size_t n = std::size_t(out.width) * std::size_t(out.height);
    out.P.resize(3 * n);
    out.N.resize(3 * n);
    out.Z.resize(n);
    out.albedo.resize(3 * n);
    out.direct.resize(3 * n);
    out.alpha.resize(n);

    RenderContext cx{scene, mesh, mat4_identity(), {sun[0], sun[1], sun[2]}, out};
    if (!mat4_inverse(scene.camera.world_to_camera, cx.camera_to_world))
        return Status::Error("scene '" + scene.name + "': camera matrix is singular");
    parallel_for_tiles(out.width, out.height, kTile, nthreads, [&](const Tile& t) {
        detail::DenormalsGuard guard;
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x)
                shade_pixel(cx, x, y);
    });
    dst = std::move(out);
    return Status::OK();
}

bool render_sizes_ok(const SceneRender& r)
{
    if (r.width <= 0 || r.height <= 0)
        return false;
    const std::size_t n = std::size_t(r.width) * std::size_t(r.height);
    return r.P.size() == 3 * n && r.N.size() == 3 * n && r.Z.size() == n && r.albedo.size() == 3 * n &&
           r.direct.size() == 3 * n && r.alpha.size() == n;
}

}  // namespace

namespace detail {
// Shared with scene_exr.cpp.
Status check_render(const SceneRender& render, const Scene& scene)
{
    if (!render_sizes_ok(render))
        return Status::Error("scene render has an empty image or buffers of the wrong size");
    if (render.width != scene.camera.width || render.height != scene.camera.height)
        return Status::Error("scene render is " + std::to_string(render.width) + "x" +
                             std::to_string(render.height) + " but the scene's camera is " +
                             std::to_string(scene.camera.width) + "x" + std::to_string(scene.camera.height));
    return scene.camera.validate().with_context("camera");
}
}  // namespace detail

Status render_scene(SceneRender& dst, const Scene& scene, int nthreads)
{
    return detail::guarded("scene '" + scene.name + "'", "rendering",
                           [&] { return render_impl(dst, scene, nthreads); });
}

Status scene_frame(Frame& dst, const SceneRender& render, const Scene& scene)
{
    return detail::guarded("scene_frame", "converting the render", [&]() -> Status {
        if (Status s = detail::check_render(render, scene); !s)
            return s;
        Frame f;
        f.width = render.width;
        f.height = render.height;
        f.camera = scene.camera;
        const std::size_t n = f.pixels();
        f.position.resize(3 * n);
        f.normal.resize(3 * n);
        f.albedo = render.albedo;
        f.direct = render.direct;
        f.valid.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            // Doubles into the transform: camera space is where precision is kept.
            const double p[3] = {render.P[3 * i], render.P[3 * i + 1], render.P[3 * i + 2]};
            const double nn[3] = {render.N[3 * i], render.N[3 * i + 1], render.N[3 * i + 2]};
            scene.camera.world_to_camera_point(p, &f.position[3 * i]);
            scene.camera.world_to_camera_dir(nn, &f.normal[3 * i]);
            f.valid[i] = render.alpha[i] > 0 ? 1 : 0;
        }
        f.classify_background();
        dst = std::move(f);
        return Status::OK();
    });
}

}  // namespace ssdo
