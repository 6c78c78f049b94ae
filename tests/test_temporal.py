"""Temporal stability: a slow turntable of 30 frames, flicker = mean absolute difference
between consecutive frames of each view (hrtgl.sweeps.flicker). ECVIR's flicker is the
true motion; a method that adds temporal noise flickers more.

Bound: the issue's target, HRT within 1.2x of ECVIR, for the mean over views and for
the worst view. Measured here (knot, 8 views of 64x48, 1 degree per frame, llvmpipe):
HRT 1.03x mean and 1.08x worst view; DIBR 1.015x and 1.05x. Larger sizes and the other
scenes: tools/failure_sweeps (docs/reliability.md)."""
import math
from dataclasses import replace

from helpers import SCENES
from hrtgl import sweeps
from hrtgl.renderer import Renderer
from hrtgl.scene import load_scene


def test_turntable_flicker_within_target(ctx):
    scene = sweeps.turntable_scene(load_scene(SCENES / "knot.toml"))
    assert scene.turntable.degrees_per_frame == 1.0
    display = sweeps.sweep_display(view_size=(64, 48), views=8)
    with Renderer(scene, display, ctx=ctx, views=8, view_size=(64, 48)) as r:
        result = sweeps.flicker(r, frames=30)
    assert result["frames"] == 30
    assert result["flicker"]["ecvir"] > 0.1          # the turntable really moves the views
    assert result["ratio"]["hrt"] <= 1.2, result["ratio"]
    assert result["worst_view_ratio"]["hrt"] <= 1.2, result["worst_view_ratio"]
    for m, ratio in result["ratio"].items():
        assert math.isfinite(ratio) and ratio >= 0.9, result["ratio"]     # not frozen either
        assert len(result["flicker_per_view"][m]) == 8


def test_static_scene_does_not_flicker(ctx):
    """Without motion every method gives exactly the same frames: flicker 0 (determinism
    of the atomic resolve and the fill, frame after frame)."""
    scene = replace(load_scene(SCENES / "knot.toml"), turntable=None)
    display = sweeps.sweep_display(view_size=(32, 24), views=4)
    with Renderer(scene, display, ctx=ctx, views=4, refs=2, view_size=(32, 24)) as r:
        result = sweeps.flicker(r, frames=3)
    assert all(v == 0.0 for v in result["flicker"].values()), result["flicker"]
