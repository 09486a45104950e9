// SPDX-License-Identifier: Apache-2.0
#pragma once
// OpenImageIO's error after a failed call, for messages (internal): the input's own, else
// the global one, trailing newlines dropped, never empty.

#include <OpenImageIO/imageio.h>

#include <string>

namespace ssdo::exr {

inline std::string oiio_error(OIIO::ImageInput* in)
{
    std::string e = in ? in->geterror() : std::string();
    if (e.empty())
        e = OIIO::geterror();
    while (!e.empty() && (e.back() == '\n' || e.back() == ' '))
        e.pop_back();
    return e.empty() ? std::string("unknown OpenImageIO error") : e;
}

}  // namespace ssdo::exr
