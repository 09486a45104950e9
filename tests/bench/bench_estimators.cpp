// SPDX-License-Identifier: Apache-2.0
// Time per frame of the estimators on the built-in scenes at 1920×1080:
// AO alone, AO + direct (constant and map environment), + indirect. The ratios the
// paper reports (direct ≈ +4% over AO, bounce ≈ +30%) are printed side by side as
// counters of the same run; compare rows, not absolute numbers across machines.
#include <ssdo/ssdo.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <thread>

namespace {

struct Loaded {
    ssdo::Frame frame;
};

const ssdo::Frame& scene_frame(const std::string& name)
{
    static std::map<std::string, std::unique_ptr<Loaded>> cache;
    auto& slot = cache[name];
    if (!slot) {
        slot = std::make_unique<Loaded>();
        ssdo::Scene scene;
        ssdo::SceneRender render;
        if (!ssdo::make_builtin_scene(scene, name, 1920, 1080) || !ssdo::render_scene(render, scene) ||
            !ssdo::scene_frame(slot->frame, render, scene))
            std::abort();
    }
    return slot->frame;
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

void run(benchmark::State& state, const std::string& scene, unsigned effects, bool env_map)
{
    const ssdo::Frame& f = scene_frame(scene);
    ssdo::Settings s;
    s.effects = effects;
    ssdo::Environment env = env_map ? gradient_env() : ssdo::Environment::constant(0.6f, 0.7f, 0.9f);
    ssdo::Result r;
    ssdo::Counters cnt;
    for (auto _ : state) {
        if (!ssdo::compute(r, f, env, s, 0, &cnt))
            state.SkipWithError("compute failed");
        benchmark::DoNotOptimize(r.ao.data());
    }
    state.counters["Mpix/s"] = benchmark::Counter(double(f.pixels()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["samples/px"] = double(cnt.samples) / double(std::max<std::uint64_t>(1, cnt.pixels_estimated));
    state.SetLabel(scene + " 1920x1080, " + std::to_string(std::thread::hardware_concurrency()) + " hw threads");
}

void register_all()
{
    // Process CPU time (all threads) beside the wall time: on a shared machine the CPU
    // column is what other processes' load does not inflate.
    auto reg = [](const std::string& name, const std::string& scene, unsigned effects, bool map) {
        benchmark::RegisterBenchmark(name.c_str(), run, scene, effects, map)
            ->MeasureProcessCPUTime()
            ->UseRealTime()
            ->Unit(benchmark::kMillisecond);
    };
    for (const char* sc : {"cornell", "spheres", "pillars"}) {
        std::string n(sc);
        reg(n + "/ao", n, unsigned(ssdo::kEffectAO), false);
        reg(n + "/ao+direct(const)", n, unsigned(ssdo::kEffectAO | ssdo::kEffectDirect), false);
        reg(n + "/ao+direct(map)", n, unsigned(ssdo::kEffectAO | ssdo::kEffectDirect), true);
        reg(n + "/ao+direct+indirect(const)", n, unsigned(ssdo::kEffectAll), false);  // `ssdo IN -o OUT`'s default
        reg(n + "/ao+direct+indirect(map)", n, unsigned(ssdo::kEffectAll), true);
    }
}

}  // namespace

int main(int argc, char** argv)
{
    register_all();
    benchmark::Initialize(&argc, argv);
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
