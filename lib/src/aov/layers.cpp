// SPDX-License-Identifier: Apache-2.0
// read_depth_layers(): the further depth layers a file carries beyond its first visible
// surface — a second depth (or position) AOV, the samples of a deep part, separately
// peeled parts — as camera-space DepthLayers over the frame's data window (io.h).
//
// The file is opened here on its own (read_frame() has already built the frame); only
// headers, the main depth channel (to settle its convention against the frame) and the
// layer channels are read. The main AOV mapping (aov/presets.h) is redone with the same
// preset and overrides, so a layer is decoded exactly like the main depth: same
// encoding (raw / neg / ramp), same kind (planar / ray / 1/z), same sign rule.

#include <ssdo/io.h>
#include <ssdo/peel.h>

#include "core/guarded.h"
#include "aov/presets.h"
#include "aov/depth_rules.h"
#include "exr/check.h"
#include "exr/oiio_error.h"

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <new>
#include <string>
#include <vector>

namespace ssdo {

namespace {

using io::Encoding;
using io::Role;
using io::Space;

std::string lower(std::string s)
{
    for (char& c : s)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

using exr::oiio_error;

// The suffixes of a lower-case name that start at its beginning or after a '.': the
// name under any "<view layer>." prefix ("viewlayer.zback" → "viewlayer.zback", "zback").
std::vector<std::string> suffixes(const std::string& n)
{
    std::vector<std::string> s{n};
    for (std::size_t i = 0; i < n.size(); ++i)
        if (n[i] == '.' && i + 1 < n.size())
            s.push_back(n.substr(i + 1));
    return s;
}

// "2".."9" after `prefix` (whole rest of the name): the layer number, else 0.
int numbered(const std::string& s, const std::string& prefix)
{
    if (s.size() != prefix.size() + 1 || s.compare(0, prefix.size(), prefix) != 0)
        return 0;
    const char c = s.back();
    return (c >= '2' && c <= '9') ? c - '0' : 0;
}

// A further depth channel's layer number (2 = the second surface along the view ray),
// or 0. Names (case-insensitive, under any "<layer>." prefix): Zback, Z.back, Z_back,
// ZBack.Z, depth.back, depth.Zback, depthback, depth_back, and numbered Z2..Z9,
// depth2..depth9, depth.Z2.., Z2.Z...
int further_depth_number(const std::string& channel)
{
    static const char* const back[] = {"zback",      "z.back",      "z_back",     "zback.z",   "zback.v",
                                       "depth.back", "depth.zback", "depthback",  "depth_back", "depthback.z",
                                       "depth.z.back"};
    for (const std::string& s : suffixes(lower(channel))) {
        for (const char* b : back)
            if (s == b)
                return 2;
        for (const char* p : {"z", "depth", "depth.z"})
            if (int k = numbered(s, p))
                return k;
        if (s.size() == 4 && s[0] == 'z' && s[2] == '.' && s[3] == 'z')  // "z2.z"
            if (int k = numbered(s.substr(0, 2), "z"))
                return k;
    }
    return 0;
}

// A further position layer's number from its layer name (the channel name before the
// last '.'): Pback, P_back, P.back, Position.back, PositionBack, Position_back, and
// numbered P2..P9, Position2.., under any "<layer>." prefix; or 0.
int further_position_number(const std::string& layer)
{
    static const char* const back[] = {"pback", "p_back", "p.back", "position.back", "positionback",
                                       "position_back"};
    for (const std::string& s : suffixes(lower(layer))) {
        for (const char* b : back)
            if (s == b)
                return 2;
        for (const char* p : {"p", "position"})
            if (int k = numbered(s, p))
                return k;
    }
    return 0;
}

// Component index of a position channel's last name part: x/r → 0, y/g → 1, z/b → 2.
int component(const std::string& c)
{
    const std::string l = lower(c);
    if (l == "x" || l == "r")
        return 0;
    if (l == "y" || l == "g")
        return 1;
    if (l == "z" || l == "b")
        return 2;
    return -1;
}

// One layer found in the file, before reading.
struct Candidate {
    enum Kind { FlatDepth, FlatPosition, PartDepth, PartPosition } kind = FlatDepth;
    int number = 2;                       // along the view ray (flat AOVs); part index order otherwise
    int part = 0;
    std::vector<int> channels;            // 1 (depth) or 3 (position x, y, z)
    std::string name;                     // DepthLayer::name
    std::string where;                    // "part 0, channel Zback" for messages
};

struct Context {
    const Frame* frame = nullptr;
    std::string path;
    std::unique_ptr<OIIO::ImageInput> in;
    std::vector<OIIO::ImageSpec> specs;
    std::vector<io::PartInfo> parts;
    io::Mapping map;
    int ref_part = 0;
    std::size_t npix = 0;
    // The main depth convention, as settled.
    Space depth_space = Space::Planar;
    Encoding depth_encoding = Encoding::Raw;
    double ramp[2] = {0, 0};
    bool ramp_known = false;
    bool encoding_explicit = false;
    Space position_space = Space::World;
    bool position_found = false;
    std::vector<std::string> notes;
};

std::string part_label(const Context& c, int part) { return "part " + c.parts[std::size_t(part)].label(); }

// The part's data window must be the reference part's, which must be the frame's.
Status check_window(const Context& c, int part, const std::string& channel)
{
    const OIIO::ImageSpec& sp = c.specs[std::size_t(part)];
    const OIIO::ImageSpec& ref = c.specs[std::size_t(c.ref_part)];
    const Frame& f = *c.frame;
    auto window = [](const OIIO::ImageSpec& s) {
        return std::to_string(s.width) + "x" + std::to_string(s.height) + " at (" + std::to_string(s.x - s.full_x) +
               ", " + std::to_string(s.y - s.full_y) + ")";
    };
    if (sp.width != ref.width || sp.height != ref.height || sp.x - sp.full_x != ref.x - ref.full_x ||
        sp.y - sp.full_y != ref.y - ref.full_y || sp.depth > 1)
        return Status::Error(c.path + ": " + part_label(c, part) + ", channel " + channel +
                             ": depth layer data window " + window(sp) + " differs from the frame's " + window(ref) +
                             " (" + part_label(c, c.ref_part) + ")");
    if (sp.width != f.width || sp.height != f.height || sp.x - sp.full_x != f.origin_x ||
        sp.y - sp.full_y != f.origin_y)
        return Status::Error(c.path + ": " + part_label(c, part) + ", channel " + channel + ": data window " +
                             window(sp) + " does not match the frame's " + std::to_string(f.width) + "x" +
                             std::to_string(f.height) + " at (" + std::to_string(f.origin_x) + ", " +
                             std::to_string(f.origin_y) + "): the layers are not of this frame");
    return Status::OK();
}

// One channel of a flat part over the whole window, as floats; every read checked.
Status read_channel(Context& c, int part, int channel, std::vector<float>& out)
{
    const OIIO::ImageSpec& sp = c.specs[std::size_t(part)];
    out.assign(c.npix, 0.0f);
    const std::string& name = c.parts[std::size_t(part)].channels[std::size_t(channel)];
    if (!c.in->read_image(part, 0, channel, channel + 1, OIIO::TypeFloat, out.data()) || c.in->has_error())
        return Status::Error(c.path + ": " + part_label(c, part) + ", channel " + name +
                             ": reading the depth layer failed: " + oiio_error(c.in.get()));
    (void)sp;
    return Status::OK();
}

// Decodes raw depth values with the main depth's encoding and kind into planar depth
// along −z... (ray distances are converted at unprojection). `what` for notes.
void decode_depth(Context& c, std::vector<float>& z, const std::string& what)
{
    if (c.depth_encoding == Encoding::Negated)
        for (float& v : z)
            v = -v;
    else if (c.depth_encoding == Encoding::Ramp && c.ramp_known)
        for (float& v : z)
            v = float(c.ramp[0] + double(v) * (c.ramp[1] - c.ramp[0]));
    // The sign rule of read_frame(): values negative in front of the camera (≥ 90 % of the
    // finite, non-sky ones) are the camera-space z of a −z-forward camera.
    if (!c.encoding_explicit) {
        std::size_t neg = 0, pos = 0;
        for (float v : z)
            if (io::votes_on_sign(v))
                (v < 0 ? neg : pos)++;
        if (io::mostly_negative(neg, pos)) {
            for (float& v : z)
                v = -v;
            c.notes.push_back(what + ": mostly negative values, read as depth = -value (as read_frame does)");
        }
    }
    if (c.depth_space == Space::InvZ)
        for (float& v : z)
            v = io::from_inverse_depth(v);
}

// A layer from decoded depth values (planar or ray distance, see depth_space).
DepthLayer layer_from_depth(const Context& c, const std::vector<float>& z, const std::string& name)
{
    const Frame& f = *c.frame;
    const bool ray = c.depth_space == Space::Ray && f.camera.projection == Camera::Projection::Perspective;
    DepthLayer L;
    L.name = name;
    L.position.assign(3 * c.npix, 0.0f);
    L.valid.assign(c.npix, 0);
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            const std::size_t i = std::size_t(y) * std::size_t(f.width) + std::size_t(x);
            float d = z[i];
            if (!io::is_surface_depth(d))
                continue;
            io::unproject_depth(f.camera, float(f.origin_x + x) + 0.5f, float(f.origin_y + y) + 0.5f, d, ray,
                                &L.position[3 * i]);
            L.valid[i] = 1;
        }
    return L;
}

// A layer from position values in the main position AOV's space.
DepthLayer layer_from_position(const Context& c, const std::vector<float> (&p)[3], const std::string& name)
{
    const Frame& f = *c.frame;
    DepthLayer L;
    L.name = name;
    L.position.assign(3 * c.npix, 0.0f);
    L.valid.assign(c.npix, 0);
    for (std::size_t i = 0; i < c.npix; ++i) {
        const float v[3] = {p[0][i], p[1][i], p[2][i]};
        if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
            continue;
        if (v[0] == 0 && v[1] == 0 && v[2] == 0)  // renderers write P = 0 for the background
            continue;
        float* q = &L.position[3 * i];
        if (c.position_space == Space::World) {
            const double w[3] = {v[0], v[1], v[2]};
            f.camera.world_to_camera_point(w, q);
        } else {
            q[0] = v[0], q[1] = v[1], q[2] = c.position_space == Space::CameraLH ? -v[2] : v[2];
        }
        L.valid[i] = 1;
    }
    return L;
}

std::size_t count_valid(const DepthLayer& L)
{
    std::size_t n = 0;
    for (auto v : L.valid)
        n += v;
    return n;
}

// Settles the main depth's convention: the mapping's, checked against the frame's
// positions when the file has a main depth channel (as read_frame's depth check does).
Status settle_convention(Context& c)
{
    const io::RoleMatch& pm = c.map[Role::Position];
    c.position_found = pm.found;
    c.position_space = pm.space;
    const io::RoleMatch& dm = c.map[Role::Depth];
    if (!dm.found) {
        c.notes.push_back("no main depth AOV: further depths are read as planar depth");
        return Status::OK();
    }
    c.depth_space = dm.space;
    c.depth_encoding = dm.encoding;
    c.ramp[0] = dm.ramp[0], c.ramp[1] = dm.ramp[1];
    c.ramp_known = dm.ramp_known;
    c.encoding_explicit = dm.encoding_explicit;
    if (dm.encoding == Encoding::Ramp && !dm.ramp_known)
        return Status::OK();  // refused per layer (the message says how to give the range)
    if (Status s = check_window(c, dm.part, dm.channel_names[0]); !s)
        return s;
    std::vector<float> z;
    if (Status s = read_channel(c, dm.part, dm.channel_index[0], z); !s)
        return s;
    decode_depth(c, z, "main depth " + dm.channel_names[0]);
    c.notes.erase(std::remove_if(c.notes.begin(), c.notes.end(),
                                 [](const std::string& n) { return n.rfind("main depth", 0) == 0; }),
                  c.notes.end());
    if (dm.space_explicit || dm.space == Space::InvZ)
        return Status::OK();
    const Frame& f = *c.frame;
    const bool ortho = f.camera.projection == Camera::Projection::Orthographic;
    // read_frame's depth check (aov/depth_rules.h), here to follow a main depth whose kind
    // the check found other than the preset's.
    io::DepthFit fit;
    for (std::size_t i = 0; i < c.npix; ++i)
        if (f.valid[i] && io::is_surface_depth(z[i]))
            fit.add(z[i], &f.position[3 * i], ortho);
    if (fit.decisive() && !ortho) {
        const bool planar_fits = fit.planar_fits(), ray_fits = fit.ray_fits();
        if (dm.space == Space::Planar && !planar_fits && ray_fits)
            c.depth_space = Space::Ray;
        else if (dm.space == Space::Ray && !ray_fits && planar_fits)
            c.depth_space = Space::Planar;
        if (c.depth_space != dm.space)
            c.notes.push_back("main depth " + dm.channel_names[0] + " holds " +
                              (c.depth_space == Space::Ray ? "ray distance" : "planar depth") +
                              " (checked against the frame's positions): further depths are read the same way");
    }
    return Status::OK();
}

// Flat further depth / position channels of every flat part (kind a), and parts that hold
// no main AOV but a depth of their own (kind c).
void find_flat(Context& c, std::vector<Candidate>& out)
{
    std::vector<bool> used(c.parts.size(), false);
    for (const io::RoleMatch& r : c.map.roles)
        if (r.found)
            used[std::size_t(r.part)] = true;
    const std::string ref_view = c.specs[std::size_t(c.ref_part)].get_string_attribute("view");
    for (std::size_t pi = 0; pi < c.parts.size(); ++pi) {
        const io::PartInfo& part = c.parts[pi];
        if (part.deep)
            continue;
        const std::string view = c.specs[pi].get_string_attribute("view");
        if (view != ref_view) {
            c.notes.push_back(part_label(c, int(pi)) + " is view \"" + view + "\", not the frame's \"" + ref_view +
                              "\": not a depth layer of this frame");
            continue;
        }
        bool found_here = false;
        // Positions: layer name → component channels.
        struct Group {
            std::string layer;
            int number = 0;
            int ch[3] = {-1, -1, -1};
        };
        std::vector<Group> groups;
        for (std::size_t ci = 0; ci < part.channels.size(); ++ci) {
            std::string full = part.channels[ci];
            const std::size_t dot = full.rfind('.');
            if (dot == std::string::npos)
                continue;
            const std::string layer = full.substr(0, dot);
            const int comp = component(full.substr(dot + 1));
            if (comp < 0)
                continue;
            int k = further_position_number(layer);
            if (!k && !part.name.empty())
                k = further_position_number(part.name + "." + layer);
            if (!k)
                continue;
            auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& x) { return x.layer == layer; });
            if (g == groups.end()) {
                groups.push_back({layer, k, {-1, -1, -1}});
                g = groups.end() - 1;
            }
            g->ch[comp] = int(ci);
        }
        std::vector<int> pos_numbers;
        for (const Group& g : groups) {
            if (g.ch[0] < 0 || g.ch[1] < 0 || g.ch[2] < 0)
                continue;
            if (!c.position_found) {
                c.notes.push_back(g.layer + " (" + part_label(c, int(pi)) +
                                  ") not used: without a main position AOV its space is unknown");
                continue;
            }
            Candidate cand;
            cand.kind = Candidate::FlatPosition;
            cand.number = g.number;
            cand.part = int(pi);
            cand.channels = {g.ch[0], g.ch[1], g.ch[2]};
            cand.name = g.layer;
            cand.where = part_label(c, int(pi)) + ", channels " + part.channels[std::size_t(g.ch[0])] + ", " +
                         part.channels[std::size_t(g.ch[1])] + ", " + part.channels[std::size_t(g.ch[2])];
            out.push_back(cand);
            pos_numbers.push_back(g.number);
            found_here = true;
        }
        for (std::size_t ci = 0; ci < part.channels.size(); ++ci) {
            const std::string& ch = part.channels[ci];
            int k = further_depth_number(ch);
            if (!k && !part.name.empty())
                k = further_depth_number(part.name + "." + ch);
            if (!k)
                continue;
            found_here = true;
            if (std::find(pos_numbers.begin(), pos_numbers.end(), k) != pos_numbers.end()) {
                c.notes.push_back(ch + " (" + part_label(c, int(pi)) + ") not used: the position layer of the "
                                  "same surface is (exact where the depth is one float)");
                continue;
            }
            Candidate cand;
            cand.kind = Candidate::FlatDepth;
            cand.number = k;
            cand.part = int(pi);
            cand.channels = {int(ci)};
            cand.name = part.name.empty() || used[pi] ? ch : part.name + "." + ch;
            cand.where = part_label(c, int(pi)) + ", channel " + ch;
            out.push_back(cand);
        }
        if (used[pi] || found_here)
            continue;
        // A separately peeled part: its own depth (the main depth's channel name, or a
        // plain Z / depth / Depth.Z), and its own positions when it has the main ones'.
        Candidate cand;
        cand.part = int(pi);
        cand.number = 100 + int(pi);
        const io::RoleMatch& pm = c.map[Role::Position];
        if (pm.found) {
            int ch[3] = {-1, -1, -1};
            for (int k = 0; k < 3; ++k)
                for (std::size_t ci = 0; ci < part.channels.size(); ++ci)
                    if (part.channels[ci] == pm.channel_names[std::size_t(k)])
                        ch[k] = int(ci);
            if (ch[0] >= 0 && ch[1] >= 0 && ch[2] >= 0) {
                cand.kind = Candidate::PartPosition;
                cand.channels = {ch[0], ch[1], ch[2]};
                cand.where = part_label(c, int(pi)) + ", channels " + pm.channel_names[0] + ", " +
                             pm.channel_names[1] + ", " + pm.channel_names[2];
            }
        }
        if (cand.channels.empty()) {
            const io::RoleMatch& dm = c.map[Role::Depth];
            int best = -1;
            for (std::size_t ci = 0; ci < part.channels.size() && best < 0; ++ci)
                if (dm.found && part.channels[ci] == dm.channel_names[0])
                    best = int(ci);
            // "Z" alone (not N.Z or P.Z: components), or a depth under any layer prefix.
            for (std::size_t ci = 0; ci < part.channels.size() && best < 0; ++ci) {
                const std::string l = lower(part.channels[ci]);
                if (l == "z")
                    best = int(ci);
                for (const std::string& s : suffixes(l))
                    if (s == "depth" || s == "depth.z" || s == "depth.v")
                        best = int(ci);
            }
            if (best < 0)
                continue;
            cand.kind = Candidate::PartDepth;
            cand.channels = {best};
            cand.where = part_label(c, int(pi)) + ", channel " + part.channels[std::size_t(best)];
        }
        cand.name = part.name.empty() ? "part " + std::to_string(pi) : part.name;
        out.push_back(cand);
    }
}

// The samples of every deep part, sorted by depth: sample k > 0 (behind the first visible
// surface) becomes layer k, up to `cap` layers.
Status read_deep(Context& c, int part, int cap, std::vector<DepthLayer>& out)
{
    const OIIO::ImageSpec& sp = c.specs[std::size_t(part)];
    const io::PartInfo& info = c.parts[std::size_t(part)];
    int zc = sp.z_channel, ac = sp.alpha_channel;
    for (int ci = 0; ci < sp.nchannels && zc < 0; ++ci) {
        const std::string l = lower(info.channels[std::size_t(ci)]);
        if (l == "z" || l == "depth" || l == "depth.z")
            zc = ci;
    }
    if (zc < 0) {
        c.notes.push_back(part_label(c, part) + " is deep but has no Z channel: not read");
        return Status::OK();
    }
    const std::string zname = info.channels[std::size_t(zc)];
    if (Status s = check_window(c, part, zname); !s)
        return s;
    if (c.depth_encoding == Encoding::Ramp && !c.ramp_known)
        return Status::Error(c.path + ": " + part_label(c, part) + ", channel " + zname +
                             ": the main depth is a 0..1 ramp of unknown range (give it with --aov depth=...:ramp=D0,D1)");
    const int cb = ac >= 0 ? std::min(zc, ac) : zc, ce = (ac >= 0 ? std::max(zc, ac) : zc) + 1;
    const int W = sp.width, H = sp.height;
    // Depths per layer, in the file's convention (decoded below like any depth channel).
    std::vector<std::vector<float>> z(std::size_t(cap), std::vector<float>(c.npix, INFINITY));
    std::size_t nonfinite = 0, beyond = 0;
    int most = 0;  // the most further samples of any pixel: the layers there are
    const int rows = sp.tile_height > 0 ? sp.tile_height * std::max(1, 16 / sp.tile_height) : 16;
    std::vector<std::pair<float, float>> samples;
    for (int r0 = 0; r0 < H; r0 += rows) {
        const int r1 = std::min(H, r0 + rows);
        OIIO::DeepData dd;
        bool ok;
        if (sp.tile_width > 0)
            ok = c.in->read_native_deep_tiles(part, 0, sp.x, sp.x + W, sp.y + r0, sp.y + r1, sp.z, sp.z + 1, cb, ce,
                                              dd);
        else
            ok = c.in->read_native_deep_scanlines(part, 0, sp.y + r0, sp.y + r1, sp.z, cb, ce, dd);
        if (!ok || c.in->has_error())
            return Status::Error(c.path + ": " + part_label(c, part) + ", channel " + zname + ": reading deep rows " +
                                 std::to_string(r0) + ".." + std::to_string(r1 - 1) +
                                 " failed: " + oiio_error(c.in.get()));
        if (dd.pixels() != std::int64_t(W) * (r1 - r0))
            return Status::Error(c.path + ": " + part_label(c, part) + ": deep rows " + std::to_string(r0) + ".." +
                                 std::to_string(r1 - 1) + " hold " + std::to_string(dd.pixels()) +
                                 " pixels, expected " + std::to_string(std::int64_t(W) * (r1 - r0)));
        for (std::int64_t p = 0; p < dd.pixels(); ++p) {
            const std::size_t i = std::size_t(r0) * std::size_t(W) + std::size_t(p);
            samples.clear();
            for (int s = 0; s < dd.samples(p); ++s) {
                const float zv = dd.deep_value(p, zc - cb, s);
                const float av = ac >= 0 ? dd.deep_value(p, ac - cb, s) : 1.0f;
                if (!std::isfinite(zv)) {
                    ++nonfinite;
                    continue;
                }
                if (ac >= 0 && !(av > 0))
                    continue;  // a sample that covers nothing
                samples.push_back({zv, av});
            }
            std::sort(samples.begin(), samples.end(),
                      [](const std::pair<float, float>& a, const std::pair<float, float>& b) {
                          return std::fabs(a.first) < std::fabs(b.first);
                      });
            // Samples of one surface split in two (the same depth to 1e-4) count once.
            int k = 0;
            float last = 0;
            for (std::size_t s = 0; s < samples.size(); ++s) {
                const float zv = samples[s].first;
                if (s > 0 && std::fabs(zv - last) <= 1e-4f * std::fabs(last))
                    continue;
                last = zv;
                if (k > 0) {
                    if (k - 1 < cap)
                        z[std::size_t(k - 1)][i] = zv;
                    else
                        ++beyond;
                }
                ++k;
            }
            most = std::max(most, std::min(cap, k - 1));
        }
    }
    if (nonfinite)
        c.notes.push_back(part_label(c, part) + ": " + std::to_string(nonfinite) +
                          " deep samples with a non-finite " + zname + " skipped");
    if (beyond)
        c.notes.push_back(part_label(c, part) + ": " + std::to_string(beyond) + " deep samples beyond the " +
                          std::to_string(cap + 1) + "th surface of their pixel dropped (at most " +
                          std::to_string(kMaxFileDepthLayers) + " further layers are read)");
    for (int k = 0; k < most; ++k) {
        const std::string name = (info.name.empty() ? "part " + std::to_string(part) : info.name) + " sample " +
                                 std::to_string(k + 1);
        decode_depth(c, z[std::size_t(k)], name);
        out.push_back(layer_from_depth(c, z[std::size_t(k)], name));
        std::vector<float>().swap(z[std::size_t(k)]);
    }
    return Status::OK();
}

Status read_layers_impl(std::vector<DepthLayer>& dst, const Frame& frame, const std::string& path,
                        const ReadOptions& opt, std::string& rep)
{
    if (Status s = frame.validate(); !s)
        return s.with_context(path + ": depth layers: the frame");
    Context c;
    c.frame = &frame;
    c.path = path;
    // read_frame() checked its own file; `path` may be another (a separate deep file).
    if (Status s = io::check_exr_headers(path, opt); !s)
        return s;
    c.in = OIIO::ImageInput::open(path);
    if (!c.in)
        return Status::Error(path + ": cannot open: " + oiio_error(nullptr));
    for (int s = 0; s < 100000; ++s) {
        if (!c.in->seek_subimage(s, 0))
            break;
        const OIIO::ImageSpec& spec = c.in->spec();
        io::PartInfo part;
        part.index = s;
        part.name = spec.get_string_attribute("oiio:subimagename", spec.get_string_attribute("name"));
        if (spec.nchannels > opt.max_channels || spec.nchannels < 0)
            return Status::Error(path + ": part " + part.label() + " declares " + std::to_string(spec.nchannels) +
                                 " channels, more than the limit of " + std::to_string(opt.max_channels));
        if (std::int64_t(spec.width) * std::int64_t(spec.height) > opt.max_pixels)
            return Status::Error(path + ": part " + part.label() + ": data window " + std::to_string(spec.width) +
                                 "x" + std::to_string(spec.height) + " exceeds the limit of " +
                                 std::to_string(opt.max_pixels) + " pixels");
        part.channels.assign(spec.channelnames.begin(), spec.channelnames.end());
        part.channels.resize(std::size_t(spec.nchannels));
        part.deep = spec.deep;
        c.specs.push_back(spec);
        c.parts.push_back(std::move(part));
    }
    c.in->geterror();  // the failed seek past the last part is not an error
    if (c.parts.empty())
        return Status::Error(path + ": no readable image in the file");
    if (Status s = io::map_aovs(c.map, c.parts, opt.preset, opt.aov_overrides); !s)
        return s.with_context(path);
    c.ref_part = c.map[Role::Normal].found ? c.map[Role::Normal].part : 0;
    c.npix = frame.pixels();
    c.position_found = c.map[Role::Position].found;
    c.position_space = c.map[Role::Position].space;

    // Flat layers first (by their number along the view ray), then deep samples, then
    // separately peeled parts (in part order). Nothing is read when there is nothing to
    // read (the usual file, under --peel auto): a channel read decodes whole EXR blocks.
    std::vector<Candidate> cands;
    find_flat(c, cands);
    bool needs_depth = false;
    for (const io::PartInfo& part : c.parts)
        needs_depth = needs_depth || part.deep;
    for (const Candidate& cand : cands)
        needs_depth = needs_depth || cand.kind == Candidate::FlatDepth || cand.kind == Candidate::PartDepth;
    if (needs_depth)
        if (Status s = settle_convention(c); !s)
            return s;
    std::stable_sort(cands.begin(), cands.end(),
                     [](const Candidate& a, const Candidate& b) { return a.number < b.number; });
    std::vector<DepthLayer> layers;
    std::vector<std::string> lines;
    const char* kind = c.depth_space == Space::Ray ? "ray distance" : c.depth_space == Space::InvZ ? "1/z" : "planar depth";
    for (const Candidate& cand : cands) {
        const io::PartInfo& part = c.parts[std::size_t(cand.part)];
        for (int ch : cand.channels)
            if (Status s = check_window(c, cand.part, part.channels[std::size_t(ch)]); !s)
                return s;
        DepthLayer L;
        std::string how;
        if (cand.kind == Candidate::FlatDepth || cand.kind == Candidate::PartDepth) {
            if (c.depth_encoding == Encoding::Ramp && !c.ramp_known)
                return Status::Error(path + ": " + cand.where +
                                     ": the main depth is a 0..1 ramp of unknown range (give it with --aov "
                                     "depth=...:ramp=D0,D1)");
            std::vector<float> z;
            if (Status s = read_channel(c, cand.part, cand.channels[0], z); !s)
                return s;
            decode_depth(c, z, cand.name);
            L = layer_from_depth(c, z, cand.name);
            how = kind;
        } else {
            std::vector<float> p[3];
            for (int k = 0; k < 3; ++k)
                if (Status s = read_channel(c, cand.part, cand.channels[std::size_t(k)], p[k]); !s)
                    return s;
            L = layer_from_position(c, p, cand.name);
            how = std::string(io::space_name(c.position_space)) + " position";
        }
        lines.push_back("'" + L.name + "' from " + cand.where + " (" + how + ")");
        layers.push_back(std::move(L));
    }
    // Deep parts: between the flat AOVs of the same render and the separate parts.
    std::size_t insert_at = 0;
    while (insert_at < cands.size() && cands[insert_at].number < 100)
        ++insert_at;
    std::vector<DepthLayer> deep;
    std::vector<std::string> deep_lines;
    for (std::size_t pi = 0; pi < c.parts.size(); ++pi) {
        if (!c.parts[pi].deep)
            continue;
        const std::size_t before = deep.size();
        if (Status s = read_deep(c, int(pi), kMaxFileDepthLayers, deep); !s)
            return s;
        for (std::size_t k = before; k < deep.size(); ++k)
            deep_lines.push_back("'" + deep[k].name + "' from deep " + part_label(c, int(pi)) + " (" + kind + ")");
    }
    layers.insert(layers.begin() + std::ptrdiff_t(insert_at), std::make_move_iterator(deep.begin()),
                  std::make_move_iterator(deep.end()));
    lines.insert(lines.begin() + std::ptrdiff_t(insert_at), deep_lines.begin(), deep_lines.end());

    // A layer pixel at the frame's own point (the same depth to 1e-4) is the first visible
    // surface again — a beauty part's copy of Z, a deep sample the first one was split
    // from —, which the frame already holds: empty. Empty layers are dropped; at most
    // kMaxFileDepthLayers are kept, in the order above.
    std::vector<DepthLayer> kept;
    for (std::size_t k = 0; k < layers.size(); ++k) {
        std::size_t same = 0;
        DepthLayer& L = layers[k];
        for (std::size_t i = 0; i < c.npix; ++i)
            if (L.valid[i] && frame.valid[i] &&
                std::fabs(L.position[3 * i + 2] - frame.position[3 * i + 2]) <=
                    1e-4f * std::fabs(frame.position[3 * i + 2])) {
                L.valid[i] = 0;
                ++same;
            }
        const std::size_t n = count_valid(L);
        if (n == 0) {
            rep += "  dropped " + lines[k] + ": no pixel holds a surface (every value sky, 0, NaN or inf" +
                   (same ? ", or the first layer's own surface on " + std::to_string(same) + " pixels" : "") + ")\n";
            continue;
        }
        if (same)
            lines[k] += ", " + std::to_string(same) + " pixels at the first layer's own surface left empty";
        if (int(kept.size()) >= kMaxFileDepthLayers) {
            rep += "  dropped " + lines[k] + ": more than " + std::to_string(kMaxFileDepthLayers) + " layers\n";
            continue;
        }
        rep += "  layer " + std::to_string(kept.size() + 2) + ": " + lines[k] + ", " + std::to_string(n) + " of " +
               std::to_string(c.npix) + " pixels\n";
        kept.push_back(std::move(layers[k]));
    }
    for (const std::string& n : c.notes)
        rep += "  note: " + n + "\n";
    rep = path + ": " + std::to_string(kept.size()) + " further depth layer" + (kept.size() == 1 ? "" : "s") +
          (rep.empty() ? "\n" : ":\n" + rep);
    dst = std::move(kept);
    return Status::OK();
}

}  // namespace

Status read_depth_layers(std::vector<DepthLayer>& dst, const Frame& frame, const std::string& path,
                         const ReadOptions& options, std::string* report)
{
    std::string rep;
    Status s = detail::guarded(path, "reading depth layers",
                               [&] { return read_layers_impl(dst, frame, path, options, rep); });
    if (report)
        *report = std::move(rep);
    return s;
}

}  // namespace ssdo
