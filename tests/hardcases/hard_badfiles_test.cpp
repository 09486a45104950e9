// SPDX-License-Identifier: Apache-2.0
// Bad files fail cleanly: truncated at many offsets, bit-flipped headers, offset tables
// and chunks, data windows that lie, missing / mis-sized / too many / zero channels, parts
// of different sizes. read_frame must return an error that names the file and the
// problem — never crash, never hang, never allocate what the file cannot hold. A flipped
// bit that leaves a readable file must still give sane outputs.
#include "hard_util.h"
#include "test_util.h"

#include <ssdo/scene.h>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <limits>

namespace {

using hard::ExrLayout;

// A real small EXR: the built-in scene renderer's output (its writer: zip, 14 channels,
// worldToCamera/worldToNDC), or without Embree the analytic scene through OIIO.
std::string make_scene_file(const std::string& path, int w, int h)
{
#if SSDO_WITH_EMBREE
    ssdo::Scene scene;
    ssdo::SceneRender render;
    if (ssdo::Status s = ssdo::make_builtin_scene(scene, "spheres", w, h); !s)
        return s.message();
    if (ssdo::Status s = ssdo::render_scene(render, scene); !s)
        return s.message();
    if (ssdo::Status s = ssdo::write_scene_exr(path, render, scene); !s)
        return s.message();
    return "";
#else
    hard::SceneParams sp;
    sp.W = w, sp.H = h;
    return hard::write_exr(path, hard::render(sp));
#endif
}

// Small, fast settings for the files that survive a flipped bit.
ssdo::Settings quick()
{
    ssdo::Settings s;
    s.samples = 8;
    return s;
}

// The outcome of reading a damaged file: an error that names it, or a frame whose outputs
// are sane. Returns true when it was an error.
bool expect_clean(const std::string& path, const std::string& label)
{
    ssdo::Frame f;
    ssdo::Status s = ssdo::read_frame(f, path);
    if (!s) {
        EXPECT_NE(s.message().find(path), std::string::npos) << label << ": error does not name the file: " << s.message();
        EXPECT_GT(s.message().size(), path.size() + 8) << label << ": error says nothing: " << s.message();
        return true;
    }
    hard::Run r = hard::run_frame(f, hard::constant_env(), quick(), 1);
    hard::expect_sane(r, label);
    return false;
}

void expect_error(const std::string& path, const std::vector<std::string>& any_of, const std::string& label,
                  const ssdo::ReadOptions& ro = {})
{
    ssdo::Frame f;
    ssdo::Status s = ssdo::read_frame(f, path, ro);
    ASSERT_FALSE(s) << label << ": a bad file was read";
    EXPECT_NE(s.message().find(path), std::string::npos) << label << ": error does not name the file: " << s.message();
    bool named = any_of.empty();
    std::string lower = s.message();
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    for (const std::string& w : any_of)
        named = named || lower.find(w) != std::string::npos;
    EXPECT_TRUE(named) << label << ": error does not name the problem: " << s.message();
}

// Reads `path` (a file of `file_bytes` bytes) in a child process: it must end normally
// with an error naming the file, and — outside AddressSanitizer, whose shadow memory
// inflates RSS — refusing it must not cost more resident memory than a valid small file.
void expect_refused_lean(const std::string& path, size_t file_bytes)
{
    const hard::ChildRead c = hard::read_in_child(path);
    ASSERT_TRUE(c.exited) << "the child died (signal " << c.signal << "): " << c.output;
    EXPECT_EQ(c.output.rfind("ERROR " + path + ": ", 0), 0u) << c.output;
    if (!hard::under_asan()) {
        EXPECT_LT(c.peak_rss_kb, 400 * 1024) << "a " << file_bytes << "-byte file took " << c.peak_rss_kb / 1024
                                             << " MB to refuse: " << c.output;
    }
}

// ---- truncation -------------------------------------------------------------------------

// 20+ cut points across a real file: in the magic, the header, the offset table, every
// chunk, and one byte short of the end. Each must fail (no partial frame of zeros).
TEST(HardBadFiles, TruncatedAtManyOffsets)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 40), "");
    const std::string bytes = hard::read_bytes(good);
    const ExrLayout L = hard::parse_exr(bytes);
    ASSERT_TRUE(L.ok) << L.error;
    ASSERT_GE(L.chunk_count, 2u);
    std::vector<size_t> cuts = {0, 1, 3, 4, 7, 8, 20, L.header_end / 2, L.header_end - 1, L.header_end,
                                L.header_end + 4, L.header_end + 8 * L.chunk_count - 1};
    for (uint64_t off : L.chunk_offsets)
        for (uint64_t d : {uint64_t(0), uint64_t(6), uint64_t(13)})
            cuts.push_back(size_t(off + d));
    for (int k = 1; k < 8; ++k)
        cuts.push_back(bytes.size() * size_t(k) / 8);
    cuts.push_back(bytes.size() - 1);
    std::sort(cuts.begin(), cuts.end());
    cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
    ASSERT_GE(cuts.size(), 20u);
    const std::string cut = dir.file("cut.exr");
    for (size_t c : cuts) {
        SCOPED_TRACE("cut at " + std::to_string(c) + " of " + std::to_string(bytes.size()));
        hard::write_bytes(cut, bytes.substr(0, c));
        expect_error(cut, {}, "truncated at " + std::to_string(c));
    }
}

// ---- bit flips --------------------------------------------------------------------------

// One bit flipped in every byte of the header (the bit chosen by a hash; every third byte
// under AddressSanitizer, which makes each read ~10x slower): an error naming the file,
// or — where the flip leaves a readable file — sane outputs.
TEST(HardBadFiles, BitFlippedHeader)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 12), "");
    const std::string bytes = hard::read_bytes(good);
    const ExrLayout L = hard::parse_exr(bytes);
    ASSERT_TRUE(L.ok) << L.error;
    const std::string bad = dir.file("flip.exr");
    size_t errors = 0, tried = 0;
    const size_t stride = hard::under_asan() ? 3 : 1;
    for (size_t i = 0; i < L.header_end; i += stride, ++tried) {
        std::string b = bytes;
        b[i] = char(b[i] ^ (1 << ((i * 2654435761u >> 7) % 8)));
        hard::write_bytes(bad, b);
        errors += expect_clean(bad, "header byte " + std::to_string(i)) ? 1 : 0;
        if (::testing::Test::HasFatalFailure())
            return;
    }
    RecordProperty("header_flips", std::to_string(tried));
    RecordProperty("header_flip_errors", std::to_string(errors));
    EXPECT_GT(errors, tried / 10) << "hardly any header flip was noticed";
}

// Every bit of the chunk offset table flipped in turn.
TEST(HardBadFiles, BitFlippedOffsetTable)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 40), "");
    const std::string bytes = hard::read_bytes(good);
    const ExrLayout L = hard::parse_exr(bytes);
    ASSERT_TRUE(L.ok) << L.error;
    const std::string bad = dir.file("flip.exr");
    for (size_t byte = L.table_offset; byte < L.table_offset + 8 * L.chunk_count; ++byte)
        for (int bit = 0; bit < 8; ++bit) {
            std::string b = bytes;
            b[byte] = char(b[byte] ^ (1 << bit));
            hard::write_bytes(bad, b);
            expect_clean(bad, "table byte " + std::to_string(byte) + " bit " + std::to_string(bit));
            if (::testing::Test::HasFatalFailure())
                return;
        }
}

// 400 bits flipped, one at a time, across the compressed chunks (chunk headers too).
TEST(HardBadFiles, BitFlippedChunks)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 40), "");
    const std::string bytes = hard::read_bytes(good);
    const ExrLayout L = hard::parse_exr(bytes);
    ASSERT_TRUE(L.ok) << L.error;
    const size_t first = size_t(L.chunk_offsets.front());
    ASSERT_LT(first, bytes.size());
    const std::string bad = dir.file("flip.exr");
    for (uint32_t k = 0; k < 400; ++k) {
        uint32_t h = k * 2654435761u;
        h ^= h >> 13;
        const size_t byte = first + size_t(h % uint32_t(bytes.size() - first));
        std::string b = bytes;
        b[byte] = char(b[byte] ^ (1 << (k % 8)));
        hard::write_bytes(bad, b);
        expect_clean(bad, "chunk byte " + std::to_string(byte));
        if (::testing::Test::HasFatalFailure())
            return;
    }
}

// ---- sizes that lie -----------------------------------------------------------------------

// Patches the dataWindow (box2i: xmin ymin xmax ymax) of a real file.
std::string patch_data_window(const std::string& bytes, int xmin, int ymin, int xmax, int ymax)
{
    const ExrLayout L = hard::parse_exr(bytes);
    const ExrLayout::Attr* dw = L.find("dataWindow");
    if (!dw || dw->size != 16)
        return "";
    std::string b = bytes;
    const int v[4] = {xmin, ymin, xmax, ymax};
    std::memcpy(&b[dw->value_offset], v, 16);
    return b;
}

// A 16×12 file whose header claims a 1e6 × 1e6 data window (1e12 pixels): refused before
// anything is allocated for it (the error names the limit), in a fresh process whose peak
// memory stays small.
TEST(HardBadFiles, DataWindowClaims1e6x1e6)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 12), "");
    const std::string b = patch_data_window(hard::read_bytes(good), 0, 0, 999999, 999999);
    ASSERT_FALSE(b.empty());
    const std::string liar = dir.file("liar.exr");
    hard::write_bytes(liar, b);
    expect_error(liar, {"limit", "exceeds", "data window", "read"}, "1e6 x 1e6");

    const hard::ChildRead c = hard::read_in_child(liar, hard::under_asan() ? 0 : 2048);
    ASSERT_TRUE(c.exited) << "the child died (signal " << c.signal << "): " << c.output;
    EXPECT_EQ(c.output.rfind("ERROR", 0), 0u) << c.output;
    EXPECT_EQ(c.output.find("out of memory"), std::string::npos) << c.output;
    if (!hard::under_asan()) {
        EXPECT_LT(c.peak_rss_kb, 400 * 1024) << "reading a lying 500-byte header took " << c.peak_rss_kb / 1024 << " MB";
    }
}

// A 500 KB header (zip, 62 500 chunks in its offset table) that OpenEXR opens without
// complaint, declaring 1e6 × 1e6 pixels: ssdo's own limit refuses it and says so, with
// little resident memory. (OpenEXR 3.1 reserves its scanline buffers — 16 lines × 1e6 px ×
// 24 B, several of them — when the part is opened, before ssdo sees the window: untouched
// address space, not memory; under RLIMIT_AS = 2 GB the open itself fails, cleanly.)
TEST(HardBadFiles, ConsistentHeaderOverTheLimitNamesIt)
{
    ssdo_test::TempDir dir;
    hard::RawExr spec;
    for (const char* n : {"N.X", "N.Y", "N.Z", "P.X", "P.Y", "P.Z"})
        spec.channels.push_back({n});
    spec.dw[2] = spec.dw[3] = 999999;
    spec.disp[2] = spec.disp[3] = 999999;
    spec.compression = 3;  // ZIP: 16 lines per chunk
    const std::string path = dir.file("big.exr");
    hard::write_bytes(path, hard::make_raw_exr(spec));
    expect_error(path, {"limit"}, "1e6 x 1e6, consistent table");
    const hard::ChildRead c = hard::read_in_child(path);
    ASSERT_TRUE(c.exited) << "the child died (signal " << c.signal << "): " << c.output;
    EXPECT_NE(c.output.find("limit"), std::string::npos) << c.output;
    if (!hard::under_asan()) {
        EXPECT_LT(c.peak_rss_kb, 400 * 1024) << "refusing a 1e12-pixel header took " << c.peak_rss_kb / 1024 << " MB";
    }
    if (!hard::under_asan()) {
        const hard::ChildRead l = hard::read_in_child(path, 2048);
        ASSERT_TRUE(l.exited) << "under RLIMIT_AS the child died (signal " << l.signal << "): " << l.output;
        EXPECT_EQ(l.output.rfind("ERROR " + path + ": ", 0), 0u) << l.output;
    }
}

// A string attribute declaring 1.75 GB in a 2 KB file (what tests/fuzz found first:
// OpenEXR 3.1 allocates and zero-fills the declared size before the read fails). The
// read must fail naming the file without the reader's peak memory following the lie.
TEST(HardBadFiles, HugeStringAttributeTinyFile)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 12), "");
    std::string b = hard::read_bytes(good);
    const ExrLayout L = hard::parse_exr(b);
    ASSERT_TRUE(L.ok) << L.error;
    const ExrLayout::Attr* victim = nullptr;
    for (const ExrLayout::Attr& a : L.attrs)
        if (a.type == "string")
            victim = &a;
    ASSERT_NE(victim, nullptr) << "no string attribute to patch";
    const std::int32_t lie = 1751318535;
    std::memcpy(&b[victim->value_offset - 4], &lie, 4);
    const std::string path = dir.file("lie.exr");
    hard::write_bytes(path, b);
    expect_error(path, {}, "string attribute of 1.75 GB");
    expect_refused_lean(path, b.size());
}

// A channel list that ends early (an empty name where the second channel was), with an
// "attribute" hidden in the rest of its declared bytes: a string declaring 1.75 GB.
// OpenEXR reads channel entries until the empty name and then takes the hidden bytes for
// the next attribute; the declared sizes say otherwise. The read must fail naming the
// file, without following the hidden allocation.
TEST(HardBadFiles, ChannelListEndsEarlyHidingAnAttribute)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 12), "");
    std::string b = hard::read_bytes(good);
    const ExrLayout L = hard::parse_exr(b);
    ASSERT_TRUE(L.ok) << L.error;
    const ExrLayout::Attr* ch = L.find("channels");
    ASSERT_NE(ch, nullptr);
    const size_t first = ch->value_offset;
    const size_t second = b.find('\0', first) + 1 + 16;  // past the first entry: name, 0, 16 bytes
    std::string hidden("\0evil\0string\0", 13);
    const std::int32_t lie = 1751318535;
    hidden.append(reinterpret_cast<const char*>(&lie), 4);
    ASSERT_LT(second + hidden.size(), ch->value_offset + ch->size);
    b.replace(second, hidden.size(), hidden);
    const std::string path = dir.file("hidden.exr");
    hard::write_bytes(path, b);
    expect_error(path, {}, "channel list ending early");
    expect_refused_lean(path, b.size());
}

// Windows that overflow int arithmetic, are inverted, or are huge in one direction only,
// patched into a 16×12 file. Each read runs in a child (under RLIMIT_AS = 2 GB without
// AddressSanitizer) and must end normally: an error naming the file, or — for a window
// within the limits, whose missing pixels OpenEXR 3.1 fills without a word (a zip chunk
// that inflates short is not flagged) — a frame.
TEST(HardBadFiles, DataWindowOverflowsAndInversions)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 12), "");
    const std::string bytes = hard::read_bytes(good);
    const int lo = std::numeric_limits<int>::min(), hi = std::numeric_limits<int>::max();
    const int cases[][4] = {{lo, lo, hi, hi}, {0, 0, hi, 11}, {0, 0, 15, hi}, {15, 11, 0, 0}, {0, 0, -5, 11},
                            {-1000000, -1000000, 1000000, 1000000}, {0, 0, 1 << 20, 0}, {0, 0, 0, 1 << 24}};
    const std::string liar = dir.file("liar.exr");
    for (const auto& c : cases) {
        const std::string label = "dataWindow " + std::to_string(c[0]) + " " + std::to_string(c[1]) + " " +
                                  std::to_string(c[2]) + " " + std::to_string(c[3]);
        SCOPED_TRACE(label);
        hard::write_bytes(liar, patch_data_window(bytes, c[0], c[1], c[2], c[3]));
        const hard::ChildRead r = hard::read_in_child(liar, hard::under_asan() ? 0 : 2048);
        ASSERT_TRUE(r.exited) << label << ": the child died (signal " << r.signal << "): " << r.output;
        const bool within = c[2] >= c[0] && c[3] >= c[1] &&
                            (double(c[2]) - c[0] + 1) * (double(c[3]) - c[1] + 1) <= double(std::int64_t(1) << 28);
        if (r.output.rfind("OK", 0) == 0) {
            EXPECT_TRUE(within) << label << ": a window over the limit was read: " << r.output;
            continue;
        }
        EXPECT_EQ(r.output.rfind("ERROR " + liar + ": ", 0), 0u) << label << ": " << r.output;
        EXPECT_EQ(r.output.find("out of memory"), std::string::npos) << label << ": " << r.output;
    }
}

// A 130 KB file declaring 16384 × 16384 = 2^28 pixels — exactly the default max_pixels, so
// the limit lets it through — with only 2 rows of pixels present. The read must fail on
// the missing rows, not on allocating gigabytes for rows that are not there: run under
// RLIMIT_AS = 1.5 GB, the error must not be "out of memory".
TEST(HardBadFiles, HugeWindowTinyFileFailsOnMissingDataNotMemory)
{
    if (hard::under_asan())
        GTEST_SKIP() << "RLIMIT_AS cannot be lowered under AddressSanitizer";
    ssdo_test::TempDir dir;
    hard::RawExr spec;
    for (const char* n : {"N.X", "N.Y", "N.Z", "P.X", "P.Y", "P.Z"})
        spec.channels.push_back({n});
    spec.dw[2] = spec.dw[3] = 16383;
    spec.disp[2] = spec.disp[3] = 16383;
    spec.rows_written = 2;
    const std::string path = dir.file("huge.exr");
    hard::write_bytes(path, hard::make_raw_exr(spec));
    // The control: the child reads a valid small file under the same limit.
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 12), "");
    const hard::ChildRead ok = hard::read_in_child(good, 1536);
    ASSERT_TRUE(ok.exited) << ok.output;
    ASSERT_EQ(ok.output.rfind("OK", 0), 0u) << "the child cannot read a good file under the limit: " << ok.output;

    const hard::ChildRead c = hard::read_in_child(path, 1536);
    ASSERT_TRUE(c.exited) << "the child died (signal " << c.signal << "): " << c.output;
    EXPECT_EQ(c.output.rfind("ERROR", 0), 0u) << c.output;
    EXPECT_NE(c.output.find(path), std::string::npos) << c.output;
    EXPECT_EQ(c.output.find("out of memory"), std::string::npos)
        << "a 2-row file made the reader allocate its whole declared window: " << c.output;
}

// Limits are enforced as documented: a window over max_pixels, a part over max_channels.
TEST(HardBadFiles, LimitsNameThemselves)
{
    ssdo_test::TempDir dir;
    const std::string good = dir.file("good.exr");
    ASSERT_EQ(make_scene_file(good, 16, 12), "");
    ssdo::ReadOptions ro;
    ro.max_pixels = 100;
    expect_error(good, {"limit"}, "max_pixels", ro);
    ssdo::ReadOptions rc;
    rc.max_channels = 5;
    expect_error(good, {"limit"}, "max_channels", rc);
}

// 1100 channels in one part (default limit 1024).
TEST(HardBadFiles, TooManyChannels)
{
    ssdo_test::TempDir dir;
    hard::RawExr spec;
    char name[16];
    for (int i = 0; i < 1100; ++i) {
        std::snprintf(name, sizeof name, "c%04d", i);
        spec.channels.push_back({name});
    }
    spec.dw[2] = spec.dw[3] = 3;
    spec.disp[2] = spec.disp[3] = 3;
    const std::string path = dir.file("wide.exr");
    hard::write_bytes(path, hard::make_raw_exr(spec));
    expect_error(path, {"limit", "channels"}, "1100 channels");
}

// A header with an empty channel list.
TEST(HardBadFiles, ZeroChannels)
{
    ssdo_test::TempDir dir;
    hard::RawExr spec;
    spec.dw[2] = spec.dw[3] = 7;
    spec.disp[2] = spec.disp[3] = 7;
    const std::string path = dir.file("empty.exr");
    hard::write_bytes(path, hard::make_raw_exr(spec));
    expect_error(path, {"channel", "normal", "no "}, "zero channels");
}

// ---- channels and parts -------------------------------------------------------------------

void write_float_exr(const std::string& path, int w, int h, const std::vector<std::string>& names, float value = 0.5f)
{
    OIIO::ImageSpec spec(w, h, int(names.size()), OIIO::TypeFloat);
    spec.channelnames = names;
    std::vector<float> px(size_t(w) * size_t(h) * names.size(), value);
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out && out->open(path, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeFloat, px.data()));
    ASSERT_TRUE(out->close());
}

TEST(HardBadFiles, MissingChannels)
{
    ssdo_test::TempDir dir;
    const std::string a = dir.file("no_nz.exr"), b = dir.file("no_p.exr");
    write_float_exr(a, 8, 6, {"P.X", "P.Y", "P.Z", "N.X", "N.Y"});
    expect_error(a, {"normal"}, "N.Z missing");
    write_float_exr(b, 8, 6, {"N.X", "N.Y", "N.Z", "albedo.R", "albedo.G", "albedo.B"});
    expect_error(b, {"position", "depth"}, "no P, no Z");
}

// Subsampled channels (xSampling / ySampling 2: a channel with a quarter of the samples)
// and a half-typed channel among floats.
TEST(HardBadFiles, MisSizedChannels)
{
    ssdo_test::TempDir dir;
    hard::RawExr spec;
    for (const char* n : {"N.X", "N.Y", "P.X", "P.Y", "P.Z"})
        spec.channels.push_back({n});
    spec.channels.push_back({"N.Z", 2, 2, 2});
    spec.dw[2] = 15, spec.dw[3] = 11;
    spec.disp[2] = 15, spec.disp[3] = 11;
    const std::string path = dir.file("subsampled.exr");
    hard::write_bytes(path, hard::make_raw_exr(spec));
    expect_clean(path, "subsampled N.Z");
    hard::RawExr mixed = spec;
    mixed.channels.back() = {"N.Z", 1};
    const std::string path2 = dir.file("mixed.exr");
    hard::write_bytes(path2, hard::make_raw_exr(mixed));
    expect_clean(path2, "half N.Z among floats");
}

// A multi-part file whose normal part is a different size than its position part.
TEST(HardBadFiles, PartsOfDifferentSizes)
{
    ssdo_test::TempDir dir;
    const std::string path = dir.file("parts.exr");
    OIIO::ImageSpec s0(16, 12, 3, OIIO::TypeFloat), s1(8, 6, 3, OIIO::TypeFloat);
    s0.channelnames = {"P.X", "P.Y", "P.Z"};
    s1.channelnames = {"N.X", "N.Y", "N.Z"};
    s1.full_width = 16, s1.full_height = 12;  // the same display window, a smaller data window
    s0.attribute("oiio:subimagename", "position");
    s1.attribute("oiio:subimagename", "normal");
    OIIO::ImageSpec specs[2] = {s0, s1};
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(path, 2, specs)) << out->geterror();
    std::vector<float> p(16 * 12 * 3, -5.0f), n(8 * 6 * 3, 0.5f);
    ASSERT_TRUE(out->write_image(OIIO::TypeFloat, p.data()));
    ASSERT_TRUE(out->open(path, s1, OIIO::ImageOutput::AppendSubimage));
    ASSERT_TRUE(out->write_image(OIIO::TypeFloat, n.data()));
    ASSERT_TRUE(out->close());
    expect_error(path, {"data window", "size", "differ"}, "parts of different sizes");
}

// Not an image at all, empty, a directory, absent.
TEST(HardBadFiles, NotAnImage)
{
    ssdo_test::TempDir dir;
    const std::string text = dir.file("text.exr"), empty = dir.file("empty.exr"), magic = dir.file("magic.exr");
    hard::write_bytes(text, "this is not an EXR file at all\n");
    hard::write_bytes(empty, "");
    hard::write_bytes(magic, std::string("\x76\x2f\x31\x01\x02\x00\x00\x00", 8));
    expect_error(text, {}, "text");
    expect_error(empty, {}, "empty");
    expect_error(magic, {}, "magic only");
    const std::string sub = dir.file("adir.exr");
    std::filesystem::create_directory(sub);
    expect_error(sub, {}, "directory");
    expect_error(dir.file("absent.exr"), {}, "absent");
}

}  // namespace
