# SPDX-License-Identifier: Apache-2.0
"""Screen-Space Directional Occlusion (Ritschel, Grosch, Seidel 2009) for renderer AOVs.

    import ssdo
    ssdo.process_file("shot.exr", "shot_ssdo.exr", radius=0.5, samples=32)
    layers = ssdo.compute(P, N, albedo=A, direct=D, camera=ssdo.Camera.perspective_fov(W, H, 50))
    out = ssdo.compute_imagebuf(OpenImageIO.ImageBuf("shot.exr"), radius=0.5)

Settings are keyword arguments spelled as the CLI spells its options (radius, samples,
interleave, line, blur, blur_radius, bias, range_check, sender_area, effects, multibounce,
bent, beauty_direct, seed, env, env_color, env_up, env_rotate, preset, aov, threads) or as
ssdo.Settings fields (line_steps, bent_normals, beauty_include_direct, ...), defaults
those of the CLI; settings=ssdo.Settings(...) gives a base the keywords override.
A failed call raises ssdo.Error (a RuntimeError) with the library's message.
"""

import os
import tempfile

from ._ssdo import (  # noqa: F401  (re-exported)
    EFFECT_AO,
    EFFECT_ALL,
    EFFECT_DIRECT,
    EFFECT_INDIRECT,
    Camera,
    Error,
    Settings,
    __version__,
    compute,
    inspect,
    process_file,
    version,
)

__all__ = [
    "EFFECT_AO", "EFFECT_ALL", "EFFECT_DIRECT", "EFFECT_INDIRECT", "Camera", "Error", "Settings",
    "__version__", "compute", "compute_imagebuf", "inspect", "process_file", "version",
]


# The SSDO channels in the order the CLI writes them.
_SSDO_CHANNELS = (
    "SSAO.Y",
    "SSDO_direct.R", "SSDO_direct.G", "SSDO_direct.B",
    "SSDO_indirect.R", "SSDO_indirect.G", "SSDO_indirect.B",
    "SSDO_beauty.R", "SSDO_beauty.G", "SSDO_beauty.B",
    "SSDO_bent.X", "SSDO_bent.Y", "SSDO_bent.Z",
)


def compute_imagebuf(imagebuf, **settings):
    """compute_imagebuf(imagebuf, **settings) -> OpenImageIO.ImageBuf

    Runs ssdo on an OpenImageIO.ImageBuf holding renderer AOVs (as a file would: the
    channel names and the worldToCamera / worldToNDC metadata find the AOVs and the
    camera, exactly as for process_file) and returns a new ImageBuf with the input's
    channels followed by the SSDO layers (SSAO.Y, SSDO_direct.RGB, SSDO_indirect.RGB,
    SSDO_beauty.RGB[, SSDO_bent.XYZ]), float pixels, the input's windows and metadata plus
    ssdo/version / ssdo/settings. Keywords: those of process_file (pass_through=False
    leaves out the input's channels; half=True rounds the new layers to half).

    The ImageBuf goes through a private temporary EXR (removed before returning), so the
    result is bit-identical to `ssdo IN.exr -o OUT.exr` on the same pixels and settings.
    """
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

    with tempfile.TemporaryDirectory(prefix="ssdo-imagebuf-") as tmp:
        src = os.path.join(tmp, "aovs.exr")
        dst = os.path.join(tmp, "ssdo.exr")

        def relabel(message):
            return message.replace(src, label).replace(dst, "<result>")

        if not imagebuf.write(src):
            raise Error(f"{label}: cannot write it to a temporary EXR: {imagebuf.geterror() or oiio.geterror()}")
        try:
            # One part: the input's channels, then the layers (the file layout's part 0
            # would hold the layers alone).
            process_file(src, dst, compression="none", single_part=True, **settings)
        except Error as e:
            raise Error(relabel(str(e))) from None

        # Read explicitly (not through the ImageCache) and check every step.
        inp = oiio.ImageInput.open(dst)
        if inp is None:
            raise Error(f"<result>: cannot reopen: {relabel(oiio.geterror())}")
        try:
            spec = inp.spec()
            pixels = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
            err = inp.geterror()
        finally:
            inp.close()
        if pixels is None or err:
            raise Error(f"<result>: cannot read back: {relabel(err)}")

    # An EXR stores its channels sorted by name: restore the order the caller knows, the
    # ImageBuf's channels first, then the SSDO layers as the CLI lists them.
    names = list(spec.channelnames)
    in_spec = imagebuf.spec()
    order = [names.index(n) for n in in_spec.channelnames if n in names]
    order += [names.index(n) for n in _SSDO_CHANNELS if n in names and names.index(n) not in order]
    order += [i for i in range(len(names)) if i not in order]
    native_formats = [spec.channelformat(i) for i in order] if len(spec.channelformats) else []
    import numpy as np  # OIIO's Python module returns numpy arrays

    pixels = np.ascontiguousarray(np.asarray(pixels, dtype=np.float32)[:, :, order])
    spec.channelnames = tuple(names[i] for i in order)
    spec.set_format(oiio.FLOAT)  # in memory: one float buffer
    new_names = list(spec.channelnames)
    for role, index in (("alpha_channel", in_spec.alpha_channel), ("z_channel", in_spec.z_channel)):
        keep = 0 <= index < in_spec.nchannels and in_spec.channelnames[index] in new_names
        setattr(spec, role, new_names.index(in_spec.channelnames[index]) if keep else -1)
    spec.attribute("compression", "zip")
    out = oiio.ImageBuf(spec)
    if not out.set_pixels(out.roi, pixels):
        raise Error(f"<result>: {out.geterror()}")
    if native_formats:
        # When written, the passed-through channels keep their native types (as the CLI's).
        out.set_write_format(native_formats)
    return out
