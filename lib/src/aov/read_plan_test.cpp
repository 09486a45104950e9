// SPDX-License-Identifier: Apache-2.0
// The plan's header-level half in read_frame(): roles no planned effect needs are never
// read (ReadOptions::roles_wanted), so a corrupt part holding only them cannot fail a run.
#include <ssdo/compute.h>
#include <ssdo/io.h>
#include <ssdo/plan.h>
#include <ssdo/scene.h>

#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

// Re-writes a single-part scene EXR as two parts: "geometry" (P, N, Z, A and the camera
// matrices) and "lighting" (albedo, direct; uncompressed, written last, so that cutting
// the file's tail corrupts only it). Returns the byte size of the lighting part's pixels.
size_t split_into_parts(const std::string& in_path, const std::string& out_path)
{
    auto in = OIIO::ImageInput::open(in_path);
    EXPECT_TRUE(in);
    if (!in)
        return 0;
    const OIIO::ImageSpec spec = in->spec();
    std::vector<float> px(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeFloat, px.data()));
    in->close();
    const std::vector<std::vector<std::string>> groups = {
        {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "Z", "A"},
        {"albedo.R", "albedo.G", "albedo.B", "direct.R", "direct.G", "direct.B"}};
    std::vector<OIIO::ImageSpec> specs;
    for (size_t g = 0; g < groups.size(); ++g) {
        OIIO::ImageSpec s(spec.width, spec.height, int(groups[g].size()), OIIO::TypeFloat);
        s.channelnames = groups[g];
        s.full_width = spec.full_width, s.full_height = spec.full_height;
        if (g == 0)
            for (const auto& a : spec.extra_attribs)
                if (a.name().string().rfind("worldTo", 0) == 0)
                    s.attribute(a.name().string(), a.type(), a.data());
        s.attribute("compression", g == 0 ? "zip" : "none");
        s.attribute("oiio:subimagename", g == 0 ? "geometry" : "lighting");
        specs.push_back(s);
    }
    auto out = OIIO::ImageOutput::create(out_path);
    EXPECT_TRUE(out && out->open(out_path, int(specs.size()), specs.data()));
    const size_t n = size_t(spec.width) * size_t(spec.height);
    for (size_t g = 0; g < groups.size(); ++g) {
        if (g > 0) {
            EXPECT_TRUE(out->open(out_path, specs[g], OIIO::ImageOutput::AppendSubimage));
        }
        std::vector<float> buf(n * groups[g].size());
        for (size_t c = 0; c < groups[g].size(); ++c) {
            const int src = spec.channelindex(groups[g][c]);
            EXPECT_GE(src, 0) << groups[g][c];
            for (size_t i = 0; i < n; ++i)
                buf[i * groups[g].size() + c] = px[i * size_t(spec.nchannels) + size_t(src)];
        }
        EXPECT_TRUE(out->write_image(OIIO::TypeFloat, buf.data())) << out->geterror();
    }
    EXPECT_TRUE(out->close());
    return n * groups[1].size() * sizeof(float);
}

}  // namespace

TEST(IoReadPlan, CorruptLightingPartDoesNotFailAnAoOnlyRead)
{
    ssdo_test::TempDir dir;
    ssdo::Scene scene;
    ASSERT_TRUE(ssdo::make_builtin_scene(scene, "cornell", 64, 48));
    ssdo::SceneRender render;
    ASSERT_TRUE(ssdo::render_scene(render, scene, 1));
    const std::string single = dir.file("single.exr"), intact = dir.file("intact.exr"),
                      corrupt = dir.file("corrupt.exr");
    ASSERT_TRUE(ssdo::write_scene_exr(single, render, scene));
    split_into_parts(single, intact);
    const size_t light_bytes = split_into_parts(single, corrupt);
    ASSERT_GT(light_bytes, 0u);
    fs::resize_file(corrupt, fs::file_size(corrupt) - light_bytes / 2);  // half the lighting part is gone

    // Everything read: the corruption is real and fails the read.
    ssdo::Frame f;
    ssdo::Status st = ssdo::read_frame(f, corrupt);
    ASSERT_FALSE(st) << "the truncated lighting part must fail a read that needs it";
    EXPECT_NE(st.message().find("lighting"), std::string::npos) << st.message();

    // --effects ao: the plan wants neither albedo nor direct light; the read succeeds.
    ssdo::Settings ao;
    ao.effects = ssdo::kEffectAO;
    ssdo::ReadOptions ro;
    ro.roles_wanted = ssdo::plan_read_roles(ao);
    ASSERT_EQ(ro.roles_wanted, 0u);
    ssdo::AovReport rep;
    st = ssdo::read_frame(f, corrupt, ro, &rep);
    ASSERT_TRUE(st) << st.message();
    EXPECT_TRUE(f.albedo.empty());
    EXPECT_TRUE(f.direct.empty());
    ASSERT_EQ(rep.not_read.size(), 2u);
    for (const auto& r : rep.not_read) {
        EXPECT_TRUE(r.role == "albedo" || r.role == "direct") << r.role;
        EXPECT_NE(r.part.find("lighting"), std::string::npos) << r.part;
    }
    for (const auto& r : rep.roles)
        EXPECT_TRUE(r.role != "albedo" && r.role != "direct") << r.role << " is listed as read";
    ASSERT_EQ(rep.channels_read.size(), 1u) << "only the geometry part is decoded";
    EXPECT_NE(rep.channels_read[0].find("geometry"), std::string::npos) << rep.channels_read[0];
    EXPECT_EQ(rep.channels_read[0].find("albedo"), std::string::npos) << rep.channels_read[0];

    // The same SSAO as a full read of the intact file: skipping the read loses nothing.
    ssdo::Frame full;
    ssdo::AovReport full_rep;
    ASSERT_TRUE(ssdo::read_frame(full, intact, {}, &full_rep));
    EXPECT_FALSE(full.albedo.empty());
    EXPECT_FALSE(full.direct.empty());
    EXPECT_TRUE(full_rep.not_read.empty());
    ASSERT_EQ(full_rep.channels_read.size(), 2u);
    EXPECT_EQ(f.position, full.position);
    EXPECT_EQ(f.normal, full.normal);
    EXPECT_EQ(f.valid, full.valid);
    ssdo::Result a, b;
    ASSERT_TRUE(ssdo::compute(a, f, ssdo::Environment::constant(1, 1, 1), ao));
    ASSERT_TRUE(ssdo::compute(b, full, ssdo::Environment::constant(1, 1, 1), ao));
    EXPECT_EQ(a.ao, b.ao);
}

TEST(IoReadPlan, AlbedoFreeDirectLightingBringsTheAlbedo)
{
    // Cycles' DiffDir is albedo-free: the bounce's sender radiance is DiffCol × DiffDir, so
    // wanting the direct light alone still reads the albedo.
    ssdo_test::TempDir dir;
    ssdo::Scene scene;
    ASSERT_TRUE(ssdo::make_builtin_scene(scene, "cornell", 32, 24));
    ssdo::SceneRender render;
    ASSERT_TRUE(ssdo::render_scene(render, scene, 1));
    const std::string path = dir.file("scene.exr");
    ASSERT_TRUE(ssdo::write_scene_exr(path, render, scene));
    ssdo::ReadOptions ro;
    ro.roles_wanted = ssdo::kReadDirect;
    ro.aov_overrides = {{"direct", ":lighting"}};
    ssdo::Frame f;
    ssdo::AovReport rep;
    ssdo::Status st = ssdo::read_frame(f, path, ro, &rep);
    ASSERT_TRUE(st) << st.message();
    EXPECT_FALSE(f.albedo.empty());
    EXPECT_FALSE(f.direct.empty());
    EXPECT_TRUE(rep.not_read.empty());
    // Radiance direct light without the albedo: the albedo stays unread.
    ro.aov_overrides.clear();
    ASSERT_TRUE(ssdo::read_frame(f, path, ro, &rep));
    EXPECT_TRUE(f.albedo.empty());
    EXPECT_FALSE(f.direct.empty());
    ASSERT_EQ(rep.not_read.size(), 1u);
    EXPECT_EQ(rep.not_read[0].role, "albedo");
}
