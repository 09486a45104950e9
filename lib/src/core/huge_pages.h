// SPDX-License-Identifier: Apache-2.0
#pragma once
// Frame-sized buffers on 2 MiB pages where the kernel allows it (internal).
//
// A 1080p layer is 8–25 MB. Fresh from the allocator (glibc maps blocks this big anew)
// it is thousands of 4 KiB page faults the first time it is written, each a trip into the
// kernel, and as many TLB entries when it is read across. Transparent huge pages asked for
// before that first write (madvise: a hint; a kernel with THP off, or without free 2 MiB
// pages, gives 4 KiB ones and the same values) make it a dozen faults. compute()'s layers,
// the blur's copies and the beauty use it, as the packed texels did before (ssdo.cpp).
// Measured against the same build without it (tests/bench/ab_builds.sh, ssdo_bench
// medians of 15 calls, 1080p, 2 cores): cornell AO −2 %, + direct −4 %, all effects −6 %,
// all under a map −8 %; spheres within ±1.5 %; `ssdo in.exr -o out.exr` −1.7 % wall
// (5 alternating runs). Not used for the frame read_frame fills: tried, its CPU time
// grew 3.5 % (ssdo_bench_file, 3 alternating runs), more than compute() gained by it.

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace ssdo {
namespace detail {

/// Hints that the whole 2 MiB pages inside [p, p + bytes) be backed by huge pages.
inline void advise_huge_pages(void* p, std::size_t bytes)
{
#if defined(MADV_HUGEPAGE)
    constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
    const std::uintptr_t b = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
    const std::uintptr_t e = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
    if (e > b)
        madvise(reinterpret_cast<void*>(b), e - b, MADV_HUGEPAGE);
#else
    (void)p, (void)bytes;
#endif
}

/// v = n copies of value, in storage allocated and hinted before it is first written.
template <class T>
void assign_huge(std::vector<T>& v, std::size_t n, const T& value)
{
    std::vector<T> fresh;
    fresh.reserve(n);
    advise_huge_pages(fresh.data(), n * sizeof(T));
    fresh.assign(n, value);
    v.swap(fresh);
}

/// A copy of src, in storage allocated and hinted before it is first written.
template <class T>
std::vector<T> copy_huge(const std::vector<T>& src)
{
    std::vector<T> v;
    v.reserve(src.size());
    advise_huge_pages(v.data(), src.size() * sizeof(T));
    v.assign(src.begin(), src.end());
    return v;
}

}  // namespace detail
}  // namespace ssdo
