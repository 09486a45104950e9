// SPDX-License-Identifier: Apache-2.0
#pragma once
// The small Embree helpers every Embree user of the library (peel, scene) shares. Embree
// reports errors through its device, not by throwing: embree_status() is the one
// translation of a device error into a Status.

#if SSDO_WITH_EMBREE
#include <ssdo/status.h>

#include <embree3/rtcore.h>

#include <string>

namespace ssdo::detail {

inline const char* embree_error_name(RTCError e)
{
    switch (e) {
    case RTC_ERROR_NONE: return "no error";
    case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
    case RTC_ERROR_CANCELLED: return "cancelled";
    default: return "unknown error";
    }
}

/// OK when `device` has no pending error; else "embree: WHAT: <error>".
inline Status embree_status(RTCDevice device, const char* what)
{
    const RTCError e = rtcGetDeviceError(device);
    if (e == RTC_ERROR_NONE)
        return Status::OK();
    return Status::Error(std::string("embree: ") + what + ": " + embree_error_name(e));
}

/// Fills a ray for rtcOccluded1 / rtcIntersect1: origin, direction, [tnear, tfar], every
/// mask bit, no motion blur.
inline void set_ray(RTCRay& ray, const float org[3], const float dir[3], float tnear, float tfar)
{
    ray.org_x = org[0], ray.org_y = org[1], ray.org_z = org[2];
    ray.dir_x = dir[0], ray.dir_y = dir[1], ray.dir_z = dir[2];
    ray.tnear = tnear;
    ray.tfar = tfar;
    ray.time = 0;
    ray.mask = 0xFFFFFFFFu;
    ray.id = 0;
    ray.flags = 0;
}

}  // namespace ssdo::detail
#endif
