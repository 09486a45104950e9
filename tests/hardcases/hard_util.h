// SPDX-License-Identifier: Apache-2.0
#pragma once
// Helpers of the hard-case suite: an analytic world-space scene rendered into the AOVs a
// renderer writes (written as EXR with OIIO, so every case goes through read_frame), the
// invariants every output must keep, the continuity measure, byte-level EXR surgery for
// the bad-file cases, and a child-process runner that measures a read's peak memory.

#include <ssdo/compute.h>
#include <ssdo/env.h>
#include <ssdo/frame.h>
#include <ssdo/io.h>
#include <ssdo/settings.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace hard {

// ---- the analytic scene ----------------------------------------------------------------
//
// World space, Z up: a ground patch z = 0 (|x|, |y| < 6), a unit sphere resting on it at
// (0, 0, 1) (touching at the origin: d → 0 senders), and a wall y = 2.5 (|x| < 3,
// 0 < z < 2.5) facing −y, making a concave crease with the ground. A sun lights it with
// ray-traced shadows. Everything can be shifted by `offset` (camera too).
struct SceneParams {
    int W = 48, H = 36;                     // display window
    int x0 = 0, y0 = 0, w = -1, h = -1;     // data window (w, h < 0: the display window)
    double offset[3] = {0, 0, 0};           // added to every world coordinate
    double eye[3] = {3, -8, 2.5};
    double target[3] = {0, 0, 0.6};
    bool ortho = false;
    double ortho_scale = 0;                 // pixels per world unit (0: W / 12)
    double focal = 0;                       // perspective focal length in pixels (0: 0.9 max(W, H))
    float wall_gain = 1.0f;                 // multiplies the wall's direct radiance (bright senders)
    bool ground = true, sphere = true, wall = true;
    double ground_half = 6;                 // the ground patch is |x|, |y| < ground_half
};

struct Aovs {
    int W = 0, H = 0;      // display window
    int x0 = 0, y0 = 0;    // data window origin
    int w = 0, h = 0;      // data window size
    ssdo::Camera camera;   // the true camera (world → camera, intrinsics)
    double eye[3] = {0, 0, 0};
    // Per data-window pixel, world space. Sky: Z = inf, P = N = 0, A = 0.
    std::vector<float> P, N, Z, albedo, direct, A;
    std::vector<std::uint8_t> hit;  // 1 where a ray hit geometry
    std::size_t pixels() const { return std::size_t(w) * std::size_t(h); }
};

Aovs render(const SceneParams& p);

// ---- writing ------------------------------------------------------------------------------
struct WriteSpec {
    bool P = true, N = true, Z = true, albedo = true, direct = true, A = true;
    bool matrices = true;        // worldToCamera / worldToNDC of the true camera
    bool half = false;           // every channel as half
    bool normal_unit01 = false;  // N stored as n·0.5 + 0.5
    std::string compression = "zip";
};
/// Writes the AOVs as a generic-layout EXR (P.XYZ N.XYZ Z albedo.RGB direct.RGB A).
/// Returns "" or an error message.
std::string write_exr(const std::string& path, const Aovs& a, const WriteSpec& spec = {});

/// OpenEXR worldToCamera / worldToNDC (Imath layout) of a ssdo camera.
void exr_matrices(const ssdo::Camera& c, float w2c[16], float w2ndc[16]);

// ---- running and checking ---------------------------------------------------------------
/// The two environments every case runs under.
const ssdo::Environment& constant_env();
const ssdo::Environment& map_env();  // a z-up lat-long sky with a bright sun spot

struct Run {
    ssdo::Status status;
    ssdo::Frame frame;
    ssdo::Result result;
};
/// read_frame → compute.
Run run_file(const std::string& path, const ssdo::Environment& env, const ssdo::Settings& s = {},
             const ssdo::ReadOptions& ro = {}, int nthreads = 0);
Run run_frame(const ssdo::Frame& f, const ssdo::Environment& env, const ssdo::Settings& s = {}, int nthreads = 0);

/// The invariants of every output (gtest failures, labelled): every value finite; SSAO
/// in [0, 1]; direct, indirect, beauty ≥ 0; background pixels AO = 1 and no light; bent
/// normals unit or zero.
void expect_sane(const Run& r, const std::string& label);

/// Mean |a − b| over all elements (sizes must agree; 0 for two empty buffers).
double mean_abs_diff(const std::vector<float>& a, const std::vector<float>& b);
double max_abs_diff(const std::vector<float>& a, const std::vector<float>& b);
double mean_of(const std::vector<float>& a);
double max_of(const std::vector<float>& a);
/// Bitwise equality of every layer.
bool bitwise_equal(const ssdo::Result& a, const ssdo::Result& b);

/// Multiplies every finite value by (1 + eps·h), h ∈ [−1, 1] a per-element hash; world
/// positions move by eps·h·|P − eye| per component (relative in camera space, which is
/// what a relative perturbation means for a set far from the origin).
Aovs perturbed(const Aovs& a, double eps);

/// The continuity bounds. A 1e-4 relative perturbation of the foreground AOVs (sky codes
/// are exact values and stay as they are) can only move the outputs through samples
/// whose discrete outcome changes — occluded or open, which pixel is the sender — since
/// everything else is continuous (and a 1e-4 change of it is 1e-4 of the level). Such
/// a flip moves one pixel's SSAO by 1/N and its light by at most 1/N of the per-sample
/// radiance scale: the environment's peak radiance for SSDO_direct, the brightest
/// sender's direct radiance for SSDO_indirect, their sum for SSDO_beauty. So:
///   mean |ΔSSAO|  ≤ ao
///   mean |Δlayer| ≤ light × scale(layer)
/// i.e. at most a fraction `ao` / `light` of all samples may flip. Defaults 2e-3 and 4e-3:
/// 10× and 5× the worst seen over the suite (1.9e-4 for SSAO on a cropped window, 7.9e-4
/// for the bounce with −0 / denormal positions); NaN leaks, unstable divisions or
/// misclassified pixels show up as 1e-2 .. 1 changes (the float self-occlusion at
/// r = 1e-6 that the suite found was 3.3e-3).
struct Bounds {
    double ao = 2e-3;
    double light = 4e-3;
};
/// The largest radiance of an environment (its constant colour's largest channel, or the
/// map's peak texel).
double env_peak(const ssdo::Environment& env);
/// Writes `a` and its 1e-4 perturbation with `ws`, runs both under both environments
/// with `s`, checks each run's invariants and the change against `b`.
void expect_continuous(const Aovs& a, const std::string& dir, const std::string& label, const WriteSpec& ws = {},
                       const ssdo::Settings& s = {}, const ssdo::ReadOptions& ro = {}, const Bounds& b = {});

// ---- bytes --------------------------------------------------------------------------------
std::string read_bytes(const std::string& path);
void write_bytes(const std::string& path, const std::string& bytes);

/// The layout of a single-part scanline EXR: where each header attribute's value sits,
/// where the header ends, the chunk offset table.
struct ExrLayout {
    bool ok = false;
    std::string error;
    struct Attr {
        std::string name, type;
        std::size_t value_offset = 0, size = 0;
    };
    std::vector<Attr> attrs;
    std::size_t header_end = 0;       // first byte after the header's terminating 0
    std::size_t table_offset = 0;     // = header_end for single part
    std::size_t chunk_count = 0;
    std::vector<std::uint64_t> chunk_offsets;
    const Attr* find(const std::string& name) const;
};
ExrLayout parse_exr(const std::string& bytes);

/// A hand-made uncompressed scanline EXR: any header, whatever it claims. Channels are
/// FLOAT (type 2) unless `half`; `pixels` (row-major, channel-interleaved in the order
/// given) fills as many rows as it holds; rows past it are not written at all (the offset
/// table still names them when `full_table`).
struct RawChannel {
    std::string name;
    int type = 2;          // 0 uint, 1 half, 2 float
    int xsampling = 1, ysampling = 1;
};
struct RawExr {
    std::vector<RawChannel> channels;
    int dw[4] = {0, 0, 0, 0};   // data window xmin, ymin, xmax, ymax (inclusive)
    int disp[4] = {0, 0, 0, 0}; // display window
    int rows_written = -1;      // −1: all rows of the data window
    float value = 0.5f;         // every sample
    /// The compression the header claims. Pixel chunks are only written uncompressed (0);
    /// with another value no chunk is written and the offset table (one entry per chunk
    /// of that compression's lines) points at the end of the file.
    int compression = 0;
};
std::string make_raw_exr(const RawExr& spec);

// ---- a read in a child process ----------------------------------------------------------
struct ChildRead {
    bool exited = false;         // exited normally (not a signal)
    int exit_code = -1;
    int signal = 0;
    long peak_rss_kb = 0;        // the child's peak resident set
    std::string output;          // what it printed: "OK ..." or "ERROR <message>"
};
/// Runs read_frame(path) in a fresh process (this binary re-executed with
/// --hard-child-read), under RLIMIT_AS = `as_limit_mb` when > 0.
ChildRead read_in_child(const std::string& path, long as_limit_mb = 0, std::int64_t max_pixels = -1);
/// The child's side (called from main()).
int child_read_main(int argc, char** argv);
/// True when built with AddressSanitizer (RLIMIT_AS cannot be lowered under it).
bool under_asan();

}  // namespace hard
