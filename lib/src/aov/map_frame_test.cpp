// SPDX-License-Identifier: Apache-2.0
// map_frame(): an AovImage built in memory (with OIIO, as a host holding an image would)
// maps to the Frame read_frame() gives for the file, bit for bit, with the same report.

#include <ssdo/io.h>

#include "test_util.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

namespace {

ssdo::AovImage image_from_file(const std::string& path)
{
    return ssdo_test::aov_image_from_file(path, "<in memory>");
}

using ssdo_test::same_bits;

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
