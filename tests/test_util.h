// SPDX-License-Identifier: Apache-2.0
#pragma once
// Shared helpers for the unit tests: a private temp directory per test, data paths.

#include <string>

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

/// Absolute path of a file in tests/data.
std::string data_path(const std::string& name);

}  // namespace ssdo_test
