// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file env.h
/// The environment light for SSDO_direct: a constant colour or a lat-long map.
///
/// Lat-long orientation (see docs/environment.md): the top row is the up pole, the
/// bottom row the down pole. With `up = y` the centre column looks down −z and u grows
/// towards +x. With `up = z` (Blender's world) the centre column looks down +x and u
/// grows towards −y, as Cycles' equirectangular environment texture does.
/// `rotate_degrees` spins the map about the up axis (positive = counter-clockwise seen
/// from above).
/// An Environment is immutable after construction and safe to share across threads.

#include <ssdo/color.h>
#include <ssdo/status.h>

#include <memory>
#include <string>
#include <vector>

namespace ssdo {

namespace detail {
struct EnvCache;  // internal: what compute() derives from a map once (env/env_table.h)
}

/// Immutable, thread-safe environment light (scene-linear RGB radiance).
class Environment {
public:
    enum class Up { Y, Z };

    /// Uniform radiance from every direction (default: white, 1).
    static Environment constant(float r, float g, float b);
    /// Loads a lat-long map with OpenImageIO (EXR, HDR, PNG, …) into `dst`.
    /// With a colour pipeline the pixels are converted from `colorspace` (empty = from the
    /// file's metadata, else by type: integer files are sRGB textures, float files
    /// scene-linear; see default_colorspace_for_file) into `working_space`. Without one,
    /// integer files are linearised with the sRGB transfer function and float files
    /// taken as they are.
    static Status load(Environment& dst, const std::string& path, Up up, float rotate_degrees,
                       const ColorPipeline* color = nullptr, const std::string& colorspace = "",
                       const std::string& working_space = "scene_linear");
    /// Builds from an in-memory lat-long RGB image (width × height × 3 floats).
    static Status from_pixels(int width, int height, std::vector<float> rgb, Up up, float rotate_degrees,
                              Environment& out);

    Environment();
    /// True when the light is the same from every direction.
    bool is_constant() const;
    /// The constant colour (or the map's mean radiance).
    void mean(float rgb[3]) const;
    /// Radiance arriving from world direction `dir` (unit), pre-filtered over a cone of
    /// solid angle `solid_angle` steradians (≈ 2π/N for N samples), so a handful of
    /// samples give smooth light. Computed from a precomputed mip chain.
    void lookup(const double dir[3], float solid_angle, float rgb[3]) const;

    struct Impl;

private:
    friend struct detail::EnvCache;
    std::shared_ptr<const Impl> impl_;
};

}  // namespace ssdo
