// SPDX-License-Identifier: Apache-2.0
#include "test_util.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace ssdo_test {

TempDir::TempDir()
{
    namespace fs = std::filesystem;
    std::string name = "ssdo_test";
    if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
        name += std::string("_") + info->test_suite_name() + "_" + info->name();
    for (char& c : name)
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_')
            c = '_';
    std::string tmpl = (fs::temp_directory_path() / (name + "_XXXXXX")).string();
    if (!mkdtemp(tmpl.data()))
        throw std::runtime_error("mkdtemp failed for " + tmpl);
    path_ = tmpl;
}

TempDir::~TempDir()
{
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
}

std::vector<std::uint8_t> interior_mask(const ssdo::Frame& f)
{
    const int W = f.width, H = f.height;
    std::vector<std::uint8_t> edge(f.pixels(), 0), mask(f.pixels(), 0);
    auto depth = [&](int x, int y) { return -f.position[3 * (size_t(y) * size_t(W) + size_t(x)) + 2]; };
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            size_t i = size_t(y) * size_t(W) + size_t(x);
            if (!f.valid[i]) {
                edge[i] = 1;
                continue;
            }
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= W || yy >= H)
                        continue;
                    size_t k = size_t(yy) * size_t(W) + size_t(xx);
                    if (!f.valid[k] || std::fabs(depth(xx, yy) - depth(x, y)) > 0.05f * depth(x, y))
                        edge[i] = 1;
                }
        }
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            bool ok = true;
            for (int dy = -2; dy <= 2 && ok; ++dy)
                for (int dx = -2; dx <= 2 && ok; ++dx) {
                    int xx = std::clamp(x + dx, 0, W - 1), yy = std::clamp(y + dy, 0, H - 1);
                    ok = !edge[size_t(yy) * size_t(W) + size_t(xx)];
                }
            mask[size_t(y) * size_t(W) + size_t(x)] = ok ? 1 : 0;
        }
    return mask;
}

double rmse(const std::vector<float>& a, const std::vector<float>& b, int channels, const std::vector<std::uint8_t>& m)
{
    double s = 0;
    size_t n = 0;
    for (size_t i = 0; i < m.size(); ++i)
        if (m[i])
            for (int c = 0; c < channels; ++c) {
                double d = double(a[i * size_t(channels) + size_t(c)]) - double(b[i * size_t(channels) + size_t(c)]);
                s += d * d;
                ++n;
            }
    return n ? std::sqrt(s / double(n)) : 0.0;
}

std::string data_path(const std::string& name)
{
    return std::string(SSDO_TEST_DATA_DIR) + "/" + name;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b)
{
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

ssdo::AovImage aov_image_from_file(const std::string& path, const std::string& name)
{
    ssdo::AovImage img;
    img.name = name;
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
        const size_t npix = size_t(sp.width) * size_t(sp.height), nc = size_t(sp.nchannels);
        std::vector<float> all(npix * nc);
        EXPECT_TRUE(in->read_image(s, 0, 0, sp.nchannels, OIIO::TypeFloat, all.data())) << in->geterror();
        p.planes.assign(nc, std::vector<float>(npix));
        for (size_t i = 0; i < npix; ++i)
            for (size_t c = 0; c < nc; ++c)
                p.planes[c][i] = all[i * nc + c];
        img.parts.push_back(std::move(p));
    }
    return img;
}

}  // namespace ssdo_test
