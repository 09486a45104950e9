// SPDX-License-Identifier: Apache-2.0
// The table of options (options.h). The defaults are read from Settings{} and
// RunOptions{}, so the table cannot disagree with the structs.

#include <ssdo/options.h>
#include <ssdo/pipeline.h>

#include <sstream>

namespace ssdo {

namespace {

template <class T>
std::string text(T v)
{
    std::ostringstream os;
    os << v;
    return os.str();
}

// One row a line; a table, hence one function longer than ~150 lines would otherwise be.
std::vector<OptionInfo> make_table()
{
    const Settings d;
    const RunOptions r;
    return {
        {"radius", "--radius", "R", text(d.radius), "(0, 1e30]", "world units",
         "sampling radius r_max (as a ray-traced AO distance)", true, "0.5"},
        {"samples", "--samples", "N", text(d.samples), "[1, 4096]", "",
         "directions per interleave block (each pixel takes N/M²)", true, "32"},
        {"interleave", "--interleave", "M", text(d.interleave), "[1, 8]", "pixels",
         "interleaved sampling block size M×M (1 = off)", true, "2"},
        {"line", "--line", "K", text(d.line_steps), "[1, 64]", "", "depth tests per direction (samples on a line)",
         true, "4"},
        {"blur", "--blur", "on|off", d.blur ? "on" : "off", "on|off", "", "geometry-aware blur after interleaving",
         true, "off"},
        {"blur_radius", "--blur-radius", "PX", text(d.blur_radius), "[0, 16]", "pixels",
         "blur half-width (0 = from --interleave)", true, "2"},
        {"bias", "--bias", "F", text(d.bias), "[0, 1]", "× radius", "occlusion bias", true, "0.05"},
        {"range_check", "--range-check", "F", text(d.range_check), "[0.1, 1e6]", "× radius",
         "occluders farther than F·radius in front do not occlude", true, "2"},
        {"thickness", "--thickness", "auto|W", "auto", "auto or (0, 1e30]", "world units",
         "how thick depth-buffer surfaces are: as wide as they look (auto), or W", true, "0.1"},
        {"sender_area", "--sender-area", "auto|paper|A", "auto", "auto, paper or (0, 1e30]", "world units²",
         "bounce sender area: matched to the sampling (auto), the paper's π·r²/N, or A", true, "paper"},
        {"effects", "--effects", "LIST", format_effects(d.effects), "ao, direct, indirect, all", "",
         "effects to compute", true, "ao,direct"},
        {"estimator", "--estimator", "ssdo|gtao|bitmask", "ssdo", "ssdo|gtao|bitmask", "",
         "AO estimator: SSDO point samples, GTAO (Jimenez 2016) or visibility bitmask (Therrien 2023)", true, "gtao"},
        {"multibounce", "--multibounce", "", d.multibounce ? "on" : "off", "", "",
         "apply the Jimenez et al. 2016 multibounce fit to SSAO", true, "on"},
        {"bent", "--bent", "", d.bent_normals ? "on" : "off", "", "", "also write the bent normal layer SSDO_bent", true,
         "on"},
        {"beauty_direct", "--beauty-direct", "", d.beauty_include_direct ? "on" : "off", "", "",
         "add the renderer's direct light to SSDO_beauty", true, "on"},
        {"seed", "--seed", "S", text(d.seed), "[0, 2^32)", "", "seed of the sampling pattern (frame-independent)", true,
         "7"},
        {"env", "--env", "FILE", r.env, "", "", "lat-long environment map (EXR, HDR, PNG, ...) for SSDO_direct", true,
         "sky.exr"},
        {"env_color", "--env-color", "R,G,B", "1,1,1", "", "", "constant environment radiance (when no --env)",
         true, "0.5,0.6,0.7"},
        {"env_up", "--env-up", "y|z", "y", "y|z", "", "the environment map's up axis (z for Blender scenes)", true, "z"},
        {"env_rotate", "--env-rotate", "DEG", text(r.env_rotate), "", "degrees",
         "rotate the environment about its up axis", true, "30"},
        {"threads", "--threads", "N", "0", ">= 0", "",
         "worker threads, EXR (de)compression included (0 = all cores)", true, "2"},
        {"half", "-d", "half|float", r.write.half ? "half" : "float", "half|float", "",
         "pixel type of the new layers", false, "half"},
        {"compression", "--compression", "NAME", r.write.compression, "", "",
         "EXR compression of the new layers (none, zip, zips, piz, dwaa, ...; zip is zip:4, OpenEXR's default "
         "level; zip:1 .. zip:9)", false, "none"},
        {"single_part", "--single-part", "", "off", "", "",
         "one output part: the input's first part re-encoded with the result (default: part 'ssdo' with the "
         "result, then the input's parts copied unchanged)",
         false, "on"},
        {"in_place", "--in-place", "", "off", "", "", "allow the output to be the input (still written via a temp file)",
         false, "on"},
        {"colorconfig", "--colorconfig", "FILE", "$OCIO, else bundled", "", "", "OpenColorIO config", true,
         "studio.ocio"},
        {"env_colorspace", "--env-colorspace", "NAME", "from the file", "", "",
         "colourspace of --env (8-bit: sRGB texture, float: scene_linear)", true, "ACEScg"},
        {"aov_colorspace", "--aov-colorspace", "NAME", r.aov_colorspace, "", "",
         "colourspace of the albedo and direct AOVs", true, "srgb_texture"},
        {"working_space", "--working-space", "NAME", r.working_space, "", "", "colourspace the estimators work in",
         true, "ACEScg"},
        {"output_colorspace", "--output-colorspace", "NAME", "the working space", "", "",
         "colourspace of the written light layers", true, "ACEScg"},
        {"preview_layer", "--preview-layer", "NAME", r.preview_layer, "", "",
         "layer of the preview: SSAO, SSDO_direct, SSDO_indirect, SSDO_beauty", false, "SSAO"},
        {"preview_exposure", "--preview-exposure", "STOPS", text(r.preview_exposure), "", "stops",
         "exposure of colour previews", false, "1"},
        {"preset", "--preset", "NAME", r.read.preset, "", "",
         "renderer preset of the input AOVs: auto (detect), generic, cycles, arnold, renderman, vray, karma, redshift",
         true, "cycles"},
        {"aov", "--aov", "ROLE=CH[:Q]...", "", "", "",
         "map a role to channels, repeatable (see docs/conventions.md). ROLE: position normal depth albedo direct "
         "alpha; CH: full names 'N.X,N.Y,N.Z', one layer 'N', or empty to keep the preset's; Q: world camera "
         "camera_lh (position/normal), signed unit01 (normal), planar ray invz raw neg ramp=D0,D1 (depth), "
         "radiance lighting (direct). e.g. --aov normal=N:camera:unit01 --aov depth=VRayZDepth:ramp=0,1000",
         true, "normal=N"},
        {"fov", "--fov", "DEG", "", "(0, 180)", "degrees",
         "horizontal field of view of a pinhole camera, for files without camera matrices or world positions (with "
         "--camera-matrix: the camera, overriding the file)",
         true, "40"},
        {"ortho_width", "--ortho-width", "W", "", "(0, inf)", "world units",
         "orthographic camera, W world units across the image (like --fov otherwise)", false, "10"},
        {"camera_matrix", "--camera-matrix", "M", "", "", "",
         "world-to-camera 4x4 as 16 numbers row by row ('a,b,...' or quoted with spaces): row-major, acting on "
         "column vectors (p_cam = M p_world), camera space +x right, +y up, looking down -z (the inverse of a "
         "Blender/Maya/Houdini camera's world matrix; OpenEXR's worldToCamera is the transpose with z negated). "
         "Needs --fov or --ortho-width",
         false, "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1"},
        {"mesh", "--mesh", "FILE", r.mesh, "", "",
         "scene: also write the geometry as OBJ; run: the scene's world-space mesh (OBJ/PLY) for --peel mesh and "
         "--reference",
         true, "set.obj"},
        {"peel", "--peel", "off|layers|mesh|auto", r.peel, "off|layers|mesh|auto", "",
         "Embree visibility: layers = the frame's depth layer, the further layers in its file (Zback, Z2, Pback, "
         "deep samples, peeled parts) and the --view renders, rebuilt as surfaces; mesh = --mesh; auto = mesh if "
         "given, else layers if the file has further layers or a --view is given, else off",
         true, "layers"},
        {"view", "--view", "FILE", "", "", "",
         "repeatable: another render of the same frame from another camera (its own camera from its file; # / %04d "
         "follow the frame) whose first layer --peel layers adds",
         true, "side.exr"},
        {"layers_from", "--layers-from", "FILE", "", "", "",
         "repeatable: another file of the same frame, camera and data window — a renderer's deep output, separately "
         "peeled passes, a Zback pass (# / %04d follow the frame) — whose further depth layers --peel layers adds "
         "to the input's own",
         true, "deep.exr"},
        {"peel_thickness", "--peel-thickness", "W", text(r.peel_thickness), ">= 0", "world units",
         "thickness of the rebuilt depth layer (0 = a thin surface)", true, "0.1"},
        {"reference", "--reference", "", r.reference ? "on" : "off", "", "",
         "brute-force ray-traced AO and direct light against --mesh (ground truth)", false, "on"},
        {"reference_samples", "--reference-samples", "N", text(r.reference_samples), "[1, 65536]", "",
         "rays per pixel of --reference", false, "64"},
    };
}

}  // namespace

const std::vector<OptionInfo>& option_table()
{
    static const std::vector<OptionInfo> t = make_table();
    return t;
}

const OptionInfo* find_option(const std::string& key)
{
    for (const OptionInfo& o : option_table())
        if (key == o.key)
            return &o;
    return nullptr;
}

}  // namespace ssdo
