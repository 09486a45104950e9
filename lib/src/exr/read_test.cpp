// SPDX-License-Identifier: Apache-2.0
// AovFile (exr/read.h) reads through OIIO's OpenEXR-core reader: its planes must hold the
// same bits as OIIO's classic (OpenEXR C++) reader gives, on scanline and tiled parts, half
// and float channels, a data window off the origin, several parts and channel runs with
// gaps; and the global "openexr:core" attribute must be left as it was. Channels of one
// type are read natively and converted by AovFile itself, mixed ones by read_scanlines:
// both are compared here (float parts, the lone half channel "g", the mixed runs).

#include "exr/read.h"

#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace {

// Channels that do not compress to nothing: a smooth ramp, noise, NaN and inf, negative
// zero and half denormals.
float value(int x, int y, int c)
{
    const unsigned h = (unsigned(x) * 73856093u) ^ (unsigned(y) * 19349663u) ^ (unsigned(c) * 83492791u);
    switch ((x + 3 * y + c) % 11) {
    case 0:
        return std::nanf("");
    case 1:
        return -0.0f;
    case 2:
        return 3e-6f * float(h % 7);  // half denormals
    case 3:
        return (h & 1) ? INFINITY : -INFINITY;
    default:
        return float(x) * 0.37f - float(y) * 1.3f + float(h % 1000) * 1e-3f + float(c);
    }
}

// Writes part after part: {width, height, x, y, tile size (0: scanlines), compression,
// channel names, half channels}.
struct PartDesc {
    int w, h, x, y, tile;
    const char* compression;
    std::vector<std::string> names;
    std::vector<bool> half;
};

void write_file(const std::string& path, const std::vector<PartDesc>& parts)
{
    std::vector<OIIO::ImageSpec> specs;
    for (const PartDesc& p : parts) {
        OIIO::ImageSpec s(p.w, p.h, int(p.names.size()), OIIO::TypeFloat);
        s.x = p.x, s.y = p.y;
        s.full_x = 0, s.full_y = 0, s.full_width = 260, s.full_height = 100;  // the same in every part
        s.channelnames = p.names;
        s.channelformats.clear();
        for (bool h : p.half)
            s.channelformats.push_back(h ? OIIO::TypeHalf : OIIO::TypeFloat);
        if (p.tile)
            s.tile_width = s.tile_height = p.tile;
        s.attribute("compression", p.compression);
        s.attribute("oiio:subimagename", "part" + std::to_string(specs.size()));
        s.alpha_channel = s.z_channel = -1;
        specs.push_back(s);
    }
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(path, int(specs.size()), specs.data())) << out->geterror();
    for (size_t pi = 0; pi < parts.size(); ++pi) {
        const PartDesc& p = parts[pi];
        if (pi > 0) {
            ASSERT_TRUE(out->open(path, specs[pi], OIIO::ImageOutput::AppendSubimage)) << out->geterror();
        }
        const int nc = int(p.names.size());
        std::vector<float> px(size_t(p.w) * size_t(p.h) * size_t(nc));
        for (int y = 0; y < p.h; ++y)
            for (int x = 0; x < p.w; ++x)
                for (int c = 0; c < nc; ++c)
                    px[(size_t(y) * size_t(p.w) + size_t(x)) * size_t(nc) + size_t(c)] = value(x, y, c + int(pi));
        ASSERT_TRUE(out->write_image(OIIO::TypeFloat, px.data())) << out->geterror();
    }
    ASSERT_TRUE(out->close());
}

// Every channel of part `pi` by OIIO's classic reader, as float, one plane per channel.
std::vector<std::vector<float>> classic_planes(const std::string& path, int pi)
{
    OIIO::attribute("openexr:core", 0);
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in);
    std::vector<std::vector<float>> planes;
    if (!in || !in->seek_subimage(pi, 0))
        return planes;
    const OIIO::ImageSpec& s = in->spec();
    std::vector<float> all(size_t(s.width) * size_t(s.height) * size_t(s.nchannels));
    EXPECT_TRUE(in->read_image(pi, 0, 0, s.nchannels, OIIO::TypeFloat, all.data())) << in->geterror();
    planes.resize(size_t(s.nchannels));
    for (int c = 0; c < s.nchannels; ++c)
        for (size_t i = 0; i < all.size() / size_t(s.nchannels); ++i)
            planes[size_t(c)].push_back(all[i * size_t(s.nchannels) + size_t(c)]);
    return planes;
}

// Opens and reads `needed` of `path` through AovFile and compares with the classic reader.
void expect_classic_bits(const std::string& path, const std::vector<std::vector<int>>& needed)
{
    ssdo::AovImage img;
    ssdo::exr::AovFile file;
    OIIO::attribute("openexr:core", 0);
    ASSERT_TRUE(file.open(img, path, ssdo::ReadOptions{}));
    int core = -1;
    OIIO::getattribute("openexr:core", core);
    EXPECT_EQ(core, 0) << "the global attribute was not put back";
    ASSERT_EQ(img.parts.size(), needed.size());
    ASSERT_TRUE(file.read(img, needed, 2));
    for (size_t pi = 0; pi < needed.size(); ++pi) {
        const std::vector<std::vector<float>> want = classic_planes(path, int(pi));
        ASSERT_EQ(want.size(), img.parts[pi].channels.size());
        for (int c : needed[pi]) {
            const std::vector<float>& got = img.parts[pi].planes[size_t(c)];
            ASSERT_EQ(got.size(), want[size_t(c)].size()) << "part " << pi << " channel " << c;
            EXPECT_EQ(std::memcmp(got.data(), want[size_t(c)].data(), got.size() * sizeof(float)), 0)
                << path << ": part " << pi << " channel " << img.parts[pi].channels[size_t(c)] << " differs";
        }
    }
}

TEST(ExrRead, CoreReaderPlanesAreTheClassicReadersBits)
{
    ssdo_test::TempDir dir;
    // Two scanline parts (OIIO writes no file mixing scanline and tiled parts), runs with
    // a gap read through and channels far apart read separately; then a tiled part.
    // Every compression: those the core reader takes, and those left to the classic one.
    for (const char* c : {"none", "rle", "zips", "zip", "piz", "pxr24", "b44", "dwaa"}) {
        SCOPED_TRACE(c);
        const std::string parts = dir.file(std::string("parts_") + c + ".exr");
        const std::vector<std::string> names = {"A", "N.X", "N.Y", "N.Z", "P.X", "Z", "a",
                                                "b", "c",   "d",   "e",   "f",   "g"};
        write_file(parts, {{203, 77, 5, -3, 0, c, names, {1, 1, 0, 1, 0, 0, 1, 1, 1, 1, 1, 1, 1}},
                           {40, 33, 0, 2, 0, c, {"albedo.B", "albedo.G", "albedo.R"}, {0, 0, 0}}});
        expect_classic_bits(parts, {{0, 1, 2, 3, 5, 12}, {0, 1, 2}});
    }
    const std::string tiled = dir.file("tiled.exr");
    write_file(tiled, {{70, 50, 0, 0, 32, "piz", {"B", "G", "R", "depth"}, {1, 1, 1, 0}}});
    expect_classic_bits(tiled, {{0, 3}});
    // Tiles of one type: read natively (float) or natively and converted here (half).
    for (bool half : {false, true}) {
        const std::string one = dir.file(half ? "tiled_half.exr" : "tiled_float.exr");
        write_file(one, {{70, 50, 3, 1, 16, "zip", {"B", "G", "R"}, {half, half, half}}});
        expect_classic_bits(one, {{0, 1, 2}});
    }
}

}  // namespace
