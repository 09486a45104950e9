// SPDX-License-Identifier: Apache-2.0
#pragma once
// Internals of the depth-peel correction shared by the files of lib/src/peel.

#include <ssdo/camera.h>
#include <ssdo/peel.h>
#include <ssdo/scene.h>
#include <ssdo/status.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace ssdo {
namespace detail {

/// A depth layer by reference: the frame's own buffers or a DepthLayer's, no copy.
struct LayerView {
    int width = 0, height = 0;
    int origin_x = 0, origin_y = 0;       // data window origin in display pixels
    const float* position = nullptr;      // 3 per pixel, camera space
    const float* normal = nullptr;        // 3 per pixel, or null: reconstructed
    const std::uint8_t* valid = nullptr;  // 1 per pixel
};

/// A layer surface: one quad per pixel (plus the shell's), 4 vertex indices each. A
/// quad (v0, v1, v2, v3) is the triangles (v0, v1, v3) and (v2, v3, v1) — Embree's split
/// of its quad primitive, whose BVH builds ~2.5× faster than one over the triangle pairs.
struct QuadMesh {
    std::vector<float> vertices;        // xyz, camera space
    std::vector<std::uint32_t> quads;   // 4 per quad
    std::size_t count() const { return quads.size() / 4; }
};

/// Triangulates a layer (peel.h, "Surfaces from depth layers") into `dst`. With
/// `thickness` > 0 the shell (back copy + side walls) is appended after the front quads
/// and their number stored in `*shell_quads`.
Status triangulate_layer(QuadMesh& dst, const Camera& camera, const LayerView& layer, const SurfaceOptions& opt,
                         float thickness, int nthreads, std::uint64_t* shell_quads);

/// The quads' two triangles each, in Embree's split, as a Mesh.
Mesh quads_to_mesh(QuadMesh&& q);

/// Checks SurfaceOptions' ranges; the message names the field.
Status validate_surface_options(const SurfaceOptions& opt);

/// The frame's own position / normal / valid buffers as a layer.
LayerView first_layer_view(const Frame& frame);
/// Checks `layer`'s buffer sizes against `frame` (message names the layer) and views it.
Status layer_view(const Frame& frame, const DepthLayer& layer, LayerView& view);

/// Transforms and cleans a world-space mesh (camera_space_mesh() of peel.h) and reports
/// the two kinds of dropped triangles separately.
Status clean_mesh(Mesh& dst, const Mesh& src, const Mat4d* transform, std::size_t& dropped_nonfinite,
                  std::size_t& dropped_degenerate);

}  // namespace detail
}  // namespace ssdo
