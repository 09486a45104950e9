// SPDX-License-Identifier: Apache-2.0
#pragma once
// Test-only helpers (header-only, used by scene_test.cpp and reference_test.cpp):
// hand-assembled analytic scenes — planes and corners with known answers.

#include <ssdo/camera.h>
#include <ssdo/scene.h>

#include <array>
#include <cmath>
#include <cstdint>

namespace ssdo_test {

using V3 = std::array<double, 3>;

/// World → camera (row-major, column vectors, looking down −z) for a camera at `eye`
/// looking at `target`.
inline ssdo::Mat4d look_at(const V3& eye, const V3& target, const V3& up)
{
    auto sub = [](const V3& a, const V3& b) { return V3{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
    auto cross = [](const V3& a, const V3& b) {
        return V3{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    };
    auto unit = [](V3 a) {
        double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        return V3{a[0] / n, a[1] / n, a[2] / n};
    };
    const V3 f = unit(sub(target, eye));
    const V3 r = unit(cross(f, up));
    const V3 u = cross(r, f);
    const V3 rows[3] = {r, u, {-f[0], -f[1], -f[2]}};
    ssdo::Mat4d m = ssdo::mat4_identity();
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j)
            m[size_t(4 * i + j)] = rows[i][size_t(j)];
        m[size_t(4 * i + 3)] = -(rows[i][0] * eye[0] + rows[i][1] * eye[1] + rows[i][2] * eye[2]);
    }
    return m;
}

/// Appends quad a-b-c-d as two triangles, wound as given (counter-clockwise seen from
/// the side that is to be the front).
inline void add_quad(ssdo::Mesh& mesh, const V3& a, const V3& b, const V3& c, const V3& d,
                     const std::array<float, 3>& rgb)
{
    const auto base = std::uint32_t(mesh.vertices.size() / 3);
    for (const V3* p : {&a, &b, &c, &d})
        for (double v : *p)
            mesh.vertices.push_back(float(v));
    mesh.indices.insert(mesh.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    for (int t = 0; t < 2; ++t)
        mesh.albedo.insert(mesh.albedo.end(), rgb.begin(), rgb.end());
}

/// The floor y = 0 over x ∈ [x0, x1], z ∈ [z0, z1], front side up.
inline void add_floor(ssdo::Mesh& mesh, double x0, double x1, double z0, double z1, const std::array<float, 3>& rgb)
{
    add_quad(mesh, {x0, 0, z1}, {x1, 0, z1}, {x1, 0, z0}, {x0, 0, z0}, rgb);
}

/// The wall x = 0 over y ∈ [0, height], z ∈ [z0, z1], front side towards +x (or −x
/// when `flipped`, i.e. seen from +x it shows its back).
inline void add_wall_x0(ssdo::Mesh& mesh, double height, double z0, double z1, const std::array<float, 3>& rgb,
                        bool flipped = false)
{
    if (!flipped)
        add_quad(mesh, {0, 0, z1}, {0, 0, z0}, {0, height, z0}, {0, height, z1}, rgb);
    else
        add_quad(mesh, {0, 0, z1}, {0, height, z1}, {0, height, z0}, {0, 0, z0}, rgb);
}

/// A scene with the given mesh and a pinhole camera.
inline ssdo::Scene make_scene(const ssdo::Mesh& mesh, int width, int height, double hfov, const V3& eye,
                              const V3& target, const V3& up = {0, 1, 0})
{
    ssdo::Scene s;
    s.name = "test";
    s.mesh = mesh;
    s.camera = ssdo::Camera::perspective_fov(width, height, hfov, look_at(eye, target, up));
    s.camera.source = "test";
    return s;
}

}  // namespace ssdo_test
