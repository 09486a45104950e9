// SPDX-License-Identifier: Apache-2.0
#pragma once
// Which kernels compute() runs (estimate/ssdo.cpp's depth tests, filter/blur.cpp's rows):
// the AVX2 ones when the CPU has AVX2, else the SSE2 ones. Both give the same bits; this
// switch exists so that the tests can prove it (ssdo_test.cpp, blur_test.cpp). The macros
// and the switch live in core/simd.h, which the blur includes without estimate/.

#include "core/simd.h"
