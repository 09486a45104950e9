// SPDX-License-Identifier: Apache-2.0
#pragma once
// A triangle mesh prepared for ray casting with Embree 3, shared by the built-in scene
// renderer and the brute-force reference.
//
// - The Embree scene is committed once and then only read, so one RayMesh is shared by
//   every worker thread; each query builds its own RTCIntersectContext on the stack.
// - Front faces are counter-clockwise seen from the front (right-hand rule): the
//   geometric normal (v1 − v0) × (v2 − v0) points to the front side.
// - Smooth shading normals are derived from the mesh itself (ssdo::Mesh carries no
//   normals): each triangle corner averages, weighted by corner angle, the faces that
//   share its vertex index and lie within a crease angle of the triangle. Meshes express
//   hard edges either by not sharing vertices or by a fold sharper than the crease.

#include <ssdo/camera.h>
#include <ssdo/scene.h>
#include <ssdo/status.h>

#include <cstdint>
#include <vector>

namespace ssdo {
namespace detail {

/// Folds sharper than this (degrees) stay hard edges in the shading normals.
constexpr float kCreaseDegrees = 40.0f;

/// The closest hit of one ray.
struct RayHit {
    float t = 0;            ///< distance along the (unit) ray direction
    std::uint32_t prim = 0; ///< triangle index
    float u = 0, v = 0;     ///< barycentrics: p = (1 − u − v)·v0 + u·v1 + v·v2
    float ng[3] = {0, 0, 0};///< unit geometric normal of the triangle's front side
};

/// Checks index/vertex/albedo sizes, index range and finite vertices.
Status validate_mesh(const Mesh& mesh);

/// Sets flush-to-zero / denormals-are-zero on the current thread for its lifetime and
/// restores the previous mode after: Embree traversal slows down by orders of magnitude
/// on denormals, and worker threads do not inherit the caller's MXCSR.
class DenormalsGuard {
public:
    DenormalsGuard();
    ~DenormalsGuard();
    DenormalsGuard(const DenormalsGuard&) = delete;
    DenormalsGuard& operator=(const DenormalsGuard&) = delete;

private:
    unsigned saved_ = 0;
};

/// An immutable ray-castable copy of a Mesh.
class RayMesh {
public:
    RayMesh() = default;
    ~RayMesh();
    RayMesh(const RayMesh&) = delete;
    RayMesh& operator=(const RayMesh&) = delete;

    /// Copies `mesh` (transformed by `transform`, row-major column-vector, applied in
    /// double, when given) and builds the Embree scene. Fails without Embree.
    Status build(const Mesh& mesh, const Mat4d* transform = nullptr);

    /// Closest hit along org + t·dir, t in (tnear, tfar). `dir` must be unit length.
    bool intersect(const float org[3], const float dir[3], float tnear, float tfar, RayHit& hit) const;
    /// True when anything lies along org + t·dir, t in (tnear, tfar).
    bool occluded(const float org[3], const float dir[3], float tnear, float tfar) const;

    /// The hit point from the barycentrics (on the triangle, independent of t's rounding).
    void hit_point(const RayHit& hit, double p[3]) const;
    /// The hit point lifted off the flat triangle onto the smooth surface its corner
    /// normals describe (Hanika, "Hacking the Shadow Terminator", Ray Tracing Gems II,
    /// 2021): the origin for rays leaving the hit, so that a tessellated curved surface
    /// does not shadow itself along the terminator. Equals hit_point() on flat surfaces.
    void lifted_point(const RayHit& hit, double p[3]) const;
    /// The interpolated unit shading normal (front side) at the hit.
    void shading_normal(const RayHit& hit, float n[3]) const;
    /// Linear RGB albedo of triangle `prim` (0.8 grey when the mesh has none).
    const float* albedo(std::uint32_t prim) const;

private:
    void release();

    std::vector<float> vertices_;          // xyz, after the transform
    std::vector<std::uint32_t> indices_;
    std::vector<float> face_normals_;      // unit, xyz per triangle
    std::vector<float> corner_normals_;    // 3 corners × xyz per triangle
    std::vector<float> albedo_;            // rgb per triangle
    void* device_ = nullptr;               // RTCDevice
    void* scene_ = nullptr;                // RTCScene
};

}  // namespace detail
}  // namespace ssdo
