// SPDX-License-Identifier: Apache-2.0
// AovFile: a file's headers and the channels asked for → an AovImage (exr/read.h).

#include "exr/read.h"

#include "core/blocks.h"
#include "exr/check.h"
#include "exr/oiio_error.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cstdint>
#include <mutex>

namespace ssdo::exr {

namespace {

// One header attribute as plain data: strings (one value), and the numbers of integer,
// float and double attributes (matrices, vectors and arrays flattened in storage order).
AovAttribute attribute(const OIIO::ParamValue& a)
{
    AovAttribute out;
    out.name = a.name().string();
    const OIIO::TypeDesc t = a.type();
    const size_t count = size_t(a.nvalues()) * t.numelements() * t.aggregate;
    if (t == OIIO::TypeString && a.nvalues() == 1) {
        out.kind = AovAttribute::Kind::String;
        out.text = a.get_string();
    } else if (t.basetype == OIIO::TypeDesc::FLOAT) {
        out.kind = AovAttribute::Kind::Float;
        const float* f = static_cast<const float*>(a.data());
        out.numbers.assign(f, f + count);
    } else if (t.basetype == OIIO::TypeDesc::DOUBLE) {
        out.kind = AovAttribute::Kind::Double;
        const double* d = static_cast<const double*>(a.data());
        out.numbers.assign(d, d + count);
    } else if (t.basetype == OIIO::TypeDesc::INT32) {
        out.kind = AovAttribute::Kind::Int;
        const std::int32_t* d = static_cast<const std::int32_t*>(a.data());
        out.numbers.assign(d, d + count);
    } else if (t.basetype == OIIO::TypeDesc::UINT32) {
        out.kind = AovAttribute::Kind::Int;
        const std::uint32_t* d = static_cast<const std::uint32_t*>(a.data());
        out.numbers.assign(d, d + count);
    }
    return out;
}

std::string part_label(const AovPart& p, size_t index)
{
    return p.name.empty() ? std::to_string(index) : std::to_string(index) + " (\"" + p.name + "\")";
}

}  // namespace

namespace {

// Whether OIIO 2.4.7's OpenEXR-core reader may read this part: a compression whose core
// decoder gives the classic reader's bits (tested: exr/read_test.cpp; OpenEXR 3.1.5's core
// B44 decodes some blocks differently and its DWA reader fails on chunks the classic one
// reads), and chunks of at most 64 MiB decoded (16384 pixels × 32 lines × 128 bytes): the
// core reader holds a decoded chunk per thread, so a header declaring a huge window over a
// few bytes of data would make it allocate gigabytes before finding the data missing.
bool core_reads(const OIIO::ImageSpec& s)
{
    if (s.deep || s.depth > 1)
        return false;
    const std::string c = s.get_string_attribute("compression", "none");
    static const char* good[] = {"none", "rle", "zips", "zip", "piz", "pxr24"};
    const bool known = std::any_of(std::begin(good), std::end(good), [&](const char* g) { return c == g; });
    const std::int64_t lines = s.tile_width > 0 ? s.tile_height : c == "piz" || c == "pxr24" ? 32 : c == "zip" ? 16 : 1;
    const std::int64_t width = s.tile_width > 0 ? s.tile_width : s.width;
    return known && width * lines * std::int64_t(s.pixel_bytes()) <= (std::int64_t(1) << 26);
}

}  // namespace

std::unique_ptr<OIIO::ImageInput> open_input(const std::string& path, bool core_ok)
{
    // OIIO 2.4 picks its OpenEXR reader when an ImageInput is created, from the global
    // attribute "openexr:core" (there is no per-file hint). The classic reader opens the
    // file (headers only); when every part is one the core reader reads right
    // (core_reads), the file is opened again with the attribute set for that creation
    // only and put back, under a lock so that our own opens do not interleave (another
    // thread of the host creating an EXR reader in that window gets the core reader too:
    // the same pixels, read faster). The core reader decodes without OpenEXR 3.1's
    // byte-by-byte frame-buffer copy: about a fifth less CPU for read_frame
    // (docs/performance.md).
    static std::mutex lock;
    std::lock_guard<std::mutex> guard(lock);
    int before = 0;
    OIIO::getattribute("openexr:core", before);
    OIIO::attribute("openexr:core", 0);
    std::unique_ptr<OIIO::ImageInput> in = OIIO::ImageInput::open(path);
    bool core = core_ok && in && std::string(in->format_name()) == "openexr";
    for (int s = 0; core && s < 100000 && in->seek_subimage(s, 0); ++s)
        core = core_reads(in->spec());
    if (core) {
        in->geterror();  // the failed seek past the last part
        OIIO::attribute("openexr:core", 1);
        if (std::unique_ptr<OIIO::ImageInput> c = OIIO::ImageInput::open(path))
            in = std::move(c);
        else
            OIIO::geterror();  // the classic reader opened it: keep that one
    }
    if (in)
        in->seek_subimage(0, 0);
    OIIO::attribute("openexr:core", before);
    return in;
}

std::vector<ChannelRun> channel_runs(const std::vector<std::vector<int>>& needed)
{
    std::vector<ChannelRun> runs;
    for (size_t pi = 0; pi < needed.size(); ++pi)
        for (int c : needed[pi]) {
            if (!runs.empty() && runs.back().part == pi && c - runs.back().last <= 2)
                runs.back().last = c + 1;
            else
                runs.push_back({pi, c, c + 1});
        }
    return runs;
}

struct AovFile::Impl {
    std::string path;
    std::unique_ptr<OIIO::ImageInput> in;
    std::vector<OIIO::ImageSpec> specs;
};

AovFile::AovFile() : impl_(new Impl) {}
AovFile::~AovFile() = default;

Status AovFile::open(AovImage& dst, const std::string& path, const ReadOptions& opt)
{
    impl_->path = path;
    bool core_ok = false;
    if (Status s = io::check_exr_headers(path, opt, &core_ok); !s) return s;  // before OpenEXR believes a size
    impl_->in = open_input(path, core_ok);
    OIIO::ImageInput* in = impl_->in.get();
    if (!in)
        return Status::Error(path + ": cannot open: " + oiio_error(nullptr));
    dst.name = path;
    dst.parts.clear();
    for (int s = 0; s < 100000; ++s) {
        if (!in->seek_subimage(s, 0))
            break;
        const OIIO::ImageSpec& spec = in->spec();
        AovPart part;
        part.name = spec.get_string_attribute("oiio:subimagename", spec.get_string_attribute("name"));
        if (spec.nchannels > opt.max_channels || spec.nchannels < 0)
            return Status::Error(path + ": part " + part_label(part, size_t(s)) + " declares " +
                                 std::to_string(spec.nchannels) + " channels, more than the limit of " +
                                 std::to_string(opt.max_channels));
        part.x = spec.x, part.y = spec.y, part.width = spec.width, part.height = spec.height;
        part.full_x = spec.full_x, part.full_y = spec.full_y;
        part.full_width = spec.full_width, part.full_height = spec.full_height;
        part.depth = spec.depth;
        part.deep = spec.deep;
        part.channels.assign(spec.channelnames.begin(), spec.channelnames.end());
        part.channels.resize(size_t(spec.nchannels));
        for (const auto& a : spec.extra_attribs)
            part.attributes.push_back(attribute(a));
        part.planes.resize(size_t(spec.nchannels));
        impl_->specs.push_back(spec);
        dst.parts.push_back(std::move(part));
    }
    in->geterror();  // the failed seek past the last part is not an error
    return Status::OK();
}

// The reads. OpenEXR decompresses a whole chunk (16 or 32 scanlines, or a tile) with every
// channel in it whichever channels are asked for, so each separate read of a part decodes
// the part again (two runs cost two decodes: most of read_frame's time). Runs of a part are
// read in one call over their span when the unused channels in between are no more than
// the used ones: those only pass through the strip scratch (a few rows), never into a
// window-sized buffer, so the peak memory hardly moves. Runs further apart stay separate
// calls, made strip by strip one after the other, where OpenEXR's line buffers still hold
// the decoded chunks for the second call.
Status AovFile::read(AovImage& dst, const std::vector<std::vector<int>>& needed, int nthreads)
{
    OIIO::ImageInput* in = impl_->in.get();
    const std::string& path = impl_->path;
    const std::vector<ChannelRun> runs = channel_runs(needed);
    struct Read {
        size_t part;
        int first, last;  // channels [first, last)
        size_t run;       // its first run: the channels a failed read is reported under
        int used;         // channels of its runs
    };
    std::vector<Read> reads;
    for (size_t k = 0; k < runs.size(); ++k) {
        const ChannelRun& r = runs[k];
        const int used = r.last - r.first;
        if (!reads.empty() && reads.back().part == r.part &&
            r.last - reads.back().first <= 2 * (reads.back().used + used)) {
            reads.back().last = r.last;
            reads.back().used += used;
        } else {
            reads.push_back({r.part, r.first, r.last, k, used});
        }
    }
    // Strips: whole tile rows for tiled parts, ~64 rows (a multiple of every EXR scanline
    // block) for scanline ones, fewer for very wide windows.
    auto strip_rows = [&](const OIIO::ImageSpec& sp) {
        const int budget =
            int(std::max<std::int64_t>(1, std::min<std::int64_t>(64, (std::int64_t(1) << 22) / sp.width)));
        if (sp.tile_width > 0 && sp.tile_height > 0)
            return sp.tile_height * std::max(1, budget / sp.tile_height);
        return budget;
    };
    std::vector<float> scratch;
    // Channels that share one type in the file are read in it (OIIO's native read) and
    // converted here by OIIO's convert_pixel_values, as read_scanlines would convert them:
    // the same bits, without the ~64 MB chunk buffer read_scanlines allocates for every
    // call that converts (and a copy, for float). Mixed types go through read_scanlines.
    std::vector<unsigned char> native;
    auto read_rows = [&](const Read& rd, int r0, int r1, std::vector<float>& buf) {
        const OIIO::ImageSpec& sp = impl_->specs[rd.part];
        const int nc = rd.last - rd.first;
        const size_t values = size_t(r1 - r0) * size_t(sp.width) * size_t(nc);
        buf.resize(values);
        OIIO::TypeDesc type = sp.channelformat(rd.first);
        for (int c = rd.first + 1; c < rd.last; ++c)
            if (sp.channelformat(c) != type)
                type = OIIO::TypeUnknown;
        const bool convert = type != OIIO::TypeUnknown && type != OIIO::TypeFloat;
        if (convert)
            native.resize(values * type.size());
        void* data = convert ? static_cast<void*>(native.data()) : static_cast<void*>(buf.data());
        const OIIO::TypeDesc as = type == OIIO::TypeUnknown ? OIIO::TypeFloat : OIIO::TypeUnknown;
        bool ok;
        if (sp.tile_width > 0)
            ok = in->read_tiles(int(rd.part), 0, sp.x, sp.x + sp.width, sp.y + r0, sp.y + r1, sp.z,
                                sp.z + std::max(1, sp.depth), rd.first, rd.last, as, data);
        else
            ok = in->read_scanlines(int(rd.part), 0, sp.y + r0, sp.y + r1, sp.z, rd.first, rd.last, as, data);
        for (size_t k = 0; ok && convert && k < values && !in->has_error(); k += size_t(1) << 28) {
            const size_t n = std::min(values - k, size_t(1) << 28);  // convert_pixel_values counts in int
            ok = OIIO::convert_pixel_values(type, native.data() + k * type.size(), OIIO::TypeFloat, buf.data() + k,
                                            int(n));
        }
        if (!ok || in->has_error()) {
            const ChannelRun& run = runs[rd.run];
            const AovPart& p = dst.parts[run.part];
            return Status::Error(path + ": part " + part_label(p, run.part) + ": reading channels " +
                                 p.channels[size_t(run.first)] + " .. " + p.channels[size_t(run.last - 1)] +
                                 " (rows " + std::to_string(r0) + ".." + std::to_string(r1 - 1) +
                                 ") failed: " + oiio_error(in));
        }
        return Status::OK();
    };
    // The last strips are kept (a strip each) and used below rather than decoded again.
    std::vector<std::vector<float>> last_strip(reads.size());
    for (size_t g = 0; g < reads.size(); ++g) {
        const OIIO::ImageSpec& sp = impl_->specs[reads[g].part];
        const int rows = strip_rows(sp);
        const int last0 = ((sp.height - 1) / rows) * rows;
        if (Status s = read_rows(reads[g], last0, sp.height, last_strip[g]); !s)
            return s;
    }
    for (size_t pi = 0; pi < needed.size(); ++pi) {
        const size_t npix = size_t(dst.parts[pi].width) * size_t(dst.parts[pi].height);
        for (int c : needed[pi])
            dst.parts[pi].planes[size_t(c)].assign(npix, 0.0f);
    }
    // Rows [r0, r1) of read rd, in buf (nc channels per pixel) → the needed channels'
    // planes, on every core.
    auto scatter = [&](const Read& rd, int r0, int r1, const std::vector<float>& buf) {
        AovPart& part = dst.parts[rd.part];
        const size_t nc = size_t(rd.last - rd.first);
        const size_t base = size_t(r0) * size_t(part.width), n = size_t(r1 - r0) * size_t(part.width);
        detail::for_blocks(n, nthreads, [&](size_t b, size_t e) {
            for (int ci : needed[rd.part]) {
                if (ci < rd.first || ci >= rd.last)
                    continue;
                const float* src = buf.data() + (ci - rd.first);
                float* d = part.planes[size_t(ci)].data() + base;
                for (size_t i = b; i < e; ++i)
                    d[i] = src[i * nc];
            }
        });
    };
    for (size_t g0 = 0; g0 < reads.size();) {
        size_t g1 = g0;  // reads [g0, g1) are this part's
        while (g1 < reads.size() && reads[g1].part == reads[g0].part)
            ++g1;
        const OIIO::ImageSpec& sp = impl_->specs[reads[g0].part];
        const int rows = strip_rows(sp), H = sp.height;
        const int last0 = ((H - 1) / rows) * rows;
        for (size_t g = g0; g < g1; ++g) {
            scatter(reads[g], last0, H, last_strip[g]);
            std::vector<float>().swap(last_strip[g]);
        }
        for (int r0 = 0; r0 < last0; r0 += rows) {
            const int r1 = std::min(H, r0 + rows);
            for (size_t g = g0; g < g1; ++g) {
                if (Status s = read_rows(reads[g], r0, r1, scratch); !s)
                    return s;
                scatter(reads[g], r0, r1, scratch);
            }
        }
        g0 = g1;
    }
    in->close();
    return Status::OK();
}

}  // namespace ssdo::exr
