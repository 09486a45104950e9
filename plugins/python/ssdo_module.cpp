// SPDX-License-Identifier: Apache-2.0
//
// ssdo._ssdo — the compiled half of the `ssdo` Python package (pybind11). The package's
// __init__.py re-exports everything here and adds compute_imagebuf(), which needs
// OpenImageIO's own Python module.
//
// Settings are keyword arguments spelled as the CLI spells its options: the rows of the
// library's option table (options.h) the hosts take (radius, samples, ..., colorconfig,
// working_space, peel, mesh, view, layers_from, ...), or ssdo::Settings field names
// (line_steps, bent_normals, ...); their defaults are the table's, the CLI's. Failed
// calls (a Status that is not ok) raise ssdo.Error (a RuntimeError) with the library's
// message.
//
// Built on the public libssdo API only.

#include "run_options.h"

#include <ssdo/ssdo.h>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

namespace py = pybind11;
using ssdo_plugin::RunOptions;

namespace {

// ssdo.Error, created at import.
py::object& error_type()
{
    static py::object t;
    return t;
}

[[noreturn]] void raise_error(const std::string& message)
{
    PyErr_SetString(error_type().ptr(), message.c_str());
    throw py::error_already_set();
}

void check(const ssdo::Status& st, const std::string& context = "")
{
    if (st)
        return;
    const std::string& m = st.message();
    // As the CLI: the library's messages usually start with the file already.
    if (!context.empty() && m.rfind(context, 0) != 0)
        raise_error(context + ": " + m);
    raise_error(m);
}

std::string py_repr(const py::handle& o)
{
    return py::str(py::repr(o)).cast<std::string>();
}

// Python value → the plugins' setting Value (None → not given).
bool to_value(const std::string& key, const py::handle& o, ssdo_plugin::Value& out)
{
    if (o.is_none())
        return false;
    if (py::isinstance<py::bool_>(o)) {
        out = o.cast<bool>();
    } else if (py::isinstance<py::int_>(o) || py::isinstance<py::float_>(o)) {
        out = o.cast<double>();
    } else if (py::isinstance<py::str>(o)) {
        out = o.cast<std::string>();
    } else if (py::isinstance<py::dict>(o)) {
        std::map<std::string, std::string> m;
        for (auto kv : o.cast<py::dict>()) {
            if (!py::isinstance<py::str>(kv.first) || !py::isinstance<py::str>(kv.second))
                throw py::type_error("setting '" + key + "' maps role names to channel strings, got " + py_repr(o));
            m[kv.first.cast<std::string>()] = kv.second.cast<std::string>();
        }
        out = m;
    } else if (py::isinstance<py::sequence>(o) && !py::isinstance<py::array>(o) && py::len(o) > 0 &&
               py::isinstance<py::str>(o.cast<py::sequence>()[0])) {
        try {
            out = o.cast<std::vector<std::string>>();
        } catch (const py::cast_error&) {
            throw py::type_error("setting '" + key + "' needs a list of strings, got " + py_repr(o));
        }
    } else if (py::isinstance<py::sequence>(o) || py::isinstance<py::array>(o)) {
        std::vector<double> v;
        try {
            v = o.cast<std::vector<double>>();
        } catch (const py::cast_error&) {
            throw py::type_error("setting '" + key + "' needs a list of numbers, got " + py_repr(o));
        }
        out = v;
    } else {
        // numpy scalars and the like
        try {
            out = o.cast<double>();
        } catch (const py::cast_error&) {
            throw py::type_error("setting '" + key + "' cannot be " + py_repr(o));
        }
    }
    return true;
}

/// Applies `settings=` (an ssdo.Settings, the base) and then every other keyword in `kw`
/// that is a setting. Keywords in `reserved` are left to the caller; any other unknown
/// keyword is a TypeError, a bad value a ValueError.
RunOptions run_options(const py::kwargs& kw, const std::vector<std::string>& reserved = {})
{
    RunOptions o;
    if (kw.contains("settings") && !kw["settings"].is_none()) {
        py::object s = kw["settings"];
        if (!py::isinstance<ssdo::Settings>(s))
            throw py::type_error("settings= needs an ssdo.Settings, got " + py_repr(s));
        o.settings = s.cast<ssdo::Settings>();
    }
    for (auto item : kw) {
        const std::string key = item.first.cast<std::string>();
        if (key == "settings")
            continue;
        bool skip = false;
        for (const auto& r : reserved)
            skip = skip || r == key;
        if (skip)
            continue;
        if (!ssdo_plugin::is_setting_key(key))
            throw py::type_error(ssdo_plugin::apply_setting(o, key, false));  // "unknown setting 'x' (known: ...)"
        ssdo_plugin::Value v;
        if (!to_value(key, item.second, v))
            continue;  // None: keep the default
        if (std::string e = ssdo_plugin::apply_setting(o, key, v); !e.empty())
            throw py::value_error(e);
    }
    check(o.settings.validate());
    return o;
}

template <class T>
T kw_get(const py::kwargs& kw, const char* key, T def)
{
    if (kw.contains(key) && !kw[key].is_none())
        return kw[key].cast<T>();
    return def;
}

// ---- numpy helpers ---------------------------------------------------------------------

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

// An HxWxC float32 copy of `o`, with the role named in every error.
FloatArray image_array(const py::handle& o, const char* role, int channels, py::ssize_t& H, py::ssize_t& W)
{
    FloatArray a;
    try {
        a = FloatArray::ensure(o);
    } catch (const py::error_already_set&) {
        a = FloatArray();
    }
    if (!a)
        throw py::type_error(std::string(role) + ": needs a numeric array, got " + py_repr(py::type::handle_of(o)));
    const bool ok = channels == 1 ? (a.ndim() == 2 || (a.ndim() == 3 && a.shape(2) == 1))
                                  : (a.ndim() == 3 && a.shape(2) == channels);
    if (!ok) {
        std::ostringstream os;
        os << role << ": needs an HxW" << (channels == 1 ? "" : "x" + std::to_string(channels)) << " array, got shape (";
        for (py::ssize_t k = 0; k < a.ndim(); ++k)
            os << (k ? ", " : "") << a.shape(k);
        os << (a.ndim() == 1 ? ",)" : ")");
        throw py::value_error(os.str());
    }
    if (H < 0) {
        H = a.shape(0), W = a.shape(1);
        if (H <= 0 || W <= 0)
            throw py::value_error(std::string(role) + ": the image is empty");
    } else if (a.shape(0) != H || a.shape(1) != W) {
        throw py::value_error(std::string(role) + ": is " + std::to_string(a.shape(0)) + "x" +
                              std::to_string(a.shape(1)) + " (HxW) but position is " + std::to_string(H) + "x" +
                              std::to_string(W));
    }
    return a;
}

std::vector<float> to_vector(const FloatArray& a)
{
    return std::vector<float>(a.data(), a.data() + a.size());
}

py::array_t<float> from_vector(const std::vector<float>& v, int H, int W, int channels)
{
    std::vector<py::ssize_t> shape = {H, W};
    if (channels > 1)
        shape.push_back(channels);
    py::array_t<float> a(shape);
    std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(float));
    return a;
}

py::dict result_dict(const ssdo::Result& r)
{
    py::dict d;
    for (const auto& l : ssdo_plugin::result_layers(r))
        if (!l.data->empty())
            d[py::str(l.name)] = from_vector(*l.data, r.height, r.width, int(l.channels.size()));
    return d;
}

py::dict counters_dict(const ssdo::Counters& c)
{
    py::dict d;
    d["pixels_total"] = c.pixels_total;
    d["pixels_estimated"] = c.pixels_estimated;
    d["samples"] = c.samples;
    d["depth_tests"] = c.depth_tests;
    d["env_lookups"] = c.env_lookups;
    return d;
}

// ---- Camera ------------------------------------------------------------------------------

py::array_t<double> mat_to_numpy(const ssdo::Mat4d& m)
{
    py::array_t<double> a({4, 4});
    std::memcpy(a.mutable_data(), m.data(), sizeof(double) * 16);
    return a;
}

ssdo::Mat4d mat_from_python(const py::handle& o)
{
    if (o.is_none())
        return ssdo::mat4_identity();
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
    if (!a || a.size() != 16 || !(a.ndim() == 1 || (a.ndim() == 2 && a.shape(0) == 4)))
        throw py::value_error("world_to_camera needs a 4x4 matrix (row-major, column vectors), got " + py_repr(o));
    ssdo::Mat4d m;
    std::memcpy(m.data(), a.data(), sizeof(double) * 16);
    return m;
}

std::string projection_name(ssdo::Camera::Projection p)
{
    return p == ssdo::Camera::Projection::Orthographic ? "orthographic" : "perspective";
}

// ---- the calls -----------------------------------------------------------------------------

ssdo::WriteOptions write_options(const py::kwargs& kw)
{
    ssdo::WriteOptions wo;
    wo.half = kw_get<bool>(kw, "half", wo.half);
    wo.compression = kw_get<std::string>(kw, "compression", wo.compression);
    wo.pass_through = kw_get<bool>(kw, "pass_through", wo.pass_through);
    wo.allow_overwrite_input = kw_get<bool>(kw, "in_place", wo.allow_overwrite_input);
    if (kw_get<bool>(kw, "single_part", false))
        wo.layout = ssdo::WriteOptions::Layout::SinglePart;
    return wo;
}

// One frame through the library's pipeline (pipeline.h), as the CLI runs it.
ssdo::FrameRun run_pipeline(const RunOptions& o, ssdo::FrameJob job)
{
    job.layers_from = o.layers_from;
    job.views = o.views;
    ssdo::FrameRun run;
    ssdo::Status st;
    std::string context;
    {
        py::gil_scoped_release nogil;
        ssdo::Pipeline pipeline;
        if (st = ssdo::Pipeline::create(pipeline, o); st)
            st = ssdo::run_frame(run, pipeline, job, o.threads);
    }
    check(st);
    return run;
}

py::dict run_dict(const ssdo::FrameRun& run, const RunOptions& o)
{
    py::dict d = counters_dict(run.counters);
    d["preset"] = run.report.preset;
    d["camera"] = run.camera.source;
    d["settings"] = o.settings.to_string();
    py::list md;
    for (const auto& kv : run.metadata)
        md.append(py::make_tuple(kv.first, kv.second));
    d["metadata"] = md;
    return d;
}

py::dict process_file(const std::string& in_path, const std::string& out_path, const py::kwargs& kw)
{
    static const std::vector<std::string> reserved = {"half", "compression", "pass_through", "in_place",
                                                      "single_part"};
    RunOptions o = run_options(kw, reserved);
    o.write = write_options(kw);
    ssdo::FrameJob job;
    job.input = in_path;
    job.output = out_path;
    return run_dict(run_pipeline(o, job), o);
}

// The AOVs of an in-memory image (compute_imagebuf: an OpenImageIO.ImageBuf taken apart by
// ssdo/__init__.py) through the pipeline; nothing is written. `pixels` is HxWxC float32 over
// the data window; `window` is (x, y, width, height, full_x, full_y, full_width,
// full_height); `attributes` is [(name, kind, value)] with kind "string", "int", "float",
// "double" (value a number or a sequence of numbers) or anything else (ignored values).
py::dict process_image(const std::string& name, const py::object& pixels, const std::vector<std::string>& channels,
                       const std::vector<int>& window, const py::list& attributes, const py::kwargs& kw)
{
    RunOptions o = run_options(kw, {"half", "pass_through"});
    if (window.size() != 8)
        throw py::value_error("window needs (x, y, width, height, full_x, full_y, full_width, full_height)");
    ssdo::AovImage img;
    img.name = name;
    ssdo::AovPart part;
    part.x = window[0], part.y = window[1], part.width = window[2], part.height = window[3];
    part.full_x = window[4], part.full_y = window[5], part.full_width = window[6], part.full_height = window[7];
    part.channels = channels;
    for (const auto& item : attributes) {
        auto t = item.cast<py::tuple>();
        ssdo::AovAttribute a;
        a.name = t[0].cast<std::string>();
        const std::string kind = t[1].cast<std::string>();
        if (kind == "string" && py::isinstance<py::str>(t[2])) {
            a.kind = ssdo::AovAttribute::Kind::String;
            a.text = t[2].cast<std::string>();
        } else if (kind == "int" || kind == "float" || kind == "double") {
            a.kind = kind == "int"     ? ssdo::AovAttribute::Kind::Int
                     : kind == "float" ? ssdo::AovAttribute::Kind::Float
                                       : ssdo::AovAttribute::Kind::Double;
            if (py::isinstance<py::sequence>(t[2]) && !py::isinstance<py::str>(t[2]))
                a.numbers = t[2].cast<std::vector<double>>();
            else
                a.numbers = {t[2].cast<double>()};
        }
        part.attributes.push_back(std::move(a));
    }
    // The part's name, as a file's: its subimage name, else its "name" attribute.
    for (const char* key : {"name", "oiio:subimagename"})
        for (const auto& a : part.attributes)
            if (a.name == key && a.kind == ssdo::AovAttribute::Kind::String)
                part.name = a.text;
    py::ssize_t H = window[3], W = window[2];
    const int nc = int(channels.size());
    FloatArray px = image_array(pixels, "pixels", nc, H, W);
    part.planes.assign(size_t(nc), std::vector<float>(size_t(H) * size_t(W)));
    const float* src = px.data();
    for (size_t i = 0; i < size_t(H) * size_t(W); ++i)
        for (size_t c = 0; c < size_t(nc); ++c)
            part.planes[c][i] = src[i * size_t(nc) + c];
    img.parts.push_back(std::move(part));
    ssdo::FrameJob job;
    job.input = name;
    job.image = &img;
    ssdo::FrameRun run = run_pipeline(o, job);
    py::dict d = run_dict(run, o);
    d["layers"] = result_dict(run.result);
    return d;
}

std::string inspect(const std::string& path, const py::kwargs& kw)
{
    RunOptions o = run_options(kw);
    ssdo::Frame frame;
    ssdo::AovReport report;
    ssdo::Status st;
    {
        py::gil_scoped_release nogil;
        st = ssdo::read_frame(frame, path, o.read, &report);
    }
    check(st, path);
    return report.to_string();
}

py::dict compute(const py::object& position, const py::object& normal, const py::object& albedo,
                 const py::object& direct, const py::object& camera, const std::string& space,
                 const py::object& valid, const py::object& origin, const py::kwargs& kw)
{
    if (position.is_none())
        raise_error("position: a camera- or world-space position array (HxWx3) is required");
    if (normal.is_none())
        raise_error("normal: a normal array (HxWx3) is required");
    if (space != "camera" && space != "world")
        throw py::value_error("space takes 'camera' or 'world', got '" + space + "'");
    // env may be a lat-long image here; the rest is the common table.
    py::object env_obj = kw.contains("env") ? py::object(kw["env"]) : py::object(py::none());
    const bool env_pixels = !env_obj.is_none() && !py::isinstance<py::str>(env_obj);
    RunOptions o = run_options(kw, env_pixels ? std::vector<std::string>{"env"} : std::vector<std::string>{});

    py::ssize_t H = -1, W = -1;
    FloatArray P = image_array(position, "position", 3, H, W);
    FloatArray N = image_array(normal, "normal", 3, H, W);
    ssdo::Frame f;
    f.width = int(W), f.height = int(H);
    f.position = to_vector(P);
    f.normal = to_vector(N);
    if (!albedo.is_none())
        f.albedo = to_vector(image_array(albedo, "albedo", 3, H, W));
    if (!direct.is_none())
        f.direct = to_vector(image_array(direct, "direct", 3, H, W));
    f.valid.assign(f.pixels(), 1);
    if (!valid.is_none()) {
        FloatArray v = image_array(valid, "valid", 1, H, W);
        for (size_t i = 0; i < f.pixels(); ++i)
            f.valid[i] = v.data()[i] != 0.0f && !std::isnan(v.data()[i]) ? 1 : 0;
    }
    if (!origin.is_none()) {
        auto xy = origin.cast<std::vector<int>>();
        if (xy.size() != 2)
            throw py::value_error("origin needs (x, y), the data window's origin in the display window");
        f.origin_x = xy[0], f.origin_y = xy[1];
    }

    // The camera: an ssdo.Camera, or a horizontal field of view in degrees (pinhole,
    // centred, world = camera space).
    if (camera.is_none())
        raise_error("camera: compute() needs the camera that took the image: camera=ssdo.Camera(...) or "
                    "camera=<horizontal field of view in degrees>");
    if (py::isinstance<ssdo::Camera>(camera)) {
        f.camera = camera.cast<ssdo::Camera>();
        if (f.camera.width == 0 && f.camera.height == 0)
            f.camera.width = f.width, f.camera.height = f.height;
    } else if (py::isinstance<py::int_>(camera) || py::isinstance<py::float_>(camera)) {
        f.camera = ssdo::Camera::perspective_fov(int(W), int(H), camera.cast<double>(), ssdo::mat4_identity());
        f.camera.source = "python: hfov " + py::str(camera).cast<std::string>() + " degrees";
    } else {
        throw py::type_error("camera= needs an ssdo.Camera or a horizontal field of view in degrees, got " +
                             py_repr(camera));
    }
    check(f.camera.validate(), "camera");

    ssdo::Environment env;
    if (env_pixels) {
        int eh = -1, ew = -1;
        py::ssize_t EH = -1, EW = -1;
        FloatArray e = image_array(env_obj, "env", 3, EH, EW);
        eh = int(EH), ew = int(EW);
        check(ssdo::Environment::from_pixels(ew, eh, to_vector(e), o.env_up, o.env_rotate, env),
              "env");
    }

    ssdo::Result result;
    ssdo::Status st;
    std::string context;
    {
        py::gil_scoped_release nogil;
        [&] {
            if (!env_pixels)
                if (st = o.make_environment(env); !st) {
                    context = o.env;
                    return;
                }
            if (space == "world") {
                const size_t n = f.pixels();
                for (size_t i = 0; i < n; ++i) {
                    float* p = &f.position[3 * i];
                    float* nn = &f.normal[3 * i];
                    const double pw[3] = {p[0], p[1], p[2]}, nw[3] = {nn[0], nn[1], nn[2]};
                    f.camera.world_to_camera_point(pw, p);
                    if (nw[0] != 0 || nw[1] != 0 || nw[2] != 0)  // zero normals mark background: keep them
                        f.camera.world_to_camera_dir(nw, nn);
                }
            }
            f.classify_background();
            if (st = f.validate(); !st)
                return;
            st = ssdo::compute(result, f, env, o.settings, o.threads);
        }();
    }
    check(st, context);
    return result_dict(result);
}

// The Settings class: the fields of ssdo::Settings, defaults from ssdo::Settings{}.
void def_settings(py::module_& m)
{
    py::class_<ssdo::Settings> s(m, "Settings",
                                 "All tunables of one SSDO run (the fields of ssdo::Settings, with its defaults). "
                                 "Settings(**kw) takes the same keywords as process_file().");
    s.def(py::init([](const py::kwargs& kw) {
              static const std::vector<std::string> env_keys = {
                  "env", "env_color", "env_up", "env_rotate", "preset", "aov", "fallback_hfov", "threads",
                  "colorconfig", "working_space", "aov_colorspace", "output_colorspace", "env_colorspace",
                  "peel", "mesh", "peel_thickness", "view", "layers_from", "fov"};
              for (auto item : kw)
                  for (const auto& k : env_keys)
                      if (item.first.cast<std::string>() == k)
                          throw py::type_error("'" + k + "' is not a field of Settings (pass it to the call)");
              return run_options(kw).settings;
          }))
        .def_readwrite("radius", &ssdo::Settings::radius, "sampling radius r_max, world units (0, 1e30]")
        .def_readwrite("samples", &ssdo::Settings::samples, "directions per interleave block [1, 4096]")
        .def_readwrite("interleave", &ssdo::Settings::interleave, "interleaving block size M [1, 8]")
        .def_readwrite("line_steps", &ssdo::Settings::line_steps, "depth tests per direction [1, 64] (CLI --line)")
        .def_readwrite("blur", &ssdo::Settings::blur, "geometry-aware blur after interleaving")
        .def_readwrite("blur_radius", &ssdo::Settings::blur_radius, "blur half-width in pixels, 0 = from interleave")
        .def_readwrite("blur_depth_tolerance", &ssdo::Settings::blur_depth_tolerance,
                       "relative depth tolerance of the blur (0, 1]")
        .def_readwrite("bias", &ssdo::Settings::bias, "occlusion bias, fraction of the radius [0, 1]")
        .def_readwrite("range_check", &ssdo::Settings::range_check,
                       "occluders farther than range_check*radius in front do not occlude [0.1, 1e6]")
        .def_readwrite("thickness", &ssdo::Settings::thickness,
                       "how thick depth-buffer surfaces are, world units; 0 = auto (as wide as they look)")
        .def_property(
            "sender_mode",
            [](const ssdo::Settings& x) {
                using SA = ssdo::Settings::SenderArea;
                return std::string(x.sender_mode == SA::Auto ? "auto" : x.sender_mode == SA::Paper ? "paper" : "fixed");
            },
            [](ssdo::Settings& x, const std::string& v) {
                RunOptions o;
                o.settings = x;
                if (auto e = ssdo_plugin::apply_setting(o, "sender_mode", v); !e.empty())
                    throw py::value_error(e);
                x = o.settings;
            },
            "bounce sender area rule: 'auto', 'paper' or 'fixed' (uses sender_area)")
        .def_readwrite("sender_area", &ssdo::Settings::sender_area, "sender area, world units^2, for 'fixed'")
        .def_property(
            "estimator", [](const ssdo::Settings& x) { return std::string(ssdo_plugin::estimator_name(x.estimator)); },
            [](ssdo::Settings& x, const std::string& v) {
                RunOptions o;
                o.settings = x;
                if (auto e = ssdo_plugin::apply_setting(o, "estimator", v); !e.empty())
                    throw py::value_error(e);
                x = o.settings;
            },
            "AO / visibility estimator: 'ssdo' (Ritschel et al. 2009, every effect), 'gtao' (Jimenez et al. "
            "2016) or 'bitmask' (Therrien et al. 2023); the last two give SSAO (and direct = AO x L) only")
        .def_property(
            "effects", [](const ssdo::Settings& x) { return ssdo::format_effects(x.effects); },
            [](ssdo::Settings& x, const py::object& v) {
                if (py::isinstance<py::str>(v)) {
                    unsigned e = 0;
                    check(ssdo::parse_effects(v.cast<std::string>(), e), "effects");
                    x.effects = e;
                } else {
                    x.effects = v.cast<unsigned>();
                }
            },
            "effects to compute: 'ao,direct,indirect' (set a string or an EFFECT_* bit set)")
        .def_readwrite("multibounce", &ssdo::Settings::multibounce, "Jimenez et al. 2016 multibounce fit on SSAO")
        .def_readwrite("bent_normals", &ssdo::Settings::bent_normals, "also compute SSDO_bent (CLI --bent)")
        .def_readwrite("beauty_include_direct", &ssdo::Settings::beauty_include_direct,
                       "add the renderer's direct light to SSDO_beauty (CLI --beauty-direct)")
        .def_readwrite("seed", &ssdo::Settings::seed, "seed of the sampling pattern (frame-independent)")
        .def("samples_per_pixel", &ssdo::Settings::samples_per_pixel)
        .def("validate", [](const ssdo::Settings& x) { check(x.validate()); },
             "Raises ssdo.Error naming the first field outside its range.")
        .def("to_string", &ssdo::Settings::to_string)
        .def("copy", [](const ssdo::Settings& x) { return x; })
        .def("__copy__", [](const ssdo::Settings& x) { return x; })
        .def("__deepcopy__", [](const ssdo::Settings& x, py::dict) { return x; })
        .def("__eq__",
             [](const ssdo::Settings& a, const ssdo::Settings& b) {
                 return a.to_string() == b.to_string() && a.estimator == b.estimator && a.sender_area == b.sender_area;
             })
        .def("__repr__", [](const ssdo::Settings& x) {
            return "ssdo.Settings(estimator=" + std::string(ssdo_plugin::estimator_name(x.estimator)) + " " +
                   x.to_string() + ")";
        });

}

void def_camera(py::module_& m)
{
    py::class_<ssdo::Camera> c(m, "Camera",
                               "A pinhole or orthographic camera (ssdo::Camera): camera space +x right, +y up, "
                               "looking down -z; pixel space is the display window, y down.");
    c.def(py::init([](int width, int height, double fx, double fy, double cx, double cy, const py::object& w2c,
                      const std::string& projection) {
              ssdo::Camera cam;
              cam.width = width, cam.height = height;
              cam.fx = fx, cam.fy = fy < 0 ? fx : fy;
              cam.cx = cx < 0 ? width * 0.5 : cx;
              cam.cy = cy < 0 ? height * 0.5 : cy;
              cam.world_to_camera = mat_from_python(w2c);
              if (projection != "perspective" && projection != "orthographic")
                  throw py::value_error("projection takes 'perspective' or 'orthographic', got '" + projection + "'");
              cam.projection = projection == "orthographic" ? ssdo::Camera::Projection::Orthographic
                                                            : ssdo::Camera::Projection::Perspective;
              cam.source = "python";
              return cam;
          }),
          py::arg("width") = 0, py::arg("height") = 0, py::arg("fx") = 0.0, py::arg("fy") = -1.0,
          py::arg("cx") = -1.0, py::arg("cy") = -1.0, py::arg("world_to_camera") = py::none(),
          py::arg("projection") = "perspective",
          "fx, fy: focal lengths in pixels (orthographic: pixels per world unit; fy defaults to fx); cx, cy: "
          "principal point (default: the display window's centre); world_to_camera: 4x4, row-major, column "
          "vectors (default identity: inputs already in camera space).")
        .def_static(
            "perspective_fov",
            [](int width, int height, double hfov, const py::object& w2c) {
                return ssdo::Camera::perspective_fov(width, height, hfov, mat_from_python(w2c));
            },
            py::arg("width"), py::arg("height"), py::arg("hfov_degrees"), py::arg("world_to_camera") = py::none())
        .def_readwrite("width", &ssdo::Camera::width)
        .def_readwrite("height", &ssdo::Camera::height)
        .def_readwrite("fx", &ssdo::Camera::fx)
        .def_readwrite("fy", &ssdo::Camera::fy)
        .def_readwrite("cx", &ssdo::Camera::cx)
        .def_readwrite("cy", &ssdo::Camera::cy)
        .def_readwrite("source", &ssdo::Camera::source)
        .def_property(
            "projection", [](const ssdo::Camera& x) { return projection_name(x.projection); },
            [](ssdo::Camera& x, const std::string& p) {
                if (p != "perspective" && p != "orthographic")
                    throw py::value_error("projection takes 'perspective' or 'orthographic', got '" + p + "'");
                x.projection = p == "orthographic" ? ssdo::Camera::Projection::Orthographic
                                                   : ssdo::Camera::Projection::Perspective;
            })
        .def_property(
            "world_to_camera", [](const ssdo::Camera& x) { return mat_to_numpy(x.world_to_camera); },
            [](ssdo::Camera& x, const py::object& mat) { x.world_to_camera = mat_from_python(mat); })
        .def("validate", [](const ssdo::Camera& x) { check(x.validate(), "camera"); })
        .def("project",
             [](const ssdo::Camera& x, const std::vector<float>& p) -> py::object {
                 if (p.size() != 3)
                     throw py::value_error("project() needs a camera-space point (x, y, z)");
                 float px = 0, py_ = 0;
                 if (!x.project(p.data(), px, py_))
                     return py::none();
                 return py::make_tuple(px, py_);
             },
             "Camera-space point -> (px, py) in display-window pixels, or None behind the camera.")
        .def("__repr__", [](const ssdo::Camera& x) {
            std::ostringstream os;
            os << "ssdo.Camera(" << projection_name(x.projection) << ", " << x.width << "x" << x.height
               << ", fx=" << x.fx << ", fy=" << x.fy << ", cx=" << x.cx << ", cy=" << x.cy << ", source='" << x.source
               << "')";
            return os.str();
        });

}

// The library's option table (options.h), and one setting applied to fresh options
// ("" or the error): what the tests hold the keywords to.
py::list options_list()
{
    py::list out;
    for (const ssdo::OptionInfo& o : ssdo::option_table()) {
        py::dict d;
        d["key"] = o.key, d["cli"] = o.cli, d["arg"] = o.arg, d["default"] = o.value, d["range"] = o.range;
        d["unit"] = o.unit, d["help"] = o.help, d["hosts"] = o.hosts, d["example"] = o.example;
        out.append(d);
    }
    return out;
}

std::string check_setting(const std::string& key, const py::object& value)
{
    RunOptions o;
    ssdo_plugin::Value v;
    if (!ssdo_plugin::is_setting_key(key))
        return ssdo_plugin::apply_setting(o, key, false);
    if (!to_value(key, value, v))
        return "";
    return ssdo_plugin::apply_setting(o, key, v);
}

void def_functions(py::module_& m)
{
    m.def("options", &options_list,
          "options() -> list of dicts: the library's table of a run's options (key, cli, arg, default, range, "
          "unit, help, hosts, example); the rows with hosts=True are this module's keywords.");
    m.def("check_setting", &check_setting, py::arg("key"), py::arg("value"),
          "check_setting(key, value) -> str: '' when the keyword takes the value, else the error.");
    m.def("process_file", &process_file, py::arg("in_path"), py::arg("out_path"),
          "process_file(in_path, out_path, **settings) -> dict\n\n"
          "What `ssdo IN.exr -o OUT.exr` does: read the AOVs, estimate, write OUT.exr atomically (part 'ssdo' "
          "with the SSDO layers, then the input's parts copied unchanged; single_part=True: one part with the "
          "input's first part and the layers). Keywords: the settings (radius, samples, interleave, line, ..., "
          "env, env_color, env_up, env_rotate, preset, aov, threads, settings=ssdo.Settings), colour management "
          "(colorconfig, working_space, aov_colorspace, output_colorspace, env_colorspace), visibility (peel, "
          "mesh, peel_thickness, view, layers_from), spelled as the CLI's options, and the writer's half, "
          "compression, pass_through, in_place, single_part. Returns the counters, the preset, the camera "
          "source and the metadata written.");
    m.def("process_image", &process_image, py::arg("name"), py::arg("pixels"), py::arg("channels"),
          py::arg("window"), py::arg("attributes"),
          "process_image(name, pixels, channels, window, attributes, **settings) -> dict\n\n"
          "The pipeline of process_file on AOVs held in memory (what compute_imagebuf() calls): pixels HxWxC "
          "float32 over the data window, channels their names, window (x, y, width, height, full_x, full_y, "
          "full_width, full_height), attributes [(name, kind, value)]. Opens no file for the AOVs and writes "
          "none. Returns process_file's dict plus 'layers' (the computed layers as numpy arrays).");
    m.def("inspect", &inspect, py::arg("path"),
          "inspect(path, preset='auto', aov=None) -> str: how the AOVs of `path` are mapped (`ssdo inspect`).");
    m.def("compute", &compute, py::arg("position"), py::arg("normal"), py::arg("albedo") = py::none(),
          py::arg("direct") = py::none(), py::arg("camera") = py::none(), py::arg("space") = "camera",
          py::arg("valid") = py::none(), py::arg("origin") = py::none(),
          "compute(position, normal, albedo=None, direct=None, camera=None, space='camera', valid=None, "
          "origin=None, env_color=(1,1,1), env=None, **settings) -> dict of numpy arrays\n\n"
          "position, normal, albedo, direct: HxWx3 float arrays, row 0 at the top. space='camera' (ssdo camera "
          "space: -z forward) or 'world' (transformed by camera.world_to_camera). camera: an ssdo.Camera or a "
          "horizontal field of view in degrees. valid: optional HxW mask (0 = background). env: a lat-long map "
          "path or an HxWx3 array. Returns {'SSAO': HxW, 'SSDO_direct': HxWx3, 'SSDO_indirect': ..., "
          "'SSDO_beauty': ..., 'SSDO_bent': ...} holding the layers that were computed.");
}

}  // namespace

PYBIND11_MODULE(_ssdo, m)
{
    m.doc() = "Screen-Space Directional Occlusion (Ritschel et al. 2009) for renderer AOVs: the compiled core "
              "of the ssdo package.";
    error_type() = py::reinterpret_borrow<py::object>(
        PyErr_NewExceptionWithDoc("ssdo.Error", "A failed ssdo call; the message names the file, role or setting.",
                                  PyExc_RuntimeError, nullptr));
    m.attr("Error") = error_type();
    m.attr("__version__") = ssdo::version();
    m.def("version", [] { return std::string(ssdo::version()); }, "The library's version string.");

    m.attr("EFFECT_AO") = unsigned(ssdo::kEffectAO);
    m.attr("EFFECT_DIRECT") = unsigned(ssdo::kEffectDirect);
    m.attr("EFFECT_INDIRECT") = unsigned(ssdo::kEffectIndirect);
    m.attr("EFFECT_ALL") = unsigned(ssdo::kEffectAll);

    def_settings(m);
    def_camera(m);
    def_functions(m);
}
