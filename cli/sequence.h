// SPDX-License-Identifier: Apache-2.0
#pragma once
// Frame sequences the oiiotool way: `shot.#.exr` (# = 4 digits, or --framepadding),
// `@` (one digit each), `%04d` (printf style), and frame lists `1-100x2,120`.

#include <string>
#include <vector>

namespace ssdo_cli {

/// True when `path` contains a frame pattern (#, @ or %0Nd).
bool has_frame_pattern(const std::string& path);

/// Replaces the pattern in `path` by `frame`, padded as the pattern says (`#` pads to
/// `padding` digits). Paths without a pattern come back unchanged.
std::string expand_frame(const std::string& path, int frame, int padding);

/// Parses "1-100x2,120,200-190" (ranges, steps, single frames, descending ranges).
/// Returns false with `error` set on bad syntax or more than `max_frames` frames.
bool parse_frame_list(const std::string& text, std::vector<int>& frames, std::string& error,
                      std::size_t max_frames = 1000000);

/// The frames for which a file matching `pattern` exists on disk, ascending.
std::vector<int> scan_frames(const std::string& pattern, int padding);

}  // namespace ssdo_cli
