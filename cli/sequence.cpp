// SPDX-License-Identifier: Apache-2.0
#include "sequence.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>

namespace ssdo_cli {

namespace {

// Where the pattern is and how many digits it asks for.
struct PatternSpan {
    std::size_t begin = std::string::npos, end = 0;
    int digits = 0;     // from the pattern itself (@@@, %04d)
    bool hash = false;  // '#' (its width comes from --framepadding)
};

PatternSpan find_pattern(const std::string& path)
{
    PatternSpan p;
    // Only the file name may hold the pattern (a '#' in a folder name is a folder name).
    std::size_t name_at = path.find_last_of('/');
    name_at = name_at == std::string::npos ? 0 : name_at + 1;
    static const std::regex printf_re("%0?([0-9]*)d");
    std::smatch m;
    std::string name = path.substr(name_at);
    if (std::regex_search(name, m, printf_re)) {
        p.begin = name_at + std::size_t(m.position(0));
        p.end = p.begin + std::size_t(m.length(0));
        p.digits = m[1].length() ? std::atoi(m[1].str().c_str()) : 1;
        return p;
    }
    std::size_t h = name.find_first_of("#@");
    if (h == std::string::npos)
        return p;
    char c = name[h];
    std::size_t e = h;
    while (e < name.size() && name[e] == c)
        ++e;
    p.begin = name_at + h;
    p.end = name_at + e;
    p.hash = c == '#';
    // '#' stands for a padded number: '#' alone is --framepadding digits (default 4),
    // '##' etc. are that many blocks of 4 as in oiiotool; '@' is one digit each.
    p.digits = p.hash ? int(e - h) : int(e - h);
    return p;
}

}  // namespace

bool has_frame_pattern(const std::string& path)
{
    return find_pattern(path).begin != std::string::npos;
}

std::string expand_frame(const std::string& path, int frame, int padding)
{
    PatternSpan p = find_pattern(path);
    if (p.begin == std::string::npos)
        return path;
    int width = std::clamp(p.hash ? (p.digits == 1 ? padding : 4 * p.digits) : p.digits, 1, 20);
    char buf[64];
    if (frame < 0)
        std::snprintf(buf, sizeof buf, "-%0*d", std::max(0, width - 1), -frame);
    else
        std::snprintf(buf, sizeof buf, "%0*d", width, frame);
    return path.substr(0, p.begin) + buf + path.substr(p.end);
}

bool parse_frame_list(const std::string& text, std::vector<int>& frames, std::string& error, std::size_t max_frames)
{
    frames.clear();
    std::stringstream ss(text);
    std::string item;
    static const std::regex range_re(R"(^(-?[0-9]+)(?:-(-?[0-9]+)(?:x([0-9]+))?)?$)");
    while (std::getline(ss, item, ',')) {
        std::smatch m;
        if (!std::regex_match(item, m, range_re)) {
            error = "bad frame range '" + item + "' in --frames (expected e.g. 1-100x2,120)";
            return false;
        }
        long a = std::strtol(m[1].str().c_str(), nullptr, 10);
        long b = m[2].matched ? std::strtol(m[2].str().c_str(), nullptr, 10) : a;
        long step = m[3].matched ? std::strtol(m[3].str().c_str(), nullptr, 10) : 1;
        if (step <= 0 || std::labs(a) > 100000000L || std::labs(b) > 100000000L) {
            error = "bad frame range '" + item + "' in --frames";
            return false;
        }
        long dir = b >= a ? 1 : -1;
        for (long f = a; dir > 0 ? f <= b : f >= b; f += dir * step) {
            frames.push_back(int(f));
            if (frames.size() > max_frames) {
                error = "--frames names more than " + std::to_string(max_frames) + " frames";
                return false;
            }
        }
    }
    if (frames.empty()) {
        error = "--frames names no frame";
        return false;
    }
    return true;
}

std::vector<int> scan_frames(const std::string& pattern, int padding)
{
    namespace fs = std::filesystem;
    std::vector<int> out;
    PatternSpan p = find_pattern(pattern);
    if (p.begin == std::string::npos)
        return out;
    fs::path dir = fs::path(pattern).parent_path();
    if (dir.empty())
        dir = ".";
    std::string name = fs::path(pattern).filename().string();
    std::size_t name_at = pattern.size() - name.size();
    std::string prefix = pattern.substr(name_at, p.begin - name_at), suffix = pattern.substr(p.end);
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        std::string f = e.path().filename().string();
        if (f.size() <= prefix.size() + suffix.size() || f.compare(0, prefix.size(), prefix) != 0 ||
            f.compare(f.size() - suffix.size(), suffix.size(), suffix) != 0)
            continue;
        std::string num = f.substr(prefix.size(), f.size() - prefix.size() - suffix.size());
        if (num.empty() || num.find_first_not_of("-0123456789") != std::string::npos)
            continue;
        int frame = std::atoi(num.c_str());
        // Only names the pattern would produce (right padding) belong to the sequence.
        if (fs::path(expand_frame(pattern, frame, padding)).filename().string() == f)
            out.push_back(frame);
    }
    std::sort(out.begin(), out.end());
    return out;
}

}  // namespace ssdo_cli
