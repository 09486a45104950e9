// SPDX-License-Identifier: Apache-2.0
// The Occluders: one committed Embree scene in a frame's camera space, built from the
// peel sources (peel.h), shared read-only by every worker thread.
#include <ssdo/peel.h>

#include "core/embree.h"
#include "core/guarded.h"
#include "core/parallel.h"
#include "peel/peel_internal.h"
#include "scene/ray_mesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <new>
#include <string>
#include <vector>

#if SSDO_WITH_EMBREE
#include <embree3/rtcore.h>
#endif

namespace ssdo {

// The committed scene and what it was built for. Immutable once published: queries
// only read it, each with its own RTCIntersectContext on the stack, which is what makes
// Embree's rtcIntersect1 / rtcOccluded1 safe from any number of threads at once.
struct Occluders::Impl {
#if SSDO_WITH_EMBREE
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
#endif
    int width = 0, height = 0, origin_x = 0, origin_y = 0;
    Camera camera;
    OccluderStats stats;
    std::uint64_t triangles = 0;

    Impl() = default;
    Impl(const Impl&) = delete;
    Impl& operator=(const Impl&) = delete;
    ~Impl()
    {
#if SSDO_WITH_EMBREE
        if (scene)
            rtcReleaseScene(scene);
        if (device)
            rtcReleaseDevice(device);
#endif
    }
};

Occluders::Occluders() = default;
Occluders::~Occluders() = default;
Occluders::Occluders(const Occluders&) = default;
Occluders& Occluders::operator=(const Occluders&) = default;
Occluders::Occluders(Occluders&&) noexcept = default;
Occluders& Occluders::operator=(Occluders&&) noexcept = default;

bool Occluders::empty() const
{
    return !impl_;
}

std::uint64_t Occluders::triangles() const
{
    return impl_ ? impl_->triangles : 0;
}

OccluderStats Occluders::stats() const
{
    return impl_ ? impl_->stats : OccluderStats{};
}

bool Occluders::matches(const Frame& frame) const
{
    if (!impl_)
        return false;
    const Impl& m = *impl_;
    const Camera& a = m.camera;
    const Camera& b = frame.camera;
    return m.width == frame.width && m.height == frame.height && m.origin_x == frame.origin_x &&
           m.origin_y == frame.origin_y && a.projection == b.projection && a.fx == b.fx && a.fy == b.fy &&
           a.cx == b.cx && a.cy == b.cy && a.world_to_camera == b.world_to_camera;
}

#if SSDO_WITH_EMBREE
using detail::set_ray;
#endif

bool Occluders::occluded(const float org[3], const float dir[3], float tnear, float tfar) const
{
#if SSDO_WITH_EMBREE
    if (!impl_ || !impl_->scene)
        return false;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray;
    set_ray(ray, org, dir, tnear, tfar);
    rtcOccluded1(impl_->scene, &context, &ray);
    return ray.tfar < 0;  // Embree sets tfar = −inf on a hit
#else
    return false;
#endif
}

bool Occluders::intersect(const float org[3], const float dir[3], float tnear, float tfar, float& t) const
{
#if SSDO_WITH_EMBREE
    if (!impl_ || !impl_->scene)
        return false;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    set_ray(rh.ray, org, dir, tnear, tfar);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return false;
    t = rh.ray.tfar;
    return true;
#else
    return false;
#endif
}

namespace {

#if SSDO_WITH_EMBREE
using detail::embree_error_name;
using detail::embree_status;

// Attaches a camera-space triangle (per = 3) or quad (per = 4) geometry. Embree-allocated
// buffers are padded for its 16-byte loads of the last vertex.
Status attach(RTCDevice device, RTCScene scene, const std::vector<float>& vertices,
              const std::vector<std::uint32_t>& indices, int per, const char* what)
{
    const std::size_t nv = vertices.size() / 3, nt = indices.size() / std::size_t(per);
    if (nt == 0)
        return Status::OK();
    RTCGeometry geom = rtcNewGeometry(device, per == 4 ? RTC_GEOMETRY_TYPE_QUAD : RTC_GEOMETRY_TYPE_TRIANGLE);
    if (!geom)
        return embree_status(device, what);
    auto* vb = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
    auto* ib = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, per == 4 ? RTC_FORMAT_UINT4 : RTC_FORMAT_UINT3,
        std::size_t(per) * sizeof(std::uint32_t), nt));
    if (!vb || !ib) {
        rtcReleaseGeometry(geom);
        Status s = embree_status(device, what);
        return s ? Status::Error(std::string("embree: ") + what + ": cannot allocate geometry buffers") : s;
    }
    std::copy(vertices.begin(), vertices.end(), vb);
    std::copy(indices.begin(), indices.end(), ib);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    return embree_status(device, what);
}
#endif

Status check_inputs(const Frame& frame, const PeelInputs& in)
{
    if (Status s = frame.validate(); !s)
        return s.with_context("frame");
    if (!in.first_layer && in.layers.empty() && in.views.empty() && !in.mesh)
        return Status::Error("nothing to build occluders from (no first layer, no further layer, no view, no mesh)");
    if (!(in.thickness >= 0 && in.thickness <= 1e30f))
        return Status::Error("thickness " + std::to_string(in.thickness) + " is not in [0, 1e30]");
    return detail::validate_surface_options(in.surface);
}

// The first layer of `view` triangulated in its own camera space, its vertices carried
// into `frame`'s camera space by frame.w2c · view.w2c⁻¹ (composed and applied in double).
Status view_quads(detail::QuadMesh& q, const Frame& frame, const Frame& view, const SurfaceOptions& opt,
                  int nthreads)
{
    if (Status s = view.validate(); !s)
        return s;
    Mat4d inv;
    if (!mat4_inverse(view.camera.world_to_camera, inv))
        return Status::Error("its camera's world-to-camera transform is not invertible");
    const Mat4d m = mat4_mul(frame.camera.world_to_camera, inv);
    for (double v : m)
        if (!std::isfinite(v))
            return Status::Error("its camera-to-frame transform is not finite");
    if (Status s = detail::triangulate_layer(q, view.camera, detail::first_layer_view(view), opt, 0.0f, nthreads,
                                             nullptr);
        !s)
        return s;
    float* v = q.vertices.data();
    const std::size_t nv = q.vertices.size() / 3;
    for (std::size_t i = 0; i < nv; ++i) {  // a few multiply-adds per vertex: not worth threads
        const double x = v[3 * i], y = v[3 * i + 1], z = v[3 * i + 2];
        for (int r = 0; r < 3; ++r)
            v[3 * i + std::size_t(r)] = float(m[std::size_t(4 * r)] * x + m[std::size_t(4 * r + 1)] * y +
                                              m[std::size_t(4 * r + 2)] * z + m[std::size_t(4 * r + 3)]);
    }
    return Status::OK();
}

Status build_impl(std::shared_ptr<Occluders::Impl>& out, const Frame& frame, const PeelInputs& in, int nthreads)
{
    const auto start = std::chrono::steady_clock::now();
    if (Status s = check_inputs(frame, in); !s)
        return s;
    detail::DenormalsGuard guard;
    auto impl = std::make_shared<Occluders::Impl>();
    impl->width = frame.width, impl->height = frame.height;
    impl->origin_x = frame.origin_x, impl->origin_y = frame.origin_y;
    impl->camera = frame.camera;
    OccluderStats& st = impl->stats;

    // The sources in camera space, in a fixed order (geometry IDs are stable): layer
    // surfaces as quads, the mesh as triangles. Triangle counts count a quad as two.
    std::vector<detail::QuadMesh> layers;
    std::vector<std::string> names;
    if (in.first_layer) {
        detail::QuadMesh q;
        std::uint64_t shell = 0;
        if (Status s = detail::triangulate_layer(q, frame.camera, detail::first_layer_view(frame), in.surface,
                                                 in.thickness, nthreads, &shell);
            !s)
            return s.with_context("first layer");
        st.shell_triangles = 2 * shell;
        st.first_layer_triangles = 2 * (q.count() - shell);
        layers.push_back(std::move(q));
        names.push_back("first layer");
    }
    for (const DepthLayer& layer : in.layers) {
        detail::LayerView v;
        if (Status s = detail::layer_view(frame, layer, v); !s)
            return s;
        detail::QuadMesh q;
        if (Status s = detail::triangulate_layer(q, frame.camera, v, in.surface, 0.0f, nthreads, nullptr); !s)
            return s.with_context("depth layer '" + layer.name + "'");
        st.layer_triangles += 2 * q.count();
        layers.push_back(std::move(q));
        names.push_back("depth layer '" + layer.name + "'");
    }
    for (std::size_t k = 0; k < in.views.size(); ++k) {
        const std::string what = "view " + std::to_string(k);
        if (!in.views[k])
            return Status::Error(what + ": null frame");
        detail::QuadMesh q;
        if (Status s = view_quads(q, frame, *in.views[k], in.surface, nthreads); !s)
            return s.with_context(what);
        st.view_triangles += 2 * q.count();
        layers.push_back(std::move(q));
        names.push_back(what);
    }
    Mesh mesh;
    if (in.mesh) {
        std::size_t nonfinite = 0, degenerate = 0;
        if (Status s = detail::clean_mesh(mesh, *in.mesh, &frame.camera.world_to_camera, nonfinite, degenerate); !s)
            return s;
        st.mesh_triangles = mesh.triangles();
        st.dropped_triangles = nonfinite + degenerate;
    }
    impl->triangles =
        st.first_layer_triangles + st.shell_triangles + st.layer_triangles + st.view_triangles + st.mesh_triangles;

#if SSDO_WITH_EMBREE
    // Embree's build threads are its own; `nthreads` bounds them like ours.
    const std::string config = "threads=" + std::to_string(resolve_threads(nthreads));
    impl->device = rtcNewDevice(config.c_str());
    if (!impl->device)
        return Status::Error(std::string("embree: cannot create a device: ") +
                             embree_error_name(rtcGetDeviceError(nullptr)));
    impl->scene = rtcNewScene(impl->device);
    if (!impl->scene)
        return embree_status(impl->device, "creating the scene");
    // Watertight traversal: no leaks along the shared edges of a layer surface. The
    // default (medium) build quality: on this kind of machine low quality builds no
    // faster, and the quads already halve the primitive count.
    rtcSetSceneFlags(impl->scene, RTC_SCENE_FLAG_ROBUST);
    for (std::size_t k = 0; k < layers.size(); ++k) {
        if (Status s = attach(impl->device, impl->scene, layers[k].vertices, layers[k].quads, 4, names[k].c_str());
            !s)
            return s;
        layers[k] = detail::QuadMesh{};  // Embree holds its own copy: free ours as we go
    }
    if (Status s = attach(impl->device, impl->scene, mesh.vertices, mesh.indices, 3, "mesh"); !s)
        return s;
    rtcCommitScene(impl->scene);
    if (Status s = embree_status(impl->device, "building the scene"); !s)
        return s;
    st.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    out = std::move(impl);
    return Status::OK();
#else
    (void)layers;
    return Status::Error("the peel correction needs Embree: this libssdo was built without SSDO_WITH_EMBREE");
#endif
}

}  // namespace

Status view_surface(Mesh& dst, const Frame& frame, const Frame& view, const SurfaceOptions& opt, int nthreads)
{
    return detail::guarded("view surface", "triangulating", [&]() -> Status {
        if (Status s = frame.validate(); !s)
            return s.with_context("view surface: frame");
        if (Status s = detail::validate_surface_options(opt); !s)
            return s.with_context("view surface");
        detail::QuadMesh q;
        if (Status s = view_quads(q, frame, view, opt, nthreads); !s)
            return s.with_context("view surface");
        dst = detail::quads_to_mesh(std::move(q));
        return Status::OK();
    });
}

Status build_occluders(Occluders& dst, const Frame& frame, const PeelInputs& in, int nthreads)
{
    dst.impl_.reset();
    return detail::guarded("peel", "building the occluders", [&]() -> Status {
        std::shared_ptr<Occluders::Impl> impl;
        if (Status s = build_impl(impl, frame, in, nthreads); !s)
            return s.with_context("peel");
        dst.impl_ = std::move(impl);
        return Status::OK();
    });
}

}  // namespace ssdo
