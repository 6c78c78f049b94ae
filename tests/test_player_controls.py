"""The player's keys without GLFW or a window: Controls driving a Renderer on the session's EGL
context (nothing is drawn), and a frame source that changes nothing live (quilts)."""
from __future__ import annotations

import glfw
import numpy as np
import pytest

from hrtgl.methods import REGISTRY
from hrtgl.player import (ANGLE_COARSE, ANGLE_FINE, D_H_COARSE, D_H_FINE, KEY_TABLE, MOVE_COARSE, MOVE_FINE,
                          Controls, QuiltSource)
from hrtgl.player.controls import ANGLE_MAX, BINDINGS, HOLE_MODES
from hrtgl.player.overlay import overlay_text
from hrtgl.renderer import Renderer
from hrtgl.rig import MAX_REFS


@pytest.fixture
def keys(ctx, knot, small_display):
    """(Controls on a live Renderer, the messages it said)."""
    said = []
    with Renderer(knot, small_display, ctx=ctx, views=16, refs=4, view_size=(32, 24)) as r:
        yield Controls(r, said.append), said


def test_bindings_are_glfw_keys_and_controls_actions():
    for name, binding in BINDINGS.items():
        assert isinstance(getattr(glfw, f"KEY_{name}"), int), name
        assert callable(getattr(Controls, binding.action)), (name, binding.action)
    assert {b.action for b in BINDINGS.values()} == {
        "toggle_help", "step_zero_parallax", "step_angle", "step_views", "step_refs", "next_method", "next_fill",
        "toggle_pause", "move_camera", "request_screenshot", "reset", "quit"}
    assert len(KEY_TABLE) == 12 and all(what for _, what in KEY_TABLE)


def test_steps(keys):
    c, said = keys
    r = c.live
    d0, a0 = r.rig.zero_parallax, r.rig.viewing_angle
    c.on_key("EQUAL")
    assert r.rig.zero_parallax == pytest.approx(d0 + D_H_FINE * d0, abs=1e-12)
    c.on_key("KP_SUBTRACT", shift=True)
    assert r.rig.zero_parallax == pytest.approx(d0 + (D_H_FINE - D_H_COARSE) * d0, abs=1e-12)
    c.on_key("0")
    c.on_key("9", shift=True)
    assert r.rig.viewing_angle == pytest.approx(a0 + ANGLE_FINE - ANGLE_COARSE)
    c.on_key("LEFT_BRACKET", shift=True)
    assert r.rig.views == 8
    c.on_key("RIGHT_BRACKET", shift=True)
    c.on_key("LEFT_BRACKET")
    assert r.rig.views == 15
    c.on_key("PERIOD")
    assert r.rig.refs == 5
    c.on_key("COMMA", repeat=True)                 # steps act on key repeat too
    assert r.rig.refs == 4
    names = list(REGISTRY)
    c.on_key("TAB")
    assert r.method == names[(names.index("hrt") + 1) % len(names)] and said[-1] == f"player: method {r.method}"
    modes = []
    for _ in HOLE_MODES:
        c.on_key("F")
        modes.append((r.resolve, r.fill))
    assert modes == list(HOLE_MODES[1:]) + [HOLE_MODES[0]]


def test_camera_moves_keep_the_direction(keys):
    c, said = keys
    cam = c.live.scene.camera
    forward = np.subtract(cam.target, cam.position) / c.move_unit
    right = np.cross(forward, cam.up) / np.linalg.norm(np.cross(forward, cam.up))
    c.on_key("RIGHT")
    c.on_key("W", shift=True)
    moved = c.live.scene.camera
    delta = MOVE_FINE * c.move_unit * right + MOVE_COARSE * c.move_unit * forward
    assert np.allclose(moved.position, np.add(cam.position, delta), atol=1e-9)
    assert np.allclose(np.subtract(moved.target, moved.position), np.subtract(cam.target, cam.position), atol=1e-9)
    assert said[-1].startswith("player: camera at (")


def test_clamps_and_refusals(keys):
    """Each step stops at its bound, says so, then says it stays there; a refused rig is kept."""
    c, said = keys
    r = c.live
    near = r.scene.camera.near
    for _ in range(12):
        c.on_key("MINUS", shift=True)
    assert r.rig.zero_parallax == pytest.approx(near + D_H_FINE * c.start_rig.zero_parallax, abs=1e-12)
    assert any("d_h = " in m and "clamped to" in m for m in said) and " stays " in said[-1]
    c.reset()
    for _ in range(8):
        c.on_key("9", shift=True)
    assert r.rig.viewing_angle == 0.0 and said[-1] == "player: viewing angle stays 0 (no negative angles)"
    c.reset()
    for _ in range(40):
        c.on_key("0", shift=True)
    assert r.rig.viewing_angle == ANGLE_MAX and any("clamped to" in m for m in said)
    c.reset()
    for _ in range(5):
        c.on_key("COMMA")
    assert r.rig.refs == 1 and said[-1] == "player: M stays 1 (at least one reference)"
    for _ in range(5):
        c.on_key("LEFT_BRACKET", shift=True)
    assert r.rig.views == 1 and said[-1].startswith("player: N stays 1 (at least M = 1 views")
    c.on_key("PERIOD")
    assert r.rig.refs == 1 and f"at most min(N = 1, {MAX_REFS})" in said[-1]
    c.reset()
    before = len(said)
    c.on_key("RIGHT_BRACKET")                      # 17 views: test-small's lens leaves one without subpixels
    assert r.rig.views == 16 and "kept views = 16" in said[before]


def test_toggles_reset_quit_and_errors(keys):
    c, said = keys
    r = c.live
    start = (r.rig, r.scene.camera, r.method, r.fill, r.resolve)
    c.on_key("H")
    assert c.overlay_on and said[-1].startswith("player keys:\n") and said[-1].endswith("(overlay on)")
    c.on_key("H", repeat=True)                     # toggles act on press only
    assert c.overlay_on
    c.on_key("SPACE")
    c.advance()
    assert c.paused and c.frame == 0
    c.on_key("SPACE")
    c.advance()
    assert not c.paused and c.frame == 1
    c.on_key("C")
    assert c.shot_pending
    for name in ("EQUAL", "0", "RIGHT_BRACKET", "PERIOD", "TAB", "F", "UP", "SPACE"):
        c.on_key(name)
    assert (r.rig, r.scene.camera, r.method, r.fill, r.resolve) != start
    c.on_key("R")
    assert (r.rig, r.scene.camera, r.method, r.fill, r.resolve) == start
    assert c.frame == 0 and not c.paused and said[-1] == "player: reset to the start"
    c.on_key("NOT_A_KEY")                          # unbound: nothing happens

    def boom(fill):
        raise RuntimeError("boom from a test")
    r.set_fill = boom
    c.on_key("F")
    assert "error handling key F" in said[-1] and "RuntimeError: boom from a test" in said[-1]
    assert not c.quit_requested
    c.on_key("ESCAPE")
    assert c.quit_requested


def test_a_source_that_changes_nothing_live(tmp_path, small_display):
    """Quilts: the rig, camera, method and resolve keys say why not; pause, reset, help, quit work."""
    from PIL import Image
    from hrtgl.output import make_quilt
    from hrtgl.quilts import QuiltSequence
    views = np.zeros((8, 24, 32, 3), np.uint8)
    Image.fromarray(make_quilt(views, 4, 2)).save(tmp_path / "clip_qs4x2a1.3333.png")
    source = QuiltSource(QuiltSequence(tmp_path), small_display)
    said = []
    c = Controls(source.live, said.append, source.fixed)
    for name in ("EQUAL", "9", "RIGHT_BRACKET", "COMMA", "TAB", "F", "LEFT"):
        c.on_key(name)
        assert said[-1] == "player: " + source.fixed, name
    c.on_key("SPACE")
    c.on_key("R")
    c.on_key("H")
    c.on_key("Q")
    assert said[-2] == "player: reset to the start" and c.overlay_on and c.quit_requested
    assert source.status() == "quilt  N 8  views 32x24" and source.detail() == "1 quilt, looping"
    text = overlay_text(source.status(), source.detail(), 3, True)
    assert text.splitlines()[1:3] == ["quilt  N 8  views 32x24", "1 quilt, looping  frame 3 (paused)"]
    source.close()
