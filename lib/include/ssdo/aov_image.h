// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file aov_image.h
/// An image of renderer AOVs held in memory, as plain data: what map_frame() (io.h) maps
/// into a Frame without a file. The caller owns the memory; nothing here refers to
/// OpenImageIO or OpenEXR types.

#include <string>
#include <vector>

namespace ssdo {

/// One header attribute of a part.
struct AovAttribute {
    enum class Kind { String, Int, Float, Double, Other };
    std::string name;             ///< "worldToCamera", "Software", ...
    Kind kind = Kind::Other;      ///< the stored type (a matrix is Float or Double)
    std::string text;             ///< the value of a String attribute (one string)
    std::vector<double> numbers;  ///< the values of an Int, Float or Double attribute, in
                                  ///< storage order (a 4×4 matrix: 16, row after row)
};

/// One part (subimage) of an image: its windows, channels, header and pixels.
struct AovPart {
    std::string name;  ///< part name ("" if none), as named in messages and --aov
    /// Data window (the pixels held) and display window, in pixels.
    int x = 0, y = 0, width = 0, height = 0;
    int full_x = 0, full_y = 0, full_width = 0, full_height = 0;
    int depth = 1;      ///< > 1: a volume, which is refused
    bool deep = false;  ///< deep samples: never mapped as a flat AOV
    std::vector<std::string> channels;      ///< full channel names ("N.X", "Z", ...)
    std::vector<AovAttribute> attributes;
    /// One plane per channel, width × height floats over the data window, rows top first;
    /// or empty. A channel the mapping needs must have its plane; the others may be empty.
    std::vector<std::vector<float>> planes;
};

/// The AOVs of one frame.
struct AovImage {
    std::string name;  ///< what messages call the image (a file name, "<ImageBuf>")
    std::vector<AovPart> parts;
};

}  // namespace ssdo
