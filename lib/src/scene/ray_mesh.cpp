// SPDX-License-Identifier: Apache-2.0
#include "scene/ray_mesh.h"

#include "core/embree.h"

#include <algorithm>
#include <cmath>
#include <string>

#if defined(__SSE__) || defined(_M_X64) || defined(__x86_64__)
#include <pmmintrin.h>
#include <xmmintrin.h>
#define SSDO_HAVE_MXCSR 1
#endif

#if SSDO_WITH_EMBREE
#include <embree3/rtcore.h>
#endif

namespace ssdo {
namespace detail {

Status validate_mesh(const Mesh& mesh)
{
    if (mesh.vertices.size() % 3 != 0)
        return Status::Error("mesh vertex array is not a multiple of 3 floats");
    if (mesh.indices.size() % 3 != 0)
        return Status::Error("mesh index array is not a multiple of 3");
    if (!mesh.albedo.empty() && mesh.albedo.size() != mesh.indices.size())
        return Status::Error("mesh albedo array must hold 3 floats per triangle (or be empty)");
    const std::size_t nverts = mesh.vertices.size() / 3;
    if (nverts > std::size_t(UINT32_MAX) || mesh.triangles() > std::size_t(UINT32_MAX))
        return Status::Error("mesh is too large (more than 2^32 vertices or triangles)");
    for (std::uint32_t i : mesh.indices)
        if (i >= nverts)
            return Status::Error("mesh index " + std::to_string(i) + " is out of range (" +
                                 std::to_string(nverts) + " vertices)");
    for (float v : mesh.vertices)
        if (!std::isfinite(v))
            return Status::Error("mesh has a non-finite vertex coordinate");
    return Status::OK();
}

DenormalsGuard::DenormalsGuard()
{
#if SSDO_HAVE_MXCSR
    saved_ = _mm_getcsr();
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
#endif
}

DenormalsGuard::~DenormalsGuard()
{
#if SSDO_HAVE_MXCSR
    _mm_setcsr(saved_);
#endif
}

namespace {

inline void sub3(const float* a, const float* b, double r[3])
{
    for (int k = 0; k < 3; ++k)
        r[k] = double(a[k]) - double(b[k]);
}
inline void cross3(const double a[3], const double b[3], double r[3])
{
    r[0] = a[1] * b[2] - a[2] * b[1];
    r[1] = a[2] * b[0] - a[0] * b[2];
    r[2] = a[0] * b[1] - a[1] * b[0];
}
inline double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline bool normalise3(double v[3])
{
    double n = std::sqrt(dot3(v, v));
    if (!(n > 0))
        return false;
    v[0] /= n, v[1] /= n, v[2] /= n;
    return true;
}

// Unit face normals (double, for the crease test) and the interior angle at each corner.
void face_frames(const std::vector<float>& verts, const std::vector<std::uint32_t>& idx,
                 std::vector<double>& normals, std::vector<double>& angles)
{
    const std::size_t ntri = idx.size() / 3;
    normals.assign(3 * ntri, 0.0);
    angles.assign(3 * ntri, 0.0);
    for (std::size_t t = 0; t < ntri; ++t) {
        const float* p[3];
        for (int k = 0; k < 3; ++k)
            p[k] = &verts[3 * std::size_t(idx[3 * t + std::size_t(k)])];
        double e1[3], e2[3], n[3];
        sub3(p[1], p[0], e1);
        sub3(p[2], p[0], e2);
        cross3(e1, e2, n);
        if (!normalise3(n))
            continue;  // degenerate: Embree never reports a hit on it, zero angles skip it
        for (int k = 0; k < 3; ++k)
            normals[3 * t + std::size_t(k)] = n[k];
        for (int k = 0; k < 3; ++k) {
            double a[3], b[3];
            sub3(p[(k + 1) % 3], p[k], a);
            sub3(p[(k + 2) % 3], p[k], b);
            double c = dot3(a, b) / std::sqrt(dot3(a, a) * dot3(b, b));
            angles[3 * t + std::size_t(k)] = std::acos(std::clamp(c, -1.0, 1.0));
        }
    }
}

// Corner normals with a crease angle (see ray_mesh.h), from the unit face normals `fn`
// and corner angles of face_frames(). Angle weighting makes the result independent of
// how a smooth surface happens to be split into triangles.
std::vector<float> corner_normals(const std::vector<float>& verts, const std::vector<std::uint32_t>& idx,
                                  const std::vector<double>& fn, const std::vector<double>& angle)
{
    const std::size_t nverts = verts.size() / 3, ntri = idx.size() / 3;

    // Vertex → incident corners, as a compressed row list.
    std::vector<std::size_t> start(nverts + 1, 0), corners(idx.size());
    for (std::uint32_t v : idx)
        ++start[v + 1];
    for (std::size_t v = 0; v < nverts; ++v)
        start[v + 1] += start[v];
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t c = 0; c < idx.size(); ++c)
        corners[fill[idx[c]]++] = c;

    const double cos_crease = std::cos(double(kCreaseDegrees) * 3.14159265358979323846 / 180.0);
    std::vector<float> out(9 * ntri, 0.0f);
    for (std::size_t c = 0; c < idx.size(); ++c) {
        const std::size_t t = c / 3;
        const double* own = &fn[3 * t];
        double sum[3] = {0, 0, 0};
        for (std::size_t k = start[idx[c]]; k < start[idx[c] + 1]; ++k) {
            const std::size_t other = corners[k];
            const double* n = &fn[3 * (other / 3)];
            if (dot3(n, own) < cos_crease)
                continue;
            for (int a = 0; a < 3; ++a)
                sum[a] += angle[other] * n[a];
        }
        if (!normalise3(sum))
            sum[0] = own[0], sum[1] = own[1], sum[2] = own[2];
        for (int a = 0; a < 3; ++a)
            out[3 * c + std::size_t(a)] = float(sum[a]);
    }
    return out;
}

}  // namespace

RayMesh::~RayMesh()
{
    release();
}

void RayMesh::release()
{
#if SSDO_WITH_EMBREE
    if (scene_)
        rtcReleaseScene(static_cast<RTCScene>(scene_));
    if (device_)
        rtcReleaseDevice(static_cast<RTCDevice>(device_));
#endif
    scene_ = nullptr;
    device_ = nullptr;
}

#if SSDO_WITH_EMBREE
using detail::embree_error_name;
using detail::embree_status;
#endif

Status RayMesh::build(const Mesh& mesh, const Mat4d* transform)
{
    release();
    if (Status s = validate_mesh(mesh); !s)
        return s;

    vertices_.resize(mesh.vertices.size());
    for (std::size_t v = 0; v < mesh.vertices.size(); v += 3) {
        const double w[3] = {mesh.vertices[v], mesh.vertices[v + 1], mesh.vertices[v + 2]};
        for (int i = 0; i < 3; ++i) {
            double r = w[i];
            if (transform) {
                const double* row = transform->data() + 4 * i;
                r = row[0] * w[0] + row[1] * w[1] + row[2] * w[2] + row[3];
            }
            vertices_[v + std::size_t(i)] = float(r);
        }
    }
    indices_ = mesh.indices;
    std::vector<double> face_normals, corner_angles;
    face_frames(vertices_, indices_, face_normals, corner_angles);
    corner_normals_ = corner_normals(vertices_, indices_, face_normals, corner_angles);
    // Degenerate faces (zero normal) are never hit; give them a harmless unit normal.
    face_normals_.resize(face_normals.size());
    for (std::size_t t = 0; t < face_normals.size(); t += 3) {
        const bool zero = face_normals[t] == 0 && face_normals[t + 1] == 0 && face_normals[t + 2] == 0;
        for (int k = 0; k < 3; ++k)
            face_normals_[t + std::size_t(k)] = zero ? (k == 2 ? 1.0f : 0.0f) : float(face_normals[t + std::size_t(k)]);
    }
    albedo_ = mesh.albedo;
    if (albedo_.empty())
        albedo_.assign(indices_.size(), 0.8f);

#if SSDO_WITH_EMBREE
    // One build thread: the BVH (and with it which of two triangles sharing an edge wins
    // a tie) then never depends on the thread count, so renders are bit-identical for
    // any nthreads. Tracing, the expensive part, runs on our own workers anyway.
    RTCDevice device = rtcNewDevice("threads=1");
    if (!device)
        return Status::Error(std::string("embree: cannot create a device: ") +
                             embree_error_name(rtcGetDeviceError(nullptr)));
    device_ = device;
    RTCScene scene = rtcNewScene(device);
    scene_ = scene;
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);  // watertight: no leaks along shared edges

    RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    const std::size_t nverts = vertices_.size() / 3, ntri = indices_.size() / 3;
    // Embree-allocated buffers are padded for its 16-byte loads of the last vertex.
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), nverts));
    auto* ib = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                                   RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t), ntri));
    if (!vb || !ib) {
        rtcReleaseGeometry(geom);
        Status s = embree_status(device, "allocating geometry buffers");
        return s ? Status::Error("embree: cannot allocate geometry buffers") : s;
    }
    std::copy(vertices_.begin(), vertices_.end(), vb);
    std::copy(indices_.begin(), indices_.end(), ib);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
    return embree_status(device, "building the scene");
#else
    return Status::Error("ray casting needs Embree: this libssdo was built without SSDO_WITH_EMBREE");
#endif
}

#if SSDO_WITH_EMBREE
using detail::set_ray;
#endif

bool RayMesh::intersect(const float org[3], const float dir[3], float tnear, float tfar, RayHit& hit) const
{
#if SSDO_WITH_EMBREE
    if (!scene_)
        return false;
    RTCIntersectContext context;  // per call, hence per thread
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    set_ray(rh.ray, org, dir, tnear, tfar);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(static_cast<RTCScene>(scene_), &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID)
        return false;
    hit.t = rh.ray.tfar;
    hit.prim = rh.hit.primID;
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
    // Our own face normal, not Embree's Ng, so the orientation rule is the one stated in
    // ray_mesh.h whatever Embree's internal convention is.
    const float* n = &face_normals_[3 * std::size_t(hit.prim)];
    hit.ng[0] = n[0], hit.ng[1] = n[1], hit.ng[2] = n[2];
    return true;
#else
    return false;
#endif
}

bool RayMesh::occluded(const float org[3], const float dir[3], float tnear, float tfar) const
{
#if SSDO_WITH_EMBREE
    if (!scene_)
        return false;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray;
    set_ray(ray, org, dir, tnear, tfar);
    rtcOccluded1(static_cast<RTCScene>(scene_), &context, &ray);
    return ray.tfar < 0;  // Embree marks an occluded ray with tfar = −inf
#else
    return false;
#endif
}

void RayMesh::hit_point(const RayHit& hit, double p[3]) const
{
    const double w0 = 1.0 - double(hit.u) - double(hit.v);
    const std::uint32_t* tri = &indices_[3 * std::size_t(hit.prim)];
    for (int k = 0; k < 3; ++k)
        p[k] = w0 * vertices_[3 * std::size_t(tri[0]) + std::size_t(k)] +
               double(hit.u) * vertices_[3 * std::size_t(tri[1]) + std::size_t(k)] +
               double(hit.v) * vertices_[3 * std::size_t(tri[2]) + std::size_t(k)];
}

void RayMesh::lifted_point(const RayHit& hit, double p[3]) const
{
    hit_point(hit, p);
    const std::uint32_t* tri = &indices_[3 * std::size_t(hit.prim)];
    const float* cn = &corner_normals_[9 * std::size_t(hit.prim)];
    const double w[3] = {1.0 - double(hit.u) - double(hit.v), double(hit.u), double(hit.v)};
    double out[3] = {0, 0, 0};
    for (int i = 0; i < 3; ++i) {
        // Project p onto corner i's tangent plane, but only ever move it outwards.
        const float* pi = &vertices_[3 * std::size_t(tri[i])];
        const float* ni = cn + 3 * i;
        double d[3] = {p[0] - pi[0], p[1] - pi[1], p[2] - pi[2]};
        const double h = std::min(0.0, d[0] * ni[0] + d[1] * ni[1] + d[2] * ni[2]);
        for (int k = 0; k < 3; ++k)
            out[k] += w[i] * (double(pi[k]) + d[k] - h * double(ni[k]));
    }
    for (int k = 0; k < 3; ++k)
        p[k] = out[k];
}

void RayMesh::shading_normal(const RayHit& hit, float n[3]) const
{
    const float* c = &corner_normals_[9 * std::size_t(hit.prim)];
    const double w0 = 1.0 - double(hit.u) - double(hit.v);
    double s[3];
    for (int k = 0; k < 3; ++k)
        s[k] = w0 * c[k] + double(hit.u) * c[3 + k] + double(hit.v) * c[6 + k];
    if (!normalise3(s))
        s[0] = hit.ng[0], s[1] = hit.ng[1], s[2] = hit.ng[2];
    for (int k = 0; k < 3; ++k)
        n[k] = float(s[k]);
}

const float* RayMesh::albedo(std::uint32_t prim) const
{
    return &albedo_[3 * std::size_t(prim)];
}

}  // namespace detail
}  // namespace ssdo
