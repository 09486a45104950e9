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

/// How the AOVs of a file were found (what `ssdo inspect` prints).
struct AovReport {
    std::string preset;                   ///< preset name used ("generic", ...)
    struct Role {
        std::string role;                 ///< position, depth, normal, albedo, direct, alpha
        std::string part;                 ///< subimage name or index
        std::vector<std::string> channels;
        std::string space;                ///< world, camera, planar, ...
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
    /// Fallback horizontal field of view in degrees when the file has no camera and
    /// positions are world space but no fit is available (0 = none: fail instead).
    double fallback_hfov = 0.0;
    /// Explicit AOV mapping, overriding the preset for that role (`--aov role=channels`):
    /// {role, "CH1,CH2,CH3[:qualifier]"} with role one of position, normal, depth, albedo,
    /// direct, alpha and full channel names as listed by `iinfo`. The optional qualifier
    /// states the space / meaning: position and normal `world` (default) or `camera`
    /// (ssdo camera space, −z forward); depth `planar` (default) or `ray`; direct
    /// `radiance` (default, albedo included) or `lighting` (albedo-free, × albedo).
    std::vector<std::pair<std::string, std::string>> aov_overrides;
    /// A camera given by the caller (`--camera-matrix`, `--fov` with a known transform):
    /// when `use_camera` it replaces the file's metadata and any fit.
    bool use_camera = false;
    Camera camera;
    /// Largest accepted mean reprojection error of a camera fitted from world positions,
    /// in pixels; a worse fit is refused.
    double max_fit_error_px = 0.5;
};

/// Reads and maps the AOVs of `path` into `frame` (camera space).
/// The camera comes from, in order: `options.camera` when `use_camera`; the EXR
/// `worldToCamera` + `worldToNDC` attributes; a pinhole fitted to a world-space position
/// AOV (refused above `max_fit_error_px`); `fallback_hfov`. `frame` is only assigned on
/// success. `report` (optional) says what was found and why.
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

/// Writes an 8-bit sRGB preview PNG of one layer ("SSAO", "SSDO_direct", "SSDO_indirect",
/// "SSDO_beauty") — atomically, like write_result(). Colour layers are tone-mapped by
/// exposure `exposure` (stops) and the sRGB transfer function.
Status write_preview(const std::string& png_path, const Result& result, const std::string& layer,
                     float exposure = 0.0f);

/// Writes `bytes` of content through a temp file in the same folder and renames it
/// onto `path`. Used by every writer of ssdo.
Status write_file_atomically(const std::string& path, const std::string& bytes);

}  // namespace ssdo
