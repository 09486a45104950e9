// SPDX-License-Identifier: Apache-2.0
#pragma once
// The benchmarks' process CPU clock: all threads' CPU time, which other processes' load on
// a shared machine inflates far less than wall time.
#include <time.h>

namespace ssdo_bench {

/// CPU seconds used by this process so far, all threads.
inline double process_cpu_s()
{
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace ssdo_bench
