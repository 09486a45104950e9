// SPDX-License-Identifier: Apache-2.0
// OpenColorIO colour management (see lib/include/ssdo/color.h).
//
// Every entry point catches OCIO (and std) exceptions and turns them into a Status or a
// neutral return value: nothing is thrown across the public API.
#include <ssdo/color.h>

#include "core/parallel.h"

#include <OpenColorIO/OpenColorIO.h>

#include <dlfcn.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>
#include <system_error>

namespace OCIO = OCIO_NAMESPACE;

namespace ssdo {

namespace {

namespace fs = std::filesystem;

// Exact CPU evaluation: OCIO's default (OPTIMIZATION_VERY_GOOD) allows SSE approximations
// of pow/log/exp and inverts LUTs with a forward LUT. (Debian's OCIO 2.1.2 happens to be
// exact either way; OCIO 2.6 from PyPI gives 1.000024 for sRGB 1.0 with the defaults.)
// ssdo is an offline tool, so those two lossy optimisations are off.
constexpr OCIO::OptimizationFlags kOptimization = static_cast<OCIO::OptimizationFlags>(
    OCIO::OPTIMIZATION_VERY_GOOD & ~OCIO::OPTIMIZATION_FAST_LOG_EXP_POW &
    ~OCIO::OPTIMIZATION_LUT_INV_FAST);

// Pixels per parallel chunk (fixed: the split never depends on the thread count).
constexpr long kChunkPixels = 16384;

std::string absolute_path(const std::string& p)
{
    std::error_code ec;
    fs::path abs = fs::weakly_canonical(fs::absolute(p, ec), ec);
    if (ec || abs.empty())
        return p;
    return abs.string();
}

bool is_regular_file(const std::string& p)
{
    std::error_code ec;
    return !p.empty() && fs::is_regular_file(p, ec);
}

std::string lower(std::string s)
{
    for (char& c : s)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string join(const std::vector<std::string>& v)
{
    std::string out;
    for (const auto& s : v) {
        if (!out.empty())
            out += ", ";
        out += s;
    }
    return out;
}

// The places the bundled config is looked for, in order (see color.h).
std::vector<std::string> bundled_candidates()
{
    std::vector<std::string> out;
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&bundled_candidates), &info) != 0 && info.dli_fname &&
        info.dli_fname[0] != '\0') {
        std::error_code ec;
        fs::path lib = fs::canonical(info.dli_fname, ec);
        if (ec)
            lib = fs::absolute(info.dli_fname, ec);
        if (!ec)
            out.push_back((lib.parent_path() / ".." / "share" / "ssdo" / "ocio" / "config.ocio")
                              .lexically_normal()
                              .string());
    }
#ifdef SSDO_INSTALL_DATADIR
    out.push_back(std::string(SSDO_INSTALL_DATADIR) + "/ocio/config.ocio");
#endif
#ifdef SSDO_SOURCE_OCIO_DIR
    out.push_back(std::string(SSDO_SOURCE_OCIO_DIR) + "/config.ocio");
#endif
    return out;
}

}  // namespace

struct ColorPipeline::Impl {
    OCIO::ConstConfigRcPtr config;
    std::string path;    // absolute path of the config file
    std::string source;  // "argument", "$OCIO", "bundled"

    // Processors built on first use, shared by all threads afterwards. A CPUProcessor
    // is immutable and its apply() is thread-safe (OCIO's contract).
    mutable std::mutex mutex;
    mutable std::map<std::string, OCIO::ConstCPUProcessorRcPtr> cache;

    // Canonical name of a colourspace name/alias/role, or "" when unknown.
    std::string canonical(const std::string& name) const
    {
        if (name.empty())
            return {};
        OCIO::ConstColorSpaceRcPtr cs = config->getColorSpace(name.c_str());
        return cs ? std::string(cs->getName()) : std::string();
    }

    bool data(const std::string& canonical_name) const
    {
        OCIO::ConstColorSpaceRcPtr cs = config->getColorSpace(canonical_name.c_str());
        return cs && cs->isData();
    }

    std::vector<std::string> names() const
    {
        std::vector<std::string> out;
        const int n = config->getNumColorSpaces(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL);
        for (int i = 0; i < n; ++i)
            out.emplace_back(
                config->getColorSpaceNameByIndex(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL, i));
        return out;
    }

    std::vector<std::string> roles() const
    {
        std::vector<std::string> out;
        for (int i = 0; i < config->getNumRoles(); ++i)
            out.emplace_back(config->getRoleName(i));
        return out;
    }

    Status unknown(const std::string& name) const
    {
        std::string msg = "unknown colourspace '" + name + "' in " + path + " (valid: " + join(names());
        const auto r = roles();
        if (!r.empty())
            msg += "; roles: " + join(r);
        return Status::Error(msg + ")");
    }

    // Looks up or builds the CPU processor for `key`; `make` builds the Processor.
    template <class Make>
    OCIO::ConstCPUProcessorRcPtr processor(const std::string& key, Make make) const
    {
        std::lock_guard<std::mutex> lock(mutex);
        auto it = cache.find(key);
        if (it != cache.end())
            return it->second;
        OCIO::ConstProcessorRcPtr p = make();
        OCIO::ConstCPUProcessorRcPtr cpu =
            p->getOptimizedCPUProcessor(OCIO::BIT_DEPTH_F32, OCIO::BIT_DEPTH_F32, kOptimization);
        cache.emplace(key, cpu);
        return cpu;
    }
};

namespace {

// Applies `cpu` to packed RGB floats, in fixed chunks over up to nthreads threads.
void apply_packed(const OCIO::ConstCPUProcessorRcPtr& cpu, std::vector<float>& rgb, int nthreads)
{
    if (!cpu || cpu->isNoOp() || rgb.empty())
        return;
    const long npix = static_cast<long>(rgb.size() / 3);
    const long nchunks = (npix + kChunkPixels - 1) / kChunkPixels;
    float* base = rgb.data();
    auto run = [&](long c0, long c1) {
        for (long c = c0; c < c1; ++c) {
            const long p0 = c * kChunkPixels;
            const long n = std::min(kChunkPixels, npix - p0);
            OCIO::PackedImageDesc desc(base + 3 * p0, n, 1, 3);
            cpu->apply(desc);
        }
    };
    if (nchunks <= 1 || nthreads == 1 || nchunks > static_cast<long>(std::numeric_limits<int>::max())) {
        run(0, nchunks);
        return;
    }
    parallel_for(static_cast<int>(nchunks), 1, nthreads, [&](int b, int e) { run(b, e); });  // a chunk: 16 K pixels
}

Status check_rgb(const std::vector<float>& rgb)
{
    if (rgb.size() % 3 != 0)
        return Status::Error("colour conversion needs interleaved RGB: " + std::to_string(rgb.size()) +
                             " floats is not a multiple of 3");
    return Status::OK();
}

}  // namespace

ColorPipeline::ColorPipeline() = default;

std::string ColorPipeline::bundled_config_path()
{
    try {
        for (const auto& c : bundled_candidates())
            if (is_regular_file(c))
                return absolute_path(c);
    } catch (const std::exception&) {
    }
    return {};
}

Status ColorPipeline::create(ColorPipeline& out, const std::string& config_path)
{
    std::string path, source;
    try {
        if (!config_path.empty()) {
            path = config_path;
            source = "argument";
        } else if (const char* env = std::getenv("OCIO"); env && env[0] != '\0') {
            path = env;
            source = "$OCIO";
        } else {
            path = bundled_config_path();
            source = "bundled";
            if (path.empty())
                return Status::Error("no OCIO config: none given, $OCIO not set, and the bundled config is "
                                     "not at any of " +
                                     join(bundled_candidates()));
        }
        if (!is_regular_file(path))
            return Status::Error(path + ": OCIO config not found" +
                                 (source == "$OCIO" ? std::string(" (from $OCIO)") : std::string()));
        path = absolute_path(path);

        auto impl = std::make_shared<Impl>();
        impl->config = OCIO::Config::CreateFromFile(path.c_str());
        impl->config->validate();
        impl->path = path;
        impl->source = source;
        out.impl_ = std::move(impl);
        return Status::OK();
    } catch (const std::exception& e) {
        return Status::Error(path + ": invalid OCIO config: " + e.what());
    } catch (...) {
        return Status::Error(path + ": invalid OCIO config: unknown error");
    }
}

bool ColorPipeline::valid() const { return impl_ != nullptr; }

const std::string& ColorPipeline::config_path() const
{
    static const std::string empty;
    return impl_ ? impl_->path : empty;
}

const std::string& ColorPipeline::config_source() const
{
    static const std::string empty;
    return impl_ ? impl_->source : empty;
}

std::vector<std::string> ColorPipeline::colorspace_names() const
{
    if (!impl_)
        return {};
    try {
        return impl_->names();
    } catch (const std::exception&) {
        return {};
    }
}

std::vector<std::string> ColorPipeline::role_names() const
{
    if (!impl_)
        return {};
    try {
        return impl_->roles();
    } catch (const std::exception&) {
        return {};
    }
}

bool ColorPipeline::has_colorspace(const std::string& name) const
{
    if (!impl_)
        return false;
    try {
        return !impl_->canonical(name).empty();
    } catch (const std::exception&) {
        return false;
    }
}

Status ColorPipeline::resolve(const std::string& name, std::string& canonical) const
{
    if (!impl_)
        return Status::Error("colour pipeline not created (no OCIO config loaded)");
    try {
        std::string c = impl_->canonical(name);
        if (c.empty())
            return impl_->unknown(name);
        canonical = std::move(c);
        return Status::OK();
    } catch (const std::exception& e) {
        return Status::Error(impl_->path + ": colourspace '" + name + "': " + e.what());
    }
}

bool ColorPipeline::is_data(const std::string& name) const
{
    if (!impl_)
        return false;
    try {
        const std::string c = impl_->canonical(name);
        return !c.empty() && impl_->data(c);
    } catch (const std::exception&) {
        return false;
    }
}

Status ColorPipeline::convert(std::vector<float>& rgb, const std::string& from, const std::string& to,
                              int nthreads) const
{
    if (!impl_)
        return Status::Error("colour pipeline not created (no OCIO config loaded)");
    if (Status s = check_rgb(rgb); !s)
        return s;
    std::string src, dst;
    if (Status s = resolve(from, src); !s)
        return s;
    if (Status s = resolve(to, dst); !s)
        return s;
    try {
        // Data is never colour-converted (OCIO does the same; short-cut to be bit-exact).
        if (src == dst || impl_->data(src) || impl_->data(dst))
            return Status::OK();
        auto cpu = impl_->processor("cs\n" + src + "\n" + dst, [&] {
            return impl_->config->getProcessor(src.c_str(), dst.c_str());
        });
        apply_packed(cpu, rgb, nthreads);
        return Status::OK();
    } catch (const std::exception& e) {
        return Status::Error(impl_->path + ": converting '" + src + "' to '" + dst + "': " + e.what());
    } catch (...) {
        return Status::Error(impl_->path + ": converting '" + src + "' to '" + dst + "': unknown error");
    }
}

std::string ColorPipeline::default_display() const
{
    if (!impl_)
        return {};
    try {
        const char* d = impl_->config->getDefaultDisplay();
        return d ? std::string(d) : std::string();
    } catch (const std::exception&) {
        return {};
    }
}

std::string ColorPipeline::default_view(const std::string& display) const
{
    if (!impl_)
        return {};
    try {
        const std::string d = display.empty() ? default_display() : display;
        const char* v = impl_->config->getDefaultView(d.c_str());
        return v ? std::string(v) : std::string();
    } catch (const std::exception&) {
        return {};
    }
}

Status ColorPipeline::to_display(std::vector<float>& rgb, const std::string& working_space,
                                 const std::string& display, const std::string& view, int nthreads) const
{
    if (!impl_)
        return Status::Error("colour pipeline not created (no OCIO config loaded)");
    if (Status s = check_rgb(rgb); !s)
        return s;
    std::string src;
    if (Status s = resolve(working_space, src); !s)
        return s;
    try {
        const OCIO::ConstConfigRcPtr& cfg = impl_->config;
        const std::string d = display.empty() ? default_display() : display;
        std::vector<std::string> displays;
        for (int i = 0; i < cfg->getNumDisplays(); ++i)
            displays.emplace_back(cfg->getDisplay(i));
        if (std::find(displays.begin(), displays.end(), d) == displays.end())
            return Status::Error("unknown display '" + d + "' in " + impl_->path + " (valid: " + join(displays) +
                                 ")");
        const std::string v = view.empty() ? default_view(d) : view;
        std::vector<std::string> views;
        for (int i = 0; i < cfg->getNumViews(d.c_str()); ++i)
            views.emplace_back(cfg->getView(d.c_str(), i));
        if (std::find(views.begin(), views.end(), v) == views.end())
            return Status::Error("unknown view '" + v + "' of display '" + d + "' in " + impl_->path +
                                 " (valid: " + join(views) + ")");
        auto cpu = impl_->processor("dv\n" + src + "\n" + d + "\n" + v, [&] {
            OCIO::DisplayViewTransformRcPtr t = OCIO::DisplayViewTransform::Create();
            t->setSrc(src.c_str());
            t->setDisplay(d.c_str());
            t->setView(v.c_str());
            return cfg->getProcessor(t);
        });
        apply_packed(cpu, rgb, nthreads);
        return Status::OK();
    } catch (const std::exception& e) {
        return Status::Error(impl_->path + ": '" + src + "' to display '" + display + "', view '" + view +
                             "': " + e.what());
    } catch (...) {
        return Status::Error(impl_->path + ": '" + src + "' to display: unknown error");
    }
}

std::string ColorPipeline::colorspace_from_file_rules(const std::string& path) const
{
    if (!impl_ || path.empty())
        return {};
    try {
        const OCIO::ConstConfigRcPtr& cfg = impl_->config;
        if (cfg->filepathOnlyMatchesDefaultRule(path.c_str()))
            return {};
        const char* cs = cfg->getColorSpaceFromFilepath(path.c_str());
        return cs ? impl_->canonical(cs) : std::string();
    } catch (const std::exception&) {
        return {};
    }
}

std::string default_colorspace_for_file(const ColorPipeline& pipeline, const std::string& path, bool is_float,
                                        const std::string& file_colorspace_attr)
{
    if (!pipeline.valid())
        return {};
    std::string c;
    // 1. the file's own metadata, when the config knows it.
    if (!file_colorspace_attr.empty() && pipeline.resolve(file_colorspace_attr, c))
        return c;
    // 2. a specific file rule of the config (not its catch-all Default rule).
    c = pipeline.colorspace_from_file_rules(path);
    if (!c.empty())
        return c;
    // 3. integer files are sRGB-encoded textures (names used by ssdo's, OCIO's ACES and
    //    OIIO's configs), else any non-data space whose name says "srgb" and "texture".
    if (!is_float) {
        static const char* const kSrgb[] = {"srgb_texture", "sRGB - Texture", "srgb_tx",
                                            "Utility - sRGB - Texture", "Input - Generic - sRGB - Texture",
                                            "sRGB"};
        for (const char* name : kSrgb)
            if (pipeline.resolve(name, c) && !pipeline.is_data(c))
                return c;
        for (const auto& n : pipeline.colorspace_names()) {
            const std::string l = lower(n);
            if (l.find("srgb") != std::string::npos && l.find("texture") != std::string::npos &&
                !pipeline.is_data(n))
                return n;
        }
    }
    // 4. float files (or no sRGB texture space): scene-linear.
    if (pipeline.resolve("scene_linear", c))
        return c;
    return {};
}

}  // namespace ssdo
