// SPDX-License-Identifier: Apache-2.0
#pragma once
// The result part's ZIP / ZIPS chunks compressed here, with libdeflate, on several
// threads (internal; used by write.cpp).
//
// OpenEXR 3.1 compresses a ZIP chunk with zlib, and zlib's deflate is most of a plain
// run's write (docs/performance.md). libdeflate writes the same format (a zlib stream of
// the chunk's bytes after EXR's byte split and delta predictor) at the same level number,
// in about half zlib's CPU time; OpenEXR itself uses it from 3.2 on. The pixels a reader
// gets are the same; the compressed bytes, and so the file size, differ a little.
//
// The chunks become an in-memory single-part OpenEXR file, opened with OpenEXR as an
// input part, which the multi-part writer copies chunk by chunk (OutputPart::copyPixels:
// OpenEXR 3.1 has no call that writes a compressed chunk into an output part).

#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>


namespace ssdo::exr {

/// One channel's values: `data[pixel * stride]`, pixels in rows over the header's data
/// window (float; a HALF channel of the header is rounded to half as Imath::half does).
struct ChannelSource {
    std::string name;
    const float* data;
    std::size_t stride;
};

/// Whether zip_part_file() writes `header`'s compression (ZIP or ZIPS on a little-endian
/// host; anything else goes through OpenEXR).
bool zip_part_supported(const Imf::Header& header);

/// A complete single-part scanline OpenEXR file, in memory: `header` (scanline, ZIP or
/// ZIPS at its zipCompressionLevel) and the chunks of `channels` (one per channel of the
/// header, found by name), compressed on `nthreads` threads. The bytes do not depend on
/// `nthreads`.
std::string zip_part_file(const Imf::Header& header, const std::vector<ChannelSource>& channels, int nthreads);

/// An OpenEXR input stream over bytes in memory (zip_part_file()'s file), which it does
/// not own; reading past the end throws.
class MemoryIStream : public Imf::IStream {
public:
    explicit MemoryIStream(const std::string& bytes) : Imf::IStream("memory"), s_(bytes) {}
    bool read(char c[], int n) override;
    std::uint64_t tellg() override { return pos_; }
    void seekg(std::uint64_t pos) override { pos_ = size_t(pos); }

private:
    const std::string& s_;
    size_t pos_ = 0;
};

}  // namespace ssdo::exr
