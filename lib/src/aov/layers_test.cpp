// SPDX-License-Identifier: Apache-2.0
// read_depth_layers() (io.h): the pillars scene's second surface written as a `Zback`
// channel, as a deep part and as a separately peeled part, read back and compared with the
// same layer made in memory; bad layers; an extra view (PeelInputs::views) against the
// reference.
#include <ssdo/compute.h>
#include <ssdo/io.h>
#include <ssdo/peel.h>
#include <ssdo/reference.h>
#include <ssdo/scene.h>

#include "scene/test_scenes.h"
#include "test_util.h"

#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imageio.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

using namespace ssdo;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The first and second hits of every pixel's primary ray of `f` against `mesh` (camera
// space of f): planar depths, inf where there is none. The second is what a renderer
// writes as a back-face / second-hit depth (`Zback`).
struct Hits {
    std::vector<float> z1, z2, z3;
};

Hits primary_hits(const Frame& f, const Mesh& mesh)
{
    Occluders occ;
    PeelInputs in;
    in.first_layer = false;
    in.mesh = &mesh;
    EXPECT_TRUE(build_occluders(occ, f, in));
    Hits h;
    h.z1.assign(f.pixels(), kInf), h.z2 = h.z1, h.z3 = h.z1;
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            const size_t i = size_t(y) * size_t(f.width) + size_t(x);
            float o[3], d[3];
            f.camera.ray_origin(float(x + f.origin_x) + 0.5f, float(y + f.origin_y) + 0.5f, o);
            f.camera.ray_direction(float(x + f.origin_x) + 0.5f, float(y + f.origin_y) + 0.5f, d);
            float t = 0, t0 = 0;
            std::vector<float>* out[3] = {&h.z1, &h.z2, &h.z3};
            for (int k = 0; k < 3; ++k) {
                if (!occ.intersect(o, d, t0, kInf, t))
                    break;
                (*out[k])[i] = t * -d[2];  // planar depth
                t0 = t + 1e-4f * std::fmax(1.0f, t);
            }
        }
    return h;
}

// The in-memory layer of planar depths `z` over f (as peel_test's second_hit_layer, but
// through the depth, the way a file stores it).
DepthLayer layer_of(const Frame& f, const std::vector<float>& z, const std::string& name)
{
    DepthLayer L;
    L.name = name;
    L.position.assign(3 * f.pixels(), 0.0f);
    L.valid.assign(f.pixels(), 0);
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            const size_t i = size_t(y) * size_t(f.width) + size_t(x);
            if (!(z[i] > 0 && z[i] < 1e10f))
                continue;
            f.camera.unproject_planar(float(x + f.origin_x) + 0.5f, float(y + f.origin_y) + 0.5f, z[i],
                                      &L.position[3 * i]);
            L.valid[i] = 1;
        }
    return L;
}

// A flat EXR image: spec + interleaved floats.
struct Flat {
    OIIO::ImageSpec spec;
    std::vector<float> pixels;
};

Flat read_flat(const std::string& path)
{
    Flat f;
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in);
    f.spec = in->spec();
    f.pixels.resize(size_t(f.spec.width) * size_t(f.spec.height) * size_t(f.spec.nchannels));
    EXPECT_TRUE(in->read_image(0, 0, 0, f.spec.nchannels, OIIO::TypeFloat, f.pixels.data()));
    return f;
}

// `base` with one more channel `name` = values.
Flat with_channel(const Flat& base, const std::string& name, const std::vector<float>& values)
{
    Flat f;
    f.spec = base.spec;
    const int nc = base.spec.nchannels;
    f.spec.nchannels = nc + 1;
    f.spec.channelnames.push_back(name);
    f.spec.channelformats.clear();
    const size_t n = size_t(base.spec.width) * size_t(base.spec.height);
    f.pixels.resize(n * size_t(nc + 1));
    for (size_t i = 0; i < n; ++i) {
        for (int c = 0; c < nc; ++c)
            f.pixels[i * size_t(nc + 1) + size_t(c)] = base.pixels[i * size_t(nc) + size_t(c)];
        f.pixels[i * size_t(nc + 1) + size_t(nc)] = values[i];
    }
    return f;
}

// A further part: flat (`flat`) or deep (`deep`).
struct Part {
    std::string name;
    const Flat* flat = nullptr;
    const OIIO::DeepData* deep = nullptr;
    OIIO::ImageSpec deep_spec;
};

void write_parts(const std::string& path, const std::vector<Part>& parts)
{
    std::vector<OIIO::ImageSpec> specs;
    for (const Part& p : parts) {
        OIIO::ImageSpec s = p.flat ? p.flat->spec : p.deep_spec;
        s.attribute("oiio:subimagename", p.name);
        specs.push_back(s);
    }
    auto out = OIIO::ImageOutput::create(path);
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open(path, int(specs.size()), specs.data())) << out->geterror();
    for (size_t k = 0; k < parts.size(); ++k) {
        if (k > 0) {
            ASSERT_TRUE(out->open(path, specs[k], OIIO::ImageOutput::AppendSubimage)) << out->geterror();
        }
        if (parts[k].flat) {
            ASSERT_TRUE(out->write_image(OIIO::TypeFloat, parts[k].flat->pixels.data())) << out->geterror();
        } else {
            ASSERT_TRUE(out->write_deep_image(*parts[k].deep)) << out->geterror();
        }
    }
    ASSERT_TRUE(out->close());
}

// A deep part over `like`'s window: per pixel the given depths (inf = none), written in
// the order given (back to front here, so the reader must sort), alpha 1.
void deep_part(Part& p, const OIIO::ImageSpec& like, OIIO::DeepData& dd, const std::vector<const std::vector<float>*>& z)
{
    OIIO::ImageSpec s(like.width, like.height, 2, OIIO::TypeFloat);
    s.x = like.x, s.y = like.y, s.full_x = like.full_x, s.full_y = like.full_y;
    s.full_width = like.full_width, s.full_height = like.full_height;
    s.channelnames = {"A", "Z"};
    s.alpha_channel = 0, s.z_channel = 1;
    s.deep = true;
    s.attribute("compression", "zips");
    dd.init(s);
    const size_t n = size_t(like.width) * size_t(like.height);
    for (size_t i = 0; i < n; ++i) {
        std::vector<float> d;
        for (auto it = z.rbegin(); it != z.rend(); ++it)
            if ((**it)[i] < 1e10f)
                d.push_back((**it)[i]);
        dd.set_samples(int64_t(i), int(d.size()));
        for (size_t k = 0; k < d.size(); ++k) {
            dd.set_deep_value(int64_t(i), 0, int(k), 1.0f);
            dd.set_deep_value(int64_t(i), 1, int(k), d[k]);
        }
    }
    p.deep_spec = s;
    p.deep = &dd;
}

Settings precise()
{
    Settings s;
    s.samples = 256;
    s.interleave = 1;
    s.blur = false;
    return s;
}

// The pillars scene written to `dir`/aovs.exr and read back, with its mesh and hits.
struct Pillars {
    Scene scene;
    std::string path;
    Frame frame;  // read from the file
    Hits hits;
    Flat flat;
};

Pillars make_pillars(const ssdo_test::TempDir& dir, int W, int H)
{
    Pillars p;
    EXPECT_TRUE(make_builtin_scene(p.scene, "pillars", W, H));
    SceneRender r;
    EXPECT_TRUE(render_scene(r, p.scene));
    p.path = dir.file("aovs.exr");
    EXPECT_TRUE(write_scene_exr(p.path, r, p.scene));
    EXPECT_TRUE(read_frame(p.frame, p.path));
    p.hits = primary_hits(p.frame, p.scene.mesh);
    p.flat = read_flat(p.path);
    return p;
}

bool same_layer(const DepthLayer& a, const DepthLayer& b, float rel, std::string& why)
{
    if (a.valid != b.valid) {
        why = "valid masks differ";
        return false;
    }
    for (size_t i = 0; i < a.valid.size(); ++i) {
        if (!a.valid[i])
            continue;
        for (int k = 0; k < 3; ++k) {
            const float x = a.position[3 * i + size_t(k)], y = b.position[3 * i + size_t(k)];
            if (!(std::fabs(x - y) <= rel * std::fmax(1.0f, std::fabs(y)))) {
                why = "pixel " + std::to_string(i) + " component " + std::to_string(k) + ": " + std::to_string(x) +
                      " vs " + std::to_string(y);
                return false;
            }
        }
    }
    return true;
}

}  // namespace

TEST(DepthLayers, FileLayersEqualInMemoryLayers)
{
    ssdo_test::TempDir dir;
    Pillars p = make_pillars(dir, 160, 120);
    const Frame& f = p.frame;
    const DepthLayer mem = layer_of(f, p.hits.z2, "Zback");
    size_t nback = 0;
    for (auto v : mem.valid)
        nback += v;
    ASSERT_GT(nback, 400u);  // the pillars' back faces (floor and wall are open planes)

    // (a) a Zback channel beside Z in the same part.
    const Flat zback = with_channel(p.flat, "Zback", p.hits.z2);
    write_parts(dir.file("zback.exr"), {{"rgba", &zback, nullptr, {}}});
    Frame fz;
    ASSERT_TRUE(read_frame(fz, dir.file("zback.exr")));
    std::vector<DepthLayer> a;
    std::string rep;
    Status st = read_depth_layers(a, fz, dir.file("zback.exr"), {}, &rep);
    ASSERT_TRUE(st) << st.message();
    std::printf("%s", rep.c_str());
    ASSERT_EQ(a.size(), 1u) << rep;
    EXPECT_EQ(a[0].name, "Zback");
    EXPECT_NE(rep.find("planar depth"), std::string::npos) << rep;
    // Bitwise: the file stores the very float planar depth the in-memory layer unprojects,
    // through the same camera (the frame read from the file) and the same unproject_planar().
    std::string why;
    EXPECT_TRUE(same_layer(a[0], mem, 0.0f, why)) << why;
    EXPECT_EQ(a[0].position, mem.position);

    // (b) a deep file (OIIO writes no mixed flat/deep multi-part file, and renderers write
    // deep output to a file of its own): per pixel the first, second and third hit, stored
    // back to front. No main depth there: read as planar depth.
    OIIO::DeepData dd;
    Part deep;
    deep.name = "deep";
    deep_part(deep, p.flat.spec, dd, {&p.hits.z1, &p.hits.z2, &p.hits.z3});
    write_parts(dir.file("deep.exr"), {deep});
    std::vector<DepthLayer> b;
    st = read_depth_layers(b, f, dir.file("deep.exr"), {}, &rep);
    ASSERT_TRUE(st) << st.message();
    std::printf("%s", rep.c_str());
    // Samples 1 and 2 (the first is the visible surface) → two layers: second and third hits.
    ASSERT_EQ(b.size(), 2u) << rep;
    EXPECT_TRUE(same_layer(b[0], mem, 0.0f, why)) << why;
    EXPECT_TRUE(same_layer(b[1], layer_of(f, p.hits.z3, "third"), 0.0f, why)) << why;
    // The deep file as a frame's own input: it holds no flat AOVs, and the error says that
    // and what to do instead of "no normal AOV found".
    Frame from_deep;
    st = read_frame(from_deep, dir.file("deep.exr"));
    ASSERT_FALSE(st);
    EXPECT_NE(st.message().find("deep.exr: every part is deep (1 part"), std::string::npos) << st.message();
    EXPECT_NE(st.message().find("--layers-from"), std::string::npos) << st.message();

    // (c) a separately peeled part holding only Z.
    Flat peel;
    peel.spec = OIIO::ImageSpec(p.flat.spec.width, p.flat.spec.height, 1, OIIO::TypeFloat);
    peel.spec.x = p.flat.spec.x, peel.spec.y = p.flat.spec.y;
    peel.spec.full_width = p.flat.spec.full_width, peel.spec.full_height = p.flat.spec.full_height;
    peel.spec.channelnames = {"Z"};
    peel.pixels = p.hits.z2;
    write_parts(dir.file("parts.exr"), {{"rgba", &p.flat, nullptr, {}}, {"peel2", &peel, nullptr, {}}});
    Frame fp;
    ASSERT_TRUE(read_frame(fp, dir.file("parts.exr")));
    std::vector<DepthLayer> c;
    st = read_depth_layers(c, fp, dir.file("parts.exr"), {}, &rep);
    ASSERT_TRUE(st) << st.message();
    std::printf("%s", rep.c_str());
    ASSERT_EQ(c.size(), 1u) << rep;
    EXPECT_EQ(c[0].name, "peel2");
    EXPECT_TRUE(same_layer(c[0], mem, 0.0f, why)) << why;

    // A part that only repeats the first layer's depth (a beauty part's Z): no surface
    // beyond the first, dropped and said.
    Flat beauty = peel;
    beauty.pixels = p.hits.z1;
    write_parts(dir.file("beautyz.exr"), {{"rgba", &p.flat, nullptr, {}}, {"beauty", &beauty, nullptr, {}}});
    std::vector<DepthLayer> dup;
    ASSERT_TRUE(read_depth_layers(dup, fp, dir.file("beautyz.exr"), {}, &rep)) << rep;
    EXPECT_TRUE(dup.empty()) << rep;
    EXPECT_NE(rep.find("first layer's own surface"), std::string::npos) << rep;

    // A file with no further layer: none, and no error.
    std::vector<DepthLayer> none{mem};
    ASSERT_TRUE(read_depth_layers(none, f, p.path, {}, &rep));
    EXPECT_TRUE(none.empty()) << rep;

    // The same occluders, hence the same bits: file layers and in-memory layers.
    PeelInputs in_file, in_mem;
    in_file.layers = a;
    in_mem.layers = {mem};
    Occluders of, om;
    ASSERT_TRUE(build_occluders(of, fz, in_file));
    ASSERT_TRUE(build_occluders(om, fz, in_mem));
    const Environment env = Environment::constant(0.6f, 0.7f, 0.9f);
    Result rf, rm;
    ASSERT_TRUE(compute(rf, fz, env, Settings{}, of));
    ASSERT_TRUE(compute(rm, fz, env, Settings{}, om));
    EXPECT_EQ(rf.ao, rm.ao);
    EXPECT_EQ(rf.direct, rm.direct);
}

TEST(DepthLayers, PositionLayerAndRayDepth)
{
    // A second *position* AOV (world space, as the main P) and a ray-distance depth
    // convention: a Pback layer equals the in-memory layer to float rounding of the
    // world → camera transform; a file whose depth is ray distance (Z declared ray with
    // --aov) gets its Z2 read as ray distance too.
    ssdo_test::TempDir dir;
    Pillars p = make_pillars(dir, 96, 72);
    const Frame& f = p.frame;
    const DepthLayer mem = layer_of(f, p.hits.z2, "mem");
    Mat4d c2w;
    ASSERT_TRUE(mat4_inverse(f.camera.world_to_camera, c2w));
    std::vector<float> P[3], Zray(f.pixels(), kInf), Z2ray(f.pixels(), kInf);
    for (auto& v : P)
        v.assign(f.pixels(), 0.0f);
    for (size_t i = 0; i < f.pixels(); ++i) {
        if (mem.valid[i]) {
            const float* q = &mem.position[3 * i];
            for (int r = 0; r < 3; ++r)
                P[r][i] = float(c2w[size_t(4 * r)] * q[0] + c2w[size_t(4 * r + 1)] * q[1] +
                                c2w[size_t(4 * r + 2)] * q[2] + c2w[size_t(4 * r + 3)]);
            Z2ray[i] = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        }
        if (f.valid[i]) {
            const float* q = &f.position[3 * i];
            Zray[i] = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        }
    }
    Flat x = with_channel(with_channel(with_channel(p.flat, "Pback.X", P[0]), "Pback.Y", P[1]), "Pback.Z", P[2]);
    write_parts(dir.file("pback.exr"), {{"rgba", &x, nullptr, {}}});
    Frame fx;
    ASSERT_TRUE(read_frame(fx, dir.file("pback.exr")));
    std::vector<DepthLayer> layers;
    std::string rep;
    ASSERT_TRUE(read_depth_layers(layers, fx, dir.file("pback.exr"), {}, &rep)) << rep;
    ASSERT_EQ(layers.size(), 1u) << rep;
    EXPECT_EQ(layers[0].name, "Pback");
    std::string why;
    // Camera → world → camera through float world coordinates of magnitude ~5: ~1e-6.
    EXPECT_TRUE(same_layer(layers[0], mem, 1e-5f, why)) << why;

    // Ray distances in Z and Z2 (Z replaced by the ray distance of the first hit).
    Flat r = with_channel(p.flat, "Z2", Z2ray);
    const int zc = r.spec.channelindex("Z");
    ASSERT_GE(zc, 0);
    for (size_t i = 0; i < f.pixels(); ++i)
        r.pixels[i * size_t(r.spec.nchannels) + size_t(zc)] = Zray[i];
    write_parts(dir.file("ray.exr"), {{"rgba", &r, nullptr, {}}});
    ReadOptions ro;
    ro.aov_overrides = {{"depth", "Z:ray"}};
    Frame fr;
    ASSERT_TRUE(read_frame(fr, dir.file("ray.exr"), ro));
    ASSERT_TRUE(read_depth_layers(layers, fr, dir.file("ray.exr"), ro, &rep)) << rep;
    ASSERT_EQ(layers.size(), 1u) << rep;
    EXPECT_NE(rep.find("ray distance"), std::string::npos) << rep;
    EXPECT_TRUE(same_layer(layers[0], mem, 1e-5f, why)) << why;
    // Without saying so, the reader's depth check finds Z holds ray distances (the
    // positions come from P), and Z2 follows.
    ASSERT_TRUE(read_frame(fr, dir.file("ray.exr")));
    ASSERT_TRUE(read_depth_layers(layers, fr, dir.file("ray.exr"), {}, &rep)) << rep;
    ASSERT_EQ(layers.size(), 1u) << rep;
    EXPECT_NE(rep.find("ray distance"), std::string::npos) << rep;
    EXPECT_TRUE(same_layer(layers[0], mem, 1e-5f, why)) << why;
}

TEST(DepthLayers, BadLayersAreRefusedOrDropped)
{
    ssdo_test::TempDir dir;
    Pillars p = make_pillars(dir, 64, 48);
    const Frame& f = p.frame;
    std::vector<DepthLayer> layers;
    std::string rep;

    // All NaN: dropped (said), not an error. Partly NaN: those pixels are empty.
    const Flat nan = with_channel(p.flat, "Zback", std::vector<float>(f.pixels(), std::nanf("")));
    write_parts(dir.file("nan.exr"), {{"rgba", &nan, nullptr, {}}});
    ASSERT_TRUE(read_depth_layers(layers, f, dir.file("nan.exr"), {}, &rep)) << rep;
    EXPECT_TRUE(layers.empty());
    EXPECT_NE(rep.find("dropped"), std::string::npos) << rep;
    EXPECT_NE(rep.find("Zback"), std::string::npos) << rep;
    std::vector<float> half = p.hits.z2;
    size_t kept = 0;
    for (size_t i = 0; i < half.size(); ++i) {
        if (i % 2)
            half[i] = std::nanf("");
        else
            kept += half[i] < 1e10f;
    }
    const Flat partly = with_channel(p.flat, "Zback", half);
    write_parts(dir.file("partly.exr"), {{"rgba", &partly, nullptr, {}}});
    ASSERT_TRUE(read_depth_layers(layers, f, dir.file("partly.exr"), {}, &rep)) << rep;
    ASSERT_EQ(layers.size(), 1u);
    size_t n = 0;
    for (auto v : layers[0].valid)
        n += v;
    EXPECT_EQ(n, kept);

    // A layer part of another size: an error naming file, part and channel.
    Flat small;
    small.spec = OIIO::ImageSpec(32, 24, 1, OIIO::TypeFloat);
    small.spec.full_width = p.flat.spec.full_width, small.spec.full_height = p.flat.spec.full_height;
    small.spec.channelnames = {"Zback"};
    small.pixels.assign(32 * 24, 3.0f);
    write_parts(dir.file("small.exr"), {{"rgba", &p.flat, nullptr, {}}, {"back", &small, nullptr, {}}});
    layers = {DepthLayer{}};
    Status st = read_depth_layers(layers, f, dir.file("small.exr"), {}, &rep);
    EXPECT_FALSE(st);
    EXPECT_NE(st.message().find("small.exr"), std::string::npos) << st.message();
    EXPECT_NE(st.message().find("part 1 (\"back\")"), std::string::npos) << st.message();
    EXPECT_NE(st.message().find("Zback"), std::string::npos) << st.message();
    EXPECT_EQ(layers.size(), 1u);  // untouched on failure

    // A deep part of another size too.
    OIIO::DeepData dd;
    Part deep;
    deep.name = "deep";
    std::vector<float> z(32 * 24, 2.0f), z2(32 * 24, 3.0f);
    deep_part(deep, small.spec, dd, {&z, &z2});
    write_parts(dir.file("deepsmall.exr"), {deep});
    st = read_depth_layers(layers, f, dir.file("deepsmall.exr"), {}, &rep);
    EXPECT_FALSE(st);
    EXPECT_NE(st.message().find("part 0 (\"deep\"), channel Z"), std::string::npos) << st.message();

    // Layers of another frame (its size): refused.
    Frame other;
    Scene s;
    ASSERT_TRUE(make_builtin_scene(s, "pillars", 40, 30));
    SceneRender r;
    ASSERT_TRUE(render_scene(r, s));
    ASSERT_TRUE(scene_frame(other, r, s));
    st = read_depth_layers(layers, other, dir.file("partly.exr"), {}, &rep);
    EXPECT_FALSE(st);
    EXPECT_NE(st.message().find("not of this frame"), std::string::npos) << st.message();

    // More than kMaxFileDepthLayers: the rest dropped and said.
    Flat many = p.flat;
    for (int k = 2; k <= 7; ++k)
        many = with_channel(many, "Z" + std::to_string(k), p.hits.z2);
    write_parts(dir.file("many.exr"), {{"rgba", &many, nullptr, {}}});
    ASSERT_TRUE(read_depth_layers(layers, f, dir.file("many.exr"), {}, &rep)) << rep;
    EXPECT_EQ(int(layers.size()), kMaxFileDepthLayers);
    EXPECT_NE(rep.find("more than"), std::string::npos) << rep;

    // A missing file.
    st = read_depth_layers(layers, f, dir.file("nope.exr"));
    EXPECT_FALSE(st);
    EXPECT_NE(st.message().find("nope.exr"), std::string::npos) << st.message();
}

TEST(DepthLayers, FileLayersAndViewAgainstReference)
{
    // The pillars scene (as Peel.PillarsLayersAndMeshAgainstReference): the depth buffer
    // takes the thin pillars for thick walls. Its second surface read from a Zback channel,
    // and a second camera's render of the same scene, against the brute-force reference.
    ssdo_test::TempDir dir;
    Pillars p = make_pillars(dir, 200, 150);
    const Flat zback = with_channel(p.flat, "Zback", p.hits.z2);
    write_parts(dir.file("zback.exr"), {{"rgba", &zback, nullptr, {}}});
    Frame f;
    ASSERT_TRUE(read_frame(f, dir.file("zback.exr")));
    std::vector<DepthLayer> layers;
    ASSERT_TRUE(read_depth_layers(layers, f, dir.file("zback.exr")));
    ASSERT_EQ(layers.size(), 1u);

    // The second view: from the right and higher, through write_scene_exr / read_frame as
    // the CLI's --view reads it (its own camera from its own file).
    Scene vs = p.scene;
    vs.camera = Camera::perspective_fov(200, 150, 55.0, ssdo_test::look_at({3.5, 2.4, 2.5}, {0, 1.2, -1.6}, {0, 1, 0}));
    SceneRender vr;
    ASSERT_TRUE(render_scene(vr, vs));
    ASSERT_TRUE(write_scene_exr(dir.file("view.exr"), vr, vs));
    Frame view;
    ASSERT_TRUE(read_frame(view, dir.file("view.exr")));

    const Environment env = Environment::constant(p.scene.sky[0], p.scene.sky[1], p.scene.sky[2]);
    ReferenceOptions ro;
    ro.samples = 256;
    Result ref;
    ASSERT_TRUE(reference_compute(ref, f, p.scene, env, Settings{}, ro));
    const auto m = ssdo_test::interior_mask(f);

    enum { kPlain, kFirst, kFile, kView, kFileView, kMesh, kCount };
    const char* names[kCount] = {"plain", "first layer", "2 layers (file)", "first + view", "2 layers + view", "mesh"};
    Occluders occ[kCount];
    PeelInputs in[kCount];
    in[kFile].layers = layers;
    in[kView].views = {&view};
    in[kFileView].layers = layers;
    in[kFileView].views = {&view};
    in[kMesh].first_layer = false;
    in[kMesh].mesh = &p.scene.mesh;
    for (int k = kFirst; k < kCount; ++k)
        ASSERT_TRUE(build_occluders(occ[k], f, in[k]));
    double def[kCount], low[kCount];
    for (int pass = 0; pass < 2; ++pass) {
        const Settings s = pass == 0 ? Settings{} : precise();
        double* e = pass == 0 ? def : low;
        for (int k = 0; k < kCount; ++k) {
            Result r;
            ASSERT_TRUE(k == kPlain ? compute(r, f, env, s) : compute(r, f, env, s, occ[k]));
            e[k] = ssdo_test::rmse(r.ao, ref.ao, 1, m);
        }
        std::string line;
        for (int k = 0; k < kCount; ++k) {
            char b[64];
            std::snprintf(b, sizeof b, "%s%s %.4f", k ? ", " : "", names[k], e[k]);
            line += b;
        }
        RecordProperty(pass == 0 ? "pillars_file_view_defaults" : "pillars_file_view_low_noise", line);
        std::printf("pillars AO rmse %s: %s\n", pass == 0 ? "defaults " : "low noise", line.c_str());
    }
    // Measured (200×150): defaults plain 0.0353, first layer 0.0253, 2 layers (file)
    // 0.0184, first + view 0.0190, 2 layers + view 0.0191, mesh 0.0166; low noise 0.0316,
    // 0.0218, 0.0107, 0.0132, 0.0118, 0.0071 — the file's layer gives exactly the in-memory
    // 2-layer numbers of Peel.PillarsLayersAndMeshAgainstReference (the same layer, see
    // FileLayersEqualInMemoryLayers). The view sees the pillars' sides and closes them:
    // 40 % of the first layer's error goes. With the back faces already known it adds a
    // little error of its own (0.0107 → 0.0118): a view surface ends at its own pixel
    // borders, up to half a view pixel beyond the true silhouette, which from the frame's
    // camera is a sliver of false occluder at each pillar edge. Bounds with ~10 % room
    // for the sampling noise (over ~10⁴ pixels an rmse moves by ~1 %):
    EXPECT_LT(low[kFile], 0.6 * low[kFirst]);
    EXPECT_LT(low[kView], 0.75 * low[kFirst]) << "the second view does not reduce the error";
    EXPECT_LT(low[kFileView], 0.65 * low[kFirst]);
    EXPECT_LT(def[kView], def[kFirst]);
    EXPECT_GT(low[kFirst], low[kMesh]);
}
