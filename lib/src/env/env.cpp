// SPDX-License-Identifier: Apache-2.0
#include <ssdo/env.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <exception>

namespace ssdo {

namespace {
constexpr double kPi = 3.14159265358979323846;

struct Level {
    int w = 0, h = 0;
    std::vector<float> rgb;
};

inline float srgb_to_linear(float v)
{
    return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}
}  // namespace

struct Environment::Impl {
    bool constant = true;
    float mean[3] = {1, 1, 1};
    Up up = Up::Y;
    double rotate = 0;  // radians
    // Mip chain of the lat-long map: level 0 is the file, each next level halves both
    // sizes by a 2×2 box (rows weighted by their solid angle, cos(latitude)).
    std::vector<Level> levels;

    void texel(const Level& L, int x, int y, float out[3]) const
    {
        x = ((x % L.w) + L.w) % L.w;  // longitude wraps
        y = std::clamp(y, 0, L.h - 1);
        const float* p = &L.rgb[3 * (size_t(y) * size_t(L.w) + size_t(x))];
        out[0] = p[0], out[1] = p[1], out[2] = p[2];
    }
    void bilinear(const Level& L, double u, double v, float out[3]) const
    {
        double fx = u * L.w - 0.5, fy = v * L.h - 0.5;
        int x0 = int(std::floor(fx)), y0 = int(std::floor(fy));
        float ax = float(fx - x0), ay = float(fy - y0);
        float a[3], b[3], c[3], d[3];
        texel(L, x0, y0, a), texel(L, x0 + 1, y0, b), texel(L, x0, y0 + 1, c), texel(L, x0 + 1, y0 + 1, d);
        for (int k = 0; k < 3; ++k)
            out[k] = (a[k] * (1 - ax) + b[k] * ax) * (1 - ay) + (c[k] * (1 - ax) + d[k] * ax) * ay;
    }
};

Environment::Environment() : impl_(std::make_shared<Impl>()) {}

Environment Environment::constant(float r, float g, float b)
{
    auto impl = std::make_shared<Impl>();
    auto safe = [](float v) { return std::isfinite(v) && v > 0 ? v : 0.0f; };
    impl->mean[0] = safe(r), impl->mean[1] = safe(g), impl->mean[2] = safe(b);
    Environment e;
    e.impl_ = impl;
    return e;
}

bool Environment::is_constant() const { return impl_->constant; }

void Environment::mean(float rgb[3]) const
{
    rgb[0] = impl_->mean[0], rgb[1] = impl_->mean[1], rgb[2] = impl_->mean[2];
}

Status Environment::from_pixels(int width, int height, std::vector<float> rgb, Up up, float rotate_degrees,
                                Environment& out)
{
    if (width <= 0 || height <= 0 || rgb.size() != size_t(width) * size_t(height) * 3)
        return Status::Error("environment map: pixel buffer does not match its size");
    if (!std::isfinite(rotate_degrees))
        return Status::Error("environment map: rotation is not finite");
    try {
        auto impl = std::make_shared<Impl>();
        impl->constant = false;
        impl->up = up;
        impl->rotate = double(rotate_degrees) * kPi / 180.0;
        for (float& v : rgb)  // NaN, Inf and negative radiance are not light
            v = (std::isfinite(v) && v > 0) ? std::min(v, 1e20f) : 0.0f;
        Level l0;
        l0.w = width, l0.h = height, l0.rgb = std::move(rgb);
        impl->levels.push_back(std::move(l0));
        while (impl->levels.back().w > 1 || impl->levels.back().h > 1) {
            const Level& a = impl->levels.back();
            Level b;
            b.w = std::max(1, a.w / 2), b.h = std::max(1, a.h / 2);
            b.rgb.assign(size_t(b.w) * size_t(b.h) * 3, 0.0f);
            for (int y = 0; y < b.h; ++y)
                for (int x = 0; x < b.w; ++x) {
                    double acc[3] = {0, 0, 0}, wsum = 0;
                    for (int dy = 0; dy < 2; ++dy)
                        for (int dx = 0; dx < 2; ++dx) {
                            int sx = std::min(a.w - 1, 2 * x + dx), sy = std::min(a.h - 1, 2 * y + dy);
                            double lat = kPi * ((sy + 0.5) / a.h - 0.5);
                            double w = std::max(1e-6, std::cos(lat));
                            const float* p = &a.rgb[3 * (size_t(sy) * size_t(a.w) + size_t(sx))];
                            for (int k = 0; k < 3; ++k)
                                acc[k] += w * p[k];
                            wsum += w;
                        }
                    for (int k = 0; k < 3; ++k)
                        b.rgb[3 * (size_t(y) * size_t(b.w) + size_t(x)) + size_t(k)] = float(acc[k] / wsum);
                }
            impl->levels.push_back(std::move(b));
        }
        const Level& top = impl->levels.back();
        for (int k = 0; k < 3; ++k)
            impl->mean[k] = top.rgb[size_t(k)];
        out.impl_ = impl;
    } catch (const std::exception& e) {
        return Status::Error(std::string("environment map: ") + e.what());
    }
    return Status::OK();
}

Status Environment::load(const std::string& path, Up up, float rotate_degrees, Environment& out,
                         const ColorPipeline* color, const std::string& colorspace, const std::string& working_space)
{
    try {
        auto in = OIIO::ImageInput::open(path);
        if (!in)
            return Status::Error(path + ": cannot open environment map: " + OIIO::geterror());
        const OIIO::ImageSpec spec = in->spec();
        if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
            return Status::Error(path + ": environment map has no pixels");
        if (std::int64_t(spec.width) * spec.height > (std::int64_t(1) << 28) || spec.nchannels > 1024)
            return Status::Error(path + ": environment map is too large");
        // Only the first three channels are read (RGB; fewer are repeated): a file with
        // hundreds of channels costs no more than an RGB one.
        const int nch = std::min(spec.nchannels, 3);
        std::vector<float> all(size_t(spec.width) * size_t(spec.height) * size_t(nch));
        if (!in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, all.data()) || in->has_error())
            return Status::Error(path + ": cannot read environment map: " + in->geterror());
        const bool is_float = spec.format.is_floating_point();
        const std::string file_cs = spec.get_string_attribute("oiio:ColorSpace");
        std::vector<float> rgb(size_t(spec.width) * size_t(spec.height) * 3);
        for (size_t i = 0; i < size_t(spec.width) * size_t(spec.height); ++i)
            for (int k = 0; k < 3; ++k)
                rgb[3 * i + size_t(k)] = all[i * size_t(nch) + size_t(std::min(k, nch - 1))];
        all.clear();
        if (color && color->valid()) {
            std::string from = colorspace.empty() ? default_colorspace_for_file(*color, path, is_float, file_cs)
                                                  : colorspace;
            if (Status st = color->convert(rgb, from, working_space); !st)
                return st.with_context(path + ": environment map colourspace");
        } else if (!is_float && file_cs != "Linear" && file_cs != "linear" && file_cs != "scene_linear") {
            // Integer formats are display-encoded images (PNG, JPEG, 8/16-bit TIFF).
            for (float& v : rgb)
                v = srgb_to_linear(v);
        }
        return from_pixels(spec.width, spec.height, std::move(rgb), up, rotate_degrees, out).with_context(path);
    } catch (const std::exception& e) {
        return Status::Error(path + ": " + e.what());
    }
}

void Environment::lookup(const double dir[3], float solid_angle, float rgb[3]) const
{
    const Impl& m = *impl_;
    if (m.constant) {
        rgb[0] = m.mean[0], rgb[1] = m.mean[1], rgb[2] = m.mean[2];
        return;
    }
    // Map the world direction into the map's frame: "up" is the pole, the rotation spins
    // the map about it. See docs/environment.md for the picture of both orientations.
    double x = dir[0], y, z;
    if (m.up == Up::Y)
        y = dir[1], z = dir[2];
    else  // z-up (Blender): the pole is +z and the centre column +x, u towards −y
        x = -dir[1], y = dir[2], z = -dir[0];
    double len = std::sqrt(x * x + y * y + z * z);
    if (!(len > 0 && len < 1e300)) {  // zero, NaN or infinite: no direction
        rgb[0] = m.mean[0], rgb[1] = m.mean[1], rgb[2] = m.mean[2];
        return;
    }
    x /= len, y /= len, z /= len;
    // 0 looks down −z: the map's centre column. Adding the rotation turns the map's
    // content counter-clockwise about up (right-hand rule): for +90° what the centre
    // showed is seen 90° to the left of it.
    double phi = std::atan2(x, -z) + m.rotate;
    double u = 0.5 + phi / (2 * kPi);
    u -= std::floor(u);
    double v = std::acos(std::clamp(y, -1.0, 1.0)) / kPi;
    // Pick the mip level whose texel solid angle (at the equator, 2π/w · π/h) matches the
    // sample's cone, and blend the two nearest levels: a smooth pre-filter.
    const Level& l0 = m.levels.front();
    double texel0 = (2 * kPi / l0.w) * (kPi / l0.h);
    double lod = (solid_angle > 0) ? 0.5 * std::log2(std::max(1.0, double(solid_angle) / texel0)) : 0.0;
    lod = std::clamp(lod, 0.0, double(m.levels.size() - 1));
    int la = int(std::floor(lod));
    int lb = std::min(la + 1, int(m.levels.size()) - 1);
    float t = float(lod - la);
    float a[3], b[3];
    m.bilinear(m.levels[size_t(la)], u, v, a);
    m.bilinear(m.levels[size_t(lb)], u, v, b);
    for (int k = 0; k < 3; ++k)
        rgb[k] = a[k] * (1 - t) + b[k] * t;
}

}  // namespace ssdo
