// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file pipeline.h
/// The whole per-frame pipeline: what `ssdo IN.exr -o OUT.exr` does, for every host (the
/// CLI, the Python module, the OIIO plugin). Read (or map an in-memory AovImage), colour
/// AOVs into the working space, plan, depth layers and visibility, estimate, metadata,
/// preview, output colourspace, write. The same options give the same bits in any host.

#include <ssdo/color.h>
#include <ssdo/compute.h>
#include <ssdo/env.h>
#include <ssdo/io.h>
#include <ssdo/peel.h>
#include <ssdo/plan.h>
#include <ssdo/scene.h>
#include <ssdo/settings.h>
#include <ssdo/status.h>

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace ssdo {

/// Everything a run says besides the frames: the CLI's options that apply to a frame.
struct RunOptions {
    Settings settings;
    ReadOptions read;    ///< roles_wanted is set per frame from the plan (plan_read_roles)
    WriteOptions write;
    // The environment of SSDO_direct.
    std::string env;                  ///< lat-long map; "" = the constant env_color
    float env_color[3] = {1, 1, 1};   ///< radiance in the working space
    Environment::Up env_up = Environment::Up::Y;
    float env_rotate = 0;             ///< degrees about the up axis
    // Colour management (color.h).
    std::string colorconfig;          ///< "" = $OCIO, else the bundled config
    std::string working_space = "scene_linear";
    std::string aov_colorspace = "scene_linear";  ///< of the albedo and direct AOVs
    std::string output_colorspace;    ///< of the light layers written; "" = the working space
    std::string env_colorspace;       ///< of `env`; "" = from the file
    // Visibility (peel.h).
    std::string peel = "auto";        ///< off | layers | mesh | auto
    std::string mesh;                 ///< world-space OBJ/PLY for peel "mesh" and `reference`
    float peel_thickness = 0;         ///< of the rebuilt depth layers, world units
    bool reference = false;           ///< ray-traced ground truth against `mesh` (AO, direct)
    int reference_samples = 256;
    // The preview picture (write_preview()).
    std::string preview_layer = "auto";
    float preview_exposure = 0;
};

/// What a run shares between its frames, built once: the colour config and resolved
/// colourspaces, the environment and the mesh. Immutable and thread-safe.
class Pipeline {
public:
    /// Resolves the config and every colourspace named (a misspelt name fails here, with
    /// the valid names), loads the environment and the mesh. `log` (optional) gets one
    /// line about the mesh; `color_error` (optional) says that the colour config or a
    /// colourspace name failed (the CLI's usage error) rather than a file.
    static Status create(Pipeline& dst, const RunOptions& options, std::string* log = nullptr,
                         bool* color_error = nullptr);
    bool valid() const { return impl_ != nullptr; }  ///< create() succeeded

    const RunOptions& options() const;
    const ColorPipeline& color() const;
    const Environment& environment() const;
    const Mesh* mesh() const;  ///< null without RunOptions::mesh
    /// The resolved names of the working, AOV, output and environment colourspaces.
    const std::string& working_space() const;
    const std::string& aov_colorspace() const;
    const std::string& output_colorspace() const;

    struct Impl;

private:
    std::shared_ptr<const Impl> impl_;
};

/// One frame: where it is read from and written to.
struct FrameJob {
    std::string input;                ///< the AOV file (with `image`: only its name)
    const AovImage* image = nullptr;  ///< the AOVs in memory instead of `input`'s pixels
    std::string output;               ///< EXR to write; "" = in memory only (FrameRun::result)
    std::string preview;              ///< PNG to write; "" = none
    std::vector<std::string> layers_from;  ///< this frame's --layers-from files
    std::vector<std::string> views;        ///< this frame's --view files
    bool explain = false;             ///< print the plan (--explain) through `print`
    bool plan_only = false;           ///< stop after the plan: nothing computed or written
    bool verbose = false;             ///< print the mapping, layers, visibility, counters
    /// Where the printed text goes, in order (stdout in the CLI); null = nowhere.
    std::function<void(const std::string&)> print;
};

/// What one frame gave.
struct FrameRun {
    Result result;       ///< the layers, in the output colourspace
    /// The ssdo/* metadata written with the layers (visibility, settings, camera, preset,
    /// environment, colorconfig, colorspaces, plan), in the order written.
    std::vector<std::pair<std::string, std::string>> metadata;
    AovReport report;
    Plan plan;
    Counters counters;
    std::string visibility;  ///< how visibility was decided ("depth buffer", "peel mesh (...)")
    Camera camera;
    std::size_t pixels = 0;  ///< in the data window
};

/// Runs one frame through `pipeline`. With `job.image` the AOVs are mapped from memory
/// (map_frame) and no file is opened for them; further depth layers then come only from
/// `layers_from` and `views`, and `output` (if any) needs `input` to name the file whose
/// channels are passed through. `dst` is filled as far as the run got, on failure too;
/// messages name the file.
Status run_frame(FrameRun& dst, const Pipeline& pipeline, const FrameJob& job, int nthreads = 0);

}  // namespace ssdo
