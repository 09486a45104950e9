#!/usr/bin/python3
"""compare_exr.py A B [--channels=EXACT_LIST] [--ssdo-only] [--metadata]

Compares two images channel by channel, by name (the files may order channels
differently). A and B are anything OIIO reads: an EXR, or a *.ssdo recipe when the
plugin is on OIIO_LIBRARY_PATH. The SSDO channels (SSAO.*, SSDO_*.*) must be
bit-identical; so must the pass-through channels both hold. With --ssdo-only only the
SSDO channels are compared (and must be the same set). --channels=A,B,C requires A to
hold exactly those channels, in that order. --metadata also requires equal
values of every "ssdo/..." attribute of B (the CLI's 9 keys). Exits non-zero with a message on the first difference.
"""
import sys

import numpy as np
import OpenImageIO as oiio


def load(path):
    """The first subimage's spec, and the channels of every flat subimage by name (the CLI
    writes the result in part 0 and the input's parts after it)."""
    inp = oiio.ImageInput.open(path)
    if inp is None:
        sys.exit(f"compare_exr: cannot open {path}: {oiio.geterror()}")
    spec0 = inp.spec()
    channels = {}
    si = 0
    while inp.seek_subimage(si, 0):
        spec = inp.spec()
        if not spec.deep:
            pixels = inp.read_image(si, 0, 0, spec.nchannels, oiio.FLOAT)
            err = inp.geterror()
            if pixels is None or err:
                sys.exit(f"compare_exr: cannot read {path} subimage {si}: {err}")
            pixels = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
            for c, name in enumerate(spec.channelnames):
                channels.setdefault(name, pixels[:, :, c])
        si += 1
    inp.close()
    return spec0, channels


def is_ssdo(name):
    return name.startswith("SSAO.") or name.startswith("SSDO_")


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    opts = [a for a in argv if a.startswith("--")]
    ssdo_only = "--ssdo-only" in opts
    metadata = "--metadata" in opts
    exact = None
    for o in opts:
        if o.startswith("--channels="):
            exact = o.split("=", 1)[1].split(",")
    a_path, b_path = args
    sa, a = load(a_path)
    sb, b = load(b_path)
    if exact is not None and list(sa.channelnames) != exact:
        sys.exit(f"compare_exr: {a_path} channels {list(sa.channelnames)}, expected {exact}")
    for what in ("x", "y", "width", "height", "full_x", "full_y", "full_width", "full_height"):
        if getattr(sa, what) != getattr(sb, what):
            sys.exit(f"compare_exr: {what} differs: {getattr(sa, what)} vs {getattr(sb, what)}")
    sa_ssdo = sorted(n for n in a if is_ssdo(n))
    sb_ssdo = sorted(n for n in b if is_ssdo(n))
    if not sa_ssdo:
        sys.exit(f"compare_exr: {a_path} holds no SSDO channel")
    if exact is None and sa_ssdo != sb_ssdo:
        sys.exit(f"compare_exr: SSDO channels differ: {sa_ssdo} vs {sb_ssdo}")
    names = [n for n in a if n in b and (is_ssdo(n) or not ssdo_only)]
    if not ssdo_only and exact is None and sorted(a) != sorted(b):
        sys.exit(f"compare_exr: channel sets differ: {sorted(a)} vs {sorted(b)}")
    for n in names:
        x, y = a[n], b[n]
        if not np.array_equal(x.view(np.uint32), y.view(np.uint32)):
            d = np.abs(x.astype(np.float64) - y.astype(np.float64))
            bad = int(np.count_nonzero(x.view(np.uint32) != y.view(np.uint32)))
            sys.exit(f"compare_exr: channel {n}: {bad} pixels differ (max |diff| {np.nanmax(d):g})")
    # Every ssdo/* key the CLI (B) writes: version, visibility, settings, camera, preset,
    # environment, colorconfig, colorspaces, plan.
    keys = sorted({p.name for p in sb.extra_attribs if p.name.startswith("ssdo/")} | {"ssdo/version"})
    for attr in keys if metadata else ():
        va, vb = sa.getattribute(attr), sb.getattribute(attr)
        if va is None or va != vb:
            sys.exit(f"compare_exr: metadata {attr} differs: {va!r} vs {vb!r}")
    print(f"compare_exr: {len(names)} channels bit-identical{' and ssdo metadata equal' if metadata else ''} ({', '.join(sorted(n for n in names if is_ssdo(n)))})")


if __name__ == "__main__":
    main(sys.argv[1:])
