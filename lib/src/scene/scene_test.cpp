// SPDX-License-Identifier: Apache-2.0
#include <ssdo/scene.h>

#include "scene/ray_mesh.h"
#include "scene/test_scenes.h"
#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace {

constexpr double kPi = 3.14159265358979323846;

ssdo::Scene builtin(const std::string& name, int w, int h)
{
    ssdo::Scene s;
    ssdo::Status st = ssdo::make_builtin_scene(s, name, w, h);
    EXPECT_TRUE(st.ok()) << st.message();
    return s;
}

ssdo::SceneRender render(const ssdo::Scene& s, int nthreads = 0)
{
    ssdo::SceneRender r;
    ssdo::Status st = ssdo::render_scene(r, s, nthreads);
    EXPECT_TRUE(st.ok()) << st.message();
    return r;
}

std::size_t count_foreground(const ssdo::SceneRender& r)
{
    std::size_t n = 0;
    for (float a : r.alpha)
        n += a > 0;
    return n;
}

}  // namespace

TEST(SceneBuiltin, BuildsEverySceneWithAUsableCamera)
{
    const auto names = ssdo::builtin_scene_names();
    ASSERT_EQ(names, (std::vector<std::string>{"cornell", "spheres", "pillars", "stool", "fence", "room"}));
    for (const auto& name : names) {
        SCOPED_TRACE(name);
        ssdo::Scene s = builtin(name, 320, 240);
        EXPECT_EQ(s.name, name);
        EXPECT_GT(s.mesh.triangles(), 10u);
        EXPECT_EQ(s.mesh.albedo.size(), 3 * s.mesh.triangles());
        EXPECT_TRUE(ssdo::detail::validate_mesh(s.mesh).ok());
        EXPECT_TRUE(s.camera.validate().ok());
        EXPECT_EQ(s.camera.width, 320);
        EXPECT_EQ(s.camera.height, 240);
        EXPECT_EQ(s.camera.source, "built-in scene");
        const double* d = s.sun_direction;
        // Unit to float-ish precision: it was normalised in double.
        EXPECT_NEAR(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1.0, 1e-12);
        EXPECT_GT(d[1], 0) << "the sun is above the horizon";
        // Framed: most of the image shows the set, but not a close-up of one wall.
        ssdo::SceneRender r = render(s);
        double fg = double(count_foreground(r)) / double(r.alpha.size());
        EXPECT_GT(fg, 0.5);
    }
}

TEST(SceneBuiltin, RejectsUnknownNamesAndBadSizes)
{
    ssdo::Scene s;
    ssdo::Status st = ssdo::make_builtin_scene(s, "teapot", 64, 64);
    ASSERT_FALSE(st.ok());
    EXPECT_NE(st.message().find("teapot"), std::string::npos);
    EXPECT_NE(st.message().find("cornell"), std::string::npos) << "lists the known scenes";
    EXPECT_FALSE(ssdo::make_builtin_scene(s, "cornell", 0, 64).ok());
    EXPECT_FALSE(ssdo::make_builtin_scene(s, "cornell", 64, -1).ok());
}

// The cameras of the built-in scenes see front faces only, so the render's two-sided
// shading and the reference's one-sided bounce (reference.h) agree on visible surfaces.
TEST(SceneBuiltin, CamerasSeeOnlyFrontFaces)
{
    for (const auto& name : ssdo::builtin_scene_names()) {
        SCOPED_TRACE(name);
        ssdo::Scene s = builtin(name, 160, 120);
        ssdo::detail::RayMesh mesh;
        ASSERT_TRUE(mesh.build(s.mesh).ok());
        ssdo::Mat4d c2w;
        ASSERT_TRUE(ssdo::mat4_inverse(s.camera.world_to_camera, c2w));
        int hits = 0, back = 0;
        for (int y = 0; y < 120; ++y)
            for (int x = 0; x < 160; ++x) {
                float dc[3];
                s.camera.ray_direction(x + 0.5f, y + 0.5f, dc);
                float o[3], d[3];
                for (int i = 0; i < 3; ++i) {
                    o[i] = float(c2w[size_t(4 * i + 3)]);
                    d[i] = float(c2w[size_t(4 * i)] * dc[0] + c2w[size_t(4 * i + 1)] * dc[1] +
                                 c2w[size_t(4 * i + 2)] * dc[2]);
                }
                ssdo::detail::RayHit hit;
                if (!mesh.intersect(o, d, 0.0f, std::numeric_limits<float>::infinity(), hit))
                    continue;
                ++hits;
                back += hit.ng[0] * d[0] + hit.ng[1] * d[1] + hit.ng[2] * d[2] > 0;
            }
        EXPECT_GT(hits, 0);
        EXPECT_EQ(back, 0);
    }
}

// On the ground of "spheres" (one flat quad) the normal is the face normal, computed
// in double and rounded once: up to float precision.
TEST(SceneRender, OpenGroundFacesUp)
{
    ssdo::Scene s = builtin("spheres", 320, 240);
    ssdo::SceneRender r = render(s);
    std::size_t ground = 0;
    for (std::size_t i = 0; i < r.alpha.size(); ++i) {
        if (r.alpha[i] == 0 || std::fabs(r.P[3 * i + 1]) > 1e-5f)
            continue;
        ++ground;
        EXPECT_NEAR(r.N[3 * i], 0.0f, 1e-6f);
        EXPECT_NEAR(r.N[3 * i + 1], 1.0f, 1e-6f);
        EXPECT_NEAR(r.N[3 * i + 2], 0.0f, 1e-6f);
    }
    EXPECT_GT(ground, r.alpha.size() / 5) << "the ground fills a good part of the view";
}

// Z is −z_cam of P; both are the same double computation on the stored float P, so they
// agree to one float rounding (relative 1e-6). Background follows the header's rules.
TEST(SceneRender, DepthIsPlanarCameraDepthOfP)
{
    for (const auto& name : ssdo::builtin_scene_names()) {
        SCOPED_TRACE(name);
        ssdo::Scene s = builtin(name, 160, 120);
        ssdo::SceneRender r = render(s);
        ASSERT_EQ(r.width, 160);
        ASSERT_EQ(r.height, 120);
        std::size_t bg = 0;
        for (std::size_t i = 0; i < r.alpha.size(); ++i) {
            if (r.alpha[i] == 0) {
                ++bg;
                EXPECT_TRUE(std::isinf(r.Z[i]) && r.Z[i] > 0);
                for (int k = 0; k < 3; ++k) {
                    EXPECT_EQ(r.P[3 * i + k], 0.0f);
                    EXPECT_EQ(r.N[3 * i + k], 0.0f);
                    EXPECT_EQ(r.albedo[3 * i + k], 0.0f);
                    EXPECT_EQ(r.direct[3 * i + k], 0.0f);
                }
                continue;
            }
            EXPECT_EQ(r.alpha[i], 1.0f);
            const double w[3] = {r.P[3 * i], r.P[3 * i + 1], r.P[3 * i + 2]};
            float p[3];
            s.camera.world_to_camera_point(w, p);
            ASSERT_GT(r.Z[i], 0.0f);
            EXPECT_NEAR(r.Z[i], -p[2], 1e-6f * r.Z[i]);
            const float* n = &r.N[3 * i];
            EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0f, 1e-5f);
        }
        // stool, fence and room fill the frame on purpose (surfaces cut by the frame's
        // edge: the border rule's scenes); the others show some sky.
        if (name != "stool" && name != "fence" && name != "room")
            EXPECT_GT(bg, 0u) << "the view shows some background";
    }
}

// The primary ray goes through the pixel centre: P reprojects onto it. The hit point is
// on the triangle (from barycentrics), float rounding of P at |P| ≈ 5..10 units moves it
// by ~1e-6 units, far below 1e-3 px.
TEST(SceneRender, PositionsReprojectToPixelCentres)
{
    ssdo::Scene s = builtin("cornell", 200, 150);
    ssdo::SceneRender r = render(s);
    double worst = 0;
    for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x) {
            const std::size_t i = std::size_t(y) * std::size_t(r.width) + std::size_t(x);
            if (r.alpha[i] == 0)
                continue;
            const double w[3] = {r.P[3 * i], r.P[3 * i + 1], r.P[3 * i + 2]};
            float p[3], px, py;
            s.camera.world_to_camera_point(w, p);
            ASSERT_TRUE(s.camera.project(p, px, py));
            worst = std::max({worst, std::fabs(px - (x + 0.5)), std::fabs(py - (y + 0.5))});
        }
    EXPECT_LT(worst, 1e-3);
}

// An open plane lit by a sun 60° from the zenith: direct = ρ/π · E · cos 60° everywhere
// (nothing casts a shadow); the formula is evaluated in double and rounded once, so
// relative 1e-6.
TEST(SceneRender, DirectIsLambertOnAnOpenPlane)
{
    ssdo::Mesh mesh;
    ssdo_test::add_floor(mesh, -50, 50, -50, 50, {0.5f, 0.25f, 0.8f});
    ssdo::Scene s = ssdo_test::make_scene(mesh, 64, 48, 60.0, {0, 2, 4}, {0, 0, 0});
    const double a = 60.0 * kPi / 180.0;
    s.sun_direction[0] = std::sin(a), s.sun_direction[1] = std::cos(a), s.sun_direction[2] = 0;
    s.sun_irradiance[0] = 2, s.sun_irradiance[1] = 3, s.sun_irradiance[2] = 4;
    ssdo::SceneRender r = render(s);
    ASSERT_EQ(count_foreground(r), r.alpha.size());
    const float rho[3] = {0.5f, 0.25f, 0.8f};
    for (std::size_t i = 0; i < r.alpha.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            const double want = rho[c] / kPi * s.sun_irradiance[c] * std::cos(a);
            ASSERT_NEAR(r.direct[3 * i + c], want, 1e-6 * want);
            ASSERT_EQ(r.albedo[3 * i + c], rho[c]);
        }
}

// The sun must really light the inside of the Cornell box: the red wall is lit (so it
// can bleed colour), the green wall faces away from the sun and only gets bounce.
TEST(SceneRender, CornellRedWallIsLit)
{
    ssdo::Scene s = builtin("cornell", 160, 120);
    ssdo::SceneRender r = render(s);
    std::size_t red = 0, red_lit = 0, green = 0, green_lit = 0, white_lit = 0;
    for (std::size_t i = 0; i < r.alpha.size(); ++i) {
        const float* a = &r.albedo[3 * i];
        const bool lit = r.direct[3 * i] + r.direct[3 * i + 1] + r.direct[3 * i + 2] > 0;
        if (a[0] > 0.5f && a[1] < 0.1f)
            red++, red_lit += lit;
        else if (a[1] > 0.4f && a[0] < 0.2f)
            green++, green_lit += lit;
        else if (a[0] > 0.7f)
            white_lit += lit;
    }
    EXPECT_GT(red, 500u);
    EXPECT_GT(red_lit, red * 8 / 10);
    EXPECT_GT(green, 500u);
    EXPECT_EQ(green_lit, 0u);
    EXPECT_GT(white_lit, r.alpha.size() / 4);
}

// Tiles are fixed and every pixel independent: the same bits for any thread count.
TEST(SceneRender, DeterministicAcrossThreadCounts)
{
    for (const char* name : {"spheres", "cornell"}) {
        SCOPED_TRACE(name);
        ssdo::Scene s = builtin(name, 150, 100);
        ssdo::SceneRender a = render(s, 1), b = render(s, 2), c = render(s, 0);
        for (const ssdo::SceneRender* o : {&b, &c}) {
            auto same = [](const std::vector<float>& x, const std::vector<float>& y) {
                return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
            };
            EXPECT_TRUE(same(a.P, o->P));
            EXPECT_TRUE(same(a.N, o->N));
            EXPECT_TRUE(same(a.Z, o->Z));
            EXPECT_TRUE(same(a.albedo, o->albedo));
            EXPECT_TRUE(same(a.direct, o->direct));
            EXPECT_TRUE(same(a.alpha, o->alpha));
        }
    }
}

TEST(SceneRender, RejectsBrokenScenes)
{
    ssdo::Scene s = builtin("pillars", 32, 24);
    ssdo::SceneRender r;
    ssdo::Scene bad = s;
    bad.mesh.indices.push_back(0);  // not a multiple of 3
    EXPECT_FALSE(ssdo::render_scene(r, bad).ok());
    bad = s;
    bad.mesh.indices[0] = 1u << 30;
    EXPECT_FALSE(ssdo::render_scene(r, bad).ok());
    bad = s;
    bad.sun_direction[0] = bad.sun_direction[1] = bad.sun_direction[2] = 0;
    EXPECT_FALSE(ssdo::render_scene(r, bad).ok());
    bad = s;
    bad.camera.fx = 0;
    EXPECT_FALSE(ssdo::render_scene(r, bad).ok());
}

// The EXR round trip: channel set, camera attributes (names as OIIO reports them), and
// the worldToNDC convention — P reprojects to its pixel centre. The matrices are stored
// as float, which limits the reprojection to ~1e-4 px here; 1e-3 px is the bar.
TEST(SceneExr, RoundTripKeepsChannelsAndCamera)
{
    ssdo_test::TempDir tmp;
    ssdo::Scene s = builtin("spheres", 96, 64);
    ssdo::SceneRender r = render(s);
    const std::string path = tmp.file("spheres.exr");
    ssdo::Status st = ssdo::write_scene_exr(path, r, s);
    ASSERT_TRUE(st.ok()) << st.message();
    // Only the file itself: the temp file was renamed, not left behind.
    std::size_t files = 0;
    for (auto it = std::filesystem::directory_iterator(tmp.path()); it != std::filesystem::directory_iterator(); ++it)
        ++files;
    EXPECT_EQ(files, 1u);

    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec spec = in->spec();
    EXPECT_EQ(spec.width, 96);
    EXPECT_EQ(spec.height, 64);
    EXPECT_EQ(spec.format, OIIO::TypeDesc::FLOAT);
    const std::set<std::string> want = {"P.X",      "P.Y",      "P.Z",      "N.X",      "N.Y",
                                        "N.Z",      "Z",        "albedo.R", "albedo.G", "albedo.B",
                                        "direct.R", "direct.G", "direct.B", "A"};
    EXPECT_EQ(std::set<std::string>(spec.channelnames.begin(), spec.channelnames.end()), want);
    EXPECT_EQ(spec.get_string_attribute("compression"), "zip");
    EXPECT_EQ(spec.get_string_attribute("ssdo/scene"), "spheres");
    EXPECT_EQ(std::string(spec.get_string_attribute("ssdo/sun")).rfind("direction ", 0), 0u);

    const OIIO::ParamValue* w2c = spec.find_attribute("worldToCamera", OIIO::TypeMatrix44, true);
    const OIIO::ParamValue* w2n = spec.find_attribute("worldToNDC", OIIO::TypeMatrix44, true);
    ASSERT_TRUE(w2c && w2n);
    const float* C = static_cast<const float*>(w2c->data());
    const float* M = static_cast<const float*>(w2n->data());

    std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data())) << in->geterror();
    auto ch = [&](const char* name) { return spec.channelindex(name); };
    const int cx = ch("P.X"), cy = ch("P.Y"), cz = ch("P.Z"), ca = ch("A"), cd = ch("Z");
    ASSERT_TRUE(cx >= 0 && cy >= 0 && cz >= 0 && ca >= 0 && cd >= 0);
    double worst_px = 0, worst_cam = 0;
    std::size_t fg = 0;
    for (int y = 0; y < spec.height; ++y)
        for (int x = 0; x < spec.width; ++x) {
            const std::size_t i = std::size_t(y) * spec.width + x;
            const float* v = &px[i * spec.nchannels];
            ASSERT_EQ(v[ca], r.alpha[i]);
            ASSERT_EQ(v[cd], r.Z[i]);
            if (v[ca] == 0)
                continue;
            ++fg;
            const double p[4] = {v[cx], v[cy], v[cz], 1.0};
            ASSERT_EQ(float(p[0]), r.P[3 * i]);
            double h[4] = {0, 0, 0, 0}, q[4] = {0, 0, 0, 0};
            for (int col = 0; col < 4; ++col)
                for (int row = 0; row < 4; ++row) {
                    h[col] += p[row] * M[4 * row + col];  // row vector times matrix
                    q[col] += p[row] * C[4 * row + col];
                }
            worst_px = std::max({worst_px, std::fabs(h[0] / h[3] * spec.width - (x + 0.5)),
                                 std::fabs(h[1] / h[3] * spec.height - (y + 0.5))});
            // worldToCamera: +z forward, so its z is the planar depth Z.
            float pc[3];
            s.camera.world_to_camera_point(p, pc);
            worst_cam = std::max({worst_cam, std::fabs(q[0] - pc[0]), std::fabs(q[1] - pc[1]),
                                  std::fabs(q[2] - double(v[cd]))});
        }
    EXPECT_GT(fg, 0u);
    EXPECT_LT(worst_px, 1e-3);
    EXPECT_LT(worst_cam, 1e-4);  // float matrix entries at |p| ≈ 10: ~1e-6 units
}

TEST(SceneExr, FailsOnAMissingDirectoryAndBadRenders)
{
    ssdo_test::TempDir tmp;
    ssdo::Scene s = builtin("pillars", 16, 12);
    ssdo::SceneRender r = render(s);
    ssdo::Status st = ssdo::write_scene_exr(tmp.file("no/such/dir/x.exr"), r, s);
    EXPECT_FALSE(st.ok());
    ssdo::SceneRender bad = r;
    bad.Z.pop_back();
    EXPECT_FALSE(ssdo::write_scene_exr(tmp.file("x.exr"), bad, s).ok());
    EXPECT_FALSE(std::filesystem::exists(tmp.file("x.exr")));
}

TEST(SceneObj, WritesOneBasedTriangles)
{
    ssdo_test::TempDir tmp;
    ssdo::Scene s = builtin("cornell", 16, 12);
    const std::string path = tmp.file("cornell.obj");
    ssdo::Status st = ssdo::write_obj(path, s.mesh);
    ASSERT_TRUE(st.ok()) << st.message();
    std::ifstream f(path);
    std::string line;
    std::vector<float> v;
    std::vector<std::uint32_t> idx;
    while (std::getline(f, line)) {
        std::istringstream ss(line);
        std::string tag;
        ss >> tag;
        if (tag == "v") {
            float a, b, c;
            ss >> a >> b >> c;
            v.insert(v.end(), {a, b, c});
        } else if (tag == "f") {
            std::uint32_t a, b, c;
            ss >> a >> b >> c;
            idx.insert(idx.end(), {a - 1, b - 1, c - 1});
        }
    }
    EXPECT_EQ(v, s.mesh.vertices) << "%.9g round-trips every float";
    EXPECT_EQ(idx, s.mesh.indices);
}

// scene_frame: camera space, valid where alpha > 0, normals towards the camera.
TEST(SceneFrame, ConvertsToCameraSpace)
{
    ssdo::Scene s = builtin("pillars", 120, 90);
    ssdo::SceneRender r = render(s);
    ssdo::Frame f;
    ssdo::Status st = ssdo::scene_frame(f, r, s);
    ASSERT_TRUE(st.ok()) << st.message();
    ASSERT_TRUE(f.validate().ok());
    EXPECT_EQ(f.camera.source, "built-in scene");
    ASSERT_EQ(f.albedo.size(), r.albedo.size());
    ASSERT_EQ(f.direct.size(), r.direct.size());
    std::size_t valid = 0;
    for (std::size_t i = 0; i < f.pixels(); ++i) {
        ASSERT_EQ(f.valid[i] != 0, r.alpha[i] > 0);
        if (!f.valid[i])
            continue;
        ++valid;
        const double w[3] = {r.P[3 * i], r.P[3 * i + 1], r.P[3 * i + 2]};
        float p[3];
        s.camera.world_to_camera_point(w, p);
        for (int k = 0; k < 3; ++k)
            ASSERT_EQ(f.position[3 * i + k], p[k]);
        EXPECT_NEAR(-p[2], r.Z[i], 1e-6f * r.Z[i]);
        const float* n = &f.normal[3 * i];
        EXPECT_GT(-(n[0] * p[0] + n[1] * p[1] + n[2] * p[2]), 0.0f) << "faces the camera";
    }
    EXPECT_EQ(valid, count_foreground(r));

    ssdo::SceneRender bad = r;
    bad.alpha.clear();
    EXPECT_FALSE(ssdo::scene_frame(f, bad, s).ok());
}
