// SPDX-License-Identifier: Apache-2.0
#include "actions.h"
#include "sequence.h"

#include <OpenImageIO/imageio.h>
#include <ssdo/ssdo.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <algorithm>
#include <atomic>
#include <mutex>
#include <thread>
#include <vector>

#include <unistd.h>

namespace ssdo_cli {

namespace {

int fail(const std::string& file, const ssdo::Status& st)
{
    // Library messages usually start with the file already; do not say it twice.
    const std::string& m = st.message();
    if (!file.empty() && m.rfind(file, 0) != 0)
        std::fprintf(stderr, "ssdo: error: %s: %s\n", file.c_str(), m.c_str());
    else
        std::fprintf(stderr, "ssdo: error: %s\n", m.c_str());
    return 1;
}

double seconds_since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The colour pipeline of a run: one config, processors shared by every frame and thread,
// and the resolved names of the spaces the options name.
struct ColorSetup {
    ssdo::ColorPipeline pipeline;
    std::string aov, working, output, env;
};

// Resolves the config and every colourspace named on the command line up front, so a
// misspelt name fails before any frame is read, with the list of valid names.
ssdo::Status make_color(const Options& opt, ColorSetup& c)
{
    if (auto st = ssdo::ColorPipeline::create(c.pipeline, opt.color_config); !st)
        return st;
    if (auto st = c.pipeline.resolve(opt.working_space, c.working); !st)
        return st.with_context("--working-space");
    if (auto st = c.pipeline.resolve(opt.aov_colorspace, c.aov); !st)
        return st.with_context("--aov-colorspace");
    if (auto st = c.pipeline.resolve(opt.output_colorspace.empty() ? opt.working_space : opt.output_colorspace,
                                     c.output);
        !st)
        return st.with_context("--output-colorspace");
    if (!opt.env_colorspace.empty())
        if (auto st = c.pipeline.resolve(opt.env_colorspace, c.env); !st)
            return st.with_context("--env-colorspace");
    return ssdo::Status::OK();
}

ssdo::Status make_environment(const Options& opt, const ColorSetup& color, ssdo::Environment& env)
{
    if (opt.env_file.empty()) {
        // --env-color is radiance in the working space already.
        env = ssdo::Environment::constant(opt.env_color[0], opt.env_color[1], opt.env_color[2]);
        return ssdo::Status::OK();
    }
    return ssdo::Environment::load(env, opt.env_file,
                                   opt.env_up == "z" ? ssdo::Environment::Up::Z : ssdo::Environment::Up::Y,
                                   opt.env_rotate, &color.pipeline, color.env, color.working);
}

std::string preview_layer(const Options& opt, const ssdo::Result& r)
{
    if (opt.preview_layer != "auto")
        return opt.preview_layer;
    if (!r.beauty.empty())
        return "SSDO_beauty";
    if (!r.direct.empty())
        return "SSDO_direct";
    return "SSAO";
}

// The --explain text of one frame: inputs found, what is not read, channels read, how
// visibility is decided, and the plan (effects run and skipped, with reasons; cost).
std::string explain_text(const std::string& in, const ssdo::AovReport& report, const ssdo::Plan& plan,
                         const std::string& visibility)
{
    std::string t = "ssdo: plan for " + in + "\n  inputs found (preset " + report.preset + "):\n";
    auto role_line = [](const ssdo::AovReport::Role& r) {
        std::string l = "    " + r.role + ": part " + r.part + ":";
        for (size_t k = 0; k < r.channels.size(); ++k)
            l += (k ? ", " : " ") + r.channels[k];
        return l + " (" + r.space + ")";
    };
    for (const auto& r : report.roles)
        t += role_line(r) + "\n";
    for (const auto& r : report.not_read)
        t += role_line(r) + " - " + r.note + "\n";
    t += "  channels read:\n";
    for (const auto& c : report.channels_read)
        t += "    " + c + "\n";
    t += "  camera: " + report.camera_source + "\n  visibility: " + visibility + "\n";
    const std::string p = plan.to_string();  // "plan:\n  run  ao: ...", indented once more
    size_t start = 0;
    while (start < p.size()) {
        const size_t end = p.find('\n', start);
        t += "  " + p.substr(start, end == std::string::npos ? std::string::npos : end - start + 1);
        start = end == std::string::npos ? p.size() : end + 1;
    }
    return t;
}

}  // namespace

namespace {

// One frame of a job: where it reads and writes.
struct FrameJob {
    int frame = 0;
    bool sequence = false;
    std::string in, out, preview;
};

struct FrameOutcome {
    enum Kind { Done, Failed, Skipped } kind = Done;
    std::string message;
    double seconds = 0;
    long long pixels = 0;
};

// Progress for -v: a bar redrawn in place on a terminal, plain lines elsewhere
// (farm logs). Always on stderr so stdout stays clean for scripts.
class Progress {
public:
    Progress(int total, bool enabled) : total_(total), enabled_(enabled), tty_(isatty(2) != 0) {}
    void frame_done(const FrameJob& job, const FrameOutcome& o, double elapsed)
    {
        std::lock_guard<std::mutex> lock(mutex_);
        ++done_;
        pixels_ += o.pixels;
        if (!enabled_)
            return;
        double eta = done_ > 0 ? elapsed / done_ * (total_ - done_) : 0;
        const char* what = o.kind == FrameOutcome::Done ? "done" : o.kind == FrameOutcome::Failed ? "FAILED" : "skipped";
        if (tty_) {
            int width = 30, filled = total_ > 0 ? width * done_ / total_ : width;
            std::fprintf(stderr, "\r[%s%s] frame %d/%d  %.1f Mpix  ETA %.0fs ", std::string(size_t(filled), '#').c_str(),
                         std::string(size_t(width - filled), '.').c_str(), done_, total_, double(pixels_) * 1e-6, eta);
            if (done_ == total_)
                std::fputc('\n', stderr);
        } else {
            std::fprintf(stderr, "ssdo: frame %d/%d (%s) %s %.2fs, ETA %.0fs\n", done_, total_, job.in.c_str(), what,
                         o.seconds, eta);
        }
        std::fflush(stderr);
    }

private:
    int total_, done_ = 0;
    long long pixels_ = 0;
    bool enabled_, tty_;
    std::mutex mutex_;
};

FrameOutcome process_frame(const Options& opt, const ssdo::Environment& env, const ColorSetup& color,
                           const ssdo::Mesh* mesh, const FrameJob& job, int nthreads)
{
    namespace fs = std::filesystem;
    FrameOutcome o;
    auto t0 = std::chrono::steady_clock::now();
    std::error_code ec;
    if (fs::exists(job.out, ec)) {
        if (opt.skip_existing) {
            o.kind = FrameOutcome::Skipped;
            o.message = "output exists (--skip-existing)";
            return o;
        }
        if (opt.no_clobber) {
            o.kind = FrameOutcome::Failed;
            o.message = job.out + ": exists and --no-clobber was given";
            return o;
        }
    }
    auto failed = [&](const std::string& file, const ssdo::Status& st) {
        o.kind = FrameOutcome::Failed;
        const std::string& m = st.message();
        o.message = (m.rfind(file, 0) == 0) ? m : file + ": " + m;
        return o;
    };
    ssdo::Frame frame;
    ssdo::AovReport report;
    // The plan's header-level half: albedo and direct light are read only when a
    // requested effect can use them (plan_read_roles, plan.h).
    ssdo::ReadOptions read_options = opt.read;
    read_options.roles_wanted = ssdo::plan_read_roles(opt.settings);
    if (auto st = ssdo::read_frame(frame, job.in, read_options, &report, nthreads); !st)
        return failed(job.in, st);
    if (opt.verbosity >= 2)
        std::printf("%s", report.to_string().c_str());
    // Colour AOVs into the working space; P, N, Z and alpha are data and stay as read.
    if (color.aov != color.working)
        if (auto st = ssdo::convert_frame_colors(frame, color.pipeline, color.aov, color.working, nthreads); !st)
            return failed(job.in, st);
    // The plan (plan.h): the effects this frame calls for; only those are computed.
    ssdo::Plan plan;
    ssdo::Settings settings = opt.settings;
    if (auto st = ssdo::make_plan(plan, frame, env, opt.settings); !st && !opt.reference)
        return failed(job.in, st);
    else if (st)
        settings.effects = plan.effects;
    ssdo::Result result;
    ssdo::Counters counters;
    // Visibility: the depth buffer, or Embree against surfaces rebuilt from the depth
    // layers (--peel layers: the frame's own, the further layers its file carries, and
    // the first layers of --view renders from other cameras) or the user's mesh (--peel
    // mesh). auto = mesh when given, else layers when the file has further layers or a
    // --view is given, else off.
    std::vector<ssdo::DepthLayer> file_layers;
    std::vector<ssdo::Frame> views;
    if (!opt.reference && (opt.peel == "layers" || (opt.peel == "auto" && !mesh))) {
        std::string layers_report;
        if (auto st = ssdo::read_depth_layers(file_layers, frame, job.in, opt.read, &layers_report); !st)
            return failed(job.in, st);
        if (opt.verbosity >= 2)
            std::printf("%s", layers_report.c_str());
        // A --layers-from / --view path with a frame pattern follows the frame.
        auto frame_path = [&](const std::string& p) {
            return job.sequence && has_frame_pattern(p) ? expand_frame(p, job.frame, opt.frame_padding) : p;
        };
        // --layers-from: the same frame's other files (a deep output, peeled passes); their
        // layers count as the file's own.
        for (const std::string& lf : opt.layer_files) {
            const std::string path = frame_path(lf);
            std::vector<ssdo::DepthLayer> more;
            std::string more_report;
            if (auto st = ssdo::read_depth_layers(more, frame, path, opt.read, &more_report); !st)
                return failed(path, st.with_context("--layers-from"));
            if (opt.verbosity >= 2)
                std::printf("%s", more_report.c_str());
            for (ssdo::DepthLayer& l : more)
                file_layers.push_back(std::move(l));
        }
        // A view brings its own camera: a --camera-matrix given for the frame is not its.
        ssdo::ReadOptions view_read = opt.read;
        view_read.use_camera_pose = false;
        for (const std::string& v : opt.views) {
            const std::string path = frame_path(v);
            views.emplace_back();
            if (auto st = ssdo::read_frame(views.back(), path, view_read, nullptr, nthreads); !st)
                return failed(path, st.with_context("--view"));
        }
    }
    std::string peel = opt.peel, why;
    if (peel == "auto") {
        peel = mesh ? "mesh" : (!file_layers.empty() || !views.empty()) ? "layers" : "off";
        if (mesh)
            why = "auto: --mesh given; ";
        else if (peel == "layers")
            why = std::string("auto: ") +
                  (file_layers.empty()         ? ""
                   : opt.layer_files.empty() ? "the file has further depth layers"
                                             : "the file or --layers-from has further depth layers") +
                  (file_layers.empty() || views.empty() ? "" : " and ") + (views.empty() ? "" : "--view given") + "; ";
    }
    std::string visibility = peel == "off" && opt.peel == "auto"
                                 ? "depth buffer (auto: no --mesh, no further depth layer in the file" +
                                       std::string(opt.layer_files.empty() ? "" : " or --layers-from") + ", no --view)"
                                 : "depth buffer";
    // The plan's ao step names the visibility test: make_plan assumes the depth buffer;
    // say what this run uses instead (the same text goes into ssdo/plan).
    for (ssdo::PlanStep& step : plan.steps)
        if (step.effect == "ao" && step.run && (opt.reference || peel != "off"))
            step.how = opt.reference ? "reference: " + std::to_string(opt.reference_samples) +
                                           " rays per pixel against " + opt.mesh
                                     : "ray-cast visibility (peel " + peel + "), " +
                                           std::to_string(settings.samples_per_pixel()) + " directions per pixel";
    if (opt.explain) {
        const std::string vis =
            opt.reference ? "reference: " + std::to_string(opt.reference_samples) + " rays per pixel against " + opt.mesh
            : peel == "off" ? visibility
            : peel == "mesh" ? "peel mesh (" + why + opt.mesh + ")"
                             : "peel layers (" + why + "first layer + " + std::to_string(file_layers.size()) +
                                   " file layers + " + std::to_string(views.size()) + " views)";
        std::fputs(explain_text(job.in, report, plan, vis).c_str(), stdout);
        std::fflush(stdout);
        if (job.out.empty()) {  // --explain alone: nothing is computed or written
            o.seconds = seconds_since(t0);
            return o;
        }
    }
    if (opt.reference) {
        // Ground truth by brute force against the mesh. Its bounce needs the scene's light
        // sources, which a mesh file does not carry: the reference gives AO and direct.
        ssdo::Scene scene;
        scene.name = opt.mesh;
        scene.mesh = *mesh;
        scene.camera = frame.camera;
        ssdo::Settings s = opt.settings;
        s.effects &= ~unsigned(ssdo::kEffectIndirect);
        if (!s.effects)
            s.effects = ssdo::kEffectAO;
        ssdo::ReferenceOptions ro;
        ro.samples = opt.reference_samples;
        ro.seed = opt.settings.seed;
        if (auto st = ssdo::reference_compute(result, frame, scene, env, s, ro, nthreads); !st)
            return failed(job.in, st);
        visibility = "reference: " + std::to_string(ro.samples) + " rays per pixel against " + opt.mesh;
    } else {
        // The plan carried out (run_plan: only the planned effects, then the requested
        // layers known to be zero as zeros); nothing to build when nothing is estimated.
        ssdo::Occluders occ;
        const bool peeling = peel != "off" && settings.effects != 0;
        if (peeling) {
            ssdo::PeelInputs in;
            in.thickness = opt.peel_thickness;
            std::string sources = "first layer";
            if (peel == "mesh") {
                in.first_layer = false;
                in.mesh = mesh;
                sources =
                    "mesh " + opt.mesh + (opt.views.empty() ? "" : "; --view not used: the mesh is the whole scene");
            } else {
                in.layers = std::move(file_layers);
                for (const ssdo::Frame& v : views)
                    in.views.push_back(&v);
                if (!in.layers.empty())
                    sources +=
                        " + " + std::to_string(in.layers.size()) + " file layer" + (in.layers.size() > 1 ? "s" : "");
                if (!views.empty())
                    sources += " + " + std::to_string(views.size()) + " view" + (views.size() > 1 ? "s" : "");
            }
            if (auto st = ssdo::build_occluders(occ, frame, in, nthreads); !st)
                return failed(job.in, st);
            visibility =
                "peel " + peel + " (" + why + sources + ", " + std::to_string(occ.triangles()) + " triangles)";
        }
        if (auto st = ssdo::run_plan(result, plan, frame, env, opt.settings, peeling ? &occ : nullptr, nthreads,
                                     &counters);
            !st)
            return failed(job.in, st);
    }
    if (opt.verbosity >= 2)
        std::printf("%s: visibility: %s\n", job.in.c_str(), visibility.c_str());
    ssdo::WriteOptions wo = opt.write;
    wo.metadata.push_back({"ssdo/visibility", visibility});
    wo.metadata.push_back({"ssdo/settings", opt.settings.to_string()});
    wo.metadata.push_back({"ssdo/camera", frame.camera.source});
    wo.metadata.push_back({"ssdo/preset", report.preset});
    wo.metadata.push_back({"ssdo/environment", opt.env_file.empty() ? "constant" : opt.env_file});
    wo.metadata.push_back({"ssdo/colorconfig", color.pipeline.config_path()});
    wo.metadata.push_back({"ssdo/colorspaces", "aov=" + color.aov + " working=" + color.working +
                                                   " output=" + color.output});
    const std::string actual = opt.reference ? std::string("actual cost: not counted (reference)")
                                             : ssdo::format_counters(counters);
    wo.metadata.push_back({"ssdo/plan", plan.summary() + "; " + actual});
    // The preview is made from the working-space result, through the display.
    if (!job.preview.empty())
        if (auto st = ssdo::write_preview(job.preview, result, preview_layer(opt, result), opt.preview_exposure,
                                          &color.pipeline, color.working);
            !st)
            return failed(job.preview, st);
    if (color.output != color.working)
        if (auto st = ssdo::convert_result_colors(result, color.pipeline, color.working, color.output, nthreads); !st)
            return failed(job.out, st);
    if (auto st = ssdo::write_result(job.out, result, job.in, wo); !st)
        return failed(job.out, st);
    o.seconds = seconds_since(t0);
    o.pixels = (long long)frame.pixels();
    if (opt.verbosity >= 2)
        std::printf("%s: %llu of %llu pixels estimated, %llu samples, %llu depth tests, %llu env look-ups\n",
                    job.in.c_str(), (unsigned long long)counters.pixels_estimated,
                    (unsigned long long)counters.pixels_total, (unsigned long long)counters.samples,
                    (unsigned long long)counters.depth_tests, (unsigned long long)counters.env_lookups);
    if (opt.explain)  // the actual cost next to the plan's estimate
        std::printf("ssdo: %s: %s\n", job.in.c_str(), actual.c_str());
    return o;
}

// Expands the input/output patterns into frame jobs (or one job without a pattern).
bool make_jobs(const Options& opt, std::vector<FrameJob>& jobs, std::string& error)
{
    const std::string& in = opt.inputs[0];
    const bool pattern = has_frame_pattern(in);
    if (!pattern) {
        if (!opt.frames.empty()) {
            error = "--frames given but " + in + " has no frame pattern (#, @ or %04d)";
            return false;
        }
        jobs.push_back({0, false, in, opt.output, opt.preview});
        return true;
    }
    if (!opt.output.empty() && !has_frame_pattern(opt.output)) {
        error = "the input is a sequence (" + in + ") but the output " + opt.output + " has no frame pattern";
        return false;
    }
    std::vector<int> frames;
    if (!opt.frames.empty()) {
        if (!parse_frame_list(opt.frames, frames, error))
            return false;
    } else {
        frames = scan_frames(in, opt.frame_padding);
        if (frames.empty()) {
            error = "no files match " + in + " (give --frames to name the frames)";
            return false;
        }
    }
    for (int f : frames)
        jobs.push_back({f, true, expand_frame(in, f, opt.frame_padding),
                        opt.output.empty() ? "" : expand_frame(opt.output, f, opt.frame_padding),
                        opt.preview.empty() ? "" : expand_frame(opt.preview, f, opt.frame_padding)});
    return true;
}

}  // namespace

int run_estimate(const Options& opt)
{
    auto t0 = std::chrono::steady_clock::now();
    std::vector<FrameJob> jobs;
    std::string error;
    if (!make_jobs(opt, jobs, error)) {
        std::fprintf(stderr, "ssdo: error: %s\n", error.c_str());
        return 2;
    }
    ColorSetup color;
    if (auto st = make_color(opt, color); !st) {
        std::fprintf(stderr, "ssdo: error: %s\n", st.message().c_str());
        return 2;
    }
    // The environment is immutable and shared by every frame and thread.
    ssdo::Environment env;
    if (auto st = make_environment(opt, color, env); !st)
        return fail(opt.env_file, st);
    // The mesh is world space and shared by every frame (each frame brings its camera).
    ssdo::Mesh mesh;
    if (!opt.mesh.empty()) {
        ssdo::MeshLoadInfo info;
        if (auto st = ssdo::load_mesh(mesh, opt.mesh, &info); !st)
            return fail(opt.mesh, st);
        if (opt.verbosity >= 2)
            std::printf("%s: %zu triangles (%zu non-finite and %zu degenerate dropped)\n", opt.mesh.c_str(),
                        info.triangles, info.dropped_nonfinite, info.dropped_degenerate);
    }

    const int njobs = int(jobs.size());
    const int lanes = std::max(1, std::min(opt.parallel_frames, njobs));
    const int hw = std::max(1, int(std::thread::hardware_concurrency()));
    const int threads_total = opt.threads > 0 ? opt.threads : hw;
    const int per_frame = std::max(1, threads_total / lanes);
    if (opt.threads > 0) {
        // OpenEXR's (de)compression threads are OpenImageIO's, process-wide: --threads
        // bounds them too, as it does in oiiotool (a farm slot's core count holds).
        OIIO::attribute("threads", threads_total);
        OIIO::attribute("exr_threads", threads_total);
    }
    std::vector<FrameOutcome> outcomes(size_t(jobs.size()));
    Progress progress(njobs, opt.verbosity >= 2 && njobs > 1);
    std::atomic<int> next{0};
    auto lane = [&]() {
        for (int k; (k = next.fetch_add(1)) < njobs;) {
            try {
                outcomes[size_t(k)] = process_frame(opt, env, color, mesh.triangles() ? &mesh : nullptr,
                                                    jobs[size_t(k)], per_frame);
            } catch (const std::exception& e) {  // keep the other frames going whatever happens
                outcomes[size_t(k)].kind = FrameOutcome::Failed;
                outcomes[size_t(k)].message = jobs[size_t(k)].in + ": " + e.what();
            }
            if (outcomes[size_t(k)].kind == FrameOutcome::Failed)
                std::fprintf(stderr, "ssdo: error: %s\n", outcomes[size_t(k)].message.c_str());
            progress.frame_done(jobs[size_t(k)], outcomes[size_t(k)], seconds_since(t0));
        }
    };
    std::vector<std::thread> pool;
    for (int i = 1; i < lanes; ++i)
        pool.emplace_back(lane);
    lane();
    for (auto& t : pool)
        t.join();

    int done = 0, failed = 0, skipped = 0;
    for (const auto& o : outcomes)
        (o.kind == FrameOutcome::Done ? done : o.kind == FrameOutcome::Failed ? failed : skipped)++;
    if (opt.verbosity >= 1) {
        if (njobs == 1 && done == 1 && !jobs[0].out.empty())
            std::printf("ssdo: %s -> %s (%.2fs)\n", jobs[0].in.c_str(), jobs[0].out.c_str(), outcomes[0].seconds);
        else if (njobs > 1) {
            std::printf("ssdo: %d frames: %d done, %d failed, %d skipped, %.1fs\n", njobs, done, failed, skipped,
                        seconds_since(t0));
            for (size_t k = 0; k < jobs.size(); ++k)
                if (outcomes[k].kind == FrameOutcome::Failed)
                    std::printf("  frame %d failed: %s\n", jobs[k].frame, outcomes[k].message.c_str());
        }
    }
    return failed ? 1 : 0;
}

int run_scene(const Options& opt)
{
    const std::string& name = opt.inputs[0];
    ssdo::Scene scene;
    if (auto st = ssdo::make_builtin_scene(scene, name, opt.width, opt.height); !st)
        return fail("", st);
    ssdo::SceneRender render;
    if (auto st = ssdo::render_scene(render, scene, opt.threads); !st)
        return fail("", st.with_context("scene " + name));
    if (auto st = ssdo::write_scene_exr(opt.output, render, scene); !st)
        return fail(opt.output, st);
    if (!opt.mesh.empty())
        if (auto st = ssdo::write_obj(opt.mesh, scene.mesh); !st)
            return fail(opt.mesh, st);
    if (opt.verbosity >= 1)
        std::printf("ssdo: scene %s -> %s (%dx%d, %zu triangles)\n", name.c_str(), opt.output.c_str(), render.width,
                    render.height, scene.mesh.triangles());
    return 0;
}

int run_inspect(const Options& opt)
{
    int rc = 0;
    for (const auto& in : opt.inputs) {
        ssdo::Frame frame;
        ssdo::AovReport report;
        ssdo::Status st = ssdo::read_frame(frame, in, opt.read, &report);
        std::printf("%s:\n%s", in.c_str(), report.to_string().c_str());
        if (!st) {
            rc = fail(in, st);
            continue;
        }
        // The report already carries the data window, camera and effects; only the count
        // of pixels that will be estimated comes from the frame itself.
        size_t fg = 0;
        for (auto v : frame.valid)
            fg += v ? 1 : 0;
        std::printf("foreground: %zu of %zu pixels\n", fg, frame.pixels());
        // The surfaces behind the first one, as --peel layers would use them.
        std::vector<ssdo::DepthLayer> layers;
        std::string layers_report;
        if (ssdo::Status ls = ssdo::read_depth_layers(layers, frame, in, opt.read, &layers_report); !ls) {
            rc = fail(in, ls);
            continue;
        }
        if (layers_report.empty())
            layers_report = in + ": " + std::to_string(layers.size()) + " further depth layers";
        // The report names the file first; inspect has already named it.
        if (layers_report.rfind(in + ": ", 0) == 0)
            layers_report = layers_report.substr(in.size() + 2);
        std::printf("further depth layers (--peel layers): %s%s", layers_report.c_str(),
                    layers_report.back() == '\n' ? "" : "\n");
    }
    return rc;
}

}  // namespace ssdo_cli
