// SPDX-License-Identifier: Apache-2.0
//
// ssdo.imageio.so — an OpenImageIO 2.4 ImageInput format plugin for `*.ssdo` recipes.
//
// A recipe is a small JSON file that names a renderer AOV file and the settings of an
// ssdo run:
//
//   {"source": "shot.exr",
//    "settings": {"radius": 1.0, "samples": 64, "effects": "ao,direct,indirect",
//                 "env": "sky.exr", "env_up": "y", "env_rotate": 0},
//    "layers": ["SSAO", "SSDO_beauty"],     // optional subset of the SSDO layers
//    "pass_through": true}                  // optional: also the source's channels
//
// Paths are relative to the recipe's folder. Opening the recipe runs ssdo (run_frame, the
// CLI's pipeline: the same settings give the CLI's bits) and presents one float image: the source's first-part channels (unless
// "pass_through": false) followed by the SSDO layers, named as the CLI names them, with
// the source's data / display windows and metadata plus "ssdo/version" and the ssdo/* keys
// the CLI writes.
// Any host reading images through OIIO (oiiotool, iv, an ImageCache, a texture system)
// then sees the SSDO result of the shot without a separate baking step.
//
// Built on the public libssdo API only. Found by OIIO through OIIO_LIBRARY_PATH.

#include "run_options.h"

#include <ssdo/ssdo.h>

#include <OpenImageIO/imageio.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

// The format name is the plugin's file name stem and the prefix of its exported symbols
// (OIIO_PLUGIN_VERSION check, creator, extension list); CMake sets it
// (SSDO_OIIO_FORMAT_NAME, default "ssdo"). OIIO takes a "<format>:" metadata prefix for
// that format's private namespace and other writers drop such attributes, which is why
// ssdo's metadata is named "ssdo/…". See plugins/oiio/README.md.
#ifndef SSDO_OIIO_FORMAT
#define SSDO_OIIO_FORMAT ssdo
#endif
#define SSDO_CAT2(a, b) a##b
#define SSDO_CAT(a, b) SSDO_CAT2(a, b)
#define SSDO_STR2(a) #a
#define SSDO_STR(a) SSDO_STR2(a)

namespace fs = std::filesystem;
using OIIO::ImageInput;
using OIIO::ImageSpec;

namespace {

std::string lower(std::string s)
{
    for (char& c : s)
        c = char(std::tolower((unsigned char)c));
    return s;
}

bool has_ssdo_extension(const std::string& path)
{
    return lower(fs::path(path).extension().string()) == ".ssdo";
}

// Resolves a path named in a recipe against the recipe's folder.
std::string resolve(const fs::path& base, const std::string& p)
{
    fs::path q(p);
    if (q.is_absolute() || p.empty())
        return p;
    return (base / q).lexically_normal().string();
}

// Same rule as the CLI's writer: header attributes describing the source's storage, not
// its content, are not carried over.
bool storage_attribute(const std::string& name)
{
    const std::string l = lower(name);
    return l.compare(0, 5, "oiio:") == 0 || l.compare(0, 8, "openexr:") == 0 || l == "compression" || l == "name" ||
           l == "type" || l == "version" || l == "chunkcount" || l == "tiles" || l.compare(0, 5, "ssdo/") == 0;
}

std::string oiio_error(const std::string& own)
{
    std::string g = OIIO::geterror();
    if (own.empty())
        return g.empty() ? "unknown OpenImageIO error" : g;
    return g.empty() ? own : own + " " + g;
}

const char* json_kind(const nlohmann::json& j)
{
    return j.type_name();
}

// JSON value → the plugins' setting Value.
bool to_value(const std::string& key, const nlohmann::json& j, ssdo_plugin::Value& out, std::string& error)
{
    if (j.is_boolean()) {
        out = j.get<bool>();
    } else if (j.is_number()) {
        out = j.get<double>();
    } else if (j.is_string()) {
        out = j.get<std::string>();
    } else if (j.is_array() && !j.empty() && j.front().is_string()) {
        std::vector<std::string> v;
        for (const auto& e : j) {
            if (!e.is_string()) {
                error = "setting '" + key + "' needs a list of strings";
                return false;
            }
            v.push_back(e.get<std::string>());
        }
        out = v;
    } else if (j.is_array()) {
        std::vector<double> v;
        for (const auto& e : j) {
            if (!e.is_number()) {
                error = "setting '" + key + "' needs a list of numbers";
                return false;
            }
            v.push_back(e.get<double>());
        }
        out = v;
    } else if (j.is_object()) {
        std::map<std::string, std::string> m;
        for (auto it = j.begin(); it != j.end(); ++it) {
            if (!it.value().is_string()) {
                error = "setting '" + key + "." + it.key() + "' needs a string";
                return false;
            }
            m[it.key()] = it.value().get<std::string>();
        }
        out = m;
    } else {
        error = std::string("setting '") + key + "' cannot be " + json_kind(j);
        return false;
    }
    return true;
}

// A parsed recipe.
struct Recipe {
    std::string source;                 // resolved
    ssdo_plugin::RunOptions run;
    std::vector<std::string> layers;    // empty = every computed layer
    bool pass_through = true;
};

const std::vector<std::string>& layer_names()
{
    static const std::vector<std::string> n = {"SSAO", "SSDO_direct", "SSDO_indirect", "SSDO_beauty", "SSDO_bent"};
    return n;
}

bool parse_recipe(const std::string& path, Recipe& r, std::string& error)
{
    std::ifstream f(path, std::ios::binary);
    if (!f) {
        error = "cannot read the recipe";
        return false;
    }
    std::stringstream ss;
    ss << f.rdbuf();
    nlohmann::json doc;
    try {
        doc = nlohmann::json::parse(ss.str());
    } catch (const nlohmann::json::parse_error& e) {
        // e.what() reads "[json.exception.parse_error.101] parse error at line 3, column 5: ..."
        std::string w = e.what();
        auto p = w.find("] ");
        error = "not a valid JSON recipe: " + (p == std::string::npos ? w : w.substr(p + 2));
        return false;
    }
    if (!doc.is_object()) {
        error = std::string("a recipe is a JSON object, got ") + json_kind(doc);
        return false;
    }
    const fs::path base = fs::absolute(fs::path(path)).parent_path();
    bool have_source = false;
    for (auto it = doc.begin(); it != doc.end(); ++it) {
        const std::string& key = it.key();
        const nlohmann::json& v = it.value();
        if (key == "source") {
            if (!v.is_string() || v.get<std::string>().empty()) {
                error = "\"source\" must name the AOV file (a non-empty string)";
                return false;
            }
            r.source = resolve(base, v.get<std::string>());
            have_source = true;
        } else if (key == "settings") {
            if (!v.is_object()) {
                error = std::string("\"settings\" must be an object, got ") + json_kind(v);
                return false;
            }
            for (auto s = v.begin(); s != v.end(); ++s) {
                ssdo_plugin::Value val;
                if (!ssdo_plugin::is_setting_key(s.key())) {
                    error = ssdo_plugin::apply_setting(r.run, s.key(), false);  // "unknown setting ... (known: ...)"
                    return false;
                }
                if (!to_value(s.key(), s.value(), val, error))
                    return false;
                if (std::string e = ssdo_plugin::apply_setting(r.run, s.key(), val); !e.empty()) {
                    error = e;
                    return false;
                }
            }
        } else if (key == "layers") {
            if (!v.is_array()) {
                error = "\"layers\" must be a list of layer names (SSAO, SSDO_direct, SSDO_indirect, SSDO_beauty, SSDO_bent)";
                return false;
            }
            for (const auto& l : v) {
                const auto& names = layer_names();
                if (!l.is_string() || std::find(names.begin(), names.end(), l.get<std::string>()) == names.end()) {
                    error = "unknown layer " + l.dump() + " in \"layers\" (SSAO, SSDO_direct, SSDO_indirect, "
                                                          "SSDO_beauty, SSDO_bent)";
                    return false;
                }
                r.layers.push_back(l.get<std::string>());
            }
            if (r.layers.empty()) {
                error = "\"layers\" is empty";
                return false;
            }
        } else if (key == "pass_through") {
            if (!v.is_boolean()) {
                error = "\"pass_through\" must be true or false";
                return false;
            }
            r.pass_through = v.get<bool>();
        } else {
            error = "unknown key \"" + key + "\" (known: source, settings, layers, pass_through)";
            return false;
        }
    }
    if (!have_source) {
        error = "missing \"source\" (the AOV file to process, relative to the recipe)";
        return false;
    }
    if (has_ssdo_extension(r.source)) {
        error = "\"source\" names another recipe (" + r.source + "); it must name the AOV file itself";
        return false;
    }
    // Paths in the settings are relative to the recipe's folder too.
    for (std::string* p : {&r.run.env, &r.run.mesh, &r.run.colorconfig})
        if (!p->empty())
            *p = resolve(base, *p);
    for (std::vector<std::string>* list : {&r.run.views, &r.run.layers_from})
        for (std::string& p : *list)
            p = resolve(base, p);
    if (ssdo::Status st = r.run.settings.validate(); !st) {
        error = st.message();
        return false;
    }
    return true;
}

class SsdoInput final : public ImageInput {
public:
    SsdoInput() = default;
    ~SsdoInput() override { close(); }

    const char* format_name() const override { return SSDO_STR(SSDO_OIIO_FORMAT); }
    int supports(OIIO::string_view feature) const override { return feature == "arbitrary_metadata"; }

    bool valid_file(const std::string& filename) const override
    {
        if (!has_ssdo_extension(filename))
            return false;
        std::ifstream f(filename, std::ios::binary);
        if (!f)
            return false;
        std::stringstream ss;
        ss << f.rdbuf();
        nlohmann::json doc = nlohmann::json::parse(ss.str(), nullptr, /*allow_exceptions*/ false);
        return !doc.is_discarded() && doc.is_object();
    }

    bool open(const std::string& name, ImageSpec& newspec) override
    {
        close();
        std::string error;
        try {
            if (!build(name, error)) {
                errorfmt("{}: {}", name, error);
                pixels_.clear();
                return false;
            }
        } catch (const std::exception& e) {  // nothing may escape into the host
            errorfmt("{}: {}", name, e.what());
            pixels_.clear();
            return false;
        }
        newspec = m_spec;
        return true;
    }

    bool close() override
    {
        pixels_.clear();
        pixels_.shrink_to_fit();
        return true;
    }

    bool read_native_scanline(int subimage, int miplevel, int y, int z, void* data) override
    {
        return read_native_scanlines(subimage, miplevel, y, y + 1, z, 0, m_spec.nchannels, data);
    }

    bool read_native_scanlines(int subimage, int miplevel, int ybegin, int yend, int z, void* data) override
    {
        return read_native_scanlines(subimage, miplevel, ybegin, yend, z, 0, m_spec.nchannels, data);
    }

    bool read_native_scanlines(int subimage, int miplevel, int ybegin, int yend, int z, int chbegin, int chend,
                               void* data) override
    {
        if (subimage != 0 || miplevel != 0) {
            errorfmt("{}: has one subimage and no MIP levels (asked for subimage {}, MIP level {})", m_filename,
                     subimage, miplevel);
            return false;
        }
        const int nch = m_spec.nchannels;
        if (pixels_.empty() || z != 0 || ybegin < m_spec.y || yend > m_spec.y + m_spec.height || ybegin > yend ||
            chbegin < 0 || chend > nch || chbegin >= chend) {
            errorfmt("{}: scanlines {}..{} (channels {}..{}) are outside the image", m_filename, ybegin, yend,
                     chbegin, chend);
            return false;
        }
        const size_t W = size_t(m_spec.width);
        const size_t nc = size_t(chend - chbegin);
        float* out = static_cast<float*>(data);
        for (int y = ybegin; y < yend; ++y) {
            const float* row = pixels_.data() + size_t(y - m_spec.y) * W * size_t(nch);
            if (nc == size_t(nch)) {
                std::memcpy(out, row, W * size_t(nch) * sizeof(float));
                out += W * size_t(nch);
            } else {
                for (size_t x = 0; x < W; ++x, out += nc)
                    std::memcpy(out, row + x * size_t(nch) + size_t(chbegin), nc * sizeof(float));
            }
        }
        return true;
    }

private:
    std::string m_filename;
    std::vector<float> pixels_;  // the whole image, interleaved float, data window rows

    bool build(const std::string& name, std::string& error)
    {
        m_filename = name;
        Recipe recipe;
        if (!parse_recipe(name, recipe, error))
            return false;
        ssdo_plugin::RunOptions& run = recipe.run;
        int nthreads = run.threads;
        if (!run.threads_given)
            OIIO::getattribute("threads", nthreads);  // follow the host (oiiotool --threads)

        // ---- ssdo: the library's pipeline, as the CLI runs it, in memory -----------------
        ssdo::Pipeline pipeline;
        if (ssdo::Status st = ssdo::Pipeline::create(pipeline, run); !st) {
            error = st.message();
            return false;
        }
        ssdo::FrameJob job;
        job.input = recipe.source;
        job.layers_from = run.layers_from;
        job.views = run.views;
        ssdo::FrameRun frame_run;
        if (ssdo::Status st = ssdo::run_frame(frame_run, pipeline, job, std::max(0, nthreads)); !st) {
            error = st.message();
            if (error.rfind(recipe.source, 0) != 0)
                error = recipe.source + ": " + error;
            return false;
        }
        const ssdo::Result& result = frame_run.result;
        const auto& metadata = frame_run.metadata;

        std::vector<ssdo_plugin::LayerView> layers;
        for (const auto& l : ssdo_plugin::result_layers(result)) {
            const bool wanted =
                recipe.layers.empty() || std::find(recipe.layers.begin(), recipe.layers.end(), l.name) != recipe.layers.end();
            if (!wanted)
                continue;
            if (l.data->empty()) {
                if (recipe.layers.empty())
                    continue;  // not computed (effect off or inputs missing): not presented
                error = "layer " + l.name + " was asked for but not computed (" +
                        (l.name == "SSDO_bent" ? std::string("set \"bent\": true")
                         : l.name == "SSDO_indirect" ? "needs the effect 'indirect' and a direct-light AOV"
                         : l.name == "SSDO_beauty" ? "needs an albedo AOV and the effect 'direct' or 'indirect'"
                                                   : "its effect is not enabled") +
                        ")";
                return false;
            }
            layers.push_back(l);
        }

        // ---- the source's first part: windows, metadata, channels to pass through ---------
        auto in = ImageInput::open(recipe.source);
        if (!in) {
            error = recipe.source + ": cannot open: " + oiio_error("");
            return false;
        }
        const ImageSpec ispec = in->spec();
        if (ispec.width != result.width || ispec.height != result.height) {
            error = recipe.source + ": the first part's data window (" + std::to_string(ispec.width) + "x" +
                    std::to_string(ispec.height) + ") differs from the AOVs' (" + std::to_string(result.width) + "x" +
                    std::to_string(result.height) + ")";
            return false;
        }
        std::vector<int> pass;
        if (recipe.pass_through) {
            if (ispec.deep) {
                error = recipe.source + ": the first part is deep; its channels cannot be passed through "
                                        "(set \"pass_through\": false)";
                return false;
            }
            for (int c = 0; c < ispec.nchannels; ++c) {
                bool replaced = false;  // re-running on ssdo's own output: the new layers win
                for (const auto& l : layers)
                    for (const auto& n : l.channels)
                        replaced = replaced || n == ispec.channelnames[size_t(c)];
                if (!replaced)
                    pass.push_back(c);
            }
        }

        ImageSpec spec(ispec.width, ispec.height, 0, OIIO::TypeFloat);
        spec.x = ispec.x, spec.y = ispec.y, spec.z = 0;
        spec.full_x = ispec.full_x, spec.full_y = ispec.full_y, spec.full_z = 0;
        spec.full_width = ispec.full_width, spec.full_height = ispec.full_height, spec.full_depth = 1;
        spec.channelnames.clear();
        spec.alpha_channel = -1;
        spec.z_channel = -1;
        for (int c : pass) {
            if (c == ispec.alpha_channel)
                spec.alpha_channel = int(spec.channelnames.size());
            if (c == ispec.z_channel)
                spec.z_channel = int(spec.channelnames.size());
            spec.channelnames.push_back(ispec.channelnames[size_t(c)]);
        }
        for (const auto& l : layers)
            for (const auto& n : l.channels)
                spec.channelnames.push_back(n);
        spec.nchannels = int(spec.channelnames.size());
        if (spec.nchannels == 0) {
            error = "nothing to present: no SSDO layer was computed and \"pass_through\" is false";
            return false;
        }
        for (const auto& a : ispec.extra_attribs)
            if (!storage_attribute(a.name().string()))
                spec.extra_attribs.push_back(a);
        spec.attribute("ssdo/version", ssdo::version());
        for (const auto& kv : metadata)
            spec.attribute(kv.first, kv.second);
        spec.attribute("ssdo/source", recipe.source);
        spec.attribute("ssdo/recipe", name);

        const size_t W = size_t(spec.width), H = size_t(spec.height), nout = size_t(spec.nchannels);
        pixels_.assign(W * H * nout, 0.0f);
        if (!pass.empty()) {
            // Read explicitly and check (design.md: never trust a lazily cached read).
            const int nin = ispec.nchannels;
            std::vector<float> src(W * H * size_t(nin));
            if (!in->read_image(0, 0, 0, nin, OIIO::TypeFloat, src.data()) || in->has_error()) {
                error = recipe.source + ": reading the channels to pass through failed: " + oiio_error(in->geterror());
                return false;
            }
            for (size_t p = 0; p < W * H; ++p) {
                float* o = &pixels_[p * nout];
                const float* s = &src[p * size_t(nin)];
                for (size_t k = 0; k < pass.size(); ++k)
                    o[k] = s[pass[k]];
            }
        }
        in->close();
        size_t k0 = pass.size();
        for (const auto& l : layers) {
            const size_t nc = l.channels.size();
            const std::vector<float>& d = *l.data;
            for (size_t p = 0; p < W * H; ++p)
                for (size_t c = 0; c < nc; ++c)
                    pixels_[p * nout + k0 + c] = d[p * nc + c];
            k0 += nc;
        }
        m_spec = spec;
        return true;
    }
};

}  // namespace

OIIO_PLUGIN_EXPORTS_BEGIN

OIIO_EXPORT int SSDO_CAT(SSDO_OIIO_FORMAT, _imageio_version) = OIIO_PLUGIN_VERSION;

OIIO_EXPORT const char* SSDO_CAT(SSDO_OIIO_FORMAT, _imageio_library_version)()
{
    static const std::string v = std::string("ssdo ") + ssdo::version();
    return v.c_str();
}

OIIO_EXPORT ImageInput* SSDO_CAT(SSDO_OIIO_FORMAT, _input_imageio_create)()
{
    return new SsdoInput;
}

OIIO_EXPORT const char* SSDO_CAT(SSDO_OIIO_FORMAT, _input_extensions)[] = {"ssdo", nullptr};

OIIO_PLUGIN_EXPORTS_END
