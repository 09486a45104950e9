// SPDX-License-Identifier: Apache-2.0
#include "options.h"

#include <ssdo/options.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <sstream>

namespace ssdo_cli {

namespace {

// What --help says of an option.
struct Head {
    const char* names;  // "-o|--output"
    const char* arg;    // "" for a flag
    std::string def;    // default, as --help prints it
    std::string help;
};

// One row of the option table. `apply` returns "" or an error message.
struct OptionDef {
    Head head;
    std::function<std::string(Options&, const std::string&)> apply;
};

// The head of an option of a run: from the library's table (options.h), with its unit
// and range. The rows without one are the job's (output, sequences, verbosity).
Head lib(const char* key)
{
    const ssdo::OptionInfo* o = ssdo::find_option(key);
    if (!o)
        std::abort();  // a row of this file names a key the library's table lacks
    std::string help = o->help, extra = o->unit;
    if (*o->range && std::string(o->range) != o->arg)  // "y|z" is the argument already
        extra += (extra.empty() ? "" : ", ") + std::string(o->range);
    if (!extra.empty())
        help += "; " + extra;
    return {o->cli, o->arg, o->value, help};
}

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

// The CLI's options in --help order: the library's rows (lib(key), options.h) with how the
// command line parses them, and the job's own. A table, hence one function this long.
const std::vector<OptionDef>& table()
{
    static const std::vector<OptionDef> t = {
        {{"-o|--output", "FILE", "", "output EXR (run), or the AOV EXR to write (scene)"},
         [](Options& o, const std::string& v) { o.output = v; return std::string(); }},
        {lib("radius"),
         [](Options& o, const std::string& v) { return parse_float(v, o.settings.radius, "--radius"); }},
        {lib("samples"),
         [](Options& o, const std::string& v) { return parse_int(v, o.settings.samples, "--samples"); }},
        {lib("interleave"),
         [](Options& o, const std::string& v) { return parse_int(v, o.settings.interleave, "--interleave"); }},
        {lib("line"),
         [](Options& o, const std::string& v) { return parse_int(v, o.settings.line_steps, "--line"); }},
        {lib("blur"),
         [](Options& o, const std::string& v) {
             if (v != "on" && v != "off")
                 return std::string("--blur takes on or off, got '") + v + "'";
             o.settings.blur = v == "on";
             return std::string();
         }},
        {lib("blur_radius"),
         [](Options& o, const std::string& v) { return parse_int(v, o.settings.blur_radius, "--blur-radius"); }},
        {lib("bias"),
         [](Options& o, const std::string& v) { return parse_float(v, o.settings.bias, "--bias"); }},
        {lib("range_check"),
         [](Options& o, const std::string& v) { return parse_float(v, o.settings.range_check, "--range-check"); }},
        {lib("thickness"),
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
        {lib("sender_area"),
         [](Options& o, const std::string& v) {
             using SA = ssdo::Settings::SenderArea;
             if (v == "auto" || v == "paper") {
                 o.settings.sender_mode = v == "auto" ? SA::Auto : SA::Paper;
                 return std::string();
             }
             o.settings.sender_mode = SA::Fixed;
             return parse_float(v, o.settings.sender_area, "--sender-area");
         }},
        {lib("effects"),
         [](Options& o, const std::string& v) {
             auto st = ssdo::parse_effects(v, o.settings.effects);
             return st ? std::string() : "--effects: " + st.message();
         }},
        {lib("estimator"),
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
        {lib("multibounce"),
         [](Options& o, const std::string&) { o.settings.multibounce = true; return std::string(); }},
        {lib("bent"),
         [](Options& o, const std::string&) { o.settings.bent_normals = true; return std::string(); }},
        {lib("beauty_direct"),
         [](Options& o, const std::string&) { o.settings.beauty_include_direct = true; return std::string(); }},
        {lib("seed"),
         [](Options& o, const std::string& v) {
             int s = 0;
             auto e = parse_int(v, s, "--seed");
             o.settings.seed = std::uint32_t(s);
             return e;
         }},
        {lib("env"),
         [](Options& o, const std::string& v) { o.env_file = v; return std::string(); }},
        {lib("env_color"),
         [](Options& o, const std::string& v) { return parse_rgb(v, o.env_color); }},
        {lib("env_up"),
         [](Options& o, const std::string& v) {
             if (v != "y" && v != "z")
                 return std::string("--env-up takes y or z, got '") + v + "'";
             o.env_up = v;
             return std::string();
         }},
        {lib("env_rotate"),
         [](Options& o, const std::string& v) { return parse_float(v, o.env_rotate, "--env-rotate"); }},
        {lib("threads"),
         [](Options& o, const std::string& v) {
             auto e = parse_int(v, o.threads, "--threads");
             if (e.empty() && o.threads < 0)
                 e = "--threads must be ≥ 0";
             return e;
         }},
        {lib("half"),
         [](Options& o, const std::string& v) {
             if (v != "half" && v != "float")
                 return std::string("-d takes half or float, got '") + v + "'";
             o.write.half = v == "half";
             return std::string();
         }},
        {lib("compression"),
         [](Options& o, const std::string& v) { o.write.compression = v; return std::string(); }},
        {lib("single_part"),
         [](Options& o, const std::string&) {
             o.write.layout = ssdo::WriteOptions::Layout::SinglePart;
             return std::string();
         }},
        {{"--no-clobber", "", "off", "do not overwrite an existing output"},
         [](Options& o, const std::string&) { o.no_clobber = true; return std::string(); }},
        {{"--frames", "LIST", "", "frames of a sequence pattern (shot.#.exr, %04d, @): 1-100x2,120"},
         [](Options& o, const std::string& v) { o.frames = v; return std::string(); }},
        {{"--framepadding", "N", "4", "digits of the '#' frame pattern"},
         [](Options& o, const std::string& v) {
             auto e = parse_int(v, o.frame_padding, "--framepadding");
             if (e.empty() && (o.frame_padding < 1 || o.frame_padding > 10))
                 e = "--framepadding must be 1..10";
             return e;
         }},
        {{"--parallel-frames", "N", "1", "frames processed at once (threads are shared between them)"},
         [](Options& o, const std::string& v) {
             auto e = parse_int(v, o.parallel_frames, "--parallel-frames");
             if (e.empty() && (o.parallel_frames < 1 || o.parallel_frames > 64))
                 e = "--parallel-frames must be 1..64";
             return e;
         }},
        {{"--skip-existing", "", "off", "skip frames whose output exists (resume a killed job)"},
         [](Options& o, const std::string&) { o.skip_existing = true; return std::string(); }},
        {{"--skip-bad-frames", "", "on", "a failed frame does not stop the others (always; exit code is still 1)"},
         [](Options&, const std::string&) { return std::string(); }},
        {lib("in_place"),
         [](Options& o, const std::string&) { o.in_place = true; o.write.allow_overwrite_input = true; return std::string(); }},
        {lib("colorconfig"),
         [](Options& o, const std::string& v) { o.color_config = v; return std::string(); }},
        {lib("env_colorspace"),
         [](Options& o, const std::string& v) { o.env_colorspace = v; return std::string(); }},
        {lib("aov_colorspace"),
         [](Options& o, const std::string& v) { o.aov_colorspace = v; return std::string(); }},
        {lib("working_space"),
         [](Options& o, const std::string& v) { o.working_space = v; return std::string(); }},
        {lib("output_colorspace"),
         [](Options& o, const std::string& v) { o.output_colorspace = v; return std::string(); }},
        {{"--preview", "PNG", "", "also write an 8-bit sRGB preview picture"},
         [](Options& o, const std::string& v) { o.preview = v; return std::string(); }},
        {lib("preview_layer"),
         [](Options& o, const std::string& v) { o.preview_layer = v; return std::string(); }},
        {lib("preview_exposure"),
         [](Options& o, const std::string& v) { return parse_float(v, o.preview_exposure, "--preview-exposure"); }},
        {lib("preset"),
         [](Options& o, const std::string& v) { o.read.preset = v; return std::string(); }},
        {lib("aov"),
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
        {lib("fov"),
         [](Options& o, const std::string& v) {
             float f = 0;
             auto e = parse_float(v, f, "--fov");
             if (e.empty() && !(f > 0 && f < 180))
                 e = "--fov must be between 0 and 180 degrees, got '" + v + "'";
             o.read.fallback_hfov = f;
             return e;
         }},
        {lib("ortho_width"),
         [](Options& o, const std::string& v) {
             float f = 0;
             auto e = parse_float(v, f, "--ortho-width");
             if (e.empty() && !(f > 0))
                 e = "--ortho-width must be positive, got '" + v + "'";
             o.read.fallback_ortho_width = f;
             return e;
         }},
        {lib("camera_matrix"),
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
        {{"--size", "WxH", "640x480", "image size (scene)"},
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
        {lib("mesh"),
         [](Options& o, const std::string& v) { o.mesh = v; return std::string(); }},
        {lib("peel"),
         [](Options& o, const std::string& v) {
             if (v != "off" && v != "layers" && v != "mesh" && v != "auto")
                 return std::string("--peel takes off, layers, mesh or auto, got '") + v + "'";
             o.peel = v;
             return std::string();
         }},
        {lib("view"),
         [](Options& o, const std::string& v) { o.views.push_back(v); return std::string(); }},
        {lib("layers_from"),
         [](Options& o, const std::string& v) { o.layer_files.push_back(v); return std::string(); }},
        {lib("peel_thickness"),
         [](Options& o, const std::string& v) {
             auto e = parse_float(v, o.peel_thickness, "--peel-thickness");
             if (e.empty() && o.peel_thickness < 0)
                 e = "--peel-thickness must be ≥ 0";
             return e;
         }},
        {lib("reference"),
         [](Options& o, const std::string&) { o.reference = true; return std::string(); }},
        {lib("reference_samples"),
         [](Options& o, const std::string& v) {
             auto e = parse_int(v, o.reference_samples, "--reference-samples");
             if (e.empty() && (o.reference_samples < 1 || o.reference_samples > 65536))
                 e = "--reference-samples must be 1..65536";
             return e;
         }},
        {{"--explain", "", "off",
         "print the plan (inputs found, effects run and skipped and why, channels read, estimated cost); "
         "without -o nothing is computed or written, with -o the run follows and its actual cost is printed"},
         [](Options& o, const std::string&) { o.explain = true; return std::string(); }},
        {{"-v", "", "", "verbose: print the AOV mapping, settings and counters"},
         [](Options& o, const std::string&) { o.verbosity = 2; return std::string(); }},
        {{"-q", "", "", "quiet: errors only"},
         [](Options& o, const std::string&) { o.verbosity = 0; return std::string(); }},
        {{"--version", "", "", "print the version"},
         [](Options& o, const std::string&) { o.version = true; return std::string(); }},
        {{"-h|--help", "", "", "this help"},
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
                if (matches(d.head.names, name))
                    def = &d;
            if (!def) {
                error = "unknown option '" + name + "' (see --help)";
                return false;
            }
            if (*def->head.arg) {
                if (has_eq)
                    value = a.substr(eq + 1);
                else if (i + 1 < argc)
                    value = argv[++i];
                else {
                    error = name + " needs an argument " + def->head.arg;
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
        std::string left = std::string("  ") + d.head.names;
        for (char& c : left)
            if (c == '|')
                c = ' ';
        if (*d.head.arg)
            left += std::string(" ") + d.head.arg;
        if (left.size() < 30)
            left.resize(30, ' ');
        else
            left += "  ";
        os << left << d.head.help;
        if (!d.head.def.empty())
            os << " [" << d.head.def << "]";
        os << "\n";
    }
    os << "\nexit codes: 0 done, 1 failed, 2 usage error\n";
    return os.str();
}

}  // namespace ssdo_cli
