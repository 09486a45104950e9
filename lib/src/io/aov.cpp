// SPDX-License-Identifier: Apache-2.0
#include "io/aov.h"

#include <algorithm>
#include <cctype>
#include <unordered_map>

namespace ssdo {
namespace io {

const char* role_name(Role r)
{
    switch (r) {
    case Role::Position: return "position";
    case Role::Normal: return "normal";
    case Role::Depth: return "depth";
    case Role::Albedo: return "albedo";
    case Role::Direct: return "direct";
    case Role::Alpha: return "alpha";
    }
    return "?";
}

bool role_from_name(const std::string& name, Role& r)
{
    for (int i = 0; i < kRoleCount; ++i)
        if (name == role_name(Role(i))) {
            r = Role(i);
            return true;
        }
    return false;
}

const char* space_name(Space s)
{
    switch (s) {
    case Space::World: return "world";
    case Space::Camera: return "camera";
    case Space::Planar: return "planar";
    case Space::Ray: return "ray distance";
    case Space::Radiance: return "radiance (albedo included)";
    case Space::AlbedoFree: return "albedo-free lighting (x albedo)";
    case Space::Value: return "value";
    }
    return "?";
}

namespace {

const std::vector<std::string> kXYZ = {"X", "Y", "Z"};
const std::vector<std::string> kRGB = {"R", "G", "B"};

// The component sets a 3-vector AOV is commonly written with (matching is
// case-insensitive, so P.x / P.X are the same pattern).
std::vector<Pattern> vec3(std::initializer_list<const char*> passes, bool rgb_first = false)
{
    std::vector<Pattern> out;
    for (const char* p : passes) {
        out.push_back({p, rgb_first ? kRGB : kXYZ});
        out.push_back({p, rgb_first ? kXYZ : kRGB});
    }
    return out;
}

std::vector<Preset> build_presets()
{
    std::vector<Preset> v;
    // What ssdo's own scene writer produces and what hand-made pipelines tend to use.
    v.push_back(Preset{
        "generic",
        "generic (P/N/Z)",
        {
            {Role::Position, vec3({"P", "position", "Pworld"}), false, Space::World, false,
             "world-space position"},
            {Role::Normal, vec3({"N", "normal", "Nworld"}), false, Space::World, false, "world-space normal"},
            {Role::Depth,
             {{"", {"Z"}}, {"depth", {"Z"}}, {"Z", {"Z"}}, {"", {"depth"}}, {"depth", {"V"}}},
             false,
             Space::Planar,
             false,
             "planar camera depth"},
            {Role::Albedo, vec3({"albedo", "diffuse_albedo"}, true), false, Space::Value, false, "diffuse albedo"},
            {Role::Direct, vec3({"direct", "diffuse_direct"}, true), false, Space::Radiance, false,
             "direct diffuse radiance, albedo included"},
            {Role::Alpha, {{"", {"A"}}, {"", {"alpha"}}}, false, Space::Value, false, "coverage"},
        },
        {"ssdo:scene"},
    });
    // Blender Cycles multi-layer EXR: "<ViewLayer>.<Pass>.<comp>". Checked on Blender 3.4
    // (tests/data/spheres.exr): Position/Normal world space, Depth planar with 1e10 sky,
    // DiffDir is lighting without albedo (Cycles composites DiffCol × (DiffDir + DiffInd)).
    v.push_back(Preset{
        "cycles",
        "Blender Cycles",
        {
            {Role::Position, {{"Position", kXYZ}, {"Position", kRGB}}, true, Space::World, false,
             "Cycles Position pass (world space)"},
            {Role::Normal, {{"Normal", kXYZ}, {"Normal", kRGB}}, true, Space::World, false,
             "Cycles Normal pass (world space)"},
            {Role::Depth, {{"Depth", {"Z"}}, {"Depth", {"V"}}, {"Z", {"Z"}}}, true, Space::Planar, false,
             "Cycles Depth pass (planar camera depth, sky 1e10)"},
            {Role::Albedo, {{"DiffCol", kRGB}, {"Diffuse Color", kRGB}}, true, Space::Value, false,
             "Cycles Diffuse Color pass"},
            {Role::Direct, {{"DiffDir", kRGB}, {"Diffuse Direct", kRGB}}, true, Space::AlbedoFree, false,
             "Cycles Diffuse Direct pass (albedo-free; direct radiance = DiffCol x DiffDir)"},
            {Role::Alpha, {{"Combined", {"A"}}}, true, Space::Value, false, "alpha of the Combined pass"},
        },
        {"BlenderMultiChannel", "cycles."},
    });
    return v;
}

std::string lower(std::string s)
{
    for (char& c : s)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string channel_name(const std::string& prefix, const std::string& pass, const std::string& comp)
{
    return pass.empty() ? prefix + comp : prefix + pass + "." + comp;
}

struct PartIndex {
    std::unordered_map<std::string, int> exact, folded;
    explicit PartIndex(const PartInfo& p)
    {
        for (int i = 0; i < int(p.channels.size()); ++i) {
            exact.emplace(p.channels[size_t(i)], i);
            folded.emplace(lower(p.channels[size_t(i)]), i);
        }
    }
    int find(const std::string& name) const
    {
        auto it = exact.find(name);
        if (it != exact.end())
            return it->second;
        auto jt = folded.find(lower(name));
        return jt == folded.end() ? -1 : jt->second;
    }
};

// Tries one pattern on one part. With layer prefixes, every prefix under which the whole
// pattern exists is a candidate; the first (in channel order) is used and the others are
// returned so the report can say they were ignored.
bool match_pattern(const PartInfo& part, const PartIndex& idx, const Pattern& pat, bool layer_prefix,
                   std::vector<int>& channels, std::vector<std::string>& others)
{
    auto try_prefix = [&](const std::string& prefix, std::vector<int>& out) {
        out.clear();
        for (const std::string& c : pat.components) {
            int i = idx.find(channel_name(prefix, pat.pass, c));
            if (i < 0)
                return false;
            out.push_back(i);
        }
        return true;
    };
    if (!layer_prefix)
        return try_prefix("", channels);
    const std::string suffix = lower(channel_name("", pat.pass, pat.components.front()));
    bool found = false;
    std::vector<std::string> seen;
    for (const std::string& ch : part.channels) {
        const std::string l = lower(ch);
        if (l.size() < suffix.size() || l.compare(l.size() - suffix.size(), suffix.size(), suffix) != 0)
            continue;
        const size_t plen = l.size() - suffix.size();
        if (plen > 0 && l[plen - 1] != '.')
            continue;  // "MyDepth.Z" is not "Depth.Z" under a layer
        const std::string prefix = ch.substr(0, plen);
        if (std::find(seen.begin(), seen.end(), prefix) != seen.end())
            continue;
        seen.push_back(prefix);
        std::vector<int> tmp;
        if (!try_prefix(prefix, tmp))
            continue;
        if (!found) {
            channels = tmp;
            found = true;
        } else {
            others.push_back(prefix.empty() ? std::string("(no layer)") : prefix.substr(0, prefix.size() - 1));
        }
    }
    return found;
}

void map_with_preset(Mapping& m, const std::vector<PartInfo>& parts, const Preset& preset)
{
    m.preset = &preset;
    std::vector<PartIndex> indices;
    indices.reserve(parts.size());
    for (const PartInfo& p : parts)
        indices.emplace_back(p);
    for (const RoleSpec& spec : preset.roles) {
        RoleMatch& rm = m[spec.role];
        rm = RoleMatch{};
        rm.role = spec.role;
        // Pattern priority over part order: a better-named AOV in a later part wins.
        for (const Pattern& pat : spec.patterns) {
            for (size_t pi = 0; pi < parts.size() && !rm.found; ++pi) {
                if (parts[pi].deep)
                    continue;  // deep parts carry peel samples, not flat AOVs
                std::vector<int> ch;
                std::vector<std::string> others;
                if (!match_pattern(parts[pi], indices[pi], pat, spec.layer_prefix, ch, others))
                    continue;
                rm.found = true;
                rm.part = int(pi);
                rm.channel_index = ch;
                for (int c : ch)
                    rm.channel_names.push_back(parts[pi].channels[size_t(c)]);
                rm.space = spec.space;
                rm.unsigned_normal = spec.unsigned_normal;
                rm.note = spec.note;
                if (!others.empty()) {
                    std::string o;
                    for (const auto& s : others)
                        o += (o.empty() ? "" : ", ") + s;
                    rm.note += "; also present in layer(s) " + o + ", not used";
                }
            }
            if (rm.found)
                break;
        }
    }
}

bool has_signature(const std::vector<PartInfo>& parts, const Preset& preset, std::string& which)
{
    for (const PartInfo& p : parts)
        for (const std::string& a : p.attribute_names)
            for (const std::string& sig : preset.signature_attributes) {
                bool hit = !sig.empty() && sig.back() == '.' ? a.compare(0, sig.size(), sig) == 0 : a == sig;
                if (hit) {
                    which = a;
                    return true;
                }
            }
    return false;
}

bool complete(const Mapping& m)
{
    return m[Role::Normal].found && (m[Role::Position].found || m[Role::Depth].found);
}

std::string found_summary(const Mapping& m)
{
    std::string s;
    for (const RoleMatch& r : m.roles)
        if (r.found) {
            std::string chs;
            for (const auto& c : r.channel_names)
                chs += (chs.empty() ? "" : ",") + c;
            s += (s.empty() ? "" : "; ") + std::string(role_name(r.role)) + " " + chs;
        }
    return s.empty() ? std::string("nothing") : s;
}

// Applies one `--aov role=CH1,CH2,CH3[:qualifier]` override.
Status apply_override(Mapping& m, const std::vector<PartInfo>& parts, const std::string& role_str,
                      const std::string& value)
{
    Role role;
    if (!role_from_name(role_str, role))
        return Status::Error("--aov " + role_str + "=" + value +
                             ": unknown role (expected position, normal, depth, albedo, direct or alpha)");
    std::string list = value;
    std::string qual;
    const size_t colon = value.rfind(':');
    if (colon != std::string::npos) {
        qual = value.substr(colon + 1);
        list = value.substr(0, colon);
    }
    std::vector<std::string> names;
    size_t start = 0;
    while (start <= list.size()) {
        size_t comma = list.find(',', start);
        if (comma == std::string::npos)
            comma = list.size();
        std::string n = list.substr(start, comma - start);
        if (!n.empty())
            names.push_back(n);
        start = comma + 1;
    }
    const size_t want = (role == Role::Depth || role == Role::Alpha) ? 1 : 3;
    if (names.size() != want)
        return Status::Error("--aov " + role_str + "=" + value + ": expected " + std::to_string(want) +
                             " channel name(s), got " + std::to_string(names.size()));
    RoleMatch rm;
    rm.role = role;
    switch (role) {
    case Role::Position:
    case Role::Normal: rm.space = Space::World; break;
    case Role::Depth: rm.space = Space::Planar; break;
    case Role::Direct: rm.space = Space::Radiance; break;
    default: rm.space = Space::Value; break;
    }
    if (!qual.empty()) {
        const bool geo = role == Role::Position || role == Role::Normal;
        if (geo && qual == "world")
            rm.space = Space::World;
        else if (geo && qual == "camera")
            rm.space = Space::Camera;
        else if (role == Role::Depth && qual == "planar")
            rm.space = Space::Planar;
        else if (role == Role::Depth && qual == "ray")
            rm.space = Space::Ray;
        else if (role == Role::Direct && qual == "radiance")
            rm.space = Space::Radiance;
        else if (role == Role::Direct && qual == "lighting")
            rm.space = Space::AlbedoFree;
        else
            return Status::Error("--aov " + role_str + "=" + value + ": unknown qualifier '" + qual + "' for role " +
                                 role_str);
    }
    for (size_t pi = 0; pi < parts.size() && !rm.found; ++pi) {
        if (parts[pi].deep)
            continue;
        PartIndex idx(parts[pi]);
        std::vector<int> ch;
        for (const auto& n : names) {
            int i = idx.find(n);
            if (i < 0)
                break;
            ch.push_back(i);
        }
        if (ch.size() != names.size())
            continue;
        rm.found = true;
        rm.part = int(pi);
        rm.channel_index = ch;
        for (int c : ch)
            rm.channel_names.push_back(parts[pi].channels[size_t(c)]);
    }
    if (!rm.found)
        return Status::Error("--aov " + role_str + "=" + value + ": channels not found in any one part (channels present: " +
                             list_channels(parts) + ")");
    rm.note = "given with --aov";
    m[role] = rm;
    return Status::OK();
}

}  // namespace

const std::vector<Preset>& presets()
{
    static const std::vector<Preset> table = build_presets();
    return table;
}

const Preset* find_preset(const std::string& name)
{
    for (const Preset& p : presets())
        if (p.name == lower(name))
            return &p;
    return nullptr;
}

std::string PartInfo::label() const
{
    return name.empty() ? std::to_string(index) : std::to_string(index) + " (\"" + name + "\")";
}

Status map_aovs(Mapping& dst, const std::vector<PartInfo>& parts, const std::string& preset_name,
                const std::vector<std::pair<std::string, std::string>>& overrides)
{
    dst = Mapping{};
    if (preset_name.empty() || lower(preset_name) == "auto") {
        // Score every preset: a usable mapping (normal + position or depth) dominates, then
        // the number of roles found, then the renderer's header signature.
        int best_score = -1;
        for (const Preset& p : presets()) {
            Mapping m;
            map_with_preset(m, parts, p);
            std::string sig;
            const bool signed_by = has_signature(parts, p, sig);
            int found = 0;
            for (const RoleMatch& r : m.roles)
                found += r.found ? 1 : 0;
            const int score = (complete(m) ? 1000 : 0) + found * 10 + (signed_by ? 5 : 0);
            if (score <= best_score)
                continue;
            best_score = score;
            m.confidence = complete(m) ? (signed_by ? "high" : "medium") : "low";
            m.reason = "auto-detected: " + p.renderer + " channel names matched (" + found_summary(m) + ")";
            if (signed_by)
                m.reason += "; header attribute '" + sig + "' identifies " + p.renderer;
            if (!complete(m))
                m.reason += "; no preset finds both a normal and a position or depth AOV";
            dst = m;
        }
    } else {
        const Preset* p = find_preset(preset_name);
        if (!p) {
            std::string known;
            for (const Preset& q : presets())
                known += (known.empty() ? "" : ", ") + q.name;
            return Status::Error("unknown AOV preset '" + preset_name + "' (known: auto, " + known + ")");
        }
        map_with_preset(dst, parts, *p);
        dst.confidence = "explicit";
        dst.reason = "preset '" + p->name + "' asked for";
    }
    for (const auto& o : overrides) {
        Status s = apply_override(dst, parts, o.first, o.second);
        if (!s)
            return s;
        dst.notes.push_back("role " + o.first + " set explicitly (--aov " + o.first + "=" + o.second + ")");
    }
    return Status::OK();
}

std::string describe_patterns(Role role, const Preset* only)
{
    std::string out;
    std::vector<std::string> seen;
    for (const Preset& p : presets()) {
        if (only && &p != only)
            continue;
        for (const RoleSpec& spec : p.roles) {
            if (spec.role != role)
                continue;
            for (const Pattern& pat : spec.patterns) {
                // "N.X/N.Y/N.Z"; under view layers "<layer>.Normal.X/Y/Z" stays readable.
                std::string s = spec.layer_prefix ? "<layer>." : "";
                s += channel_name("", pat.pass, pat.components[0]);
                for (size_t i = 1; i < pat.components.size(); ++i)
                    s += "/" + (spec.layer_prefix ? pat.components[i] : channel_name("", pat.pass, pat.components[i]));
                if (std::find(seen.begin(), seen.end(), lower(s)) != seen.end())
                    continue;
                seen.push_back(lower(s));
                out += (out.empty() ? "" : ", ") + s;
            }
        }
    }
    return out;
}

std::string list_channels(const std::vector<PartInfo>& parts, std::size_t max_names)
{
    std::string out;
    std::size_t shown = 0, total = 0;
    for (const PartInfo& p : parts) {
        total += p.channels.size();
        if (parts.size() > 1)
            out += std::string(out.empty() ? "" : "; ") + "part " + p.label() + ": ";
        bool first = true;
        for (const auto& c : p.channels) {
            if (shown >= max_names)
                break;
            out += (first ? "" : ", ") + c;
            first = false;
            ++shown;
        }
    }
    if (total > shown)
        out += " ... (" + std::to_string(total - shown) + " more)";
    if (total == 0)
        out += "none";
    return out;
}

}  // namespace io
}  // namespace ssdo
