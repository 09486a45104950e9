#!/usr/bin/python3
# RMSE of ssdo's layers against the Cycles fixture's ray-traced passes:
# SSAO.Y ~ AO, SSDO_direct ~ DiffDir, SSDO_indirect ~ DiffInd. Cycles' AO/lighting
# passes are pixel-filtered and its geometry passes are not, so pixels within 2 px of a
# depth discontinuity (silhouettes) and background pixels are left out.
# Usage: /usr/bin/python3 tests/tools/compare_cycles.py OUT.exr [--json]
# (OUT.exr: ssdo's output with the fixture's passes passed through, as ssdo writes it.)
import sys, json
import numpy as np
import OpenImageIO as oiio

def load(path):
    # Every part's channels (ssdo writes its layers to part 0 and passes the input's
    # parts through after it); a name seen twice keeps its first part.
    inp = oiio.ImageInput.open(path)
    if inp is None:
        sys.exit("cannot open " + path)
    names, planes, sub = [], [], 0
    while inp.seek_subimage(sub, 0):
        spec = inp.spec()
        px = inp.read_image(sub, 0, 0, spec.nchannels, "float")
        for c, n in enumerate(spec.channelnames):
            if n not in names:
                names.append(n)
                planes.append(px[..., c])
        sub += 1
    inp.close()
    return names, np.stack(planes, -1)

names, px = load(sys.argv[1])
ch = lambda n: px[..., names.index(n)]
rgb = lambda l: np.stack([ch(l + "." + c) for c in "RGB"], -1)
z = ch("ViewLayer.Depth.Z")
fg = z < 1e9
# silhouettes: relative depth jump to any 8-neighbour > 5 %, dilated by 2 px
zz = np.where(fg, z, 1e10)
edge = np.zeros_like(fg)
for dy in (-1, 0, 1):
    for dx in (-1, 0, 1):
        sh = np.roll(np.roll(zz, dy, 0), dx, 1)
        edge |= np.abs(sh - zz) > 0.05 * np.minimum(sh, zz)
for _ in range(2):
    e = edge.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            e |= np.roll(np.roll(edge, dy, 0), dx, 1)
    edge = e
mask = fg & ~edge
res = {"pixels": int(mask.sum())}
def rmse(a, b):
    d = (a - b)[mask]
    return float(np.sqrt(np.mean(d * d)))
if "SSAO.Y" in names:
    res["SSAO_vs_AO_rmse"] = rmse(ch("SSAO.Y"), ch("ViewLayer.AO.R"))
    res["SSAO_mean"] = float(ch("SSAO.Y")[mask].mean()); res["AO_mean"] = float(ch("ViewLayer.AO.R")[mask].mean())
if "SSDO_direct.R" in names:
    res["direct_vs_DiffDir_rmse"] = rmse(rgb("SSDO_direct"), rgb("ViewLayer.DiffDir"))
    res["direct_mean"] = float(rgb("SSDO_direct")[mask].mean()); res["DiffDir_mean"] = float(rgb("ViewLayer.DiffDir")[mask].mean())
if "SSDO_indirect.R" in names:
    res["indirect_vs_DiffInd_rmse"] = rmse(rgb("SSDO_indirect"), rgb("ViewLayer.DiffInd"))
    res["indirect_mean"] = float(rgb("SSDO_indirect")[mask].mean()); res["DiffInd_mean"] = float(rgb("ViewLayer.DiffInd")[mask].mean())
if "--json" in sys.argv:
    print(json.dumps(res))
else:
    for k, v in res.items():
        print(f"{k:28s} {v:.4f}" if isinstance(v, float) else f"{k:28s} {v}")
