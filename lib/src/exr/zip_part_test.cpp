// SPDX-License-Identifier: Apache-2.0
// zip_part_file (exr/zip_part.h): OpenEXR reads back the exact values written (float
// bits; half as Imath::half rounds), over ZIP and ZIPS, a window off the origin whose last
// chunk is partial, chunks that compress and chunks of noise that do not (stored as
// packed); and the bytes do not depend on the thread count.

#include "exr/zip_part.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfInputFile.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace {

TEST(ExrZipPart, OpenExrReadsBackTheValuesWritten)
{
    const int W = 37, H = 35, x0 = -4, y0 = 7;  // 3 chunks of 16 lines, the last of 3
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1000.0f, 1000.0f);
    // "rgb": 3 interleaved channels (the top half noise, the rest smooth); "ao": 1 channel.
    std::vector<float> rgb(size_t(W) * H * 3), ao(size_t(W) * H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const size_t i = size_t(y) * W + size_t(x);
            for (int c = 0; c < 3; ++c)
                rgb[i * 3 + size_t(c)] = y < 16 ? u(rng) : float(x) * 0.25f + float(c);
            ao[i] = x % 5 == 0 ? 0.0f : 1.0f / float(1 + x + y);
        }
    const std::vector<ssdo::exr::ChannelSource> src = {
        {"C.R", rgb.data(), 3}, {"C.G", rgb.data() + 1, 3}, {"C.B", rgb.data() + 2, 3}, {"AO.Y", ao.data(), 1}};
    for (Imf::Compression comp : {Imf::ZIP_COMPRESSION, Imf::ZIPS_COMPRESSION})
        for (bool half : {false, true}) {
            SCOPED_TRACE(std::string(comp == Imf::ZIP_COMPRESSION ? "zip" : "zips") + (half ? " half" : " float"));
            const Imath::Box2i dw(Imath::V2i(x0, y0), Imath::V2i(x0 + W - 1, y0 + H - 1));
            Imf::Header h(dw, dw);
            h.compression() = comp;
            h.zipCompressionLevel() = 4;
            for (const auto& s : src)
                h.channels().insert(s.name, Imf::Channel(half ? Imf::HALF : Imf::FLOAT));
            ASSERT_TRUE(ssdo::exr::zip_part_supported(h));
            const std::string bytes = ssdo::exr::zip_part_file(h, src, 3);
            EXPECT_EQ(bytes, ssdo::exr::zip_part_file(h, src, 1)) << "the bytes depend on the thread count";

            ssdo::exr::MemoryIStream is(bytes);
            Imf::InputFile in(is, 1);
            EXPECT_EQ(in.header().compression(), comp);
            std::vector<std::vector<float>> got(src.size(), std::vector<float>(size_t(W) * H));
            Imf::FrameBuffer fb;
            for (size_t k = 0; k < src.size(); ++k)
                fb.insert(src[k].name, Imf::Slice::Make(Imf::FLOAT, got[k].data(), dw, sizeof(float),
                                                        size_t(W) * sizeof(float)));
            in.setFrameBuffer(fb);
            in.readPixels(dw.min.y, dw.max.y);
            for (size_t k = 0; k < src.size(); ++k)
                for (size_t i = 0; i < size_t(W) * H; ++i) {
                    const float v = src[k].data[i * src[k].stride];
                    const float want = half ? float(Imath::half(v)) : v;
                    ASSERT_EQ(std::memcmp(&got[k][i], &want, 4), 0)
                        << src[k].name << " pixel " << i << ": " << got[k][i] << " against " << want;
                }
        }
}

}  // namespace
