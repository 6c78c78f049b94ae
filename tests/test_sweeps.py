"""Failure regimes of view synthesis at small sizes (hrtgl.sweeps), and the shader guards
(normalize of a zero vector, pow(0, 0), division near the camera plane) hit on purpose.

Every configuration: zero non-finite values in the float buffers, zero unfilled dense
pixels wherever a reference covers each target view (see covered()), a panel that is
not NaN-black, PSNR against ECVIR that falls smoothly as the baseline widens.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from helpers import SCENES
from hrtgl import sweeps
from hrtgl.metrics import psnr
from hrtgl.renderer import Renderer
from hrtgl.scene import load_scene

SIZE = (64, 48)
DISPLAY = sweeps.sweep_display(view_size=SIZE, views=8)


def covered(r) -> bool:
    """Every target view has a reference less than one ZPP window away: then even the
    background (which moves by the full camera offset) of that reference lands in every
    row, and the row fill reaches every pixel. Beyond it a row may receive nothing."""
    cams = r.cams
    refs = cams.offsets[list(r.rig.ref_views)]
    worst = max(np.abs(refs - x).min() for x in cams.offsets)
    return worst < cams.zpp_width


def check_rows(rows, r=None, cover=None):
    for row in rows:
        assert row["nonfinite"] == 0, row
        assert row["panel_mean"] > 5.0, row           # a NaN shading would come out black
        if cover is None or cover:
            assert row["unfilled"] == 0, row


@pytest.fixture(scope="module")
def knot_renderer(ctx):
    with Renderer(load_scene(SCENES / "knot.toml"), DISPLAY, ctx=ctx, views=8, view_size=SIZE) as r:
        yield r


def test_angle_sweep_psnr_falls_smoothly(knot_renderer):
    r = knot_renderer
    angles = (0.0, 10.0, 20.0, 40.0, 60.0, 90.0, 120.0, 170.0)
    rows = []
    for a in angles:
        r.set_rig(viewing_angle=a)
        cover = covered(r)
        for resolve in ("fill", "trace"):
            r.set_resolve(resolve)
            got = sweeps._tag(sweeps.check_frame(r), sweep="angle", value=a)
            check_rows(got, cover=cover)
            rows += [dict(row, covered=cover) for row in got if resolve == "trace" or row["method"] == "hrt"]
    r.set_resolve("trace")
    r.set_rig(viewing_angle=20.0)
    assert not rows[-1]["covered"]          # 170 degrees: references 2.2 windows apart ...
    wide = [row for row in rows if not row["covered"]]
    # ... leave rows that no reference reaches: the row fill (DIBR's, HRT's with --resolve
    # fill) leaves them unfilled, --resolve trace traces them
    assert any(row["unfilled"] > 0 for row in wide if row["resolve"] == "fill")
    assert all(row["unfilled"] == 0 and row["traced"] > 0 for row in wide if row["resolve"] == "trace")
    # from 10 degrees on (0 is no warp at all): falls overall, and smoothly: at 64x48 one-pixel
    # silhouette differences move PSNR up by ~1 dB between neighbouring angles (measured, row
    # fill: +0.7 dB from 10 to 20 degrees; traced: +1.3 dB), and no cliff: at most 0.3 dB
    # lost per degree (measured at most 0.2, 90 -> 120)
    # Traced, a few pixels carry the error: at 64x48 one silhouette pixel where the traced ray
    # and the rasterizer part (a ray through an edge) moves PSNR by ~10 dB (measured: 2 and 4
    # of 24,576 pixels more than 32 levels off at 20 and 40 degrees, 0 at 60: 51.3, 44.3,
    # 59.5 dB). So there the number of pixels off stays tiny wherever a reference covers every
    # view, and PSNR falls overall; the row fill's PSNR falls smoothly.
    for method in sweeps.warping_methods():
        for resolve in ("fill", "trace") if method == "hrt" else ("fill",):
            for fill in ("linear", "background"):
                sel = [row for row in rows
                       if row["method"] == method and row["fill"] == fill and row["resolve"] == resolve]
                p = [row["psnr"] for row in sel]
                assert len(p) == len(angles)
                assert p[0] > 45.0, p                         # 0 degrees: every view is the centre one
                assert p[-1] < p[1] - 5.0, (method, resolve, fill, np.round(p, 2))
                if resolve == "trace":
                    off = [row["off"] for row in sel if row["covered"]]
                    assert max(off) <= 5e-4, (fill, off)
                    continue
                steps = np.diff(p[1:])
                slopes = steps / np.diff(angles[1:])
                assert np.all(steps <= 1.0) and np.all(slopes >= -0.3), (method, resolve, fill, np.round(p, 2))


def test_views_sweep_to_the_layer_limit(knot_renderer):
    """N = 1, 2, 3, odd, even, 200 and 2048 (GL_MAX_ARRAY_TEXTURE_LAYERS): one renderer
    switching between them; 2048 views at 16x16."""
    r = knot_renderer
    assert r.ctx.info["GL_MAX_ARRAY_TEXTURE_LAYERS"] >= 2048
    rows = sweeps.sweep_views(r, counts=(1, 2, 3, 7, 8, 200, 2048), view_size=(32, 24), methods=["hrt"],
                              fills=("linear",))
    check_rows(rows)
    by_n = {row["value"]: row for row in rows}
    assert by_n[1]["holes"] == 0 and by_n[2]["holes"] == 0          # only reference views
    assert r.rig.views == 8                                           # restored


def test_zero_parallax_sweep(knot_renderer):
    r = knot_renderer
    values = sweeps.zero_parallax_values(r, count=5)
    assert values[0] < 1.01 * r.scene.camera.near and values[-1] > 999 * sweeps.scene_depth(r)
    rows = sweeps.sweep_zero_parallax(r, values=values, fills=("linear",))
    check_rows(rows)


def test_shininess_sweep(ctx):
    rows = sweeps.sweep_shininess(DISPLAY, ctx, values=(0.0, 0.001, 10000.0), rig=dict(views=8, view_size=SIZE),
                                  fills=("linear",))
    check_rows(rows)
    psnr_of = {row["value"]: row["psnr"] for row in rows if row["method"] == "hrt"}
    # 0 and 10000: ~40.7 dB measured; 0.001: ~27 dB: pow(n.h, 0.001) ~ 1 adds the full
    # specular colour wherever n.l > 0, so the sphere turns almost white against the dark
    # floor and the same few silhouette / terminator pixels (70-80 of 24576 off by > 40/255,
    # 49 at shininess 32) cost more
    assert psnr_of[0.0] > 38.0 and psnr_of[10000.0] > 38.0 and psnr_of[0.001] > 24.0, psnr_of


def test_thin_objects_before_far_background(ctx):
    with Renderer(load_scene(SCENES / "deep.toml"), DISPLAY, ctx=ctx, views=8, view_size=SIZE) as r:
        for a in (10.0, 60.0):
            r.set_rig(viewing_angle=a)
            check_rows(sweeps.check_frame(r), cover=covered(r))


def test_depth_range_1e_3_to_1e4(ctx):
    scene = sweeps.depth_range_scene()
    assert (scene.camera.near, scene.camera.far) == (0.001, 10000.0)
    # a 2-degree array: at the default 20 degrees the references (up to 15 cm apart) do not
    # all see a sphere 2.5 cm in front of the centre eye (sweeps at wider angles run in
    # tools/failure_sweeps)
    with Renderer(scene, DISPLAY, ctx=ctx, views=8, view_size=SIZE, viewing_angle=2.0) as r:
        rows = sweeps.check_frame(r)
        check_rows(rows, cover=covered(r))
        gb = r.gbuffers()
        drawn = np.isfinite(gb["z"])
        # the near sphere (2.5 cm) and the wall (9 km) both reach every reference's G-buffer
        for ref in range(r.rig.refs):
            z = gb["z"][ref][drawn[ref]]
            assert z.min() < 0.03 and z.max() > 8000.0, (ref, z.min(), z.max())
        assert min(row["psnr"] for row in rows) > 25.0, rows


# ------------------------------------------------------------------ shader guards


GUARD_SCENE = """
name = "guards"
background = [0.0, 0.0, 0.0]
[camera]
position = [0.0, 1.0, 2.0]
target = [0.0, 0.0, 0.0]
fov_y = 50.0
near = 0.1
far = 50.0
[[lights]]
position = LIGHT
color = [1.0, 1.0, 1.0]
ambient = 0.2
[[objects]]
name = "floor"
primitive = "plane"
params = { size = [40.0, 40.0] }
[objects.material]
diffuse = [0.5, 0.5, 0.5]
specular = [1.0, 1.0, 1.0]
shininess = SHININESS
"""


def guard_scene(tmp_path, light, shininess, extra=""):
    path = tmp_path / f"guard_{len(list(tmp_path.iterdir()))}.toml"
    path.write_text(GUARD_SCENE.replace("LIGHT", repr(list(map(float, light)))).replace(
        "SHININESS", repr(float(shininess))) + extra)
    return load_scene(path)


def both_views(ctx, scene, **rig):
    with Renderer(scene, DISPLAY, ctx=ctx, **dict(dict(views=8, view_size=SIZE), **rig)) as r:
        hrt = r.views(0)
        stats = r.dense_stats()
        nonfinite = sweeps.buffer_nonfinite(r, "hrt")
        truth = r.views(0, method="ecvir")
    return hrt, truth, stats, nonfinite


def test_light_on_the_surface(ctx, tmp_path):
    """A light lying in the floor plane: l is perpendicular to n everywhere (n.l = 0, no
    diffuse, no specular) and the pixel at the light has |light - p| ~ 0 (normalize of a
    near-zero vector). The floor must show ambient kd * 0.2 = 25.5 / 255 everywhere: a NaN
    from either guard would come out black (0)."""
    scene = guard_scene(tmp_path, (0.0, 0.0, 0.0), 32.0)
    hrt, truth, stats, nonfinite = both_views(ctx, scene)
    assert nonfinite == 0 and stats["unfilled"] == 0
    for views in (hrt, truth):
        floor = views[..., 0][views[..., 0] > 0]            # background is black
        assert floor.size > 0.5 * views[..., 0].size
        assert floor.min() >= 23 and np.mean(np.abs(floor.astype(int) - 25.5) <= 1.5) > 0.999, \
            (floor.min(), floor.max())


def test_shininess_zero_has_no_specular_term(ctx, tmp_path):
    """pow(0, 0) guard: shininess 0 with specular colour 1 shades exactly like specular 0,
    in HRT and in ECVIR (a pow(n.h, 0) = 1 would add the full specular colour)."""
    shiny = guard_scene(tmp_path, (0.5, 2.0, 1.0), 0.0)
    text = GUARD_SCENE.replace("LIGHT", "[0.5, 2.0, 1.0]").replace("SHININESS", "0.0").replace(
        "specular = [1.0, 1.0, 1.0]", "specular = [0.0, 0.0, 0.0]")
    (tmp_path / "plain.toml").write_text(text)
    plain = load_scene(tmp_path / "plain.toml")
    a = both_views(ctx, shiny)
    b = both_views(ctx, plain)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert a[1].max() > 60                               # lit (and not black)


def test_light_at_the_eye_and_eye_on_a_surface(ctx, tmp_path):
    """The light at the centre camera's eye (l = v: h = normalize(l + v)), and a floor
    that passes through the cameras themselves (eye on the surface, n.v = 0 along it),
    extending behind them across the near plane (z -> 0 in the warp)."""
    scene = guard_scene(tmp_path, (0.0, 1.0, 2.0), 64.0,
                        extra='\n[[objects]]\nname = "eye_plane"\nprimitive = "plane"\n'
                              'params = { size = [40.0, 40.0] }\ntranslate = [0.0, 1.0, 0.0]\n'
                              '[objects.material]\ndiffuse = [0.2, 0.6, 0.2]\n'
                              '\n[[objects]]\nname = "ball"\nprimitive = "icosphere"\n'
                              'params = { radius = 0.3, subdivisions = 3 }\ntranslate = [0.0, 0.3, 0.0]\n'
                              '[objects.material]\ndiffuse = [0.8, 0.3, 0.2]\nspecular = [1.0, 1.0, 1.0]\n'
                              'shininess = 64.0\n')
    hrt, truth, stats, nonfinite = both_views(ctx, scene, viewing_angle=30.0)
    assert nonfinite == 0 and stats["unfilled"] == 0
    assert psnr(hrt, truth) > 30.0


def test_zero_parallax_just_past_near(ctx, tmp_path):
    """d_h a hair beyond the near plane: every disparity factor (1 - d_h / z) is close to 1
    and the division by z happens at z ~ near for the closest surfaces."""
    scene = guard_scene(tmp_path, (0.5, 2.0, 1.0), 16.0)
    near = scene.camera.near
    hrt, truth, stats, nonfinite = both_views(ctx, scene, zero_parallax=near * (1 + 1e-6), spacing=0.002)
    assert nonfinite == 0 and stats["unfilled"] == 0
    assert np.isfinite(psnr(hrt, truth))
