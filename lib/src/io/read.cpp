// SPDX-License-Identifier: Apache-2.0
// read_frame(): OpenEXR AOVs → a camera-space Frame.
//
// Order of work, so that a lying or broken file costs nothing: headers of every part are
// read and checked against the limits, the channels are mapped to roles, and only then the
// needed channel ranges are read, each read checked (OIIO 2.4 can return zeros for a
// truncated part when its errors are not looked at).

#include <ssdo/io.h>

#include "io/aov.h"
#include "io/camera_fit.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>

namespace ssdo {

namespace {

using io::Role;
using io::Space;

std::string fmt(const char* f, double a)
{
    char buf[64];
    std::snprintf(buf, sizeof(buf), f, a);
    return buf;
}

std::string oiio_error(OIIO::ImageInput* in)
{
    std::string e = in ? in->geterror() : std::string();
    if (e.empty())
        e = OIIO::geterror();
    while (!e.empty() && (e.back() == '\n' || e.back() == ' '))
        e.pop_back();
    return e.empty() ? std::string("unknown OpenImageIO error") : e;
}

// A 4×4 matrix attribute (M44f or M44d) as doubles, Imath layout m[4*row + col].
bool matrix_attribute(const OIIO::ImageSpec& spec, const char* name, double out[16])
{
    const OIIO::ParamValue* p = spec.find_attribute(name);
    if (!p)
        return false;
    const OIIO::TypeDesc t = p->type();
    const size_t count = size_t(p->nvalues()) * t.numelements() * t.aggregate;
    if (count != 16)
        return false;
    if (t.basetype == OIIO::TypeDesc::FLOAT) {
        const float* f = static_cast<const float*>(p->data());
        for (int i = 0; i < 16; ++i)
            out[i] = f[i];
        return true;
    }
    if (t.basetype == OIIO::TypeDesc::DOUBLE) {
        const double* d = static_cast<const double*>(p->data());
        std::copy(d, d + 16, out);
        return true;
    }
    return false;
}

struct Raw {
    std::vector<float> data[io::kRoleCount];  // per role, ncomp floats per pixel
};

int ncomp(Role r) { return (r == Role::Depth || r == Role::Alpha) ? 1 : 3; }

Status read_impl(Frame& out, const std::string& path, const ReadOptions& opt, AovReport* report)
{
    auto in = OIIO::ImageInput::open(path);
    if (!in)
        return Status::Error(path + ": cannot open: " + oiio_error(nullptr));

    // ---- headers --------------------------------------------------------------------------
    std::vector<OIIO::ImageSpec> specs;
    std::vector<io::PartInfo> parts;
    for (int s = 0; s < 100000; ++s) {
        if (!in->seek_subimage(s, 0))
            break;
        const OIIO::ImageSpec& spec = in->spec();
        io::PartInfo part;
        part.index = s;
        part.name = spec.get_string_attribute("oiio:subimagename", spec.get_string_attribute("name"));
        if (spec.nchannels > opt.max_channels || spec.nchannels < 0)
            return Status::Error(path + ": part " + part.label() + " declares " + std::to_string(spec.nchannels) +
                                 " channels, more than the limit of " + std::to_string(opt.max_channels));
        part.channels.assign(spec.channelnames.begin(), spec.channelnames.end());
        part.channels.resize(size_t(spec.nchannels));
        part.deep = spec.deep;
        for (const auto& a : spec.extra_attribs)
            part.attribute_names.push_back(a.name().string());
        specs.push_back(spec);
        parts.push_back(std::move(part));
    }
    in->geterror();  // the failed seek past the last part is not an error
    if (parts.empty())
        return Status::Error(path + ": no readable image in the file");

    // ---- AOV mapping ---------------------------------------------------------------------
    io::Mapping map;
    if (Status s = io::map_aovs(map, parts, opt.preset, opt.aov_overrides); !s)
        return s.with_context(path);
    // Auto-detection tried every preset, so the error lists every preset's patterns.
    const io::Preset* shown = map.confidence == "explicit" ? map.preset : nullptr;
    if (!map[Role::Normal].found)
        return Status::Error(path + ": no normal AOV found (looked for " +
                             io::describe_patterns(Role::Normal, shown) +
                             "; channels present: " + io::list_channels(parts) + ")");
    if (!map[Role::Position].found && !map[Role::Depth].found)
        return Status::Error(path + ": no position or depth AOV found (looked for " +
                             io::describe_patterns(Role::Position, shown) + ", " +
                             io::describe_patterns(Role::Depth, shown) + "; channels present: " +
                             io::list_channels(parts) + ")");

    AovReport rep;
    rep.preset = map.preset ? map.preset->name : std::string("custom");
    rep.confidence = map.confidence;
    rep.preset_reason = map.reason;
    rep.notes = map.notes;

    // ---- windows and limits (before any pixel buffer exists) ----------------------------
    const OIIO::ImageSpec& ref = specs[size_t(map[Role::Normal].part)];
    const std::string ref_label = parts[size_t(map[Role::Normal].part)].label();
    for (const io::RoleMatch& r : map.roles) {
        if (!r.found)
            continue;
        const OIIO::ImageSpec& sp = specs[size_t(r.part)];
        if (sp.x != ref.x || sp.y != ref.y || sp.width != ref.width || sp.height != ref.height)
            return Status::Error(path + ": part " + parts[size_t(r.part)].label() + " (" + role_name(r.role) +
                                 ") has a different data window than part " + ref_label + " (normal)");
        if (sp.full_x != ref.full_x || sp.full_y != ref.full_y || sp.full_width != ref.full_width ||
            sp.full_height != ref.full_height)
            return Status::Error(path + ": part " + parts[size_t(r.part)].label() + " (" + role_name(r.role) +
                                 ") has a different display window than part " + ref_label + " (normal)");
    }
    if (ref.width <= 0 || ref.height <= 0 || ref.depth != 1)
        return Status::Error(path + ": part " + ref_label + " has an empty or volumetric data window (" +
                             std::to_string(ref.width) + "x" + std::to_string(ref.height) + "x" +
                             std::to_string(ref.depth) + ")");
    const std::int64_t npix64 = std::int64_t(ref.width) * std::int64_t(ref.height);
    if (npix64 > opt.max_pixels)
        return Status::Error(path + ": data window " + std::to_string(ref.width) + "x" + std::to_string(ref.height) +
                             " (" + std::to_string(npix64) + " pixels) exceeds the limit of " +
                             std::to_string(opt.max_pixels) + " pixels");
    if (ref.full_width <= 0 || ref.full_height <= 0)
        return Status::Error(path + ": empty display window");
    const int W = ref.width, H = ref.height;
    const size_t npix = size_t(npix64);
    const int ox = ref.x - ref.full_x, oy = ref.y - ref.full_y;
    const int DW = ref.full_width, DH = ref.full_height;

    for (const io::RoleMatch& r : map.roles) {
        if (!r.found)
            continue;
        AovReport::Role rr;
        rr.role = role_name(r.role);
        rr.part = parts[size_t(r.part)].label();
        rr.channels = r.channel_names;
        rr.space = io::space_name(r.space);
        rr.note = r.note;
        rep.roles.push_back(rr);
    }

    // ---- pixels: only the mapped channels, in contiguous runs per part ------------------
    Raw raw;
    for (size_t pi = 0; pi < parts.size(); ++pi) {
        std::vector<int> chans;
        for (const io::RoleMatch& r : map.roles)
            if (r.found && size_t(r.part) == pi)
                chans.insert(chans.end(), r.channel_index.begin(), r.channel_index.end());
        if (chans.empty())
            continue;
        std::sort(chans.begin(), chans.end());
        chans.erase(std::unique(chans.begin(), chans.end()), chans.end());
        // Runs of needed channels; a gap of one or two unused channels is read through
        // rather than paying another decode of the whole part.
        std::vector<std::pair<int, int>> runs;
        for (int c : chans) {
            if (!runs.empty() && c - runs.back().second <= 2)
                runs.back().second = c + 1;
            else
                runs.push_back({c, c + 1});
        }
        for (const auto& run : runs) {
            const int nc = run.second - run.first;
            std::vector<float> buf(npix * size_t(nc));
            bool ok = in->read_image(int(pi), 0, run.first, run.second, OIIO::TypeFloat, buf.data());
            if (!ok || in->has_error())
                return Status::Error(path + ": part " + parts[pi].label() + ": reading channels " +
                                     parts[pi].channels[size_t(run.first)] + " .. " +
                                     parts[pi].channels[size_t(run.second - 1)] + " failed: " + oiio_error(in.get()));
            for (const io::RoleMatch& r : map.roles) {
                if (!r.found || size_t(r.part) != pi)
                    continue;
                std::vector<float>& dst = raw.data[int(r.role)];
                const int k = ncomp(r.role);
                if (dst.empty())
                    dst.resize(npix * size_t(k));
                for (int c = 0; c < k; ++c) {
                    const int ci = r.channel_index[size_t(c)];
                    if (ci < run.first || ci >= run.second)
                        continue;
                    const float* src = buf.data() + (ci - run.first);
                    float* d = dst.data() + c;
                    for (size_t i = 0; i < npix; ++i)
                        d[i * size_t(k)] = src[i * size_t(nc)];
                }
            }
        }
    }
    in->close();

    // ---- foreground mask from alpha and depth ---------------------------------------------
    std::vector<std::uint8_t> valid(npix, 1);
    if (map[Role::Alpha].found) {
        const auto& a = raw.data[int(Role::Alpha)];
        for (size_t i = 0; i < npix; ++i)
            if (!(a[i] > 0))
                valid[i] = 0;
    }
    if (map[Role::Depth].found) {
        const auto& z = raw.data[int(Role::Depth)];
        for (size_t i = 0; i < npix; ++i)
            if (!(z[i] > 0 && z[i] < 1e10f))  // sky rules of design.md; NaN fails too
                valid[i] = 0;
    }
    const auto& Nraw = raw.data[int(Role::Normal)];
    const bool normal01 = map[Role::Normal].unsigned_normal;

    // Foreground pixels with world positions, seen at their pixel centres: the samples for
    // fitting / checking the camera. Streamed, not stored: at 4K a vector of every pixel's
    // correspondence would cost more than the frame itself.
    const bool world_pos = map[Role::Position].found && map[Role::Position].space == Space::World;
    const std::vector<float>* Praw = world_pos ? &raw.data[int(Role::Position)] : nullptr;
    auto is_fg = [&](size_t i) {
        const float* p = &(*Praw)[3 * i];
        const float* n = &Nraw[3 * i];
        if (!valid[i] || !std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
            return false;
        if (p[0] == 0 && p[1] == 0 && p[2] == 0)  // renderers write P = 0 for the background
            return false;
        if (!(std::isfinite(n[0]) && std::isfinite(n[1]) && std::isfinite(n[2])))
            return false;
        return normal01 || n[0] != 0 || n[1] != 0 || n[2] != 0;
    };
    auto correspondence = [&](size_t i) {
        io::Correspondence c;
        for (int k = 0; k < 3; ++k)
            c.X[k] = (*Praw)[3 * i + size_t(k)];
        c.u = ox + int(i % size_t(W)) + 0.5;
        c.v = oy + int(i / size_t(W)) + 0.5;
        return c;
    };
    size_t nfg = 0;
    if (world_pos)
        for (size_t i = 0; i < npix; ++i)
            nfg += is_fg(i) ? 1 : 0;
    // A few thousand well-spread samples pin the 11 unknowns down.
    auto subsample = [&](size_t target) {
        std::vector<io::Correspondence> s;
        if (!world_pos || nfg == 0)
            return s;
        const size_t stride = std::max<size_t>(1, nfg / target);
        size_t k = 0;
        for (size_t i = 0; i < npix; ++i)
            if (is_fg(i) && (k++ % stride) == 0)
                s.push_back(correspondence(i));
        return s;
    };
    // The error reported is over every foreground pixel.
    auto full_error = [&](const Camera& c, double& mean, double& mx) {
        double sum = 0;
        size_t n = 0;
        mean = mx = -1;
        for (size_t i = 0; i < npix; ++i) {
            if (!is_fg(i))
                continue;
            const io::Correspondence p = correspondence(i);
            double e = io::reprojection_distance(c, p.X, p.u, p.v);
            if (e < 0)
                e = 1e30;  // behind the camera: as wrong as it gets
            sum += e, mx = std::max(mx, e), ++n;
        }
        if (n)
            mean = sum / double(n);
    };

    // ---- camera -----------------------------------------------------------------------------
    Camera cam;
    bool have_cam = false;
    bool normals_assumed_camera = false;
    if (opt.use_camera) {
        cam = opt.camera;
        if (cam.width == 0 && cam.height == 0)
            cam.width = DW, cam.height = DH;
        if (cam.width != DW || cam.height != DH)
            return Status::Error(path + ": the given camera is " + std::to_string(cam.width) + "x" +
                                 std::to_string(cam.height) + " but the display window is " + std::to_string(DW) +
                                 "x" + std::to_string(DH));
        if (Status s = cam.validate(); !s)
            return s.with_context(path + ": given camera");
        if (cam.source.empty())
            cam.source = "given by the caller";
        have_cam = true;
    }
    if (!have_cam) {
        double w2c[16], w2n[16];
        int found_in = -1;
        for (size_t pi = 0; pi < specs.size() && found_in < 0; ++pi) {
            // The normal's part first (its header describes that render), then the others.
            const size_t p = pi == 0 ? size_t(map[Role::Normal].part) : (pi <= size_t(map[Role::Normal].part) ? pi - 1 : pi);
            if (matrix_attribute(specs[p], "worldToCamera", w2c) && matrix_attribute(specs[p], "worldToNDC", w2n))
                found_in = int(p);
        }
        if (found_in >= 0) {
            std::vector<io::Correspondence> samples = subsample(1000);
            Status s = io::camera_from_exr_matrices(cam, w2c, w2n, DW, DH, world_pos ? &samples : nullptr, rep.notes);
            if (!s)
                return s.with_context(path + ": part " + parts[size_t(found_in)].label() +
                                      ": camera from worldToCamera/worldToNDC");
            cam.source = std::string("exr metadata (worldToCamera, worldToNDC") +
                         (parts.size() > 1 ? ", part " + parts[size_t(found_in)].label() : std::string()) + ")";
            have_cam = true;
        } else {
            for (const auto& sp : specs)
                if (matrix_attribute(sp, "worldToCamera", w2c)) {
                    rep.notes.push_back("the header has worldToCamera but no worldToNDC: intrinsics unknown, "
                                        "not used");
                    break;
                }
        }
    }
    if (!have_cam && world_pos) {
        io::FitReport fr;
        std::vector<io::Correspondence> samples = subsample(4000);
        Status s = io::fit_pinhole(cam, samples, DW, DH, fr);
        double mean = -1, mx = -1;
        if (s)
            full_error(cam, mean, mx);
        for (const auto& n : fr.notes)
            rep.notes.push_back("camera fit: " + n);
        if (s && mean >= 0 && mean <= opt.max_fit_error_px) {
            cam.source = "fit: " + fr.model + " from the world position AOV (" + std::to_string(samples.size()) +
                         " of " + std::to_string(nfg) + " foreground pixels; mean " + fmt("%.4g", mean) +
                         " px, max " + fmt("%.4g", mx) + " px)";
            have_cam = true;
        } else if (opt.fallback_hfov > 0) {
            // The intrinsics come from the caller; only the pose is fitted.
            Camera c = Camera::perspective_fov(DW, DH, opt.fallback_hfov, mat4_identity());
            io::FitReport pr;
            Status ps = io::fit_pose(c, samples, pr);
            double pm = -1, pmax = -1;
            if (ps)
                full_error(c, pm, pmax);
            if (!ps || pm < 0 || pm > opt.max_fit_error_px)
                return Status::Error(path + ": no camera: the fitted pose for --fov " + fmt("%g", opt.fallback_hfov) +
                                     (ps ? " reprojects the position AOV with a mean error of " + fmt("%.3g", pm) +
                                               " px (limit " + fmt("%g", opt.max_fit_error_px) + ")"
                                         : ": " + ps.message()) +
                                     "; give --camera-matrix");
            cam = c;
            cam.source = "fallback --fov " + fmt("%g", opt.fallback_hfov) + " deg, pose fitted (mean " +
                         fmt("%.4g", pm) + " px, max " + fmt("%.4g", pmax) + " px)";
            have_cam = true;
        } else {
            std::string why = !s ? s.message()
                                 : "the best pinhole fit reprojects the position AOV with a mean error of " +
                                       fmt("%.3g", mean) + " px, max " + fmt("%.3g", mx) + " px (limit " +
                                       fmt("%g", opt.max_fit_error_px) + " px)";
            return Status::Error(path + ": no camera: the file has no worldToCamera/worldToNDC attributes and " + why +
                                 "; give the camera with --fov DEG or --camera-matrix");
        }
    }
    if (!have_cam && map[Role::Position].found && map[Role::Position].space == Space::Camera &&
        opt.fallback_hfov <= 0) {
        // Camera-space positions: intrinsics by linear least squares, u = cx + fx·x/(−z).
        const auto& P = raw.data[int(Role::Position)];
        double sxx[2][3] = {{0}}, syy[2][3] = {{0}};  // normal equations for (f, c)
        size_t n = 0;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const size_t i = size_t(y) * size_t(W) + size_t(x);
                const float* p = &P[3 * i];
                if (!valid[i] || !(p[2] < 0) || !std::isfinite(p[0]) || !std::isfinite(p[1]))
                    continue;
                const double a = p[0] / -double(p[2]), b = -p[1] / -double(p[2]);
                const double u = ox + x + 0.5, v = oy + y + 0.5;
                sxx[0][0] += a * a, sxx[0][1] += a, sxx[1][1] += 1, sxx[0][2] += a * u, sxx[1][2] += u;
                syy[0][0] += b * b, syy[0][1] += b, syy[1][1] += 1, syy[0][2] += b * v, syy[1][2] += v;
                ++n;
            }
        auto solve2 = [](double m[2][3], double& f, double& c) {
            const double det = m[0][0] * m[1][1] - m[0][1] * m[0][1];
            if (!(std::fabs(det) > 1e-300))
                return false;
            f = (m[0][2] * m[1][1] - m[0][1] * m[1][2]) / det;
            c = (m[0][0] * m[1][2] - m[0][1] * m[0][2]) / det;
            return true;
        };
        cam = Camera{};
        cam.width = DW, cam.height = DH;
        if (n >= 12 && solve2(sxx, cam.fx, cam.cx) && solve2(syy, cam.fy, cam.cy) && cam.validate()) {
            cam.source = "fit: pinhole intrinsics from the camera-space position AOV";
            have_cam = true;
        }
    }
    if (!have_cam && opt.fallback_hfov > 0) {
        cam = Camera::perspective_fov(DW, DH, opt.fallback_hfov, mat4_identity());
        cam.source = "fallback --fov " + fmt("%g", opt.fallback_hfov) + " deg, camera at the world origin";
        have_cam = true;
        if (map[Role::Normal].space == Space::World) {
            normals_assumed_camera = true;
            rep.notes.push_back("no camera transform known: world-space normals are taken as camera space");
        }
    }
    if (!have_cam)
        return Status::Error(path + ": no camera: the file has no worldToCamera/worldToNDC attributes and no "
                                    "world-space position AOV to fit one from; give --fov DEG or --camera-matrix");
    rep.camera_source = cam.source;
    if (world_pos && nfg > 0) {
        full_error(cam, rep.reprojection_error_mean, rep.reprojection_error_max);
        if (rep.reprojection_error_mean > opt.max_fit_error_px || rep.reprojection_error_mean < 0)
            rep.notes.push_back("warning: the position AOV does not reproject through this camera (mean " +
                                fmt("%.3g", rep.reprojection_error_mean) +
                                " px): camera and render may not match");
    }

    // ---- to camera space -------------------------------------------------------------------
    Frame f;
    f.width = W, f.height = H;
    f.origin_x = ox, f.origin_y = oy;
    f.camera = cam;
    f.position.resize(3 * npix);
    f.normal.resize(3 * npix);
    if (map[Role::Position].found) {
        const auto& P = raw.data[int(Role::Position)];
        if (map[Role::Position].space == Space::World) {
            // Camera-relative in double: a set 1e6 units from the origin keeps its precision.
            for (size_t i = 0; i < npix; ++i) {
                const double w[3] = {P[3 * i], P[3 * i + 1], P[3 * i + 2]};
                cam.world_to_camera_point(w, &f.position[3 * i]);
            }
        } else {
            f.position = P;
        }
    } else {
        const auto& Z = raw.data[int(Role::Depth)];
        const bool ray = map[Role::Depth].space == Space::Ray;
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const size_t i = size_t(y) * size_t(W) + size_t(x);
                float* p = &f.position[3 * i];
                if (!valid[i]) {
                    p[0] = p[1] = 0, p[2] = std::nanf("");
                    continue;
                }
                const float px = float(ox + x) + 0.5f, py = float(oy + y) + 0.5f;
                float d = Z[i];
                if (ray && cam.projection == Camera::Projection::Perspective) {
                    float dir[3];
                    cam.ray_direction(px, py, dir);
                    d *= -dir[2];  // ray distance → planar depth
                }
                cam.unproject_planar(px, py, d, p);
            }
    }
    {
        const bool world_n = map[Role::Normal].space == Space::World && !normals_assumed_camera;
        for (size_t i = 0; i < npix; ++i) {
            double n[3] = {Nraw[3 * i], Nraw[3 * i + 1], Nraw[3 * i + 2]};
            if (normal01)
                for (double& v : n)
                    v = v * 2.0 - 1.0;
            if (world_n) {
                cam.world_to_camera_dir(n, &f.normal[3 * i]);
            } else {
                for (int k = 0; k < 3; ++k)
                    f.normal[3 * i + size_t(k)] = float(n[k]);
            }
        }
    }
    if (map[Role::Albedo].found)
        f.albedo = std::move(raw.data[int(Role::Albedo)]);
    if (map[Role::Direct].found) {
        if (map[Role::Direct].space == Space::AlbedoFree) {
            if (f.albedo.empty()) {
                rep.notes.push_back("the direct lighting AOV is albedo-free and there is no albedo AOV: direct "
                                    "radiance not available");
            } else {
                f.direct = std::move(raw.data[int(Role::Direct)]);
                for (size_t i = 0; i < 3 * npix; ++i)
                    f.direct[i] *= f.albedo[i];
                rep.notes.push_back("direct radiance = albedo x albedo-free direct lighting");
            }
        } else {
            f.direct = std::move(raw.data[int(Role::Direct)]);
        }
    }
    f.valid = std::move(valid);
    f.classify_background();
    size_t nvalid = 0;
    for (auto v : f.valid)
        nvalid += v;
    rep.notes.push_back(std::to_string(nvalid) + " of " + std::to_string(npix) + " pixels are foreground");
    if (Status s = f.validate(); !s)
        return s.with_context(path);
    out = std::move(f);
    if (report)
        *report = std::move(rep);
    return Status::OK();
}

}  // namespace

Status read_frame(Frame& frame, const std::string& path, const ReadOptions& options, AovReport* report)
{
    // OIIO and the standard library may throw (bad_alloc on a huge but allowed window,
    // Imath exceptions inside plugins); nothing crosses the public boundary.
    try {
        return read_impl(frame, path, options, report);
    } catch (const std::bad_alloc&) {
        return Status::Error(path + ": out of memory while reading");
    } catch (const std::exception& e) {
        return Status::Error(path + ": " + e.what());
    } catch (...) {
        return Status::Error(path + ": unknown error while reading");
    }
}

}  // namespace ssdo
