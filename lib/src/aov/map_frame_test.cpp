// SPDX-License-Identifier: Apache-2.0
// map_frame(): an AovImage built in memory (with OIIO, as a host holding an image would)
// maps to the Frame read_frame() gives for the file, bit for bit, with the same report.

#include <ssdo/io.h>

#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

namespace {

// Every part of `path`, every channel, as plain data (strings; float and double
// attributes such as worldToCamera).
ssdo::AovImage image_from_file(const std::string& path)
{
    ssdo::AovImage img;
    img.name = "<in memory>";
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    for (int s = 0; in && in->seek_subimage(s, 0); ++s) {
        const OIIO::ImageSpec& sp = in->spec();
        ssdo::AovPart p;
        p.name = sp.get_string_attribute("oiio:subimagename", sp.get_string_attribute("name"));
        p.x = sp.x, p.y = sp.y, p.width = sp.width, p.height = sp.height;
        p.full_x = sp.full_x, p.full_y = sp.full_y, p.full_width = sp.full_width, p.full_height = sp.full_height;
        p.channels.assign(sp.channelnames.begin(), sp.channelnames.end());
        for (const auto& a : sp.extra_attribs) {
            ssdo::AovAttribute at;
            at.name = a.name().string();
            const size_t n = size_t(a.nvalues()) * a.type().numelements() * a.type().aggregate;
            if (a.type() == OIIO::TypeString && a.nvalues() == 1) {
                at.kind = ssdo::AovAttribute::Kind::String;
                at.text = a.get_string();
            } else if (a.type().basetype == OIIO::TypeDesc::FLOAT) {
                at.kind = ssdo::AovAttribute::Kind::Float;
                const float* f = static_cast<const float*>(a.data());
                at.numbers.assign(f, f + n);
            }
            p.attributes.push_back(at);
        }
        std::vector<float> all(size_t(sp.width) * size_t(sp.height) * size_t(sp.nchannels));
        EXPECT_TRUE(in->read_image(s, 0, 0, sp.nchannels, OIIO::TypeFloat, all.data())) << in->geterror();
        p.planes.resize(size_t(sp.nchannels));
        for (size_t c = 0; c < p.planes.size(); ++c) {
            p.planes[c].resize(size_t(sp.width) * size_t(sp.height));
            for (size_t i = 0; i < p.planes[c].size(); ++i)
                p.planes[c][i] = all[i * size_t(sp.nchannels) + c];
        }
        img.parts.push_back(std::move(p));
    }
    return img;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b)
{
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

TEST(MapFrame, EqualsReadFrameOnTheCyclesFixture)
{
    const std::string path = ssdo_test::data_path("spheres.exr");
    ssdo::Frame from_file, from_memory;
    ssdo::AovReport file_report, memory_report;
    ASSERT_TRUE(ssdo::read_frame(from_file, path, {}, &file_report, 2));
    const ssdo::AovImage img = image_from_file(path);
    ssdo::Status st = ssdo::map_frame(from_memory, img, {}, &memory_report, 1);
    ASSERT_TRUE(st) << st.message();
    EXPECT_EQ(from_file.width, from_memory.width);
    EXPECT_EQ(from_file.height, from_memory.height);
    EXPECT_EQ(from_file.camera.source, from_memory.camera.source);
    EXPECT_EQ(from_file.camera.world_to_camera, from_memory.camera.world_to_camera);
    EXPECT_TRUE(same_bits(from_file.position, from_memory.position));
    EXPECT_TRUE(same_bits(from_file.normal, from_memory.normal));
    EXPECT_TRUE(same_bits(from_file.albedo, from_memory.albedo));
    EXPECT_TRUE(same_bits(from_file.direct, from_memory.direct));
    EXPECT_EQ(from_file.valid, from_memory.valid);
    EXPECT_EQ(file_report.to_string(), memory_report.to_string());
}

TEST(MapFrame, AMissingPlaneNamesThePartAndChannel)
{
    ssdo::AovImage img = image_from_file(ssdo_test::data_path("spheres.exr"));
    ASSERT_FALSE(img.parts.empty());
    ssdo::AovPart& p = img.parts[0];
    size_t normal = 0;
    while (normal < p.channels.size() && p.channels[normal].find("Normal.X") == std::string::npos)
        ++normal;
    ASSERT_LT(normal, p.channels.size());
    p.planes[normal].clear();
    ssdo::Frame f;
    ssdo::Status st = ssdo::map_frame(f, img);
    ASSERT_FALSE(st);
    EXPECT_NE(st.message().find("<in memory>: part 0"), std::string::npos) << st.message();
    EXPECT_NE(st.message().find(p.channels[normal] + " (normal) has no pixels"), std::string::npos) << st.message();
    // A channel no role needs may have no plane.
    img = image_from_file(ssdo_test::data_path("spheres.exr"));
    ssdo::AovPart& q = img.parts[0];
    for (size_t c = 0; c < q.channels.size(); ++c)
        if (q.channels[c].find(".AO.") != std::string::npos || q.channels[c].find(".Env.") != std::string::npos)
            q.planes[c].clear();
    EXPECT_TRUE(ssdo::map_frame(f, img));
}

}  // namespace
