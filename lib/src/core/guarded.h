// SPDX-License-Identifier: Apache-2.0
#pragma once
// The library's exception boundary. OIIO, OpenEXR, OCIO, Embree and the standard library
// may throw (bad_alloc on a huge but allowed buffer, Imath and plugin exceptions); no
// exception crosses ssdo's public API (status.h), so every public entry point that can
// meet one runs its body through guarded().

#include <ssdo/status.h>

#include <exception>
#include <new>
#include <string>

namespace ssdo::detail {

/// Runs `f` (returning Status) and turns an exception into an error Status:
/// "CONTEXT: out of memory while DOING", "CONTEXT: DOING failed: WHAT", or
/// "CONTEXT: DOING failed (unknown exception)". An empty `context` drops the prefix.
template <class F>
Status guarded(const std::string& context, const char* doing, F&& f)
{
    const std::string prefix = context.empty() ? std::string() : context + ": ";
    try {
        return f();
    } catch (const std::bad_alloc&) {
        return Status::Error(prefix + "out of memory while " + doing);
    } catch (const std::exception& e) {
        return Status::Error(prefix + doing + " failed: " + e.what());
    } catch (...) {
        return Status::Error(prefix + doing + " failed (unknown exception)");
    }
}

}  // namespace ssdo::detail
