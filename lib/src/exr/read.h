// SPDX-License-Identifier: Apache-2.0
#pragma once
// Reading an image file (OpenEXR, or anything OpenImageIO opens) into an AovImage
// (internal): the headers first, then only the channels asked for, in strips of rows.
//
// Order of work, so that a lying or broken file costs nothing: the headers are walked
// (check.h) before OpenEXR believes a size, every part's channel count is checked
// against the limit, and pixels are read only for the channels named. Each read is
// checked (OIIO 2.4 can return zeros for a truncated part when its errors are not looked
// at), and the last strip of every read is done before any window-sized plane exists: a
// file that declares a huge window but holds a few rows fails on its missing data, not
// by allocating gigabytes for rows that are not there.

#include <ssdo/io.h>

#include <OpenImageIO/oiioversion.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace OIIO_NAMESPACE {
class ImageInput;
}

namespace ssdo::exr {

/// OpenImageIO's ImageInput for `path` (nullptr on failure: OIIO::geterror() says why),
/// through OIIO's OpenEXR-core reader for an EXR file (bit-identical pixels, less CPU)
/// when `core_ok`: check_exr_headers found nothing that OIIO 2.4.7's core reader divides
/// by zero on (a table pointing into the headers, a scanline part with a tiles attribute:
/// tests/fuzz/regressions).
std::unique_ptr<OIIO::ImageInput> open_input(const std::string& path, bool core_ok);

/// Channels [first, last) of one part, read in one call.
struct ChannelRun {
    std::size_t part;
    int first, last;
};

/// The runs of `needed` (per part, sorted and unique channel indices): a gap of one or
/// two unused channels inside a run is read through rather than paying another decode of
/// the whole part. What `AovReport::channels_read` lists.
std::vector<ChannelRun> channel_runs(const std::vector<std::vector<int>>& needed);

/// An open file being read into an AovImage.
class AovFile {
public:
    AovFile();
    ~AovFile();
    /// Checks the headers of `path`, opens it and fills `dst` (name and parts, no planes).
    /// Refuses a part with more than `opt.max_channels` channels.
    Status open(AovImage& dst, const std::string& path, const ReadOptions& opt);
    /// Reads the channels `needed` (per part, as for channel_runs) into the planes of
    /// `dst` (as open() filled it), over the part's data window, on `nthreads` threads
    /// for the copies. The windows were checked by the caller (not empty, within limits).
    Status read(AovImage& dst, const std::vector<std::vector<int>>& needed, int nthreads);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace ssdo::exr
