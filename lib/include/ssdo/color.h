// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file color.h
/// Colour management with OpenColorIO.
///
/// A ColorPipeline wraps one OCIO config. Which config, as oiiotool users expect:
///   1. the path given to create() (the CLI's `--colorconfig`), else
///   2. the file named by the `OCIO` environment variable (when set and not empty), else
///   3. the config bundled with ssdo (ocio/config.ocio, see ocio/README.md), looked for
///      at `<dir of libssdo.so>/../share/ssdo/ocio/config.ocio`, then in the install
///      prefix the library was built for, then in the source tree (build trees).
///
/// Colourspace names are looked up as OCIO does: canonical names, aliases and role
/// names ("scene_linear", "data", …), case-insensitively. Data colourspaces (isdata:
/// true, e.g. `raw`) are never converted: a conversion from or to one leaves the
/// pixels bit-exactly unchanged (positions, normals, depth are data).
///
/// A ColorPipeline is immutable after create() and safe to use from many threads at
/// once; copies share the same config and processor cache. Processors are built once
/// per (from, to) pair and reused. Conversions are exact-mode CPU processors (OCIO's
/// fast pow/log/exp approximations are off) on packed 32-bit float RGB. Following the
/// calling convention of compute.h, `nthreads` is 0 = all cores, 1 = the calling thread;
/// the result does not depend on it (each pixel is converted on its own).
///
/// Errors are returned as a Status naming the config file and the colourspace; no
/// OpenColorIO exception crosses this API.

#include <ssdo/status.h>

#include <memory>
#include <string>
#include <vector>

namespace ssdo {

/// An OCIO config with cached processors. Default-constructed = empty: every query
/// returns false / "" and every conversion an error, until create() fills it.
class ColorPipeline {
public:
    ColorPipeline();

    /// Loads and validates a config (see the file comment for the search order:
    /// `config_path`, else $OCIO, else the bundled config). On failure `out` is left
    /// unchanged and the message says which file (or which places were searched) and why.
    static Status create(ColorPipeline& out, const std::string& config_path = "");

    /// The path of the bundled config if it can be found ("" otherwise), without
    /// looking at $OCIO. Useful for `ssdo --help` and tests.
    static std::string bundled_config_path();

    /// True once create() succeeded.
    bool valid() const;
    /// The absolute path of the config in use ("" when empty).
    const std::string& config_path() const;
    /// Where the config came from: "argument", "$OCIO" or "bundled" ("" when empty).
    const std::string& config_source() const;

    /// The canonical colourspace names of the config, in config order (scene-referred
    /// and display-referred spaces, active and inactive).
    std::vector<std::string> colorspace_names() const;
    /// The role names defined by the config.
    std::vector<std::string> role_names() const;
    /// True when `name` is a colourspace name, alias or role of the config.
    bool has_colorspace(const std::string& name) const;
    /// The canonical name for a colourspace name, alias or role. When unknown, an error
    /// "unknown colourspace 'foo' in /path/config.ocio (valid: …; roles: …)".
    Status resolve(const std::string& name, std::string& canonical) const;
    /// True when `name` resolves to a data colourspace (isdata: true). False if unknown.
    bool is_data(const std::string& name) const;

    /// Converts interleaved RGB floats (size a multiple of 3) in place from colourspace
    /// `from` to `to`. A no-op when either is data or both are the same space.
    Status convert(std::vector<float>& rgb, const std::string& from, const std::string& to,
                   int nthreads = 0) const;

    /// Converts interleaved scene RGB in `working_space` in place to display values
    /// through the config's (display, view) — defaults: the config's default display and
    /// its default view. For preview images (PNG); the output is display-encoded.
    Status to_display(std::vector<float>& rgb, const std::string& working_space,
                      const std::string& display = "", const std::string& view = "",
                      int nthreads = 0) const;

    /// The colourspace (canonical name) a file rule of the config other than its
    /// catch-all Default rule assigns to `path`; "" when only the Default rule matches.
    std::string colorspace_from_file_rules(const std::string& path) const;

    /// The config's default display ("" when empty).
    std::string default_display() const;
    /// The default view of `display` (the default display when ""), "" when unknown.
    std::string default_view(const std::string& display = "") const;

    struct Impl;

private:
    std::shared_ptr<const Impl> impl_;
};

/// The colourspace a file's pixels are in, when the user did not say. In order:
///   1. `file_colorspace_attr` (e.g. the file's `oiio:ColorSpace` metadata) if the config
///      knows it (name, alias or role);
///   2. a file rule of the config other than its Default rule that matches `path`;
///   3. 8/16-bit integer files (`is_float` false): the sRGB texture space — `srgb_texture`
///      or a colourspace named / aliased "sRGB - Texture", "srgb_tx", "sRGB", …;
///   4. float files, or no sRGB texture space in the config: the scene_linear role.
/// Returns the canonical name ("" when the pipeline is empty or nothing applies).
struct Frame;
struct Result;

/// Converts the colour AOVs of `frame` (albedo, direct) from `aov_space` into
/// `working_space`. Position, normal and the valid mask are data and never touched.
Status convert_frame_colors(Frame& frame, const ColorPipeline& pipeline, const std::string& aov_space,
                            const std::string& working_space, int nthreads = 0);

/// Converts the colour layers of `result` (SSDO_direct, SSDO_indirect, SSDO_beauty) from
/// `working_space` into `output_space`. SSAO and SSDO_bent are data and never touched.
Status convert_result_colors(Result& result, const ColorPipeline& pipeline, const std::string& working_space,
                             const std::string& output_space, int nthreads = 0);

std::string default_colorspace_for_file(const ColorPipeline& pipeline, const std::string& path,
                                        bool is_float, const std::string& file_colorspace_attr);

}  // namespace ssdo
