#!/usr/bin/env bash
# Fuzzes read_frame → compute with libFuzzer for SECONDS (default 60), then the
# environment-map reader and the OBJ/PLY mesh reader for SECONDS/6 each (at least 10 s).
#   scripts/fuzz.sh [SECONDS]
#   FUZZ_TARGETS="env" scripts/fuzz.sh 3600   # one harness only (read, env, mesh)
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
# A build tree configured from another checkout (a second clone beside this one) is
# configured afresh: CMake refuses a cache made for another source directory.
if [ -f "$B/CMakeCache.txt" ] && ! grep -qxF "CMAKE_HOME_DIRECTORY:INTERNAL=$SRC" "$B/CMakeCache.txt"; then
  rm -rf "$B/CMakeCache.txt" "$B/CMakeFiles"
fi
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
cmake --build "$B" -j "$(nproc)" --target ssdo_fuzz_read ssdo_fuzz_env ssdo_fuzz_mesh ssdo_cli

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
# Environment maps: the fixture's lat-long map shrunk, in every format the reader is
# chosen for (fuzz_env.cpp), and meshes: OBJ (with v/vt/vn and negative indices), ASCII
# and binary PLY.
ENV_SEEDS=$B/seeds_env MESH_SEEDS=$B/seeds_mesh
mkdir -p "$ENV_SEEDS" "$MESH_SEEDS" "$B/corpus_env" "$B/corpus_mesh"
if [ ! -s "$ENV_SEEDS/.done" ]; then
  oiiotool tests/data/spheres_env.exr --resize 16x8 -o "$ENV_SEEDS/env.exr"
  oiiotool "$ENV_SEEDS/env.exr" -d half --compression piz -o "$ENV_SEEDS/env_half.exr"
  oiiotool "$ENV_SEEDS/env.exr" -o "$ENV_SEEDS/env.hdr"
  oiiotool "$ENV_SEEDS/env.exr" -d uint8 -o "$ENV_SEEDS/env.png"
  oiiotool "$ENV_SEEDS/env.exr" -d uint16 -o "$ENV_SEEDS/env.tif"
  oiiotool "$ENV_SEEDS/env.exr" --ch R -o "$ENV_SEEDS/env_grey.exr"
  ls "$ENV_SEEDS" > "$ENV_SEEDS/.done"
fi
if [ ! -s "$MESH_SEEDS/.done" ]; then
  printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -2 -1\n' \
    > "$MESH_SEEDS/quad.obj"
  head -c 4000 tests/data/spheres.obj | sed '$d' > "$MESH_SEEDS/blender.obj"
  printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' \
    > "$MESH_SEEDS/tri_ascii.ply"
  python3 - "$MESH_SEEDS/tri_binary.ply" <<'PY'
import struct, sys
h = (b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\n"
     b"property double z\nproperty uchar red\nelement face 1\nproperty list uchar uint vertex_index\nend_header\n")
v = b"".join(struct.pack("<dddB", *p) for p in [(0, 0, 0, 1), (1, 0, 0, 2), (1, 1, 0, 3), (0, 1, 1, 4)])
open(sys.argv[1], "wb").write(h + v + struct.pack("<B4I", 4, 0, 1, 2, 3))
PY
  ls "$MESH_SEEDS" > "$MESH_SEEDS/.done"
fi
cp -n "$ENV_SEEDS"/env* "$B/corpus_env"/ 2>/dev/null || true
cp -n "$MESH_SEEDS"/*.obj "$MESH_SEEDS"/*.ply "$B/corpus_mesh"/ 2>/dev/null || true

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
for h in env mesh; do
  REG=()
  for f in tests/fuzz/regressions_$h/*; do
    [ -f "$f" ] && [ "${f##*/}" != README.md ] && REG+=("$f")
  done
  [ ${#REG[@]} -gt 0 ] || continue
  if ! ASAN_OPTIONS="$ASAN_OPTIONS:fast_unwind_on_malloc=0" "$B/tests/fuzz/ssdo_fuzz_$h" -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=20 "${REG[@]}" \
      >"$B/regressions_$h.log" 2>&1; then
    tail -n 30 "$B/regressions_$h.log" >&2
    echo "fuzz: a regression input of tests/fuzz/regressions_$h fails again; see $B/regressions_$h.log" >&2
    exit 1
  fi
  echo "fuzz: regression inputs of tests/fuzz/regressions_$h ran clean"
done

# ---- run --------------------------------------------------------------------------------
# run_one NAME CORPUS SECONDS [libFuzzer flags]: one harness; prints its count, returns its rc.
run_one() {
  local name=$1 corpus=$2 secs=$3 log=$B/fuzz_$1.log
  [ "$name" = read ] && log=$B/fuzz.log
  shift 3
  local rc=0
  # OIIO's PNG reader leaks an error string when libpng longjmps out of its read callback
  # (regressions_env/): the full malloc stack lets lsan.supp see that it is OIIO's.
  local asan=$ASAN_OPTIONS
  [ "$name" = env ] && asan="$asan:fast_unwind_on_malloc=0"
  ASAN_OPTIONS=$asan "$B/tests/fuzz/ssdo_fuzz_$name" "$corpus" -max_total_time="$secs" -timeout=20 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$B/artifacts/$name-" "$@" >"$log" 2>&1 || rc=$?
  local execs
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  if [ $rc -eq 0 ]; then
    echo "fuzz: $name: ${execs:-?} executions in ${secs}s ran clean (corpus: $(ls "$corpus" | wc -l) files, log: $log)"
  else
    tail -n 25 "$log"
    echo "fuzz: $name: FOUND SOMETHING after ${execs:-?} executions (exit $rc); see $log and $B/artifacts/" >&2
  fi
  return $rc
}
OTHER_SECONDS=$(( SECONDS_TO_RUN / 6 > 10 ? SECONDS_TO_RUN / 6 : 10 ))
status=0
for t in ${FUZZ_TARGETS:-read env mesh}; do
  case $t in
    read) run_one read "$CORPUS" "$SECONDS_TO_RUN" -dict="$SRC/tests/fuzz/exr.dict" -max_len=200000 || status=1 ;;
    env)  run_one env "$B/corpus_env" "$([ "${FUZZ_TARGETS:-}" = env ] && echo "$SECONDS_TO_RUN" || echo "$OTHER_SECONDS")" \
            -dict="$SRC/tests/fuzz/exr.dict" -max_len=100000 || status=1 ;;
    mesh) run_one mesh "$B/corpus_mesh" "$([ "${FUZZ_TARGETS:-}" = mesh ] && echo "$SECONDS_TO_RUN" || echo "$OTHER_SECONDS")" \
            -dict="$SRC/tests/fuzz/mesh.dict" -max_len=20000 || status=1 ;;
    *) echo "fuzz: unknown target $t (read, env, mesh)" >&2; exit 2 ;;
  esac
done
exit $status
