#!/usr/bin/env bash
# The accuracy-vs-time benchmark, end to end (docs/accuracy.md):
#   bash tests/bench/accuracy/run.sh OUTDIR [sweep options...]
# installs what it needs (scripts/setup.sh), builds (scripts/build.sh; with BUILD_DIR=...
# that build is used as it is), runs build/tests/bench/ssdo_accuracy_sweep into
# OUTDIR/sweep.csv, then plot_pareto.py into OUTDIR/pareto.png, OUTDIR/table.md and
# OUTDIR/summary.json. The Embree references are cached in OUTDIR/cache: a second run into
# the same OUTDIR skips them. Sweep options (e.g. --grid quick, --runs 1) pass through; see
# `ssdo_accuracy_sweep --help`. On your own renderer's frame, against its AO pass:
#   bash tests/bench/accuracy/run.sh OUTDIR --shot shot.exr --ref-ao AO --radius 0.5
set -euo pipefail
if [[ $# -lt 1 || $1 == -* ]]; then
    echo "usage: bash tests/bench/accuracy/run.sh OUTDIR [sweep options...]" >&2
    exit 2
fi
out=$1
shift
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
bash "$root/scripts/setup.sh"
if [[ -z ${BUILD_DIR:-} ]]; then
    bash "$root/scripts/build.sh" >/dev/null
fi
build=${BUILD_DIR:-$root/build}
exe=$build/tests/bench/ssdo_accuracy_sweep
if [[ ! -x $exe ]]; then
    echo "run.sh: $exe not found: build it (bash scripts/build.sh, or unset BUILD_DIR)" >&2
    exit 1
fi
# The plot needs matplotlib and numpy: Debian's python3 has them (setup.sh installs
# python3-matplotlib); a pyenv python3 first on PATH usually does not.
python=${PYTHON:-/usr/bin/python3}
"$python" -c 'import matplotlib, numpy' 2>/dev/null || {
    echo "run.sh: $python lacks matplotlib/numpy (apt-get install python3-matplotlib, or PYTHON=...)" >&2
    exit 1
}
mkdir -p "$out"
start=$(date +%s)
{
    echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
    echo "nproc: $(nproc)"
    echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
    echo "memory: $(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo)"
    echo "kernel: $(uname -sr)"
    echo "commit: $(git -C "$root" describe --always --dirty 2>/dev/null || echo unknown)"
    echo "loadavg before: $(cut -d' ' -f1-3 /proc/loadavg)"
} >"$out/machine.txt"
"$exe" --out "$out" "$@"
end=$(date +%s)
{
    echo "loadavg after: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "wall seconds: $((end - start))"
} >>"$out/machine.txt"
"$python" "$here/plot_pareto.py" "$out"
echo "run.sh: done in $((end - start)) s: $out/pareto.png, $out/table.md"
