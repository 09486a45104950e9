// SPDX-License-Identifier: Apache-2.0
#include <ssdo/settings.h>

#include <cmath>
#include <sstream>

namespace ssdo {

Status parse_effects(const std::string& text, unsigned& effects)
{
    unsigned out = 0;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (item == "ao" || item == "ssao")
            out |= kEffectAO;
        else if (item == "direct")
            out |= kEffectDirect;
        else if (item == "indirect" || item == "bounce")
            out |= kEffectIndirect;
        else if (item == "all")
            out |= kEffectAll;
        else
            return Status::Error("unknown effect '" + item + "' (valid: ao, direct, indirect, all)");
    }
    if (!out)
        return Status::Error("no effect named in '" + text + "'");
    effects = out;
    return Status::OK();
}

std::string format_effects(unsigned effects)
{
    std::string s;
    auto add = [&](const char* n) { s += (s.empty() ? "" : ","); s += n; };
    if (effects & kEffectAO) add("ao");
    if (effects & kEffectDirect) add("direct");
    if (effects & kEffectIndirect) add("indirect");
    return s.empty() ? "none" : s;
}

namespace {
template <class T>
bool in_range(T v, T lo, T hi)
{
    return std::isfinite(double(v)) && v >= lo && v <= hi;
}
std::string range_error(const char* field, double v, const char* range)
{
    std::ostringstream os;
    os << "setting '" << field << "' = " << v << " is outside its range " << range;
    return os.str();
}
}  // namespace

Status Settings::validate() const
{
    if (!(std::isfinite(radius) && radius > 0 && radius <= 1e30f))
        return Status::Error(range_error("radius", radius, "(0, 1e30]"));
    if (!in_range(samples, 1, 4096))
        return Status::Error(range_error("samples", samples, "[1, 4096]"));
    if (!in_range(interleave, 1, 8))
        return Status::Error(range_error("interleave", interleave, "[1, 8]"));
    if (!in_range(line_steps, 1, 64))
        return Status::Error(range_error("line_steps", line_steps, "[1, 64]"));
    if (!in_range(blur_radius, 0, 16))
        return Status::Error(range_error("blur_radius", blur_radius, "[0, 16]"));
    if (!(std::isfinite(blur_depth_tolerance) && blur_depth_tolerance > 0 && blur_depth_tolerance <= 1))
        return Status::Error(range_error("blur_depth_tolerance", blur_depth_tolerance, "(0, 1]"));
    if (!in_range(bias, 0.0f, 1.0f))
        return Status::Error(range_error("bias", bias, "[0, 1]"));
    if (!in_range(range_check, 0.1f, 1e6f))
        return Status::Error(range_error("range_check", range_check, "[0.1, 1e6]"));
    if (!in_range(thickness, 0.0f, 1e30f))
        return Status::Error(range_error("thickness", thickness, "0 (auto) or (0, 1e30]"));
    if (sender_mode == SenderArea::Fixed && !(std::isfinite(sender_area) && sender_area > 0 && sender_area <= 1e30f))
        return Status::Error(range_error("sender_area", sender_area, "(0, 1e30]"));
    if ((effects & kEffectAll) == 0 || (effects & ~unsigned(kEffectAll)) != 0)
        return Status::Error("setting 'effects' names no known effect");
    return Status::OK();
}

float Settings::effective_sender_area() const
{
    if (sender_mode == SenderArea::Auto)
        return 0.0f;
    if (sender_mode == SenderArea::Fixed)
        return sender_area;
    // The paper's choice (Ritschel et al. 2009, sec. 3.2): the disk of radius r_max is
    // shared by the N senders of one pixel.
    return float(3.14159265358979323846 * double(radius) * double(radius) / samples_per_pixel());
}

std::string Settings::to_string() const
{
    std::ostringstream os;
    os << "estimator="
       << (estimator == Estimator::SSDO ? "ssdo" : estimator == Estimator::GTAO ? "gtao" : "bitmask")
       << " effects=" << format_effects(effects) << " radius=" << radius << " samples=" << samples
       << " interleave=" << interleave << " line_steps=" << line_steps << " blur=" << (blur ? 1 : 0)
       << " blur_radius=" << blur_radius << " blur_depth_tolerance=" << blur_depth_tolerance
       << " bias=" << bias << " range_check=" << range_check
       << " thickness=";
    if (thickness > 0)
        os << thickness;
    else
        os << "auto";
    os << " sender_area="
       << (sender_mode == SenderArea::Auto ? std::string("auto")
                                           : sender_mode == SenderArea::Paper ? std::string("paper")
                                                                              : std::to_string(sender_area))
       << " multibounce=" << (multibounce ? 1 : 0) << " bent_normals=" << (bent_normals ? 1 : 0)
       << " beauty_include_direct=" << (beauty_include_direct ? 1 : 0) << " seed=" << seed;
    return os.str();
}

}  // namespace ssdo
