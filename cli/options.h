// SPDX-License-Identifier: Apache-2.0
#pragma once
// The command line: one table of options (name, argument, default, help) that both
// the parser and --help read, so the help can never disagree with the parser.

#include <ssdo/io.h>
#include <ssdo/settings.h>

#include <string>
#include <vector>

namespace ssdo_cli {

/// Everything the command line says.
struct Options {
    std::string command = "run";  // run | scene | inspect
    std::vector<std::string> inputs;
    std::string output;
    ssdo::Settings settings;
    ssdo::ReadOptions read;
    ssdo::WriteOptions write;
    int threads = 0;
    int verbosity = 1;  // 0 quiet, 1 normal, 2 verbose
    bool no_clobber = false;
    // sequences
    std::string frames;        // --frames list ("" = scan the disk for the pattern)
    int frame_padding = 4;     // width of '#'
    bool skip_existing = false;
    bool in_place = false;
    int parallel_frames = 1;
    // environment
    std::string env_file;
    float env_color[3] = {1, 1, 1};
    std::string env_up = "y";
    float env_rotate = 0;
    // colour management (OCIO)
    std::string color_config;                 // --colorconfig ("" = $OCIO, else the bundled config)
    std::string env_colorspace;               // "" = from the file (metadata, else by type)
    std::string aov_colorspace = "scene_linear";
    std::string working_space = "scene_linear";
    std::string output_colorspace;            // "" = the working space
    // previews
    std::string preview;
    std::string preview_layer = "auto";
    float preview_exposure = 0;
    // scene command
    int width = 640, height = 480;
    std::string mesh;          // scene: OBJ to write; run: world-space OBJ/PLY for --peel mesh / --reference
    // depth peeling and the ray-traced reference (Embree)
    std::string peel = "auto";  // off | layers | mesh | auto
    float peel_thickness = 0;
    std::vector<std::string> views;  // --view: renders of the same frame from other cameras (--peel layers)
    std::vector<std::string> layer_files;  // --layers-from: files of the same frame with further depth layers
    bool reference = false;
    int reference_samples = 256;
    // --explain: print the plan; without -o nothing is computed or written
    bool explain = false;
    bool help = false, version = false;
};

/// Parses argv. On a usage error returns false with `error` set (exit code 2).
bool parse_options(int argc, char** argv, Options& opt, std::string& error);
/// The --help text: every option with its default.
std::string help_text();

}  // namespace ssdo_cli
