// SPDX-License-Identifier: Apache-2.0
// ssdo_bench_file IN.exr [--runs N] [--env MAP.exr [--env-up y|z]] [--threads N] [--interleave M]
//                 [--samples N] [--line K] [--thickness W]
//
// The phases of `ssdo IN.exr -o OUT.exr` on one real file, timed apart: read_frame(),
// compute() for AO alone, AO + direct and all three effects (constant environment, and
// a lat-long map with --env: its first call, which builds the map's tables, apart), and
// write_result() (pass-through of every input channel).
// Each is the median of --runs runs (default 3), as wall time and as process CPU time
// (all threads: what other processes' load on a shared machine does not inflate), and
// the process's peak resident set after the phase (VmHWM: it only grows, so a phase that
// raises it is where the peak is).
// Used by tests/bench/end_to_end.sh; prints one "key value" line per measurement.
#include <ssdo/ssdo.h>

#include "bench_clock.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

namespace {

using ssdo_bench::process_cpu_s;

struct Timing {
    double wall_s = 0, cpu_s = 0;
};

// Median (by wall time; the CPU time of the same runs, by its own median) of `runs` calls,
// each after prepare() (not timed), if given.
Timing measure(int runs, const std::function<bool()>& fn, const std::function<void()>& prepare = {})
{
    std::vector<double> wall, cpu;
    for (int r = 0; r < runs; ++r) {
        if (prepare)
            prepare();
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = process_cpu_s();
        if (!fn()) {
            std::fprintf(stderr, "ssdo_bench_file: a call failed\n");
            std::exit(1);
        }
        cpu.push_back(process_cpu_s() - c0);
        wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(wall.begin(), wall.end());
    std::sort(cpu.begin(), cpu.end());
    return Timing{wall[wall.size() / 2], cpu[cpu.size() / 2]};
}

// The process's peak resident set so far (VmHWM), MiB; 0 where /proc is not there.
double peak_rss_mib()
{
    std::FILE* f = std::fopen("/proc/self/status", "r");
    if (!f)
        return 0;
    char line[256];
    double kib = 0;
    while (std::fgets(line, sizeof line, f))
        if (std::strncmp(line, "VmHWM:", 6) == 0)
            kib = std::atof(line + 6);
    std::fclose(f);
    return kib / 1024.0;
}

void print(const char* key, const Timing& t)
{
    std::printf("%-28s wall_s %.4f cpu_s %.4f peak_rss_mib %.0f\n", key, t.wall_s, t.cpu_s, peak_rss_mib());
}

int usage()
{
    std::fprintf(stderr, "usage: ssdo_bench_file IN.exr [--runs N] [--env MAP.exr [--env-up y|z]] [--threads N] "
                         "[--interleave M] [--samples N] [--line K] [--thickness W] [--out DIR]\n");
    return 2;
}

}  // namespace

int main(int argc, char** argv)
{
    std::string in, env_path, out_dir = "/tmp";
    int runs = 3, threads = 0;
    int interleave = ssdo::Settings{}.interleave;  // --interleave: the speed knob (README), else the default
    int samples = ssdo::Settings{}.samples, line = ssdo::Settings{}.line_steps;  // --samples, --line
    float thickness = ssdo::Settings{}.thickness;                                 // --thickness (0 = auto)
    ssdo::Environment::Up up = ssdo::Environment::Up::Y;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        auto next = [&]() -> std::string { return i + 1 < argc ? argv[++i] : std::string(); };
        if (a == "--runs")
            runs = std::max(1, std::atoi(next().c_str()));
        else if (a == "--env")
            env_path = next();
        else if (a == "--env-up")
            up = next() == "z" ? ssdo::Environment::Up::Z : ssdo::Environment::Up::Y;
        else if (a == "--threads")
            threads = std::atoi(next().c_str());
        else if (a == "--interleave")
            interleave = std::atoi(next().c_str());
        else if (a == "--samples")
            samples = std::atoi(next().c_str());
        else if (a == "--line")
            line = std::atoi(next().c_str());
        else if (a == "--thickness")
            thickness = float(std::atof(next().c_str()));
        else if (a == "--out")
            out_dir = next();
        else if (!a.empty() && a[0] == '-')
            return usage();
        else
            in = a;
    }
    if (in.empty())
        return usage();
    ssdo::Settings base;  // the defaults, as `ssdo IN -o OUT`, at --interleave
    base.interleave = interleave;
    base.samples = samples;
    base.line_steps = line;
    base.thickness = thickness;
    if (ssdo::Status st = base.validate(); !st) {
        std::fprintf(stderr, "ssdo_bench_file: %s\n", st.message().c_str());
        return 2;
    }

    ssdo::Frame frame;
    print("read_frame", measure(runs, [&] { return bool(ssdo::read_frame(frame, in)); }));
    std::printf("%-28s %d x %d, %zu of %zu pixels valid, %u hw threads\n", "frame", frame.width, frame.height,
                size_t(std::count(frame.valid.begin(), frame.valid.end(), std::uint8_t(1))), frame.pixels(),
                std::thread::hardware_concurrency());

    const ssdo::Environment sky = ssdo::Environment::constant(0.6f, 0.7f, 0.9f);
    // The map of --env into e, or a message (the Status names the file) and false.
    auto load_map = [&](ssdo::Environment& e) {
        const ssdo::Status st = ssdo::Environment::load(e, env_path, up, 0.0f);
        if (!st)
            std::fprintf(stderr, "ssdo_bench_file: %s\n", st.message().c_str());
        return bool(st);
    };
    ssdo::Environment map;
    if (!env_path.empty() && !load_map(map))
        return 1;
    ssdo::Result result;
    auto run = [&](const char* key, unsigned effects, const ssdo::Environment& env) {
        ssdo::Settings s = base;
        s.effects = effects;
        ssdo::Counters cnt;
        print(key, measure(runs, [&] { return bool(ssdo::compute(result, frame, env, s, threads, &cnt)); }));
        std::printf("%-28s samples %llu depth_tests %llu env_lookups %llu\n", (std::string(key) + ".counts").c_str(),
                    (unsigned long long)cnt.samples, (unsigned long long)cnt.depth_tests,
                    (unsigned long long)cnt.env_lookups);
    };
    run("compute.ao", ssdo::kEffectAO, sky);
    run("compute.ao+direct", ssdo::kEffectAO | ssdo::kEffectDirect, sky);
    run("compute.all", ssdo::kEffectAll, sky);
    if (!env_path.empty()) {
        // The first call with a map, as a process that renders one frame makes it: the
        // map's tables (its irradiance about each normal, and the map pre-filtered to a
        // sample's solid angle: lib/src/env/env_table.h) are built in it, and kept with the
        // Environment for every later call (the .map rows below: a sequence builds them
        // once). Each run loads the map afresh, untimed, so that each builds them.
        ssdo::Settings s = base;
        s.effects = ssdo::kEffectAO | ssdo::kEffectDirect;
        ssdo::Environment fresh;
        print("compute.ao+direct.map.cold",
              measure(
                  runs, [&] { return bool(ssdo::compute(result, frame, fresh, s, threads)); },
                  [&] {
                      fresh = ssdo::Environment();
                      if (!load_map(fresh))
                          std::exit(1);
                  }));
        run("compute.ao+direct.map", ssdo::kEffectAO | ssdo::kEffectDirect, map);
        run("compute.all.map", ssdo::kEffectAll, map);
    }
    // The last result (all effects) written as the CLI does: every input channel passed
    // through, the new layers added, zip.
    const std::string out = out_dir + "/ssdo_bench_file_out.exr";
    print("write_result", measure(runs, [&] { return bool(ssdo::write_result(out, result, in)); }));
    std::remove(out.c_str());
    return 0;
}
