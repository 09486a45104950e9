#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# End-to-end cost of `ssdo IN.exr -o OUT.exr` against `oiiotool IN.exr -o OUT.exr` (read
# and write the same file, nothing computed), side by side in one run, on a 1920×1080 EXR
# with 26 channels; then the phases apart (ssdo_bench_file: read, compute for AO / + direct
# / + bounce, write), peak memory (/usr/bin/time -v's maximum resident set size) against
# the bytes of the channels read, and the machine; then a 3840×2160 file of 14 float
# channels, zip (`ssdo scene cornell --size 3840x2160`), ssdo against an oiiotool copy
# alternating in the same run (UHD=0 skips it; UHD_SIZE=WxH makes it another size). See
# tests/bench/README.md.
#
#   bash tests/bench/end_to_end.sh [OUTDIR]            # OUTDIR keeps the files and summary.txt
#   BUILD_DIR=build SIZE=1920x1080 RUNS=3 SCENE=cornell bash tests/bench/end_to_end.sh
#   IN_FILE=shot.0101.exr bash tests/bench/end_to_end.sh     # your renderer's file instead
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
# What it needs (oiiotool, /usr/bin/time) and a build, unless BUILD_DIR names one (used as it is).
bash "$ROOT/scripts/setup.sh"
if [[ -z ${BUILD_DIR:-} ]]; then
    bash "$ROOT/scripts/build.sh" >/dev/null
fi
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
SIZE=${SIZE:-1920x1080}
RUNS=${RUNS:-3}
SCENE=${SCENE:-cornell}
ENV_MAP=${ENV_MAP:-$ROOT/tests/data/spheres_env.exr}
SSDO=$BUILD_DIR/cli/ssdo
BENCH=$BUILD_DIR/tests/bench/ssdo_bench_file
OUT=${1:-$(mktemp -d /tmp/ssdo_e2e.XXXXXX)}
mkdir -p "$OUT"

for tool in "$SSDO" "$BENCH"; do
    [[ -x $tool ]] || { echo "end_to_end.sh: $tool not built (bash scripts/build.sh, or unset BUILD_DIR)" >&2; exit 2; }
done
command -v oiiotool >/dev/null || { echo "end_to_end.sh: oiiotool not found (apt-get install openimageio-tools)" >&2; exit 2; }
[[ -x /usr/bin/time ]] || { echo "end_to_end.sh: /usr/bin/time not found (apt-get install time)" >&2; exit 2; }

SUMMARY=$OUT/summary.txt
: >"$SUMMARY"
say() { echo "$@" | tee -a "$SUMMARY"; }

say "== machine"
say "nproc: $(nproc)"
say "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
say "memory: $(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo)"
say "kernel: $(uname -sr)"
say "oiiotool: $(oiiotool --version 2>&1 | head -1); ssdo: $("$SSDO" --version 2>&1 | head -1)"
say "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"

# --- the input: IN_FILE (your renderer's file, used as it is), or a built-in scene (14
# channels) plus 12 more, as a renderer's file has (specular, emission, a cryptomatte-like
# and a motion layer; copies of existing data).
if [[ -n ${IN_FILE:-} ]]; then
    [[ -f $IN_FILE ]] || { echo "end_to_end.sh: IN_FILE=$IN_FILE does not exist" >&2; exit 2; }
    IN=$OUT/in.exr
    cp "$IN_FILE" "$IN"
    WHAT=$(basename "$IN_FILE")
    SIZE=$(oiiotool --info "$IN" | head -1 | grep -oE '[0-9]+ x +[0-9]+' | head -1 | tr -d ' ')
else
    IN=$OUT/in.exr
    "$SSDO" scene "$SCENE" --size "$SIZE" -o "$OUT/aovs.exr" -q
    oiiotool "$OUT/aovs.exr" --dup \
        --ch albedo.R,albedo.G,albedo.B,direct.R,direct.G,direct.B,N.X,N.Y,N.Z,P.X,P.Y,P.Z \
        --chnames spec.R,spec.G,spec.B,emit.R,emit.G,emit.B,crypto.R,crypto.G,crypto.B,motion.X,motion.Y,motion.Z \
        --chappend --compression zip -o "$IN"
    WHAT="$SCENE + 12 channels, float, zip"
fi
# Channels of every part (a multi-part file's parts are listed one after another).
NCH=$(oiiotool --info -v -a "$IN" | sed -n 's/.*channel list: //p' | tr ',' '\n' | grep -c .)
W=${SIZE%x*}; H=${SIZE#*x}
say ""
say "== input: $IN ($WHAT; ${W}x${H}, $NCH channels in all parts, $(du -k "$IN" | cut -f1) KiB)"
"$SSDO" "$IN" --explain >"$OUT/explain.txt" 2>&1 || true
# The channels read — every "part N: a, b, c" (or, for a named part, 'part N ("name"): a,
# b, c') line of explain's under "channels read:" — and the bytes a pixel of them and of
# all channels, each at the file's own type (half 2 B, float 4 B: a renderer's half-float
# AOVs are half the bytes), from the file's parts (OpenImageIO's Python module: Debian's
# /usr/bin/python3, setup.sh installs it). Printed as "count bytes_read bytes_all", then
# the list.
{ read -r NREAD PX_READ PX_ALL; read -r READ_LIST; } < <(/usr/bin/python3 - "$IN" "$OUT/explain.txt" <<'PY'
import re, sys
import OpenImageIO as oiio
inp = oiio.ImageInput.open(sys.argv[1])
if not inp:
    sys.exit("end_to_end.sh: cannot open " + sys.argv[1])
parts = []
while True:
    spec = inp.spec()
    sizes = [t.size() for t in spec.channelformats] or [spec.format.size()] * spec.nchannels
    parts.append(dict(zip(spec.channelnames, sizes)))
    if not inp.seek_subimage(len(parts), 0):
        break
inp.close()
names, read, on = [], 0, False
for line in open(sys.argv[2]):
    m = re.match(r' *part ([0-9]+)( [(]"[^"]*"[)])?: *(.*)$', line)
    if "channels read:" in line:
        on = True
    elif on and m:
        part = [c.strip() for c in m.group(3).split(",") if c.strip()]
        names += part
        read += sum(parts[int(m.group(1))][c] for c in part)
    elif on:
        break
print(len(names), read, sum(sum(p.values()) for p in parts))
print(", ".join(names))
PY
)
[[ ${NREAD:-0} -gt 0 ]] || { echo "end_to_end.sh: ssdo --explain did not list the channels read:" >&2; cat "$OUT/explain.txt" >&2; exit 1; }
say "channels ssdo's plan reads: $NREAD, $PX_READ bytes a pixel at the file's types ($READ_LIST)"

# --- end to end, side by side: the commands alternate, RUNS times each. The default
# output copies the input's parts unchanged after the result part; --single-part
# decodes and re-encodes every input channel into one part with the result.
# /usr/bin/time: %e wall s, %U user s, %S system s, %M max RSS KiB.
declare -A T
run_timed() {  # name, command...
    local name=$1; shift
    /usr/bin/time -f "%e %U %S %M" -o "$OUT/time.$name" "$@" >/dev/null 2>"$OUT/err.$name" || {
        echo "end_to_end.sh: '$*' failed:" >&2; cat "$OUT/err.$name" >&2; exit 1; }
    T[$name]+="$(cat "$OUT/time.$name")"$'\n'
}
for ((r = 1; r <= RUNS; ++r)); do
    run_timed oiiotool oiiotool "$IN" -o "$OUT/out_oiiotool.exr"
    run_timed ssdo "$SSDO" "$IN" -o "$OUT/out_ssdo.exr" -q
    run_timed ssdo_ao "$SSDO" "$IN" -o "$OUT/out_ssdo_ao.exr" --effects ao -q
    run_timed ssdo_direct "$SSDO" "$IN" -o "$OUT/out_ssdo_direct.exr" --effects ao,direct -q
    run_timed ssdo_single "$SSDO" "$IN" -o "$OUT/out_ssdo_single.exr" --single-part -q
done
# median of column $2 (1 = wall, 2 = cpu = user + system, 3 = max RSS KiB) of name $1
med() {
    echo -n "${T[$1]}" | awk -v c="$2" '{v = (c == 1) ? $1 : (c == 2) ? $2 + $3 : $4; print v}' | sort -g |
        awk '{a[NR] = $1} END {print a[int((NR + 1) / 2)]}'
}
ratio() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%.2f", (b > 0) ? a / b : 0}'; }
delta() { awk -v a="$1" -v b="$2" 'BEGIN {printf "%+.4f", a - b}'; }
verdict() { awk -v v="$1" -v t="$2" 'BEGIN {print (v <= t) ? "met" : "missed"}'; }

say ""
say "== end to end (median of $RUNS alternating runs; cpu = user + system, all threads)"
printf '%-44s %8s %8s %10s\n' command wall_s cpu_s maxrss_MiB | tee -a "$SUMMARY"
for name in oiiotool ssdo ssdo_direct ssdo_ao ssdo_single; do
    case $name in
        oiiotool) label="oiiotool in.exr -o out.exr" ;;
        ssdo) label="ssdo in.exr -o out.exr (AO+direct+bounce)" ;;
        ssdo_direct) label="ssdo ... --effects ao,direct" ;;
        ssdo_ao) label="ssdo ... --effects ao" ;;
        ssdo_single) label="ssdo ... --single-part (re-encodes all)" ;;
    esac
    printf '%-44s %8.2f %8.2f %10.0f\n' "$label" "$(med $name 1)" "$(med $name 2)" \
        "$(awk -v k="$(med $name 3)" 'BEGIN {print k / 1024}')" | tee -a "$SUMMARY"
done

# --- the phases apart, with the default settings, as the CLI runs them.
"$BENCH" "$IN" --runs "$RUNS" --env "$ENV_MAP" --env-up z --out "$OUT" >"$OUT/phases.txt"
say ""
say "== phases (ssdo_bench_file, median of $RUNS; env map for the .map rows: $(basename "$ENV_MAP"))"
tee -a "$SUMMARY" <"$OUT/phases.txt"
ph() { awk -v k="$1" -v c="$2" '$1 == k {for (i = 2; i < NF; ++i) if ($i == c) print $(i + 1)}' "$OUT/phases.txt"; }

# --- ratios against the targets (tests/bench/README.md).
E2E=$(ratio "$(med ssdo 1)" "$(med oiiotool 1)")
E2E_CPU=$(ratio "$(med ssdo 2)" "$(med oiiotool 2)")
DIR_AO=$(ratio "$(ph compute.ao+direct cpu_s)" "$(ph compute.ao cpu_s)")
DIR_AO_MAP=$(ratio "$(ph compute.ao+direct.map cpu_s)" "$(ph compute.ao cpu_s)")
BOUNCE_DIR=$(ratio "$(ph compute.all cpu_s)" "$(ph compute.ao+direct cpu_s)")
BOUNCE_DIR_MAP=$(ratio "$(ph compute.all.map cpu_s)" "$(ph compute.ao+direct.map cpu_s)")
COMPUTE=$(ph compute.all wall_s)
COMPUTE_CPU=$(ph compute.all cpu_s)
NCORES=$(nproc)
COMPUTE_IDLE=$(awk -v c="$COMPUTE_CPU" -v n="$NCORES" 'BEGIN {printf "%.3f", c / n}')
# The 0.3 s target is for a 1920x1080 frame; another size is also read at 1080p's pixel
# count (the cost is linear in pixels: ssdo_bench_scaling).
COMPUTE_1080=""
if [[ ${W}x${H} != 1920x1080 ]]; then
    COMPUTE_1080=$(awk -v c="$COMPUTE_IDLE" -v w="$W" -v h="$H" 'BEGIN {printf "%.3f", c * 1920 * 1080 / (w * h)}')
fi
BYTES_READ=$((PX_READ * W * H))
BYTES_ALL=$((PX_ALL * W * H))
RSS=$(( $(med ssdo 3) * 1024 ))
# What the process holds before it reads anything (its shared libraries: OIIO, OCIO,
# Embree, …): `ssdo --version`'s peak. The working memory is the rest.
/usr/bin/time -f "%M" -o "$OUT/time.base" "$SSDO" --version >/dev/null
RSS0=$(( $(cat "$OUT/time.base") * 1024 ))
OIIO_RSS=$(( $(med oiiotool 3) * 1024 ))
MEM=$(ratio "$((RSS - RSS0))" "$BYTES_READ")
MEM_ALL=$(ratio "$((RSS - RSS0))" "$BYTES_ALL")
MEM_OIIO=$(ratio "$RSS" "$OIIO_RSS")
say ""
say "== ratios (targets in brackets)"
say "end to end, ssdo / oiiotool:        wall ${E2E}x, cpu ${E2E_CPU}x   [<= 1.5x wall: $(verdict "$E2E" 1.5); issue 27, on the 26-channel 1080p file: <= 0.6x: $(verdict "$E2E" 0.6)]"
if [[ -z $COMPUTE_1080 ]]; then
    say "compute alone (all effects):        wall ${COMPUTE} s, cpu ${COMPUTE_CPU} s = ${COMPUTE_IDLE} s on $NCORES idle cores   [<= 0.3 s: $(verdict "$COMPUTE_IDLE" 0.3) (cpu / cores)]"
else
    say "compute alone (all effects):        wall ${COMPUTE} s, cpu ${COMPUTE_CPU} s = ${COMPUTE_IDLE} s on $NCORES idle cores; ${COMPUTE_1080} s scaled to 1920x1080 by pixels   [<= 0.3 s at 1920x1080: $(verdict "$COMPUTE_1080" 0.3) (scaled cpu / cores)]"
fi
say "direct over AO (cpu):               constant sky ${DIR_AO}x, env map ${DIR_AO_MAP}x   [<= 1.05x: $(verdict "$DIR_AO" 1.05) / $(verdict "$DIR_AO_MAP" 1.05)]"
say "bounce over direct (cpu):           constant sky ${BOUNCE_DIR}x, env map ${BOUNCE_DIR_MAP}x   [<= 1.30x: $(verdict "$BOUNCE_DIR" 1.30) / $(verdict "$BOUNCE_DIR_MAP" 1.30)]"
say "peak memory / bytes of channels read: ${MEM}x (peak RSS $((RSS / 1048576)) MiB − $((RSS0 / 1048576)) MiB of libraries = $(((RSS - RSS0) / 1048576)) MiB, against $NREAD channels, $PX_READ B a pixel × ${W}x${H} = $((BYTES_READ / 1048576)) MiB; against all $NCH channels: ${MEM_ALL}x; peak RSS against oiiotool's: ${MEM_OIIO}x)   [<= 2x: $(verdict "$MEM" 2)]"
# The map's tables are built in a process's first call with the map and kept for the
# rest (a sequence builds them once; a farm task of one frame pays them once).
TABLES_WALL=$(delta "$(ph compute.ao+direct.map.cold wall_s)" "$(ph compute.ao+direct.map wall_s)")
TABLES_CPU=$(delta "$(ph compute.ao+direct.map.cold cpu_s)" "$(ph compute.ao+direct.map cpu_s)")
say "env map's tables (first map call):  ${TABLES_WALL} s wall, ${TABLES_CPU} CPU-s over a later call (once a process; not in the ratios above)"

# --- the 4K file (issue 27): ssdo's defaults against an oiiotool copy, alternating.
if [[ ${UHD:-1} != 0 ]]; then
    UHD_IN=$OUT/uhd.exr
    UHD_SIZE=${UHD_SIZE:-3840x2160}
    "$SSDO" scene cornell --size "$UHD_SIZE" -o "$UHD_IN" -q
    for ((r = 1; r <= RUNS; ++r)); do
        run_timed uhd_oiiotool oiiotool "$UHD_IN" -o "$OUT/out_uhd_oiiotool.exr"
        run_timed uhd_ssdo "$SSDO" "$UHD_IN" -o "$OUT/out_uhd_ssdo.exr" -q
    done
    say ""
    say "== $UHD_SIZE, cornell, 14 float channels, zip ($(du -k "$UHD_IN" | cut -f1) KiB; median of $RUNS alternating runs)"
    printf '%-44s %8s %8s %10s\n' command wall_s cpu_s maxrss_MiB | tee -a "$SUMMARY"
    for name in uhd_oiiotool uhd_ssdo; do
        label="oiiotool uhd.exr -o out.exr (a copy)"
        [[ $name == uhd_ssdo ]] && label="ssdo uhd.exr -o out.exr (AO+direct+bounce)"
        printf '%-44s %8.2f %8.2f %10.0f\n' "$label" "$(med $name 1)" "$(med $name 2)" \
            "$(awk -v k="$(med $name 3)" 'BEGIN {print k / 1024}')" | tee -a "$SUMMARY"
    done
    UHD_E2E=$(ratio "$(med uhd_ssdo 1)" "$(med uhd_oiiotool 1)")
    say "end to end at $UHD_SIZE, ssdo / oiiotool: wall ${UHD_E2E}x, cpu $(ratio "$(med uhd_ssdo 2)" "$(med uhd_oiiotool 2)")x   [<= 0.9x wall: $(verdict "$UHD_E2E" 0.9)]"
    rm -f "$UHD_IN"
fi
say "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
say ""
say "files and raw timings: $OUT (summary.txt, phases.txt, time.*)"
rm -f "$OUT"/out_*.exr
