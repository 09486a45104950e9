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

// The library's options of a run, from the command line's.
ssdo::RunOptions run_options(const Options& opt)
{
    ssdo::RunOptions r;
    r.settings = opt.settings;
    r.read = opt.read;
    r.write = opt.write;
    r.env = opt.env_file;
    for (int k = 0; k < 3; ++k)
        r.env_color[k] = opt.env_color[k];
    r.env_up = opt.env_up == "z" ? ssdo::Environment::Up::Z : ssdo::Environment::Up::Y;
    r.env_rotate = opt.env_rotate;
    r.colorconfig = opt.color_config;
    r.working_space = opt.working_space;
    r.aov_colorspace = opt.aov_colorspace;
    r.output_colorspace = opt.output_colorspace;
    r.env_colorspace = opt.env_colorspace;
    r.peel = opt.peel;
    r.mesh = opt.mesh;
    r.peel_thickness = opt.peel_thickness;
    r.reference = opt.reference;
    r.reference_samples = opt.reference_samples;
    r.preview_layer = opt.preview_layer;
    r.preview_exposure = opt.preview_exposure;
    return r;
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

FrameOutcome process_frame(const Options& opt, const ssdo::Pipeline& pipeline, const FrameJob& job, int nthreads)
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
    // A --layers-from / --view path with a frame pattern follows the frame.
    auto frame_path = [&](const std::string& p) {
        return job.sequence && has_frame_pattern(p) ? expand_frame(p, job.frame, opt.frame_padding) : p;
    };
    ssdo::FrameJob fj;
    fj.input = job.in;
    fj.output = job.out;
    fj.preview = job.preview;
    for (const std::string& lf : opt.layer_files)
        fj.layers_from.push_back(frame_path(lf));
    for (const std::string& v : opt.views)
        fj.views.push_back(frame_path(v));
    fj.explain = opt.explain;
    fj.plan_only = opt.explain && job.out.empty();  // --explain alone: nothing is computed or written
    fj.verbose = opt.verbosity >= 2;
    fj.print = [](const std::string& text) {
        std::fputs(text.c_str(), stdout);
        std::fflush(stdout);
    };
    ssdo::FrameRun run;
    if (auto st = ssdo::run_frame(run, pipeline, fj, nthreads); !st) {
        o.kind = FrameOutcome::Failed;
        o.message = st.message();
        return o;
    }
    o.seconds = seconds_since(t0);
    if (!fj.plan_only)
        o.pixels = (long long)run.pixels;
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
    // The colour pipeline, the environment and the mesh are immutable and shared by
    // every frame and thread (each frame brings its camera).
    ssdo::Pipeline pipeline;
    std::string mesh_log;
    bool color_error = false;
    if (auto st = ssdo::Pipeline::create(pipeline, run_options(opt), &mesh_log, &color_error); !st) {
        std::fprintf(stderr, "ssdo: error: %s\n", st.message().c_str());
        return color_error ? 2 : 1;
    }
    if (opt.verbosity >= 2)
        std::fputs(mesh_log.c_str(), stdout);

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
                outcomes[size_t(k)] = process_frame(opt, pipeline, jobs[size_t(k)], per_frame);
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
