// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file run_options.h
/// One table of run settings shared by the host plugins (the OIIO recipe reader and the
/// Python module), spelled as the CLI spells its options (`--blur-radius` → `blur_radius`),
/// with the ssdo::Settings field names accepted as aliases (`line` / `line_steps`).
/// Uses the public API only. Header-only: each plugin compiles its own copy.

#include <ssdo/ssdo.h>

#include <cmath>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace ssdo_plugin {

/// Everything one run needs besides the frame: the library's RunOptions (pipeline.h),
/// the frame's further files and the threads.
struct RunOptions : ssdo::RunOptions {
    std::vector<std::string> views;        ///< --view
    std::vector<std::string> layers_from;  ///< --layers-from
    int threads = 0;                       ///< 0 = all cores
    bool threads_given = false;
    bool effects_given = false;

    /// The constant or loaded environment (for calls that do not run the pipeline).
    ssdo::Status make_environment(ssdo::Environment& dst) const
    {
        if (env.empty()) {
            dst = ssdo::Environment::constant(env_color[0], env_color[1], env_color[2]);
            return ssdo::Status::OK();
        }
        return ssdo::Environment::load(dst, env, env_up, env_rotate);
    }
};

/// The name apply_setting() takes for an estimator.
inline const char* estimator_name(ssdo::Settings::Estimator e)
{
    using E = ssdo::Settings::Estimator;
    return e == E::GTAO ? "gtao" : e == E::Bitmask ? "bitmask" : "ssdo";
}

/// A setting's value, as a JSON document or Python keyword argument carries it.
using Value = std::variant<bool, double, std::string, std::vector<double>, std::map<std::string, std::string>,
                           std::vector<std::string>>;

inline const char* value_kind(const Value& v)
{
    switch (v.index()) {
    case 0: return "a boolean";
    case 1: return "a number";
    case 2: return "a string";
    case 3: return "a list of numbers";
    case 5: return "a list of strings";
    default: return "an object";
    }
}

/// The keys apply_setting() knows: the library's option table's rows the hosts take
/// (options.h: the CLI's spellings), then aliases (ssdo::Settings field names, and
/// fallback_hfov for fov).
inline const std::vector<std::string>& setting_keys()
{
    static const std::vector<std::string> k = [] {
        std::vector<std::string> keys;
        for (const ssdo::OptionInfo& o : ssdo::option_table())
            if (o.hosts)
                keys.push_back(o.key);
        for (const char* alias : {"line_steps", "blur_depth_tolerance", "sender_mode", "bent_normals",
                                  "beauty_include_direct", "fallback_hfov"})
            keys.push_back(alias);
        return keys;
    }();
    return k;
}

inline bool is_setting_key(const std::string& key)
{
    for (const auto& k : setting_keys())
        if (k == key)
            return true;
    return false;
}

namespace detail {

inline std::string need(const std::string& key, const char* what, const Value& v)
{
    return "setting '" + key + "' needs " + what + ", got " + value_kind(v);
}

inline std::string get_number(const std::string& key, const Value& v, double& out)
{
    if (const double* d = std::get_if<double>(&v)) {
        if (!std::isfinite(*d))
            return "setting '" + key + "' must be finite";
        out = *d;
        return "";
    }
    return need(key, "a number", v);
}

inline std::string get_float(const std::string& key, const Value& v, float& out)
{
    double d = 0;
    if (auto e = get_number(key, v, d); !e.empty())
        return e;
    out = float(d);
    return "";
}

inline std::string get_int(const std::string& key, const Value& v, long long lo, long long hi, long long& out)
{
    double d = 0;
    if (auto e = get_number(key, v, d); !e.empty())
        return e;
    if (d != std::floor(d) || d < double(lo) || d > double(hi))
        return "setting '" + key + "' needs a whole number, got " + [&] {
            std::ostringstream os;
            os << d;
            return os.str();
        }();
    out = (long long)d;
    return "";
}

inline std::string get_int(const std::string& key, const Value& v, int& out)
{
    long long x = 0;
    if (auto e = get_int(key, v, -1000000000LL, 1000000000LL, x); !e.empty())
        return e;
    out = int(x);
    return "";
}

inline std::string get_bool(const std::string& key, const Value& v, bool& out)
{
    if (const bool* b = std::get_if<bool>(&v)) {
        out = *b;
        return "";
    }
    if (const std::string* s = std::get_if<std::string>(&v)) {  // the CLI's on|off
        if (*s == "on" || *s == "off") {
            out = *s == "on";
            return "";
        }
        return "setting '" + key + "' takes true/false (or \"on\"/\"off\"), got '" + *s + "'";
    }
    return need(key, "true or false", v);
}

inline std::string get_string(const std::string& key, const Value& v, std::string& out)
{
    if (const std::string* s = std::get_if<std::string>(&v)) {
        out = *s;
        return "";
    }
    return need(key, "a string", v);
}

}  // namespace detail

/// Applies one setting. Returns "" or an error message naming the key. Paths (env) are
/// taken as given: the caller resolves them first.
inline std::string apply_setting(RunOptions& o, const std::string& key, const Value& v)
{
    using namespace detail;
    ssdo::Settings& s = o.settings;
    if (key == "radius")
        return get_float(key, v, s.radius);
    if (key == "samples")
        return get_int(key, v, s.samples);
    if (key == "interleave")
        return get_int(key, v, s.interleave);
    if (key == "line" || key == "line_steps")
        return get_int(key, v, s.line_steps);
    if (key == "blur")
        return get_bool(key, v, s.blur);
    if (key == "blur_radius")
        return get_int(key, v, s.blur_radius);
    if (key == "blur_depth_tolerance")
        return get_float(key, v, s.blur_depth_tolerance);
    if (key == "bias")
        return get_float(key, v, s.bias);
    if (key == "range_check")
        return get_float(key, v, s.range_check);
    if (key == "thickness") {  // "auto" or a width in world units
        if (const std::string* str = std::get_if<std::string>(&v); str && *str == "auto") {
            s.thickness = 0.0f;
            return "";
        }
        if (std::string err = get_float(key, v, s.thickness); !err.empty())
            return err;
        return s.thickness > 0 ? "" : "setting 'thickness' takes \"auto\" or a positive width in world units";
    }
    if (key == "sender_area" || key == "sender_mode") {
        using SA = ssdo::Settings::SenderArea;
        if (const std::string* str = std::get_if<std::string>(&v)) {
            if (*str == "auto" || *str == "paper" || (key == "sender_mode" && *str == "fixed")) {
                s.sender_mode = *str == "auto" ? SA::Auto : *str == "paper" ? SA::Paper : SA::Fixed;
                return "";
            }
            return "setting '" + key + "' takes " + (key == "sender_mode" ? "auto, paper or fixed" : "auto, paper or an area") +
                   ", got '" + *str + "'";
        }
        if (key == "sender_mode")
            return need(key, "a string", v);
        s.sender_mode = SA::Fixed;
        return get_float(key, v, s.sender_area);
    }
    if (key == "estimator") {
        using E = ssdo::Settings::Estimator;
        std::string name;
        if (auto e = get_string(key, v, name); !e.empty())
            return e;
        if (name == "ssdo")
            s.estimator = E::SSDO;
        else if (name == "gtao")
            s.estimator = E::GTAO;
        else if (name == "bitmask")
            s.estimator = E::Bitmask;
        else
            return "setting 'estimator' takes ssdo, gtao or bitmask, got '" + name + "'";
        return "";
    }
    if (key == "effects") {
        std::string text;
        if (auto e = get_string(key, v, text); !e.empty())
            return e;
        auto st = ssdo::parse_effects(text, s.effects);
        o.effects_given = true;
        return st ? std::string() : "setting 'effects': " + st.message();
    }
    if (key == "multibounce")
        return get_bool(key, v, s.multibounce);
    if (key == "bent" || key == "bent_normals")
        return get_bool(key, v, s.bent_normals);
    if (key == "beauty_direct" || key == "beauty_include_direct")
        return get_bool(key, v, s.beauty_include_direct);
    if (key == "seed") {
        long long x = 0;
        if (auto e = get_int(key, v, -2147483648LL, 4294967295LL, x); !e.empty())
            return e;
        s.seed = std::uint32_t(x);  // the CLI's --seed wraps negative values the same way
        return "";
    }
    if (key == "env")
        return get_string(key, v, o.env);
    if (key == "colorconfig")
        return get_string(key, v, o.colorconfig);
    if (key == "working_space")
        return get_string(key, v, o.working_space);
    if (key == "aov_colorspace")
        return get_string(key, v, o.aov_colorspace);
    if (key == "output_colorspace")
        return get_string(key, v, o.output_colorspace);
    if (key == "env_colorspace")
        return get_string(key, v, o.env_colorspace);
    if (key == "mesh")
        return get_string(key, v, o.mesh);
    if (key == "peel") {
        std::string p;
        if (auto e = get_string(key, v, p); !e.empty())
            return e;
        if (p != "off" && p != "layers" && p != "mesh" && p != "auto")
            return "setting 'peel' takes off, layers, mesh or auto, got '" + p + "'";
        o.peel = p;
        return "";
    }
    if (key == "peel_thickness") {
        if (auto e = get_float(key, v, o.peel_thickness); !e.empty())
            return e;
        return o.peel_thickness >= 0 ? "" : "setting 'peel_thickness' must be >= 0";
    }
    if (key == "view" || key == "layers_from") {
        std::vector<std::string>& list = key == "view" ? o.views : o.layers_from;
        if (const std::string* one = std::get_if<std::string>(&v)) {
            list = {*one};
            return "";
        }
        if (const auto* many = std::get_if<std::vector<std::string>>(&v)) {
            list = *many;
            return "";
        }
        return need(key, "a path or a list of paths", v);
    }
    if (key == "env_color") {
        if (const double* d = std::get_if<double>(&v)) {
            o.env_color[0] = o.env_color[1] = o.env_color[2] = float(*d);
            return "";
        }
        const auto* list = std::get_if<std::vector<double>>(&v);
        if (!list || list->size() != 3)
            return "setting 'env_color' needs [R, G, B]";
        for (int k = 0; k < 3; ++k) {
            if (!std::isfinite((*list)[size_t(k)]))
                return "setting 'env_color' must be finite";
            o.env_color[k] = float((*list)[size_t(k)]);
        }
        return "";
    }
    if (key == "env_up") {
        std::string up;
        if (auto e = get_string(key, v, up); !e.empty())
            return e;
        if (up != "y" && up != "z")
            return "setting 'env_up' takes \"y\" or \"z\", got '" + up + "'";
        o.env_up = up == "z" ? ssdo::Environment::Up::Z : ssdo::Environment::Up::Y;
        return "";
    }
    if (key == "env_rotate")
        return get_float(key, v, o.env_rotate);
    if (key == "preset")
        return get_string(key, v, o.read.preset);
    if (key == "fov" || key == "fallback_hfov") {
        double d = 0;
        if (auto e = get_number(key, v, d); !e.empty())
            return e;
        o.read.fallback_hfov = d;
        return "";
    }
    if (key == "aov") {
        const auto* m = std::get_if<std::map<std::string, std::string>>(&v);
        if (!m)
            return need(key, "an object {role: \"CH1,CH2,CH3[:qualifier]\"}", v);
        o.read.aov_overrides.clear();
        for (const auto& kv : *m)
            o.read.aov_overrides.push_back(kv);
        return "";
    }
    if (key == "threads") {
        if (auto e = get_int(key, v, o.threads); !e.empty())
            return e;
        if (o.threads < 0)
            return "setting 'threads' must be >= 0";
        o.threads_given = true;
        return "";
    }
    std::string known;
    for (const auto& k : setting_keys())
        known += (known.empty() ? "" : ", ") + k;
    return "unknown setting '" + key + "' (known: " + known + ")";
}

/// The output layers of a Result, in the order write_result() writes them.
struct LayerView {
    std::string name;                    ///< "SSAO", "SSDO_direct", ...
    std::vector<std::string> channels;   ///< full channel names
    const std::vector<float>* data;      ///< nullptr/empty when not computed
};

inline std::vector<LayerView> result_layers(const ssdo::Result& r)
{
    return {{"SSAO", {"SSAO.Y"}, &r.ao},
            {"SSDO_direct", {"SSDO_direct.R", "SSDO_direct.G", "SSDO_direct.B"}, &r.direct},
            {"SSDO_indirect", {"SSDO_indirect.R", "SSDO_indirect.G", "SSDO_indirect.B"}, &r.indirect},
            {"SSDO_beauty", {"SSDO_beauty.R", "SSDO_beauty.G", "SSDO_beauty.B"}, &r.beauty},
            {"SSDO_bent", {"SSDO_bent.X", "SSDO_bent.Y", "SSDO_bent.Z"}, &r.bent}};
}

}  // namespace ssdo_plugin
