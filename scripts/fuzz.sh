#!/usr/bin/env bash
# Fuzzes read_frame → compute with libFuzzer for SECONDS (default 60).
#   scripts/fuzz.sh [SECONDS]
# Builds with clang (-DSSDO_FUZZ=ON: ssdo instrumented with fuzzer + ASan + UBSan; OIIO /
# OpenEXR are the uninstrumented Debian builds) into ${FUZZ_BUILD_DIR:-../build-fuzz},
# generates a seed corpus (built-in scenes through the CLI, the Cycles fixture cropped
# small, re-encoded with every EXR compression, tiled, half, multi-part, deep, MIP-mapped),
# runs the fuzzer, and prints how many executions ran clean. Findings land in
# $FUZZ_BUILD_DIR/artifacts/; a finding worth keeping goes to tests/fuzz/regressions/,
# replayed here before every run (and by ctest in a fuzz build). The corpus stays in
# $FUZZ_BUILD_DIR/corpus and grows from run to run. Long run: tests/fuzz/README.md.
# Exit status: 0 clean, 1 the fuzzer found something (or a regression came back).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_TO_RUN=${1:-60}
SRC=$PWD
B=${FUZZ_BUILD_DIR:-$SRC/../build-fuzz}
CXX_CLANG=${CXX_CLANG:-}
if [ -z "$CXX_CLANG" ]; then
  for c in clang++-14 clang++-15 clang++-16 clang++; do
    if command -v "$c" >/dev/null 2>&1; then CXX_CLANG=$c; break; fi
  done
fi
if [ -z "$CXX_CLANG" ] || ! echo 'int main(){}' | "$CXX_CLANG" -x c++ -fsanitize=fuzzer-no-link -c -o /dev/null - 2>/dev/null; then
  echo "fuzz: clang with libFuzzer is needed: apt-get install -y clang-14 libclang-rt-14-dev" >&2
  if [ "$(id -u)" -eq 0 ] && [ "${FUZZ_NO_INSTALL:-0}" != 1 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends clang-14 libclang-rt-14-dev >/dev/null
    CXX_CLANG=clang++-14
  else
    exit 2
  fi
fi

# (The project is C++ only: no C compiler to name.)
cmake -S . -B "$B" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$CXX_CLANG" \
  -DSSDO_FUZZ=ON -DSSDO_BUILD_PLUGINS=OFF -DSSDO_BUILD_TESTS=ON >/dev/null
cmake --build "$B" -j "$(nproc)" --target ssdo_fuzz_read ssdo_cli

export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_odr_violation=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$SRC/tests/fuzz/lsan.supp:print_suppressions=0}

# ---- seed corpus ----------------------------------------------------------------------
SEEDS=$B/seeds
CORPUS=$B/corpus
mkdir -p "$SEEDS" "$CORPUS" "$B/artifacts"
if [ ! -s "$SEEDS/.done" ]; then
  SSDO="$B/cli/ssdo"
  for s in spheres cornell pillars; do
    "$SSDO" scene "$s" --size 16x12 -o "$SEEDS/$s.exr" -q
  done
  "$SSDO" scene spheres --size 9x7 -o "$SEEDS/spheres_9x7.exr" -q
  # The Cycles fixture, cropped small: a 16x12 data window in its 320x240 display window
  # (camera fitted from positions), and cut to a 12x10 image of its own.
  oiiotool tests/data/spheres.exr --crop 16x12+150+110 -o "$SEEDS/cycles_crop.exr"
  oiiotool tests/data/spheres.exr --cut 12x10+154+112 -o "$SEEDS/cycles_cut.exr"
  # Every decoder OpenEXR has, tiled, half, and two parts.
  for c in none rle zips piz pxr24 b44 b44a dwaa dwab; do
    oiiotool "$SEEDS/spheres.exr" --compression "$c" -o "$SEEDS/spheres_$c.exr"
  done
  oiiotool "$SEEDS/cornell.exr" -d half -o "$SEEDS/cornell_half.exr"
  oiiotool "$SEEDS/cornell.exr" --tile 8 8 -o "$SEEDS/cornell_tiled.exr"
  oiiotool "$SEEDS/cornell.exr" "$SEEDS/pillars.exr" --siappend -o "$SEEDS/two_parts.exr"
  ls "$SEEDS" > "$SEEDS/.done"
fi
# Added later (made when missing): deep parts (scanline and tiled), a MIP-mapped tiled file.
[ -s "$SEEDS/cornell_deep.exr" ] || oiiotool "$SEEDS/cornell.exr" --deepen -o "$SEEDS/cornell_deep.exr"
[ -s "$SEEDS/pillars_deep_tiled.exr" ] || oiiotool "$SEEDS/pillars.exr" --deepen --tile 8 8 -o "$SEEDS/pillars_deep_tiled.exr"
[ -s "$SEEDS/spheres_mip.exr" ] || oiiotool "$SEEDS/spheres.exr" -otex "$SEEDS/spheres_mip.exr"
cp -n "$SEEDS"/*.exr "$CORPUS"/ 2>/dev/null || true

# ---- regressions: every input the fuzzer once failed on must run clean ------------------
REG=(tests/fuzz/regressions/*.exr)
if [ -e "${REG[0]}" ]; then
  if ! "$B/tests/fuzz/ssdo_fuzz_read" -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=20 "${REG[@]}" \
      >"$B/regressions.log" 2>&1; then
    tail -n 30 "$B/regressions.log" >&2
    echo "fuzz: a regression input of tests/fuzz/regressions fails again; see $B/regressions.log" >&2
    exit 1
  fi
  echo "fuzz: ${#REG[@]} regression inputs (tests/fuzz/regressions) ran clean"
fi

# ---- run --------------------------------------------------------------------------------
LOG=$B/fuzz.log
set +e
"$B/tests/fuzz/ssdo_fuzz_read" "$CORPUS" -dict="$SRC/tests/fuzz/exr.dict" -max_total_time="$SECONDS_TO_RUN" \
  -max_len=200000 -timeout=20 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$B/artifacts/" \
  >"$LOG" 2>&1
rc=$?
set -e
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$LOG" | tail -1)
tail -n 25 "$LOG"
if [ $rc -eq 0 ]; then
  echo "fuzz: ${execs:-?} executions in ${SECONDS_TO_RUN}s ran clean (corpus: $(ls "$CORPUS" | wc -l) files, log: $LOG)"
  exit 0
fi
echo "fuzz: FOUND SOMETHING after ${execs:-?} executions (exit $rc); see $LOG and $B/artifacts/" >&2
exit 1
