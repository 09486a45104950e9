// SPDX-License-Identifier: Apache-2.0
#pragma once
// What the build can compile: SSE2 (baseline x86-64) and AVX2 kernels beside them, chosen
// at run time (the library is built for plain x86-64): GCC and Clang compile functions
// marked target("avx2") for AVX2 in a generic build. "avx2" does not include FMA, so no
// multiply-add can be contracted and every lane does the SSE2 kernel's IEEE operations in
// the same order: the same bits, whichever kernel runs (ssdo_test.cpp:
// Estimate.WideKernelsGiveTheSameBits; blur_test.cpp for the blur's row kernels).
#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#define SSDO_SSE2 1
#else
#define SSDO_SSE2 0
#endif
#if SSDO_SSE2 && (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define SSDO_AVX2 1
#define SSDO_TARGET_AVX2 __attribute__((target("avx2")))
#else
#define SSDO_AVX2 0
#endif

namespace ssdo::detail {

/// Lets (true, the default) or forbids compute() to use its AVX2 kernels. Process-wide;
/// for tests only (not thread-safe against a running compute()). Defined in
/// estimate/ssdo.cpp; the blur's row kernels follow the same switch.
void allow_wide_kernels(bool allow);

/// Whether compute() would use the AVX2 kernels now (the CPU has them and they are allowed).
bool wide_kernels_active();

}  // namespace ssdo::detail
