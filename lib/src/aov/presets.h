// SPDX-License-Identifier: Apache-2.0
#pragma once
// AOV presets and the mapping of a file's channels to ssdo's roles (internal to io).
//
// A preset is a table: for each role, the channel-name patterns a renderer uses, in
// priority order, plus what the values mean (space, encoding). Adding a renderer is adding
// a table entry in aov.cpp; the matching, detection and reporting code is shared.

#include <ssdo/io.h>
#include <ssdo/status.h>

#include <string>
#include <utility>
#include <vector>

namespace ssdo {
namespace io {

enum class Role { Position, Normal, Depth, Albedo, Direct, Alpha };
constexpr int kRoleCount = 6;
const char* role_name(Role r);
bool role_from_name(const std::string& name, Role& r);

/// What a role's values mean.
enum class Space {
    World,        ///< position / normal in world space
    Camera,       ///< position / normal in ssdo camera space (+x right, +y up, −z forward)
    CameraLH,     ///< position / normal in a left-handed camera space (+x right, +y up, +z forward)
    Planar,       ///< depth: distance along the view axis
    Ray,          ///< depth: distance from the camera centre along the view ray
    InvZ,         ///< depth: 1 / planar depth (0 = infinitely far)
    Radiance,     ///< direct: outgoing radiance, albedo included
    AlbedoFree,   ///< direct: lighting without albedo (multiply by the albedo role)
    Value,        ///< albedo, alpha: the value itself
};
const char* space_name(Space s);
/// The --aov keyword of a space ("world", "camera_lh", "planar", "lighting", ...; "" for Value).
const char* space_keyword(Space s);

/// How the values are stored.
enum class Encoding {
    Raw,      ///< as they are (normals: signed −1..1)
    Unit01,   ///< normal stored as c = n·0.5 + 0.5: n = 2c − 1
    Negated,  ///< depth stored as camera-space z of a −z-forward camera: depth = −value
    Ramp,     ///< depth normalised to 0..1 between two distances: depth = d0 + value·(d1 − d0)
};
const char* encoding_keyword(Encoding e);

/// One way a renderer names a role's channels: `<layer.>pass.component` per component.
/// An empty `pass` means bare channels ("Z", "A"). A part named `pass` whose channels are
/// the bare components (a multi-part file with one AOV per part) matches too.
struct Pattern {
    std::string pass;
    std::vector<std::string> components;
};

/// How a preset finds one role. A preset may list several specs for the same role (a
/// renderer's albedo-free and albedo-multiplied lighting passes): the first that matches wins.
struct RoleSpec {
    Role role;
    std::vector<Pattern> patterns;  ///< in priority order
    bool layer_prefix;              ///< channels may sit under any "<layer>." prefix (view layers)
    Space space;
    Encoding encoding = Encoding::Raw;
    std::string note;               ///< said in the report when this role is found
};

struct Preset {
    std::string name;       ///< "generic", "cycles", ...
    std::string renderer;   ///< human name for reports
    std::vector<RoleSpec> roles;
    /// Header attribute names (or prefixes ending in '.' or '/') that identify the renderer.
    std::vector<std::string> signature_attributes;
    /// Substrings of the "Software" / "software" header attribute that identify the renderer.
    std::vector<std::string> software;
    /// The renderer's background ("sky") values, as documented (for reports and docs).
    std::string sky;
    /// Where this renderer's camera comes from (for reports and docs).
    std::string camera;
};

/// All presets, in detection priority order (ties go to the earlier one).
const std::vector<Preset>& presets();
const Preset* find_preset(const std::string& name);

/// The channel names and a few header facts of one part (subimage) of a file.
struct PartInfo {
    int index = 0;
    std::string name;                       ///< part name, "" if none
    std::vector<std::string> channels;
    bool deep = false;
    std::vector<std::string> attribute_names;
    std::vector<std::pair<std::string, std::string>> string_attributes;  ///< name, value
    std::string label() const;              ///< "0" or "1 (\"beauty\")"
};

/// A role found in a file.
struct RoleMatch {
    bool found = false;
    Role role = Role::Position;
    int part = -1;                          ///< index into the parts vector
    std::vector<int> channel_index;         ///< per component, within the part
    std::vector<std::string> channel_names;
    Space space = Space::World;
    Encoding encoding = Encoding::Raw;
    double ramp[2] = {0, 0};                ///< Encoding::Ramp: depth at value 0 and at value 1
    bool ramp_known = false;                ///< the ramp's distances were given (--aov ...:ramp=D0,D1)
    bool space_explicit = false;            ///< space given with --aov: never changed by data checks
    bool encoding_explicit = false;         ///< encoding given with --aov: never changed by data checks
    bool exact_case = false;                ///< the channel names matched the pattern's spelling exactly
    std::string note;
};

struct Mapping {
    const Preset* preset = nullptr;
    std::string confidence;
    std::string reason;
    RoleMatch roles[kRoleCount];
    std::vector<std::string> notes;
    RoleMatch& operator[](Role r) { return roles[int(r)]; }
    const RoleMatch& operator[](Role r) const { return roles[int(r)]; }
};

/// One parsed `--aov ROLE=CHANNELS[:QUALIFIER]...` value (see io.h for the syntax).
struct AovOverride {
    Role role = Role::Position;
    std::vector<std::string> channels;      ///< empty: keep the preset's channels
    bool has_space = false, has_encoding = false;
    Space space = Space::World;
    Encoding encoding = Encoding::Raw;
    double ramp[2] = {0, 0};
};
/// Parses one override; the message quotes it and says what was expected.
Status parse_override(const std::string& role, const std::string& value, AovOverride& out);

/// Maps the channels of `parts` with `preset_name` ("auto" detects) and the explicit
/// `overrides` (ReadOptions::aov_overrides). Fails on an unknown preset or a malformed /
/// unmatched override; a missing role is not an error here (read_frame decides).
Status map_aovs(Mapping& dst, const std::vector<PartInfo>& parts, const std::string& preset_name,
                const std::vector<std::pair<std::string, std::string>>& overrides);

/// "N.X/N.Y/N.Z, normal.X/..." — the patterns tried for a role (for error messages),
/// over one preset or (nullptr) all presets.
std::string describe_patterns(Role role, const Preset* preset);

/// The part's channels, comma-separated, shortened after `max_names`.
std::string list_channels(const std::vector<PartInfo>& parts, std::size_t max_names = 48);

}  // namespace io
}  // namespace ssdo
