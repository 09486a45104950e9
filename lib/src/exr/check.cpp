// SPDX-License-Identifier: Apache-2.0
// check_exr_headers(): the OpenEXR header walk that runs before OpenImageIO opens a file
// (see exr/check.h for what it refuses and why).
//
// The layout (OpenEXR's "File Layout" document; the library is the definition):
//   magic 76 2f 31 01 | version: low byte 2, flags 0x200 single-part tiled, 0x400 long
//   names, 0x800 non-image (deep), 0x1000 multi-part |
//   header: attributes (name\0 type\0 int32 size, value[size]) up to an empty name;
//   multi-part: headers one after another, ended by an empty header |
//   offset tables: per part, one uint64 per chunk | chunks.
// Everything is little-endian. The reader streams through the headers: nothing it
// allocates depends on a size the file declares.

#include "exr/check.h"

#include <sys/stat.h>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace ssdo {
namespace io {

namespace {

constexpr std::uint32_t kMagic = 20000630;  // the bytes 76 2f 31 01, little-endian
constexpr std::uint32_t kTiledFlag = 0x200, kLongNamesFlag = 0x400, kNonImageFlag = 0x800, kMultiPartFlag = 0x1000;
constexpr int kMaxNameLength = 255;  // OpenEXR's Name::MAX_LENGTH (attribute, type and channel names)
constexpr int kMaxParts = 100000;    // what read_frame looks at, too

std::string human(std::uint64_t n)
{
    char buf[48];
    if (n < 1000)
        std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(n));
    else if (n < 1000000)
        std::snprintf(buf, sizeof buf, "%.3g KB", double(n) / 1e3);
    else if (n < 1000000000)
        std::snprintf(buf, sizeof buf, "%.3g MB", double(n) / 1e6);
    else
        std::snprintf(buf, sizeof buf, "%.3g GB", double(n) / 1e9);
    return buf;
}

std::string num(std::int64_t v) { return std::to_string(v); }

std::string box(const std::int32_t b[4])
{
    return "(" + num(b[0]) + ", " + num(b[1]) + ") - (" + num(b[2]) + ", " + num(b[3]) + ")";
}

std::uint32_t le32(const unsigned char* p)
{
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}
std::int32_t le32s(const unsigned char* p)
{
    const std::uint32_t u = le32(p);
    std::int32_t s;
    std::memcpy(&s, &u, 4);
    return s;
}

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};

// A sequential reader that knows the file size: every read and skip is checked against
// the bytes left.
class In {
public:
    In(std::FILE* f, std::uint64_t size) : f_(f), size_(size) {}
    std::uint64_t pos() const { return pos_; }
    std::uint64_t size() const { return size_; }
    std::uint64_t left() const { return size_ - pos_; }
    bool read(void* p, std::uint64_t n)
    {
        if (n > left() || std::fread(p, 1, size_t(n), f_) != size_t(n))
            return false;
        pos_ += n;
        return true;
    }
    bool skip(std::uint64_t n)
    {
        if (n > left())
            return false;
        if (n == 0)
            return true;
        if (fseeko(f_, off_t(n), SEEK_CUR) != 0)
            return false;
        pos_ += n;
        return true;
    }
    bool byte(unsigned char& c) { return read(&c, 1); }
    // A NUL-terminated string within the next `limit` bytes. Returns false (with `s` what
    // was read) when no NUL came within the limit or the file.
    bool cstr(std::string& s, std::uint64_t limit)
    {
        s.clear();
        unsigned char c = 0;
        while (s.size() < limit && byte(c)) {
            if (c == 0)
                return true;
            s.push_back(char(c));
        }
        return false;
    }

private:
    std::FILE* f_;
    std::uint64_t size_;
    std::uint64_t pos_ = 0;
};

// What the walk keeps of a header: the attributes that decide its offset table.
struct Part {
    int index = 0;
    std::string name;
    std::string type;  // "scanlineimage", "tiledimage", "deepscanline", "deeptile" ("" = none given)
    // OpenEXR starts every header from Header(): a 64×64 window, ZIP, when not given.
    std::int32_t dw[4] = {0, 0, 63, 63};
    std::int32_t disp[4] = {0, 0, 63, 63};
    int compression = 3;
    bool has_tiles = false;
    std::uint32_t tile_x = 0, tile_y = 0;
    unsigned char tile_mode = 0;
    bool has_chunk_count = false;
    std::int32_t chunk_count = 0;
};

// Sizes of OpenEXR's fixed-size attribute types; 0 = not a fixed-size type.
std::uint32_t fixed_size(const std::string& t)
{
    static const struct {
        const char* type;
        std::uint32_t size;
    } table[] = {
        {"box2i", 16}, {"box2f", 16}, {"v2i", 8},   {"v2f", 8},          {"v2d", 16},           {"v3i", 12},
        {"v3f", 12},   {"v3d", 24},   {"m33f", 36}, {"m33d", 72},        {"m44f", 64},          {"m44d", 128},
        {"int", 4},    {"float", 4},  {"double", 8}, {"compression", 1}, {"lineOrder", 1},      {"envmap", 1},
        {"deepImageState", 1},        {"tiledesc", 9}, {"chromaticities", 32}, {"keycode", 28}, {"timecode", 8},
        {"rational", 8},
    };
    for (const auto& e : table)
        if (t == e.type)
            return e.size;
    return 0;
}

// The type OpenEXR requires of the attributes the walk reads (and of the predefined ones,
// whose mismatch OpenEXR refuses too).
const char* required_type(const std::string& name)
{
    static const struct {
        const char* name;
        const char* type;
    } table[] = {
        {"channels", "chlist"},      {"compression", "compression"}, {"dataWindow", "box2i"},
        {"displayWindow", "box2i"},  {"lineOrder", "lineOrder"},     {"pixelAspectRatio", "float"},
        {"screenWindowCenter", "v2f"}, {"screenWindowWidth", "float"}, {"tiles", "tiledesc"},
        {"chunkCount", "int"},       {"type", "string"},             {"name", "string"},
    };
    for (const auto& e : table)
        if (name == e.name)
            return e.type;
    return nullptr;
}

// Scanlines per chunk of each compression (NONE RLE ZIPS ZIP PIZ PXR24 B44 B44A DWAA DWAB).
constexpr int kLinesPerChunk[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
constexpr int kCompressions = int(sizeof kLinesPerChunk / sizeof kLinesPerChunk[0]);

// OpenEXR's floorLog2 / ceilLog2 and levelSize (ImfTiledMisc).
int round_log2(std::int64_t x, bool up)
{
    int y = 0, r = 0;
    while (x > 1) {
        if (x & 1)
            r = 1;
        ++y;
        x >>= 1;
    }
    return y + (up ? r : 0);
}
std::int64_t level_size(std::int64_t size, int l, bool up)
{
    const std::int64_t b = std::int64_t(1) << l;
    std::int64_t s = size / b;
    if (up && s * b < size)
        ++s;
    return std::max<std::int64_t>(s, 1);
}

class Walk {
public:
    // core_ok (may be null): set by run() to whether OIIO's OpenEXR-core reader may read
    // the file (check.h).
    Walk(const std::string& path, const ReadOptions& opt, In& in, bool* core_ok)
        : path_(path), opt_(opt), in_(in), core_ok_(core_ok)
    {
    }

    Status run()
    {
        unsigned char v[4];
        if (!in_.read(v, 4))
            return fail("the file ends in its version field (" + human(in_.size()) + ")");
        const std::uint32_t version = le32(v);
        if ((version & 0xff) != 2)
            return fail("OpenEXR format version " + num(version & 0xff) + " (only version 2 exists)");
        const std::uint32_t flags = version & ~0xffu;
        if (flags & ~(kTiledFlag | kLongNamesFlag | kNonImageFlag | kMultiPartFlag)) {
            char buf[16];
            std::snprintf(buf, sizeof buf, "0x%x", flags);
            return fail(std::string("unknown flags in the version field (") + buf + ")");
        }
        multipart_ = (flags & kMultiPartFlag) != 0;
        const bool single_tiled = (flags & kTiledFlag) != 0, single_deep = (flags & kNonImageFlag) != 0;

        // ---- headers ----
        std::vector<Part> parts;
        for (;;) {
            if (multipart_) {
                // An empty header (one NUL byte) ends the list.
                unsigned char c = 0;
                if (!in_.byte(c))
                    return fail(truncated(parts.empty() ? std::string("before the first header")
                                                        : "after the header of part " + num(std::int64_t(parts.size()) - 1)));
                if (c == 0)
                    break;
                pending_ = c;
                has_pending_ = true;
            }
            if (parts.size() >= size_t(kMaxParts))
                return fail("more than " + num(kMaxParts) + " parts");
            Part p;
            p.index = int(parts.size());
            if (Status s = header(p); !s)
                return s;
            if (!multipart_) {
                // A single image part is what the version field says; a type attribute that
                // says otherwise would leave OpenEXR and this walk counting different chunks.
                const char* flagged = single_tiled ? "tiledimage" : "scanlineimage";
                if (!single_deep && !p.type.empty() && p.type != flagged)
                    return fail("type attribute '" + p.type + "' disagrees with the version field (" + flagged + ")");
                if (!single_deep)
                    p.type = flagged;
                else if (p.type.empty())
                    p.type = single_tiled ? "deeptile" : "deepscanline";
            }
            parts.push_back(std::move(p));
            if (!multipart_)
                break;
        }
        if (parts.empty())
            return fail("a multi-part file with no parts");

        // ---- windows, limits and chunk counts ----
        std::uint64_t chunks = 0;
        for (const Part& p : parts) {
            std::uint64_t n = 0;
            if (Status s = chunk_count(p, n); !s)
                return s;
            chunks += n;  // each part's n < 2^62 (its window is within ±2^30)
            if (chunks > (std::uint64_t(1) << 60))
                return fail("an offset table of more than 2^60 chunks");
        }

        // ---- the offset tables ----
        const std::uint64_t table = chunks * 8;
        if (table > in_.left())
            return fail("the offset table of " + num(std::int64_t(chunks)) + " chunks (" + human(table) +
                        ") does not fit in the " + human(in_.left()) + " after the headers (a " + human(in_.size()) +
                        " file)");
        if (core_ok_) {
            // Every chunk's offset past the tables and its header (8 bytes at least)
            // inside the file. Not a refusal: OpenEXR's classic reader rebuilds a damaged
            // or incomplete table; the caller only learns whether it is whole.
            const std::uint64_t first = in_.pos() + table, end = in_.size();
            bool ok = true;
            unsigned char e[8];
            for (std::uint64_t k = 0; ok && k < chunks; ++k) {
                ok = in_.read(e, 8);
                const std::uint64_t off = std::uint64_t(le32(e)) | (std::uint64_t(le32(e + 4)) << 32);
                ok = ok && off >= first && off <= end && end - off >= 8;
            }
            // A scanline part with a tiles attribute: the classic reader reads it as
            // scanlines; OIIO 2.4.7's core reader divides by zero (tests/fuzz/regressions).
            for (const Part& p : parts)
                ok = ok && !(p.has_tiles && (p.type == "scanlineimage" || p.type == "deepscanline"));
            *core_ok_ = ok;
        }
        return Status::OK();
    }

private:
    Status fail(const std::string& what) const { return Status::Error(path_ + ": " + what); }
    std::string label(const Part& p) const
    {
        if (!multipart_)
            return "";
        return "part " + num(p.index) + (p.name.empty() ? std::string() : " ('" + p.name + "')") + ": ";
    }
    Status fail(const Part& p, const std::string& what) const { return fail(label(p) + what); }
    std::string truncated(const std::string& where) const
    {
        return "the file ends inside its headers (" + where + ", at byte " + num(std::int64_t(in_.pos())) + ")";
    }

    // A NUL-terminated name (attribute or type), the first byte maybe already read.
    enum class Name { Ok, End, TooLong };
    Name read_name(std::string& s)
    {
        s.clear();
        if (has_pending_) {
            has_pending_ = false;
            s.push_back(char(pending_));
            std::string rest;
            const bool ok = in_.cstr(rest, kMaxNameLength);
            s += rest;
            if (ok)
                return Name::Ok;
        } else if (in_.cstr(s, kMaxNameLength + 1)) {
            return Name::Ok;
        }
        return in_.left() == 0 ? Name::End : Name::TooLong;
    }

    Status header(Part& p)
    {
        for (;;) {
            std::string name, type;
            const std::string where = "header of part " + num(p.index);
            switch (read_name(name)) {
            case Name::End:
                return fail(truncated("in the " + where));
            case Name::TooLong:
                return fail(p, "an attribute name longer than " + num(kMaxNameLength) + " characters");
            case Name::Ok:
                break;
            }
            if (name.empty())
                return Status::OK();
            switch (read_name(type)) {
            case Name::End:
                return fail(truncated("in attribute '" + name + "'"));
            case Name::TooLong:
                return fail(p, "attribute '" + name + "' has a type name longer than " + num(kMaxNameLength) +
                                   " characters");
            case Name::Ok:
                break;
            }
            unsigned char sz[4];
            if (!in_.read(sz, 4))
                return fail(truncated("in attribute '" + name + "'"));
            const std::int32_t size = le32s(sz);
            if (size < 0)
                return fail(p, type + " attribute '" + name + "' declares a negative size (" + num(size) + ")");
            if (std::uint64_t(size) > in_.left())
                return fail(p, type + " attribute '" + name + "' of " + human(std::uint64_t(size)) + " in a " +
                                   human(in_.size()) + " file (the file ends " + human(in_.left()) + " after its size field)");
            if (const char* want = required_type(name); want && type != want)
                return fail(p, "attribute '" + name + "' has type " + type + ", OpenEXR requires " + want);
            if (Status s = value(p, name, type, std::uint32_t(size)); !s)
                return s;
        }
    }

    // One attribute's value: `size` bytes, all present in the file.
    Status value(Part& p, const std::string& name, const std::string& type, std::uint32_t size)
    {
        const std::string what = type + " attribute '" + name + "'";
        if (const std::uint32_t fixed = fixed_size(type)) {
            if (size != fixed)
                return fail(p, what + " declares " + num(size) + " bytes; a " + type + " is " + num(fixed));
            unsigned char b[128];
            if (!in_.read(b, size))
                return fail(truncated("in attribute '" + name + "'"));
            if (name == "dataWindow" || name == "displayWindow") {
                std::int32_t* w = name == "dataWindow" ? p.dw : p.disp;
                for (int k = 0; k < 4; ++k)
                    w[k] = le32s(b + 4 * k);
            } else if (name == "compression") {
                p.compression = b[0];
            } else if (name == "tiles") {
                p.has_tiles = true;
                p.tile_x = le32(b);
                p.tile_y = le32(b + 4);
                p.tile_mode = b[8];
            } else if (name == "chunkCount") {
                p.has_chunk_count = true;
                p.chunk_count = le32s(b);
            }
            return Status::OK();
        }
        if (type == "chlist")
            return channel_list(p, size);
        if (type == "string" && (name == "type" || name == "name") && size <= 1024) {
            std::string s(size, '\0');
            if (!in_.read(&s[0], size))
                return fail(truncated("in attribute '" + name + "'"));
            (name == "type" ? p.type : p.name) = s;
            return Status::OK();
        }
        if (type == "stringvector") {
            std::uint32_t used = 0;
            while (used < size) {
                unsigned char b[4];
                if (size - used < 4 || !in_.read(b, 4))
                    return fail(p, what + ": its strings run past its declared " + num(size) + " bytes");
                used += 4;
                const std::int32_t len = le32s(b);
                if (len < 0 || std::uint32_t(len) > size - used)
                    return fail(p, what + ": a string of " + human(std::uint64_t(std::uint32_t(len))) +
                                       (len < 0 ? " (negative)" : "") + " runs past its declared " + num(size) +
                                       " bytes");
                if (!in_.skip(std::uint32_t(len)))
                    return fail(truncated("in attribute '" + name + "'"));
                used += std::uint32_t(len);
            }
            return Status::OK();
        }
        if (type == "preview") {
            unsigned char b[8];
            if (size < 8)
                return fail(p, what + " declares " + num(size) + " bytes, less than its 8-byte width and height");
            if (!in_.read(b, 8))
                return fail(truncated("in attribute '" + name + "'"));
            // w, h < 2^32: w·h fits in 64 bits, 4·w·h + 8 may not.
            const std::uint64_t w = le32(b), h = le32(b + 4);
            const bool overflow = w != 0 && h > (UINT64_MAX / 4 - 8) / w;
            const std::uint64_t need = overflow ? 0 : 8 + 4 * w * h;
            if (overflow || need != size)
                return fail(p, what + " of " + num(std::int64_t(w)) + "x" + num(std::int64_t(h)) +
                                   " pixels declares " + num(size) + " bytes (" +
                                   (overflow ? std::string("it needs more than 2^64") : human(need)) + ")");
            if (!in_.skip(size - 8))
                return fail(truncated("in attribute '" + name + "'"));
            return Status::OK();
        }
        if (type == "floatvector" && size % 4 != 0)
            return fail(p, what + " declares " + num(size) + " bytes, not a whole number of floats");
        if (!in_.skip(size))
            return fail(truncated("in attribute '" + name + "'"));
        return Status::OK();
    }

    // A channel list: entries (name\0, int32 pixel type, uchar pLinear, 3 reserved, int32
    // xSampling, int32 ySampling) and an empty name, ending exactly at the declared size
    // (OpenEXR reads entries up to the empty name and does not look at the size).
    Status channel_list(const Part& p, std::uint32_t size)
    {
        std::uint32_t used = 0;
        const std::string past = "channel list running past its declared " + num(size) + " bytes";
        for (int n = 0;; ++n) {
            std::string ch;
            const std::uint32_t room = size - used;
            if (!in_.cstr(ch, std::min<std::uint32_t>(room, kMaxNameLength + 1))) {
                if (room <= kMaxNameLength)
                    return fail(p, past);
                return fail(p, "a channel name longer than " + num(kMaxNameLength) + " characters");
            }
            used += std::uint32_t(ch.size()) + 1;
            if (ch.empty()) {
                if (used != size)
                    return fail(p, "channel list ending early: its " + num(n) + " entries end at byte " + num(used) +
                                       " of its declared " + num(size));
                return Status::OK();
            }
            unsigned char b[16];
            if (size - used < 16)
                return fail(p, past);
            if (!in_.read(b, 16))
                return fail(truncated("in the channel list"));
            used += 16;
            const std::int32_t pixel_type = le32s(b), xs = le32s(b + 8), ys = le32s(b + 12);
            if (pixel_type < 0 || pixel_type > 2)
                return fail(p, "channel '" + ch + "' has pixel type " + num(pixel_type) +
                                   " (0 uint, 1 half, 2 float)");
            if (xs < 1 || ys < 1)
                return fail(p, "channel '" + ch + "' has sampling " + num(xs) + " x " + num(ys) + " (must be ≥ 1)");
        }
    }

    static std::string window_problem(const std::int32_t w[4], const std::string& what)
    {
        if (w[2] < w[0] || w[3] < w[1])
            return "empty or inverted " + what + " " + box(w);
        const std::int32_t lim = INT_MAX / 2;  // OpenEXR's own bound (Header::sanityCheck)
        if (w[0] <= -lim || w[1] <= -lim || w[2] >= lim || w[3] >= lim)
            return what + " " + box(w) + " overflowing OpenEXR's coordinate range (±" + num(lim) + ")";
        return "";
    }

    // Checks a part's windows against the limits and computes its chunk count.
    Status chunk_count(const Part& p, std::uint64_t& n) const
    {
        if (std::string e = window_problem(p.disp, "display window"); !e.empty())
            return fail(p, e);
        if (std::string e = window_problem(p.dw, "data window"); !e.empty())
            return fail(p, e);
        const std::int64_t w = std::int64_t(p.dw[2]) - p.dw[0] + 1, h = std::int64_t(p.dw[3]) - p.dw[1] + 1;
        if (w * h > opt_.max_pixels)
            return fail(p, "data window " + num(w) + "x" + num(h) + " (" + num(w * h) +
                               " pixels) exceeds the limit of " + num(opt_.max_pixels) + " pixels");
        if (p.compression >= kCompressions)
            return fail(p, "unknown compression " + num(p.compression));
        const bool tiled = p.type == "tiledimage" || p.type == "deeptile";
        const bool scanline = p.type == "scanlineimage" || p.type == "deepscanline";
        if (!tiled && !scanline) {
            if (p.type.empty())
                return fail(p, "no type attribute (every part of a multi-part file needs one)");
            return fail(p, "unknown part type '" + p.type + "'");
        }
        if (scanline) {
            // OpenEXR buffers a whole chunk of lines, however few the window has.
            const std::int64_t lpc = kLinesPerChunk[p.compression];
            if (lpc * w > opt_.max_pixels)
                return fail(p, "chunks of " + num(lpc) + " lines x " + num(w) + " pixels exceed the limit of " +
                                   num(opt_.max_pixels) + " pixels");
            n = std::uint64_t((h + lpc - 1) / lpc);
        } else {
            if (!p.has_tiles)
                return fail(p, "a tiled part without a tiles attribute");
            if (p.tile_x < 1 || p.tile_y < 1 || p.tile_x > INT_MAX || p.tile_y > INT_MAX)
                return fail(p, "tile size " + num(p.tile_x) + "x" + num(p.tile_y));
            if (std::int64_t(p.tile_x) * std::int64_t(p.tile_y) > opt_.max_pixels)
                return fail(p, "tiles of " + num(p.tile_x) + "x" + num(p.tile_y) + " pixels exceed the limit of " +
                                   num(opt_.max_pixels) + " pixels");
            const int level_mode = p.tile_mode & 0xf, rounding = p.tile_mode >> 4;
            if (level_mode > 2)
                return fail(p, "unknown tile level mode " + num(level_mode));
            if (rounding > 1)
                return fail(p, "unknown tile rounding mode " + num(rounding));
            const bool up = rounding == 1;
            auto tiles = [&](std::int64_t lw, std::int64_t lh) {
                return std::uint64_t((lw + p.tile_x - 1) / p.tile_x) * std::uint64_t((lh + p.tile_y - 1) / p.tile_y);
            };
            n = 0;
            if (level_mode == 0) {
                n = tiles(w, h);
            } else if (level_mode == 1) {
                const int levels = round_log2(std::max(w, h), up) + 1;
                for (int l = 0; l < levels; ++l)
                    n += tiles(level_size(w, l, up), level_size(h, l, up));
            } else {
                const int lx = round_log2(w, up) + 1, ly = round_log2(h, up) + 1;
                for (int j = 0; j < ly; ++j)
                    for (int i = 0; i < lx; ++i)
                        n += tiles(level_size(w, i, up), level_size(h, j, up));
            }
        }
        if (p.has_chunk_count && (p.chunk_count < 0 || std::uint64_t(p.chunk_count) != n))
            return fail(p, "chunkCount " + num(p.chunk_count) + " disagrees with the " + num(std::int64_t(n)) +
                               " chunks its data window, compression and tiling make");
        return Status::OK();
    }

    const std::string& path_;
    const ReadOptions& opt_;
    In& in_;
    bool* core_ok_;
    bool multipart_ = false;
    bool has_pending_ = false;
    unsigned char pending_ = 0;
};

}  // namespace

Status check_exr_headers(const std::string& path, const ReadOptions& opt, bool* core_ok)
{
    if (core_ok)
        *core_ok = false;
    struct stat st;
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode))
        return Status::OK();  // absent, a directory, a device: the reader says so
    std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
    if (!f)
        return Status::OK();
    In in(f.get(), std::uint64_t(st.st_size));
    unsigned char m[4];
    if (!in.read(m, 4) || le32(m) != kMagic)
        return Status::OK();  // not OpenEXR
    return Walk(path, opt, in, core_ok).run();
}

bool is_exr_file(const std::string& path)
{
    std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "rb"));
    unsigned char m[4];
    return f && std::fread(m, 1, 4, f.get()) == 4 && le32(m) == kMagic;
}

}  // namespace io
}  // namespace ssdo
