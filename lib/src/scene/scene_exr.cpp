// SPDX-License-Identifier: Apache-2.0
// Writing a scene render as the multi-layer EXR a renderer would write (with the camera
// in the standard OpenEXR attributes, see docs/conventions.md), and the mesh as OBJ.
#include <ssdo/io.h>
#include <ssdo/scene.h>

#include "core/guarded.h"
#include "scene/ray_mesh.h"
#include "scene/scene_internal.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <array>
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <vector>

namespace ssdo {

namespace {

using M44f = std::array<float, 16>;  // Imath layout: m[4·row + col], row vectors

// Imath row-vector matrix of a row-major column-vector transform: the transpose.
M44f to_imath(const Mat4d& m)
{
    M44f r{};
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            r[size_t(4 * i + j)] = float(m[size_t(4 * j + i)]);
    return r;
}

// OpenEXR's worldToCamera: camera space with +z forward (ours looks down −z), so the
// z row of our transform is negated before transposing.
M44f exr_world_to_camera(const Camera& cam)
{
    Mat4d m = cam.world_to_camera;
    for (int j = 0; j < 4; ++j)
        m[size_t(8 + j)] = -m[size_t(8 + j)];
    return to_imath(m);
}

// OpenEXR's worldToNDC: [p, 1]·M = (xh, yh, zh, w), (xh/w, yh/w) = pixel / display size,
// (0, 0) at the display window's top-left corner. zh/w is 1/depth (perspective) or the
// depth (orthographic), which keeps the matrix invertible.
M44f exr_world_to_ndc(const Camera& c)
{
    const double W = c.width, H = c.height;
    Mat4d proj{};
    if (c.projection == Camera::Projection::Perspective)
        proj = {c.fx / W, 0, -c.cx / W, 0,   //
                0, -c.fy / H, -c.cy / H, 0,  //
                0, 0, 0, 1,                  //
                0, 0, -1, 0};
    else
        proj = {c.fx / W, 0, 0, c.cx / W,   //
                0, -c.fy / H, 0, c.cy / H,  //
                0, 0, -1, 0,                //
                0, 0, 0, 1};
    return to_imath(mat4_mul(proj, c.world_to_camera));
}

std::string sun_attribute(const Scene& s)
{
    char buf[256];
    std::snprintf(buf, sizeof buf, "direction %.9g %.9g %.9g irradiance %.9g %.9g %.9g", s.sun_direction[0],
                  s.sun_direction[1], s.sun_direction[2], double(s.sun_irradiance[0]), double(s.sun_irradiance[1]),
                  double(s.sun_irradiance[2]));
    return buf;
}

constexpr int kChannels = 14;
const char* const kChannelNames[kChannels] = {"P.X",      "P.Y",      "P.Z",      "N.X",      "N.Y",
                                              "N.Z",      "Z",        "albedo.R", "albedo.G", "albedo.B",
                                              "direct.R", "direct.G", "direct.B", "A"};

std::vector<float> interleave(const SceneRender& r)
{
    const std::size_t n = std::size_t(r.width) * std::size_t(r.height);
    std::vector<float> px(kChannels * n);
    for (std::size_t i = 0; i < n; ++i) {
        float* o = &px[kChannels * i];
        for (int k = 0; k < 3; ++k) {
            o[k] = r.P[3 * i + size_t(k)];
            o[3 + k] = r.N[3 * i + size_t(k)];
            o[7 + k] = r.albedo[3 * i + size_t(k)];
            o[10 + k] = r.direct[3 * i + size_t(k)];
        }
        o[6] = r.Z[i];
        o[13] = r.alpha[i];
    }
    return px;
}

OIIO::ImageSpec scene_spec(const SceneRender& render, const Scene& scene)
{
    OIIO::ImageSpec spec(render.width, render.height, kChannels, OIIO::TypeDesc::FLOAT);
    spec.channelnames.assign(kChannelNames, kChannelNames + kChannels);
    spec.z_channel = 6;
    spec.alpha_channel = 13;
    spec.attribute("compression", "zip");
    const M44f w2c = exr_world_to_camera(scene.camera), w2ndc = exr_world_to_ndc(scene.camera);
    spec.attribute("worldToCamera", OIIO::TypeMatrix44, w2c.data());
    spec.attribute("worldToNDC", OIIO::TypeMatrix44, w2ndc.data());
    spec.attribute("ssdo/scene", scene.name);
    spec.attribute("ssdo/sun", sun_attribute(scene));
    return spec;
}

Status write_exr_impl(const std::string& path, const SceneRender& render, const Scene& scene)
{
    if (Status s = detail::check_render(render, scene); !s)
        return s.with_context(path);
    const std::vector<float> pixels = interleave(render);
    const OIIO::ImageSpec spec = scene_spec(render, scene);

    // Encoded in memory, then handed to the one atomic writer of ssdo (temp file in the
    // target folder, renamed on success), so every file ssdo writes follows one policy.
    auto out = OIIO::ImageOutput::create("openexr");
    if (!out || !out->supports("ioproxy"))
        return Status::Error(path + ": cannot create an in-memory OpenEXR writer: " + OIIO::geterror());
    std::vector<unsigned char> bytes;
    OIIO::Filesystem::IOVecOutput proxy(bytes);
    if (!out->set_ioproxy(&proxy) || !out->open(path, spec))
        return Status::Error(path + ": cannot start writing: " + out->geterror());
    bool ok = out->write_image(OIIO::TypeDesc::FLOAT, pixels.data());
    ok = out->close() && ok;
    if (!ok)
        return Status::Error(path + ": encoding failed: " + out->geterror());
    return write_file_atomically(path, std::string(bytes.begin(), bytes.end()));
}

Status write_obj_impl(const std::string& path, const Mesh& mesh)
{
    if (Status s = detail::validate_mesh(mesh); !s)
        return s.with_context(path);
    std::string text = "# ssdo mesh: " + std::to_string(mesh.vertices.size() / 3) + " vertices, " +
                       std::to_string(mesh.triangles()) + " triangles\n";
    char line[128];
    for (std::size_t v = 0; v < mesh.vertices.size(); v += 3) {
        // %.9g: enough digits for every float to read back bit-exactly.
        std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", double(mesh.vertices[v]), double(mesh.vertices[v + 1]),
                      double(mesh.vertices[v + 2]));
        text += line;
    }
    for (std::size_t t = 0; t < mesh.indices.size(); t += 3) {
        std::snprintf(line, sizeof line, "f %lu %lu %lu\n", (unsigned long)mesh.indices[t] + 1,
                      (unsigned long)mesh.indices[t + 1] + 1, (unsigned long)mesh.indices[t + 2] + 1);
        text += line;
    }
    return write_file_atomically(path, text);
}

}  // namespace

Status write_scene_exr(const std::string& path, const SceneRender& render, const Scene& scene)
{
    return detail::guarded(path, "writing", [&] { return write_exr_impl(path, render, scene); });
}

Status write_obj(const std::string& path, const Mesh& mesh)
{
    return detail::guarded(path, "writing", [&] { return write_obj_impl(path, mesh); });
}

}  // namespace ssdo
