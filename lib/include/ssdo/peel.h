// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file peel.h
/// Embree-assisted depth-peel correction: surfaces rebuilt from every depth layer there
/// is (the frame's own first layer, further layers such as a renderer's back-face /
/// second-hit `Zback`, deep samples or separately peeled parts — read_depth_layers() in
/// io.h —, the first layers of renders of the same frame from other cameras, and a user
/// mesh), committed once into
/// an immutable ray-castable scene, the Occluders. compute() given Occluders decides each
/// hemisphere sample's visibility by a ray cast instead of the depth-buffer line test
/// (compute.h), which removes the two classic misclassifications of screen space
/// (Ritschel et al. 2009, sec. 4 "Limitations"): a sample behind a *thin* object called
/// occluded (a depth buffer has no thickness, so everything behind a visible surface is
/// taken to be solid — the dark bands beside the pillars of the "pillars" scene), and
/// an occluder that no layer shows (hidden) being missed.
///
/// Conventions of compute.h apply: destination first, Status return, `nthreads` last
/// (0 = all cores), nothing printed, no exception across the API.
///
/// Everything here is in the frame's *camera space* (+x right, +y up, looking down −z):
/// camera-relative coordinates keep float precision near the camera even for a set far
/// from the world origin. World-space meshes are transformed by frame.camera once, in
/// double.
///
/// Surfaces from depth layers (one quad per pixel). A pixel stands for the piece of its
/// tangent plane (its camera-space position and normal) that its footprint covers: the
/// pixel's four corner view rays are intersected with that plane — the reconstruction
/// the depth-buffer test of compute() uses, so flat surfaces are exact — and each
/// surface ends at the border of its last pixel, which is where a pixel grid puts a
/// silhouette (midway between the last covered and the first uncovered pixel centre): a
/// 2-pixel-wide pillar stays 2 pixels wide. (Triangles between pixel *centres* would
/// lose half a pixel on every side of every object: a whole pixel of a thin pillar.)
/// Two 4-neighbours are *joined* — one surface — when both are valid, their depths
/// differ by at most `SurfaceOptions::max_depth_jump` (relative), and their tangent
/// planes agree at the shared edge: each shared corner's two estimates lie within
/// `max_plane_gap_pixels` pixel footprints. That is the normal test: it cuts a
/// silhouette however small the depth jump (pillar and wall face the same way but their
/// planes are far apart), and it joins a crease (a floor meeting a wall agrees to about
/// one footprint). Joined pixels share their corner vertex, placed at the *deepest* of
/// their estimates (farthest from the camera): a point pushed away from the camera along
/// its view ray lies on or behind every visible tangent plane, so each pixel's quad lies
/// on or behind its own plane and a ray leaving the pixel's point can never hit its own
/// quad — while joined neighbours, creases included, are watertight. (Averaging would
/// lift a floor pixel at a crease above its own point: full self-occlusion.) No skin is
/// ever stretched between pixels that are not joined. A corner whose view ray meets the
/// tangent plane at a grazing angle (< ~5.7°, the threshold of compute()'s depth test) or
/// behind the camera is placed on the plane beside the pixel's point, half a pixel away:
/// it never leaves the plane, so an open plane stays exactly open.
///
/// Thickness model. A depth layer is a surface with no thickness: a ray is blocked
/// where it crosses it, and passes behind it freely. For thin objects that is the truth
/// (a ray that passes a pillar crosses its front surface, or misses it), and it is what
/// removes the dark bands. A solid object seen from one side only, however, is then
/// hollow: a ray entering through a hidden side and leaving through its hidden back
/// crosses no surface. `PeelInputs::thickness` > 0 therefore optionally closes the first
/// layer into a shell: a copy of it pushed `thickness` away from the camera along the
/// view rays, joined to the front along every open boundary edge — every visible
/// surface is then taken to be a slab of that thickness (the depth buffer's range check
/// in compute() is the same model with thickness range_check·radius, applied everywhere).
/// The default is 0: with a second layer or a mesh the hidden sides are known, and
/// without them a thin-object scene is better served by no thickness; set it to about
/// the size of the solid objects (≤ radius) for scenes of boxes and boulders.

#include <ssdo/frame.h>
#include <ssdo/scene.h>
#include <ssdo/status.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ssdo {

/// One further depth layer over the frame's data window (same size, same camera), as io
/// supplies it: a renderer's back-face or second-hit depth (`Zback`), a peeled layer, a
/// deep sample layer, a separately rendered part. Element (x, y) starts at 3·(y·width + x).
struct DepthLayer {
    /// What the layer is, for messages ("Zback", "peel 2", "file.exr: part 3").
    std::string name;
    /// Camera-space position, 3 floats per pixel. Required.
    std::vector<float> position;
    /// Camera-space normal, 3 floats per pixel (either orientation). Optional: when empty
    /// it is reconstructed from the positions (per axis, the one-sided difference towards
    /// the neighbour of nearer depth, so both sides of a silhouette get their own surface's
    /// normal).
    std::vector<float> normal;
    /// 1 where the layer holds a surface. Required. Pixels with non-finite positions, or
    /// depth ≤ 0 or ≥ 1e10 (perspective), are treated as empty whatever the mask says.
    std::vector<std::uint8_t> valid;
};

/// How a depth layer is turned into triangles (see the file comment).
struct SurfaceOptions {
    /// Largest relative depth difference |d_a − d_b| / min(d_a, d_b) of two neighbouring
    /// pixels that may still be joined. Range (0, 100]. Default 0.1 (a floor seen at 2°
    /// grazing angle at 1920 px still joins; pillars 6 % of their distance in front of a
    /// wall are still cut by the tangent-plane test).
    float max_depth_jump = 0.1f;
    /// Tangent-plane agreement (the normal test): two neighbours are joined only if their
    /// estimates of each shared corner lie within this many pixel footprints (pixel size
    /// at that depth) of each other. Joined corners move to the deepest estimate, so this
    /// also bounds the chamfer at convex edges. Range [0, 64]. Default 2 (a 90° crease
    /// agrees to ~1 footprint; a silhouette disagrees by its depth gap, many footprints).
    float max_plane_gap_pixels = 2.0f;
};

/// Which sources build_occluders() uses. An empty selection is an error.
struct PeelInputs {
    /// Triangulate the frame's own position/normal/valid buffers. Default on.
    bool first_layer = true;
    /// Further depth layers (moved in by io; each must match the frame's data window).
    std::vector<DepthLayer> layers;
    /// Extra views: frames of the same scene from other cameras (read_frame() of another
    /// render of the same shot, each with its own camera and data window). Each view's
    /// first layer is triangulated in its own camera space exactly as the frame's own (the
    /// same SurfaceOptions), then carried into the frame's camera space by
    /// frame.world_to_camera · view.world_to_camera⁻¹, composed and applied in double
    /// (camera to camera, never through float world coordinates). A view shows the sides
    /// and backs the frame's camera does not see: the hidden occluders of the file comment.
    /// Not owned; only read during build_occluders(). A view that fails Frame::validate()
    /// or whose camera pose is not invertible is an error naming the view's index.
    std::vector<const Frame*> views;
    /// A world-space mesh (e.g. from load_mesh(), or the built-in scene's). Not owned; only
    /// read during build_occluders(). Triangles with a non-finite vertex (after the
    /// transform) or zero area are dropped and counted in OccluderStats; an index out of
    /// range is an error.
    const Mesh* mesh = nullptr;
    /// First-layer shell thickness in world units (see the file comment); 0 = surface only.
    /// Range [0, 1e30]. Default 0.
    float thickness = 0.0f;
    /// Triangulation of the first layer and of `layers`.
    SurfaceOptions surface;
};

/// What build_occluders() made (for the plan report and tests).
struct OccluderStats {
    std::uint64_t first_layer_triangles = 0;  ///< from the frame's own layer
    std::uint64_t shell_triangles = 0;        ///< thickness shell: back copy + side walls
    std::uint64_t layer_triangles = 0;        ///< from PeelInputs::layers, all together
    std::uint64_t view_triangles = 0;         ///< from PeelInputs::views, all together
    std::uint64_t mesh_triangles = 0;         ///< from PeelInputs::mesh, after cleaning
    std::uint64_t dropped_triangles = 0;      ///< mesh triangles dropped (non-finite / degenerate)
    double build_seconds = 0;                 ///< wall time of the whole build
};

/// An immutable, committed Embree scene in one frame's camera space. Copies share the
/// scene (reference counted); every const member is thread-safe, so one Occluders serves
/// every worker thread. Default-constructed: empty.
class Occluders {
public:
    Occluders();
    ~Occluders();
    Occluders(const Occluders&);
    Occluders& operator=(const Occluders&);
    Occluders(Occluders&&) noexcept;
    Occluders& operator=(Occluders&&) noexcept;

    /// True when nothing was built (default-constructed, or a failed build's leftover).
    bool empty() const;
    /// Triangles in the scene.
    std::uint64_t triangles() const;
    /// What the build made.
    OccluderStats stats() const;
    /// True when built for `frame`'s data window and camera (same size, origin, intrinsics
    /// and world-to-camera transform): the only frame whose rays it can answer.
    bool matches(const Frame& frame) const;

    /// True when any triangle lies along org + t·dir, t in (tnear, tfar). Camera space;
    /// `dir` unit length. False when empty.
    bool occluded(const float org[3], const float dir[3], float tnear, float tfar) const;
    /// The nearest hit's distance `t` along org + t·dir, t in (tnear, tfar). False when
    /// nothing is hit (t unchanged).
    bool intersect(const float org[3], const float dir[3], float tnear, float tfar, float& t) const;

    struct Impl;  ///< private (lib/src/peel)

private:
    std::shared_ptr<const Impl> impl_;
    friend Status build_occluders(Occluders& dst, const Frame& frame, const PeelInputs& in, int nthreads);
};

/// Triangulates the frame's first layer (position, normal, valid) into a camera-space
/// mesh `dst` (see the file comment), front faces towards the camera: the exact surface
/// build_occluders() makes of it (each pixel quad split into two triangles as Embree
/// splits its quad primitives), for inspection (write_obj) and tests.
Status first_layer_surface(Mesh& dst, const Frame& frame, const SurfaceOptions& opt = {}, int nthreads = 0);

/// Triangulates a further depth layer over `frame`'s data window and camera into a
/// camera-space mesh `dst`. Fails when its buffers do not match the frame's size.
Status layer_surface(Mesh& dst, const Frame& frame, const DepthLayer& layer, const SurfaceOptions& opt = {},
                     int nthreads = 0);

/// Triangulates the first layer of `view` (another camera's frame of the same scene, see
/// PeelInputs::views) in its own camera space and carries it into `frame`'s camera space:
/// the exact surface build_occluders() adds for that view, as triangles, for inspection
/// and tests. Fails on an invalid frame or view, or a camera pose that is not invertible.
Status view_surface(Mesh& dst, const Frame& frame, const Frame& view, const SurfaceOptions& opt = {},
                    int nthreads = 0);

/// Transforms a world-space mesh into `camera`'s space (in double) into `dst`, dropping
/// triangles with a non-finite vertex or zero area (their number into `*dropped` when
/// given). Fails (naming the index) on sizes that do not match or an index out of range.
Status camera_space_mesh(Mesh& dst, const Mesh& world, const Camera& camera, std::size_t* dropped = nullptr);

/// Largest mesh load_mesh() accepts (vertices, and triangles after fan triangulation):
/// bigger counts are refused before anything large is allocated.
constexpr std::size_t kMaxMeshElements = std::size_t(1) << 26;

/// What load_mesh() found and cleaned.
struct MeshLoadInfo {
    std::size_t vertices = 0;             ///< vertices read
    std::size_t polygons = 0;             ///< faces read (before fan triangulation)
    std::size_t triangles = 0;            ///< triangles kept
    std::size_t dropped_nonfinite = 0;    ///< triangles dropped: a vertex is NaN / inf
    std::size_t dropped_degenerate = 0;   ///< triangles dropped: repeated index or zero area
};

/// Loads a triangle mesh (world space, as exported with the shot) from Wavefront OBJ
/// (`v` and `f` records; faces of any size fan-triangulated; `v/vt/vn` forms and negative,
/// relative indices accepted; everything else ignored) or PLY (`format ascii` or
/// `binary_little_endian`; element `vertex` with float/double x, y, z; element `face`
/// with list `vertex_indices` (or `vertex_index`); other elements and properties skipped),
/// chosen by the file's first bytes. Triangles with a non-finite vertex or a repeated
/// index / zero area are dropped and counted in `*info`; a missing, unreadable, empty
/// (no triangle left), truncated or malformed file, an index out of range, a big-endian
/// PLY, or counts beyond kMaxMeshElements are errors naming the file (and line).
Status load_mesh(Mesh& dst, const std::string& path, MeshLoadInfo* info = nullptr);

/// Builds the occluders of `frame` from the sources `in` selects, in camera space: the
/// first layer (and its optional thickness shell), every further layer, every extra
/// view's first layer, and the mesh, as separate geometries of one committed scene. `nthreads` also bounds Embree's build
/// threads. Fails without Embree (SSDO_WITH_EMBREE), on an empty selection, a layer whose
/// size differs from the frame's, an invalid frame or option, or a mesh index out of
/// range; on failure `dst` is left empty.
Status build_occluders(Occluders& dst, const Frame& frame, const PeelInputs& in, int nthreads = 0);

}  // namespace ssdo
