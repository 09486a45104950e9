#!/usr/bin/env bash
# Compares two (or more) builds' ssdo_bench rows on this machine: processes alternate
# between the builds, each process times REPS single calls of every row the filter picks,
# and the script prints each row's min and median CPU ms per build over all the calls.
#
#   bash tests/bench/ab_builds.sh 'cornell/ao/|cornell/ao.direct.map' 4 build /path/to/other/build
#
# Why so: on a shared VM the same call's CPU time varies by 10-25 % from call to call and
# from process to process (measured: 657 616 682 675 610 763 ms for six calls of one row in
# one process), in phases that last minutes. Back-to-back runs of one build then another
# compare phases, not builds; many alternating single calls, read as min and median, do not.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 FILTER ROUNDS BUILD_DIR [BUILD_DIR...]  (REPS=5: calls a process)" >&2
  exit 2
fi
filter=$1 rounds=$2
shift 2
reps=${REPS:-5}
for b in "$@"; do
  [ -x "$b/tests/bench/ssdo_bench" ] || { echo "$0: no $b/tests/bench/ssdo_bench (build it first)" >&2; exit 1; }
done
raw=$(mktemp)
trap 'rm -f "$raw"' EXIT
for _ in $(seq "$rounds"); do
  for b in "$@"; do
    "$b/tests/bench/ssdo_bench" --benchmark_filter="$filter" --benchmark_repetitions="$reps" \
      --benchmark_min_time=0.01 2>/dev/null |
      awk -v b="$b" '/process_time/ && !/_mean|_median|_stddev|_cv/ {sub("/process_time/real_time", "", $1); print b, $1, $4}' >>"$raw"
  done
done
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "CPU ms of $((rounds * reps)) calls a row and build: min / median"
sort -k2,2 -k1,1 "$raw" | awk '
  { k = $2 "  " $1; v[k] = v[k] " " $3; n[k]++ }
  END { for (k in v) print k "|" v[k] }' | sort | while IFS='|' read -r key vals; do
  sorted=$(tr ' ' '\n' <<<"$vals" | grep -v '^$' | sort -n | tr '\n' ' ')
  echo "$key  $(awk '{ printf "%s / %s", $1, $(int((NF + 1) / 2)) }' <<<"$sorted")"
done
