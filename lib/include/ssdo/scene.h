// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file scene.h
/// Built-in procedural scenes, ray-cast with Embree into the AOVs a renderer writes:
/// the demo input and the tests' ground-truth source.

#include <ssdo/camera.h>
#include <ssdo/frame.h>
#include <ssdo/status.h>

#include <cstdint>
#include <string>
#include <vector>

namespace ssdo {

/// A world-space triangle mesh with a diffuse albedo per triangle.
struct Mesh {
    std::vector<float> vertices;         ///< xyz per vertex, world space
    std::vector<std::uint32_t> indices;  ///< 3 per triangle
    std::vector<float> albedo;           ///< rgb per triangle (may be empty: 0.8 grey)
    std::size_t triangles() const { return indices.size() / 3; }
};

/// A built-in scene: its geometry, camera and sun.
struct Scene {
    std::string name;
    Mesh mesh;
    Camera camera;
    double sun_direction[3] = {0, 0, 1};  ///< unit, world, pointing *towards* the sun
    float sun_irradiance[3] = {3, 3, 3};  ///< W/m² -ish, linear RGB, on a surface facing the sun
    float sky[3] = {0.6f, 0.7f, 0.9f};    ///< suggested constant environment radiance
};

/// Names of the built-in scenes ("cornell", "spheres", "pillars", "stool", "fence", "room").
std::vector<std::string> builtin_scene_names();
/// Builds scene `name` with a camera for a `width` × `height` image.
Status make_builtin_scene(Scene& dst, const std::string& name, int width, int height);

/// The AOVs of a rendered scene, as a renderer writes them (world space).
struct SceneRender {
    int width = 0, height = 0;
    std::vector<float> P, N, Z, albedo, direct, alpha;  ///< 3,3,1,3,3,1 floats per pixel
};

/// Ray-casts `scene` (one ray per pixel centre) into world-space AOVs; direct light is
/// the sun with ray-traced shadows, albedo/π · E · cos θ. Background: Z = inf, P = N = 0,
/// alpha 0. Needs Embree (SSDO_WITH_EMBREE).
Status render_scene(SceneRender& dst, const Scene& scene, int nthreads = 0);
/// Writes a render as a multi-layer EXR with channels P.XYZ, N.XYZ, Z, albedo.RGB,
/// direct.RGB, A and the standard `worldToCamera` / `worldToNDC` attributes.
Status write_scene_exr(const std::string& path, const SceneRender& render, const Scene& scene);
/// Writes the scene's mesh as Wavefront OBJ (world space).
Status write_obj(const std::string& path, const Mesh& mesh);
/// Converts a render into a camera-space Frame directly (no file round trip).
Status scene_frame(Frame& dst, const SceneRender& render, const Scene& scene);

}  // namespace ssdo
