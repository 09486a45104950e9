// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file io.h
/// Reading renderer AOVs from (multi-layer / multi-part) OpenEXR files and writing
/// results. Conventions of compute.h apply. Reading checks sizes and channel counts
/// against limits before anything large is allocated and reads only the channels the
/// mapping needs. Writing goes to a temporary file in the target directory, renamed
/// over the target only when complete; an input is never overwritten.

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
    double reprojection_error_mean = -1.0;
    double reprojection_error_max = -1.0;
    /// The background convention: what the preset's renderer writes there, and which
    /// markers (depth values, zero normals, alpha 0) were seen in this file.
    std::string sky;
    /// "WxH at (x, y) in a DWxDH display window".
    std::string data_window;
    /// Effects the mapped AOVs support ("ao, direct, indirect, beauty").
    std::string effects;
    std::vector<std::string> notes;       ///< anything else worth saying
    /// Multi-line human-readable report.
    std::string to_string() const;
};

/// Options for read_frame().
struct ReadOptions {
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
    /// in pixels; a worse fit is refused.
    double max_fit_error_px = 0.5;
};

/// Checks the syntax of one `--aov ROLE=VALUE` override (ReadOptions::aov_overrides)
/// without a file: role, channel count, qualifiers. Whether the channels exist is only
/// known when a file is read.
Status check_aov_override(const std::string& role, const std::string& value);

/// Reads and maps the AOVs of `path` into `frame` (camera space).
/// The camera comes from, in order: `options.camera` when `use_camera`; `camera_pose` with
/// `fallback_hfov` / `fallback_ortho_width` when `use_camera_pose`; the EXR
/// `worldToCamera` + `worldToNDC` attributes; a pinhole or orthographic camera fitted to a
/// world-space position AOV (refused above `max_fit_error_px`); intrinsics fitted to a
/// camera-space position AOV; `fallback_hfov` / `fallback_ortho_width`. World-space
/// normals need the camera's pose: without one the read fails rather than guess.
/// Data checks say in the report what they found and may correct a preset's assumption
/// (normal encoding 0..1 vs signed, depth sign, normal space) — never an explicit --aov.
/// A depth that looks like a normalised 0..1 ramp is refused as depth unless its range is
/// given (`ramp=D0,D1`) or it is declared `raw`. `frame` is only assigned on success;
/// `report` (optional) is filled as far as reading got, on failure too (what
/// `ssdo inspect` prints).
Status read_frame(Frame& frame, const std::string& path, const ReadOptions& options = {},
                  AovReport* report = nullptr);

/// Options for write_result().
struct WriteOptions {
    bool half = false;                       ///< write new layers as half floats
    std::string compression = "zip";         ///< EXR compression name
    bool pass_through = true;                ///< copy the input's channels into the output
    bool allow_overwrite_input = false;      ///< --in-place (still via a temp file)
    std::vector<std::pair<std::string, std::string>> metadata;  ///< extra string attributes
};

/// Writes `result` (and, with pass_through, the channels of `input_path`'s first part)
/// to `output_path` as a multi-layer EXR, atomically.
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
