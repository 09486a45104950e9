// SPDX-License-Identifier: Apache-2.0
#pragma once
// Which depth-test kernels compute() runs (estimate/ssdo.cpp): the AVX2 ones when the CPU
// has AVX2, else the SSE2 ones. Both give the same bits; this switch exists so that the
// tests can prove it (ssdo_test.cpp).

namespace ssdo::detail {

/// Lets (true, the default) or forbids compute() to use its AVX2 kernels. Process-wide;
/// for tests only (not thread-safe against a running compute()).
void allow_wide_kernels(bool allow);

/// Whether compute() would use the AVX2 kernels now (the CPU has them and they are allowed).
bool wide_kernels_active();

}  // namespace ssdo::detail
