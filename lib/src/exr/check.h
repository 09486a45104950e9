// SPDX-License-Identifier: Apache-2.0
#pragma once
// A walk over an OpenEXR file's headers before OpenImageIO / OpenEXR see it (internal).
//
// OpenEXR 3.1 believes what a header declares: it allocates a string attribute's declared
// size, a preview's width × height, a string vector's element sizes, an offset table's
// chunk count, and reads a fixed-size attribute or a channel list without checking the
// declared size (so a lying size shifts every attribute after it) — all before it finds
// out that the file cannot hold them. check_exr_headers() reads the headers itself, with
// every size checked against the bytes the file has, and refuses what OpenEXR would
// follow into a huge allocation or a misparse.

#include <ssdo/io.h>
#include <ssdo/status.h>

#include <string>

namespace ssdo {
namespace io {

/// Checks the headers of `path` when it is an OpenEXR file (magic 0x762f3101; any other
/// file, or one that cannot be opened, passes: the reader reports those). Single- and
/// multi-part, scanline, tiled (one level, mipmap, ripmap) and deep parts. Refused, with
/// "PATH: what is wrong":
/// - a header that ends before the file's headers do, an unknown format version or flag;
/// - an attribute whose declared size is negative or larger than the rest of the file, a
///   fixed-size attribute (box2i, v3f, m44d, int, compression, tiledesc, ...) whose size
///   disagrees with its type, a channel list whose entries do not end exactly at its
///   declared size, a preview / string vector / float vector whose content disagrees with
///   its declared size, an attribute name longer than 255 characters;
/// - a data or display window that is empty, inverted or beyond ±2^30 (OpenEXR's bound);
///   a data window over `opt.max_pixels`; a chunk over `opt.max_pixels` (a tile, or the
///   compression's lines per chunk × the window's width: OpenEXR buffers whole chunks); an
///   unknown compression, part type, level or rounding mode; a single-part type attribute
///   that disagrees with the version field;
/// - a chunkCount that disagrees with the data window, compression and tiling, and an
///   offset table (every part's chunk count × 8 bytes) that the file is too short to hold.
/// Reads only the headers (streamed, never more than a channel entry or a small value at
/// once), so its cost does not depend on what the header declares.
/// With `core_ok`, also whether OIIO 2.4.7's OpenEXR-core reader may read the file: every
/// chunk offset of the tables points past them and inside the file, and no scanline part
/// carries a tiles attribute (false for another format, a refusal, a damaged or incomplete
/// table, which OpenEXR's classic reader rebuilds, or that stray attribute, which it
/// ignores; the core reader divides by zero on both: read.cpp then keeps to the classic one).
Status check_exr_headers(const std::string& path, const ReadOptions& opt, bool* core_ok = nullptr);

/// Whether `path` opens and starts with OpenEXR's magic number (76 2f 31 01).
bool is_exr_file(const std::string& path);

}  // namespace io
}  // namespace ssdo
