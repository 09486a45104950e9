// SPDX-License-Identifier: Apache-2.0
// Writers: result EXR, preview PNG, arbitrary bytes — all through a temp file in the
// target's folder renamed over the target only when complete, so a crash, a full disk or
// a failed read of the pass-through input never leaves a half-written file under the
// target's name (and never destroys a previous good one).

#include <ssdo/color.h>
#include <ssdo/io.h>
#include <ssdo/version.h>

#include "core/guarded.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <exception>
#include <memory>

#ifdef _WIN32
#include <process.h>
#define SSDO_GETPID _getpid
#else
#include <unistd.h>
#define SSDO_GETPID getpid
#endif

namespace ssdo {

namespace fs = std::filesystem;

namespace {

std::string oiio_error_of(const std::string& e1)
{
    std::string e = e1.empty() ? OIIO::geterror() : e1;
    while (!e.empty() && (e.back() == '\n' || e.back() == ' '))
        e.pop_back();
    return e.empty() ? std::string("unknown OpenImageIO error") : e;
}

std::string lower(std::string s)
{
    for (char& c : s)
        c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// ".<name>.tmp-<pid>-<n><ext>" beside the target: same filesystem (rename is atomic), hidden,
// unique per process and call, and with the target's extension so OIIO picks the writer.
std::string temp_path_for(const std::string& target)
{
    static std::atomic<unsigned> counter{0};
    const fs::path t(target);
    const std::string stem = t.stem().string(), ext = t.extension().string();
    const std::string name = "." + stem + ".tmp-" + std::to_string(long(SSDO_GETPID())) + "-" +
                             std::to_string(counter.fetch_add(1)) + ext;
    return (t.parent_path() / name).string();
}

// Removes the temp file unless committed.
struct TempFile {
    std::string path;
    bool committed = false;
    explicit TempFile(std::string p) : path(std::move(p)) {}
    ~TempFile()
    {
        if (!committed) {
            std::error_code ec;
            fs::remove(path, ec);
        }
    }
    Status commit(const std::string& target)
    {
        std::error_code ec;
        fs::rename(path, target, ec);
        if (ec)
            return Status::Error(target + ": cannot move the finished file into place: " + ec.message());
        committed = true;
        return Status::OK();
    }
};

Status check_target_dir(const std::string& target)
{
    if (target.empty())
        return Status::Error("empty output path");
    fs::path dir = fs::path(target).parent_path();
    if (dir.empty())
        dir = ".";
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return Status::Error(target + ": the folder " + dir.string() + " does not exist");
    if (fs::is_directory(target, ec))
        return Status::Error(target + ": is a directory");
    return Status::OK();
}

bool same_file(const std::string& a, const std::string& b)
{
    std::error_code ec;
    if (fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec) && !ec)
        return true;
    ec.clear();
    return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec) && !ec;
}

bool valid_compression(const std::string& c)
{
    const std::string base = lower(c.substr(0, c.find(':')));
    static const char* known[] = {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"};
    for (const char* k : known)
        if (base == k)
            return c.find(':') == std::string::npos || c.find(':') + 1 < c.size();
    return false;
}

struct Layer {
    std::vector<std::string> names;
    const std::vector<float>* data;
};

std::vector<Layer> result_layers(const Result& r)
{
    std::vector<Layer> out;
    if (!r.ao.empty())
        out.push_back({{"SSAO.Y"}, &r.ao});
    if (!r.direct.empty())
        out.push_back({{"SSDO_direct.R", "SSDO_direct.G", "SSDO_direct.B"}, &r.direct});
    if (!r.indirect.empty())
        out.push_back({{"SSDO_indirect.R", "SSDO_indirect.G", "SSDO_indirect.B"}, &r.indirect});
    if (!r.beauty.empty())
        out.push_back({{"SSDO_beauty.R", "SSDO_beauty.G", "SSDO_beauty.B"}, &r.beauty});
    if (!r.bent.empty())
        out.push_back({{"SSDO_bent.X", "SSDO_bent.Y", "SSDO_bent.Z"}, &r.bent});
    return out;
}

Status check_result(const Result& r)
{
    if (r.width <= 0 || r.height <= 0)
        return Status::Error("result has an empty size");
    const size_t n = size_t(r.width) * size_t(r.height);
    for (const Layer& l : result_layers(r))
        if (l.data->size() != n * l.names.size())
            return Status::Error("result layer " + l.names[0].substr(0, l.names[0].find('.')) +
                                 " has the wrong size (" + std::to_string(l.data->size()) + " floats for " +
                                 std::to_string(r.width) + "x" + std::to_string(r.height) + "x" +
                                 std::to_string(l.names.size()) + ")");
    return Status::OK();
}

// Header attributes that describe the input file's storage, not its content: OIIO and
// OpenEXR regenerate them for the output.
bool storage_attribute(const std::string& name)
{
    const std::string l = lower(name);
    return l.compare(0, 5, "oiio:") == 0 || l.compare(0, 8, "openexr:") == 0 || l == "compression" ||
           l == "name" || l == "type" || l == "version" || l == "chunkcount" || l == "tiles" ||
           l.compare(0, 5, "ssdo/") == 0;
}

Status write_result_impl(const std::string& out_path, const Result& result, const std::string& in_path,
                         const WriteOptions& opt)
{
    if (Status s = check_result(result); !s)
        return s.with_context(out_path);
    if (lower(fs::path(out_path).extension().string()) != ".exr")
        return Status::Error(out_path + ": the output must be an OpenEXR file (.exr)");
    if (Status s = check_target_dir(out_path); !s)
        return s;
    if (!in_path.empty() && !opt.allow_overwrite_input && same_file(out_path, in_path))
        return Status::Error(out_path + ": refusing to overwrite the input file (write elsewhere, or allow "
                                        "in-place writing explicitly)");
    if (!valid_compression(opt.compression))
        return Status::Error(out_path + ": unknown EXR compression '" + opt.compression +
                             "' (none, rle, zips, zip, piz, pxr24, b44, b44a, dwaa, dwab)");
    const std::vector<Layer> layers = result_layers(result);
    const int W = result.width, H = result.height;

    // ---- input header: windows, channels to pass through, metadata ---------------------
    std::unique_ptr<OIIO::ImageInput> in;
    OIIO::ImageSpec ispec;
    std::vector<int> pass;  // input channel indices copied
    if (!in_path.empty()) {
        in = OIIO::ImageInput::open(in_path);
        if (!in)
            return Status::Error(in_path + ": cannot open: " + oiio_error_of(""));
        ispec = in->spec();  // first part
        if (ispec.deep)
            return Status::Error(in_path + ": the first part is deep; cannot pass its channels through");
        if (ispec.width != W || ispec.height != H)
            return Status::Error(in_path + ": data window " + std::to_string(ispec.width) + "x" +
                                 std::to_string(ispec.height) + " differs from the result's " + std::to_string(W) +
                                 "x" + std::to_string(H));
        if (opt.pass_through)
            for (int c = 0; c < ispec.nchannels; ++c) {
                // Channels the result replaces (re-running on ssdo's own output) are dropped.
                bool replaced = false;
                for (const Layer& l : layers)
                    for (const auto& n : l.names)
                        replaced = replaced || n == ispec.channelnames[size_t(c)];
                if (!replaced)
                    pass.push_back(c);
            }
    }

    OIIO::ImageSpec os(W, H, 0, OIIO::TypeFloat);
    if (in) {
        os.x = ispec.x, os.y = ispec.y;
        os.full_x = ispec.full_x, os.full_y = ispec.full_y;
        os.full_width = ispec.full_width, os.full_height = ispec.full_height;
        for (const auto& a : ispec.extra_attribs)
            if (!storage_attribute(a.name().string()))
                os.extra_attribs.push_back(a);
    }
    const OIIO::TypeDesc newfmt = opt.half ? OIIO::TypeHalf : OIIO::TypeFloat;
    for (int c : pass) {
        os.channelnames.push_back(ispec.channelnames[size_t(c)]);
        os.channelformats.push_back(ispec.channelformat(c));  // native type kept
    }
    for (const Layer& l : layers)
        for (const auto& n : l.names) {
            os.channelnames.push_back(n);
            os.channelformats.push_back(newfmt);
        }
    os.nchannels = int(os.channelnames.size());
    if (os.nchannels == 0)
        return Status::Error(out_path + ": nothing to write (no result layers and no input channels)");
    os.alpha_channel = -1;
    os.z_channel = -1;
    os.attribute("compression", opt.compression);
    os.attribute("ssdo/version", SSDO_VERSION_STRING);
    for (const auto& kv : opt.metadata)
        os.attribute(kv.first, kv.second);

    // ---- write through a temp file --------------------------------------------------------
    TempFile tmp(temp_path_for(out_path));
    auto out = OIIO::ImageOutput::create(tmp.path);
    if (!out)
        return Status::Error(out_path + ": no EXR writer: " + oiio_error_of(""));
    if (!out->open(tmp.path, os))
        return Status::Error(out_path + ": cannot create " + tmp.path + ": " + oiio_error_of(out->geterror()));

    const int nin = in ? ispec.nchannels : 0;
    const int nout = os.nchannels;
    // Tiled inputs cannot be read by scanline ranges: read them whole; scanline inputs
    // are streamed in bands, so memory stays at a band of the output.
    const bool whole = in && !pass.empty() && ispec.tile_width > 0;
    std::vector<float> inall;
    if (whole) {
        inall.resize(size_t(W) * size_t(H) * size_t(nin));
        if (!in->read_image(0, 0, 0, nin, OIIO::TypeFloat, inall.data()) || in->has_error())
            return Status::Error(in_path + ": reading the channels to pass through failed: " +
                                 oiio_error_of(in->geterror()));
    }
    const int band = 64;
    std::vector<float> inbuf, outbuf;
    for (int y0 = 0; y0 < H; y0 += band) {
        const int y1 = std::min(H, y0 + band);
        const size_t rows = size_t(y1 - y0);
        const float* src = nullptr;
        if (!pass.empty()) {
            if (whole) {
                src = inall.data() + size_t(y0) * size_t(W) * size_t(nin);
            } else {
                inbuf.resize(rows * size_t(W) * size_t(nin));
                if (!in->read_scanlines(0, 0, ispec.y + y0, ispec.y + y1, 0, 0, nin, OIIO::TypeFloat, inbuf.data()) ||
                    in->has_error())
                    return Status::Error(in_path + ": reading the channels to pass through failed: " +
                                         oiio_error_of(in->geterror()));
                src = inbuf.data();
            }
        }
        outbuf.resize(rows * size_t(W) * size_t(nout));
        for (size_t r = 0; r < rows; ++r)
            for (int x = 0; x < W; ++x) {
                const size_t lp = r * size_t(W) + size_t(x);               // within band
                const size_t gp = (size_t(y0) + r) * size_t(W) + size_t(x);  // within image
                float* o = &outbuf[lp * size_t(nout)];
                int k = 0;
                for (int c : pass)
                    o[k++] = src[lp * size_t(nin) + size_t(c)];
                for (const Layer& l : layers) {
                    const size_t nc = l.names.size();
                    for (size_t c = 0; c < nc; ++c)
                        o[k++] = (*l.data)[gp * nc + c];
                }
            }
        if (!out->write_scanlines(os.y + y0, os.y + y1, 0, OIIO::TypeFloat, outbuf.data()))
            return Status::Error(out_path + ": writing failed: " + oiio_error_of(out->geterror()));
    }
    if (!out->close())
        return Status::Error(out_path + ": writing failed: " + oiio_error_of(out->geterror()));
    out.reset();
    if (in)
        in->close();
    return tmp.commit(out_path);
}

float srgb_oetf(float v)
{
    if (!(v > 0))
        return 0;
    v = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
    return std::min(v, 1.0f);
}

Status write_preview_impl(const std::string& png_path, const Result& result, const std::string& layer,
                          float exposure, const ColorPipeline* color, const std::string& working_space)
{
    if (Status s = check_result(result); !s)
        return s.with_context(png_path);
    if (Status s = check_target_dir(png_path); !s)
        return s;
    const std::vector<float>* data = nullptr;
    int nc = 3;
    if (layer == "SSAO")
        data = &result.ao, nc = 1;
    else if (layer == "SSDO_direct")
        data = &result.direct;
    else if (layer == "SSDO_indirect")
        data = &result.indirect;
    else if (layer == "SSDO_beauty")
        data = &result.beauty;
    else if (layer == "SSDO_bent")
        data = &result.bent;
    else
        return Status::Error(png_path + ": unknown preview layer '" + layer +
                             "' (SSAO, SSDO_direct, SSDO_indirect, SSDO_beauty, SSDO_bent)");
    if (data->empty())
        return Status::Error(png_path + ": layer " + layer + " was not computed");
    const size_t n = size_t(result.width) * size_t(result.height);
    std::vector<unsigned char> px(n * size_t(nc));
    const float gain = std::exp2(exposure);
    const bool is_colour = layer != "SSAO" && layer != "SSDO_bent";
    std::vector<float> shown;
    if (is_colour && color && color->valid()) {
        // Through the config's display and view, as a compositor would look at it.
        shown = *data;
        for (float& v : shown)
            v = std::isfinite(v) ? v * gain : 0.0f;
        if (Status st = color->to_display(shown, working_space); !st)
            return st.with_context(png_path);
        data = &shown;
    }
    for (size_t i = 0; i < n * size_t(nc); ++i) {
        float v = (*data)[i];
        if (layer == "SSAO")
            v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;  // visibility: data, shown as is
        else if (layer == "SSDO_bent")
            v = std::isfinite(v) ? std::clamp(v * 0.5f + 0.5f, 0.0f, 1.0f) : 0.0f;
        else if (!shown.empty())
            v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
        else
            v = srgb_oetf(std::isfinite(v) ? v * gain : 0.0f);
        px[i] = static_cast<unsigned char>(std::lround(v * 255.0f));
    }
    OIIO::ImageSpec spec(result.width, result.height, nc, OIIO::TypeUInt8);
    spec.attribute("Software", std::string("ssdo ") + SSDO_VERSION_STRING);
    TempFile tmp(temp_path_for(png_path));
    auto out = OIIO::ImageOutput::create(tmp.path);
    if (!out)
        return Status::Error(png_path + ": no image writer for this file type: " + oiio_error_of(""));
    if (!out->open(tmp.path, spec) || !out->write_image(OIIO::TypeUInt8, px.data()) || !out->close())
        return Status::Error(png_path + ": writing failed: " + oiio_error_of(out->geterror()));
    out.reset();
    return tmp.commit(png_path);
}

Status write_bytes_impl(const std::string& path, const std::string& bytes)
{
    if (Status s = check_target_dir(path); !s)
        return s;
    TempFile tmp(temp_path_for(path));
    std::FILE* f = std::fopen(tmp.path.c_str(), "wb");
    if (!f)
        return Status::Error(path + ": cannot create " + tmp.path);
    bool ok = bytes.empty() || std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    ok = std::fflush(f) == 0 && ok;
#ifndef _WIN32
    // Durable before the rename makes it visible under the real name.
    ok = ::fsync(fileno(f)) == 0 && ok;
#endif
    ok = std::fclose(f) == 0 && ok;
    if (!ok)
        return Status::Error(path + ": writing failed (disk full?)");
    return tmp.commit(path);
}

}  // namespace

Status write_result(const std::string& output_path, const Result& result, const std::string& input_path,
                    const WriteOptions& options)
{
    return detail::guarded(output_path, "writing",
                           [&] { return write_result_impl(output_path, result, input_path, options); });
}

Status write_preview(const std::string& png_path, const Result& result, const std::string& layer, float exposure,
                     const ColorPipeline* color, const std::string& working_space)
{
    return detail::guarded(png_path, "writing",
                           [&] { return write_preview_impl(png_path, result, layer, exposure, color, working_space); });
}

Status write_file_atomically(const std::string& path, const std::string& bytes)
{
    return detail::guarded(path, "writing", [&] { return write_bytes_impl(path, bytes); });
}

}  // namespace ssdo
