"""Camera array math against an independent numpy construction (Eqs. 1-2, method notes)."""
import math

import numpy as np
import pytest

from hrtgl.cameras import CameraArray
from hrtgl.rig import Rig, angle_from_spacing, reference_indices, spacing_from_angle
from hrtgl.scene import Camera

CAM = Camera(position=(0.3, 1.0, 6.0), target=(0.0, 0.2, 0.0), up=(0.0, 1.0, 0.0), fov_y=35.0, near=0.5, far=60.0)


def rig(n, angle=30.0, d_h=6.0, size=(320, 200), refs=2):
    return Rig(views=n, refs=min(refs, n), zero_parallax=d_h, spacing=spacing_from_angle(angle, d_h, n),
               viewing_angle=angle, view_size=size)


def independent_projection(cam, r, n, points):
    """Pinhole camera shifted along 'right', projecting through the shared ZPP window."""
    f = np.subtract(cam.target, cam.position)
    f /= np.linalg.norm(f)
    right = np.cross(f, cam.up)
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    x_n = (n - (r.views - 1) / 2) * r.spacing
    eye = np.asarray(cam.position) + x_n * right
    half_h = r.zero_parallax * math.tan(math.radians(cam.fov_y) / 2)
    half_w = half_h * r.view_size[0] / r.view_size[1]
    rel = np.asarray(points) - eye
    z = rel @ f
    # intersection with the ZPP, in the centre camera's window coordinates
    wx = (rel @ right) * r.zero_parallax / z + x_n
    wy = (rel @ up) * r.zero_parallax / z
    px = (wx + half_w) / (2 * half_w) * r.view_size[0]
    py = (wy + half_h) / (2 * half_h) * r.view_size[1]
    return np.c_[px, py], z


@pytest.mark.parametrize("n", [1, 2, 3, 8, 9, 100])
def test_offsets_symmetric_and_spacing(n):
    cams = CameraArray(CAM, rig(n))
    assert np.allclose(cams.offsets, -cams.offsets[::-1])
    assert np.isclose(cams.offsets.mean(), 0.0)
    if n > 1:
        assert np.allclose(np.diff(cams.offsets), cams.rig.spacing)


def test_eq2_odd_even_and_one():
    assert spacing_from_angle(30, 6.0, 1) == 0.0
    assert math.isclose(spacing_from_angle(30, 6.0, 9), 2 * 6.0 * math.tan(math.radians(15)) / 8)
    assert math.isclose(spacing_from_angle(30, 6.0, 10), 2 * 6.0 * math.tan(math.radians(15)) / 10)
    for n in (2, 7, 100):
        assert math.isclose(angle_from_spacing(spacing_from_angle(37.0, 4.0, n), 4.0, n), 37.0)
    # the method notes' Table 2 remark: 100 cameras 27.15 mm apart at 2913 mm span about 50 degrees
    assert 49.0 < angle_from_spacing(27.15, 2913.0, 100) < 50.5


@pytest.mark.parametrize("n", [1, 2, 5, 16])
def test_projection_matches_independent_model(n):
    r = rig(n)
    cams = CameraArray(CAM, r)
    pts = np.random.default_rng(1).uniform([-2, -1, -3], [2, 2, 2], size=(50, 3))
    for v in range(n):
        px, z = cams.project(v, pts)
        ref, zr = independent_projection(CAM, r, v, pts)
        assert np.allclose(px, ref, atol=1e-6)
        assert np.allclose(z, zr, atol=1e-9)


def test_zpp_point_same_pixel_in_every_view():
    r = rig(9, angle=60.0)
    cams = CameraArray(CAM, r)
    f = cams.forward
    p = cams.position + r.zero_parallax * f + 0.7 * cams.right - 0.4 * cams.up   # on the ZPP
    pix = np.array([cams.project(v, [p])[0][0] for v in range(r.views)])
    assert np.allclose(pix, pix[0], atol=1e-9)


def test_disparity_formula():
    r = rig(7, angle=40.0)
    cams = CameraArray(CAM, r)
    pts = cams.position + np.outer([1.0, 3.0, 6.0, 20.0, 55.0], cams.forward) + 0.3 * cams.right
    for a, b in [(0, 1), (0, 6), (3, 2)]:
        pa, z = cams.project(a, pts)
        pb, _ = cams.project(b, pts)
        dx = cams.offsets[b] - cams.offsets[a]
        expected = dx * (1 - r.zero_parallax / z) * r.view_size[0] / cams.zpp_width
        assert np.allclose(pb[:, 0] - pa[:, 0], expected, atol=1e-9)
        assert np.allclose(pb[:, 1], pa[:, 1])
        assert np.allclose(cams.disparity_px(z, dx), expected)


def test_reversed_z_depth_range():
    cams = CameraArray(CAM, rig(3))
    for z in (CAM.near, 3.0, CAM.far):
        p = cams.position + z * cams.forward
        clip = cams.view_projection(1) @ np.r_[p, 1.0]
        d = clip[2] / clip[3]
        expected = CAM.near * (CAM.far - z) / ((CAM.far - CAM.near) * z)
        assert math.isclose(d, expected, abs_tol=1e-12)
    assert math.isclose(expected, 0.0, abs_tol=1e-12)


def test_reference_indices_and_ranks():
    assert reference_indices(100, 4) == (0, 33, 66, 99)
    assert reference_indices(16, 1) == (7,)
    assert reference_indices(5, 5) == (0, 1, 2, 3, 4)
    cams = CameraArray(CAM, Rig(16, 4, 6.0, 0.1, 10.0, (64, 48)))
    ranks = cams.reference_ranks()
    refs = np.array(cams.rig.ref_views)
    for v in range(16):
        order = sorted(range(4), key=lambda i: (abs(refs[i] - v), i))
        assert [ranks[v, i] for i in order] == [0, 1, 2, 3]


def test_rig_checked_once_against_camera_and_lens(ctx, knot, small_display, monkeypatch):
    """resolve_rig checks the near plane and the lens as it makes the rig; a Renderer given
    that rig checks neither again, a rig made without them it checks once."""
    from hrtgl import Renderer, resolve_rig
    from hrtgl import rig as rig_module
    from hrtgl.viewmap import Display
    calls = {"near": 0, "lens": 0}
    check_near, check_views = rig_module.check_zero_parallax, Display.check_views

    def near(*args):
        calls["near"] += 1
        return check_near(*args)

    def lens(self, n):
        calls["lens"] += 1
        return check_views(self, n)
    monkeypatch.setattr(rig_module, "check_zero_parallax", near)
    monkeypatch.setattr(Display, "check_views", lens)
    rig = resolve_rig(knot, small_display, views=4, view_size=(64, 48))
    assert calls == {"near": 1, "lens": 1}
    with Renderer(knot, small_display, rig, ctx=ctx) as r:
        assert calls == {"near": 1, "lens": 1} and r.rig is rig
        calls.update(near=0, lens=0)
        bare = rig_module.Rig(views=4, refs=2, zero_parallax=rig.zero_parallax, spacing=rig.spacing,
                              viewing_angle=rig.viewing_angle, view_size=(64, 48))
        r.set_rig(bare)
        assert calls == {"near": 2, "lens": 1}   # made (near unknown: > 0), then met with the camera
        r.set_camera(knot.camera)                 # the same near plane and display: nothing again
        assert calls == {"near": 2, "lens": 1}


def test_nearer_reference_baselines():
    """Each view's distance from the nearer reference of its pair, over d_h: 0 at a reference,
    k spacings k views away. The seed's rig (100 views, 50 degrees, 4 references) stays
    under the slope past which the free-space test walks surface samples (stages/common.py
    SURFACE_WALK_SLOPE), so it compiles that walk out; the sweeps' 170 degrees do not."""
    from hrtgl.stages.common import SURFACE_WALK_SLOPE
    r = rig(16, angle=170.0, refs=4)
    cams = CameraArray(CAM, r)
    b = cams.nearer_reference_baselines()
    step = r.spacing / r.zero_parallax
    refs = list(r.ref_views)
    assert refs == [0, 5, 10, 15]
    assert np.allclose(b, [step * min(abs(v - x) for x in refs) for v in range(16)])
    assert (b[refs] == 0).all() and b.max() > SURFACE_WALK_SLOPE
    seed = rig(100, angle=50.0, refs=4)
    assert 0.1 < CameraArray(CAM, seed).nearer_reference_baselines().max() < SURFACE_WALK_SLOPE
