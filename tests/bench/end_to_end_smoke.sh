#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest bench.end_to_end_smoke: tests/bench/end_to_end.sh still runs to its summary, on
# small frames (seconds): its own generated input (a built-in scene plus the extra
# channels) and a renderer's file given by IN_FILE — here the Cycles fixture re-written as
# two named parts in half float but for the position, whose `--explain` lists channels
# per 'part N ("name")'. Checks that
# every ratio line is there; never checks a time (tests do not assert on time).
#   end_to_end_smoke.sh BUILD_DIR DATA_DIR
set -euo pipefail
build=$1 data=$2
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Half floats but for the position, as renderers write AOVs: the bytes read are counted at
# the file's types (11 half and 3 float channels read: 34 bytes a pixel).
types=(-d half -d ViewLayer.Position.X=float -d ViewLayer.Position.Y=float -d ViewLayer.Position.Z=float)
oiiotool "$data/spheres.exr" --ch "R=ViewLayer.AO.R,G=ViewLayer.AO.G,B=ViewLayer.AO.B" --attrib name AO \
    -o "$tmp/ao.exr"
oiiotool "$data/spheres.exr" --attrib name beauty "$tmp/ao.exr" --siappend "${types[@]}" -o "$tmp/two_parts.exr"
check() {  # summary.txt
    for key in "end to end, ssdo / oiiotool" "compute alone" "direct over AO" "bounce over direct" \
        "peak memory / bytes of channels read" "env map's tables (first map call)"; do
        grep -q "^$key" "$1" || { echo "end_to_end_smoke: no '$key' line in $1:" >&2; cat "$1" >&2; exit 1; }
    done
}
BUILD_DIR=$build SIZE=192x108 UHD_SIZE=96x54 RUNS=1 bash "$here/end_to_end.sh" "$tmp/own" >"$tmp/own.log" 2>&1 ||
    { cat "$tmp/own.log"; exit 1; }
check "$tmp/own/summary.txt"
grep -q "^end to end at 96x54, ssdo / oiiotool" "$tmp/own/summary.txt" ||
    { echo "end_to_end_smoke: no line for the second (4K) file" >&2; cat "$tmp/own/summary.txt" >&2; exit 1; }
grep -q "26 channels in all parts" "$tmp/own/summary.txt" || { echo "end_to_end_smoke: not 26 channels" >&2; exit 1; }
BUILD_DIR=$build IN_FILE="$tmp/two_parts.exr" UHD=0 RUNS=1 bash "$here/end_to_end.sh" "$tmp/file" >"$tmp/file.log" 2>&1 ||
    { cat "$tmp/file.log"; exit 1; }
check "$tmp/file/summary.txt"
grep -q "channels ssdo's plan reads: 14, 34 bytes a pixel" "$tmp/file/summary.txt" ||
    { echo "end_to_end_smoke: the channels read of a named part were not counted, or not at their types:" >&2
      cat "$tmp/file/summary.txt" >&2; exit 1; }
grep -q "channels ssdo's plan reads: 14, 56 bytes a pixel" "$tmp/own/summary.txt" ||
    { echo "end_to_end_smoke: the generated float input is not 56 bytes a pixel read:" >&2; cat "$tmp/own/summary.txt" >&2; exit 1; }
echo "end_to_end_smoke: ok"
