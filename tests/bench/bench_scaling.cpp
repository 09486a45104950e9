// SPDX-License-Identifier: Apache-2.0
// ssdo_bench_scaling [--scene NAME] [--runs N] [--threads N]
//
// Is compute()'s cost linear in pixels × samples? The same built-in scene rendered at
// 480×270, 960×540 and 1920×1080 (×4 pixels a step), each at 32, 128 and 512 samples per
// block (×4 samples a step; the default interleave 4, so 2, 8 and 32 directions per
// pixel), all effects, constant environment. Per row: process CPU time (median of
// --runs), samples taken (Counters: foreground pixels × directions, from the estimator
// itself), and CPU nanoseconds per sample with its ratio to the default row (1920×1080,
// 128). Linear cost
// is a flat ns/sample column; what is not linear shows as the fixed part (the blur,
// compose and set-up, which scale with pixels but not samples) at few samples.
// One run prints every row, so the ratios compare like with like on one machine. Three
// untimed calls come first: the first calls of a fresh process pay its first touch of
// memory and threads (without them the first row, 480×270 at 32 samples, read 0.038
// CPU-s at 3 runs against 0.021 after them, and looked like a fixed per-call cost; one
// call was not enough, 0.027).
#include <ssdo/ssdo.h>

#include "bench_clock.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

namespace {

using ssdo_bench::process_cpu_s;

struct Row {
    int w, h, samples;
    double cpu_s;
    unsigned long long taken, foreground;
};

}  // namespace

int main(int argc, char** argv)
{
    std::string scene_name = "cornell";
    int runs = 3, threads = 0;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const char* v = i + 1 < argc ? argv[i + 1] : "";
        if (a == "--scene")
            scene_name = v, ++i;
        else if (a == "--runs")
            runs = std::max(1, std::atoi(v)), ++i;
        else if (a == "--threads")
            threads = std::atoi(v), ++i;
        else {
            std::fprintf(stderr, "usage: ssdo_bench_scaling [--scene NAME] [--runs N] [--threads N]\n");
            return 2;
        }
    }
    const int sizes[][2] = {{480, 270}, {960, 540}, {1920, 1080}};
    const int sample_counts[] = {32, 128, 512};
    const ssdo::Environment sky = ssdo::Environment::constant(0.6f, 0.7f, 0.9f);
    std::vector<Row> rows;
    for (const auto& sz : sizes) {
        ssdo::Scene scene;
        ssdo::SceneRender render;
        ssdo::Frame frame;
        if (!ssdo::make_builtin_scene(scene, scene_name, sz[0], sz[1]) || !ssdo::render_scene(render, scene) ||
            !ssdo::scene_frame(frame, render, scene)) {
            std::fprintf(stderr, "ssdo_bench_scaling: cannot make scene %s\n", scene_name.c_str());
            return 1;
        }
        for (int n : sample_counts) {
            ssdo::Settings s;
            s.samples = n;
            std::vector<double> cpu;
            ssdo::Counters cnt;
            ssdo::Result r;
            for (int k = 0; k < (rows.empty() ? 3 : 0); ++k)  // the warm-up (above)
                if (!ssdo::compute(r, frame, sky, s, threads)) {
                    std::fprintf(stderr, "ssdo_bench_scaling: compute failed\n");
                    return 1;
                }
            for (int k = 0; k < runs; ++k) {
                cnt = ssdo::Counters{};
                const double c0 = process_cpu_s();
                if (!ssdo::compute(r, frame, sky, s, threads, &cnt)) {
                    std::fprintf(stderr, "ssdo_bench_scaling: compute failed\n");
                    return 1;
                }
                cpu.push_back(process_cpu_s() - c0);
            }
            std::sort(cpu.begin(), cpu.end());
            rows.push_back({sz[0], sz[1], n, cpu[cpu.size() / 2], (unsigned long long)cnt.samples,
                            (unsigned long long)cnt.pixels_estimated});
        }
    }
    const Row* ref = nullptr;
    for (const Row& r : rows)
        if (r.w == 1920 && r.samples == ssdo::Settings{}.samples)
            ref = &r;
    const double ref_ns = ref ? 1e9 * ref->cpu_s / double(std::max(1ull, ref->taken)) : 1.0;
    std::printf("scene %s, all effects, constant environment, %u hw threads, --threads %d, median of %d\n",
                scene_name.c_str(), std::thread::hardware_concurrency(), threads, runs);
    std::printf("%-10s %8s %12s %12s %10s %12s %8s\n", "size", "samples", "foreground", "samples_taken", "cpu_s",
                "ns/sample", "ratio");
    for (const Row& r : rows) {
        const double ns = 1e9 * r.cpu_s / double(std::max(1ull, r.taken));
        char size[32];
        std::snprintf(size, sizeof size, "%dx%d", r.w, r.h);
        std::printf("%-10s %8d %12llu %12llu %10.4f %12.2f %8.2f\n", size, r.samples, r.foreground, r.taken,
                    r.cpu_s, ns, ns / ref_ns);
    }
    return 0;
}
