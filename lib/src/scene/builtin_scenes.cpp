// SPDX-License-Identifier: Apache-2.0
// The built-in procedural scenes. World space is Y-up; every scene spans O(5) units so
// that the default radius (1) is a sensible neighbourhood. Every surface's front side
// (counter-clockwise winding, see ray_mesh.h) faces where light and camera can reach it,
// and each camera sees front faces only, so the render's two-sided shading and the
// reference's one-sided bounce agree on every visible surface.
#include <ssdo/scene.h>

#include "core/guarded.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <new>

namespace ssdo {

namespace {

constexpr double kPi = 3.14159265358979323846;
using Rgb = std::array<float, 3>;

// Appends oriented triangles, quads, boxes and spheres to a Mesh.
class MeshBuilder {
public:
    explicit MeshBuilder(Mesh& mesh) : mesh_(mesh) {}

    std::uint32_t vertex(const glm::dvec3& p)
    {
        auto index = std::uint32_t(mesh_.vertices.size() / 3);
        mesh_.vertices.push_back(float(p.x));
        mesh_.vertices.push_back(float(p.y));
        mesh_.vertices.push_back(float(p.z));
        return index;
    }

    // A triangle whose front side faces `front` (the winding is chosen to match), so
    // callers state intent instead of getting vertex order right by hand.
    void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c, const glm::dvec3& front, const Rgb& rgb)
    {
        glm::dvec3 n = glm::cross(position(b) - position(a), position(c) - position(a));
        if (glm::dot(n, front) < 0)
            std::swap(b, c);
        mesh_.indices.insert(mesh_.indices.end(), {a, b, c});
        mesh_.albedo.insert(mesh_.albedo.end(), rgb.begin(), rgb.end());
    }

    // A planar quad a-b-c-d (in order around its boundary) facing `front`. Its four
    // vertices are its own, so its edges stay hard.
    void quad(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c, const glm::dvec3& d,
              const glm::dvec3& front, const Rgb& rgb)
    {
        std::uint32_t ia = vertex(a), ib = vertex(b), ic = vertex(c), id = vertex(d);
        triangle(ia, ib, ic, front, rgb);
        triangle(ia, ic, id, front, rgb);
    }

    // An axis-aligned rectangle in the plane p[axis] = at, spanning [lo, hi] in the axes
    // (axis + 1) % 3 and (axis + 2) % 3 (y: z then x; z: x then y; x: y then z), facing `front`.
    void rect(int axis, double at, const glm::dvec2& lo, const glm::dvec2& hi, const glm::dvec3& front,
              const Rgb& rgb)
    {
        auto pt = [&](double u, double v) {
            glm::dvec3 p;
            p[axis] = at;
            p[(axis + 1) % 3] = u;
            p[(axis + 2) % 3] = v;
            return p;
        };
        quad(pt(lo.x, lo.y), pt(hi.x, lo.y), pt(hi.x, hi.y), pt(lo.x, hi.y), front, rgb);
    }

    // A box standing on y = base.y, footprint size.x × size.z, height size.y, turned by
    // `yaw_degrees` about +y, faces outward. No bottom face: it sits on the floor, is
    // never seen and would only be coplanar with the floor.
    void box(const glm::dvec3& base, const glm::dvec3& size, double yaw_degrees, const Rgb& rgb)
    {
        const double a = yaw_degrees * kPi / 180.0, c = std::cos(a), s = std::sin(a);
        const glm::dvec3 h = 0.5 * size;
        auto corner = [&](double x, double y, double z) {
            return base + glm::dvec3(c * x + s * z, y, -s * x + c * z);
        };
        const glm::dvec3 centre = base + glm::dvec3(0, h.y, 0);
        auto face = [&](const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec3& p3) {
            quad(p0, p1, p2, p3, 0.25 * (p0 + p1 + p2 + p3) - centre, rgb);
        };
        const double y1 = size.y;
        face(corner(-h.x, 0, h.z), corner(h.x, 0, h.z), corner(h.x, y1, h.z), corner(-h.x, y1, h.z));     // +z
        face(corner(-h.x, 0, -h.z), corner(h.x, 0, -h.z), corner(h.x, y1, -h.z), corner(-h.x, y1, -h.z)); // −z
        face(corner(h.x, 0, -h.z), corner(h.x, 0, h.z), corner(h.x, y1, h.z), corner(h.x, y1, -h.z));     // +x
        face(corner(-h.x, 0, -h.z), corner(-h.x, 0, h.z), corner(-h.x, y1, h.z), corner(-h.x, y1, -h.z)); // −x
        face(corner(-h.x, y1, -h.z), corner(h.x, y1, -h.z), corner(h.x, y1, h.z), corner(-h.x, y1, h.z)); // top
    }

    // A closed axis-aligned box [lo, hi], all six faces outward (for boxes that float:
    // rails, a stool's top, whose undersides are in the hemisphere of what lies below).
    void slab(const glm::dvec3& lo, const glm::dvec3& hi, const Rgb& rgb)
    {
        rect(0, lo.x, {lo.y, lo.z}, {hi.y, hi.z}, {-1, 0, 0}, rgb);
        rect(0, hi.x, {lo.y, lo.z}, {hi.y, hi.z}, {1, 0, 0}, rgb);
        rect(1, lo.y, {lo.z, lo.x}, {hi.z, hi.x}, {0, -1, 0}, rgb);
        rect(1, hi.y, {lo.z, lo.x}, {hi.z, hi.x}, {0, 1, 0}, rgb);
        rect(2, lo.z, {lo.x, lo.y}, {hi.x, hi.y}, {0, 0, -1}, rgb);
        rect(2, hi.z, {lo.x, lo.y}, {hi.x, hi.y}, {0, 0, 1}, rgb);
    }

    // A UV sphere with `segments` × `rings` quads; vertices are shared (poles and seam
    // included) so the shading normals are smooth all over.
    void sphere(const glm::dvec3& centre, double radius, int segments, int rings, const Rgb& rgb)
    {
        auto at = [&](double theta, double phi) {
            return centre + radius * glm::dvec3(std::sin(theta) * std::cos(phi), std::cos(theta),
                                                std::sin(theta) * std::sin(phi));
        };
        const std::uint32_t north = vertex(at(0, 0));
        const std::uint32_t first = vertex(at(kPi / rings, 0));
        for (int r = 1; r < rings; ++r)
            for (int s = (r == 1 ? 1 : 0); s < segments; ++s)
                vertex(at(kPi * r / rings, 2 * kPi * s / segments));
        const std::uint32_t south = vertex(at(kPi, 0));
        auto ring_vertex = [&](int r, int s) {  // r in [1, rings − 1]
            return first + std::uint32_t((r - 1) * segments + (s % segments));
        };
        auto outward = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
            return (position(a) + position(b) + position(c)) / 3.0 - centre;
        };
        auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) { triangle(a, b, c, outward(a, b, c), rgb); };
        for (int s = 0; s < segments; ++s) {
            tri(north, ring_vertex(1, s), ring_vertex(1, s + 1));
            tri(south, ring_vertex(rings - 1, s), ring_vertex(rings - 1, s + 1));
            for (int r = 1; r + 1 < rings; ++r) {
                tri(ring_vertex(r, s), ring_vertex(r + 1, s), ring_vertex(r + 1, s + 1));
                tri(ring_vertex(r, s), ring_vertex(r + 1, s + 1), ring_vertex(r, s + 1));
            }
        }
    }

private:
    glm::dvec3 position(std::uint32_t i) const
    {
        const float* p = &mesh_.vertices[3 * std::size_t(i)];
        return glm::dvec3(p[0], p[1], p[2]);
    }
    Mesh& mesh_;
};

// World → camera (row-major, column vectors, camera looking down −z, +y up).
Mat4d look_at(const glm::dvec3& eye, const glm::dvec3& target, const glm::dvec3& up)
{
    const glm::dvec3 f = glm::normalize(target - eye);
    const glm::dvec3 r = glm::normalize(glm::cross(f, up));
    const glm::dvec3 u = glm::cross(r, f);
    const glm::dvec3 rows[3] = {r, u, -f};
    Mat4d m = mat4_identity();
    for (int i = 0; i < 3; ++i) {
        m[size_t(4 * i)] = rows[i].x;
        m[size_t(4 * i + 1)] = rows[i].y;
        m[size_t(4 * i + 2)] = rows[i].z;
        m[size_t(4 * i + 3)] = -glm::dot(rows[i], eye);
    }
    return m;
}

// A pinhole camera at `eye` looking at `target` whose focal length is the largest that
// keeps every corner of the box [lo, hi] inside the image (with a 4 % margin), whatever
// the aspect ratio: the set is framed the same way at any resolution.
Camera framed_camera(int width, int height, const glm::dvec3& eye, const glm::dvec3& target, const glm::dvec3& lo,
                     const glm::dvec3& hi)
{
    Camera c;
    c.projection = Camera::Projection::Perspective;
    c.width = width;
    c.height = height;
    c.cx = 0.5 * width;
    c.cy = 0.5 * height;
    c.world_to_camera = look_at(eye, target, glm::dvec3(0, 1, 0));
    c.source = "built-in scene";
    double tan_x = 1e-6, tan_y = 1e-6;
    for (int k = 0; k < 8; ++k) {
        const double w[3] = {(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z};
        float p[3];
        c.world_to_camera_point(w, p);
        const double depth = std::max(1e-6, -double(p[2]));
        tan_x = std::max(tan_x, std::fabs(p[0]) / depth);
        tan_y = std::max(tan_y, std::fabs(p[1]) / depth);
    }
    c.fx = c.fy = std::min(0.5 * width / tan_x, 0.5 * height / tan_y) / 1.04;
    return c;
}

void set_sun(Scene& s, const glm::dvec3& towards_sun, float irradiance)
{
    const glm::dvec3 d = glm::normalize(towards_sun);
    s.sun_direction[0] = d.x, s.sun_direction[1] = d.y, s.sun_direction[2] = d.z;
    s.sun_irradiance[0] = s.sun_irradiance[1] = s.sun_irradiance[2] = irradiance;
}

// A 4 × 4 × 4 Cornell-like box with the classic albedos, open at the front (towards the
// camera) and at the top. The sun shines in through the missing ceiling from above,
// slightly right and front: the floor, the back wall, the red wall and the blocks are
// lit, the right wall's shadow falls across the floor beside the green wall, and the
// green wall itself only sees bounce light, so colour bleeds both ways.
void build_cornell(Scene& s, int width, int height)
{
    const Rgb white{0.73f, 0.73f, 0.73f}, red{0.63f, 0.065f, 0.05f}, green{0.14f, 0.45f, 0.091f};
    MeshBuilder b(s.mesh);
    b.rect(1, 0.0, {-2, -2}, {2, 2}, {0, 1, 0}, white);  // floor
    b.rect(2, -2.0, {-2, 0}, {2, 4}, {0, 0, 1}, white);  // back wall
    b.rect(0, -2.0, {0, -2}, {4, 2}, {1, 0, 0}, red);    // left wall
    b.rect(0, 2.0, {0, -2}, {4, 2}, {-1, 0, 0}, green);  // right wall
    b.box({-0.7, 0, -0.6}, {1.2, 2.4, 1.2}, 17.0, white);  // tall block, back left
    b.box({0.75, 0, 0.7}, {1.2, 1.2, 1.2}, -18.0, white);  // short block, front right
    // The camera stays inside the slabs of the walls (|x| < 2, z > −2), so it sees only
    // their inner faces, and looks down into the box over its front edge.
    s.camera = framed_camera(width, height, {0, 4.4, 8.2}, {0, 1.7, 0}, {-2, 0, -2}, {2, 4, 2});
    set_sun(s, {0.25, 1.0, 0.35}, 4.0f);
}

// A ground plane with a big and a small sphere resting on it and a turned box: contact
// occlusion and soft curved shadows.
void build_spheres(Scene& s, int width, int height)
{
    MeshBuilder b(s.mesh);
    b.rect(1, 0.0, {-5, -5}, {5, 5}, {0, 1, 0}, {0.7f, 0.7f, 0.7f});
    b.sphere({-0.7, 1.0, 0.0}, 1.0, 64, 32, {0.8f, 0.35f, 0.2f});
    b.sphere({1.2, 0.45, 1.0}, 0.45, 64, 32, {0.2f, 0.4f, 0.8f});
    b.box({1.3, 0, -1.0}, {1.0, 1.0, 1.0}, 30.0, {0.75f, 0.72f, 0.35f});
    s.camera = framed_camera(width, height, {0, 2.8, 6}, {0.1, 0.6, 0}, {-2.2, 0, -1.9}, {2.2, 2, 1.6});
    set_sun(s, {-0.6, 0.9, 0.35}, 3.0f);
}

// A floor and a back wall with thin tall pillars a little in front of the wall: the
// depth buffer sees the pillars' fronts only and takes them for thick walls.
void build_pillars(Scene& s, int width, int height)
{
    MeshBuilder b(s.mesh);
    b.rect(1, 0.0, {-2, -3.5}, {3, 3.5}, {0, 1, 0}, {0.5f, 0.55f, 0.6f});  // floor: z in [-2,3], x in ±3.5
    b.rect(2, -2.0, {-3.5, 0}, {3.5, 3.5}, {0, 0, 1}, {0.7f, 0.7f, 0.7f}); // back wall
    const double widths[5] = {0.06, 0.08, 0.1, 0.08, 0.06};
    for (int i = 0; i < 5; ++i)
        b.box({-2.0 + i, 0, -1.6}, {widths[i], 2.8, widths[i]}, 0.0, {0.8f, 0.75f, 0.6f});
    s.camera = framed_camera(width, height, {0, 1.6, 5}, {0, 1.3, -1.6}, {-2.4, 0, -2}, {2.4, 3, 0});
    set_sun(s, {0.5, 0.7, 0.6}, 3.0f);
}

// A stool on 3 cm legs and a lamp pole 4 cm thick, 0.3 in front of a wall, on a floor:
// thin things within the radius of a wall, which a depth buffer sees as their fronts
// only (issue 23's "poles and legs").
void build_stool(Scene& s, int width, int height)
{
    MeshBuilder b(s.mesh);
    const Rgb wood{0.6f, 0.45f, 0.3f}, metal{0.55f, 0.55f, 0.6f};
    b.rect(1, 0.0, {-1.5, -5}, {3, 5}, {0, 1, 0}, {0.55f, 0.55f, 0.5f});  // floor: z in [-1.5, 3], x in ±5
    b.rect(2, -1.5, {-5, 0}, {5, 3}, {0, 0, 1}, {0.75f, 0.72f, 0.68f});   // back wall
    // The stool: a 4 cm top 0.6 up, 0.7 × 0.5, on four 3 cm legs; its back 0.3 from the wall.
    b.slab({-0.85, 0.6, -1.2}, {-0.15, 0.64, -0.7}, wood);
    for (double x : {-0.83, -0.2})
        for (double z : {-1.18, -0.75})
            b.box({x + 0.015, 0, z + 0.015}, {0.03, 0.6, 0.03}, 0.0, wood);
    b.box({0.9, 0, -1.2}, {0.04, 2.2, 0.04}, 0.0, metal);  // the lamp pole
    b.box({1.5, 0, -1.0}, {0.03, 1.0, 0.03}, 0.0, metal);  // a thinner, shorter one, 0.5 off the wall
    s.camera = framed_camera(width, height, {0.3, 1.2, 2.6}, {0.3, 0.6, -1.0}, {-1.1, 0, -1.5}, {1.7, 1.5, -0.6});
    set_sun(s, {0.4, 0.9, 0.5}, 3.0f);
}

// A fence of 6 cm pickets every 25 cm on two rails, 0.45 in front of a wall (the Cycles
// fixture fence.exr's set, simplified): a slatted screen, thin in both directions.
void build_fence(Scene& s, int width, int height)
{
    MeshBuilder b(s.mesh);
    const Rgb paint{0.8f, 0.8f, 0.78f};
    b.rect(1, 0.0, {-2, -3.5}, {3, 3.5}, {0, 1, 0}, {0.45f, 0.5f, 0.4f});  // floor: z in [-2, 3], x in ±3.5
    b.rect(2, -2.0, {-3.5, 0}, {3.5, 3}, {0, 0, 1}, {0.7f, 0.62f, 0.55f}); // back wall
    for (int i = 0; i < 17; ++i)
        b.box({-2.0 + 0.25 * i, 0, -1.55}, {0.06, 1.2, 0.03}, 0.0, paint);
    for (double y : {0.25, 0.95})
        b.slab({-2.1, y, -1.6}, {2.1, y + 0.06, -1.565}, paint);
    s.camera = framed_camera(width, height, {0, 1.4, 3.0}, {0, 0.7, -1.5}, {-2.2, 0, -2}, {2.2, 1.6, -1.3});
    set_sun(s, {-0.3, 0.8, 0.6}, 3.0f);
}

// A room seen from inside, near a corner: a floor and two walls that leave the frame
// on every side, a cabinet in the corner, a low block and a ball (the border rule's
// scene: occluders just past the frame's edge).
void build_room(Scene& s, int width, int height)
{
    MeshBuilder b(s.mesh);
    b.rect(1, 0.0, {-3, -2.5}, {4, 4}, {0, 1, 0}, {0.6f, 0.5f, 0.4f});   // floor: z in [-3, 4], x in [-2.5, 4]
    b.rect(2, -3.0, {-2.5, 0}, {4, 3}, {0, 0, 1}, {0.75f, 0.75f, 0.7f}); // back wall
    b.rect(0, -2.5, {0, -3}, {3, 4}, {1, 0, 0}, {0.55f, 0.65f, 0.7f});   // left wall
    b.box({-1.9, 0, -2.5}, {1.0, 1.8, 0.8}, 0.0, {0.5f, 0.35f, 0.25f});   // cabinet in the corner
    b.box({0.8, 0, -1.4}, {1.2, 0.45, 0.8}, 20.0, {0.3f, 0.4f, 0.6f});    // a low block
    b.sphere({-0.4, 0.35, -0.8}, 0.35, 48, 24, {0.8f, 0.3f, 0.25f});
    // Framed on a box well inside the room, so that its walls and floor run past every
    // edge of the frame.
    s.camera = framed_camera(width, height, {0.9, 1.5, 2.2}, {-0.6, 0.6, -2.0}, {-1.8, 0, -2.6}, {1.4, 1.2, -0.4});
    set_sun(s, {0.3, 1.0, 0.4}, 3.0f);
}

struct BuiltinScene {
    const char* name;
    void (*build)(Scene&, int, int);
};
constexpr BuiltinScene kScenes[] = {
    {"cornell", build_cornell},
    {"spheres", build_spheres},
    {"pillars", build_pillars},
    {"stool", build_stool},
    {"fence", build_fence},
    {"room", build_room},
};

}  // namespace

std::vector<std::string> builtin_scene_names()
{
    std::vector<std::string> names;
    for (const BuiltinScene& s : kScenes)
        names.emplace_back(s.name);
    return names;
}

Status make_builtin_scene(Scene& dst, const std::string& name, int width, int height)
{
    if (width <= 0 || height <= 0 || width > (1 << 16) || height > (1 << 16))
        return Status::Error("built-in scene: image size " + std::to_string(width) + "x" + std::to_string(height) +
                             " is not in [1, 65536]");
    for (const BuiltinScene& entry : kScenes) {
        if (name != entry.name)
            continue;
        return detail::guarded("built-in scene '" + name + "'", "building it", [&]() -> Status {
            Scene s;
            s.name = name;
            entry.build(s, width, height);
            dst = std::move(s);
            return Status::OK();
        });
    }
    std::string known;
    for (const BuiltinScene& s : kScenes)
        known += (known.empty() ? "" : ", ") + std::string(s.name);
    return Status::Error("unknown built-in scene '" + name + "' (known: " + known + ")");
}

}  // namespace ssdo
