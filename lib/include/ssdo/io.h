// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file io.h
/// Reading renderer AOVs from (multi-layer / multi-part) OpenEXR files and writing
/// results. Conventions of compute.h apply. Reading checks sizes and channel counts
/// against limits before anything large is allocated and reads only the channels the
/// mapping needs. Writing goes to a temporary file in the target directory, renamed
/// over the target only when complete; an input is never overwritten.

#include <ssdo/aov_image.h>
#include <ssdo/frame.h>
#include <ssdo/status.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace ssdo {

class ColorPipeline;

/// How the AOVs of a file were found (what `ssdo inspect` prints).
struct AovReport {
    std::string preset;                   ///< preset name used ("generic", ...)
    struct Role {
        std::string role;                 ///< position, depth, normal, albedo, direct, alpha
        std::string part;                 ///< subimage name or index
        std::vector<std::string> channels;
        std::string space;                ///< world, camera, planar, ...
        std::string encoding;             ///< raw, unit01 (n = 2c − 1), neg, ramp D0..D1
        std::string note;                 ///< why this choice
    };
    std::string confidence;               ///< how sure the preset choice is: "high", "medium", "low", "explicit"
    std::string preset_reason;            ///< why this preset (detection evidence, or "asked for")
    std::vector<Role> roles;
    std::string camera_source;            ///< where the camera came from
    /// Reprojection error of the world-space position AOV through the camera, in pixels,
    /// over the foreground pixels (mean and max); < 0 when not measured (no world positions).
    /// The mean and max are over the inliers: the pixels within `reprojection_threshold_px`
    /// (the fitted camera's inlier threshold, or 1 px), their share of the foreground in
    /// `reprojection_inlier_fraction` (< 0: not measured), the others counted as outliers.
    double reprojection_error_mean = -1.0;
    double reprojection_error_max = -1.0;
    double reprojection_inlier_fraction = -1.0;
    double reprojection_threshold_px = -1.0;
    std::size_t reprojection_outliers = 0;
    /// Foreground pixels whose position disagrees with the camera (Frame::untrusted).
    std::size_t untrusted_pixels = 0;
    /// The background convention: what the preset's renderer writes there, and which
    /// markers (depth values, zero normals, alpha 0) were seen in this file.
    std::string sky;
    /// "WxH at (x, y) in a DWxDH display window".
    std::string data_window;
    /// Effects the mapped AOVs support ("ao, direct, indirect, beauty").
    std::string effects;
    /// Roles that were found but not read because the caller did not want them
    /// (ReadOptions::roles_wanted): their channels were never decoded. `note` says why.
    std::vector<Role> not_read;
    /// The channels read, one entry per part: "PART: CH, CH, ..." (a gap of one or two
    /// unused channels inside a run is read through and listed too; wider gaps between runs
    /// of one part may pass through a scratch strip in the same read, since OpenEXR decodes
    /// every channel of a chunk anyway, and are not listed).
    std::vector<std::string> channels_read;
    std::vector<std::string> notes;       ///< anything else worth saying
    /// Multi-line human-readable report.
    std::string to_string() const;
};

/// Optional inputs of read_frame() (ReadOptions::roles_wanted): the AOV roles only some
/// effects need. Position or depth, normal and alpha are always read.
enum ReadRole : unsigned {
    kReadAlbedo = 1u << 0,  ///< diffuse albedo: SSDO_beauty, the multibounce fit
    kReadDirect = 1u << 1,  ///< direct light: the bounce's senders (SSDO_indirect), --beauty-direct
    kReadAll = kReadAlbedo | kReadDirect,
};

/// Options for read_frame().
struct ReadOptions {
    /// Which optional roles to read (bits of ReadRole; plan_read_roles() in plan.h derives
    /// them from the settings). A role left out is mapped (and named in the report's
    /// `not_read`) but never read: its channels are not decoded and its part's windows are
    /// not checked, so a corrupt or missing part that holds only such roles does not fail
    /// the read, and the Frame's buffer stays empty. A direct-light AOV stored albedo-free
    /// (`lighting`) becomes radiance only through the albedo: wanting it reads the albedo too.
    unsigned roles_wanted = kReadAll;
    /// Renderer preset, or "auto" to detect from channel names.
    std::string preset = "auto";
    /// Largest accepted data window, in pixels (guards against headers that lie).
    std::int64_t max_pixels = std::int64_t(1) << 28;
    /// Largest accepted channel count per part.
    int max_channels = 1024;
    /// Horizontal field of view in degrees of a pinhole camera given by the caller
    /// (`--fov`; 0 = none). Alone it is a fallback: used when the file has no
    /// worldToCamera/worldToNDC and no fit from a world-space position AOV succeeds (the
    /// pose is then fitted to the positions, taken from a worldToCamera attribute, or the
    /// identity). With `use_camera_pose` it is the camera, overriding the file.
    double fallback_hfov = 0.0;
    /// Width of the image in world units of an orthographic camera given by the caller
    /// (`--ortho-width`; 0 = none); used like `fallback_hfov` (at most one of the two).
    double fallback_ortho_width = 0.0;
    /// A world → camera transform given by the caller (`--camera-matrix`): row-major, acting
    /// on column vectors, camera space +x right, +y up, looking down −z (camera.h). Needs
    /// `fallback_hfov` or `fallback_ortho_width` for the intrinsics; together they replace
    /// the file's metadata and any fit.
    bool use_camera_pose = false;
    Mat4d camera_pose = mat4_identity();
    /// Explicit AOV mapping, overriding the preset for that role (`--aov ROLE=VALUE`):
    /// {role, "CHANNELS[:QUALIFIER]..."} with role one of position, normal, depth, albedo,
    /// direct, alpha. CHANNELS is the full channel names as listed by `iinfo`, comma
    /// separated (3 for position/normal/albedo/direct, 1 for depth/alpha), or one layer
    /// name whose components are looked up (`N` → N.X,N.Y,N.Z or N.R,N.G,N.B; `VRayZDepth`
    /// → VRayZDepth.Z, .R, .Y or .V), or empty to keep the preset's channels and only
    /// restate their meaning. QUALIFIERs, in any order, at most one space and one encoding:
    /// - position, normal: `world` (default) | `camera` (ssdo camera space: +x right, +y up,
    ///   −z forward, as Blender, Maya, Houdini/USD and V-Ray) | `camera_lh` (+z forward, as
    ///   RenderMan and OpenEXR's worldToCamera); normal encoding `signed` (default) |
    ///   `unit01` (stored as c = n/2 + 1/2, read as n = 2c − 1).
    /// - depth: `planar` (default, distance along the view axis) | `ray` (distance from the
    ///   camera centre) | `invz` (1 / planar depth); encoding `raw` (default) | `neg`
    ///   (camera-space z of a −z-forward camera: depth = −value) | `ramp=D0,D1` (a 0..1
    ///   ramp: depth = D0 + value·(D1 − D0); V-Ray's VRayZDepth with D0 = Depth black,
    ///   D1 = Depth white — swap them for "Depth invert").
    /// - direct: `radiance` (default, albedo included) | `lighting` (albedo-free, × albedo).
    /// Example: {"normal", "N.X,N.Y,N.Z:camera:unit01"}, {"depth", "VRayZDepth:ramp=0,1000"}.
    /// A space or encoding given here is never changed by the reader's data checks.
    std::vector<std::pair<std::string, std::string>> aov_overrides;
    /// A camera given by the caller (library use): when `use_camera` it replaces the
    /// file's metadata, any fit and the fields above.
    bool use_camera = false;
    Camera camera;
    /// Largest accepted mean reprojection error of a camera fitted from world positions,
    /// in pixels, over its inliers; a worse fit is refused, and so is one whose inliers are
    /// fewer than half the foreground pixels (docs/camera_fit.md).
    double max_fit_error_px = 0.5;
};

/// Checks the syntax of one `--aov ROLE=VALUE` override (ReadOptions::aov_overrides)
/// without a file: role, channel count, qualifiers. Whether the channels exist is only
/// known when a file is read.
Status check_aov_override(const std::string& role, const std::string& value);

/// Reads and maps the AOVs of `path` into `dst` (camera space).
/// The camera comes from, in order: `options.camera` when `use_camera`; `camera_pose` with
/// `fallback_hfov` / `fallback_ortho_width` when `use_camera_pose`; the EXR
/// `worldToCamera` + `worldToNDC` attributes; a pinhole or orthographic camera fitted to a
/// world-space position AOV (refused above `max_fit_error_px`); intrinsics fitted to a
/// camera-space position AOV; `fallback_hfov` / `fallback_ortho_width`. World-space
/// normals need the camera's pose: without one the read fails rather than guess.
/// Data checks say in the report what they found and may correct a preset's assumption
/// (normal encoding 0..1 vs signed, depth sign, normal space) — never an explicit --aov.
/// A depth that looks like a normalised 0..1 ramp is refused as depth unless its range is
/// given (`ramp=D0,D1`) or it is declared `raw`. `dst` is only assigned on success;
/// `report` (optional) is filled as far as reading got, on failure too (what
/// `ssdo inspect` prints). `nthreads` runs the read's own pixel passes (the Frame is the
/// same on any count); OpenEXR's decompression threads are OpenImageIO's global
/// "exr_threads" attribute, which the caller owns (the CLI sets it from --threads).
/// The same as reading the file into an AovImage and calling map_frame(), except that
/// only the channels the mapping needs are read, in strips.
Status read_frame(Frame& dst, const std::string& path, const ReadOptions& options = {},
                  AovReport* report = nullptr, int nthreads = 0);

/// Maps the AOVs of an image held in memory into `dst`, exactly as read_frame() maps a
/// file's: the same presets, overrides, camera rules, data checks and report. Opens no
/// file. Messages name `src.name`. The planes of the channels the mapping needs must be
/// there (a missing one is an error naming the part and channel); others are not read.
Status map_frame(Frame& dst, const AovImage& src, const ReadOptions& options = {}, AovReport* report = nullptr,
                 int nthreads = 0);

struct DepthLayer;  // peel.h

/// Most further depth layers read_depth_layers() returns (beyond the frame's own first
/// layer); the rest are dropped and said in the report.
constexpr int kMaxFileDepthLayers = 4;

/// Reads the further depth layers of `path` — the surfaces behind the first visible one,
/// for the depth-peel correction (peel.h, PeelInputs::layers) — into `dst`, camera-space
/// over `frame`'s data window. `frame` is the frame as read_frame() made it with the same
/// `options` (its camera and data window are the layers'); `path` is its own file or
/// another file of the same frame and window (a renderer's separate deep output: OIIO
/// writes no file mixing flat and deep parts). The file is opened here; only headers and
/// the channels below are read. A file without a main depth AOV (a deep-only file) has
/// its depths read as planar depth. Found, in this order:
/// - Further depth / position AOVs in the flat parts, by name (case-insensitive, under any
///   `<layer>.` prefix, or as a part of that name holding `Z` / `X Y Z`): `Zback`, `Z.back`,
///   `Z_back`, `depth.back`, `depth.Zback`, `Z2`..`Z9`, `depth2`.. (layer 2 = the second
///   surface along the view ray, a renderer's back-face / second-hit depth), and positions
///   `Pback`, `P.back`, `P2`..`P9`, `Position.back`, `Position2`.. with components X Y Z
///   (or R G B). A depth is decoded exactly like the main depth AOV: the same encoding
///   (raw / neg / ramp), the same kind (planar, ray distance, 1/z — the main depth's, as
///   checked against `frame`'s positions) and the same sign rule; then unprojected with
///   frame.camera through each pixel's centre. A position is in the main position AOV's
///   space (world positions are transformed in double); without a main position AOV it is
///   not used. A position and a depth of the same number: the position is used.
/// - Deep parts (OpenEXR deep scanline or tiled; channels `Z` and, when present, `A`):
///   per pixel the samples with A > 0 and a finite Z are sorted by depth, samples of
///   the same depth (to 1e-4 relative) count once, the first (the first visible surface,
///   which the frame already holds) is skipped and sample k ≥ 1 becomes the k-th deep
///   layer, up to kMaxFileDepthLayers; Z is decoded as the main depth.
/// - Separately peeled flat parts: a part that holds none of the main AOVs, of the same
///   stereo view, with a depth channel of its own (the main depth's channel name, `Z`,
///   `depth`, `Depth.Z`) or the main position's channel names: one layer per part, in
///   part order.
/// Layers are returned flat AOVs first, then deep samples, then parts; a layer in which no
/// pixel holds a surface is dropped, and beyond kMaxFileDepthLayers the rest are dropped
/// (both said in the report). Pixels whose depth is NaN, inf, ≤ 0 or ≥ 1e10, or whose
/// position is non-finite or exactly 0, are empty (the sky rules of design.md), and so are
/// pixels at the frame's own point (the same camera-space depth to 1e-4 relative: the first
/// visible surface again, e.g. a beauty part's copy of Z, which the frame holds). A layer
/// whose part has another data window than the frame's, an unreadable or truncated channel,
/// or a depth ramp of unknown range is an error naming the file, part and channel. No
/// layer at all is not an error (`dst` empty). `report` (optional) gets one line per
/// layer kept or dropped and notes; `dst` is only assigned on success.
Status read_depth_layers(std::vector<DepthLayer>& dst, const Frame& frame, const std::string& path,
                         const ReadOptions& options = {}, std::string* report = nullptr);

/// Options for write_result().
struct WriteOptions {
    /// How the output holds the input's channels next to the result.
    enum class Layout {
        /// Part 0 "ssdo" holds the result layers (and the input's first-part metadata);
        /// every part of the input follows unchanged, its compressed data copied byte for
        /// byte: bit-exact whatever its compression, nothing dropped, and no decode or
        /// re-encode of the pass-through channels. Readers that look at the first part
        /// only (oiiotool, OIIO's ImageInput) see the result layers there.
        Parts,
        /// One part: the input's first part's channels (decoded and re-encoded with
        /// `compression`) and the result layers, for tools that read one part only.
        /// Further parts of a multi-part input are not carried over.
        SinglePart,
    };
    Layout layout = Layout::Parts;           ///< --single-part selects SinglePart
    bool half = false;                       ///< write new layers as half floats
    /// EXR compression of the written (result) channels: "zip" is ZIP at level 4 (OpenEXR's
    /// default), "zip:N" / "zips:N" another level (1 fastest .. 9 smallest), "dwaa:45" a
    /// DWA level. ZIP and ZIPS are deflated by libdeflate (as OpenEXR 3.2+ does) at that
    /// level; other compressions by OpenEXR.
    std::string compression = "zip";
    bool pass_through = true;                ///< copy the input's channels into the output
    bool allow_overwrite_input = false;      ///< --in-place (still via a temp file)
    std::vector<std::pair<std::string, std::string>> metadata;  ///< extra string attributes
};

/// Writes `result` (and, with pass_through, the channels of `input_path`) to `output_path`
/// as an OpenEXR file laid out as `options.layout` says, atomically (a temp file in the
/// same folder, renamed when complete). An input part named "ssdo" (an earlier run's
/// result) is replaced, not copied; so are, in the single-part layout, input channels
/// with the result's names. A non-EXR input is always written single-part.
Status write_result(const std::string& output_path, const Result& result, const std::string& input_path,
                    const WriteOptions& options = {});

/// Writes an 8-bit preview PNG of one layer ("SSAO", "SSDO_direct", "SSDO_indirect",
/// "SSDO_beauty", "SSDO_bent") — atomically, like write_result(). Colour layers are
/// scaled by 2^exposure and shown through `color`'s default display and view (from
/// `working_space`), or through the plain sRGB transfer function when `color` is null.
/// SSAO and SSDO_bent are data and are shown as they are.
Status write_preview(const std::string& png_path, const Result& result, const std::string& layer,
                     float exposure = 0.0f, const ColorPipeline* color = nullptr,
                     const std::string& working_space = "scene_linear");

/// Writes `bytes` of content through a temp file in the same folder and renames it
/// onto `path`. Used by every writer of ssdo.
Status write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace ssdo
