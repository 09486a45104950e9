// SPDX-License-Identifier: Apache-2.0
// Tests of the OpenColorIO colour pipeline (lib/include/ssdo/color.h) and of the bundled
// config ocio/config.ocio.
#include <ssdo/color.h>

#include "test_util.h"

#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

using ssdo::ColorPipeline;
using ssdo::Status;

// Sets (or unsets, with nullptr) $OCIO for the lifetime of the object and restores the
// previous value afterwards, also when an assertion returns early.
class ScopedOcioEnv {
public:
    explicit ScopedOcioEnv(const char* value)
    {
        if (const char* old = std::getenv("OCIO"))
            old_ = std::string(old);
        if (value)
            ::setenv("OCIO", value, 1);
        else
            ::unsetenv("OCIO");
    }
    ~ScopedOcioEnv()
    {
        if (old_)
            ::setenv("OCIO", old_->c_str(), 1);
        else
            ::unsetenv("OCIO");
    }
    ScopedOcioEnv(const ScopedOcioEnv&) = delete;
    ScopedOcioEnv& operator=(const ScopedOcioEnv&) = delete;

private:
    std::optional<std::string> old_;
};

// The bundled config, found with $OCIO unset (so a developer's $OCIO does not leak in).
ColorPipeline bundled()
{
    ScopedOcioEnv env(nullptr);
    ColorPipeline p;
    const Status s = ColorPipeline::create(p);
    EXPECT_TRUE(s.ok()) << s.message();
    return p;
}

// A tiny alternative OCIO v2 config with two spaces and no sRGB texture space.
void write_tiny_config(const std::string& path)
{
    std::ofstream f(path);
    f << R"(ocio_profile_version: 2

roles:
  default: tiny_linear
  scene_linear: tiny_linear
  data: tiny_data

file_rules:
  - !<Rule> {name: Default, colorspace: default}

displays:
  tinydisplay:
    - !<View> {name: Raw, colorspace: tiny_data}

colorspaces:
  - !<ColorSpace>
    name: tiny_linear
    isdata: false

  - !<ColorSpace>
    name: tiny_data
    isdata: true
)";
}

bool contains(const std::vector<std::string>& v, const std::string& s)
{
    return std::find(v.begin(), v.end(), s) != v.end();
}

// The sRGB EOTF of IEC 61966-2-1 (encoded -> linear), in double precision.
double srgb_eotf(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }
// Its inverse (linear -> encoded).
double srgb_oetf(double l) { return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055; }

// Applies `from` -> `to` to the three unit vectors and returns the 3x3 matrix (row-major,
// M[r][c] = output channel r for input primary c).
std::vector<double> measured_matrix(const ColorPipeline& p, const std::string& from, const std::string& to)
{
    std::vector<float> rgb = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // three pixels: R, G, B
    const Status s = p.convert(rgb, from, to);
    EXPECT_TRUE(s.ok()) << s.message();
    std::vector<double> m(9);
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
            m[3 * r + c] = rgb[3 * c + r];
    return m;
}

}  // namespace

TEST(ColorPipeline, BundledConfigFoundAndLoads)
{
    const std::string bundled_path = ColorPipeline::bundled_config_path();
    ASSERT_FALSE(bundled_path.empty()) << "bundled ocio/config.ocio not found";
    ColorPipeline p = bundled();
    ASSERT_TRUE(p.valid());
    EXPECT_EQ(p.config_source(), "bundled");
    EXPECT_EQ(p.config_path(), bundled_path);
    const auto names = p.colorspace_names();
    for (const char* n : {"lin_rec709", "ACEScg", "ACES2065-1", "srgb_texture", "raw"})
        EXPECT_TRUE(contains(names, n)) << n;
    EXPECT_EQ(p.default_display(), "sRGB");
    EXPECT_EQ(p.default_view(), "Standard");
}

TEST(ColorPipeline, RolesAndAliasesResolve)
{
    ColorPipeline p = bundled();
    std::string c;
    ASSERT_TRUE(p.resolve("scene_linear", c).ok());
    EXPECT_EQ(c, "lin_rec709");
    ASSERT_TRUE(p.resolve("data", c).ok());
    EXPECT_EQ(c, "raw");
    ASSERT_TRUE(p.resolve("reference", c).ok());
    EXPECT_EQ(c, "lin_rec709");
    ASSERT_TRUE(p.resolve("sRGB - Texture", c).ok());  // alias, as in the ACES configs
    EXPECT_EQ(c, "srgb_texture");
    ASSERT_TRUE(p.resolve("acescg", c).ok());  // OCIO names are case-insensitive
    EXPECT_EQ(c, "ACEScg");
    EXPECT_TRUE(p.is_data("data"));
    EXPECT_TRUE(p.is_data("raw"));
    EXPECT_FALSE(p.is_data("ACEScg"));
    EXPECT_FALSE(p.is_data("no_such_space"));
    EXPECT_TRUE(p.has_colorspace("scene_linear"));
    EXPECT_FALSE(p.has_colorspace("foo"));
}

TEST(ColorPipeline, UnknownColourspaceListsValidNames)
{
    ColorPipeline p = bundled();
    std::string c = "unchanged";
    const Status s = p.resolve("foo", c);
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(c, "unchanged");
    const std::string& m = s.message();
    EXPECT_NE(m.find("unknown colourspace 'foo'"), std::string::npos) << m;
    EXPECT_NE(m.find(p.config_path()), std::string::npos) << m;
    for (const char* n : {"lin_rec709", "ACEScg", "ACES2065-1", "srgb_texture", "raw", "scene_linear"})
        EXPECT_NE(m.find(n), std::string::npos) << n << " missing in: " << m;

    std::vector<float> rgb = {0.1f, 0.2f, 0.3f};
    const Status sc = p.convert(rgb, "lin_rec709", "foo");
    ASSERT_FALSE(sc.ok());
    EXPECT_NE(sc.message().find("unknown colourspace 'foo'"), std::string::npos) << sc.message();
    EXPECT_EQ(rgb, (std::vector<float>{0.1f, 0.2f, 0.3f}));
}

TEST(ColorPipeline, BadInputsAreErrorsNotExceptions)
{
    ColorPipeline empty;
    std::vector<float> rgb = {0.5f, 0.5f, 0.5f};
    EXPECT_FALSE(empty.valid());
    EXPECT_FALSE(empty.convert(rgb, "ACEScg", "lin_rec709").ok());
    EXPECT_TRUE(empty.colorspace_names().empty());
    EXPECT_EQ(ssdo::default_colorspace_for_file(empty, "a.png", false, ""), "");

    ColorPipeline p = bundled();
    std::vector<float> not_rgb = {1, 2, 3, 4};
    const Status s = p.convert(not_rgb, "ACEScg", "lin_rec709");
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find("multiple of 3"), std::string::npos) << s.message();

    std::vector<float> px = {0.5f, 0.5f, 0.5f};
    const Status sv = p.to_display(px, "lin_rec709", "sRGB", "NoSuchView");
    ASSERT_FALSE(sv.ok());
    EXPECT_NE(sv.message().find("Standard"), std::string::npos) << sv.message();
    const Status sd = p.to_display(px, "lin_rec709", "NoSuchDisplay");
    ASSERT_FALSE(sd.ok());
    EXPECT_NE(sd.message().find("NoSuchDisplay"), std::string::npos) << sd.message();

    ssdo_test::TempDir tmp;
    ColorPipeline q;
    const Status missing = ColorPipeline::create(q, tmp.file("nope.ocio"));
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.message().find("nope.ocio"), std::string::npos) << missing.message();
    EXPECT_FALSE(q.valid());  // unchanged on failure

    const std::string broken = tmp.file("broken.ocio");
    std::ofstream(broken) << "ocio_profile_version: 2\ncolorspaces: [this is not a colourspace\n";
    const Status bad = ColorPipeline::create(q, broken);
    ASSERT_FALSE(bad.ok());
    EXPECT_NE(bad.message().find("broken.ocio"), std::string::npos) << bad.message();
    EXPECT_FALSE(q.valid());
}

TEST(ColorConvert, ACEScgRoundTripIsIdentity)
{
    ColorPipeline p = bundled();
    std::vector<float> rgb;
    for (int i = 0; i < 300; ++i)  // deterministic spread over [-0.5, 16): HDR and slightly negative
        rgb.push_back(static_cast<float>(std::fmod(i * 0.7373, 16.5) - 0.5));
    const std::vector<float> orig = rgb;
    ASSERT_TRUE(p.convert(rgb, "lin_rec709", "ACEScg").ok());
    ASSERT_TRUE(p.convert(rgb, "ACEScg", "lin_rec709").ok());
    // Tolerance 1e-5 relative to max(1, |v|): two float32 3x3 products whose coefficients
    // are at most 1.71 in magnitude lose ~1e-6 relative; 1e-5 leaves a 10x margin.
    for (size_t i = 0; i < rgb.size(); ++i)
        EXPECT_NEAR(rgb[i], orig[i], 1e-5 * std::max(1.0f, std::fabs(orig[i]))) << "at " << i;

    // Also AP0 <-> Rec.709 and AP1 <-> AP0 (through the reference space).
    std::vector<float> aces = orig;
    ASSERT_TRUE(p.convert(aces, "ACEScg", "ACES2065-1").ok());
    ASSERT_TRUE(p.convert(aces, "ACES2065-1", "ACEScg").ok());
    for (size_t i = 0; i < aces.size(); ++i)
        EXPECT_NEAR(aces[i], orig[i], 1e-5 * std::max(1.0f, std::fabs(orig[i]))) << "at " << i;
}

TEST(ColorConvert, Rec709ToAP1MatchesPublishedMatrix)
{
    ColorPipeline p = bundled();
    // Linear Rec.709 (D65) -> ACEScg (AP1, ACES white), Bradford-adapted, as published in
    // the OpenColorIO ACES reference config "studio-config-v1.0.0_aces-v1.3_ocio-v2.1"
    // (OpenColorIO-Config-ACES v1.0.0): colourspace "Linear Rec.709 (sRGB)" to "ACEScg"
    // (its AP0->Rec.709 matrix composed with the ACEScg_to_ACES2065-1 built-in, i.e.
    // SMPTE ST 2065-1 / S-2014-004 primaries and whites). The same values are the
    // well-known sRGB->ACEScg (Bradford) matrix, e.g. colour-science's RGB_to_RGB.
    const double rec709_to_ap1[9] = {0.613097, 0.339523, 0.047379,   //
                                     0.070194, 0.916354, 0.013452,   //
                                     0.020616, 0.109570, 0.869815};  //
    const auto m = measured_matrix(p, "lin_rec709", "ACEScg");
    // 1e-4: the published values are given to 6 decimals (rounding <= 5e-7); float32
    // evaluation adds < 1e-7. 1e-4 is what the issue requires.
    for (int i = 0; i < 9; ++i)
        EXPECT_NEAR(m[i], rec709_to_ap1[i], 1e-4) << "element " << i;
    // Rows sum to 1: white maps to white (both spaces are white-balanced, D65 -> ACES white
    // by the von Kries-type Bradford transform). Tolerance: 6-decimal rounding.
    for (int r = 0; r < 3; ++r)
        EXPECT_NEAR(m[3 * r] + m[3 * r + 1] + m[3 * r + 2], 1.0, 1e-5) << "row " << r;

    // ACES2065-1 (AP0) -> linear Rec.709: the same studio config's "AP0 to Linear Rec.709
    // (sRGB)" MatrixTransform (CLFtransformID
    // urn:aswf:ocio:transformId:1.0:OCIO:Utility:AP0_to_Linear_Rec709:1.0), first 6 decimals.
    const double ap0_to_rec709[9] = {2.521686,  -1.134131, -0.387555,  //
                                     -0.276480, 1.372719,  -0.096239,  //
                                     -0.015378, -0.152975, 1.168353};  //
    const auto a = measured_matrix(p, "ACES2065-1", "lin_rec709");
    for (int i = 0; i < 9; ++i)
        EXPECT_NEAR(a[i], ap0_to_rec709[i], 1e-4) << "element " << i;
}

TEST(ColorConvert, SrgbTextureMatchesEotf)
{
    ColorPipeline p = bundled();
    const double values[] = {0.0, 0.01, 0.04045, 0.05, 0.1, 0.2, 0.5, 0.735, 0.9, 1.0};
    std::vector<float> rgb;
    for (double v : values)
        rgb.insert(rgb.end(), {float(v), float(v), float(v)});
    std::vector<float> lin = rgb;
    ASSERT_TRUE(p.convert(lin, "srgb_texture", "lin_rec709").ok());
    // 1e-5 absolute on [0, 1]: one float32 pow is good to ~1e-7; 1e-5 still catches a
    // fast-pow approximation (OCIO 2.6's default CPU path is 2.4e-5 off at 1.0).
    for (size_t i = 0; i < lin.size(); ++i)
        EXPECT_NEAR(lin[i], srgb_eotf(rgb[i]), 1e-5) << "encoded value " << rgb[i];

    // And back: linear -> sRGB texture is the inverse.
    std::vector<float> enc = lin;
    ASSERT_TRUE(p.convert(enc, "scene_linear", "srgb_texture").ok());
    for (size_t i = 0; i < enc.size(); ++i)
        EXPECT_NEAR(enc[i], rgb[i], 1e-5) << "encoded value " << rgb[i];

    // The default display/view (sRGB, Standard) is the same un-tone-mapped sRGB encoding
    // of scene-linear Rec.709. 1e-5: the RGB->XYZ->RGB matrix pair cancels to ~1e-7.
    std::vector<float> disp;
    const double linear[] = {0.0, 0.001, 0.0031308, 0.01, 0.18, 0.5, 1.0};
    for (double l : linear)
        disp.insert(disp.end(), {float(l), float(l), float(l)});
    ASSERT_TRUE(p.to_display(disp, "lin_rec709").ok());
    for (size_t i = 0; i < disp.size(); ++i)
        EXPECT_NEAR(disp[i], srgb_oetf(linear[i / 3]), 1e-5) << "linear value " << linear[i / 3];
}

TEST(ColorConvert, DataIsBitExactIdentity)
{
    ColorPipeline p = bundled();
    const std::vector<float> orig = {-1.5f,
                                     0.0f,
                                     1e-40f,  // denormal
                                     3.25f,
                                     1e10f,  // background depth
                                     std::numeric_limits<float>::infinity(),
                                     std::numeric_limits<float>::quiet_NaN(),
                                     -0.0f,
                                     0.7071f};
    for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
             {"raw", "lin_rec709"}, {"lin_rec709", "raw"}, {"data", "ACEScg"}, {"ACES2065-1", "data"},
             {"raw", "raw"}, {"ACEScg", "ACEScg"}}) {
        std::vector<float> v = orig;
        ASSERT_TRUE(p.convert(v, from, to).ok()) << from << " -> " << to;
        EXPECT_EQ(std::memcmp(v.data(), orig.data(), orig.size() * sizeof(float)), 0) << from << " -> " << to;
    }
    std::vector<float> v = orig;
    ASSERT_TRUE(p.to_display(v, "lin_rec709", "sRGB", "Raw").ok());
    EXPECT_EQ(std::memcmp(v.data(), orig.data(), orig.size() * sizeof(float)), 0) << "Raw view";
}

TEST(ColorConfig, OcioEnvironmentVariableIsHonoured)
{
    ssdo_test::TempDir tmp;
    const std::string tiny = tmp.file("tiny.ocio");
    write_tiny_config(tiny);
    ScopedOcioEnv env(tiny.c_str());
    ColorPipeline p;
    const Status s = ColorPipeline::create(p);
    ASSERT_TRUE(s.ok()) << s.message();
    EXPECT_EQ(p.config_source(), "$OCIO");
    EXPECT_NE(p.config_path().find("tiny.ocio"), std::string::npos) << p.config_path();
    EXPECT_EQ(p.colorspace_names(), (std::vector<std::string>{"tiny_linear", "tiny_data"}));
    EXPECT_FALSE(p.has_colorspace("ACEScg"));
    EXPECT_TRUE(p.is_data("data"));
    // No sRGB texture space in this config: integer files fall back to scene_linear.
    EXPECT_EQ(ssdo::default_colorspace_for_file(p, "a.tif", false, ""), "tiny_linear");

    // A $OCIO naming a missing file is an error that says so (no silent fallback).
    ScopedOcioEnv env2(tmp.file("missing.ocio").c_str());
    ColorPipeline q;
    const Status sq = ColorPipeline::create(q);
    ASSERT_FALSE(sq.ok());
    EXPECT_NE(sq.message().find("missing.ocio"), std::string::npos) << sq.message();
    EXPECT_NE(sq.message().find("$OCIO"), std::string::npos) << sq.message();
}

TEST(ColorConfig, ExplicitPathBeatsOcioEnvironment)
{
    ssdo_test::TempDir tmp;
    const std::string tiny = tmp.file("tiny.ocio");
    write_tiny_config(tiny);
    const std::string bundled_path = ColorPipeline::bundled_config_path();
    ASSERT_FALSE(bundled_path.empty());

    ScopedOcioEnv env(tiny.c_str());
    ColorPipeline p;
    const Status s = ColorPipeline::create(p, bundled_path);
    ASSERT_TRUE(s.ok()) << s.message();
    EXPECT_EQ(p.config_source(), "argument");
    EXPECT_EQ(p.config_path(), bundled_path);
    EXPECT_TRUE(p.has_colorspace("ACEScg"));
    EXPECT_FALSE(p.has_colorspace("tiny_linear"));

    // And the other way round: the tiny config given explicitly while $OCIO is unset.
    ScopedOcioEnv unset(nullptr);
    ColorPipeline q;
    ASSERT_TRUE(ColorPipeline::create(q, tiny).ok());
    EXPECT_TRUE(q.has_colorspace("tiny_linear"));
}

TEST(ColorConvert, ConcurrentConvertsGiveIdenticalResults)
{
    // A fresh pipeline, so both threads race to build the same processors.
    ColorPipeline p = bundled();
    std::vector<float> input(3 * 100003);  // not a multiple of the chunk size
    for (size_t i = 0; i < input.size(); ++i)
        input[i] = static_cast<float>(std::fmod(i * 0.013, 3.0));

    auto work = [&](std::vector<float>& v, Status& st, int nthreads) {
        st = p.convert(v, "srgb_texture", "ACEScg", nthreads);
        if (st)
            st = p.convert(v, "ACEScg", "ACES2065-1", nthreads);
        if (st)
            st = p.to_display(v, "ACES2065-1", "", "", nthreads);
    };
    std::vector<float> a = input, b = input, serial = input;
    Status sa, sb, ss;
    std::thread ta([&] { work(a, sa, 0); });
    std::thread tb([&] { work(b, sb, 0); });
    ta.join();
    tb.join();
    work(serial, ss, 1);
    ASSERT_TRUE(sa.ok()) << sa.message();
    ASSERT_TRUE(sb.ok()) << sb.message();
    ASSERT_TRUE(ss.ok()) << ss.message();
    // Bit-identical: same processors, each pixel converted on its own.
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
    EXPECT_EQ(std::memcmp(a.data(), serial.data(), a.size() * sizeof(float)), 0);
    EXPECT_NE(std::memcmp(a.data(), input.data(), a.size() * sizeof(float)), 0);
}

TEST(ColorConfig, DefaultColourspaceForFile)
{
    ColorPipeline p = bundled();
    using ssdo::default_colorspace_for_file;
    // The file's metadata wins when the config knows it (names, aliases, roles).
    EXPECT_EQ(default_colorspace_for_file(p, "a.exr", true, "ACEScg"), "ACEScg");
    EXPECT_EQ(default_colorspace_for_file(p, "a.png", false, "sRGB"), "srgb_texture");
    EXPECT_EQ(default_colorspace_for_file(p, "a.exr", true, "Linear"), "lin_rec709");
    EXPECT_EQ(default_colorspace_for_file(p, "a.png", false, "scene_linear"), "lin_rec709");
    // Unknown metadata is ignored; then file rules, then the bit depth.
    EXPECT_EQ(default_colorspace_for_file(p, "a.exr", true, "SomeStudioSpace"), "lin_rec709");
    EXPECT_EQ(default_colorspace_for_file(p, "dir/a.PNG", false, ""), "srgb_texture");
    EXPECT_EQ(default_colorspace_for_file(p, "a.tif", false, ""), "srgb_texture");
    EXPECT_EQ(default_colorspace_for_file(p, "a.tif", true, ""), "lin_rec709");
    EXPECT_EQ(default_colorspace_for_file(p, "a.hdr", true, ""), "lin_rec709");
}

TEST(ColorConfig, BundledConfigPassesOciocheck)
{
    if (std::system("command -v ociocheck >/dev/null 2>&1") != 0)
        GTEST_SKIP() << "ociocheck not on PATH (Debian: opencolorio-tools)";
    const std::string config = ColorPipeline::bundled_config_path();
    ASSERT_FALSE(config.empty());
    ssdo_test::TempDir tmp;
    const std::string log = tmp.file("ociocheck.txt");
    const std::string cmd = "ociocheck --iconfig '" + config + "' > '" + log + "' 2>&1";
    const int rc = std::system(cmd.c_str());
    std::ifstream f(log);
    std::stringstream out;
    out << f.rdbuf();
    ASSERT_TRUE(WIFEXITED(rc)) << cmd;
    EXPECT_EQ(WEXITSTATUS(rc), 0) << out.str();
    EXPECT_NE(out.str().find("passed"), std::string::npos) << out.str();
    EXPECT_EQ(out.str().find("ERROR"), std::string::npos) << out.str();
    EXPECT_EQ(out.str().find("WARNING"), std::string::npos) << out.str();
}
