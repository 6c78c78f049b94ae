"""ECVIR (the ground truth) against an independent check: ray-cast silhouettes of a sphere."""
import math

import numpy as np

from helpers import write_scene
from hrtgl.rig import spacing_from_angle
from hrtgl.renderer import Renderer
from hrtgl.scene import load_scene

SPHERE = """
background = [0.0, 0.0, 0.0]
[camera]
position = [0.0, 0.0, 6.0]
target = [0.0, 0.0, 0.0]
fov_y = 30.0
near = 0.5
far = 50.0
[rig]
views = 9
refs = 3
zero_parallax = 6.0
viewing_angle = 30.0
view_size = [160, 120]
[[lights]]
position = [0.0, 0.0, 10.0]
ambient = 0.5
[[objects]]
primitive = "icosphere"
params = { radius = 0.8, subdivisions = 5 }
translate = [0.4, 0.2, -1.0]
[objects.material]
diffuse = [1.0, 1.0, 1.0]
"""


def raycast_mask(center, radius, n, views, angle, d_h, fov, size, eye_z):
    """Pixel-centre rays of view n hit the sphere? (independent of hrtgl's matrices)"""
    w, h = size
    spacing = 2 * d_h * math.tan(math.radians(angle) / 2) / (views - 1)
    x_n = (n - (views - 1) / 2) * spacing
    half_h = d_h * math.tan(math.radians(fov) / 2)
    half_w = half_h * w / h
    px, py = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    # the pixel centre's point on the shared zero-parallax window (camera looks down -z)
    target = np.stack([-half_w + px / w * 2 * half_w, half_h - py / h * 2 * half_h,
                       np.full(px.shape, eye_z - d_h)], -1)
    eye = np.array([x_n, 0.0, eye_z])
    d = target - eye
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    oc = eye - np.asarray(center)
    b = d @ oc
    disc = b * b - (oc @ oc - radius ** 2)
    return disc >= 0, disc


def test_silhouettes_match_raycast(ctx, tmp_path, small_display):
    scene = load_scene(write_scene(tmp_path, SPHERE))
    with Renderer(scene, small_display, ctx=ctx) as r:
        views = r.views(0, method="ecvir")
        assert math.isclose(r.rig.spacing, spacing_from_angle(30.0, 6.0, 9))
    for n in range(9):
        drawn = views[n].max(axis=-1) > 20
        hit, disc = raycast_mask((0.4, 0.2, -1.0), 0.8, n, 9, 30.0, 6.0, 30.0, (160, 120), 6.0)
        mismatch = drawn != hit
        # the icosphere's facets lie within 0.1 % of the sphere: only rays grazing the
        # silhouette may disagree
        assert mismatch.mean() < 0.004, (n, mismatch.sum())
        assert np.all(np.abs(disc[mismatch]) < 0.02), n
        # and the silhouette moves with the camera: its centroid follows the projection
        ys, xs = np.nonzero(drawn)
        hy, hx = np.nonzero(hit)
        assert abs(xs.mean() - hx.mean()) < 0.05 and abs(ys.mean() - hy.mean()) < 0.05
