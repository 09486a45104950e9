// SPDX-License-Identifier: Apache-2.0
#include "options.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <sstream>

namespace ssdo_cli {

namespace {

// One row of the option table. `apply` returns "" or an error message.
struct OptionDef {
    const char* names;  // "-o|--output"
    const char* arg;    // "" for a flag
    std::string def;    // default, as --help prints it
    const char* help;
    std::function<std::string(Options&, const std::string&)> apply;
};

std::string parse_float(const std::string& s, float& out, const char* what)
{
    char* end = nullptr;
    double v = std::strtod(s.c_str(), &end);
    if (s.empty() || *end || !std::isfinite(v))
        return std::string(what) + " needs a number, got '" + s + "'";
    out = float(v);
    return "";
}

std::string parse_int(const std::string& s, int& out, const char* what)
{
    char* end = nullptr;
    long v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || *end || v < -1000000000L || v > 1000000000L)
        return std::string(what) + " needs a whole number, got '" + s + "'";
    out = int(v);
    return "";
}

std::string parse_rgb(const std::string& s, float rgb[3])
{
    std::stringstream ss(s);
    std::string item;
    int k = 0;
    while (std::getline(ss, item, ',')) {
        if (k >= 3)
            return "--env-color needs R,G,B";
        if (auto e = parse_float(item, rgb[k], "--env-color"); !e.empty())
            return e;
        ++k;
    }
    if (k == 1)
        rgb[1] = rgb[2] = rgb[0];
    else if (k != 3)
        return "--env-color needs R,G,B";
    return "";
}

std::string fmt(float v)
{
    std::ostringstream os;
    os << v;
    return os.str();
}

const std::vector<OptionDef>& table()
{
    static const ssdo::Settings d;
    static const std::vector<OptionDef> t = {
        {"-o|--output", "FILE", "", "output EXR (run), or the AOV EXR to write (scene)",
         [](Options& o, const std::string& v) { o.output = v; return std::string(); }},
        {"--radius", "R", fmt(d.radius), "sampling radius r_max, world units (as a ray-traced AO distance)",
         [](Options& o, const std::string& v) { return parse_float(v, o.settings.radius, "--radius"); }},
        {"--samples", "N", std::to_string(d.samples), "directions per interleave block (each pixel takes N/M²)",
         [](Options& o, const std::string& v) { return parse_int(v, o.settings.samples, "--samples"); }},
        {"--interleave", "M", std::to_string(d.interleave), "interleaved sampling block size M×M (1 = off)",
         [](Options& o, const std::string& v) { return parse_int(v, o.settings.interleave, "--interleave"); }},
        {"--line", "K", std::to_string(d.line_steps), "depth tests per direction (samples on a line)",
         [](Options& o, const std::string& v) { return parse_int(v, o.settings.line_steps, "--line"); }},
        {"--blur", "on|off", d.blur ? "on" : "off", "geometry-aware blur after interleaving",
         [](Options& o, const std::string& v) {
             if (v != "on" && v != "off")
                 return std::string("--blur takes on or off, got '") + v + "'";
             o.settings.blur = v == "on";
             return std::string();
         }},
        {"--blur-radius", "PX", std::to_string(d.blur_radius), "blur half-width in pixels (0 = from --interleave)",
         [](Options& o, const std::string& v) { return parse_int(v, o.settings.blur_radius, "--blur-radius"); }},
        {"--bias", "F", fmt(d.bias), "occlusion bias, fraction of the radius",
         [](Options& o, const std::string& v) { return parse_float(v, o.settings.bias, "--bias"); }},
        {"--range-check", "F", fmt(d.range_check), "occluders farther than F·radius in front do not occlude",
         [](Options& o, const std::string& v) { return parse_float(v, o.settings.range_check, "--range-check"); }},
        {"--thickness", "auto|W", "auto",
         "how thick depth-buffer surfaces are: as wide as they look (auto), or W world units",
         [](Options& o, const std::string& v) {
             if (v == "auto") {
                 o.settings.thickness = 0.0f;
                 return std::string();
             }
             std::string err = parse_float(v, o.settings.thickness, "--thickness");
             if (err.empty() && !(o.settings.thickness > 0))
                 err = "--thickness takes auto or a positive width in world units, got '" + v + "'";
             return err;
         }},
        {"--sender-area", "auto|paper|A", "auto",
         "bounce sender area: matched to the sampling (auto), the paper's π·r²/N, or A world units²",
         [](Options& o, const std::string& v) {
             using SA = ssdo::Settings::SenderArea;
             if (v == "auto" || v == "paper") {
                 o.settings.sender_mode = v == "auto" ? SA::Auto : SA::Paper;
                 return std::string();
             }
             o.settings.sender_mode = SA::Fixed;
             return parse_float(v, o.settings.sender_area, "--sender-area");
         }},
        {"--effects", "LIST", ssdo::format_effects(d.effects), "effects to compute: ao,direct,indirect or all",
         [](Options& o, const std::string& v) {
             auto st = ssdo::parse_effects(v, o.settings.effects);
             return st ? std::string() : "--effects: " + st.message();
         }},
        {"--estimator", "ssdo|gtao|bitmask", "ssdo",
         "AO estimator: SSDO point samples, GTAO (Jimenez 2016) or visibility bitmask (Therrien 2023)",
         [](Options& o, const std::string& v) {
             using E = ssdo::Settings::Estimator;
             if (v == "ssdo")
                 o.settings.estimator = E::SSDO;
             else if (v == "gtao")
                 o.settings.estimator = E::GTAO;
             else if (v == "bitmask")
                 o.settings.estimator = E::Bitmask;
             else
                 return std::string("--estimator takes ssdo, gtao or bitmask, got '") + v + "'";
             return std::string();
         }},
        {"--multibounce", "", "off", "apply the Jimenez et al. 2016 multibounce fit to SSAO",
         [](Options& o, const std::string&) { o.settings.multibounce = true; return std::string(); }},
        {"--bent", "", "off", "also write the bent normal layer SSDO_bent",
         [](Options& o, const std::string&) { o.settings.bent_normals = true; return std::string(); }},
        {"--beauty-direct", "", "off", "add the renderer's direct light to SSDO_beauty",
         [](Options& o, const std::string&) { o.settings.beauty_include_direct = true; return std::string(); }},
        {"--seed", "S", std::to_string(d.seed), "seed of the sampling pattern (frame-independent)",
         [](Options& o, const std::string& v) {
             int s = 0;
             auto e = parse_int(v, s, "--seed");
             o.settings.seed = std::uint32_t(s);
             return e;
         }},
        {"--env", "FILE", "", "lat-long environment map (EXR, HDR, PNG, ...) for SSDO_direct",
         [](Options& o, const std::string& v) { o.env_file = v; return std::string(); }},
        {"--env-color", "R,G,B", "1,1,1", "constant environment radiance (when no --env)",
         [](Options& o, const std::string& v) { return parse_rgb(v, o.env_color); }},
        {"--env-up", "y|z", "y", "the environment map's up axis (z for Blender scenes)",
         [](Options& o, const std::string& v) {
             if (v != "y" && v != "z")
                 return std::string("--env-up takes y or z, got '") + v + "'";
             o.env_up = v;
             return std::string();
         }},
        {"--env-rotate", "DEG", "0", "rotate the environment about its up axis, degrees",
         [](Options& o, const std::string& v) { return parse_float(v, o.env_rotate, "--env-rotate"); }},
        {"--threads", "N", "0", "worker threads, EXR (de)compression included (0 = all cores)",
         [](Options& o, const std::string& v) {
             auto e = parse_int(v, o.threads, "--threads");
             if (e.empty() && o.threads < 0)
                 e = "--threads must be ≥ 0";
             return e;
         }},
        {"-d", "half|float", "float", "pixel type of the new layers",
         [](Options& o, const std::string& v) {
             if (v != "half" && v != "float")
                 return std::string("-d takes half or float, got '") + v + "'";
             o.write.half = v == "half";
             return std::string();
         }},
        {"--compression", "NAME", "zip", "EXR compression of the new layers (none, zip, zips, piz, dwaa, ...)",
         [](Options& o, const std::string& v) { o.write.compression = v; return std::string(); }},
        {"--single-part", "", "off",
         "one output part: the input's first part re-encoded with the result (default: part 'ssdo' with the "
         "result, then the input's parts copied unchanged)",
         [](Options& o, const std::string&) {
             o.write.layout = ssdo::WriteOptions::Layout::SinglePart;
             return std::string();
         }},
        {"--no-clobber", "", "off", "do not overwrite an existing output",
         [](Options& o, const std::string&) { o.no_clobber = true; return std::string(); }},
        {"--frames", "LIST", "", "frames of a sequence pattern (shot.#.exr, %04d, @): 1-100x2,120",
         [](Options& o, const std::string& v) { o.frames = v; return std::string(); }},
        {"--framepadding", "N", "4", "digits of the '#' frame pattern",
         [](Options& o, const std::string& v) {
             auto e = parse_int(v, o.frame_padding, "--framepadding");
             if (e.empty() && (o.frame_padding < 1 || o.frame_padding > 10))
                 e = "--framepadding must be 1..10";
             return e;
         }},
        {"--parallel-frames", "N", "1", "frames processed at once (threads are shared between them)",
         [](Options& o, const std::string& v) {
             auto e = parse_int(v, o.parallel_frames, "--parallel-frames");
             if (e.empty() && (o.parallel_frames < 1 || o.parallel_frames > 64))
                 e = "--parallel-frames must be 1..64";
             return e;
         }},
        {"--skip-existing", "", "off", "skip frames whose output exists (resume a killed job)",
         [](Options& o, const std::string&) { o.skip_existing = true; return std::string(); }},
        {"--skip-bad-frames", "", "on", "a failed frame does not stop the others (always; exit code is still 1)",
         [](Options&, const std::string&) { return std::string(); }},
        {"--in-place", "", "off", "allow the output to be the input (still written via a temp file)",
         [](Options& o, const std::string&) { o.in_place = true; o.write.allow_overwrite_input = true; return std::string(); }},
        {"--colorconfig", "FILE", "$OCIO, else bundled", "OpenColorIO config",
         [](Options& o, const std::string& v) { o.color_config = v; return std::string(); }},
        {"--env-colorspace", "NAME", "from the file", "colourspace of --env (8-bit: sRGB texture, float: scene_linear)",
         [](Options& o, const std::string& v) { o.env_colorspace = v; return std::string(); }},
        {"--aov-colorspace", "NAME", "scene_linear", "colourspace of the albedo and direct AOVs",
         [](Options& o, const std::string& v) { o.aov_colorspace = v; return std::string(); }},
        {"--working-space", "NAME", "scene_linear", "colourspace the estimators work in",
         [](Options& o, const std::string& v) { o.working_space = v; return std::string(); }},
        {"--output-colorspace", "NAME", "the working space", "colourspace of the written light layers",
         [](Options& o, const std::string& v) { o.output_colorspace = v; return std::string(); }},
        {"--preview", "PNG", "", "also write an 8-bit sRGB preview picture",
         [](Options& o, const std::string& v) { o.preview = v; return std::string(); }},
        {"--preview-layer", "NAME", "auto", "layer of the preview: SSAO, SSDO_direct, SSDO_indirect, SSDO_beauty",
         [](Options& o, const std::string& v) { o.preview_layer = v; return std::string(); }},
        {"--preview-exposure", "STOPS", "0", "exposure of colour previews",
         [](Options& o, const std::string& v) { return parse_float(v, o.preview_exposure, "--preview-exposure"); }},
        {"--preset", "NAME", "auto",
         "renderer preset of the input AOVs: auto (detect), generic, cycles, arnold, renderman, vray, karma, redshift",
         [](Options& o, const std::string& v) { o.read.preset = v; return std::string(); }},
        {"--aov", "ROLE=CH[:Q]...", "",
         "map a role to channels, repeatable (see docs/conventions.md). ROLE: position normal depth albedo direct "
         "alpha; CH: full names 'N.X,N.Y,N.Z', one layer 'N', or empty to keep the preset's; Q: world camera "
         "camera_lh (position/normal), signed unit01 (normal), planar ray invz raw neg ramp=D0,D1 (depth), "
         "radiance lighting (direct). e.g. --aov normal=N:camera:unit01 --aov depth=VRayZDepth:ramp=0,1000",
         [](Options& o, const std::string& v) {
             const auto eq = v.find('=');
             if (eq == std::string::npos || eq == 0)
                 return "--aov needs ROLE=CHANNELS[:QUALIFIER]..., got '" + v + "'";
             const std::string role = v.substr(0, eq), value = v.substr(eq + 1);
             if (auto st = ssdo::check_aov_override(role, value); !st)
                 return st.message();
             o.read.aov_overrides.push_back({role, value});
             return std::string();
         }},
        {"--fov", "DEG", "", "horizontal field of view of a pinhole camera, for files without camera matrices or "
                             "world positions (with --camera-matrix: the camera, overriding the file)",
         [](Options& o, const std::string& v) {
             float f = 0;
             auto e = parse_float(v, f, "--fov");
             if (e.empty() && !(f > 0 && f < 180))
                 e = "--fov must be between 0 and 180 degrees, got '" + v + "'";
             o.read.fallback_hfov = f;
             return e;
         }},
        {"--ortho-width", "W", "", "orthographic camera, W world units across the image (like --fov otherwise)",
         [](Options& o, const std::string& v) {
             float f = 0;
             auto e = parse_float(v, f, "--ortho-width");
             if (e.empty() && !(f > 0))
                 e = "--ortho-width must be positive, got '" + v + "'";
             o.read.fallback_ortho_width = f;
             return e;
         }},
        {"--camera-matrix", "M", "",
         "world-to-camera 4x4 as 16 numbers row by row ('a,b,...' or quoted with spaces): row-major, acting on "
         "column vectors (p_cam = M p_world), camera space +x right, +y up, looking down -z (the inverse of a "
         "Blender/Maya/Houdini camera's world matrix; OpenEXR's worldToCamera is the transpose with z negated). "
         "Needs --fov or --ortho-width",
         [](Options& o, const std::string& v) {
             std::string text = v;
             for (char& c : text)
                 if (c == ',' || c == ';' || c == '[' || c == ']' || c == '(' || c == ')')
                     c = ' ';
             std::stringstream ss(text);
             std::string item;
             std::vector<double> m;
             while (ss >> item) {
                 float f = 0;
                 if (auto e = parse_float(item, f, "--camera-matrix"); !e.empty())
                     return e;
                 m.push_back(std::strtod(item.c_str(), nullptr));
             }
             if (m.size() != 16)
                 return "--camera-matrix needs 16 numbers, got " + std::to_string(m.size());
             if (std::fabs(m[12]) > 1e-9 || std::fabs(m[13]) > 1e-9 || std::fabs(m[14]) > 1e-9 ||
                 std::fabs(m[15] - 1) > 1e-9)
                 return std::string("--camera-matrix: the last row must be 0 0 0 1 (a rigid world-to-camera "
                                    "transform, row-major)");
             ssdo::Mat4d mat, inv;
             std::copy(m.begin(), m.end(), mat.begin());
             if (!ssdo::mat4_inverse(mat, inv))
                 return std::string("--camera-matrix is singular");
             o.read.use_camera_pose = true;
             o.read.camera_pose = mat;
             return std::string();
         }},
        {"--size", "WxH", "640x480", "image size (scene)",
         [](Options& o, const std::string& v) {
             auto x = v.find('x');
             if (x == std::string::npos)
                 return std::string("--size needs WxH, got '") + v + "'";
             auto e = parse_int(v.substr(0, x), o.width, "--size");
             if (e.empty())
                 e = parse_int(v.substr(x + 1), o.height, "--size");
             if (e.empty() && (o.width <= 0 || o.height <= 0 || o.width > 16384 || o.height > 16384))
                 e = "--size must be between 1x1 and 16384x16384";
             return e;
         }},
        {"--mesh", "FILE", "", "scene: also write the geometry as OBJ; run: the scene's world-space mesh "
                               "(OBJ/PLY) for --peel mesh and --reference",
         [](Options& o, const std::string& v) { o.mesh = v; return std::string(); }},
        {"--peel", "off|layers|mesh|auto", "auto",
         "Embree visibility: layers = the frame's depth layer, the further layers in its file (Zback, Z2, "
         "Pback, deep samples, peeled parts) and the --view renders, rebuilt as surfaces; mesh = --mesh; "
         "auto = mesh if given, else layers if the file has further layers or a --view is given, else off",
         [](Options& o, const std::string& v) {
             if (v != "off" && v != "layers" && v != "mesh" && v != "auto")
                 return std::string("--peel takes off, layers, mesh or auto, got '") + v + "'";
             o.peel = v;
             return std::string();
         }},
        {"--view", "FILE", "", "repeatable: another render of the same frame from another camera (its own camera "
                               "from its file; # / %04d follow the frame) whose first layer --peel layers adds",
         [](Options& o, const std::string& v) { o.views.push_back(v); return std::string(); }},
        {"--layers-from", "FILE", "",
         "repeatable: another file of the same frame, camera and data window — a renderer's deep output, "
         "separately peeled passes, a Zback pass (# / %04d follow the frame) — whose further depth layers "
         "--peel layers adds to the input's own",
         [](Options& o, const std::string& v) { o.layer_files.push_back(v); return std::string(); }},
        {"--peel-thickness", "W", "0", "thickness of the rebuilt depth layer, world units (0 = a thin surface)",
         [](Options& o, const std::string& v) {
             auto e = parse_float(v, o.peel_thickness, "--peel-thickness");
             if (e.empty() && o.peel_thickness < 0)
                 e = "--peel-thickness must be ≥ 0";
             return e;
         }},
        {"--reference", "", "off", "brute-force ray-traced AO and direct light against --mesh (ground truth)",
         [](Options& o, const std::string&) { o.reference = true; return std::string(); }},
        {"--reference-samples", "N", "256", "rays per pixel of --reference",
         [](Options& o, const std::string& v) {
             auto e = parse_int(v, o.reference_samples, "--reference-samples");
             if (e.empty() && (o.reference_samples < 1 || o.reference_samples > 65536))
                 e = "--reference-samples must be 1..65536";
             return e;
         }},
        {"--explain", "", "off",
         "print the plan (inputs found, effects run and skipped and why, channels read, estimated cost); "
         "without -o nothing is computed or written, with -o the run follows and its actual cost is printed",
         [](Options& o, const std::string&) { o.explain = true; return std::string(); }},
        {"-v", "", "", "verbose: print the AOV mapping, settings and counters",
         [](Options& o, const std::string&) { o.verbosity = 2; return std::string(); }},
        {"-q", "", "", "quiet: errors only",
         [](Options& o, const std::string&) { o.verbosity = 0; return std::string(); }},
        {"--version", "", "", "print the version",
         [](Options& o, const std::string&) { o.version = true; return std::string(); }},
        {"-h|--help", "", "", "this help",
         [](Options& o, const std::string&) { o.help = true; return std::string(); }},
    };
    return t;
}

bool matches(const char* names, const std::string& a)
{
    std::stringstream ss(names);
    std::string n;
    while (std::getline(ss, n, '|'))
        if (n == a)
            return true;
    return false;
}

}  // namespace

bool parse_options(int argc, char** argv, Options& opt, std::string& error)
{
    std::vector<std::string> positional;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a.size() > 1 && a[0] == '-' && !(a.size() > 1 && (std::isdigit((unsigned char)a[1]) || a[1] == '.'))) {
            std::string value;
            auto eq = a.find('=');
            bool has_eq = a.rfind("--", 0) == 0 && eq != std::string::npos;
            std::string name = has_eq ? a.substr(0, eq) : a;
            const OptionDef* def = nullptr;
            for (const auto& d : table())
                if (matches(d.names, name))
                    def = &d;
            if (!def) {
                error = "unknown option '" + name + "' (see --help)";
                return false;
            }
            if (*def->arg) {
                if (has_eq)
                    value = a.substr(eq + 1);
                else if (i + 1 < argc)
                    value = argv[++i];
                else {
                    error = name + " needs an argument " + def->arg;
                    return false;
                }
            } else if (has_eq) {
                error = name + " takes no argument";
                return false;
            }
            std::string e = def->apply(opt, value);
            if (!e.empty()) {
                error = e;
                return false;
            }
        } else {
            positional.push_back(a);
        }
    }
    if (opt.help || opt.version)
        return true;
    if (!positional.empty() && (positional[0] == "scene" || positional[0] == "inspect")) {
        opt.command = positional[0];
        positional.erase(positional.begin());
    }
    opt.inputs = positional;
    if (opt.command == "scene") {
        if (opt.inputs.size() != 1) {
            error = "scene needs one scene name (cornell, spheres, pillars, stool, fence, room)";
            return false;
        }
        if (opt.output.empty()) {
            error = "scene needs -o OUT.exr";
            return false;
        }
    } else if (opt.command == "inspect") {
        if (opt.inputs.empty()) {
            error = "inspect needs a file";
            return false;
        }
    } else {
        if (opt.inputs.size() != 1) {
            error = opt.inputs.empty() ? "no input file (usage: ssdo [options] IN.exr -o OUT.exr)"
                                       : "one input file expected, got " + std::to_string(opt.inputs.size());
            return false;
        }
        if (opt.output.empty() && !opt.explain) {
            error = "no output file: give -o OUT.exr (or --explain to only print the plan)";
            return false;
        }
    }
    if (opt.read.fallback_hfov > 0 && opt.read.fallback_ortho_width > 0) {
        error = "give either --fov or --ortho-width, not both";
        return false;
    }
    if (opt.read.use_camera_pose && !(opt.read.fallback_hfov > 0 || opt.read.fallback_ortho_width > 0)) {
        error = "--camera-matrix needs the intrinsics too: add --fov DEG or --ortho-width W";
        return false;
    }
    if ((opt.reference || opt.peel == "mesh") && opt.command == "run" && opt.mesh.empty()) {
        error = std::string(opt.reference ? "--reference" : "--peel mesh") + " needs --mesh FILE";
        return false;
    }
    if (auto st = opt.settings.validate(); !st) {
        error = st.message();
        return false;
    }
    return true;
}

std::string help_text()
{
    std::ostringstream os;
    os << "ssdo — Screen-Space Directional Occlusion for renderer AOVs\n\n"
          "usage:\n"
          "  ssdo [options] IN.exr -o OUT.exr      estimate SSAO, SSDO_direct, SSDO_indirect, SSDO_beauty\n"
          "  ssdo [options] IN.exr --explain       print the plan only (what would be read and run)\n"
          "  ssdo scene NAME -o AOVS.exr [--size WxH] [--mesh OUT.obj]\n"
          "                                        render a built-in scene (cornell, spheres, pillars,\n"
          "                                        stool, fence, room)\n"
          "  ssdo inspect FILE                     show how the AOVs of FILE are mapped\n\n"
          "options (default in brackets):\n";
    for (const auto& d : table()) {
        std::string left = std::string("  ") + d.names;
        for (char& c : left)
            if (c == '|')
                c = ' ';
        if (*d.arg)
            left += std::string(" ") + d.arg;
        if (left.size() < 30)
            left.resize(30, ' ');
        else
            left += "  ";
        os << left << d.help;
        if (!d.def.empty())
            os << " [" << d.def << "]";
        os << "\n";
    }
    os << "\nexit codes: 0 done, 1 failed, 2 usage error\n";
    return os.str();
}

}  // namespace ssdo_cli
