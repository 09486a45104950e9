#!/usr/bin/env bash
# Builds ssdo with AddressSanitizer + UndefinedBehaviorSanitizer (-DSSDO_SANITIZE=ON, our
# targets only) into ${SANITIZE_BUILD_DIR:-../build-asan} and runs the ctest suite under it.
#   scripts/sanitize.sh [extra ctest args]
# Kept lean for CI (.ci/run, 2 cores, the whole CI under 30 min; from scratch this script
# took 18 min wall, 11 min CPU, on a 2-core machine shared with other builds): plugins and benchmarks are not built (-O1 -g1), and skipped are the tests that
# only re-check packaging (the consumer find_package test), depend on timing that a 3x
# slowdown changes (the killed-run resume test), or are accuracy sweeps with many samples
# over code the shorter tests already run under the sanitizers (the pillars peel
# comparison, the built-in scenes against Embree, the many-samples corner, the thickness
# model's plank and convergence sweeps: the other Thickness tests run its code), and the benchmarks'
# smoke runs (their drivers are benchmarks, not built here). Any sanitizer
# report fails the test it happens in: UBSan halts on the first error, ASan always does.
# Leaks: LeakSanitizer runs, with suppressions only for one-time static allocations inside
# OIIO / OCIO / OpenEXR / TBB / Embree (tests/fuzz/lsan.supp) — never for ssdo's own code.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=$PWD
B=${SANITIZE_BUILD_DIR:-$SRC/../build-asan}
# A build tree configured from another checkout (a second clone beside this one) is
# configured afresh: CMake refuses a cache made for another source directory.
if [ -f "$B/CMakeCache.txt" ] && ! grep -qxF "CMAKE_HOME_DIRECTORY:INTERNAL=$SRC" "$B/CMakeCache.txt"; then
  rm -rf "$B/CMakeCache.txt" "$B/CMakeFiles"
fi
# -O1 -g1: a third of the compile time of -O2 -g under the sanitizers, line numbers kept.
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DSSDO_SANITIZE=ON -DSSDO_BUILD_PLUGINS=OFF \
  -DSSDO_BUILD_TESTS=ON >/dev/null
# Everything the tests run: the unit and hard-case binaries and the CLI (no benchmarks).
targets=(ssdo ssdo_cli ssdo_tests ssdo_hardcases)
cmake --build "$B" -j "$(nproc)" --target "${targets[@]}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:detect_odr_violation=0:check_initialization_order=1:strict_init_order=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$SRC/tests/fuzz/lsan.supp:print_suppressions=0}
# Python (the CLI tests' checks) is not instrumented: the ASan runtime must not be in it.
unset LD_PRELOAD

skip='^(consumer_find_package|cli\.killed_run_resumes_with_skip_existing|Peel\.PillarsLayersAndMeshAgainstReference'
skip+='|GroundTruth\.BuiltinScenesAgainstEmbreeReference|Estimate\.CornerMatchesClosedFormWithManySamples'
skip+='|Thickness\.ConvergesWithSamplesAndSteps|Thickness\.ThinPlankMatchesItsClosedForm'  # 60 s, 43 s here
skip+='|bench\.accuracy_sweep_smoke|bench\.end_to_end_smoke)$'  # benchmark drivers, not built here
ctest --test-dir "$B" --output-on-failure -j "$(nproc)" -E "$skip" --timeout 900 "$@"
