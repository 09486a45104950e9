#!/usr/bin/python3
# Writes spheres_env.exr: the Cycles fixture's world (make_scenes.py, env_two_color) as a
# lat-long map in ssdo's --env-up z convention (docs/environment.md): red light from +X,
# green from -X, dim white from above:
#   L(d) = (max(d.x,0) + 0.3 max(d.z,0), max(-d.x,0) + 0.3 max(d.z,0), 0.3 max(d.z,0))
# Usage: /usr/bin/python3 tests/data/make_spheres_env.py tests/data/spheres_env.exr
import sys
import numpy as np
import OpenImageIO as oiio

W, H = 256, 128
v, u = (np.mgrid[0:H, 0:W] + 0.5)
u /= W
v /= H
theta = v * np.pi
phi = (0.5 - u) * 2 * np.pi      # u = 0.5 - atan2(d.y, d.x) / 2pi
dx = np.sin(theta) * np.cos(phi)
dy = np.sin(theta) * np.sin(phi)
dz = np.cos(theta)
up = 0.3 * np.maximum(dz, 0)
rgb = np.stack([np.maximum(dx, 0) + up, np.maximum(-dx, 0) + up, up], -1).astype(np.float32)
spec = oiio.ImageSpec(W, H, 3, "float")
spec.attribute("compression", "zip")
out = oiio.ImageOutput.create(sys.argv[1])
out.open(sys.argv[1], spec)
out.write_image(rgb)
out.close()
