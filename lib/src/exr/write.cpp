// SPDX-License-Identifier: Apache-2.0
// Writers: result EXR, preview PNG, arbitrary bytes — all through a temp file in the
// target's folder renamed over the target only when complete, so a crash, a full disk or
// a failed read of the pass-through input never leaves a half-written file under the
// target's name (and never destroys a previous good one).

#include <ssdo/color.h>
#include <ssdo/io.h>
#include <ssdo/version.h>

#include "core/guarded.h"

#include "exr/check.h"
#include "exr/zip_part.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepScanLineInputPart.h>
#include <OpenEXR/ImfDeepScanLineOutputPart.h>
#include <OpenEXR/ImfDeepTiledInputPart.h>
#include <OpenEXR/ImfDeepTiledOutputPart.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfTiledInputPart.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTiledOutputPart.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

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

// The single-part layout: one part holding the input's first part's channels (decoded and
// re-encoded, in bands) and the result layers.
Status write_single_part(const std::string& out_path, const Result& result, const std::string& in_path,
                         const WriteOptions& opt)
{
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
        for (const auto& a : ispec.extra_attribs) {
            if (storage_attribute(a.name().string()))
                continue;
            // OIIO's EXR reader reports V-Ray's cameraTransform (camera to world) as
            // "worldtocamera", which its writer would store as OpenEXR's worldToCamera (world
            // to camera): the name it came with is kept (docs/conventions.md).
            if (a.name() == "worldtocamera")
                os.extra_attribs.emplace_back("cameraTransform", a.type(), 1, a.data());
            else
                os.extra_attribs.push_back(a);
        }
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

// ---- the parts layout -------------------------------------------------------------------
// Part 0 "ssdo" holds the result layers; every part of the input follows as it is, its
// compressed chunks copied byte for byte (OpenEXR's copyPixels: nothing decoded or
// re-encoded). Pass-through is then bit-exact whatever the input's compression (a lossy
// DWAA/B44 pass is not degraded again by each run), keeps every part of a multi-part
// input, and costs a file copy instead of a decode and an encode of every channel, which
// is most of a plain run's time (tests/bench/end_to_end.sh; docs/performance.md).

constexpr const char* kResultPart = "ssdo";

// A part's type; a single-part file may leave it out (its version flags say tiled or not).
std::string part_type(const Imf::Header& h)
{
    return h.hasType() ? h.type() : h.hasTileDescription() ? Imf::TILEDIMAGE : Imf::SCANLINEIMAGE;
}

// "zip", "zip:4", "dwaa:45" → the compression and its level (valid_compression() passed).
Imf::Compression exr_compression(const std::string& c, Imf::Header& h)
{
    const size_t colon = c.find(':');
    const std::string base = lower(c.substr(0, colon));
    static const std::pair<const char*, Imf::Compression> table[] = {
        {"none", Imf::NO_COMPRESSION}, {"rle", Imf::RLE_COMPRESSION},     {"zips", Imf::ZIPS_COMPRESSION},
        {"zip", Imf::ZIP_COMPRESSION}, {"piz", Imf::PIZ_COMPRESSION},     {"pxr24", Imf::PXR24_COMPRESSION},
        {"b44", Imf::B44_COMPRESSION}, {"b44a", Imf::B44A_COMPRESSION},   {"dwaa", Imf::DWAA_COMPRESSION},
        {"dwab", Imf::DWAB_COMPRESSION}};
    Imf::Compression out = Imf::ZIP_COMPRESSION;
    for (const auto& t : table)
        if (base == t.first)
            out = t.second;
    if (colon != std::string::npos) {
        const double level = std::atof(c.c_str() + colon + 1);
        if (out == Imf::ZIP_COMPRESSION || out == Imf::ZIPS_COMPRESSION)
            h.zipCompressionLevel() = std::clamp(int(level), 1, 9);
        else if (out == Imf::DWAA_COMPRESSION || out == Imf::DWAB_COMPRESSION)
            h.dwaCompressionLevel() = float(std::max(0.0, level));
    }
    return out;
}

// Header attributes of the input's first part that are its storage, not its content (the
// result part has its own), or that OpenEXR writes itself.
bool exr_storage_attribute(const std::string& name)
{
    static const char* storage[] = {"channels", "compression", "dataWindow", "displayWindow", "lineOrder",
                                    "name",     "type",        "tiles",      "chunkCount",    "version",
                                    "maxSamplesPerPixel"};
    for (const char* s : storage)
        if (name == s)
            return true;
    return name.compare(0, 5, "ssdo/") == 0;
}

// OpenEXR's deep copyPixels sizes its buffer from each chunk's declared sample-count and
// data sizes (64-bit, from the file) before it reads a byte: a damaged or hostile chunk
// could make it allocate and zero gigabytes. Every declared size is asked first (the same
// raw-data call with no buffer only reports the size) and must fit in the file.
Status check_deep_chunks(Imf::MultiPartInputFile& in, int p, const std::string& type, const std::string& in_path)
{
    std::error_code ec;
    const std::uint64_t file_bytes = std::uint64_t(fs::file_size(in_path, ec));
    if (ec)
        return Status::Error(in_path + ": cannot stat: " + ec.message());
    auto too_big = [&](std::uint64_t need, const std::string& where) {
        return Status::Error(in_path + ": part " + std::to_string(p) + " " + where + " declares " +
                             std::to_string(need) + " bytes, more than the file's " + std::to_string(file_bytes) +
                             "; cannot pass it through");
    };
    if (type == Imf::DEEPSCANLINE) {
        Imf::DeepScanLineInputPart ip(in, p);
        const Imath::Box2i dw = ip.header().dataWindow();
        for (int y = dw.min.y; y <= dw.max.y; ++y) {  // per line: a chunk's lines report the same size
            std::uint64_t need = 0;
            ip.rawPixelData(y, nullptr, need);
            if (need > file_bytes)
                return too_big(need, "line " + std::to_string(y));
        }
    } else {
        Imf::DeepTiledInputPart ip(in, p);
        for (int ly = 0; ly < ip.numYLevels(); ++ly)
            for (int lx = 0; lx < ip.numXLevels(); ++lx) {
                if (!ip.isValidLevel(lx, ly))
                    continue;
                for (int ty = 0; ty < ip.numYTiles(ly); ++ty)
                    for (int tx = 0; tx < ip.numXTiles(lx); ++tx) {
                        int dx = tx, dy = ty, llx = lx, lly = ly;
                        std::uint64_t need = 0;
                        ip.rawTileData(dx, dy, llx, lly, nullptr, need);
                        if (need > file_bytes)
                            return too_big(need, "tile " + std::to_string(tx) + "," + std::to_string(ty));
                    }
            }
    }
    return Status::OK();
}

// Copies input part `p` into output part `part` chunk by chunk (its headers match).
Status copy_part(Imf::MultiPartOutputFile& out, int part, Imf::MultiPartInputFile& in, int p,
                 const std::string& in_path)
{
    const Imf::Header& h = in.header(p);
    const std::string type = part_type(h);
    try {
        if (type == Imf::SCANLINEIMAGE) {
            Imf::InputPart ip(in, p);
            Imf::OutputPart(out, part).copyPixels(ip);
        } else if (type == Imf::TILEDIMAGE) {
            Imf::TiledInputPart ip(in, p);
            Imf::TiledOutputPart(out, part).copyPixels(ip);
        } else if (type == Imf::DEEPSCANLINE) {
            if (Status st = check_deep_chunks(in, p, type, in_path); !st)
                return st;
            Imf::DeepScanLineInputPart ip(in, p);
            Imf::DeepScanLineOutputPart(out, part).copyPixels(ip);
        } else if (type == Imf::DEEPTILE) {
            if (Status st = check_deep_chunks(in, p, type, in_path); !st)
                return st;
            Imf::DeepTiledInputPart ip(in, p);
            Imf::DeepTiledOutputPart(out, part).copyPixels(ip);
        } else {
            return Status::Error(in_path + ": part " + std::to_string(p) + " has the unknown type '" + type +
                                 "'; cannot pass it through");
        }
    } catch (const std::exception& e) {  // a truncated or damaged chunk: say it is the input's
        return Status::Error(in_path + ": reading the channels to pass through failed (part " + std::to_string(p) +
                             (h.hasName() ? " '" + h.name() + "'" : std::string()) + "): " + e.what());
    }
    return Status::OK();
}

// OpenEXR's thread pool, which compresses the result part's chunks, sized from OIIO's
// "exr_threads" attribute (0: every core; -1: none) as OIIO's own OpenEXR writer and its
// classic reader do when they open a file. Since read_frame opens files with OIIO's core
// reader, which does not, nothing else may have sized it: an unsized pool writes serially.
int size_exr_thread_pool()
{
    static std::mutex lock;
    std::lock_guard<std::mutex> guard(lock);
    int n = 0;
    OIIO::getattribute("exr_threads", n);
    n = n == 0 ? std::max(1, int(std::thread::hardware_concurrency())) : std::max(0, n);
    if (Imf::globalThreadCount() != n)
        Imf::setGlobalThreadCount(n);
    return n;
}

Status write_parts(const std::string& out_path, const Result& result, const std::string& in_path,
                   const WriteOptions& opt)
{
    const std::vector<Layer> layers = result_layers(result);
    const int W = result.width, H = result.height;

    std::unique_ptr<Imf::MultiPartInputFile> in;
    std::vector<int> copied;  // input parts carried over
    Imath::Box2i data_window(Imath::V2i(0, 0), Imath::V2i(W - 1, H - 1)), display_window = data_window;
    if (!in_path.empty()) {
        // The headers are walked first (as read_frame() does) so that OpenEXR never follows
        // a lying size into a huge allocation, whoever calls us with whatever file.
        if (Status s = io::check_exr_headers(in_path, ReadOptions{}); !s)
            return s;
        in = std::make_unique<Imf::MultiPartInputFile>(in_path.c_str());
        const Imf::Header& h0 = in->header(0);
        data_window = h0.dataWindow();
        display_window = h0.displayWindow();
        const int iw = data_window.max.x - data_window.min.x + 1, ih = data_window.max.y - data_window.min.y + 1;
        if (iw != W || ih != H)
            return Status::Error(in_path + ": data window " + std::to_string(iw) + "x" + std::to_string(ih) +
                                 " differs from the result's " + std::to_string(W) + "x" + std::to_string(H));
        if (opt.pass_through)
            for (int p = 0; p < in->parts(); ++p)
                // An earlier run's result part is what this result replaces.
                if (!(in->header(p).hasName() && in->header(p).name() == kResultPart))
                    copied.push_back(p);
    }

    // ---- the result part
    std::vector<Imf::Header> headers;
    Imf::Header rh(display_window, data_window);
    if (in)
        for (auto it = in->header(0).begin(); it != in->header(0).end(); ++it)
            if (!exr_storage_attribute(it.name()))
                rh.insert(it.name(), it.attribute());
    rh.compression() = exr_compression(opt.compression, rh);
    const Imf::PixelType newtype = opt.half ? Imf::HALF : Imf::FLOAT;
    for (const Layer& l : layers)
        for (const auto& n : l.names)
            rh.channels().insert(n, Imf::Channel(newtype));
    rh.insert("ssdo/version", Imf::StringAttribute(SSDO_VERSION_STRING));
    for (const auto& kv : opt.metadata)
        rh.insert(kv.first, Imf::StringAttribute(kv.second));
    if (layers.empty() && copied.empty())
        return Status::Error(out_path + ": nothing to write (no result layers and no input channels)");
    const bool result_part = !layers.empty();
    if (result_part) {
        rh.setName(kResultPart);
        rh.setType(Imf::SCANLINEIMAGE);
        headers.push_back(rh);
    }

    // ---- the input's parts, headers as they are (a part needs a unique name in a
    // multi-part file: an unnamed single part becomes "rgba", or "rgba_<n>")
    auto taken = [&headers](const std::string& name) {
        return std::any_of(headers.begin(), headers.end(), [&](const Imf::Header& o) { return o.name() == name; });
    };
    for (int p : copied) {
        Imf::Header h = in->header(size_t(p));
        h.setType(part_type(h));
        const std::string base = h.hasName() ? h.name() : std::string("rgba");
        std::string name = base;
        for (int k = 2; taken(name); ++k)
            name = base + "_" + std::to_string(k);
        h.setName(name);
        if (!result_part && headers.empty())  // the metadata goes on the first part then
            for (auto it = rh.begin(); it != rh.end(); ++it)
                if (std::string(it.name()).compare(0, 5, "ssdo/") == 0)
                    h.insert(it.name(), it.attribute());
        headers.push_back(h);
    }

    const int nthreads = size_exr_thread_pool();
    TempFile tmp(temp_path_for(out_path));
    {
        Imf::MultiPartOutputFile out(tmp.path.c_str(), headers.data(), int(headers.size()));
        int part = 0;
        if (result_part && exr::zip_part_supported(headers[0])) {
            // ZIP / ZIPS (the default): the chunks compressed by libdeflate on every
            // thread, then copied into the part as they are (exr/zip_part.h).
            std::vector<exr::ChannelSource> sources;
            for (const Layer& l : layers)
                for (size_t c = 0; c < l.names.size(); ++c)
                    sources.push_back({l.names[c], l.data->data() + c, l.names.size()});
            const std::string bytes = exr::zip_part_file(headers[0], sources, std::max(1, nthreads));
            exr::MemoryIStream is(bytes);
            Imf::MultiPartInputFile mem(is, 0);
            Imf::InputPart ip(mem, 0);
            Imf::OutputPart(out, part++).copyPixels(ip);
        } else if (result_part) {
            // One writePixels over the whole window: OpenEXR's thread pool compresses every
            // chunk in parallel; the slices read the layers where they are (no interleaved copy).
            // OpenEXR converts types when reading only: half layers are converted here.
            Imf::OutputPart op(out, part++);
            Imf::FrameBuffer fb;
            std::vector<std::vector<Imath::half>> halves;
            for (const Layer& l : layers) {
                const size_t nc = l.names.size();
                const char* base = reinterpret_cast<const char*>(l.data->data());
                size_t elem = sizeof(float);
                if (opt.half) {
                    halves.emplace_back(l.data->begin(), l.data->end());
                    base = reinterpret_cast<const char*>(halves.back().data());
                    elem = sizeof(Imath::half);
                }
                for (size_t c = 0; c < nc; ++c)
                    fb.insert(l.names[c], Imf::Slice::Make(newtype, base + c * elem, data_window, nc * elem,
                                                           size_t(W) * nc * elem));
            }
            op.setFrameBuffer(fb);
            op.writePixels(H);
        }
        for (int p : copied)
            if (Status st = copy_part(out, part++, *in, p, in_path); !st)
                return st;
    }  // the destructor writes the offset tables (and cannot report a failure: checked below)
    if (Status s = io::check_exr_headers(tmp.path, ReadOptions{}); !s)
        return Status::Error(out_path + ": the file written is not complete: " + s.message());
    return tmp.commit(out_path);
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
    // An input that is not OpenEXR has no parts to copy: its channels are re-encoded.
    if (opt.layout == WriteOptions::Layout::SinglePart || (!in_path.empty() && !io::is_exr_file(in_path)))
        return write_single_part(out_path, result, in_path, opt);
    return write_parts(out_path, result, in_path, opt);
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
