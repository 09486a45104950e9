// SPDX-License-Identifier: Apache-2.0
#pragma once
// The constants every estimator derives from the Settings and the frame, built once per
// frame by one function (XeGTAO's pattern: one settings struct, constants derived once),
// so that the estimators, the tile skip and the ray-cast visibility read the same floats.
#include <ssdo/frame.h>
#include <ssdo/settings.h>

#include <algorithm>

namespace ssdo {
namespace detail {

struct Derived {
    float radius = 0;      // r_max, world units
    float bias_dist = 0;   // bias · r: the occlusion bias, world units
    float range_dist = 0;  // range_check · r: the range check and the thickness model's cap
    int M = 1;             // the interleave block size
    int spp = 1;           // directions (slices) per pixel: max(1, samples / M²)
    // One sample's solid angle 2π / (spp · M²): the blur merges a block, so that is the
    // count each output pixel stands on.
    float env_solid_angle = 0;
    float sender_area = 0;  // the bounce's constant A_s, 0 for the density-matched rule
    int blur_radius = 0;    // the blur's half-width in pixels; 0 = no blur
    // The projection in float, relative to the data window (the hot loops' copy).
    bool ortho = false;
    float fx = 0, fy = 0, cx = 0, cy = 0, width_f = 0, height_f = 0;

    static Derived of(const Settings& s, const Frame& f)
    {
        Derived d;
        d.radius = s.radius;
        d.bias_dist = s.bias * s.radius;
        d.range_dist = s.range_check * s.radius;
        d.M = s.interleave;
        d.spp = s.samples_per_pixel();
        d.env_solid_angle = 2.0f * 3.14159265358979323846f / float(d.spp * d.M * d.M);
        d.sender_area = s.effective_sender_area();
        // The block's pattern needs the blur to merge it; M = 1 is blurred only when asked.
        if (s.blur && (d.M > 1 || s.blur_radius > 0))
            d.blur_radius = s.blur_radius > 0 ? s.blur_radius : std::max(1, d.M / 2);
        d.ortho = f.camera.projection == Camera::Projection::Orthographic;
        d.fx = float(f.camera.fx), d.fy = float(f.camera.fy);
        d.cx = float(f.camera.cx - f.origin_x), d.cy = float(f.camera.cy - f.origin_y);
        d.width_f = float(f.width), d.height_f = float(f.height);
        return d;
    }
};

}  // namespace detail
}  // namespace ssdo
