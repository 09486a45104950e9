#!/usr/bin/env bash
# Test of ssdo.imageio.so with Debian's real oiiotool.
#   test_oiio_plugin.sh PLUGIN_DIR SSDO_CLI OIIOTOOL EXAMPLE_DIR COMPARE_PY [FORMAT_NAME]
# Every file is written inside a fresh temp dir, removed on exit.
set -u
plugdir=$1 cli=$2 oiiotool=$3 example=$4 compare=$5 format=${6:-ssdo}
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok: $*"; }
export OIIO_LIBRARY_PATH=$plugdir
# The CLI runs with the plugin on its path too: ssdo's metadata is named "ssdo/…", not
# "ssdo:…", which OIIO would take for this format's own and drop in other writers.
run_cli() { "$cli" "$@"; }
file_meta=--metadata

# 1. The example recipe, read by oiiotool from another working directory, equals the
#    CLI run with the same settings: SSDO channels and pass-through bit-identical.
mkdir -p "$tmp/elsewhere"
( cd "$tmp/elsewhere" && "$oiiotool" "$example/example.ssdo" -o "$tmp/out.exr" ) > "$tmp/log1" 2>&1 \
  || { cat "$tmp/log1"; fail "oiiotool example.ssdo -o out.exr"; }
run_cli -q --radius 0.5 --samples 32 --interleave 2 --line 4 --effects ao,direct,indirect \
  --env "$example/sky_32x16.exr" --env-up y --env-rotate 30 "$example/spheres_64x48.exr" -o "$tmp/cli.exr" \
  || fail "ssdo CLI run"
if [ -f "$tmp/out.exr" ] && [ -f "$tmp/cli.exr" ]; then
  "$py" "$compare" $file_meta "$tmp/out.exr" "$tmp/cli.exr" && ok "oiiotool recipe == CLI" || fail "oiiotool recipe != CLI"
  # The image the reader presents (read in-process through OIIO, no writer in between):
  # pixels and the ssdo/version / ssdo/settings metadata equal the CLI's output.
  ( cd "$tmp/elsewhere" && "$py" "$compare" --metadata "$example/example.ssdo" "$tmp/cli.exr" ) \
    && ok "reader image + metadata == CLI" || fail "reader image/metadata != CLI"
fi

# 2. The recipe from a relative path (cwd = the example's folder's parent).
( cd "$example/.." && "$oiiotool" "example/example.ssdo" -o "$tmp/out_rel.exr" ) > "$tmp/log2" 2>&1 \
  && "$py" "$compare" --ssdo-only "$tmp/out_rel.exr" "$tmp/cli.exr" >/dev/null \
  && ok "relative recipe path" || { cat "$tmp/log2"; fail "relative recipe path"; }

# 3. A layer subset without pass-through, a constant environment, bent normals; recipe in
#    another folder naming the source by a relative path that climbs out of it.
mkdir -p "$tmp/recipes/sub" "$tmp/shots"
cp "$example/spheres_64x48.exr" "$tmp/shots/shot.exr"
cat > "$tmp/recipes/sub/subset.ssdo" <<JSON
{"source": "../../shots/shot.exr", "pass_through": false, "layers": ["SSAO", "SSDO_bent", "SSDO_beauty"],
 "settings": {"radius": 0.75, "samples": 16, "blur": "on", "env_color": [0.5, 0.6, 0.7], "bent": true,
              "seed": 7, "threads": 2}}
JSON
( cd "$tmp" && "$oiiotool" recipes/sub/subset.ssdo -o "$tmp/subset.exr" ) > "$tmp/log3" 2>&1 \
  || { cat "$tmp/log3"; fail "subset recipe"; }
run_cli -q --radius 0.75 --samples 16 --env-color 0.5,0.6,0.7 --bent --seed 7 "$tmp/shots/shot.exr" \
  -o "$tmp/cli_subset.exr" || fail "CLI subset run"
if [ -f "$tmp/subset.exr" ]; then
  "$py" "$compare" --channels=SSAO.Y,SSDO_beauty.R,SSDO_beauty.G,SSDO_beauty.B,SSDO_bent.X,SSDO_bent.Y,SSDO_bent.Z \
    $file_meta "$tmp/subset.exr" "$tmp/cli_subset.exr" && ok "layer subset, no pass-through" || fail "layer subset"
fi

# 3b. A cropped source (data window inside the display window, at an offset).
"$oiiotool" "$example/spheres_64x48.exr" --crop 40x30+10+8 -o "$tmp/shots/crop.exr" || fail "making crop.exr"
printf '{"source": "crop.exr", "settings": {"samples": 16, "env_rotate": 45}}' > "$tmp/shots/crop.ssdo"
"$oiiotool" "$tmp/shots/crop.ssdo" -o "$tmp/crop_out.exr" > "$tmp/log3b" 2>&1 || { cat "$tmp/log3b"; fail "crop recipe"; }
run_cli -q --samples 16 --env-rotate 45 "$tmp/shots/crop.exr" -o "$tmp/cli_crop.exr" || fail "CLI crop run"
[ -f "$tmp/crop_out.exr" ] && { "$py" "$compare" $file_meta "$tmp/crop_out.exr" "$tmp/cli_crop.exr" \
  && ok "cropped source (data window 40x30+10+8)" || fail "cropped source"; }

# 3d. Colour management and the mesh peel: the recipe's settings spelled as the CLI's
#     options (paths relative to the recipe) give the CLI's bits and metadata.
mkdir -p "$tmp/cc"
cp "$(dirname "$0")/../../ocio/config.ocio" "$tmp/cc/studio.ocio"
run_cli -q scene cornell --size 48x36 -o "$tmp/cc/shot.exr" --mesh "$tmp/cc/cornell.obj" || fail "making the scene"
cat > "$tmp/cc/cc.ssdo" <<JSON
{"source": "shot.exr",
 "settings": {"samples": 16, "colorconfig": "studio.ocio", "working_space": "ACEScg",
              "aov_colorspace": "srgb_texture", "output_colorspace": "ACEScg", "peel": "mesh",
              "mesh": "cornell.obj"}}
JSON
( cd "$tmp" && "$oiiotool" cc/cc.ssdo -o "$tmp/cc_out.exr" ) > "$tmp/log3d" 2>&1 || { cat "$tmp/log3d"; fail "colour + mesh recipe"; }
run_cli -q --samples 16 --colorconfig "$tmp/cc/studio.ocio" --working-space ACEScg --aov-colorspace srgb_texture \
  --output-colorspace ACEScg --peel mesh --mesh "$tmp/cc/cornell.obj" "$tmp/cc/shot.exr" -o "$tmp/cli_cc.exr" \
  || fail "CLI colour + mesh run"
[ -f "$tmp/cc_out.exr" ] && { "$py" "$compare" $file_meta "$tmp/cc_out.exr" "$tmp/cli_cc.exr" \
  && ok "colorconfig + working_space + peel mesh == CLI" || fail "colorconfig + working_space + peel mesh"; }

# 3c. valid_file(): the extension and a JSON object, nothing else.
printf '{"source": ' > "$tmp/broken.ssdo"
"$py" - "$example" "$tmp" <<'PY' && ok "valid_file" || fail "valid_file"
import sys, OpenImageIO as oiio
example, tmp = sys.argv[1:]
inp = oiio.ImageInput.create("ssdo")
assert inp is not None, oiio.geterror()
assert inp.valid_file(example + "/example.ssdo")
assert not inp.valid_file(tmp + "/broken.ssdo")
assert not inp.valid_file(example + "/spheres_64x48.exr")
assert not inp.valid_file(tmp + "/does_not_exist.ssdo")
PY

# 4. oiiotool --info sees the recipe's channels and metadata.
info=$("$oiiotool" --info -v "$example/example.ssdo" 2>&1)
echo "$info" | grep -q "SSDO_beauty.B" && echo "$info" | grep -q "ssdo/settings" \
  && ok "oiiotool --info" || { echo "$info"; fail "oiiotool --info"; }

# 5. Broken recipes: non-zero exit, and the message names the recipe and the problem.
expect_error() {  # NAME CONTENT PATTERN
  local name=$1 content=$2 pattern=$3
  printf '%s' "$content" > "$tmp/$name"
  local out rc
  out=$(cd "$tmp" && "$oiiotool" "$tmp/$name" -o "$tmp/bad.exr" 2>&1)
  rc=$?
  if [ $rc -eq 0 ]; then fail "$name: exit code 0"; echo "$out"; return; fi
  if ! grep -qF "$tmp/$name" <<<"$out"; then fail "$name: message does not name the recipe"; echo "$out"; return; fi
  if ! grep -qiE "$pattern" <<<"$out"; then fail "$name: message does not say '$pattern'"; echo "$out"; return; fi
  [ -e "$tmp/bad.exr" ] && { fail "$name: an output was written"; rm -f "$tmp/bad.exr"; return; }
  ok "$name: rc=$rc, $(grep -m1 -F "$tmp/$name" <<<"$out")"
}
expect_error bad_json.ssdo '{"source": "x.exr", "settings": {' 'JSON'
expect_error unknown_key.ssdo "{\"source\": \"$example/spheres_64x48.exr\", \"sorce\": 1}" 'unknown key "sorce"'
expect_error unknown_setting.ssdo "{\"source\": \"$example/spheres_64x48.exr\", \"settings\": {\"radiuss\": 1}}" "unknown setting 'radiuss'"
expect_error bad_value.ssdo "{\"source\": \"$example/spheres_64x48.exr\", \"settings\": {\"samples\": 0}}" "samples"
expect_error no_source.ssdo '{"settings": {"radius": 1}}' 'missing "source"'
expect_error missing_file.ssdo '{"source": "nope/missing.exr"}' 'missing\.exr'
expect_error not_object.ssdo '[1, 2]' 'JSON object'
expect_error missing_env.ssdo "{\"source\": \"$example/spheres_64x48.exr\", \"settings\": {\"env\": \"no_sky.exr\"}}" 'no_sky\.exr'
expect_error bad_layer.ssdo "{\"source\": \"$example/spheres_64x48.exr\", \"layers\": [\"SSDO_bent\"]}" 'not computed'

if [ $fails -ne 0 ]; then
  echo "$fails check(s) failed"
  exit 1
fi
echo "all OIIO plugin checks passed"
