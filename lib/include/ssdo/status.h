// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file status.h
/// The one error model of libssdo.
///
/// Every public call that can fail returns a Status. A Status is either ok or
/// carries a human-readable message that names the file, the channel and what is
/// wrong ("in.exr: channel 'N.Z' missing"). No exception thrown by OpenImageIO,
/// OpenColorIO, Embree or the C++ runtime ever crosses the public boundary: they
/// are caught there and become a Status. The library never prints and never exits.

#include <string>
#include <utility>

namespace ssdo {

/// Result of a fallible call: ok, or an error with a message.
class Status {
public:
    /// A successful status.
    Status() = default;
    /// The successful status, spelled out.
    static Status OK() { return Status(); }
    /// A failed status with a message (must not be empty).
    static Status Error(std::string message)
    {
        Status s;
        s.ok_ = false;
        s.message_ = message.empty() ? std::string("unknown error") : std::move(message);
        return s;
    }
    /// True when the call succeeded.
    bool ok() const { return ok_; }
    /// True when the call succeeded.
    explicit operator bool() const { return ok_; }
    /// The error message ("" when ok).
    const std::string& message() const { return message_; }
    /// Returns a copy whose message is prefixed with `context + ": "` (no-op when ok).
    Status with_context(const std::string& context) const
    {
        if (ok_ || context.empty())
            return *this;
        return Error(context + ": " + message_);
    }

private:
    bool ok_ = true;
    std::string message_;
};

}  // namespace ssdo
