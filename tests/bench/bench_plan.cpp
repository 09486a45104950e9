// SPDX-License-Identifier: Apache-2.0
// What the plan saves ("simulate only the effects a scene calls for"), at 960×540 on one
// thread (the machine is shared; one thread keeps the ratios steady):
// - `--effects ao` against all effects (built-in Cornell box, constant environment);
// - direct light under a constant environment (AO × L, no look-ups) against a map;
// - a mostly-sky frame (the Cornell box with all but a centred ninth made background)
//   against the full frame: the time per foreground pixel should be about the same;
// - an open floor under a sky with the open-tile shortcut on and off (tile_skip.cpp).
// After the runs the ratios of CPU time are printed. Compare ratios of one run, not
// absolute times.
#include <ssdo/ssdo.h>

#include "analytic_scene.h"
#include "estimate/tile_skip.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

namespace {

constexpr int kW = 960, kH = 540;

const ssdo::Frame& cornell()
{
    static ssdo::Frame f = [] {
        ssdo::Frame fr;
        ssdo::Scene scene;
        ssdo::SceneRender render;
        if (!ssdo::make_builtin_scene(scene, "cornell", kW, kH) || !ssdo::render_scene(render, scene) ||
            !ssdo::scene_frame(fr, render, scene))
            std::abort();
        return fr;
    }();
    return f;
}

// The Cornell box with everything outside a centred W/3 × H/3 rectangle made background.
const ssdo::Frame& mostly_sky()
{
    static ssdo::Frame f = [] {
        ssdo::Frame fr = cornell();
        for (int y = 0; y < fr.height; ++y)
            for (int x = 0; x < fr.width; ++x)
                if (x < fr.width / 3 || x >= 2 * fr.width / 3 || y < fr.height / 3 || y >= 2 * fr.height / 3)
                    fr.valid[size_t(y) * size_t(fr.width) + size_t(x)] = 0;
        return fr;
    }();
    return f;
}

const ssdo::Frame& open_floor()
{
    static ssdo::Frame f = [] {
        ssdo_test::Plane floor{{0, 1, 0}, -2.0};
        floor.radiance[0] = floor.radiance[1] = floor.radiance[2] = 1.0f;
        return ssdo_test::analytic_frame(kW, kH, 60, {floor});
    }();
    return f;
}

ssdo::Environment gradient_env()
{
    std::vector<float> px(64 * 32 * 3);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x)
            for (int c = 0; c < 3; ++c)
                px[3 * size_t(y * 64 + x) + size_t(c)] = 0.2f + 0.8f * float(x) / 64.0f * float(32 - y) / 32.0f;
    ssdo::Environment env;
    ssdo::Environment::from_pixels(64, 32, std::move(px), ssdo::Environment::Up::Y, 0, env);
    return env;
}

size_t foreground(const ssdo::Frame& f)
{
    size_t n = 0;
    for (auto v : f.valid)
        n += v;
    return n;
}

void run(benchmark::State& state, const ssdo::Frame& f, unsigned effects, bool env_map, bool skip_tiles)
{
    ssdo::Settings s;
    s.effects = effects;
    const ssdo::Environment env = env_map ? gradient_env() : ssdo::Environment::constant(0.6f, 0.7f, 0.9f);
    ssdo::detail::set_tile_skip_enabled(skip_tiles);
    ssdo::Result r;
    ssdo::Counters cnt;
    for (auto _ : state) {
        if (!ssdo::compute(r, f, env, s, 1, &cnt))
            state.SkipWithError("compute failed");
        benchmark::DoNotOptimize(r.ao.data());
    }
    ssdo::detail::set_tile_skip_enabled(true);
    state.counters["fg_px"] = double(foreground(f));
    state.counters["samples"] = double(cnt.samples);
    state.counters["env_lookups"] = double(cnt.env_lookups);
    state.counters["tiles_skipped"] = double(cnt.tiles_skipped);
}

constexpr unsigned kAll = ssdo::kEffectAll, kAO = ssdo::kEffectAO, kAODirect = ssdo::kEffectAO | ssdo::kEffectDirect;

void effects_ao(benchmark::State& s) { run(s, cornell(), kAO, false, true); }
void effects_all(benchmark::State& s) { run(s, cornell(), kAll, false, true); }
void direct_constant_env(benchmark::State& s) { run(s, cornell(), kAODirect, false, true); }
void direct_map_env(benchmark::State& s) { run(s, cornell(), kAODirect, true, true); }
void full_frame(benchmark::State& s) { run(s, cornell(), kAll, false, true); }
void mostly_sky_frame(benchmark::State& s) { run(s, mostly_sky(), kAll, false, true); }
void open_floor_skip_on(benchmark::State& s) { run(s, open_floor(), kAll, false, true); }
void open_floor_skip_off(benchmark::State& s) { run(s, open_floor(), kAll, false, false); }

// Keeps each run's time per iteration (ms) and its counters for the ratios.
class Recorder : public benchmark::ConsoleReporter {
public:
    Recorder() : ConsoleReporter(OO_Tabular) {}  // no colour codes: the output goes to logs
    std::map<std::string, double> ms, fg;
    void ReportRuns(const std::vector<Run>& runs) override
    {
        for (const Run& r : runs) {
            if (r.run_type != Run::RT_Iteration)
                continue;
            std::string name = r.benchmark_name();
            name = name.substr(0, name.find('/'));  // drop "/min_time:1.000"
            // CPU time of the one computing thread: steadier than wall time on a shared machine.
            ms[name] = r.GetAdjustedCPUTime();  // in the run's time unit (ms)
            auto it = r.counters.find("fg_px");
            if (it != r.counters.end())
                fg[name] = double(it->second);
        }
        ConsoleReporter::ReportRuns(runs);
    }
};

}  // namespace

BENCHMARK(effects_ao)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(effects_all)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(direct_constant_env)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(direct_map_env)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(full_frame)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(mostly_sky_frame)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(open_floor_skip_on)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(open_floor_skip_off)->Unit(benchmark::kMillisecond)->MinTime(1.0);

int main(int argc, char** argv)
{
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv))
        return 1;
    Recorder rec;
    benchmark::RunSpecifiedBenchmarks(&rec);
    auto ratio = [&](const char* what, const std::string& a, const std::string& b, const char* note) {
        if (rec.ms.count(a) && rec.ms.count(b) && rec.ms[b] > 0)
            std::printf("%-44s %6.3f  (%s %.1f ms / %s %.1f ms) %s\n", what, rec.ms[a] / rec.ms[b], a.c_str(),
                        rec.ms[a], b.c_str(), rec.ms[b], note);
    };
    std::printf("\nratios of CPU time (one thread, %dx%d):\n", kW, kH);
    ratio("--effects ao / all", "effects_ao", "effects_all", "");
    ratio("direct: constant env / map env", "direct_constant_env", "direct_map_env", "(ao + direct)");
    ratio("mostly sky / full frame", "mostly_sky_frame", "full_frame", "");
    if (rec.fg.count("mostly_sky_frame") && rec.fg.count("full_frame") && rec.fg["full_frame"] > 0) {
        const double fr = rec.fg["mostly_sky_frame"] / rec.fg["full_frame"];
        std::printf("%-44s %6.3f  (%.0f / %.0f foreground pixels)\n", "  foreground pixels, mostly sky / full", fr,
                    rec.fg["mostly_sky_frame"], rec.fg["full_frame"]);
        if (rec.ms.count("mostly_sky_frame") && rec.ms.count("full_frame"))
            std::printf("%-44s %6.3f  (1 = cost in proportion to foreground pixels)\n",
                        "  time per foreground pixel, sky / full",
                        (rec.ms["mostly_sky_frame"] / rec.fg["mostly_sky_frame"]) /
                            (rec.ms["full_frame"] / rec.fg["full_frame"]));
    }
    ratio("open floor: tile skip on / off", "open_floor_skip_on", "open_floor_skip_off", "");
    benchmark::Shutdown();
    return 0;
}
