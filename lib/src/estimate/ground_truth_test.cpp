// SPDX-License-Identifier: Apache-2.0
// The screen-space estimators against ground truth: the brute-force Embree reference on
// the built-in scenes (same definitions), and Blender Cycles' ray-traced passes on the
// real-renderer fixture tests/data/spheres.exr.
#include <ssdo/ssdo.h>

#include "test_util.h"

#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>

using namespace ssdo;

namespace {

// RMSE bounds per layer. Each bound is the value measured when the defaults were tuned
// (in the comment) plus ~30 % headroom. What they contain: the reference's own Monte-Carlo
// noise (256 cosine-weighted rays: per-pixel σ ≤ 0.03 on AO, ≈ 0.015 RMSE over an image),
// the estimators' sampling noise, and the screen-space method's known, systematic errors —
// occluders off-screen or hidden, and the depth buffer's thickness model, which calls
// samples behind a thin or distant-in-depth surface occluded (the dark bands beside the
// pillars; issue 5's depth peeling is what removes those).
struct SceneCase {
    const char* name;
    double ao, direct, indirect;
};

}  // namespace

TEST(GroundTruth, BuiltinScenesAgainstEmbreeReference)
{
    const SceneCase cases[] = {
        {"cornell", 0.065, 0.05, 0.045},  // measured 0.049, 0.036, 0.033
        {"spheres", 0.03, 0.025, 0.012},  // measured 0.021, 0.016, 0.007
        {"pillars", 0.045, 0.035, 0.015}, // measured 0.034, 0.025, 0.009
    };
    for (const SceneCase& sc : cases) {
        const char* name = sc.name;
        Scene scene;
        ASSERT_TRUE(make_builtin_scene(scene, name, 200, 150));
        SceneRender render;
        ASSERT_TRUE(render_scene(render, scene));
        Frame f;
        ASSERT_TRUE(scene_frame(f, render, scene));
        Environment env = Environment::constant(scene.sky[0], scene.sky[1], scene.sky[2]);
        Settings s;
        Result ss, ref;
        ASSERT_TRUE(compute(ss, f, env, s));
        ReferenceOptions ro;
        ro.samples = 256;
        ASSERT_TRUE(reference_compute(ref, f, scene, env, s, ro));
        auto m = ssdo_test::interior_mask(f);
        double e_ao = ssdo_test::rmse(ss.ao, ref.ao, 1, m), e_dir = ssdo_test::rmse(ss.direct, ref.direct, 3, m),
               e_ind = ssdo_test::rmse(ss.indirect, ref.indirect, 3, m);
        EXPECT_LT(e_ao, sc.ao) << name;
        EXPECT_LT(e_dir, sc.direct) << name;
        EXPECT_LT(e_ind, sc.indirect) << name;
        RecordProperty(std::string(name) + "_rmse", std::to_string(e_ao) + " " + std::to_string(e_dir) + " " +
                                                        std::to_string(e_ind));
    }
}

TEST(GroundTruth, CyclesFixture)
{
    const std::string path = ssdo_test::data_path("spheres.exr");
    Frame f;
    ASSERT_TRUE(read_frame(f, path));
    Environment env;
    ASSERT_TRUE(Environment::load(env, ssdo_test::data_path("spheres_env.exr"), Environment::Up::Z, 0));
    Result r;
    ASSERT_TRUE(compute(r, f, env, Settings{}));
    // Cycles' own passes, read straight from the file.
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in);
    const auto& spec = in->spec();
    std::vector<float> px(f.pixels() * size_t(spec.nchannels));
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    auto layer = [&](const std::string& base, int channels) {
        std::vector<float> out(f.pixels() * size_t(channels));
        const char* suffix[3] = {".R", ".G", ".B"};
        for (int c = 0; c < channels; ++c) {
            int idx = spec.channelindex(base + suffix[c]);
            EXPECT_GE(idx, 0) << base;
            for (size_t i = 0; i < f.pixels(); ++i)
                out[i * size_t(channels) + size_t(c)] = px[i * size_t(spec.nchannels) + size_t(idx)];
        }
        return out;
    };
    auto m = ssdo_test::interior_mask(f);
    double e_ao = ssdo_test::rmse(r.ao, layer("ViewLayer.AO", 1), 1, m);
    double e_dir = ssdo_test::rmse(r.direct, layer("ViewLayer.DiffDir", 3), 3, m);
    double e_ind = ssdo_test::rmse(r.indirect, layer("ViewLayer.DiffInd", 3), 3, m);
    // Bounds = measured at default settings (0.021, 0.045, 0.037) + ~30 %. Beyond the
    // screen-space errors above, Cycles' DiffDir has unbounded visibility (SSDO_direct only
    // sees occluders within r_max = 1), and DiffInd gathers light from the whole scene
    // while SSDO_indirect sees senders within r_max only: those two differ by definition.
    EXPECT_LT(e_ao, 0.03);
    EXPECT_LT(e_dir, 0.06);
    EXPECT_LT(e_ind, 0.05);
    RecordProperty("cycles_rmse", std::to_string(e_ao) + " " + std::to_string(e_dir) + " " + std::to_string(e_ind));
}
