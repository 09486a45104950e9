#!/usr/bin/env bash
# CLI regression cases: small input → expected output, on the real binary.
# usage: cli_tests.sh CASE /path/to/ssdo
set -u
case_name=$1
SSDO=$2
T=$(mktemp -d "${TMPDIR:-/tmp}/ssdo_cli_${case_name}_XXXXXX")
trap 'rm -rf "$T"' EXIT
fail() { echo "FAIL: $case_name: $*" >&2; exit 1; }
# /usr/bin/python3 carries Debian's OpenImageIO module (the python3 first on PATH may not).
PY=/usr/bin/python3

small_scene() { "$SSDO" scene "${1:-spheres}" --size "${2:-96x72}" -o "$T/aovs.exr" -q || fail "scene failed"; }

help_lists_every_option() {
  out=$("$SSDO" --help) || fail "--help exit $?"
  for o in --radius --samples --interleave --line --blur --sender-area --effects --env --env-color \
           --env-up --env-rotate --threads -v -q -o --preview; do
    grep -q -- "$o" <<<"$out" || fail "--help does not list $o"
  done
  grep -q '\[1\]' <<<"$out" || fail "--help shows no defaults"
}

usage_errors_exit_2() {
  "$SSDO" >/dev/null 2>&1; [ $? -eq 2 ] || fail "no args should exit 2"
  "$SSDO" in.exr >/dev/null 2>&1; [ $? -eq 2 ] || fail "missing -o should exit 2"
  "$SSDO" --bogus in.exr -o o.exr >/dev/null 2>&1; [ $? -eq 2 ] || fail "unknown option should exit 2"
  err=$("$SSDO" --radius -3 in.exr -o o.exr 2>&1); [ $? -eq 2 ] || fail "bad radius should exit 2"
  grep -q "radius" <<<"$err" || fail "bad radius error does not name the setting: $err"
}

scene_writes_aovs() {
  small_scene cornell 64x48
  "$SSDO" scene pillars --size 32x24 -o "$T/p.exr" --mesh "$T/p.obj" -q || fail "pillars failed"
  [ -s "$T/p.obj" ] || fail "no OBJ written"
  $PY - "$T/aovs.exr" <<'PYEOF' || fail "AOV file check failed"
import sys, OpenImageIO as oiio
inp = oiio.ImageInput.open(sys.argv[1]); spec = inp.spec()
names = set(spec.channelnames)
need = {"P.X","P.Y","P.Z","N.X","N.Y","N.Z","Z","albedo.R","albedo.G","albedo.B","direct.R","direct.G","direct.B","A"}
missing = need - names
assert not missing, missing
assert spec.width == 64 and spec.height == 48
PYEOF
}

run_writes_layers() {
  small_scene
  "$SSDO" "$T/aovs.exr" -o "$T/out.exr" --preview "$T/out.png" -q || fail "run failed"
  [ -s "$T/out.png" ] || fail "no preview"
  ls -a "$T" | grep -q tmp && fail "temp file left behind"
  $PY - "$T/out.exr" <<'PYEOF' || fail "output check failed"
import sys, OpenImageIO as oiio, numpy as np
inp = oiio.ImageInput.open(sys.argv[1]); spec = inp.spec()
names = list(spec.channelnames)
for c in ["SSAO.Y","SSDO_direct.R","SSDO_indirect.R","SSDO_beauty.R","P.X","N.Z","A"]:
    assert c in names, (c, names)
px = inp.read_image("float")
ao = px[..., names.index("SSAO.Y")]
new = [i for i, n in enumerate(names) if n.startswith("SSAO") or n.startswith("SSDO_")]
assert np.isfinite(px[..., new]).all()   # pass-through Z keeps the renderer's inf sky
assert ao.min() >= 0 and ao.max() <= 1
assert ao.min() < 0.9, "no occlusion at all on the spheres scene"
assert spec.get_string_attribute("ssdo:version") != ""
PYEOF
}

missing_channel_names_it() {
  $PY - "$T/nonormal.exr" <<'PYEOF' || fail "could not write fixture"
import sys, OpenImageIO as oiio, numpy as np
spec = oiio.ImageSpec(8, 8, 3, "float"); spec.channelnames = ("P.X","P.Y","P.Z")
out = oiio.ImageOutput.create(sys.argv[1]); out.open(sys.argv[1], spec)
out.write_image(np.zeros((8,8,3), np.float32)); out.close()
PYEOF
  err=$("$SSDO" "$T/nonormal.exr" -o "$T/out.exr" 2>&1); rc=$?
  [ $rc -eq 1 ] || fail "expected exit 1, got $rc"
  grep -q "ssdo: error: .*nonormal.exr" <<<"$err" || fail "error does not name the file: $err"
  grep -qi "normal" <<<"$err" || fail "error does not name the missing role: $err"
  [ -e "$T/out.exr" ] && fail "output written despite the error"
  true
}

unreadable_file_says_why() {
  printf 'not an exr' > "$T/bad.exr"
  err=$("$SSDO" "$T/bad.exr" -o "$T/out.exr" 2>&1); rc=$?
  [ $rc -eq 1 ] || fail "expected exit 1, got $rc"
  grep -q "bad.exr" <<<"$err" || fail "error does not name the file: $err"
  err=$("$SSDO" "$T/absent.exr" -o "$T/out.exr" 2>&1); rc=$?
  [ $rc -eq 1 ] || fail "missing file: expected exit 1, got $rc"
  grep -q "absent.exr" <<<"$err" || fail "error does not name the missing file: $err"
}

open_plane_ao_is_one() {
  # A plane seen from above with nothing else in the scene: every sample is open.
  $PY - "$T/plane.exr" <<'PYEOF' || fail "could not write plane"
import sys, OpenImageIO as oiio, numpy as np
W, H = 48, 32
f = 0.5 * W / np.tan(np.radians(30))
ys, xs = np.mgrid[0:H, 0:W] + 0.5
depth = 5.0
# camera at the origin looking down -z (identity worldToCamera with z flipped: +z forward)
X = (xs - W/2) / f * depth; Y = -(ys - H/2) / f * depth; Z = -depth * np.ones_like(X)
P = np.stack([X, Y, Z], -1).astype(np.float32)
N = np.zeros_like(P); N[..., 2] = 1
px = np.concatenate([P, N], -1)
spec = oiio.ImageSpec(W, H, 6, "float"); spec.channelnames = ("P.X","P.Y","P.Z","N.X","N.Y","N.Z")
w2c = [1,0,0,0, 0,1,0,0, 0,0,-1,0, 0,0,0,1]
# worldToNDC: camera (+z forward) -> NDC with (0,0) top-left
k = [f/W, 0, 0, 0,  0, -f/H, 0, 0,  0.5, 0.5, 1, 1,  0, 0, 0, 0]
A = np.array(w2c, float).reshape(4,4); K = np.array(k, float).reshape(4,4)
spec.attribute("worldToCamera", oiio.TypeDesc("matrix"), tuple(A.flatten()))
spec.attribute("worldToNDC", oiio.TypeDesc("matrix"), tuple((A @ K).flatten()))
out = oiio.ImageOutput.create(sys.argv[1]); out.open(sys.argv[1], spec); out.write_image(px); out.close()
PYEOF
  "$SSDO" "$T/plane.exr" -o "$T/out.exr" --effects ao -q || fail "run failed"
  $PY - "$T/out.exr" <<'PYEOF' || fail "AO of an open plane is not 1"
import sys, OpenImageIO as oiio, numpy as np
inp = oiio.ImageInput.open(sys.argv[1]); names = list(inp.spec().channelnames)
ao = inp.read_image("float")[..., names.index("SSAO.Y")]
# Exact: every sample lies above the plane, so none can be occluded (tolerance 1e-6 is float noise).
assert abs(ao - 1).max() < 1e-6, abs(ao - 1).max()
PYEOF
}

deterministic_across_threads() {
  small_scene cornell 80x60
  "$SSDO" "$T/aovs.exr" -o "$T/t1.exr" --threads 1 -q || fail "t1"
  "$SSDO" "$T/aovs.exr" -o "$T/t2.exr" --threads 2 -q || fail "t2"
  "$SSDO" "$T/aovs.exr" -o "$T/t0.exr" --threads 0 -q || fail "t0"
  $PY - "$T/t1.exr" "$T/t2.exr" "$T/t0.exr" <<'PYEOF' || fail "outputs differ across thread counts"
import sys, OpenImageIO as oiio, numpy as np
a = [oiio.ImageInput.open(p).read_image("float") for p in sys.argv[1:]]
assert all(np.array_equal(a[0], x, equal_nan=True) for x in a[1:])
PYEOF
}

refuses_overwriting_input() {
  small_scene
  cp "$T/aovs.exr" "$T/keep.exr"
  "$SSDO" "$T/aovs.exr" -o "$T/aovs.exr" -q 2>/dev/null; rc=$?
  [ $rc -ne 0 ] || fail "overwriting the input was allowed"
  cmp -s "$T/aovs.exr" "$T/keep.exr" || fail "input was modified"
}

no_clobber() {
  small_scene
  echo keep > "$T/out.exr"
  "$SSDO" "$T/aovs.exr" -o "$T/out.exr" --no-clobber -q 2>/dev/null; rc=$?
  [ $rc -eq 1 ] || fail "expected exit 1 with --no-clobber, got $rc"
  [ "$(cat "$T/out.exr")" = keep ] || fail "existing output was overwritten"
}

sequence_corrupt_middle_frame() {
  for f in 0001 0002 0003; do "$SSDO" scene spheres --size 64x48 -o "$T/shot.$f.exr" -q || fail "scene"; done
  head -c 2000 "$T/shot.0002.exr" > "$T/cut" && mv "$T/cut" "$T/shot.0002.exr"
  err=$("$SSDO" "$T/shot.#.exr" -o "$T/out.#.exr" --frames 1-3 2>&1); rc=$?
  [ $rc -eq 1 ] || fail "expected exit 1, got $rc ($err)"
  [ -s "$T/out.0001.exr" ] && [ -s "$T/out.0003.exr" ] || fail "good frames not written: $(ls "$T")"
  [ -e "$T/out.0002.exr" ] && fail "a corrupt frame produced an output"
  grep -q "shot.0002.exr" <<<"$err" || fail "error does not name frame 2: $err"
  ls -a "$T" | grep -qi tmp && fail "temp files left: $(ls -a "$T")"
  grep -q "3 frames: 2 done, 1 failed" <<<"$err" || fail "no summary: $err"
  true
}

sequence_patterns() {
  for f in 7 8 9; do "$SSDO" scene cornell --size 32x24 -o "$(printf "$T/a.%04d.exr" $f)" -q || fail "scene"; done
  "$SSDO" "$T/a.%04d.exr" -o "$T/b.%04d.exr" --frames 7-9x2 -q || fail "%04d pattern"
  [ -s "$T/b.0007.exr" ] && [ -s "$T/b.0009.exr" ] && [ ! -e "$T/b.0008.exr" ] || fail "--frames 7-9x2 wrong: $(ls "$T")"
  # no --frames: the frames on disk
  "$SSDO" "$T/a.#.exr" -o "$T/c.#.exr" -q || fail "scan"
  [ -s "$T/c.0008.exr" ] || fail "scan missed frame 8"
  "$SSDO" scene cornell --size 32x24 -o "$T/d.5.exr" -q
  "$SSDO" "$T/d.@.exr" -o "$T/e.@.exr" --frames 5 -q || fail "@ pattern"
  [ -s "$T/e.5.exr" ] || fail "@ pattern output"
  # a missing frame fails alone
  "$SSDO" "$T/a.#.exr" -o "$T/f.#.exr" --frames 6-7 -q 2>/dev/null; [ $? -eq 1 ] || fail "missing frame should exit 1"
  [ -s "$T/f.0007.exr" ] || fail "frame 7 not written when 6 was missing"
}

killed_run_resumes_with_skip_existing() {
  for f in 1 2 3 4; do "$SSDO" scene spheres --size 320x240 -o "$T/k.000$f.exr" -q || fail scene; done
  "$SSDO" "$T/k.#.exr" -o "$T/o.#.exr" --frames 1-4 --samples 64 --interleave 1 --threads 1 -q &
  pid=$!
  sleep 1; kill -9 $pid 2>/dev/null; wait $pid 2>/dev/null
  # whatever finished is complete; nothing partial carries a final name
  for f in "$T"/o.*.exr; do
    [ -e "$f" ] || continue
    $PY -c "import sys, OpenImageIO as o; i=o.ImageInput.open(sys.argv[1]); assert i is not None and i.read_image('float') is not None" "$f" \
      || fail "partial final file $f"
  done
  "$SSDO" "$T/k.#.exr" -o "$T/o.#.exr" --frames 1-4 --samples 64 --interleave 1 --skip-existing -q || fail "resume failed"
  for f in 1 2 3 4; do [ -s "$T/o.000$f.exr" ] || fail "frame $f missing after resume"; done
}

"$case_name"
echo "PASS: $case_name"
