// SPDX-License-Identifier: Apache-2.0
// User meshes for the peel correction: OBJ / PLY loading, cleaning, and the transform
// into the frame's camera space.
//
// Loading is defensive: a mesh comes from outside (a DCC export, a cache on a farm
// disk), so every count is checked against kMaxMeshElements and against the bytes the
// file actually holds before anything large is allocated, every number is parsed
// locale-independently (std::from_chars), and every failure names the file and line.
#include <ssdo/peel.h>

#include "core/guarded.h"
#include "peel/peel_internal.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <limits>
#include <new>
#include <string>
#include <string_view>
#include <vector>

namespace ssdo {

namespace detail {

Status clean_mesh(Mesh& dst, const Mesh& src, const Mat4d* transform, std::size_t& dropped_nonfinite,
                  std::size_t& dropped_degenerate)
{
    dropped_nonfinite = dropped_degenerate = 0;
    if (src.vertices.size() % 3 != 0)
        return Status::Error("mesh vertex array holds " + std::to_string(src.vertices.size()) +
                             " floats, not a multiple of 3");
    if (src.indices.size() % 3 != 0)
        return Status::Error("mesh index array holds " + std::to_string(src.indices.size()) +
                             " indices, not a multiple of 3");
    if (!src.albedo.empty() && src.albedo.size() != src.indices.size())
        return Status::Error("mesh albedo array must hold 3 floats per triangle (or be empty)");
    const std::size_t nv = src.vertices.size() / 3, nt = src.triangles();
    if (nv > std::size_t(UINT32_MAX) || nt > std::size_t(UINT32_MAX))
        return Status::Error("mesh is too large (more than 2^32 vertices or triangles)");
    for (std::size_t k = 0; k < src.indices.size(); ++k)
        if (src.indices[k] >= nv)
            return Status::Error("mesh index " + std::to_string(src.indices[k]) + " of triangle " +
                                 std::to_string(k / 3) + " is out of range (" + std::to_string(nv) + " vertices)");

    // Transform in double, then round once: camera space is where precision is kept.
    std::vector<float> verts(src.vertices.size());
    for (std::size_t v = 0; v < nv; ++v) {
        const double w[3] = {src.vertices[3 * v], src.vertices[3 * v + 1], src.vertices[3 * v + 2]};
        for (int i = 0; i < 3; ++i) {
            double r = w[i];
            if (transform) {
                const double* row = transform->data() + 4 * i;
                r = row[0] * w[0] + row[1] * w[1] + row[2] * w[2] + row[3];
            }
            verts[3 * v + std::size_t(i)] = float(r);  // ±inf when out of float range: dropped below
        }
    }
    std::vector<std::uint32_t> idx;
    std::vector<float> albedo;
    idx.reserve(src.indices.size());
    if (!src.albedo.empty())
        albedo.reserve(src.albedo.size());
    for (std::size_t t = 0; t < nt; ++t) {
        const std::uint32_t* tri = &src.indices[3 * t];
        bool finite = true;
        for (int k = 0; k < 3; ++k)
            for (int a = 0; a < 3; ++a)
                finite = finite && std::isfinite(verts[3 * std::size_t(tri[k]) + std::size_t(a)]);
        if (!finite) {
            ++dropped_nonfinite;
            continue;
        }
        // Zero area in the rounded (camera-space float) coordinates Embree will see.
        const float* p0 = &verts[3 * std::size_t(tri[0])];
        const float* p1 = &verts[3 * std::size_t(tri[1])];
        const float* p2 = &verts[3 * std::size_t(tri[2])];
        double e1[3], e2[3];
        for (int a = 0; a < 3; ++a) {
            e1[a] = double(p1[a]) - double(p0[a]);
            e2[a] = double(p2[a]) - double(p0[a]);
        }
        const double c[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                             e1[0] * e2[1] - e1[1] * e2[0]};
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || (c[0] == 0 && c[1] == 0 && c[2] == 0)) {
            ++dropped_degenerate;
            continue;
        }
        idx.insert(idx.end(), tri, tri + 3);
        if (!src.albedo.empty())
            albedo.insert(albedo.end(), src.albedo.begin() + std::ptrdiff_t(3 * t),
                          src.albedo.begin() + std::ptrdiff_t(3 * t + 3));
    }
    Mesh m;
    m.vertices = std::move(verts);
    m.indices = std::move(idx);
    m.albedo = std::move(albedo);
    dst = std::move(m);
    return Status::OK();
}

}  // namespace detail

Status camera_space_mesh(Mesh& dst, const Mesh& world, const Camera& camera, std::size_t* dropped)
{
    return detail::guarded("camera space mesh", "transforming the mesh", [&]() -> Status {
        if (Status s = camera.validate(); !s)
            return s.with_context("camera space mesh: camera");
        std::size_t nonfinite = 0, degenerate = 0;
        Status s = detail::clean_mesh(dst, world, &camera.world_to_camera, nonfinite, degenerate);
        if (dropped)
            *dropped = nonfinite + degenerate;
        return s;
    });
}

namespace {

// Files larger than this are refused before reading (kMaxMeshElements vertices of OBJ
// text are ~2 GB; binary PLY of that many is smaller).
constexpr std::uint64_t kMaxMeshFileBytes = std::uint64_t(4) << 30;

Status read_file(const std::string& path, std::string& data)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        return Status::Error(path + ": cannot open: " + std::strerror(errno));
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0)
        return Status::Error(path + ": cannot read (not a regular file?)");
    if (std::uint64_t(size) > kMaxMeshFileBytes)
        return Status::Error(path + ": file of " + std::to_string(size) + " bytes is larger than the " +
                             std::to_string(kMaxMeshFileBytes >> 30) + " GiB mesh limit");
    in.seekg(0, std::ios::beg);
    data.resize(std::size_t(size));
    if (size > 0 && !in.read(data.data(), size))
        return Status::Error(path + ": read error");
    return Status::OK();
}

bool parse_float(std::string_view tok, float& out)
{
    if (tok.empty())
        return false;
    if (tok.front() == '+')
        tok.remove_prefix(1);
    // from_chars accepts "nan" and "inf" (kept: the triangle is dropped and counted).
    auto r = std::from_chars(tok.data(), tok.data() + tok.size(), out);
    if (r.ec == std::errc::result_out_of_range) {
        out = std::numeric_limits<float>::infinity();  // too big for float: non-finite, dropped
        return r.ptr == tok.data() + tok.size();
    }
    return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}

bool parse_int(std::string_view tok, long long& out)
{
    if (!tok.empty() && tok.front() == '+')
        tok.remove_prefix(1);
    auto r = std::from_chars(tok.data(), tok.data() + tok.size(), out);
    return r.ec == std::errc() && r.ptr == tok.data() + tok.size() && !tok.empty();
}

// Splits on spaces and tabs.
void split(std::string_view line, std::vector<std::string_view>& toks)
{
    toks.clear();
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t'))
            ++i;
        std::size_t j = i;
        while (j < line.size() && line[j] != ' ' && line[j] != '\t')
            ++j;
        if (j > i)
            toks.push_back(line.substr(i, j - i));
        i = j;
    }
}

// Raw geometry as read, before cleaning; indices already 0-based and range-checked.
struct RawMesh {
    std::vector<float> vertices;
    std::vector<std::uint32_t> indices;
    std::size_t polygons = 0;
};

Status fan(RawMesh& m, const std::vector<long long>& poly, const std::string& where)
{
    if (poly.size() < 3)
        return Status::Error(where + ": face with " + std::to_string(poly.size()) + " vertices (needs 3 or more)");
    const std::size_t add = poly.size() - 2;
    if (m.indices.size() / 3 + add > kMaxMeshElements)
        return Status::Error(where + ": more than " + std::to_string(kMaxMeshElements) + " triangles");
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
        m.indices.push_back(std::uint32_t(poly[0]));
        m.indices.push_back(std::uint32_t(poly[k]));
        m.indices.push_back(std::uint32_t(poly[k + 1]));
    }
    ++m.polygons;
    return Status::OK();
}

// Wavefront OBJ: `v x y z [w]` and `f i[/t[/n]] ...` records; 1-based indices, negative
// ones relative to the vertices read so far. Positive indices are range-checked at the
// end (a forward reference is allowed by some writers).
Status parse_obj(const std::string& path, const std::string& data, RawMesh& m)
{
    std::vector<std::string_view> toks;
    std::vector<long long> poly;
    std::vector<std::size_t> face_line;  // line of each triangle, for range errors
    std::size_t line_no = 0, pos = 0;
    const std::string_view all(data);
    while (pos < all.size()) {
        std::size_t end = all.find('\n', pos);
        if (end == std::string_view::npos)
            end = all.size();
        std::string_view line = all.substr(pos, end - pos);
        pos = end + 1;
        ++line_no;
        if (const std::size_t hash = line.find('#'); hash != std::string_view::npos)
            line = line.substr(0, hash);
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
            line.remove_suffix(1);
        split(line, toks);
        if (toks.empty())
            continue;
        const std::string where = path + ":" + std::to_string(line_no);
        if (toks[0] == "v") {
            if (toks.size() < 4 || toks.size() > 5)
                return Status::Error(where + ": vertex needs 3 coordinates (x y z [w])");
            if (m.vertices.size() / 3 >= kMaxMeshElements)
                return Status::Error(where + ": more than " + std::to_string(kMaxMeshElements) + " vertices");
            for (int k = 1; k <= 3; ++k) {
                float f;
                if (!parse_float(toks[std::size_t(k)], f))
                    return Status::Error(where + ": bad vertex coordinate '" + std::string(toks[std::size_t(k)]) + "'");
                m.vertices.push_back(f);
            }
        } else if (toks[0] == "f") {
            poly.clear();
            const long long nv = (long long)(m.vertices.size() / 3);
            for (std::size_t k = 1; k < toks.size(); ++k) {
                std::string_view t = toks[k];
                t = t.substr(0, t.find('/'));
                long long i;
                if (!parse_int(t, i))
                    return Status::Error(where + ": bad face index '" + std::string(toks[k]) + "'");
                if (i == 0)
                    return Status::Error(where + ": face index 0 (OBJ indices start at 1)");
                if (i < 0) {
                    i = nv + i;  // -1 is the last vertex read
                    if (i < 0)
                        return Status::Error(where + ": relative face index " + std::string(toks[k]) +
                                             " reaches before the first vertex");
                } else {
                    i -= 1;
                    if (i >= (long long)kMaxMeshElements)
                        return Status::Error(where + ": face index " + std::string(toks[k]) + " is out of range");
                }
                poly.push_back(i);
            }
            if (Status s = fan(m, poly, where); !s)
                return s;
            face_line.resize(m.indices.size() / 3, line_no);
        }
        // vt, vn, o, g, s, usemtl, mtllib, l, p, ...: not geometry we need.
    }
    const std::size_t nv = m.vertices.size() / 3;
    for (std::size_t k = 0; k < m.indices.size(); ++k)
        if (m.indices[k] >= nv)
            return Status::Error(path + ":" + std::to_string(face_line[k / 3]) + ": face index " +
                                 std::to_string(std::uint64_t(m.indices[k]) + 1) + " is out of range (" +
                                 std::to_string(nv) + " vertices)");
    return Status::OK();
}

// PLY scalar types.
enum class PlyType { None, I8, U8, I16, U16, I32, U32, F32, F64 };

PlyType ply_type(std::string_view s)
{
    if (s == "char" || s == "int8") return PlyType::I8;
    if (s == "uchar" || s == "uint8") return PlyType::U8;
    if (s == "short" || s == "int16") return PlyType::I16;
    if (s == "ushort" || s == "uint16") return PlyType::U16;
    if (s == "int" || s == "int32") return PlyType::I32;
    if (s == "uint" || s == "uint32") return PlyType::U32;
    if (s == "float" || s == "float32") return PlyType::F32;
    if (s == "double" || s == "float64") return PlyType::F64;
    return PlyType::None;
}

std::size_t ply_size(PlyType t)
{
    switch (t) {
    case PlyType::I8: case PlyType::U8: return 1;
    case PlyType::I16: case PlyType::U16: return 2;
    case PlyType::I32: case PlyType::U32: case PlyType::F32: return 4;
    case PlyType::F64: return 8;
    default: return 0;
    }
}

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::None;       // scalar type, or list item type
    PlyType count_type = PlyType::None; // list count type (None: scalar)
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> props;
};

// Reads binary little-endian values (the host is little-endian on every platform we
// build for; memcpy keeps unaligned reads defined).
struct BinReader {
    const char* p;
    const char* end;
    bool read(PlyType t, double& out)
    {
        const std::size_t n = ply_size(t);
        if (std::size_t(end - p) < n)
            return false;
        switch (t) {
        case PlyType::I8: { std::int8_t v; std::memcpy(&v, p, 1); out = v; break; }
        case PlyType::U8: { std::uint8_t v; std::memcpy(&v, p, 1); out = v; break; }
        case PlyType::I16: { std::int16_t v; std::memcpy(&v, p, 2); out = v; break; }
        case PlyType::U16: { std::uint16_t v; std::memcpy(&v, p, 2); out = v; break; }
        case PlyType::I32: { std::int32_t v; std::memcpy(&v, p, 4); out = v; break; }
        case PlyType::U32: { std::uint32_t v; std::memcpy(&v, p, 4); out = v; break; }
        case PlyType::F32: { float v; std::memcpy(&v, p, 4); out = double(v); break; }
        case PlyType::F64: { double v; std::memcpy(&v, p, 8); out = v; break; }
        default: return false;
        }
        p += n;
        return true;
    }
};

// Reads ASCII tokens across line breaks.
struct TextReader {
    std::string_view s;
    std::size_t pos = 0;
    bool next(std::string_view& tok)
    {
        while (pos < s.size() && (s[pos] == ' ' || s[pos] == '\t' || s[pos] == '\n' || s[pos] == '\r'))
            ++pos;
        if (pos >= s.size())
            return false;
        std::size_t j = pos;
        while (j < s.size() && s[j] != ' ' && s[j] != '\t' && s[j] != '\n' && s[j] != '\r')
            ++j;
        tok = s.substr(pos, j - pos);
        pos = j;
        return true;
    }
    bool read(PlyType t, double& out)
    {
        std::string_view tok;
        if (!next(tok))
            return false;
        if (t == PlyType::F32 || t == PlyType::F64) {
            float f;  // coordinates end up in float anyway
            if (!parse_float(tok, f))
                return false;
            out = double(f);
            return true;
        }
        long long i;
        if (!parse_int(tok, i))
            return false;
        out = double(i);
        return true;
    }
};

template <class Reader>
Status ply_body(const std::string& path, Reader& rd, const std::vector<PlyElement>& elements, RawMesh& m)
{
    std::vector<long long> poly;
    std::uint64_t nv = 0;
    for (const PlyElement& e : elements)
        if (e.name == "vertex")
            nv = e.count;
    for (const PlyElement& e : elements) {
        const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
        int ix = -1, iy = -1, iz = -1, ilist = -1;
        for (std::size_t k = 0; k < e.props.size(); ++k) {
            const PlyProperty& p = e.props[k];
            if (is_vertex && p.count_type == PlyType::None) {
                if (p.name == "x") ix = int(k);
                if (p.name == "y") iy = int(k);
                if (p.name == "z") iz = int(k);
            }
            if (is_face && p.count_type != PlyType::None && (p.name == "vertex_indices" || p.name == "vertex_index"))
                ilist = int(k);
        }
        if (is_vertex)
            m.vertices.reserve(std::size_t(3 * e.count));
        for (std::uint64_t r = 0; r < e.count; ++r) {
            float xyz[3] = {0, 0, 0};
            for (std::size_t k = 0; k < e.props.size(); ++k) {
                const PlyProperty& p = e.props[k];
                const std::string where = path + ": element '" + e.name + "' " + std::to_string(r) + ", property '" +
                                          p.name + "'";
                if (p.count_type == PlyType::None) {
                    double v;
                    if (!rd.read(p.type, v))
                        return Status::Error(where + ": truncated or malformed");
                    if (int(k) == ix) xyz[0] = float(v);
                    if (int(k) == iy) xyz[1] = float(v);
                    if (int(k) == iz) xyz[2] = float(v);
                    continue;
                }
                double cnt;
                if (!rd.read(p.count_type, cnt) || !(cnt >= 0) || cnt > 1e6)
                    return Status::Error(where + ": bad list length");
                const std::size_t c = std::size_t(cnt);
                poly.clear();
                for (std::size_t j = 0; j < c; ++j) {
                    double v;
                    if (!rd.read(p.type, v))
                        return Status::Error(where + ": truncated or malformed");
                    if (int(k) == ilist) {
                        if (!(v >= 0 && v < double(nv)) || v != std::floor(v))
                            return Status::Error(path + ": face " + std::to_string(r) + ": vertex index " +
                                                 std::to_string((long long)v) + " is out of range (" +
                                                 std::to_string(nv) + " vertices)");
                        poly.push_back((long long)v);
                    }
                }
                if (int(k) == ilist)
                    if (Status s = fan(m, poly, path + ": face " + std::to_string(r)); !s)
                        return s;
            }
            if (is_vertex)
                m.vertices.insert(m.vertices.end(), xyz, xyz + 3);
        }
    }
    return Status::OK();
}

Status parse_ply(const std::string& path, const std::string& data, RawMesh& m)
{
    // Header: lines up to and including "end_header".
    std::size_t pos = 0, line_no = 0;
    std::vector<std::string_view> toks;
    std::vector<PlyElement> elements;
    enum class Format { None, Ascii, BinaryLE } format = Format::None;
    bool ended = false;
    const std::string_view all(data);
    while (pos < all.size() && !ended) {
        std::size_t end = all.find('\n', pos);
        if (end == std::string_view::npos)
            return Status::Error(path + ": PLY header has no end_header line");
        std::string_view line = all.substr(pos, end - pos);
        pos = end + 1;
        ++line_no;
        if (line_no > 10000)
            return Status::Error(path + ": PLY header is longer than 10000 lines");
        while (!line.empty() && (line.back() == '\r' || line.back() == ' '))
            line.remove_suffix(1);
        split(line, toks);
        const std::string where = path + ":" + std::to_string(line_no);
        if (line_no == 1) {
            if (toks.size() != 1 || toks[0] != "ply")
                return Status::Error(where + ": not a PLY file");
            continue;
        }
        if (toks.empty() || toks[0] == "comment" || toks[0] == "obj_info")
            continue;
        if (toks[0] == "format") {
            if (toks.size() < 2)
                return Status::Error(where + ": bad format line");
            if (toks[1] == "ascii")
                format = Format::Ascii;
            else if (toks[1] == "binary_little_endian")
                format = Format::BinaryLE;
            else if (toks[1] == "binary_big_endian")
                return Status::Error(where + ": binary_big_endian PLY is not supported (convert it to "
                                             "binary_little_endian or ascii)");
            else
                return Status::Error(where + ": unknown PLY format '" + std::string(toks[1]) + "'");
        } else if (toks[0] == "element") {
            long long c;
            if (toks.size() != 3 || !parse_int(toks[2], c) || c < 0)
                return Status::Error(where + ": bad element line");
            if (std::uint64_t(c) > kMaxMeshElements)
                return Status::Error(where + ": element '" + std::string(toks[1]) + "' count " +
                                     std::to_string(c) + " is beyond the limit of " +
                                     std::to_string(kMaxMeshElements));
            elements.push_back({std::string(toks[1]), std::uint64_t(c), {}});
        } else if (toks[0] == "property") {
            if (elements.empty())
                return Status::Error(where + ": property before any element");
            PlyProperty p;
            if (toks.size() == 5 && toks[1] == "list") {
                p.count_type = ply_type(toks[2]);
                p.type = ply_type(toks[3]);
                p.name = std::string(toks[4]);
                if (p.count_type == PlyType::None || p.count_type == PlyType::F32 || p.count_type == PlyType::F64 ||
                    p.type == PlyType::None)
                    return Status::Error(where + ": bad list property");
            } else if (toks.size() == 3) {
                p.type = ply_type(toks[1]);
                p.name = std::string(toks[2]);
                if (p.type == PlyType::None)
                    return Status::Error(where + ": unknown property type '" + std::string(toks[1]) + "'");
            } else {
                return Status::Error(where + ": bad property line");
            }
            elements.back().props.push_back(p);
        } else if (toks[0] == "end_header") {
            ended = true;
        } else {
            return Status::Error(where + ": unexpected header line '" + std::string(toks[0]) + "'");
        }
    }
    if (!ended)
        return Status::Error(path + ": PLY header has no end_header line");
    if (format == Format::None)
        return Status::Error(path + ": PLY header has no format line");
    const PlyElement* vertex = nullptr;
    const PlyElement* face = nullptr;
    for (const PlyElement& e : elements) {
        if (e.name == "vertex")
            vertex = &e;
        if (e.name == "face")
            face = &e;
    }
    if (!vertex)
        return Status::Error(path + ": PLY has no 'vertex' element");
    int found = 0;
    for (const PlyProperty& p : vertex->props)
        if (p.count_type == PlyType::None && (p.name == "x" || p.name == "y" || p.name == "z"))
            ++found;
    if (found != 3)
        return Status::Error(path + ": PLY vertex element needs scalar properties x, y and z");
    if (!face)
        return Status::Error(path + ": PLY has no 'face' element");
    bool has_list = false;
    for (const PlyProperty& p : face->props)
        has_list = has_list ||
                   (p.count_type != PlyType::None && (p.name == "vertex_indices" || p.name == "vertex_index"));
    if (!has_list)
        return Status::Error(path + ": PLY face element has no 'vertex_indices' list");

    if (format == Format::BinaryLE) {
        // Every record takes at least its scalar bytes plus its lists' count bytes: a file
        // too short for the counts it claims is refused before anything is allocated.
        std::uint64_t need = 0;
        for (const PlyElement& e : elements) {
            std::uint64_t rec = 0;
            for (const PlyProperty& p : e.props)
                rec += ply_size(p.count_type == PlyType::None ? p.type : p.count_type);
            need += rec * e.count;
        }
        if (need > all.size() - pos)
            return Status::Error(path + ": binary PLY is truncated (its header promises at least " +
                                 std::to_string(need) + " bytes of data, the file holds " +
                                 std::to_string(all.size() - pos) + ")");
        BinReader rd{data.data() + pos, data.data() + data.size()};
        return ply_body(path, rd, elements, m);
    }
    // ASCII: each vertex takes at least 2 bytes per property ("0 ").
    std::uint64_t need = 0;
    for (const PlyElement& e : elements)
        need += 2 * e.props.size() * e.count;
    if (need > all.size() - pos)
        return Status::Error(path + ": ascii PLY is truncated (fewer values than its header promises)");
    TextReader rd{all.substr(pos), 0};
    return ply_body(path, rd, elements, m);
}

}  // namespace

Status load_mesh(Mesh& dst, const std::string& path, MeshLoadInfo* info)
{
    return detail::guarded(path, "loading the mesh", [&]() -> Status {
        std::string data;
        if (Status s = read_file(path, data); !s)
            return s;
        if (data.empty())
            return Status::Error(path + ": empty file");
        RawMesh raw;
        const bool ply = data.size() >= 4 && data.compare(0, 3, "ply") == 0 && (data[3] == '\n' || data[3] == '\r');
        if (Status s = ply ? parse_ply(path, data, raw) : parse_obj(path, data, raw); !s)
            return s;
        data.clear();
        data.shrink_to_fit();
        if (raw.indices.empty())
            return Status::Error(path + ": no faces (" + std::to_string(raw.vertices.size() / 3) + " vertices)");
        Mesh src;
        src.vertices = std::move(raw.vertices);
        src.indices = std::move(raw.indices);
        std::size_t nonfinite = 0, degenerate = 0;
        Mesh cleaned;
        if (Status s = detail::clean_mesh(cleaned, src, nullptr, nonfinite, degenerate); !s)
            return s.with_context(path);
        if (cleaned.indices.empty())
            return Status::Error(path + ": no usable triangles (" + std::to_string(nonfinite) +
                                 " with a non-finite vertex, " + std::to_string(degenerate) + " degenerate)");
        if (info) {
            info->vertices = cleaned.vertices.size() / 3;
            info->polygons = raw.polygons;
            info->triangles = cleaned.triangles();
            info->dropped_nonfinite = nonfinite;
            info->dropped_degenerate = degenerate;
        }
        dst = std::move(cleaned);
        return Status::OK();
    });
}

}  // namespace ssdo
