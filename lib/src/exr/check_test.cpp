// SPDX-License-Identifier: Apache-2.0
// check_exr_headers(): valid files of every kind OpenEXR writes pass (and still read);
// headers that lie are refused with "PATH: what is wrong" — each refusal made here byte by
// byte from a minimal valid header.

#include <ssdo/env.h>
#include <ssdo/io.h>
#include <ssdo/peel.h>

#include "exr/check.h"
#include "analytic_scene.h"
#include "test_util.h"

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

namespace {

using ssdo::io::check_exr_headers;

void write_bytes(const std::string& path, const std::string& b)
{
    std::ofstream f(path, std::ios::binary);
    f.write(b.data(), std::streamsize(b.size()));
}

std::string read_bytes(const std::string& path)
{
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// ---- a byte-level EXR builder -------------------------------------------------------------

std::string i32(std::int32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
std::string f32(float v) { return std::string(reinterpret_cast<const char*>(&v), 4); }
std::string z(const std::string& s) { return s + std::string(1, '\0'); }
std::string attr(const std::string& name, const std::string& type, const std::string& value)
{
    return z(name) + z(type) + i32(std::int32_t(value.size())) + value;
}
std::string attr_sized(const std::string& name, const std::string& type, std::int32_t size, const std::string& value)
{
    return z(name) + z(type) + i32(size) + value;
}
std::string box(int a, int b, int c, int d) { return i32(a) + i32(b) + i32(c) + i32(d); }
std::string channel(const std::string& name, int type = 2, int xs = 1, int ys = 1)
{
    return z(name) + i32(type) + std::string(4, '\0') + i32(xs) + i32(ys);
}

// The attributes every image header needs, for a W × H float "Y" image.
struct Header {
    std::string channels = channel("Y") + std::string(1, '\0');
    std::string data_window, display_window;
    int compression = 0;
    std::string extra;  // more attributes, appended
    Header(int w = 4, int h = 3) : data_window(box(0, 0, w - 1, h - 1)), display_window(data_window) {}
    std::string bytes() const
    {
        return attr("channels", "chlist", channels) + attr("compression", "compression", std::string(1, char(compression))) +
               attr("dataWindow", "box2i", data_window) + attr("displayWindow", "box2i", display_window) +
               attr("lineOrder", "lineOrder", std::string(1, '\0')) + attr("pixelAspectRatio", "float", f32(1)) +
               attr("screenWindowCenter", "v2f", f32(0) + f32(0)) + attr("screenWindowWidth", "float", f32(1)) + extra +
               std::string(1, '\0');
    }
};

const std::string kMagic("\x76\x2f\x31\x01", 4);
std::string version(std::uint32_t flags) { return i32(std::int32_t(2u | flags)); }

// A single-part scanline file: magic, version, header, an offset table of `chunks`
// entries, and each chunk (uncompressed: y, size, 4 floats per row of 4 pixels).
std::string single_part(const Header& h, int chunks, bool with_pixels = true)
{
    std::string b = kMagic + version(0) + h.bytes();
    const size_t table = b.size();
    b += std::string(size_t(8 * chunks), '\0');
    for (int y = 0; y < chunks && with_pixels; ++y) {
        const std::uint64_t off = b.size();
        std::memcpy(&b[table + 8 * size_t(y)], &off, 8);
        b += i32(y) + i32(16) + std::string(16, '\0');
    }
    return b;
}

struct Fixture : ::testing::Test {
    ssdo_test::TempDir dir;
    ssdo::ReadOptions ro;
    // Writes `bytes` and checks them; returns the message ("" when OK).
    std::string check(const std::string& bytes, const std::string& name = "t.exr")
    {
        const std::string path = dir.file(name);
        write_bytes(path, bytes);
        const ssdo::Status s = check_exr_headers(path, ro);
        if (s)
            return "";
        EXPECT_EQ(s.message().rfind(path + ": ", 0), 0u) << "the message does not start with the path: " << s.message();
        return s.message().substr(path.size() + 2);
    }
    void expect_refused(const std::string& bytes, const std::string& words, const std::string& label)
    {
        const std::string m = check(bytes);
        EXPECT_FALSE(m.empty()) << label << ": passed";
        EXPECT_NE(m.find(words), std::string::npos) << label << ": \"" << m << "\" does not say \"" << words << "\"";
    }
};

using ExrCheck = Fixture;

// ---- what passes ------------------------------------------------------------------------

TEST_F(ExrCheck, NonExrAndUnopenableFilesPass)
{
    EXPECT_EQ(check("this is not an EXR file\n"), "");
    EXPECT_EQ(check(""), "");
    EXPECT_EQ(check("\x76\x2f\x31", "short.exr"), "");
    EXPECT_TRUE(check_exr_headers(dir.file("absent.exr"), ro));
    std::filesystem::create_directory(dir.file("d.exr"));
    EXPECT_TRUE(check_exr_headers(dir.file("d.exr"), ro));
}

TEST_F(ExrCheck, MinimalHandMadeFilePassesAndOpenExrReadsIt)
{
    const std::string b = single_part(Header(), 3);
    ASSERT_EQ(check(b, "min.exr"), "");
    auto in = OIIO::ImageInput::open(dir.file("min.exr"));
    ASSERT_TRUE(in) << OIIO::geterror();
    EXPECT_EQ(in->spec().width, 4);
    std::vector<float> px(12, 1.0f);
    EXPECT_TRUE(in->read_image(0, 0, 0, 1, OIIO::TypeFloat, px.data())) << in->geterror();
    EXPECT_EQ(px[5], 0.0f);
}

OIIO::ImageBuf dup(const OIIO::ImageBuf& src)
{
    OIIO::ImageBuf b;
    b.copy(src);
    return b;
}

// A 48×36 crop of the Cycles fixture, written every way OpenEXR can: each file passes the
// check, and each image file still reads through read_frame.
TEST_F(ExrCheck, EveryKindOfValidFilePassesAndReads)
{
    OIIO::ImageBuf src(ssdo_test::data_path("spheres.exr"));
    ASSERT_TRUE(src.read(0, 0, true, OIIO::TypeFloat)) << src.geterror();
    OIIO::ImageBuf crop = OIIO::ImageBufAlgo::crop(src, OIIO::ROI(140, 188, 100, 136));
    ASSERT_FALSE(crop.has_error()) << crop.geterror();
    auto write = [&](const std::string& name, const OIIO::ImageBuf& buf, const std::vector<OIIO::ParamValue>& attrs,
                     OIIO::TypeDesc type = OIIO::TypeFloat) {
        OIIO::ImageBuf b = dup(buf);
        for (const OIIO::ParamValue& p : attrs)
            b.specmod().attribute(p.name(), p.type(), p.data());
        b.set_write_format(type);
        const std::string path = dir.file(name);
        EXPECT_TRUE(b.write(path)) << name << ": " << b.geterror();
        return path;
    };
    std::vector<std::string> files;
    for (const char* c : {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"})
        files.push_back(write(std::string("c_") + c + ".exr", crop, {OIIO::ParamValue("compression", c)}));
    files.push_back(write("half.exr", crop, {OIIO::ParamValue("compression", "piz")}, OIIO::TypeHalf));
    {
        OIIO::ImageBuf t = dup(crop);
        t.set_write_tiles(16, 16);
        const std::string path = dir.file("tiled.exr");
        ASSERT_TRUE(t.write(path)) << t.geterror();
        files.push_back(path);
    }
    for (int level_mode : {1, 2})
        for (int rounding : {0, 1}) {
            OIIO::ImageBuf t = dup(crop);
            t.set_write_tiles(16, 8);
            t.specmod().attribute("textureformat", "Plain Texture");  // OIIO honours levelmode only then
            t.specmod().attribute("openexr:levelmode", level_mode);
            t.specmod().attribute("openexr:roundingmode", rounding);
            const std::string path =
                dir.file("levels_" + std::to_string(level_mode) + "_" + std::to_string(rounding) + ".exr");
            ASSERT_TRUE(t.write(path)) << t.geterror();
            const std::string b = read_bytes(path);
            const size_t at = b.find(std::string("tiles\0tiledesc\0", 15));
            ASSERT_NE(at, std::string::npos);
            EXPECT_EQ(int(b[at + 15 + 4 + 8]), level_mode | rounding << 4) << "not written with these levels";
            files.push_back(path);
        }
    {
        // Long channel names (> 31 characters: the version field's long-names flag).
        OIIO::ImageBuf t = dup(crop);
        std::vector<std::string> names(t.spec().channelnames.begin(), t.spec().channelnames.end());
        names[0] = "ViewLayer.AO_with_a_rather_long_name_over_31.R";
        for (size_t i = 0; i < names.size(); ++i)
            t.specmod().channelnames[i] = names[i];
        files.push_back(write("long_names.exr", t, {}));
        EXPECT_NE(read_bytes(files.back())[5] & 0x04, 0) << "the long-names flag is not set";
    }
    {
        // A whole MIP pyramid (maketx); its own display window, so the camera comes from --fov.
        const std::string path = dir.file("mip.exr");
        OIIO::ImageSpec config;
        config.attribute("maketx:filtername", "box");
        ASSERT_TRUE(OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, crop, path, config))
            << OIIO::geterror();
        EXPECT_TRUE(check_exr_headers(path, ro)) << check_exr_headers(path, ro).message();
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in);
        EXPECT_TRUE(in->seek_subimage(0, 2)) << "no MIP level 2";
    }
    // Each file's frame against the uncompressed file's: the lossless compressions and
    // layouts (tiles, MIP levels, long names) give the same frame bit for bit; the lossy
    // ones within their precision, relative to each buffer's largest value (measured on
    // this crop): PXR24 keeps 15 of float's 23 mantissa bits (1.4e-5; held to 3e-5), half
    // 10 (1.7e-3, camera-space positions being differences of half world positions; 5e-3);
    // B44 compresses half channels only (these are float: lossless); DWA is lossy on colour
    // channels (8.5e-3 on the direct light; 2e-2).
    ssdo::Frame want;
    ASSERT_TRUE(ssdo::read_frame(want, files[0]));
    auto max_rel = [](const std::vector<float>& a, const std::vector<float>& b) {
        double m = 0, scale = 0;
        for (size_t i = 0; i < a.size(); ++i)
            m = std::max(m, double(std::fabs(a[i] - b[i]))), scale = std::max(scale, double(std::fabs(b[i])));
        return scale > 0 ? m / scale : m;
    };
    for (const std::string& f : files) {
        SCOPED_TRACE(f);
        EXPECT_TRUE(check_exr_headers(f, ro)) << check_exr_headers(f, ro).message();
        ssdo::Frame frame;
        const ssdo::Status s = ssdo::read_frame(frame, f);
        ASSERT_TRUE(s) << s.message();
        EXPECT_EQ(frame.width, 48);
        const std::string name = f.substr(f.find_last_of('/') + 1);
        const double tol = name == "c_pxr24.exr" ? 3e-5 : name == "half.exr" ? 5e-3 : name.rfind("c_dwa", 0) == 0 ? 2e-2 : 0;
        ASSERT_EQ(frame.valid, want.valid);
        for (const auto& [what, got, ref] : {std::tuple{"position", &frame.position, &want.position},
                                             std::tuple{"normal", &frame.normal, &want.normal},
                                             std::tuple{"albedo", &frame.albedo, &want.albedo},
                                             std::tuple{"direct", &frame.direct, &want.direct}}) {
            ASSERT_EQ(got->size(), ref->size()) << what;
            if (tol == 0)
                EXPECT_TRUE(std::memcmp(got->data(), ref->data(), got->size() * sizeof(float)) == 0) << what;
            else
                EXPECT_LE(max_rel(*got, *ref), tol) << what;
        }
    }
}

TEST_F(ExrCheck, MultiPartAndDeepFilesPass)
{
    // Two parts (zip float and piz half) of different data windows.
    const std::string mp = dir.file("two.exr");
    {
        OIIO::ImageSpec a(20, 10, 3, OIIO::TypeFloat), b(7, 5, 2, OIIO::TypeHalf);
        a.attribute("compression", "zip");
        b.attribute("compression", "piz");
        b.full_width = 20, b.full_height = 10;  // OpenEXR: every part shares the display window
        a.attribute("oiio:subimagename", "first");
        b.attribute("oiio:subimagename", "second");
        OIIO::ImageSpec specs[2] = {a, b};
        auto out = OIIO::ImageOutput::create(mp);
        ASSERT_TRUE(out);
        ASSERT_TRUE(out->open(mp, 2, specs)) << out->geterror();
        std::vector<float> pa(20 * 10 * 3, 0.25f), pb(7 * 5 * 2, 0.5f);
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, pa.data())) << out->geterror();
        ASSERT_TRUE(out->open(mp, b, OIIO::ImageOutput::AppendSubimage)) << out->geterror();
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, pb.data())) << out->geterror();
        ASSERT_TRUE(out->close());
    }
    EXPECT_TRUE(check_exr_headers(mp, ro)) << check_exr_headers(mp, ro).message();
    EXPECT_NE(read_bytes(mp)[5] & 0x10, 0) << "not written as multi-part";

    // Deep scanline and deep tiled (2 samples per pixel, some empty).
    for (bool tiled : {false, true}) {
        const std::string path = dir.file(tiled ? "deep_tiled.exr" : "deep.exr");
        OIIO::ImageSpec spec(9, 6, 2, OIIO::TypeFloat);
        spec.channelnames = {"A", "Z"};
        spec.deep = true;
        spec.attribute("compression", "zips");
        if (tiled)
            spec.tile_width = spec.tile_height = 4;
        OIIO::DeepData dd(spec);
        for (int p = 0; p < 54; ++p)
            dd.set_samples(p, p % 3 == 0 ? 0 : 2);
        for (int p = 0; p < 54; ++p)
            for (int s = 0; s < int(dd.samples(p)); ++s) {
                dd.set_deep_value(p, 0, s, 0.5f);
                dd.set_deep_value(p, 1, s, 1.0f + float(s));
            }
        auto out = OIIO::ImageOutput::create(path);
        ASSERT_TRUE(out && out->open(path, spec)) << OIIO::geterror();
        ASSERT_TRUE(out->write_deep_image(dd)) << out->geterror();
        ASSERT_TRUE(out->close());
        EXPECT_NE(read_bytes(path)[5] & 0x08, 0) << "not written as deep";
        EXPECT_TRUE(check_exr_headers(path, ro)) << check_exr_headers(path, ro).message();
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in) << OIIO::geterror();
        EXPECT_TRUE(in->spec().deep);
    }
}

// ---- what is refused ----------------------------------------------------------------------

TEST_F(ExrCheck, StringLargerThanTheFile)
{
    Header h;
    h.extra = attr_sized("owner", "string", 1751318535, "abc");
    const std::string m = check(single_part(h, 3));
    EXPECT_NE(m.find("string attribute 'owner' of 1.75 GB in a "), std::string::npos) << m;
    h.extra = attr_sized("owner", "string", -4, "abc");
    expect_refused(single_part(h, 3), "negative size", "negative size");
    // A size that fits the file but not what is left of it after the attribute.
    h.extra = attr_sized("comments", "string", 4000, "abc");
    expect_refused(single_part(h, 3), "string attribute 'comments' of 4 KB", "past the end");
}

TEST_F(ExrCheck, FixedSizeTypesMustHaveTheirSize)
{
    const struct {
        const char* type;
        int size;
    } types[] = {{"box2i", 16}, {"box2f", 16}, {"v2i", 8},   {"v2f", 8},    {"v2d", 16},  {"v3i", 12},
                 {"v3f", 12},   {"v3d", 24},   {"m33f", 36}, {"m33d", 72},  {"m44f", 64}, {"m44d", 128},
                 {"int", 4},    {"float", 4},  {"double", 8}, {"compression", 1}, {"lineOrder", 1},
                 {"envmap", 1}, {"deepImageState", 1}, {"tiledesc", 9}, {"chromaticities", 32},
                 {"keycode", 28}, {"timecode", 8}, {"rational", 8}};
    for (const auto& t : types) {
        Header h;
        h.extra = attr("custom", t.type, std::string(size_t(t.size), '\0'));
        EXPECT_EQ(check(single_part(h, 3)), "") << t.type << " of its own size";
        for (int wrong : {t.size - 1, t.size + 1, t.size + 4}) {
            h.extra = attr("custom", t.type, std::string(size_t(wrong), '\0'));
            expect_refused(single_part(h, 3), std::string(t.type) + " attribute 'custom' declares " +
                                                  std::to_string(wrong) + " bytes; a " + t.type + " is " +
                                                  std::to_string(t.size),
                           t.type);
        }
    }
    // A predefined attribute of the wrong type.
    Header h;
    h.extra = attr("screenWindowWidth", "double", std::string(8, '\0'));
    expect_refused(single_part(h, 3), "attribute 'screenWindowWidth' has type double", "wrong type");
}

TEST_F(ExrCheck, ChannelListMustEndAtItsDeclaredSize)
{
    Header h;
    // Ends early: the terminator comes first, a hidden "attribute" fills the declared rest.
    h.channels = channel("Y") + std::string(1, '\0') + z("evil") + z("string") + i32(1751318535);
    expect_refused(single_part(h, 3), "channel list ending early", "ends early");
    // Runs past: the declared size is smaller than the entries.
    Header p;
    const std::string entries = channel("R") + channel("G") + std::string(1, '\0');
    std::string b = single_part(p, 3);
    const std::string good = attr("channels", "chlist", p.channels);
    const std::string lie = z("channels") + z("chlist") + i32(std::int32_t(entries.size() - 10)) + entries;
    b.replace(b.find(good), good.size(), lie);
    expect_refused(b, "channel list running past its declared", "runs past");
    // No terminator at all.
    h.channels = channel("Y");
    expect_refused(single_part(h, 3), "channel list running past its declared 18 bytes", "no terminator");
    h.channels = channel("Y", 3) + std::string(1, '\0');
    expect_refused(single_part(h, 3), "pixel type 3", "pixel type");
    h.channels = channel("Y", 2, 0, 1) + std::string(1, '\0');
    expect_refused(single_part(h, 3), "sampling 0 x 1", "sampling");
    h.channels = channel(std::string(300, 'c')) + std::string(1, '\0');
    expect_refused(single_part(h, 3), "channel name longer than 255", "long name");
    // Long names are fine up to 255.
    h.channels = channel(std::string(255, 'c')) + std::string(1, '\0');
    EXPECT_EQ(check(single_part(h, 3)), "");
}

TEST_F(ExrCheck, StringVectorsAndPreviewsMustAgreeWithTheirSize)
{
    Header h;
    const std::string sv = i32(3) + "abc" + i32(2) + "de";
    h.extra = attr("views", "stringvector", sv);
    EXPECT_EQ(check(single_part(h, 3)), "");
    h.extra = attr("views", "stringvector", i32(3) + "abc" + i32(1751318535) + "de");
    expect_refused(single_part(h, 3), "stringvector attribute 'views': a string of 1.75 GB", "huge element");
    h.extra = attr("views", "stringvector", i32(3) + "abc" + i32(-1));
    expect_refused(single_part(h, 3), "(negative)", "negative element");
    h.extra = attr("views", "stringvector", i32(3) + "abc" + "de");
    expect_refused(single_part(h, 3), "run past its declared", "partial length");

    h.extra = attr("preview", "preview", i32(2) + i32(2) + std::string(16, '\x7f'));
    EXPECT_EQ(check(single_part(h, 3)), "");
    h.extra = attr("preview", "preview", i32(30000) + i32(30000) + std::string(16, '\x7f'));
    expect_refused(single_part(h, 3), "preview attribute 'preview' of 30000x30000 pixels declares 24 bytes",
                   "huge preview");
    h.extra = attr("preview", "preview", i32(-1) + i32(-1) + std::string(16, '\x7f'));
    expect_refused(single_part(h, 3), "more than 2^64", "overflowing preview");
    h.extra = attr("preview", "preview", i32(2));
    expect_refused(single_part(h, 3), "less than its 8-byte", "short preview");
    h.extra = attr("floats", "floatvector", std::string(6, '\0'));
    expect_refused(single_part(h, 3), "not a whole number of floats", "floatvector");
}

TEST_F(ExrCheck, WindowsThatLie)
{
    auto with_dw = [](int a, int b, int c, int d) {
        Header h;
        h.data_window = box(a, b, c, d);
        return single_part(h, 3);
    };
    expect_refused(with_dw(0, 0, -1, 2), "empty or inverted data window (0, 0) - (-1, 2)", "inverted x");
    expect_refused(with_dw(0, 5, 3, 2), "empty or inverted data window", "inverted y");
    expect_refused(with_dw(INT32_MIN, 0, 3, 2), "overflowing OpenEXR's coordinate range", "overflow low");
    expect_refused(with_dw(0, 0, INT32_MAX, 2), "overflowing", "overflow high");
    expect_refused(with_dw(0, 0, 999999, 999999), "data window 1000000x1000000 (1000000000000 pixels) exceeds the limit",
                   "1e12 px");
    Header h;
    h.display_window = box(3, 0, 0, 2);
    expect_refused(single_part(h, 3), "empty or inverted display window", "display window");
    ro.max_pixels = 11;
    expect_refused(single_part(Header(), 3), "exceeds the limit of 11 pixels", "max_pixels");
    // A window within the limit whose chunks are not: DWAB buffers 256 lines of 4 pixels.
    ro.max_pixels = 1000;
    Header wide;
    wide.compression = 9;
    expect_refused(single_part(wide, 1, false), "chunks of 256 lines x 4 pixels exceed the limit of 1000 pixels",
                   "chunk buffer");
    wide.compression = 8;  // DWAA: 32 lines
    EXPECT_EQ(check(single_part(wide, 1, false)), "");
}

TEST_F(ExrCheck, OffsetTableMustFit)
{
    Header h(4, 40);
    // NONE: one line per chunk, 40 entries; only 39 present.
    std::string b = single_part(h, 40, false);
    EXPECT_EQ(check(b), "");
    b.resize(b.size() - 8);
    expect_refused(b, "the offset table of 40 chunks (320 bytes) does not fit in the 312 bytes after the headers",
                   "short table");
    // The same header declaring PIZ (32 lines a chunk) needs only 2 entries.
    h.compression = 4;
    EXPECT_EQ(check(single_part(h, 2, false)), "");
    h.compression = 3;  // ZIP: 16 lines
    expect_refused(single_part(h, 2, false), "offset table of 3 chunks", "zip");
    h.compression = 10;
    expect_refused(single_part(h, 2, false), "unknown compression 10", "compression");
    // Tiled, one level: 4×40 in 2×16 tiles → 2 × 3 tiles.
    Header t(4, 40);
    t.extra = attr("tiles", "tiledesc", i32(2) + i32(16) + std::string(1, '\0'));
    auto tiled = [](const Header& hh, int chunks) {
        return kMagic + version(0x200) + hh.bytes() + std::string(size_t(8 * chunks), '\0');
    };
    EXPECT_EQ(check(tiled(t, 6)), "");
    expect_refused(tiled(t, 5), "offset table of 6 chunks", "tiled");
    // Mipmap, round down: levels 4×40, 2×20, 1×10, 1×5, 1×2, 1×1 → 6 + 2 + 1 + 1 + 1 + 1.
    t.extra = attr("tiles", "tiledesc", i32(2) + i32(16) + std::string(1, '\x01'));
    EXPECT_EQ(check(tiled(t, 12)), "");
    expect_refused(tiled(t, 11), "offset table of 12 chunks", "mipmap");
    // Ripmap, round up: x levels 4, 2, 1; y levels 40, 20, 10, 5, 3, 2, 1 → (2+1+1) × (3+2+1+1+1+1+1).
    t.extra = attr("tiles", "tiledesc", i32(2) + i32(16) + std::string(1, '\x12'));
    EXPECT_EQ(check(tiled(t, 40)), "");
    expect_refused(tiled(t, 39), "offset table of 40 chunks", "ripmap");
    t.extra = attr("tiles", "tiledesc", i32(2) + i32(16) + std::string(1, '\x03'));
    expect_refused(tiled(t, 40), "unknown tile level mode 3", "level mode");
    t.extra = attr("tiles", "tiledesc", i32(0) + i32(16) + std::string(1, '\0'));
    expect_refused(tiled(t, 40), "tile size 0x16", "tile size");
    t.extra = attr("tiles", "tiledesc", i32(65536) + i32(65536) + std::string(1, '\0'));
    expect_refused(tiled(t, 40), "tiles of 65536x65536 pixels exceed the limit", "tile area");
    t.extra.clear();
    expect_refused(tiled(t, 40), "a tiled part without a tiles attribute", "no tiles");
}

TEST_F(ExrCheck, MultiPartHeadersAndChunkCounts)
{
    auto part = [](int w, int h, const std::string& name, int chunk_count) {
        Header hh(w, h);
        hh.extra = attr("name", "string", name) + attr("type", "string", "scanlineimage") +
                   attr("chunkCount", "int", i32(chunk_count));
        return hh.bytes();
    };
    const std::string head = kMagic + version(0x1000);
    EXPECT_EQ(check(head + part(4, 3, "a", 3) + part(2, 5, "b", 5) + std::string(1, '\0') + std::string(64, '\0')), "");
    expect_refused(head + part(4, 3, "a", 3) + part(2, 5, "b", 5) + std::string(1, '\0') + std::string(63, '\0'),
                   "offset table of 8 chunks", "short tables");
    expect_refused(head + part(4, 3, "a", 3) + part(2, 5, "b", 1 << 30) + std::string(1, '\0') + std::string(64, '\0'),
                   "part 1 ('b'): chunkCount 1073741824 disagrees with the 5 chunks", "chunkCount lies");
    expect_refused(head + part(4, 3, "a", 3) + part(2, 5, "b", 5), "the file ends inside its headers", "no end");
    expect_refused(head + std::string(1, '\0'), "a multi-part file with no parts", "no parts");
    expect_refused(head, "the file ends inside its headers (before the first header", "only the version");
    Header untyped;
    expect_refused(head + untyped.bytes() + std::string(1, '\0') + std::string(24, '\0'), "no type attribute",
                   "untyped");
}

TEST_F(ExrCheck, VersionFieldAndTruncation)
{
    const std::string b = single_part(Header(), 3);
    std::string v3 = b;
    v3[4] = 3;
    expect_refused(v3, "format version 3", "version 3");
    std::string flag = b;
    flag[6] = 0x20;
    expect_refused(flag, "unknown flags in the version field (0x200000)", "unknown flag");
    // A single part whose type attribute contradicts the version field.
    Header typed;
    typed.extra = attr("type", "string", "tiledimage");
    expect_refused(single_part(typed, 3), "type attribute 'tiledimage' disagrees with the version field (scanlineimage)",
                   "type vs flag");
    typed.extra = attr("type", "string", "scanlineimage");
    EXPECT_EQ(check(single_part(typed, 3)), "");
    // A name longer than 255 characters.
    Header h;
    h.extra = attr(std::string(256, 'n'), "int", i32(1));
    expect_refused(single_part(h, 3), "an attribute name longer than 255 characters", "long attribute name");
    // Cut at every byte up to the end of the offset table: refused, never passed.
    const size_t end = b.size() - 3 * 24;
    for (size_t cut = 4; cut < end; ++cut) {
        const std::string m = check(b.substr(0, cut));
        EXPECT_FALSE(m.empty()) << "cut at " << cut << " passed";
        if (cut < end - 24) {
            EXPECT_NE(m.find("the file ends"), std::string::npos) << "cut at " << cut << ": " << m;
        }
    }
}

// A regression input that passes the walk but is kept from OIIO 2.4.7's OpenEXR-core
// reader (which divides by zero on it): the classic reader's read fails, naming the file.
void expect_kept_from_core_reader(const std::string& regression, const ssdo::ReadOptions& ro)
{
    const std::string bad = ssdo_test::data_path("../fuzz/regressions/" + regression);
    bool core_ok = true;
    ASSERT_TRUE(check_exr_headers(bad, ro, &core_ok));
    EXPECT_FALSE(core_ok);
    ssdo::Frame f;
    const ssdo::Status r = ssdo::read_frame(f, bad, ro);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.message().rfind(bad + ": ", 0), 0u) << r.message();
}

// The fuzzer's findings (tests/fuzz/regressions): refused by the check, and by read_frame
// with the same message.
// A chunk table that points into the headers passes the walk (OpenEXR's classic reader
// rebuilds or refuses it) but is reported, so that read_frame keeps to that reader: OIIO
// 2.4.7's OpenEXR-core reader divides by zero on it (fuzz finding, tests/fuzz/regressions).
TEST_F(ExrCheck, ChunkTablesPointingOutsideTheChunksAreReported)
{
    bool core_ok = false;
    ASSERT_TRUE(check_exr_headers(ssdo_test::data_path("spheres.exr"), ro, &core_ok));
    EXPECT_TRUE(core_ok);
    expect_kept_from_core_reader("fpe-core-reader-offset-table-into-headers.exr", ro);
}

// A scanline file whose header also carries a tiles attribute (a fuzzed Cycles crop with
// its header's names garbled): the classic reader reads it as scanlines and says what is
// wrong; OIIO 2.4.7's core reader divides by zero on it (fuzz finding, tests/fuzz/regressions).
TEST_F(ExrCheck, ScanlinePartWithTilesAttributeKeepsToTheClassicReader)
{
    // A tiled part's tiles attribute is its own.
    ssdo_test::TempDir dir;
    OIIO::ImageBuf t(ssdo_test::data_path("spheres.exr"));
    t.set_write_tiles(16, 16);
    const std::string tiled = dir.file("tiled.exr");
    ASSERT_TRUE(t.write(tiled)) << t.geterror();
    bool core_ok = false;
    ASSERT_TRUE(check_exr_headers(tiled, ro, &core_ok));
    EXPECT_TRUE(core_ok);
    expect_kept_from_core_reader("fpe-core-reader-tiles-attribute-in-scanline-file.exr", ro);
}

TEST_F(ExrCheck, FuzzRegressionsAreRefused)
{
    const std::string dir = ssdo_test::data_path("../fuzz/regressions");
    const struct {
        const char* file;
        const char* words;
    } cases[] = {{"oom-string-attribute-declares-1.7GB.exr", "string attribute"},
                 {"oom-channel-list-longer-than-declared.exr", "channel"}};
    for (const auto& c : cases) {
        const std::string path = dir + "/" + c.file;
        ASSERT_TRUE(std::filesystem::exists(path)) << path;
        const ssdo::Status s = check_exr_headers(path, ro);
        ASSERT_FALSE(s) << path;
        EXPECT_EQ(s.message().rfind(path + ": ", 0), 0u) << s.message();
        EXPECT_NE(s.message().find(c.words), std::string::npos) << s.message();
        ssdo::Frame f;
        const ssdo::Status r = ssdo::read_frame(f, path, ro);
        EXPECT_EQ(r.message(), s.message());
        // The other readers of EXR files check first too: an environment map (--env) and
        // a separate file of further depth layers.
        ssdo::Environment env;
        const ssdo::Status e = ssdo::Environment::load(env, path, ssdo::Environment::Up::Y, 0.0f);
        EXPECT_EQ(e.message(), "environment map " + s.message());
        ssdo::Frame small = ssdo_test::analytic_frame(8, 6, 60, {ssdo_test::Plane{{0, 1, 0}, -2.0}});
        std::vector<ssdo::DepthLayer> layers;
        const ssdo::Status l = ssdo::read_depth_layers(layers, small, path, ro);
        EXPECT_EQ(l.message(), s.message());
    }
}

}  // namespace
