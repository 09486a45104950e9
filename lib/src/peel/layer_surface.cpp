// SPDX-License-Identifier: Apache-2.0
// Depth layer → quads: one quad per pixel on the pixel's tangent plane, neighbours
// joined (sharing their deepest corner estimate) where they are one surface (peel.h,
// "Surfaces from depth layers").
//
// Passes, each parallel over rows and writing only its own rows' slots (deterministic
// for any thread count):
//   1. per pixel: is it a surface, its unit normal (given or reconstructed);
//   2. per pixel: joined to its right / lower neighbour? (depth jump + tangent planes);
//   3. per pixel corner: the up-to-4 adjacent pixels fall into connected groups; each
//      group is one vertex, the deepest of its members' corner estimates;
//   4. per pixel: one quad over its four corner vertices (+ the optional shell).
#include "peel/peel_internal.h"

#include "core/guarded.h"
#include "core/parallel.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <string>
#include <vector>

namespace ssdo {
namespace detail {

Status validate_surface_options(const SurfaceOptions& opt)
{
    if (!(opt.max_depth_jump > 0 && opt.max_depth_jump <= 100))
        return Status::Error("surface max_depth_jump " + std::to_string(opt.max_depth_jump) +
                             " is not in (0, 100]");
    if (!(opt.max_plane_gap_pixels >= 0 && opt.max_plane_gap_pixels <= 64))
        return Status::Error("surface max_plane_gap_pixels " + std::to_string(opt.max_plane_gap_pixels) +
                             " is not in [0, 64]");
    return Status::OK();
}

namespace {

// The geometry every pass reads, resolved once. Corner estimates run in float: their
// inputs are float camera-space positions and they end up as float vertices; they are
// computed ~12 times per pixel, the hot spot of the build.
struct Grid {
    const LayerView& L;
    bool ortho;
    double fx, fy, cx, cy;  // intrinsics, principal point relative to the data window
    double inv_f;           // pixel footprint per unit depth (perspective) or per unit (ortho)
    std::vector<std::uint8_t> ok;  // the pixel is a surface
    std::vector<float> normal;     // unit, 3 per pixel (meaningful where ok)
    std::vector<float> plane;      // dot(S, n) per pixel: the tangent plane is dot(x, n) = plane
    float ifx = 0, ify = 0, fcx = 0, fcy = 0;

    std::size_t index(int x, int y) const { return std::size_t(y) * std::size_t(L.width) + std::size_t(x); }
    glm::dvec3 point(std::size_t i) const
    {
        return glm::dvec3(L.position[3 * i], L.position[3 * i + 1], L.position[3 * i + 2]);
    }
    // Distance along the view axis: the depth of design.md (planar, > 0 in front).
    double depth(std::size_t i) const { return -double(L.position[3 * i + 2]); }
    // Pixel size at depth d.
    double footprint(double d) const { return ortho ? inv_f : std::fabs(d) * inv_f; }

    void prepare()
    {
        ifx = float(1.0 / fx), ify = float(1.0 / fy), fcx = float(cx), fcy = float(cy);
    }

    // Pixel i's estimate of corner (u, v): where the corner's view ray meets the pixel's
    // tangent plane. When that intersection is grazing (the ray within ~5.7° of the
    // plane: |cos| ≤ 0.1, the threshold of compute()'s depth test) or behind the camera,
    // the point of the ray at the pixel's depth is projected onto the plane instead: it
    // stays on the plane (an open plane stays exactly open) and within half a pixel
    // diagonal of the pixel's point.
    //
    // The view ray through data-window pixel corner (u, v) is o + t·dir with dir.z = −1,
    // so that t is the planar depth: perspective o = 0, dir = (a, b, −1); orthographic
    // o = (a, b, 0), dir = (0, 0, −1).
    glm::vec3 corner(std::size_t i, int u, int v) const
    {
        const float a = (float(u) - fcx) * ifx, b = -(float(v) - fcy) * ify;
        const glm::vec3 o = ortho ? glm::vec3(a, b, 0.0f) : glm::vec3(0.0f);
        const glm::vec3 dir = ortho ? glm::vec3(0.0f, 0.0f, -1.0f) : glm::vec3(a, b, -1.0f);
        const glm::vec3 n(normal[3 * i], normal[3 * i + 1], normal[3 * i + 2]);
        const float dn = glm::dot(dir, n);
        if (dn * dn > 0.01f * glm::dot(dir, dir)) {
            const float t = (plane[i] - glm::dot(o, n)) / dn;
            if (std::isfinite(t) && (ortho || t > 0))
                return o + t * dir;
        }
        const glm::vec3 S(L.position[3 * i], L.position[3 * i + 1], L.position[3 * i + 2]);
        const glm::vec3 F = o + float(depth(i)) * dir;
        return F - glm::dot(F - S, n) * n;
    }
};

inline bool finite3(const float* p)
{
    return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

// Pass 1: which pixels are surfaces, and their normals. A missing or unusable normal is
// reconstructed from the neighbours' positions: per axis the one-sided difference towards
// the neighbour of nearer depth (on both sides of a silhouette that is the neighbour on
// the same surface), crossed; with no neighbour on an axis, the pixel faces the camera.
void classify(Grid& g, int nthreads)
{
    const LayerView& L = g.L;
    const std::size_t n = std::size_t(L.width) * std::size_t(L.height);
    g.ok.assign(n, 0);
    g.normal.assign(3 * n, 0.0f);
    g.plane.assign(n, 0.0f);
    parallel_for(L.height, row_grain(L.width), nthreads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < L.width; ++x) {
                const std::size_t i = g.index(x, y);
                const float* p = &L.position[3 * i];
                bool ok = L.valid[i] != 0 && finite3(p) && std::fabs(p[0]) < 1e10f && std::fabs(p[1]) < 1e10f;
                const double d = -double(p[2]);
                ok = ok && d < 1e10 && (g.ortho ? d > -1e10 : d > 0);
                g.ok[i] = ok ? 1 : 0;
            }
    });
    parallel_for(L.height, row_grain(L.width), nthreads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < L.width; ++x) {
                const std::size_t i = g.index(x, y);
                if (!g.ok[i])
                    continue;
                glm::dvec3 nn(0.0);
                if (L.normal && finite3(&L.normal[3 * i]))
                    nn = glm::dvec3(L.normal[3 * i], L.normal[3 * i + 1], L.normal[3 * i + 2]);
                double len = glm::length(nn);
                if (!(len > 1e-6) || !std::isfinite(len)) {
                    const glm::dvec3 S = g.point(i);
                    auto pick = [&](int xa, int ya, int xb, int yb, glm::dvec3& diff) {
                        // Forward (a) and backward (b) neighbours; the nearer in depth wins.
                        const bool va = xa >= 0 && ya >= 0 && xa < L.width && ya < L.height && g.ok[g.index(xa, ya)];
                        const bool vb = xb >= 0 && yb >= 0 && xb < L.width && yb < L.height && g.ok[g.index(xb, yb)];
                        if (!va && !vb)
                            return false;
                        const double da = va ? std::fabs(g.depth(g.index(xa, ya)) - g.depth(i)) : 1e300;
                        const double db = vb ? std::fabs(g.depth(g.index(xb, yb)) - g.depth(i)) : 1e300;
                        diff = da <= db ? g.point(g.index(xa, ya)) - S : S - g.point(g.index(xb, yb));
                        return true;
                    };
                    glm::dvec3 dx, dy;
                    if (pick(x + 1, y, x - 1, y, dx) && pick(x, y + 1, x, y - 1, dy))
                        nn = glm::cross(dx, dy);
                    len = glm::length(nn);
                    if (!(len > 0) || !std::isfinite(len)) {
                        nn = g.ortho ? glm::dvec3(0, 0, 1) : -S;
                        len = glm::length(nn);
                    }
                }
                nn /= len;
                const glm::vec3 nf(nn);
                g.normal[3 * i] = nf.x, g.normal[3 * i + 1] = nf.y, g.normal[3 * i + 2] = nf.z;
                g.plane[i] = float(glm::dot(g.point(i), glm::dvec3(nf)));
            }
    });
}

// Pass 2 test: are pixels a and b (4-neighbours) one surface? Their corners (u0, v0)
// and (u1, v1) are the shared edge's ends.
bool joined(const Grid& g, const SurfaceOptions& opt, std::size_t a, std::size_t b, int u0, int v0, int u1, int v1)
{
    if (!g.ok[a] || !g.ok[b])
        return false;
    const double da = g.depth(a), db = g.depth(b);
    const double near = std::min(std::fabs(da), std::fabs(db));
    const double tol = double(opt.max_plane_gap_pixels) * g.footprint(near);
    // The relative depth jump (with a floor of the plane-gap tolerance, for orthographic
    // depths near 0).
    if (std::fabs(da - db) > std::max(double(opt.max_depth_jump) * near, tol))
        return false;
    // The tangent planes must agree at both ends of the shared edge.
    const float tol2 = float(tol * tol);
    const glm::vec3 d0 = g.corner(a, u0, v0) - g.corner(b, u0, v0);
    if (glm::dot(d0, d0) > tol2)
        return false;
    const glm::vec3 d1 = g.corner(a, u1, v1) - g.corner(b, u1, v1);
    return glm::dot(d1, d1) <= tol2;
}

// Pixel corner (u, v) has up to four adjacent pixels, members m = 0 (up-left), 1
// (up-right), 2 (down-left), 3 (down-right). The groups (connected components under
// the joins) are numbered in member order (the corner's code packs each member's group
// in 2 bits). Absent members get no group.
struct CornerGroups {
    std::uint8_t group[4] = {0, 0, 0, 0};
    bool present[4] = {false, false, false, false};
    int count = 0;
};

// The members of a group share one vertex: the *deepest* of their estimates (farthest
// from the camera). Every pixel's tangent plane faces the camera, so a point pushed away
// from the camera along its view ray lies on or behind that plane: each member's quad
// then lies on or behind its own tangent plane, and a ray leaving its point (offset
// along the normal) can never hit its own quad. Averaging instead would lift quads off
// their planes where the estimates disagree — at a concave crease (a floor meeting a
// wall) a pixel's point would end up under its own quad and occlude itself. The shared
// vertices make joined neighbours watertight (Embree's robust traversal does not leak
// along shared edges), creases included; at convex edges and on curved surfaces the
// price is a chamfer of at most `max_plane_gap_pixels` footprints.
CornerGroups corner_groups(const Grid& g, const std::vector<std::uint8_t>& right, const std::vector<std::uint8_t>& down,
                           int u, int v, glm::vec3* est)
{
    const int W = g.L.width, H = g.L.height;
    CornerGroups cg;
    const int mx[4] = {u - 1, u, u - 1, u}, my[4] = {v - 1, v - 1, v, v};
    for (int m = 0; m < 4; ++m) {
        cg.present[m] = mx[m] >= 0 && my[m] >= 0 && mx[m] < W && my[m] < H && g.ok[g.index(mx[m], my[m])];
        if (cg.present[m] && est)
            est[m] = g.corner(g.index(mx[m], my[m]), u, v);
    }

    // Union-find over 4 elements with the four joins around the corner.
    int parent[4] = {0, 1, 2, 3};
    auto find = [&](int k) {
        while (parent[k] != k)
            k = parent[k];
        return k;
    };
    auto unite = [&](int a, int b) {
        int ra = find(a), rb = find(b);
        if (ra != rb)
            parent[std::max(ra, rb)] = std::min(ra, rb);
    };
    auto link_r = [&](int x, int y) { return x >= 0 && y >= 0 && x + 1 < W && y < H && right[g.index(x, y)]; };
    auto link_d = [&](int x, int y) { return x >= 0 && y >= 0 && x < W && y + 1 < H && down[g.index(x, y)]; };
    if (link_r(u - 1, v - 1))
        unite(0, 1);
    if (link_r(u - 1, v))
        unite(2, 3);
    if (link_d(u - 1, v - 1))
        unite(0, 2);
    if (link_d(u, v - 1))
        unite(1, 3);
    int label[4] = {-1, -1, -1, -1};
    for (int m = 0; m < 4; ++m) {
        if (!cg.present[m])
            continue;
        int r = find(m);
        if (label[r] < 0)
            label[r] = cg.count++;
        cg.group[m] = std::uint8_t(label[r]);
    }
    return cg;
}

}  // namespace

Status triangulate_layer(QuadMesh& dst, const Camera& camera, const LayerView& L, const SurfaceOptions& opt,
                         float thickness, int nthreads, std::uint64_t* shell_quads)
{
    if (Status s = validate_surface_options(opt); !s)
        return s;
    if (!(thickness >= 0 && thickness <= 1e30f))
        return Status::Error("thickness " + std::to_string(thickness) + " is not in [0, 1e30]");
    if (L.width <= 0 || L.height <= 0 || !L.position || !L.valid)
        return Status::Error("depth layer is empty");
    const int W = L.width, H = L.height;
    // Vertices ≤ 4 per corner (×2 with the shell), quads ≤ 6 per pixel (front, back, 4
    // walls): both must fit the 32-bit indices.
    if (double(W + 1) * double(H + 1) * 8.0 > double(UINT32_MAX) || double(W) * double(H) * 24.0 > double(UINT32_MAX))
        return Status::Error("depth layer of " + std::to_string(W) + "x" + std::to_string(H) +
                             " pixels is too large to triangulate");

    Grid g{L, camera.projection == Camera::Projection::Orthographic, camera.fx, camera.fy,
           camera.cx - double(L.origin_x), camera.cy - double(L.origin_y),
           std::max(1.0 / camera.fx, 1.0 / camera.fy), {}, {}, {}};
    g.prepare();
    classify(g, nthreads);

    // Pass 2: joins to the right and downwards.
    const std::size_t n = std::size_t(W) * std::size_t(H);
    std::vector<std::uint8_t> right(n, 0), down(n, 0);
    parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t i = g.index(x, y);
                if (!g.ok[i])
                    continue;
                if (x + 1 < W)
                    right[i] = joined(g, opt, i, g.index(x + 1, y), x + 1, y, x + 1, y + 1) ? 1 : 0;
                if (y + 1 < H)
                    down[i] = joined(g, opt, i, g.index(x, y + 1), x, y + 1, x + 1, y + 1) ? 1 : 0;
            }
    });

    // Pass 3: corner vertices. First the count per corner row (prefix sums give each row
    // its place), then the positions.
    const int CW = W + 1, CH = H + 1;
    std::vector<std::uint32_t> row_start(std::size_t(CH) + 1, 0);
    std::vector<std::uint32_t> corner_first(std::size_t(CW) * std::size_t(CH), 0);
    std::vector<std::uint8_t> corner_code(std::size_t(CW) * std::size_t(CH), 0);  // 2 bits per member
    parallel_for(CH, row_grain(CW), nthreads, [&](int v0, int v1) {
        for (int v = v0; v < v1; ++v) {
            std::uint32_t count = 0;
            for (int u = 0; u < CW; ++u) {
                CornerGroups cg = corner_groups(g, right, down, u, v, nullptr);
                std::uint8_t code = 0;
                for (int m = 0; m < 4; ++m)
                    code = std::uint8_t(code | (cg.group[m] << (2 * m)));
                const std::size_t c = std::size_t(v) * std::size_t(CW) + std::size_t(u);
                corner_code[c] = code;
                corner_first[c] = count;  // row-relative for now
                count += std::uint32_t(cg.count);
            }
            row_start[std::size_t(v) + 1] = count;
        }
    });
    for (int v = 0; v < CH; ++v)
        row_start[std::size_t(v) + 1] += row_start[std::size_t(v)];
    const std::uint32_t nfront = row_start[std::size_t(CH)];
    const bool shell = thickness > 0;
    std::vector<float> verts(std::size_t(nfront) * 3 * (shell ? 2 : 1));
    parallel_for(CH, row_grain(CW), nthreads, [&](int v0, int v1) {
        for (int v = v0; v < v1; ++v)
            for (int u = 0; u < CW; ++u) {
                const std::size_t c = std::size_t(v) * std::size_t(CW) + std::size_t(u);
                corner_first[c] += row_start[std::size_t(v)];
                glm::vec3 est[4];
                CornerGroups cg = corner_groups(g, right, down, u, v, est);
                // Each group's deepest estimate (largest −z; the first on a tie).
                int deepest[4] = {-1, -1, -1, -1};
                for (int m = 0; m < 4; ++m) {
                    if (!cg.present[m])
                        continue;
                    int& d = deepest[cg.group[m]];
                    if (d < 0 || est[m].z < est[d].z)
                        d = m;
                }
                for (int k = 0; k < cg.count; ++k) {
                    const glm::vec3 pf = est[deepest[k]];
                    float* out = &verts[3 * (std::size_t(corner_first[c]) + std::size_t(k))];
                    out[0] = pf.x, out[1] = pf.y, out[2] = pf.z;
                    if (shell) {
                        // The back copy: `thickness` further from the camera along the view ray.
                        const glm::dvec3 p(pf);
                        glm::dvec3 b = g.ortho ? p + glm::dvec3(0, 0, -double(thickness))
                                               : p * (1.0 + double(thickness) / glm::length(p));
                        float* back = out + 3 * std::size_t(nfront);
                        back[0] = float(b.x), back[1] = float(b.y), back[2] = float(b.z);
                    }
                }
            }
    });

    // Pass 4: triangles. The vertex of pixel (x, y) at corner (u, v) where it is member m.
    auto vertex = [&](int u, int v, int m) {
        const std::size_t c = std::size_t(v) * std::size_t(CW) + std::size_t(u);
        return corner_first[c] + std::uint32_t((corner_code[c] >> (2 * m)) & 3u);
    };
    // Open boundary edges of pixel i: left, right, up, down (bit set).
    auto open_edges = [&](int x, int y) {
        unsigned e = 0;
        if (x == 0 || !right[g.index(x - 1, y)])
            e |= 1u;
        if (!right[g.index(x, y)])
            e |= 2u;
        if (y == 0 || !down[g.index(x, y - 1)])
            e |= 4u;
        if (!down[g.index(x, y)])
            e |= 8u;
        return e;
    };
    auto quads_of = [&](int x, int y) -> std::uint32_t {
        if (!g.ok[g.index(x, y)])
            return 0;
        if (!shell)
            return 1;
        unsigned e = open_edges(x, y);
        return 2 + std::uint32_t(((e & 1u) != 0) + ((e & 2u) != 0) + ((e & 4u) != 0) + ((e & 8u) != 0));
    };
    std::vector<std::uint32_t> tri_row(std::size_t(H) + 1, 0), front_row(std::size_t(H) + 1, 0);
    parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            std::uint32_t t = 0, f = 0;
            for (int x = 0; x < W; ++x) {
                t += quads_of(x, y);
                f += g.ok[g.index(x, y)] ? 1 : 0;
            }
            tri_row[std::size_t(y) + 1] = t;
            front_row[std::size_t(y) + 1] = f;
        }
    });
    for (int y = 0; y < H; ++y) {
        tri_row[std::size_t(y) + 1] += tri_row[std::size_t(y)];
        front_row[std::size_t(y) + 1] += front_row[std::size_t(y)];
    }
    const std::uint32_t nquad = tri_row[std::size_t(H)];
    std::vector<std::uint32_t> idx(4 * std::size_t(nquad));
    // Front quads come first (all rows), then the shell's: row y's front quads start at
    // front_row[y], its shell quads at nfront_quads + (tri_row[y] − front_row[y]).
    const std::uint32_t nfront_quads = front_row[std::size_t(H)];
    parallel_for(H, row_grain(W), nthreads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            std::size_t f = front_row[std::size_t(y)];
            std::size_t s = std::size_t(nfront_quads) + (tri_row[std::size_t(y)] - front_row[std::size_t(y)]);
            auto put = [&](std::size_t& k, std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
                idx[4 * k] = a, idx[4 * k + 1] = b, idx[4 * k + 2] = c, idx[4 * k + 3] = d;
                ++k;
            };
            for (int x = 0; x < W; ++x) {
                if (!g.ok[g.index(x, y)])
                    continue;
                // Pixel (x, y) is member 3 of corner (x, y), 2 of (x+1, y), 1 of (x, y+1),
                // 0 of (x+1, y+1). (TL, BL, BR, TR) runs counter-clockwise seen from the
                // camera (y up in camera space, down in pixels): front faces the camera.
                // Its diagonal (BL–TR, Embree's split) does not matter: all four corners
                // lie on or behind the pixel's tangent plane, so both triangles do.
                const std::uint32_t tl = vertex(x, y, 3), tr = vertex(x + 1, y, 2), bl = vertex(x, y + 1, 1),
                                    br = vertex(x + 1, y + 1, 0);
                put(f, tl, bl, br, tr);
                if (!shell)
                    continue;
                const std::uint32_t o = nfront;  // back copy offset
                put(s, tl + o, tr + o, br + o, bl + o);
                const unsigned e = open_edges(x, y);
                auto wall = [&](std::uint32_t a, std::uint32_t b) { put(s, a, b, b + o, a + o); };
                if (e & 1u)
                    wall(bl, tl);
                if (e & 2u)
                    wall(tr, br);
                if (e & 4u)
                    wall(tl, tr);
                if (e & 8u)
                    wall(br, bl);
            }
        }
    });

    QuadMesh m;
    m.vertices = std::move(verts);
    m.quads = std::move(idx);
    dst = std::move(m);
    if (shell_quads)
        *shell_quads = nquad - nfront_quads;
    return Status::OK();
}

Mesh quads_to_mesh(QuadMesh&& q)
{
    Mesh m;
    m.indices.resize(6 * q.count());
    for (std::size_t k = 0; k < q.count(); ++k) {
        const std::uint32_t* v = &q.quads[4 * k];
        const std::uint32_t t[6] = {v[0], v[1], v[3], v[2], v[3], v[1]};
        std::copy(t, t + 6, &m.indices[6 * k]);
    }
    q.quads = {};
    m.vertices = std::move(q.vertices);
    return m;
}

}  // namespace detail

namespace {

detail::LayerView frame_view(const Frame& frame)
{
    detail::LayerView v;
    v.width = frame.width, v.height = frame.height;
    v.origin_x = frame.origin_x, v.origin_y = frame.origin_y;
    v.position = frame.position.data();
    v.normal = frame.normal.data();
    v.valid = frame.valid.data();
    return v;
}

}  // namespace

namespace detail {

// Checks a DepthLayer against the frame and makes its view.
Status layer_view(const Frame& frame, const DepthLayer& layer, LayerView& v)
{
    const std::string what = "depth layer '" + (layer.name.empty() ? std::string("unnamed") : layer.name) + "'";
    const std::size_t n = frame.pixels();
    if (layer.position.size() != 3 * n)
        return Status::Error(what + ": position buffer holds " + std::to_string(layer.position.size()) +
                             " floats, the frame's " + std::to_string(frame.width) + "x" +
                             std::to_string(frame.height) + " data window needs " + std::to_string(3 * n));
    if (layer.valid.size() != n)
        return Status::Error(what + ": valid mask holds " + std::to_string(layer.valid.size()) + " values, needs " +
                             std::to_string(n));
    if (!layer.normal.empty() && layer.normal.size() != 3 * n)
        return Status::Error(what + ": normal buffer holds " + std::to_string(layer.normal.size()) +
                             " floats, needs " + std::to_string(3 * n) + " (or none)");
    v = frame_view(frame);
    v.position = layer.position.data();
    v.normal = layer.normal.empty() ? nullptr : layer.normal.data();
    v.valid = layer.valid.data();
    return Status::OK();
}

LayerView first_layer_view(const Frame& frame)
{
    return frame_view(frame);
}

}  // namespace detail

Status first_layer_surface(Mesh& dst, const Frame& frame, const SurfaceOptions& opt, int nthreads)
{
    return detail::guarded("first layer surface", "triangulating", [&]() -> Status {
        if (Status s = frame.validate(); !s)
            return s.with_context("first layer surface");
        detail::QuadMesh q;
        if (Status s = detail::triangulate_layer(q, frame.camera, detail::first_layer_view(frame), opt, 0.0f,
                                                 nthreads, nullptr);
            !s)
            return s.with_context("first layer surface");
        dst = detail::quads_to_mesh(std::move(q));
        return Status::OK();
    });
}

Status layer_surface(Mesh& dst, const Frame& frame, const DepthLayer& layer, const SurfaceOptions& opt, int nthreads)
{
    return detail::guarded("layer surface", "triangulating", [&]() -> Status {
        if (Status s = frame.validate(); !s)
            return s.with_context("layer surface");
        detail::LayerView v;
        if (Status s = detail::layer_view(frame, layer, v); !s)
            return s;
        detail::QuadMesh q;
        if (Status s = detail::triangulate_layer(q, frame.camera, v, opt, 0.0f, nthreads, nullptr); !s)
            return s.with_context("depth layer '" + layer.name + "'");
        dst = detail::quads_to_mesh(std::move(q));
        return Status::OK();
    });
}

}  // namespace ssdo
