"""The player (hrtgl play) in a real GLFW window under Xvfb, started here for each run.

The player runs in a subprocess (tests/player_driver.py): its GLX window context stays
apart from this session's EGL ``ctx``, which renders the headless references. Both are
Mesa llvmpipe, so the window's framebuffer must equal the headless panel exactly.
"""
from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import hrtgl
from helpers import ROOT, SCENES, x_env, xvfb
from hrtgl.rig import MAX_VIEWS, Rig
from hrtgl.display import load_display
from hrtgl.methods import REGISTRY
from hrtgl.player import (ANGLE_COARSE, ANGLE_FINE, D_H_COARSE, D_H_FINE, MOVE_COARSE, MOVE_FINE,
                          choose_monitor, key_table_text)
from hrtgl.renderer import Renderer

DRIVER = Path(__file__).resolve().parent / "player_driver.py"
PANEL = (384, 288)                                        # test-small

LIMIT_PROFILE = """
name = "limit-test"
description = "test-small's panel with a lens whose phases reach all 2048 views"
[panel]
width = 384
height = 288
[lens]
period_subpixels = 5.123
slant_subpixels_per_row = 0.2371
[views]
count = 16
viewing_angle = 20.0
view_size = [16, 16]
refs = 4
"""


def drive(scenario: str, out: Path, screen=PANEL, profile="test-small"):
    """Run one driver scenario under a fresh Xvfb; (result.json, {label: screen})."""
    out.mkdir(parents=True, exist_ok=True)
    with xvfb(*screen) as display:
        res = subprocess.run([sys.executable, str(DRIVER), scenario, str(out), str(profile)], env=x_env(display),
                             capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, f"driver {scenario} failed:\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    result = json.loads((out / "result.json").read_text())
    with np.load(out / "screens.npz") as data:
        screens = {k: data[k] for k in data.files}
    return result, screens


def next_method(name: str) -> str:
    """The method Tab switches to from ``name``: the next registered one."""
    names = list(REGISTRY)
    return names[(names.index(name) + 1) % len(names)]


class Headless:
    """The same parameters as a player state, rendered headless through the session's EGL ctx."""

    def __init__(self, ctx, scene, display):
        self.scene = scene
        self.r = Renderer(scene, display, ctx=ctx)

    def panel(self, state) -> np.ndarray:
        cam = replace(self.scene.camera, position=tuple(state["camera"]["position"]),
                      target=tuple(state["camera"]["target"]))
        self.r.set_camera(cam)
        rig = dict(state["rig"])
        rig["view_size"] = tuple(rig["view_size"])
        self.r.set_rig(Rig(**rig))
        self.r.set_fill(state["fill"])
        self.r.set_resolve(state["resolve"])
        return self.r.panel(state["frame"], method=state["method"])

    def close(self):
        self.r.close()


@pytest.fixture
def headless(ctx, knot, small_display):
    h = Headless(ctx, knot, small_display)
    yield h
    h.close()


# ----------------------------------------------------------------- without a window
def test_choose_monitor():
    mons = [("HDMI-1", (1920, 1080), 60), ("DP-2", (384, 288), 30), ("DP-3", (384, 288), 60)]
    i, msg = choose_monitor(mons, None, PANEL)
    assert i == 1 and "'DP-2'" in msg and "panel's resolution" in msg
    i, msg = choose_monitor(mons, None, (7680, 4320))
    assert i == 0 and "no monitor's current mode is the panel's 7680x4320" in msg and "primary" in msg
    assert choose_monitor(mons, "2", PANEL)[0] == 2
    assert choose_monitor(mons, "hdmi", PANEL)[0] == 0        # a unique part, any case
    assert choose_monitor(mons, "DP-3", PANEL)[0] == 2
    for spec, needle in (("5", "no such monitor index"), ("DP", "matches several monitors"),
                         ("VGA", "matches no monitor")):
        with pytest.raises(hrtgl.HrtglError, match=needle):
            choose_monitor(mons, spec, PANEL)
    with pytest.raises(hrtgl.HrtglError, match="no monitor found"):
        choose_monitor([], None, PANEL)


# ----------------------------------------------------------------- in a window
def test_window_framebuffer_equals_headless(tmp_path, headless):
    result, screens = drive("match", tmp_path)
    assert "monitor 0 'screen' (384x288" in result["messages"][0]
    assert "its current mode is the panel's resolution" in result["messages"][0]
    assert [s["rendered"]["frame"] for s in result["steps"]] == [0, 1, 2, 3, 4]
    assert result["steps"][3]["rendered"]["method"] == next_method("hrt")
    assert result["steps"][4]["rendered"]["resolve"] == "fill"     # F: trace -> fill linear
    for step in result["steps"]:
        assert step["drew"] and step["after"]["gl_error"] == "GL_NO_ERROR"
        screen = screens[step["label"]]
        assert screen.shape == (288, 384, 3)
        expected = headless.panel(step["rendered"])
        assert np.array_equal(screen, expected), (step["label"], int((screen != expected).sum()))


def test_each_tweak_steps_and_changes_the_frame(tmp_path, headless, knot):
    from player_driver import TWEAKS
    result, screens = drive("tweaks", tmp_path)
    steps = {s["label"]: s for s in result["steps"]}
    order = ["start"] + [t[0] for t in TWEAKS]
    d0 = steps["start"]["rendered"]["rig"]["zero_parallax"]
    unit = result["move_unit"]
    cam = knot.camera
    fwd = np.subtract(cam.target, cam.position) / np.linalg.norm(np.subtract(cam.target, cam.position))
    right = np.cross(fwd, cam.up) / np.linalg.norm(np.cross(fwd, cam.up))
    expect = {   # label: (what, function of the previous state giving its expected value)
        "dh_up": ("zero_parallax", lambda s: s["rig"]["zero_parallax"] + D_H_FINE * d0),
        "dh_down_coarse": ("zero_parallax", lambda s: s["rig"]["zero_parallax"] - D_H_COARSE * d0),
        "angle_up": ("viewing_angle", lambda s: s["rig"]["viewing_angle"] + ANGLE_FINE),
        "angle_down_coarse": ("viewing_angle", lambda s: s["rig"]["viewing_angle"] - ANGLE_COARSE),
        "views_down": ("views", lambda s: s["rig"]["views"] - 1),
        "views_up": ("views", lambda s: s["rig"]["views"] + 1),
        "views_lens_refuses": ("views", lambda s: s["rig"]["views"]),      # 17: the lens misses a view
        "views_halve": ("views", lambda s: s["rig"]["views"] // 2),
        "refs_up": ("refs", lambda s: s["rig"]["refs"] + 1),
        "refs_down": ("refs", lambda s: s["rig"]["refs"] - 1),
        "fill": ("resolve", lambda s: "fill"),       # F: trace -> fill linear
        "method": ("method", lambda s: next_method(s["method"])),
        "method_back": ("method", lambda s: "hrt"),
        "move_right": ("position", lambda s: np.add(s["camera"]["position"], MOVE_FINE * unit * right)),
        "move_forward": ("position", lambda s: np.add(s["camera"]["position"], MOVE_FINE * unit * fwd)),
        "move_left_coarse": ("position", lambda s: np.add(s["camera"]["position"], -MOVE_COARSE * unit * right)),
        "move_back": ("position", lambda s: np.add(s["camera"]["position"], -MOVE_FINE * unit * fwd)),
        "resume": ("paused", lambda s: False),
        "pause": ("frame", lambda s: s["frame"] + 1),   # resumed for one frame, then paused
        "reset": ("frame", lambda s: 0),
    }

    def value(state, what):
        if what in state["rig"]:
            return state["rig"][what]
        if what == "position":
            return np.asarray(state["camera"]["position"])
        return state[what]

    unchanged_picture = {"views_lens_refuses", "resume"}   # resume shows on the next frame
    for prev_label, label in zip(order, order[1:]):
        prev, step = steps[prev_label]["rendered"], steps[label]["rendered"]
        what, want = expect[label]
        got = value(step, what)
        if isinstance(got, float) or isinstance(got, np.ndarray):
            assert np.allclose(got, want(prev), rtol=0, atol=1e-9), (label, got, want(prev))
        else:
            assert got == want(prev), (label, got, want(prev))
        assert steps[label]["after"]["gl_error"] == "GL_NO_ERROR"
        changed = not np.array_equal(screens[label], screens[prev_label])
        assert changed == (label not in unchanged_picture), label
        expected = headless.panel(step)
        assert np.array_equal(screens[label], expected), (label, int((screens[label] != expected).sum()))
    assert any("without subpixels" in m and "kept views = 16" in m for m in steps["views_lens_refuses"]["said"])
    start, reset = steps["start"]["rendered"], steps["reset"]["rendered"]
    assert {k: reset[k] for k in ("rig", "camera", "method", "fill", "resolve", "frame")} == \
        {k: start[k] for k in ("rig", "camera", "method", "fill", "resolve", "frame")}
    assert np.array_equal(screens["reset"], screens["start"])
    # clamps: each stops at its bound with a message, then says it stays there
    clamps, near = result["clamps"], result["near"]
    for label, what, bound in (("dh_min", "zero_parallax", near + D_H_FINE * d0), ("angle_min", "viewing_angle", 0.0),
                               ("refs_min", "refs", 1), ("views_min", "views", 1)):
        said = clamps[label]["said"]
        assert clamps[label]["state"]["rig"][what] == pytest.approx(bound, abs=1e-12), label
        assert any(" stays " in m for m in said), (label, said)
    assert any("d_h = " in m and "clamped to" in m for m in clamps["dh_min"]["said"])
    assert steps["clamped"]["drew"] and steps["clamped"]["after"]["gl_error"] == "GL_NO_ERROR"
    assert np.array_equal(screens["clamped"], headless.panel(steps["clamped"]["rendered"]))


def test_views_up_to_the_gl_limit_and_back_leaks_nothing(tmp_path, ctx, knot):
    profile = tmp_path / "limit-test.toml"
    profile.write_text(LIMIT_PROFILE)
    result, screens = drive("limit", tmp_path / "run", profile=profile)
    assert int(result["max_layers"]) == MAX_VIEWS == 2048
    assert result["views"] == [32, 64, 128, 256, 512, 1024, 2048, 2048, 1024, 512, 256, 128, 64, 32, 16]
    assert "player: N stays 2048 (the GL texture-array layer limit)" in result["steps"][8]["said"]
    assert any("N stays 2048 (the GL texture-array layer limit)" in m for m in result["said_at_limit"])
    for step in result["steps"]:
        assert step["drew"] and step["after"]["gl_error"] == "GL_NO_ERROR", step["label"]
    assert result["objects_end"] == result["objects_start"], (result["objects_start"], result["objects_end"])
    h = Headless(ctx, knot, load_display(profile))
    try:
        for label in ("up6", "end"):               # N = 2048, and back at 16 after M went 6 and back
            step = next(s for s in result["steps"] if s["label"] == label)
            assert np.array_equal(screens[label], h.panel(step["rendered"])), label
    finally:
        h.close()


def test_iconify_resize_overlay_and_key_errors(tmp_path, headless):
    result, screens = drive("robust", tmp_path, screen=(640, 480))
    steps = {s["label"]: s for s in result["steps"]}
    said = result["messages"]
    panel = headless.panel(steps["windowed"]["rendered"])
    # fullscreen on a 640x480 primary: said so; the panel 1:1 at the bottom-left, the rest black
    first = said[:result["fallback_messages"]]
    assert any("no monitor's current mode is the panel's 384x288; using the primary" in m for m in first)
    assert any("640x480, not the panel's native 384x288" in m and "never scaled" in m for m in first)
    fallback = screens["fallback"]
    assert fallback.shape == (480, 640, 3)
    assert np.array_equal(fallback[480 - 288:, :384], panel)
    assert not fallback[:480 - 288].any() and not fallback[:, 384:].any()
    assert np.array_equal(screens["windowed"], panel)
    # H: the key table on the terminal, the overlay in the top-left corner only
    assert key_table_text() in "\n".join(result["help"])
    diff = np.any(screens["overlay"] != panel, axis=2)
    rows, cols = np.nonzero(diff)
    assert diff.any() and rows.min() < 20 and cols.min() < 20 and rows.max() < 288 and cols.max() < 384
    assert not diff[:, cols.max() + 1:].any() and not diff[rows.max() + 1:].any()
    assert np.array_equal(screens["overlay_off"], panel)
    # C: a PNG of the panel
    shot = [m for m in result["shot"] if "screenshot" in m][0].split("screenshot ", 1)[1]
    assert np.array_equal(np.asarray(Image.open(shot)), panel)
    # resize: the framebuffer follows; the panel stays 1:1 from the bottom-left corner, with a warning
    assert result["resized_small"] and result["resized_large"] and result["resized_native"]
    assert any("300x200, not the panel's native" in m for m in said)
    assert np.array_equal(screens["resize_small"], panel[288 - 200:, :300])
    large = screens["resize_large"]
    assert large.shape == (400, 500, 3) and np.array_equal(large[400 - 288:, :384], panel)
    assert not large[:400 - 288].any() and not large[:, 384:].any()
    assert np.array_equal(screens["resize_native"], panel)
    # iconify: the request does not crash; a 0x0 framebuffer draws nothing, without a GL error
    assert steps["iconify_request"]["after"]["gl_error"] == "GL_NO_ERROR"
    assert steps["zero"]["drew"] is False and "zero" not in screens and result["gl_error_zero"] == "GL_NO_ERROR"
    assert steps["restored"]["drew"] and np.array_equal(screens["restored"], panel)
    # an error in a key handler is printed with its traceback; the loop goes on; Q quits
    boom = "\n".join(result["boom"])
    assert "error handling key" in boom and "RuntimeError: boom from a test" in boom and "Traceback" in boom
    assert result["run_rc"] == 0 and result["shown_after_run"] == result["shown_before_run"] + 2
    assert result["should_close"] and result["frames_after_quit"] == 0


def test_cli_play_frames_and_record(tmp_path, headless):
    rec = tmp_path / "rec"
    args = [sys.executable, "-m", "hrtgl", "play", SCENES / "knot.toml", "--display", "test-small",
            "--frames", "3", "--record", rec]
    with xvfb(*PANEL) as display:
        env = x_env(display)
        run = lambda *extra: subprocess.run([*map(str, args), *extra], env=env, capture_output=True,  # noqa: E731
                                            text=True, timeout=300, cwd=tmp_path)
        res = run()
        assert res.returncode == 0, res.stderr
        assert "panel's resolution" in res.stdout and "3 frames; frame time" in res.stdout
        again = run()
        assert again.returncode == 2 and again.stderr.count("\n") == 1
        assert "panel_0000.png exists" in again.stderr and "--force" in again.stderr
        assert run("--force").returncode == 0
        bad = run("--force", "--monitor", "7")
        assert bad.returncode == 2 and "--monitor 7: no such monitor index (connected: 0 'screen' 384x288)" \
            in bad.stderr
    bad = subprocess.run([*map(str, args[:7]), "--method", "nope"], env=env, capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert bad.returncode == 2 and "--method nope: must be one of " + ", ".join(REGISTRY) in bad.stderr
    assert sorted(p.name for p in rec.iterdir()) == ["panel_0000.png", "panel_0001.png", "panel_0002.png"]
    for frame in range(3):   # the defaults, played: frames 0, 1, 2 of the turntable
        assert np.array_equal(np.asarray(Image.open(rec / f"panel_{frame:04d}.png")), headless.r.panel(frame))


def test_docs_key_table_is_generated_from_the_code():
    """docs/player.md's key table is KEY_TABLE's (tools/doc_keys.py writes it)."""
    from hrtgl.player import KEYS_BEGIN, KEYS_END, key_table_markdown
    doc = (ROOT / "docs" / "player.md").read_text()
    block = KEYS_BEGIN + doc.split(KEYS_BEGIN, 1)[1].split(KEYS_END, 1)[0] + KEYS_END
    assert block == key_table_markdown()
