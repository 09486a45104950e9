// SPDX-License-Identifier: Apache-2.0
#include <ssdo/plan.h>

#include "core/compose.h"

#include <sstream>

namespace ssdo {

namespace {
// True when any foreground pixel has a non-zero value in a 3-channel buffer.
bool any_nonzero(const Frame& f, const std::vector<float>& buf)
{
    if (buf.empty())
        return false;
    for (size_t i = 0; i < f.pixels(); ++i)
        if (f.valid[i] && (buf[3 * i] > 0 || buf[3 * i + 1] > 0 || buf[3 * i + 2] > 0))
            return true;
    return false;
}
}  // namespace

Status make_plan(Plan& dst, const Frame& frame, const Environment& env, const Settings& s)
{
    if (Status st = s.validate(); !st)
        return st;
    if (Status st = frame.validate(); !st)
        return st;
    Plan p;
    p.pixels_total = frame.pixels();
    for (auto v : frame.valid)
        p.pixels_foreground += v ? 1 : 0;
    const std::uint64_t spp = std::uint64_t(s.samples_per_pixel());

    // Rule: sky, background and alpha-0 pixels are not estimated (Frame::valid).
    // Rule: AO needs only position and normal, which every Frame has.
    if (s.effects & kEffectAO) {
        p.effects |= kEffectAO;
        p.steps.push_back({"ao", true, "depth-buffer visibility, " + std::to_string(spp) + " directions × " +
                                           std::to_string(s.line_steps) + " steps per pixel"});
    } else {
        p.steps.push_back({"ao", false, "not requested"});
    }

    // Rule: a constant environment turns directional occlusion into AO × L — no
    // per-sample look-ups (compute() takes this path; the result equals the full path).
    p.constant_environment = env.is_constant();
    if (s.effects & kEffectDirect) {
        float m[3];
        env.mean(m);
        if (m[0] <= 0 && m[1] <= 0 && m[2] <= 0 && p.constant_environment) {
            p.zero_effects |= kEffectDirect;
            p.steps.push_back({"direct", false, "the environment is black: written as zero, not estimated"});
        } else {
            p.effects |= kEffectDirect;
            p.steps.push_back({"direct", true,
                               p.constant_environment
                                   ? "constant environment: AO × L, no look-ups"
                                   : "environment map: its cosine-weighted mean about the normal, less the occluded "
                                     "directions' look-ups (pre-filtered to 2π/N)"});
        }
    } else {
        p.steps.push_back({"direct", false, "not requested"});
    }

    // Rule: no bounce without the senders' direct light, or when it is zero everywhere
    // in the foreground (nothing to bounce).
    if (s.effects & kEffectIndirect) {
        if (s.estimator != Settings::Estimator::SSDO)
            p.steps.push_back({"indirect", false, "the horizon estimators (gtao, bitmask) compute AO and direct only"});
        else if (frame.direct.empty())
            p.steps.push_back({"indirect", false, "no direct-light AOV to bounce"});
        else if (!any_nonzero(frame, frame.direct)) {
            p.zero_effects |= kEffectIndirect;
            p.steps.push_back(
                {"indirect", false, "the direct-light AOV is zero in the foreground: written as zero, not estimated"});
        } else {
            p.effects |= kEffectIndirect;
            p.steps.push_back({"indirect", true, "one bounce from occluding pixels' direct radiance"});
        }
    } else {
        p.steps.push_back({"indirect", false, "not requested"});
    }

    // Rule: the beauty needs albedo and some light to multiply it with.
    p.beauty = !frame.albedo.empty() && (p.effects & (kEffectDirect | kEffectIndirect));
    // A beauty whose light layers are all known zeros is albedo × 0 (fill_planned_zeros).
    const bool zero_light = (p.zero_effects & (kEffectDirect | kEffectIndirect)) != 0;
    p.steps.push_back({"beauty", p.beauty,
                       p.beauty                                                        ? "albedo × (direct + indirect)"
                       : !(p.effects & (kEffectDirect | kEffectIndirect)) && !zero_light ? "no light layer runs"
                       : frame.albedo.empty()                                          ? "no albedo AOV"
                                                  : "the light layers are zero: written as albedo × 0"});

    if (!(p.effects & s.effects) && !(p.zero_effects & s.effects)) {
        std::string why;
        for (const PlanStep& st : p.steps)
            if (st.effect != "beauty" && st.how != "not requested")
                why += (why.empty() ? "" : "; ") + st.effect + ": " + st.how;
        return Status::Error("none of the requested effects (" + format_effects(s.effects) +
                             ") can run on this frame: " + why);
    }
    // Something must be estimated for direct/indirect even when AO is not written.
    const bool estimate = (p.effects & kEffectAll) != 0;
    p.estimated_samples = estimate ? p.pixels_foreground * spp : 0;
    p.estimated_depth_tests = p.estimated_samples * std::uint64_t(s.line_steps);
    // Under a map: one look-up of the irradiance table a foreground pixel, and one a
    // direction that turns out occluded (at most all of them).
    p.estimated_env_lookups =
        (p.effects & kEffectDirect) && !p.constant_environment ? p.estimated_samples + p.pixels_foreground : 0;
    dst = std::move(p);
    return Status::OK();
}

unsigned plan_read_roles(const Settings& s)
{
    const bool light = (s.effects & (kEffectDirect | kEffectIndirect)) != 0;
    unsigned roles = 0;
    // Rule: the albedo is read only for SSDO_beauty (composed when a light layer runs) and
    // the multibounce fit; `--effects ao` reads neither albedo nor direct light.
    if (light || s.multibounce)
        roles |= kReadAlbedo;
    // Rule: the direct light is read only for the bounce's senders (the SSDO estimator's
    // indirect) and for adding it to the beauty.
    if (((s.effects & kEffectIndirect) && s.estimator == Settings::Estimator::SSDO) ||
        (light && s.beauty_include_direct))
        roles |= kReadDirect;
    return roles;
}

std::string format_counters(const Counters& c)
{
    std::ostringstream os;
    os << "actual cost: " << c.samples << " samples, " << c.depth_tests << " depth tests, " << c.env_lookups
       << " environment look-ups, " << c.rays << " rays; " << c.pixels_estimated << " of " << c.pixels_total
       << " pixels estimated, " << c.tiles_skipped << " open tiles (" << c.pixels_skipped
       << " foreground pixels) skipped without sampling";
    return os.str();
}

std::string Plan::summary() const
{
    std::ostringstream os;
    for (const PlanStep& st : steps)
        os << (st.run ? "run " : "skip ") << st.effect << " (" << st.how << "); ";
    os << pixels_foreground << " of " << pixels_total << " pixels; estimated " << estimated_samples << " samples, "
       << estimated_depth_tests << " depth tests, " << estimated_env_lookups << " environment look-ups";
    return os.str();
}

std::string Plan::to_string() const
{
    std::ostringstream os;
    os << "plan:\n";
    for (const PlanStep& st : steps)
        os << "  " << (st.run ? "run  " : "skip ") << st.effect << ": " << st.how << "\n";
    os << "  pixels: " << pixels_foreground << " of " << pixels_total
       << " in the foreground (the rest is background: never estimated)\n";
    os << "  estimated cost: " << estimated_samples << " samples, " << estimated_depth_tests << " depth tests, "
       << estimated_env_lookups << " environment look-ups (at most: open tiles, where no occluder can lie within "
          "the radius, are not sampled)\n";
    return os.str();
}

void fill_planned_zeros(Result& r, const Frame& f, const Plan& p, const Settings& s)
{
    const size_t n = f.pixels();
    r.width = f.width;
    r.height = f.height;
    const unsigned zero = p.zero_effects & s.effects;
    if ((zero & kEffectDirect) && r.direct.empty())
        r.direct.assign(3 * n, 0.0f);
    if ((zero & kEffectIndirect) && r.indirect.empty())
        r.indirect.assign(3 * n, 0.0f);
    // compute() composes the beauty whenever a light layer runs; here only the case where
    // none ran is left: albedo × (0 + 0), plus the renderer's direct light when asked —
    // exactly what compute()'s compose step makes of zero light layers.
    if (zero && r.beauty.empty() && !f.albedo.empty())
        r.beauty = detail::compose_beauty(f, {}, {}, s.beauty_include_direct);
}

Status run_plan(Result& dst, const Plan& plan, const Frame& frame, const Environment& env, const Settings& settings,
                const Occluders* occluders, int nthreads, Counters* counters)
{
    Result r;
    if (counters) {
        *counters = Counters{};
        counters->pixels_total = frame.pixels();
    }
    if (plan.effects) {
        Settings planned = settings;
        planned.effects = plan.effects;
        if (Status st = occluders ? compute(r, frame, env, planned, *occluders, nthreads, counters)
                                  : compute(r, frame, env, planned, nthreads, counters);
            !st)
            return st;
    }
    fill_planned_zeros(r, frame, plan, settings);
    dst = std::move(r);
    return Status::OK();
}

Status compute_planned(Result& dst, Plan& plan, const Frame& frame, const Environment& env, const Settings& settings,
                       int nthreads, Counters* counters)
{
    if (Status st = make_plan(plan, frame, env, settings); !st)
        return st;
    return run_plan(dst, plan, frame, env, settings, nullptr, nthreads, counters);
}

}  // namespace ssdo
