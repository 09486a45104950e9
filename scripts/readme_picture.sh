#!/usr/bin/env bash
# Makes docs/demo.png, the README's picture, from the demo's output (run scripts/demo.sh
# first): SSAO | SSDO_direct | SSDO_indirect (×4) | SSDO_beauty (with the renderer's sun, ×0.6).
set -euo pipefail
cd "$(dirname "$0")/.."
D=demo
# SSAO is shown linear (it is data); the light layers get the sRGB-ish 1/2.2 curve.
oiiotool $D/ssdo.exr --ch SSAO.Y,SSAO.Y,SSAO.Y --powc 2.2 -o $D/p_ao.exr
oiiotool $D/ssdo.exr --ch SSDO_direct.R,SSDO_direct.G,SSDO_direct.B -o $D/p_dir.exr
oiiotool $D/ssdo.exr --ch SSDO_indirect.R,SSDO_indirect.G,SSDO_indirect.B --mulc 4 -o $D/p_ind.exr
oiiotool $D/ssdo.exr --ch SSDO_beauty.R,SSDO_beauty.G,SSDO_beauty.B --mulc 0.6 -o $D/p_bty.exr
oiiotool $D/p_ao.exr $D/p_dir.exr $D/p_ind.exr $D/p_bty.exr --mosaic:pad=4 4x1 --clamp:min=0 --powc 0.4545 \
  --resize 1280x0 -d uint8 -o docs/demo.png
echo "wrote docs/demo.png"
