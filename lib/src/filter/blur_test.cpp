// SPDX-License-Identifier: Apache-2.0
#include "filter/blur.h"

#include "core/simd.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

using namespace ssdo;

namespace {

// The blur's definition (blur.h), one pixel and one channel at a time: a neighbour
// counts unless it is outside the image or invalid, its |z| differs from the centre's by
// more than depth_tolerance·|z_c|, or its normal's dot with the centre's is below
// cos 25° (0.906); it weighs (n_c·n_k)⁸; sums in float, in window order.
std::vector<float> reference_blur(const std::vector<float>& src, int ch, const Frame& f, int r, float tol)
{
    std::vector<float> dst = src;
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            const size_t c = size_t(y) * size_t(f.width) + size_t(x);
            if (!f.valid[c])
                continue;
            const float zc = std::fabs(f.position[3 * c + 2]);
            for (int cc = 0; cc < ch; ++cc) {
                float acc = 0, wsum = 0;
                for (int dy = -r; dy <= r; ++dy)
                    for (int dx = -r; dx <= r; ++dx) {
                        const int xx = x + dx, yy = y + dy;
                        if (xx < 0 || yy < 0 || xx >= f.width || yy >= f.height)
                            continue;
                        const size_t k = size_t(yy) * size_t(f.width) + size_t(xx);
                        if (!f.valid[k] || std::fabs(std::fabs(f.position[3 * k + 2]) - zc) > tol * zc)
                            continue;
                        const float cs = f.normal[3 * c] * f.normal[3 * k] + f.normal[3 * c + 1] * f.normal[3 * k + 1] +
                                         f.normal[3 * c + 2] * f.normal[3 * k + 2];
                        if (cs < 0.906f)
                            continue;
                        const float c2 = cs * cs, c4 = c2 * c2;
                        const float w = c4 * c4;
                        acc += w * src[k * size_t(ch) + size_t(cc)];
                        wsum += w;
                    }
                if (wsum > 0)
                    dst[c * size_t(ch) + size_t(cc)] = acc / wsum;
            }
        }
    return dst;
}

// A frame of random depth steps, tilted and unnormalised normals, invalid pixels, and
// (hard) a few NaN / inf positions and normals.
Frame random_frame(int W, int H, std::uint32_t seed, bool hard = true)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Frame f;
    f.width = W, f.height = H;
    const size_t n = size_t(W) * size_t(H);
    f.position.resize(3 * n), f.normal.resize(3 * n), f.valid.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const float z = -(1.0f + (u(rng) < 0.2f ? 0.5f * u(rng) : 0.01f * u(rng)));
        f.position[3 * i] = u(rng), f.position[3 * i + 1] = u(rng), f.position[3 * i + 2] = z;
        const float tilt = u(rng) < 0.3f ? 0.8f : 0.1f;
        f.normal[3 * i] = tilt * (u(rng) - 0.5f), f.normal[3 * i + 1] = tilt * (u(rng) - 0.5f);
        f.normal[3 * i + 2] = u(rng) < 0.1f ? 1.3f : 1.0f;
        f.valid[i] = u(rng) < 0.9f;
        const float p = hard ? u(rng) : 1.0f;
        if (p < 0.01f)
            f.position[3 * i + 2] = std::numeric_limits<float>::quiet_NaN();
        else if (p < 0.02f)
            f.normal[3 * i] = std::numeric_limits<float>::infinity();
        else if (p < 0.03f)
            f.normal[3 * i + 1] = std::numeric_limits<float>::quiet_NaN();
    }
    return f;
}

std::vector<float> random_layer(size_t n, int ch, std::uint32_t seed)
{
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 2.0f);
    std::vector<float> v(n * size_t(ch));
    for (float& x : v)
        x = u(rng);
    v[0] = std::numeric_limits<float>::quiet_NaN();  // a NaN must stay where it is read
    // And an inf mid-frame (another tile than pixel 0's, in the larger frames): tiles
    // with a non-finite value take the masked channel sums, the others the unmasked.
    v[v.size() / 2] = std::numeric_limits<float>::infinity();
    return v;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b)
{
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

}  // namespace

// The blur gives the definition's bits: sizes that do and do not fill its 32-pixel
// tiles, 1×1, radius 1–3 and 16 (wider than the frame), 1, 3 and 2 channels blurred
// together, any threads.
TEST(GeometryBlur, GivesTheDefinitionsBits)
{
    const int sizes[][2] = {{1, 1}, {2, 1}, {37, 29}, {70, 41}, {64, 64}, {5, 90}};
    for (const auto& sz : sizes)
        for (int r : {1, 2, 3, 16}) {  // 16: the largest blur_radius Settings accepts
            const Frame f = random_frame(sz[0], sz[1], std::uint32_t(sz[0] * 131 + sz[1] + r));
            const size_t n = f.pixels();
            const std::vector<float> a0 = random_layer(n, 1, 7), b0 = random_layer(n, 3, 8), c0 = random_layer(n, 2, 9);
            const std::vector<float> ra = reference_blur(a0, 1, f, r, 0.05f), rb = reference_blur(b0, 3, f, r, 0.05f);
            const std::vector<float> rc = reference_blur(c0, 2, f, r, 0.05f);  // a width no layer has: the general copy
            for (int threads : {1, 2, 5}) {
                // The AVX2 row kernels (where the CPU has them) and the SSE2 ones.
                for (bool wide : {true, false}) {
                    detail::allow_wide_kernels(wide);
                    std::vector<float> a = a0, b = b0, c = c0, none;
                    geometry_blur({{&a, 1}, {&none, 3}, {&b, 3}, {&c, 2}}, f, r, 0.05f, threads);
                    detail::allow_wide_kernels(true);
                    EXPECT_TRUE(same_bits(c, rc)) << sz[0] << "x" << sz[1] << " r " << r << " threads " << threads
                                                  << " wide " << wide;
                    EXPECT_TRUE(same_bits(a, ra)) << sz[0] << "x" << sz[1] << " r " << r << " threads " << threads
                                                  << " wide " << wide;
                    EXPECT_TRUE(same_bits(b, rb)) << sz[0] << "x" << sz[1] << " r " << r << " threads " << threads
                                                  << " wide " << wide;
                }
                std::vector<float> b1 = b0;
                geometry_blur(b1, 3, f, r, 0.05f, threads);
                EXPECT_TRUE(same_bits(b1, rb)) << "alone: " << sz[0] << "x" << sz[1] << " r " << r;
            }
        }
}

// Whole tiles and rows of background (the blur passes over them) keep their values, and
// the pixels next to them get the definition's bits.
TEST(GeometryBlur, BackgroundTilesAndRowsAsDefined)
{
    Frame f = random_frame(70, 80, 11);
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x)
            if (y < 40 || (y % 7 == 0) || (x < 33 && y < 64))
                f.valid[size_t(y) * size_t(f.width) + size_t(x)] = 0;
    const std::vector<float> a0 = random_layer(f.pixels(), 1, 12), b0 = random_layer(f.pixels(), 3, 13);
    for (int r : {1, 2})
        for (bool wide : {true, false}) {
            detail::allow_wide_kernels(wide);
            std::vector<float> a = a0, b = b0;
            geometry_blur({{&a, 1}, {&b, 3}}, f, r, 0.05f, 2);
            detail::allow_wide_kernels(true);
            EXPECT_TRUE(same_bits(a, reference_blur(a0, 1, f, r, 0.05f))) << "r " << r << " wide " << wide;
            EXPECT_TRUE(same_bits(b, reference_blur(b0, 3, f, r, 0.05f))) << "r " << r << " wide " << wide;
        }
}

// A constant layer over a frame of valid pixels stays constant (a weighted mean of equal
// values), and radius 0 changes nothing.
TEST(GeometryBlur, KeepsAConstantAndRadiusZeroIsIdentity)
{
    const Frame f = random_frame(40, 33, 3, false);
    std::vector<float> c(f.pixels(), 0.25f);
    geometry_blur(c, 1, f, 2, 0.05f, 0);
    for (float v : c)
        ASSERT_EQ(v, 0.25f);
    const std::vector<float> v0 = random_layer(f.pixels(), 3, 9);
    std::vector<float> v = v0;
    geometry_blur(v, 3, f, 0, 0.05f, 0);
    EXPECT_TRUE(same_bits(v, v0));
}
