// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file plan.h
/// The plan: before estimating, decide which effects run, from what was asked and what
/// the frame's AOVs and the environment can support — "simulate only the effects a
/// scene calls for". Every rule is written down in plan.cpp where it is applied.

#include <ssdo/compute.h>
#include <ssdo/env.h>
#include <ssdo/frame.h>
#include <ssdo/io.h>
#include <ssdo/settings.h>
#include <ssdo/status.h>

#include <cstdint>
#include <string>
#include <vector>

namespace ssdo {

/// What the planner decided for one effect.
struct PlanStep {
    std::string effect;  ///< "ao", "direct", "indirect", "beauty"
    bool run = false;
    std::string how;     ///< the estimator and shortcut used, or why it is skipped
};

/// The plan of one frame.
struct Plan {
    unsigned effects = 0;               ///< Effect bits that will run (pass as Settings::effects)
    /// Effect bits that were requested and whose answer is known to be zero without
    /// estimating: a black constant environment's SSDO_direct, the bounce of a direct-light
    /// AOV that is zero in the foreground. fill_planned_zeros() writes them as zero layers,
    /// so every frame of a sequence has the layers that were asked for (a comp script that
    /// shuffles SSDO_indirect must not break on the frame where the lights are off).
    unsigned zero_effects = 0;
    bool beauty = false;                ///< SSDO_beauty will be composed
    bool constant_environment = false;  ///< direct = AO × L, no environment look-ups
    std::vector<PlanStep> steps;
    std::uint64_t pixels_total = 0;
    std::uint64_t pixels_foreground = 0;  ///< pixels that will be estimated
    std::uint64_t estimated_samples = 0;  ///< foreground × samples per pixel
    std::uint64_t estimated_depth_tests = 0;
    std::uint64_t estimated_env_lookups = 0;
    /// Multi-line report for `--explain` (the "estimated" part).
    std::string to_string() const;
    /// The same on one line ("run ao (...); skip indirect (...); ..."), for metadata.
    std::string summary() const;
};

/// The header-level half of the plan, decided before any pixel is read: which optional
/// AOVs (ReadOptions::roles_wanted) the requested effects can use. Albedo: SSDO_beauty
/// (composed when direct or indirect runs) and the multibounce fit. Direct light: the
/// bounce's senders (indirect, SSDO estimator only) and `beauty_include_direct`.
unsigned plan_read_roles(const Settings& settings);

/// "actual cost: ..." — what compute() reported, next to the plan's estimate (`--explain`).
std::string format_counters(const Counters& counters);

/// Plans `frame` under `settings` and `env`. Fails only when nothing that was asked for
/// can run or is known to be zero (e.g. only `indirect` was requested and the frame has no
/// direct-light AOV).
Status make_plan(Plan& dst, const Frame& frame, const Environment& env, const Settings& settings);

/// Completes `dst` — compute()'s result for `plan.effects`, or an empty Result when
/// `plan.effects` is 0 — with the layers of `plan.zero_effects`: zero SSDO_direct /
/// SSDO_indirect, and SSDO_beauty when the frame has albedo and it was not composed
/// because no light layer ran (then albedo × 0, plus the renderer's direct light when
/// `settings.beauty_include_direct`). Layers already present are left untouched. The
/// result equals what the full path computes (plan_test.cpp).
void fill_planned_zeros(Result& dst, const Frame& frame, const Plan& plan, const Settings& settings);

/// Carries out a plan made by make_plan() for the same frame, environment and settings:
/// compute() of only the planned effects (none when every requested effect is a known
/// zero), with depth-buffer visibility or, given `occluders`, the depth-peel correction
/// (peel.h); then fill_planned_zeros(). `counters` (optional) is reset first and gets
/// pixels_total also when nothing is estimated. `dst` is only assigned on success.
Status run_plan(Result& dst, const Plan& plan, const Frame& frame, const Environment& env, const Settings& settings,
                const Occluders* occluders = nullptr, int nthreads = 0, Counters* counters = nullptr);

/// The planned run of one frame with depth-buffer visibility, as the plugins do it:
/// make_plan(), then run_plan(). Read the frame with
/// `ReadOptions::roles_wanted = plan_read_roles(settings)` first so unneeded AOVs are
/// never read. `plan` receives the plan (also on failure, as far as it got).
Status compute_planned(Result& dst, Plan& plan, const Frame& frame, const Environment& env, const Settings& settings,
                       int nthreads = 0, Counters* counters = nullptr);

}  // namespace ssdo
