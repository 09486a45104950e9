// SPDX-License-Identifier: Apache-2.0
#include "actions.h"

#include <ssdo/ssdo.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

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

ssdo::Status make_environment(const Options& opt, ssdo::Environment& env)
{
    if (opt.env_file.empty()) {
        env = ssdo::Environment::constant(opt.env_color[0], opt.env_color[1], opt.env_color[2]);
        return ssdo::Status::OK();
    }
    return ssdo::Environment::load(opt.env_file, opt.env_up == "z" ? ssdo::Environment::Up::Z : ssdo::Environment::Up::Y,
                                   opt.env_rotate, env);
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

}  // namespace

int run_estimate(const Options& opt)
{
    const std::string& in = opt.inputs[0];
    if (opt.no_clobber && std::filesystem::exists(opt.output)) {
        std::fprintf(stderr, "ssdo: error: %s: exists and --no-clobber was given\n", opt.output.c_str());
        return 1;
    }
    auto t0 = std::chrono::steady_clock::now();
    ssdo::Environment env;
    if (auto st = make_environment(opt, env); !st)
        return fail(opt.env_file, st);
    ssdo::Frame frame;
    ssdo::AovReport report;
    if (auto st = ssdo::read_frame(frame, in, opt.read, &report); !st)
        return fail(in, st);
    if (opt.verbosity >= 2)
        std::printf("%s", report.to_string().c_str());
    double t_read = seconds_since(t0);

    ssdo::Result result;
    ssdo::Counters counters;
    auto t1 = std::chrono::steady_clock::now();
    if (auto st = ssdo::compute(result, frame, env, opt.settings, opt.threads, &counters); !st)
        return fail(in, st);
    double t_compute = seconds_since(t1);

    ssdo::WriteOptions wo = opt.write;
    wo.metadata.push_back({"ssdo:settings", opt.settings.to_string()});
    wo.metadata.push_back({"ssdo:camera", frame.camera.source});
    wo.metadata.push_back({"ssdo:preset", report.preset});
    wo.metadata.push_back({"ssdo:environment", opt.env_file.empty() ? "constant" : opt.env_file});
    auto t2 = std::chrono::steady_clock::now();
    if (auto st = ssdo::write_result(opt.output, result, in, wo); !st)
        return fail(opt.output, st);
    if (!opt.preview.empty()) {
        if (auto st = ssdo::write_preview(opt.preview, result, preview_layer(opt, result), opt.preview_exposure); !st)
            return fail(opt.preview, st);
    }
    double t_write = seconds_since(t2);
    if (opt.verbosity >= 2)
        std::printf("settings: %s\ncounters: %llu of %llu pixels estimated, %llu samples, %llu depth tests, "
                    "%llu env look-ups\n",
                    opt.settings.to_string().c_str(), (unsigned long long)counters.pixels_estimated,
                    (unsigned long long)counters.pixels_total, (unsigned long long)counters.samples,
                    (unsigned long long)counters.depth_tests, (unsigned long long)counters.env_lookups);
    if (opt.verbosity >= 1)
        std::printf("ssdo: %s -> %s (%dx%d, read %.2fs, compute %.2fs, write %.2fs)\n", in.c_str(),
                    opt.output.c_str(), frame.width, frame.height, t_read, t_compute, t_write);
    return 0;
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
    if (!opt.mesh_out.empty())
        if (auto st = ssdo::write_obj(opt.mesh_out, scene.mesh); !st)
            return fail(opt.mesh_out, st);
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
        size_t fg = 0;
        for (auto v : frame.valid)
            fg += v ? 1 : 0;
        std::printf("  data window: %dx%d at (%d, %d); %zu foreground pixels\n", frame.width, frame.height,
                    frame.origin_x, frame.origin_y, fg);
        std::printf("  effects supported: ao, direct%s%s\n", frame.direct.empty() ? "" : ", indirect",
                    frame.albedo.empty() ? "" : ", beauty");
    }
    return rc;
}

}  // namespace ssdo_cli
