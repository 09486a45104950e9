"""Helpers of the CLI cases' Python checks (cli_tests.sh puts this folder on PYTHONPATH)."""
import OpenImageIO as oiio
import numpy as np


def channels(path, part=0):
    """Names and pixels (H, W, C float32) of one part."""
    i = oiio.ImageInput.open(path)
    assert i is not None, oiio.geterror()
    assert i.seek_subimage(part, 0), (path, part)
    names = list(i.spec().channelnames)
    px = i.read_image("float")
    i.close()
    return names, px


def layer(path, name, part=0):
    """One layer: 'SSAO' as (H, W), a colour or vector layer as (H, W, 3)."""
    names, px = channels(path, part)
    for suffix in ("RGB", "XYZ"):
        if name + "." + suffix[0] in names:
            return np.stack([px[..., names.index(name + "." + c)] for c in suffix], -1)
    if name + ".Y" in names:
        return px[..., names.index(name + ".Y")]
    raise KeyError((path, name, names))


def spec(path, part=0):
    i = oiio.ImageInput.open(path)
    assert i.seek_subimage(part, 0)
    s = i.spec()
    i.close()
    return s


def write(path, names, planes, fmt="float", attrs=None):
    s = oiio.ImageSpec(planes[0].shape[1], planes[0].shape[0], len(names), fmt)
    s.channelnames = tuple(names)
    for k, v in (attrs or {}).items():
        s.attribute(k, *v) if isinstance(v, tuple) else s.attribute(k, v)
    o = oiio.ImageOutput.create(path)
    assert o.open(path, s), o.geterror()
    assert o.write_image(np.stack(planes, -1).astype(np.float32 if fmt == "float" else np.uint8))
    o.close()


def open_plane(path, W=48, H=32, depth=5.0):
    """A floor seen from straight above by a pinhole camera (60° horizontal fov): nothing
    can occlude it. Generic layout, OpenEXR camera matrices."""
    f = 0.5 * W / np.tan(np.radians(30))
    ys, xs = np.mgrid[0:H, 0:W] + 0.5
    X = (xs - W / 2) / f * depth
    Y = -(ys - H / 2) / f * depth
    Z = -depth * np.ones_like(X)
    w2c = np.array([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1], float).reshape(4, 4)
    K = np.array([f / W, 0, 0, 0, 0, -f / H, 0, 0, 0.5, 0.5, 1, 1, 0, 0, 0, 0], float).reshape(4, 4)
    one = np.ones_like(X)
    write(path, ["P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "albedo.R", "albedo.G", "albedo.B", "A"],
          [X, Y, Z, 0 * X, 0 * X, one, 0.5 * one, 0.5 * one, 0.5 * one, one],
          attrs={"worldToCamera": ("matrix", tuple(w2c.flatten())),
                 "worldToNDC": ("matrix", tuple((w2c @ K).flatten()))})
