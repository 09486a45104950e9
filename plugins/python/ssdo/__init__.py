# SPDX-License-Identifier: Apache-2.0
"""Screen-Space Directional Occlusion (Ritschel, Grosch, Seidel 2009) for renderer AOVs.

    import ssdo
    ssdo.process_file("shot.exr", "shot_ssdo.exr", radius=0.5, samples=32)
    layers = ssdo.compute(P, N, albedo=A, direct=D, camera=ssdo.Camera.perspective_fov(W, H, 50))
    out = ssdo.compute_imagebuf(OpenImageIO.ImageBuf("shot.exr"), radius=0.5)

Settings are keyword arguments spelled as the CLI spells its options (radius, samples,
interleave, line, blur, blur_radius, bias, range_check, thickness, sender_area, effects, multibounce,
bent, beauty_direct, seed, env, env_color, env_up, env_rotate, preset, aov, threads,
colorconfig, working_space, aov_colorspace, output_colorspace, env_colorspace, peel, mesh,
peel_thickness, view, layers_from) or as
ssdo.Settings fields (line_steps, bent_normals, beauty_include_direct, ...), defaults
those of the CLI; settings=ssdo.Settings(...) gives a base the keywords override.
A failed call raises ssdo.Error (a RuntimeError) with the library's message.
"""

from ._ssdo import (  # noqa: F401  (re-exported)
    EFFECT_AO,
    EFFECT_ALL,
    EFFECT_DIRECT,
    EFFECT_INDIRECT,
    Camera,
    Error,
    Settings,
    __version__,
    check_setting,
    compute,
    inspect,
    options,
    process_file,
    process_image,
    version,
)

__all__ = [
    "EFFECT_AO", "EFFECT_ALL", "EFFECT_DIRECT", "EFFECT_INDIRECT", "Camera", "Error", "Settings",
    "__version__", "check_setting", "compute", "compute_imagebuf", "inspect", "options", "process_file",
    "process_image", "version",
]


# The SSDO channels in the order the CLI writes them.
_SSDO_CHANNELS = (
    "SSAO.Y",
    "SSDO_direct.R", "SSDO_direct.G", "SSDO_direct.B",
    "SSDO_indirect.R", "SSDO_indirect.G", "SSDO_indirect.B",
    "SSDO_beauty.R", "SSDO_beauty.G", "SSDO_beauty.B",
    "SSDO_bent.X", "SSDO_bent.Y", "SSDO_bent.Z",
)


def _attribute(p, oiio):
    """One ParamValue of an ImageSpec as (name, kind, value) for process_image."""
    base = oiio.TypeDesc(p.type).basetype
    if base == oiio.STRING:
        kind = "string"
    elif base == oiio.FLOAT:
        kind = "float"
    elif base == oiio.DOUBLE:
        kind = "double"
    elif base in (oiio.INT, oiio.UINT):
        kind = "int"
    else:
        return (p.name, "other", None)
    value = p.value
    if kind == "string" and not isinstance(value, str):
        return (p.name, "other", None)  # a string array
    return (p.name, kind, value)


def compute_imagebuf(imagebuf, **settings):
    """compute_imagebuf(imagebuf, **settings) -> OpenImageIO.ImageBuf

    Runs ssdo on an OpenImageIO.ImageBuf holding renderer AOVs (as a file would: the
    channel names and the worldToCamera / worldToNDC metadata find the AOVs and the
    camera, exactly as for process_file) and returns a new ImageBuf with the input's
    channels followed by the SSDO layers (SSAO.Y, SSDO_direct.RGB, SSDO_indirect.RGB,
    SSDO_beauty.RGB[, SSDO_bent.XYZ]), float pixels, the input's windows and metadata plus
    the ssdo/* metadata the CLI writes. Keywords: those of process_file (pass_through=False
    leaves out the input's channels; half=True rounds the new layers to half).

    The pixels go to the library in memory (process_image): no file is written or read
    for them, and the layers are bit-identical to `ssdo IN.exr -o OUT.exr` on the same
    pixels and settings. An ImageBuf holds one subimage: AOVs in further parts of a
    multi-part file, and its further depth layers, are not seen (give layers_from=PATH).
    """
    import numpy as np  # OIIO's Python module returns numpy arrays
    import OpenImageIO as oiio  # Debian's python3-openimageio; only this function needs it

    if not isinstance(imagebuf, oiio.ImageBuf):
        raise TypeError(f"compute_imagebuf() needs an OpenImageIO.ImageBuf, got {type(imagebuf).__name__}")
    label = imagebuf.name or "<ImageBuf>"
    if not imagebuf.initialized or imagebuf.has_error:
        why = imagebuf.geterror() if imagebuf.has_error else ""
        raise Error(f"{label}: {why or 'the ImageBuf holds no image'}")
    if imagebuf.deep:
        raise Error(f"{label}: deep ImageBufs are not supported")
    for k in ("in_place", "compression", "single_part"):
        if k in settings:
            raise TypeError(f"compute_imagebuf() got an unexpected keyword argument '{k}'")
    half = bool(settings.pop("half", False))
    pass_through = settings.pop("pass_through", True)
    pass_through = True if pass_through is None else bool(pass_through)

    spec = imagebuf.spec()
    pixels = imagebuf.get_pixels(oiio.FLOAT)
    if pixels is None:
        raise Error(f"{label}: cannot read its pixels: {imagebuf.geterror()}")
    pixels = np.ascontiguousarray(np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels))
    window = (spec.x, spec.y, spec.width, spec.height, spec.full_x, spec.full_y, spec.full_width, spec.full_height)
    attributes = [_attribute(p, oiio) for p in spec.extra_attribs]
    out = process_image(label, pixels, list(spec.channelnames), window, attributes, **settings)

    layers = out["layers"]
    names, planes = [], []
    in_names = list(spec.channelnames)
    new = [n for n in _SSDO_CHANNELS if n.split(".")[0] in layers]
    if pass_through:
        for i, n in enumerate(in_names):
            if n not in new:  # re-running on ssdo's own output: the new layers win
                names.append(n)
                planes.append(pixels[:, :, i])
    for layer in (n for n in ("SSAO", "SSDO_direct", "SSDO_indirect", "SSDO_beauty", "SSDO_bent") if n in layers):
        a = np.asarray(layers[layer], dtype=np.float32)
        if a.ndim == 2:
            a = a[:, :, None]
        if half:
            a = a.astype(np.float16).astype(np.float32)
        for c in range(a.shape[2]):
            planes.append(a[:, :, c])
        names += [n for n in _SSDO_CHANNELS if n.split(".")[0] == layer]
    if not names:
        raise Error(f"{label}: nothing to return: no SSDO layer was computed and pass_through is False")
    result = np.ascontiguousarray(np.stack(planes, axis=2))

    ospec = oiio.ImageSpec(spec.width, spec.height, len(names), oiio.FLOAT)  # in memory: one float buffer
    ospec.x, ospec.y = spec.x, spec.y
    ospec.full_x, ospec.full_y, ospec.full_width, ospec.full_height = (spec.full_x, spec.full_y, spec.full_width,
                                                                       spec.full_height)
    for p in spec.extra_attribs:
        if not p.name.startswith("ssdo/"):  # an earlier run's metadata is replaced, as the CLI's writer does
            ospec.attribute(p.name, oiio.TypeDesc(p.type), p.value)
    ospec.channelnames = tuple(names)
    for role, index in (("alpha_channel", spec.alpha_channel), ("z_channel", spec.z_channel)):
        keep = pass_through and 0 <= index < spec.nchannels and in_names[index] in names
        setattr(ospec, role, names.index(in_names[index]) if keep else -1)
    ospec.attribute("compression", "zip")
    ospec.attribute("ssdo/version", version())
    for key, value in out["metadata"]:
        ospec.attribute(key, value)
    buf = oiio.ImageBuf(ospec)
    if not buf.set_pixels(buf.roi, result):
        raise Error(f"<result>: {buf.geterror()}")
    if pass_through and len(spec.channelformats):
        # When written, the passed-through channels keep their native types (as the CLI's).
        npass = len(names) - len(new)
        formats = [spec.channelformat(in_names.index(n)) for n in names[:npass]]
        formats += [oiio.HALF if half else oiio.FLOAT] * len(new)
        buf.set_write_format(formats)
    return buf
