#!/usr/bin/env bash
# The farm files on the real engines' tools: the Open Job Description template under
# `openjd check` / `openjd run`, the OpenCue outline through pyoutline. Each case is a
# function, run as its own ctest test (plugins/farm/CMakeLists.txt).
# usage: farm_tests.sh CASE /path/to/ssdo VENV_DIR
set -u
case_name=$1
SSDO=$2
VENV=$3
HERE=$(cd "$(dirname "$0")" && pwd)
TEMPLATE=$HERE/openjd/template.yaml
T=$(mktemp -d "${TMPDIR:-/tmp}/ssdo_farm_${case_name}_XXXXXX")
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $case_name: $*" >&2; exit 1; }
# /usr/bin/python3 carries Debian's OpenImageIO module; the venv's Python carries pyoutline.
PY=/usr/bin/python3

if [ ! -f "$VENV/.ssdo-farm-ready" ]; then
  if [ -f "$VENV.unreachable" ]; then
    echo "SKIP: $case_name: $(cat "$VENV.unreachable")"
    exit 77
  fi
  fail "no venv at $VENV (the farm.venv test makes it; did it fail?)"
fi
OPENJD=$VENV/bin/openjd
# The template finds ssdo on PATH, as on a render node.
PATH=$(dirname "$SSDO"):$PATH
export PATH

scenes=(cornell spheres pillars)
# sequence NAME SIZE: frames 1-6 of T/NAME.#.exr, three scenes in turn so that a frame
# written under another frame's name shows.
sequence() {
  local f
  for f in 1 2 3 4 5 6; do
    "$SSDO" scene "${scenes[$((f % 3))]}" --size "$2" -o "$T/$1.000$f.exr" -q || fail "scene $f"
  done
}
# openjd_run LOG ARGS...: the template with the job parameters of the tests (input T/in.#.exr,
# output T/out/o.#.exr, frames 1-6, chunks of 2), plus ARGS. Its exit code is returned.
openjd_run() {
  local log=$1; shift
  "$OPENJD" run "$TEMPLATE" -p InputPattern="$T/in.#.exr" -p OutputPattern="$T/out/o.#.exr" \
    -p Frames=1-6 -p ChunkSize=2 "$@" >"$log" 2>&1
}
# same_frames DIR_A DIR_B FRAMES...: o.000F.exr of both hold the same parts, channels, header
# attributes and pixel bits. Nothing legitimately differs: DateTime is the input's, copied.
same_frames() {
  local a=$1 b=$2; shift 2
  $PY - "$a" "$b" "$@" <<'PYEOF' || fail "outputs differ from the plain ssdo run"
import sys, OpenImageIO as oiio, numpy as np
a, b = sys.argv[1], sys.argv[2]
for f in sys.argv[3:]:
    pa, pb = f"{a}/o.{int(f):04d}.exr", f"{b}/o.{int(f):04d}.exr"
    ia, ib = oiio.ImageInput.open(pa), oiio.ImageInput.open(pb)
    assert ia and ib, (pa, pb, oiio.geterror())
    part = 0
    while ia.seek_subimage(part, 0):
        assert ib.seek_subimage(part, 0), f"{pb} has no part {part}"
        sa, sb = ia.spec(), ib.spec()
        assert list(sa.channelnames) == list(sb.channelnames), (pa, part)
        attrs = lambda s: {x.name: str(x.value) for x in s.extra_attribs}
        assert attrs(sa) == attrs(sb), (pa, part, set(attrs(sa).items()) ^ set(attrs(sb).items()))
        xa, xb = ia.read_image(), ib.read_image()   # native pixel types
        assert xa.dtype == xb.dtype and xa.shape == xb.shape, (pa, part)
        assert xa.tobytes() == xb.tobytes(), f"{pa} part {part}: pixels differ"
        part += 1
    assert part >= 1 and not ib.seek_subimage(part, 0), (pb, "has more parts")
PYEOF
}
no_temp_files() {  # DIR
  local left
  left=$(find "$1" -name '.*.tmp-*')
  [ -z "$left" ] || fail "temp files left: $left"
}

openjd_check_passes() {
  "$OPENJD" check "$TEMPLATE" >"$T/check.log" 2>&1 || fail "openjd check: $(cat "$T/check.log")"
  grep -q "passes validation" "$T/check.log" || fail "openjd check said: $(cat "$T/check.log")"
  # ... and the check can fail: without the extension, CHUNK[INT] is not allowed.
  grep -v '^extensions:' "$TEMPLATE" >"$T/no_ext.yaml"
  "$OPENJD" check "$T/no_ext.yaml" >"$T/bad.log" 2>&1 && fail "check passed a template without TASK_CHUNKING"
  grep -q "TASK_CHUNKING" "$T/bad.log" || fail "unexpected check error: $(cat "$T/bad.log")"
  # the job parameters a submitter sets
  "$OPENJD" summary "$TEMPLATE" -p InputPattern=/a/in.#.exr -p OutputPattern=/b/o.#.exr -p Frames=1001-1100 \
    -p ChunkSize=10 >"$T/summary.log" 2>&1 || fail "openjd summary: $(cat "$T/summary.log")"
  for p in InputPattern OutputPattern Frames ChunkSize ExtraArgs; do
    grep -q "$p" "$T/summary.log" || fail "summary does not list $p: $(cat "$T/summary.log")"
  done
  true
}

openjd_run_chunks_match_plain_run() {
  sequence in 64x48
  # ExtraArgs with a quoted word: split like a shell, quotes removed.
  extra="--samples 32 -d 'half' --parallel-frames 2"
  openjd_run "$T/run.log" -p ExtraArgs="$extra" || fail "openjd run exit $?: $(tail -30 "$T/run.log")"
  grep -q "Chunks run: 3" "$T/run.log" || fail "not 3 chunks: $(tail -30 "$T/run.log")"
  for c in 1-2 3-4 5-6; do
    grep -qF -- "--frames $c --skip-existing --samples 32 -d half --parallel-frames 2" "$T/run.log" \
      || fail "no task ran ssdo on $c with the extra args: $(grep ssdo "$T/run.log")"
  done
  mkdir "$T/ref"
  "$SSDO" "$T/in.#.exr" -o "$T/ref/o.#.exr" --frames 1-6 --samples 32 -d half -q || fail "plain run"
  ls "$T/out" | grep -qx "o.0006.exr" && [ "$(ls "$T/out" | wc -l)" -eq 6 ] || fail "outputs: $(ls -a "$T/out")"
  same_frames "$T/out" "$T/ref" 1 2 3 4 5 6
  no_temp_files "$T/out"
  cmp -s "$T/out/o.0004.exr" "$T/ref/o.0004.exr" && echo "(frame 4 is byte-identical to the plain run's)"
  true
}

openjd_killed_task_reruns_clean() {
  # Frames big enough (320x240) that frame 2's write is caught: the task is killed mid-chunk
  # (frame 1 written, frame 2 being written), as when a node dies: SIGKILL, no clean-up.
  sequence in 320x240
  openjd_run "$T/kill.log" --task-param Frame=1-2 &
  local op=$!
  $PY - "$T/out" <<'PYEOF' || { kill $op 2>/dev/null; fail "did not catch frame 2 being written"; }
import os, re, signal, sys, time
d, end = sys.argv[1], time.time() + 120
temp = re.compile(r"^\.o\.0002\.tmp-(\d+)-\d+\.exr$")
while time.time() < end:
    names = os.listdir(d) if os.path.isdir(d) else []
    for n in names:
        m = temp.match(n)
        if m:
            os.kill(int(m.group(1)), signal.SIGKILL)   # ssdo itself (the task script exec'd it)
            print("killed ssdo", m.group(1), "while it wrote", n)
            sys.exit(0)
    time.sleep(0.0005)
sys.exit(1)
PYEOF
  wait $op && fail "the killed task reported success: $(tail -20 "$T/kill.log")"
  [ -s "$T/out/o.0001.exr" ] || fail "frame 1 was not done before the kill: $(ls -a "$T/out")"
  [ -e "$T/out/o.0002.exr" ] && fail "frame 2 has its final name after a kill mid-write"
  ls -a "$T/out" | grep -q '^\.o\.0002\.tmp-' || fail "no temp file of frame 2 left by the kill (test did not kill mid-write)"
  # the farm's retry: the same task again
  openjd_run "$T/retry.log" --task-param Frame=1-2 || fail "retry exit $?: $(tail -30 "$T/retry.log")"
  grep -q "removed .*/\.o\.0002\.tmp-" "$T/retry.log" || fail "retry did not say it removed the temp: $(tail -30 "$T/retry.log")"
  grep -q "2 frames: 1 done, 0 failed, 1 skipped" "$T/retry.log" || fail "retry did not skip frame 1: $(grep ssdo: "$T/retry.log")"
  no_temp_files "$T/out"
  mkdir "$T/ref"
  "$SSDO" "$T/in.#.exr" -o "$T/ref/o.#.exr" --frames 1-2 -q || fail "plain run"
  same_frames "$T/out" "$T/ref" 1 2
}

openjd_corrupt_frame_fails_its_task() {
  sequence in 64x48
  mkdir "$T/ref"
  "$SSDO" "$T/in.#.exr" -o "$T/ref/o.#.exr" --frames 1-6 -q || fail "plain run"
  cp "$T/in.0003.exr" "$T/good3.exr"
  head -c 2000 "$T/good3.exr" >"$T/in.0003.exr"
  openjd_run "$T/bad.log" --task-param Frame=3-4; rc=$?
  [ $rc -ne 0 ] || fail "the task with a corrupt frame exited 0: $(tail -20 "$T/bad.log")"
  grep -q "in.0003.exr" "$T/bad.log" || fail "the log does not name frame 3: $(tail -20 "$T/bad.log")"
  grep -q "exited with code: 1" "$T/bad.log" || fail "ssdo did not exit 1: $(tail -20 "$T/bad.log")"
  [ -e "$T/out/o.0003.exr" ] && fail "the corrupt frame has an output"
  same_frames "$T/out" "$T/ref" 4
  no_temp_files "$T/out"
  # the other tasks are not held up by it
  openjd_run "$T/others.log" --tasks '[{"Frame": "1-2"}, {"Frame": "5-6"}]' \
    || fail "the other tasks failed: $(tail -20 "$T/others.log")"
  # The wrangler's retry once the frame is re-rendered: only frame 3 is computed.
  cp "$T/good3.exr" "$T/in.0003.exr"
  openjd_run "$T/retry.log" --task-param Frame=3-4 || fail "retry exit $?: $(tail -20 "$T/retry.log")"
  grep -q "2 frames: 1 done, 0 failed, 1 skipped" "$T/retry.log" || fail "retry did not skip frame 4: $(grep ssdo: "$T/retry.log")"
  same_frames "$T/out" "$T/ref" 1 2 3 4 5 6
}

openjd_tasks_side_by_side_match_one_run() {
  sequence in 64x48
  # Three processes at once, each chunk in two of them (a farm that ran a task twice).
  local pids=() i rc=0
  openjd_run "$T/a.log" --tasks '[{"Frame": "1-2"}, {"Frame": "3-4"}]' & pids+=($!)
  openjd_run "$T/b.log" --tasks '[{"Frame": "3-4"}, {"Frame": "5-6"}]' & pids+=($!)
  openjd_run "$T/c.log" --tasks '[{"Frame": "5-6"}, {"Frame": "1-2"}]' & pids+=($!)
  for i in 0 1 2; do wait "${pids[$i]}" || rc=$?; done
  [ $rc -eq 0 ] || fail "a process failed: $(tail -n 15 "$T"/[abc].log)"
  mkdir "$T/one"
  "$OPENJD" run "$TEMPLATE" -p InputPattern="$T/in.#.exr" -p OutputPattern="$T/one/o.#.exr" \
    -p Frames=1-6 -p ChunkSize=2 >"$T/one.log" 2>&1 || fail "single run: $(tail -20 "$T/one.log")"
  [ "$(ls "$T/out" | wc -l)" -eq 6 ] || fail "outputs: $(ls -a "$T/out")"
  same_frames "$T/out" "$T/one" 1 2 3 4 5 6
  no_temp_files "$T/out"
}

chunk_script_removes_only_its_stale_temps() {
  # The chunk script alone, before a fake ssdo that prints its arguments.
  "$VENV/bin/python" -c 'import sys; sys.path.insert(0, sys.argv[1]); import ssdo_outline as o; print(o.chunk_script())' \
    "$HERE" >"$T/chunk.sh" || fail "cannot read the chunk script from the template"
  mkdir "$T/bin" "$T/out"
  printf '#!/bin/sh\nprintf "%%s\\n" "$@" >"%s/args"\n' "$T" >"$T/bin/ssdo"; chmod +x "$T/bin/ssdo"
  sleep 0 & local dead=$!; wait $dead   # a pid no process has now
  local live=$$ t
  for t in .o.0003.tmp-$dead-0.exr .o.0004.tmp-$dead-7.exr .o.0005.tmp-$dead-0.exr .o.0004.tmp-$live-0.exr \
           .other.0003.tmp-$dead-0.exr .o.-002.tmp-$dead-0.exr .p.0003.tmp-$dead-0.exr .p.0004.tmp-$dead-0.exr \
           .q.7.tmp-$dead-0.exr .q.8.tmp-$dead-0.exr; do
    : >"$T/out/$t"
  done
  run_chunk() { PATH=$T/bin:$PATH bash "$T/chunk.sh" "$T/in.#.exr" "$T/out/$1" "$2" "$3" >>"$T/chunk.log" 2>&1 \
                  || fail "chunk script exit $? for $1 $2: $(cat "$T/chunk.log")"; }
  run_chunk 'o.#.exr' 3-4 ""
  run_chunk 'o.#.exr' -2--1 ""
  run_chunk 'p.%04d.exr' 1-9x2 ""
  run_chunk 'q.@.exr' 7 ""
  local want left
  want=$(printf '%s\n' .o.0004.tmp-$live-0.exr .o.0005.tmp-$dead-0.exr .other.0003.tmp-$dead-0.exr \
         .p.0004.tmp-$dead-0.exr .q.8.tmp-$dead-0.exr | sort)
  left=$(ls -A "$T/out" | sort)
  [ "$left" = "$want" ] || fail "left after the runs: $left; expected: $want"
  # ExtraArgs: words as a shell splits them; nothing expanded or run.
  run_chunk 'o.#.exr' 1-2 "--aov 'normal=N:camera' -d half \$(touch $T/ran) * --env \"/a b/sky.exr\""
  [ -e "$T/ran" ] && fail "ExtraArgs ran a command"
  want=$(printf '%s\n' "$T/in.#.exr" -o "$T/out/o.#.exr" --frames 1-2 --skip-existing --aov normal=N:camera -d half \
         '$(touch' "$T/ran)" '*' --env '/a b/sky.exr')
  [ "$(cat "$T/args")" = "$want" ] || fail "ssdo got: $(cat "$T/args")"
  # a bad quote is a usage error of the job
  PATH=$T/bin:$PATH bash "$T/chunk.sh" "$T/in.#.exr" "$T/out/o.#.exr" 1-2 "--radius '0.5" 2>"$T/err"
  [ $? -eq 2 ] && grep -q "cannot split ExtraArgs" "$T/err" || fail "bad quote: $(cat "$T/err")"
}

opencue_outline_xml() {
  sequence in 64x48
  HOME=$T "$VENV/bin/python" "$HERE/ssdo_outline.py" "$T/in.#.exr" "$T/out/o.#.exr" --frames 1-6 --chunk 2 \
    --extra-args "--samples 32 -d half" --show abc --shot sh010 >"$T/job.xml" 2>"$T/outline.err" \
    || fail "outline exit $?: $(cat "$T/outline.err")"
  [ -e "$T/.opencue" ] && fail "printing the spec left a session folder in HOME"
  $PY - "$T/job.xml" "$T" >"$T/cmd.sh" <<'PYEOF' || fail "XML spec check failed: $(head -c 2000 "$T/job.xml")"
import sys, xml.etree.ElementTree as ET
spec = ET.parse(sys.argv[1]).getroot()
assert spec.tag == "spec" and spec.findtext("show") == "abc" and spec.findtext("shot") == "sh010"
job = spec.find("job"); assert job.get("name") == "ssdo", job.attrib
layers = job.findall("layers/layer")
assert [l.get("name") for l in layers] == ["ssdo"], [l.attrib for l in layers]
layer = layers[0]
assert layer.findtext("range") == "1-6", layer.findtext("range")
assert layer.findtext("chunk") == "2", layer.findtext("chunk")
cmd = layer.findtext("cmd")
for w in ["exec ssdo", "#FRAMESPEC#", "--skip-existing", f"'{sys.argv[2]}/in.#.exr'", "'--samples 32 -d half'"]:
    assert w in cmd, (w, cmd[-400:])
print(cmd)
PYEOF
  # What RQD would run for the chunk 3-4 (it replaces the token), here through sh.
  sed 's/#FRAMESPEC#/3-4/' "$T/cmd.sh" >"$T/cmd34.sh"
  sh "$T/cmd34.sh" >"$T/task.log" 2>&1 || fail "the layer's command for 3-4 failed: $(cat "$T/task.log")"
  [ "$(ls "$T/out")" = "$(printf 'o.0003.exr\no.0004.exr')" ] || fail "chunk 3-4 wrote: $(ls -a "$T/out")"
  mkdir "$T/ref"
  "$SSDO" "$T/in.#.exr" -o "$T/ref/o.#.exr" --frames 3-4 --samples 32 -d half -q || fail "plain run"
  same_frames "$T/out" "$T/ref" 3 4
  # a stepped range goes in as OpenCue (and ssdo) write it
  HOME=$T "$VENV/bin/python" "$HERE/ssdo_outline.py" "$T/in.#.exr" "$T/out/o.#.exr" --frames 1-6x2 --chunk 5 \
    >"$T/step.xml" 2>"$T/outline.err" || fail "outline exit $?: $(cat "$T/outline.err")"
  grep -q "<range>1-6x2</range><chunk>5</chunk>" "$T/step.xml" || fail "stepped range: $(grep -o '<range>.*</chunk>' "$T/step.xml")"
}

"$case_name"
echo "PASS: $case_name"
