// SPDX-License-Identifier: Apache-2.0
// The depth-peel correction (peel.h) at 1920×1080 on the built-in "pillars" scene:
// - build: BVH build time of the occluders from the first layer alone (a single-layer
//   frame: ~4M triangles), with its thickness shell, from two layers, from the mesh;
// - rays: rays/s of one thread against the first-layer occluders (the hemisphere rays of
//   compute(): from every 7th pixel, 16 cosine directions, length = radius);
// - cost: compute() with layer / mesh occluders against plain compute() on the same frame.
//   Each iteration runs both, timed separately, so the ratio counter compares runs made
//   under the same machine load; compare ratios, not absolute times across machines.
// Aims (issue "Embree-assisted depth-peel correction"): build ≤ 1 s on 2 cores, peel ≤ 3×
// plain.
#include <ssdo/compute.h>
#include <ssdo/peel.h>
#include <ssdo/scene.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace {

struct Fixture {
    ssdo::Scene scene;
    ssdo::Frame frame;
    ssdo::DepthLayer back;  // second hit of each pixel's primary ray: a renderer's Zback
};

const Fixture& fixture()
{
    static std::unique_ptr<Fixture> fx;
    if (!fx) {
        fx = std::make_unique<Fixture>();
        ssdo::SceneRender render;
        if (!ssdo::make_builtin_scene(fx->scene, "pillars", 1920, 1080) || !ssdo::render_scene(render, fx->scene) ||
            !ssdo::scene_frame(fx->frame, render, fx->scene))
            std::abort();
        const ssdo::Frame& f = fx->frame;
        ssdo::PeelInputs in;
        in.first_layer = false;
        in.mesh = &fx->scene.mesh;
        ssdo::Occluders mesh;
        if (!ssdo::build_occluders(mesh, f, in))
            std::abort();
        fx->back.name = "Zback";
        fx->back.position.assign(3 * f.pixels(), 0.0f);
        fx->back.valid.assign(f.pixels(), 0);
        const float inf = std::numeric_limits<float>::infinity();
        for (int y = 0; y < f.height; ++y)
            for (int x = 0; x < f.width; ++x) {
                float o[3], d[3], t1, t2;
                f.camera.ray_origin(x + 0.5f, y + 0.5f, o);
                f.camera.ray_direction(x + 0.5f, y + 0.5f, d);
                if (!mesh.intersect(o, d, 0, inf, t1) || !mesh.intersect(o, d, t1 * (1 + 1e-4f), inf, t2))
                    continue;
                const size_t i = size_t(y) * size_t(f.width) + size_t(x);
                for (int k = 0; k < 3; ++k)
                    fx->back.position[3 * i + size_t(k)] = o[k] + t2 * d[k];
                fx->back.valid[i] = 1;
            }
    }
    return *fx;
}

std::string label(int nthreads)
{
    return "pillars 1920x1080, nthreads " + std::to_string(nthreads) + " of " +
           std::to_string(std::thread::hardware_concurrency()) + " hw threads";
}

enum class Source { FirstLayer, FirstLayerShell, TwoLayers, Mesh };

ssdo::PeelInputs inputs(const Fixture& fx, Source src)
{
    ssdo::PeelInputs in;
    switch (src) {
    case Source::FirstLayer: break;
    case Source::FirstLayerShell: in.thickness = 0.1f; break;
    case Source::TwoLayers: in.layers.push_back(fx.back); break;
    case Source::Mesh:
        in.first_layer = false;
        in.mesh = &fx.scene.mesh;
        break;
    }
    return in;
}

void build(benchmark::State& state, Source src, int nthreads)
{
    const Fixture& fx = fixture();
    const ssdo::PeelInputs in = inputs(fx, src);
    ssdo::Occluders occ;
    for (auto _ : state) {
        if (!ssdo::build_occluders(occ, fx.frame, in, nthreads))
            state.SkipWithError("build_occluders failed");
        benchmark::DoNotOptimize(occ.triangles());
    }
    state.counters["Mtris"] = double(occ.triangles()) * 1e-6;
    state.SetLabel(label(nthreads));
}

// One thread's rays/s: the hemisphere rays compute() casts, without the estimator around.
void rays(benchmark::State& state)
{
    const Fixture& fx = fixture();
    const ssdo::Frame& f = fx.frame;
    ssdo::Occluders occ;
    if (!ssdo::build_occluders(occ, f, ssdo::PeelInputs{}))
        std::abort();
    std::vector<float> org, dir;
    const float radius = ssdo::Settings{}.radius;
    for (size_t i = 0; i < f.pixels(); i += 7) {
        if (!f.valid[i])
            continue;
        const float* p = &f.position[3 * i];
        const float* n = &f.normal[3 * i];
        // A basis around n, 16 cosine-weighted directions (Hammersley).
        const float sign = std::copysign(1.0f, n[2]), a = -1.0f / (sign + n[2]), b = n[0] * n[1] * a;
        const float t[3] = {1 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]};
        const float bt[3] = {b, sign + n[1] * n[1] * a, -n[1]};
        const float eps = 1e-4f * std::fmax(1.0f, std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]));
        for (int k = 0; k < 16; ++k) {
            const float u1 = (k + 0.5f) / 16, u2 = std::fmod(k * 0.618034f, 1.0f);
            const float r = std::sqrt(u1), phi = 6.2831853f * u2, z = std::sqrt(1 - u1);
            for (int c = 0; c < 3; ++c) {
                org.push_back(p[c] + eps * n[c]);
                dir.push_back(r * std::cos(phi) * t[c] + r * std::sin(phi) * bt[c] + z * n[c]);
            }
        }
    }
    const size_t nrays = org.size() / 3;
    std::uint64_t blocked = 0;
    for (auto _ : state) {
        for (size_t k = 0; k < nrays; ++k)
            blocked += occ.occluded(&org[3 * k], &dir[3 * k], 0.0f, radius) ? 1 : 0;
    }
    benchmark::DoNotOptimize(blocked);
    state.counters["Mrays/s"] = benchmark::Counter(double(nrays) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["blocked"] = double(blocked) / double(nrays * state.iterations());
    state.SetLabel("first layer, 1 thread, " + std::to_string(nrays) + " rays of length radius");
}

double seconds_since(std::chrono::steady_clock::time_point t0)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Plain compute() and compute() with occluders, each iteration both, timed apart.
void cost(benchmark::State& state, Source src, unsigned effects)
{
    const Fixture& fx = fixture();
    const ssdo::Frame& f = fx.frame;
    ssdo::Occluders occ;
    if (!ssdo::build_occluders(occ, f, inputs(fx, src)))
        std::abort();
    ssdo::Settings s;
    s.effects = effects;
    const ssdo::Environment env = ssdo::Environment::constant(0.6f, 0.7f, 0.9f);
    ssdo::Result r;
    ssdo::Counters cnt;
    double plain = 0, peel = 0;
    for (auto _ : state) {
        auto t0 = std::chrono::steady_clock::now();
        if (!ssdo::compute(r, f, env, s, 0))
            state.SkipWithError("compute failed");
        plain += seconds_since(t0);
        t0 = std::chrono::steady_clock::now();
        if (!ssdo::compute(r, f, env, s, occ, 0, &cnt))
            state.SkipWithError("compute with occluders failed");
        peel += seconds_since(t0);
        benchmark::DoNotOptimize(r.ao.data());
    }
    const double it = double(state.iterations());
    state.counters["plain_s"] = plain / it;
    state.counters["peel_s"] = peel / it;
    state.counters["ratio"] = peel / plain;
    state.counters["Mrays/s"] = double(cnt.rays) * 1e-6 / (peel / it);
    state.SetLabel(label(0));
}

void register_all()
{
    const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<int> counts{1};
    for (int n : {2, hw})
        if (n <= hw && n != counts.back())
            counts.push_back(n);
    for (int n : counts) {
        const std::string t = "/threads:" + std::to_string(n);
        benchmark::RegisterBenchmark(("build/first_layer" + t).c_str(), build, Source::FirstLayer, n)
            ->Unit(benchmark::kMillisecond);
    }
    const int two = std::min(2, hw);
    const std::string t = "/threads:" + std::to_string(two);
    benchmark::RegisterBenchmark(("build/first_layer+shell" + t).c_str(), build, Source::FirstLayerShell, two)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("build/two_layers" + t).c_str(), build, Source::TwoLayers, two)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("build/mesh" + t).c_str(), build, Source::Mesh, two)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("rays/first_layer", rays)->Unit(benchmark::kMillisecond);
    const unsigned ao = ssdo::kEffectAO, all = ssdo::kEffectAll;
    benchmark::RegisterBenchmark("cost/first_layer/ao", cost, Source::FirstLayer, ao)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("cost/two_layers/ao", cost, Source::TwoLayers, ao)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("cost/mesh/ao", cost, Source::Mesh, ao)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("cost/two_layers/all", cost, Source::TwoLayers, all)->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("cost/mesh/all", cost, Source::Mesh, all)->Unit(benchmark::kMillisecond);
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
