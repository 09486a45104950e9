// SPDX-License-Identifier: Apache-2.0
#pragma once
// Shared helpers for the unit tests: a private temp directory per test, data paths.

#include <ssdo/aov_image.h>
#include <ssdo/frame.h>

#include <cstdint>
#include <string>
#include <vector>

namespace ssdo_test {

/// A fresh, empty directory unique to the running test; removed when the object dies.
class TempDir {
public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    const std::string& path() const { return path_; }
    /// path() + "/" + name
    std::string file(const std::string& name) const { return path_ + "/" + name; }

private:
    std::string path_;
};

/// Pixels away from silhouettes: valid, and no neighbour within 2 px across a relative
/// depth step of more than 5 %. Screen space cannot know what lies behind a silhouette,
/// and references sample it differently; interiors are what the ground-truth tests compare.
std::vector<std::uint8_t> interior_mask(const ssdo::Frame& f);

/// RMSE of two interleaved `channels`-wide buffers over the pixels where `mask` is set.
double rmse(const std::vector<float>& a, const std::vector<float>& b, int channels,
            const std::vector<std::uint8_t>& mask);

/// Absolute path of a file in tests/data.
std::string data_path(const std::string& name);

/// Whether two float buffers hold the same bits (sizes included).
bool same_bits(const std::vector<float>& a, const std::vector<float>& b);

/// Every part and channel of `path` read with OIIO into an AovImage (strings, and float
/// attributes such as worldToCamera), as a host holding the image in memory would build
/// it; named `name`. Test failures on an unreadable file.
ssdo::AovImage aov_image_from_file(const std::string& path, const std::string& name);

}  // namespace ssdo_test
