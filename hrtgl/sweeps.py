"""Failure regimes of view synthesis, and temporal stability (issue 6).

View synthesis fails at wide baselines, disocclusions behind thin objects, large
depth ranges and shiny surfaces; these sweeps walk each regime and record, for every
configuration and every warping method (HRT, and DIBR when registered) in both fill
modes: PSNR of the views against ECVIR (mean and worst view), non-finite values in
the float buffers (G-buffers / reference depth), dense pixels that no reference and
no fill reached, and holes. ``flicker`` measures temporal stability on a turntable.

The tests (tests/test_sweeps.py, tests/test_temporal.py) run these at small sizes;
``tools/failure_sweeps`` runs them larger and writes docs/failure_sweeps.{json,png}
and docs/flicker.json.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np

from .display import Display
from .methods import REGISTRY
from .metrics import count_nonfinite, psnr, psnr_per_view
from .renderer import Renderer
from .rig import FILLS, MAX_VIEWS
from .scene import Turntable, scene_from_dict

SWEEP_ANGLES = (0.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0, 90.0, 120.0, 150.0, 170.0)
SWEEP_VIEWS = (1, 2, 3, 7, 8, 200, MAX_VIEWS)     # up to the texture-array layer limit
SWEEP_SHININESS = (0.0, 0.001, 1.0, 8.0, 32.0, 128.0, 512.0, 2000.0, 10000.0)
SWEEP_DEEP_ANGLES = (5.0, 10.0, 20.0, 40.0, 60.0)


def warping_methods() -> list[str]:
    """The registered methods that synthesize views from references."""
    return [m for m, cls in REGISTRY.items() if cls.warps]


def sweep_display(width: int = 384, height: int = 288, view_size=(256, 192), views: int = 16,
                  refs: int = 4) -> Display:
    """A panel whose lens phases reach every view for any N up to 2048 (an irrational-ish
    period and slant), so N can be swept without a display profile per N."""
    period, slant = 4.0 + 1.0 / math.sqrt(2.0), 0.37
    return Display(name="sweep", width=width, height=height, pixel_pitch_mm=0.5, period=period, slant=slant,
                   offset=0.0, invert=False, views=views, viewing_angle=20.0, view_size=tuple(view_size),
                   refs=refs, phase_a=1.0 / period, phase_b=-slant / period, phase_c=0.0, source="")


# ------------------------------------------------------------------ generated scenes

SHINY_SCENE = """
name = "shiny"
background = [0.05, 0.05, 0.06]
[camera]
position = [0.0, 0.3, 4.0]
target = [0.0, 0.0, 0.0]
fov_y = 35.0
near = 0.5
far = 20.0
[[lights]]
position = [2.0, 3.0, 4.0]
ambient = 0.1
[[objects]]
primitive = "icosphere"
params = { radius = 1.0, subdivisions = 4 }
[objects.material]
diffuse = [0.5, 0.2, 0.2]
specular = [1.0, 1.0, 1.0]
shininess = SHININESS
[[objects]]
primitive = "plane"
params = { size = [6.0, 6.0] }
translate = [0.0, -1.0, 0.0]
[objects.material]
diffuse = [0.3, 0.35, 0.3]
"""

# near 1e-3, far 1e4: a small sphere 2.5 cm from the eye, a box at 0.5, a sphere at 8,
# and a wall 9 km away (the ZPP at 1)
DEPTH_RANGE_SCENE = """
name = "depth-range"
background = [0.02, 0.02, 0.04]
[camera]
position = [0.0, 0.0, 0.0]
target = [0.0, 0.0, -1.0]
fov_y = 60.0
near = 0.001
far = 10000.0
[[lights]]
position = [0.3, 0.5, 0.2]
ambient = 0.2
[[lights]]
position = [0.0, 2000.0, -4000.0]
ambient = 0.0
[[objects]]
name = "near"
primitive = "icosphere"
params = { radius = 0.005, subdivisions = 3 }
translate = [0.0, -0.002, -0.03]
[objects.material]
diffuse = [0.9, 0.8, 0.2]
specular = [0.5, 0.5, 0.5]
shininess = 32.0
[[objects]]
name = "box"
primitive = "box"
params = { extents = [0.2, 0.2, 0.2] }
translate = [-0.15, 0.05, -0.5]
rotate = [20.0, 30.0, 0.0]
[objects.material]
diffuse = [0.3, 0.6, 0.9]
[[objects]]
name = "mid"
primitive = "icosphere"
params = { radius = 2.0, subdivisions = 3 }
translate = [3.0, -1.0, -8.0]
[objects.material]
diffuse = [0.8, 0.3, 0.3]
specular = [0.3, 0.3, 0.3]
shininess = 16.0
[[objects]]
name = "wall"
primitive = "box"
params = { extents = [30000.0, 20000.0, 10.0] }
translate = [0.0, 0.0, -9000.0]
[objects.material]
diffuse = [0.5, 0.55, 0.5]
"""


def scene_from_text(text: str, name: str):
    """A generated scene, parsed in memory and validated by the scene loader (errors name
    ``<name>.toml``)."""
    return scene_from_dict(tomllib.loads(text), Path(f"{name}.toml"))


def shiny_scene(shininess: float):
    return scene_from_text(SHINY_SCENE.replace("SHININESS", repr(float(shininess))), "shiny")


def depth_range_scene():
    return scene_from_text(DEPTH_RANGE_SCENE, "depth-range")


# ------------------------------------------------------------------ one configuration


def buffer_nonfinite(r: Renderer, method: str) -> int:
    """Non-finite values in the float buffers the method's last frame produced."""
    if method == "hrt":
        return count_nonfinite(r.gbuffers())
    impl = r.method_impl(method)
    if hasattr(impl, "reference_depths"):
        return count_nonfinite(impl.reference_depths())
    return 0


OFF_LEVELS = 32   # check_frame's "off": a pixel this far from ECVIR shows another surface


def check_frame(r: Renderer, frame: int = 0, methods=None, fills=FILLS) -> list[dict]:
    """Every warping method in every fill mode against ECVIR, on the renderer's current rig.

    Each row: method, fill, psnr (dB, all views' pixels pooled: views a method gets exactly
    right count by their squared error, not as 100 dB), mean_psnr and worst_psnr over views
    (and worst_view), off (the share of all views' pixels more than OFF_LEVELS off in some
    channel), nonfinite (float
    buffers), holes, unfilled and (HRT with --resolve trace) traced / untraced (dense
    pixels, summed over views), resolve, panel_mean (the
    interleaved panel's mean value, which a NaN-black panel would give away)."""
    methods = list(methods or warping_methods())
    truth = r.views(frame, method="ecvir")
    rows = []
    old_fill = r.fill
    try:
        for fill in fills:
            r.set_fill(fill)
            for m in methods:
                panel = r.panel(frame, method=m)
                views = r.views(frame, method=m)
                p = psnr_per_view(views, truth)
                resolve = r.resolve if m == "hrt" else "fill"   # DIBR always fills
                off = float(np.mean(np.abs(views.astype(np.int16) - truth.astype(np.int16)).max(-1) > OFF_LEVELS))
                rows.append(dict(method=m, fill=fill, resolve=resolve, psnr=psnr(views, truth), off=off,
                                 mean_psnr=float(p.mean()), worst_psnr=float(p.min()), worst_view=int(p.argmin()),
                                 nonfinite=buffer_nonfinite(r, m), panel_mean=float(panel.mean()),
                                 **r.dense_stats(m)))
    finally:
        r.set_fill(old_fill)
    return rows


def _tag(rows, **tags):
    return [dict(tags, **row) for row in rows]


# ------------------------------------------------------------------ the sweeps


def _sweep(r: Renderer, name: str, values, change, **kw) -> list[dict]:
    """check_frame at each value (change(value) -> rig changes); the rig is restored after."""
    base = r.rig
    out = []
    try:
        for v in values:
            r.set_rig(**change(v))
            out += _tag(check_frame(r, **kw), sweep=name, value=v)
    finally:
        r.set_rig(base)
    return out


def sweep_angles(r: Renderer, angles=SWEEP_ANGLES, **kw) -> list[dict]:
    return _sweep(r, "angle", [float(a) for a in angles], lambda a: dict(viewing_angle=a), **kw)


def sweep_views(r: Renderer, counts=SWEEP_VIEWS, view_size=None, **kw) -> list[dict]:
    size = tuple(view_size or r.rig.view_size)
    # above 256 views the arrays stay small (16x16 views): the point is the layer limit, not the picture
    return _sweep(r, "views", [int(n) for n in counts],
                  lambda n: dict(views=n, refs=min(4, n), view_size=size if n <= 256 else (16, 16)), **kw)


def scene_depth(r: Renderer) -> float:
    """Farthest view depth of the scene's bounding box from the centre camera."""
    lo, hi = r.geometry.bounds(0)
    corners = np.array([[(lo, hi)[i >> k & 1][k] for k in range(3)] for i in range(8)])
    return float(((corners - r.cams.position) @ r.cams.forward).max())


def zero_parallax_values(r: Renderer, count: int = 7) -> list[float]:
    """From just past the near plane to 1000x the scene depth, log-spaced."""
    near = r.scene.camera.near
    return [float(v) for v in np.geomspace(near * 1.001, 1000.0 * scene_depth(r), count)]


def sweep_zero_parallax(r: Renderer, values=None, **kw) -> list[dict]:
    """d_h with the rig's camera spacing kept (the viewing angle follows, Eq. 2): near the
    near plane everything lies behind the ZPP and moves a lot; far beyond the scene
    everything lies in front of it. (At a fixed angle the spacing would grow with d_h and
    the cameras would leave the scene behind: a wide-baseline sweep, which sweep_angles is.)"""
    values = [float(d) for d in (values or zero_parallax_values(r))]
    spacing = r.rig.spacing
    return _sweep(r, "zero_parallax", values, lambda d: dict(zero_parallax=d, spacing=spacing), **kw)


def sweep_shininess(display, ctx, values=SWEEP_SHININESS, rig=None, **kw) -> list[dict]:
    out = []
    for s in values:
        with Renderer(shiny_scene(s), display, ctx=ctx, **(rig or {})) as r:
            out += _tag(check_frame(r, **kw), sweep="shininess", value=float(s))
    return out


# ------------------------------------------------------------------ temporal stability


def turntable_scene(scene, degrees_per_frame: float = 1.0):
    """The scene with its own turntable, or a slow one about the camera target if it has none."""
    if scene.turntable is not None:
        return scene
    return replace(scene, turntable=Turntable(degrees_per_frame, (0.0, 1.0, 0.0), scene.camera.target))


def flicker(r: Renderer, frames: int = 30, methods=None) -> dict:
    """Temporal stability over ``frames`` consecutive turntable frames.

    flicker[m]: per view, the mean absolute difference (8-bit units, all pixels and
    channels) between consecutive frames, averaged over the frame pairs; ECVIR's is
    the true motion. ratio[m] = mean flicker of m / mean flicker of ECVIR.
    error_flicker[m]: the same for the error image (m - ECVIR): how much the
    synthesis error itself changes from frame to frame.
    """
    methods = ["ecvir"] + list(methods or warping_methods())
    prev, prev_err = {}, {}
    acc = {m: 0.0 for m in methods}
    acc_err = {m: 0.0 for m in methods if m != "ecvir"}
    for f in range(frames):
        views = {m: r.views(f, method=m).astype(np.int16) for m in methods}
        for m in methods:
            if f > 0:
                acc[m] = acc[m] + np.abs(views[m] - prev[m]).mean(axis=(1, 2, 3))
            prev[m] = views[m]
            if m != "ecvir":
                err = views[m] - views["ecvir"]
                if f > 0:
                    acc_err[m] = acc_err[m] + np.abs(err - prev_err[m]).mean(axis=(1, 2, 3))
                prev_err[m] = err
    pairs = max(frames - 1, 1)
    per_view = {m: np.asarray(acc[m]) / pairs for m in methods}
    base = float(per_view["ecvir"].mean())
    return {
        "frames": frames,
        "flicker": {m: float(v.mean()) for m, v in per_view.items()},
        "flicker_per_view": {m: [round(float(x), 4) for x in v] for m, v in per_view.items()},
        "ratio": {m: float(per_view[m].mean()) / base if base > 0 else math.nan for m in methods if m != "ecvir"},
        "worst_view_ratio": {m: float((per_view[m] / np.maximum(per_view["ecvir"], 1e-9)).max())
                             for m in methods if m != "ecvir"},
        "error_flicker": {m: float(np.asarray(v).mean() / pairs) for m, v in acc_err.items()},
    }
