"""Runs the player in a subprocess for tests/test_player.py (its GLX window context stays out
of the test session's EGL context). Usage: player_driver.py SCENARIO OUT_DIR [DISPLAY_PROFILE].

Each scenario drives a real Player under the X server in $DISPLAY, presses keys through
Player.on_key (by name, as in hrtgl.player.controls.BINDINGS), and writes OUT_DIR/result.json
(states and messages) and OUT_DIR/screens.npz (the window's framebuffer read back after each
frame, before the swap).
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

import glfw
import numpy as np

from hrtgl import gl, load_display, load_scene
from hrtgl.player import Player, SceneSource

ROOT = Path(__file__).resolve().parent.parent
KNOT = ROOT / "scenes" / "knot.toml"


class Run:
    def __init__(self, out: Path):
        self.out = out
        self.messages: list[str] = []
        self.screens: dict[str, np.ndarray] = {}
        self.steps: list[dict] = []
        self.extra: dict = {}

    def say(self, text):
        self.messages.append(text)
        print(text, flush=True)

    def state(self, p: Player) -> dict:
        r = p.source.live
        return {"rig": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(r.rig).items()},
                "camera": {"position": list(r.scene.camera.position), "target": list(r.scene.camera.target)},
                "method": r.method, "fill": r.fill, "resolve": r.resolve, "frame": p.controls.frame,
                "paused": p.controls.paused, "overlay": p.controls.overlay_on, "fb_size": list(p.window.fb_size),
                "gl_error": p.ctx.error}

    def tick(self, p: Player, label: str, **info) -> dict:
        """One frame; the screen (read by on_frame before the swap) is stored under label."""
        before = self.state(p)
        captured = []
        p.on_frame = lambda player: captured.append(player.read_screen())
        drawn = p.tick()
        p.on_frame = None
        step = {"label": label, "drew": drawn, "rendered": before, "after": self.state(p),
                "messages": len(self.messages), **info}
        if captured:
            self.screens[label] = captured[0]
        self.steps.append(step)
        return step

    def key(self, p: Player, name: str, shift: bool = False):
        before = len(self.messages)
        p.on_key(name, shift=shift)
        return self.messages[before:]

    def save(self):
        np.savez_compressed(self.out / "screens.npz", **self.screens)
        (self.out / "result.json").write_text(json.dumps(
            {"messages": self.messages, "steps": self.steps, **self.extra}, indent=1))


def match(run: Run, profile: str):
    """Frames as played, then after switching method and fill: to compare with headless."""
    with Player(SceneSource(load_scene(KNOT), load_display(profile)), say=run.say) as p:
        run.extra["renderer"] = p.source.live.renderer_string
        for i in range(3):
            run.tick(p, f"play{i}")
        run.key(p, "TAB")
        run.tick(p, "method2")
        while p.source.live.method != "hrt":
            run.key(p, "TAB")
        run.key(p, "F")
        run.tick(p, "fill")


# (label, key, shift): every live tweak once, the clamps, and the lens refusing N = 17.
TWEAKS = [
    ("dh_up", "EQUAL", False), ("dh_down_coarse", "MINUS", True), ("angle_up", "0", False),
    ("angle_down_coarse", "9", True), ("views_down", "LEFT_BRACKET", False),
    ("views_up", "RIGHT_BRACKET", False), ("views_lens_refuses", "RIGHT_BRACKET", False),
    ("views_halve", "LEFT_BRACKET", True), ("refs_up", "PERIOD", False), ("refs_down", "COMMA", False),
    ("fill", "F", False), ("method", "TAB", False), ("method_back", "TAB", False),
    ("move_right", "RIGHT", False), ("move_forward", "W", False), ("move_left_coarse", "A", True),
    ("move_back", "DOWN", False), ("resume", "SPACE", False), ("pause", "SPACE", False),
    ("reset", "R", False),
]


def tweaks(run: Run, profile: str):
    with Player(SceneSource(load_scene(KNOT), load_display(profile)), say=run.say) as p:
        run.key(p, "SPACE")                     # paused: only the tweaks change the picture
        run.tick(p, "start")
        for label, name, shift in TWEAKS:
            if label == "method_back":
                while p.source.live.method != "hrt":
                    run.key(p, "TAB")
                run.tick(p, label, key=name, shift=shift, said=[])
                continue
            said = run.key(p, name, shift)
            run.tick(p, label, key=name, shift=shift, said=said)
        # clamps: d_h towards the near plane, the angle to 0, M to 1, N to M
        clamps = {}
        for label, name, shift, presses in [("dh_min", "MINUS", True, 12), ("angle_min", "9", True, 6),
                                           ("refs_min", "COMMA", False, 4), ("views_min", "LEFT_BRACKET", True, 5)]:
            said = []
            for _ in range(presses):
                said += run.key(p, name, shift)
            clamps[label] = {"said": said, "state": run.state(p)}
        run.tick(p, "clamped")
        run.extra["clamps"] = clamps
        run.extra["near"] = p.source.live.scene.camera.near
        run.extra["move_unit"] = p.controls.move_unit


def limit(run: Run, profile: str):
    """N doubled up to the GL layer limit and halved back, tiny views; GL objects counted."""
    source = SceneSource(load_scene(KNOT), load_display(profile), views=16, refs=4, view_size=(16, 16))
    with Player(source, windowed=True, say=run.say) as p:
        run.extra["max_layers"] = p.ctx.info["GL_MAX_ARRAY_TEXTURE_LAYERS"]
        run.tick(p, "start")
        run.extra["objects_start"] = gl.live_object_count()
        views = []
        for i in range(8):                      # 32 .. 2048, then one press past the limit
            said = run.key(p, "RIGHT_BRACKET", True)
            run.tick(p, f"up{i}", said=said)
            views.append(p.source.live.rig.views)
        run.extra["said_at_limit"] = run.key(p, "RIGHT_BRACKET", False)
        run.extra["objects_at_limit"] = gl.live_object_count()
        for i in range(7):                      # 1024 .. 16
            said = run.key(p, "LEFT_BRACKET", True)
            run.tick(p, f"down{i}", said=said)
            views.append(p.source.live.rig.views)
        for name in ("PERIOD", "PERIOD", "COMMA", "COMMA"):   # M 5, 6, 5, 4
            run.key(p, name)
            run.tick(p, f"refs_{name}")
        run.tick(p, "end")
        run.extra["objects_end"] = gl.live_object_count()
        run.extra["views"] = views


def wait_for(p: Player, cond, seconds=3.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        p.window.poll()
        if cond():
            return True
        time.sleep(0.02)
    return False


def robust(run: Run, profile: str):
    display = load_display(profile)
    scene = load_scene(KNOT)
    # fullscreen on a monitor that is not the panel's size: the primary, with a warning
    with Player(SceneSource(scene, display), say=run.say) as p:
        run.key(p, "SPACE")
        run.tick(p, "fallback")
    run.extra["fallback_messages"] = len(run.messages)
    with Player(SceneSource(scene, display), windowed=True, say=run.say, screenshots=str(run.out)) as p:
        run.key(p, "SPACE")
        run.tick(p, "windowed")
        run.extra["help"] = run.key(p, "H")
        run.tick(p, "overlay")
        run.key(p, "H")
        run.tick(p, "overlay_off")
        run.extra["shot"] = run.key(p, "C")
        run.tick(p, "shot")
        run.extra["shot"] += run.messages[-1:]
        # resize smaller and larger than the panel, then back
        for label, size in (("small", (300, 200)), ("large", (500, 400)), ("native", (384, 288))):
            glfw.set_window_size(p.window.handle, *size)
            run.extra[f"resized_{label}"] = wait_for(p, lambda: p.window.fb_size == size)
            run.tick(p, f"resize_{label}")
        # iconify (a real request to the X server; without a window manager it may do nothing),
        # then the 0x0 framebuffer an iconified window reports, as GLFW would deliver it
        glfw.iconify_window(p.window.handle)
        wait_for(p, lambda: False, 0.3)
        run.tick(p, "iconify_request")
        glfw.restore_window(p.window.handle)
        wait_for(p, lambda: False, 0.3)
        p.window.on_framebuffer_size(0, 0)
        run.tick(p, "zero")
        run.extra["gl_error_zero"] = p.ctx.error
        p.window.on_framebuffer_size(*glfw.get_framebuffer_size(p.window.handle))
        run.tick(p, "restored")
        # an error inside a key handler is printed and the loop goes on

        def boom(fill):
            raise RuntimeError("boom from a test")
        p.source.live.set_fill = boom
        run.extra["boom"] = run.key(p, "F")
        run.extra["shown_before_run"] = p.shown
        p.frames = p.shown + 2
        run.extra["run_rc"] = p.run()
        run.extra["shown_after_run"] = p.shown
        run.key(p, "Q")
        run.extra["should_close"] = p.controls.quit_requested
        p.frames = None
        start = p.shown
        p.run()                                 # returns at once: Q asked to close
        run.extra["frames_after_quit"] = p.shown - start


def main():
    scenario, out = sys.argv[1], Path(sys.argv[2])
    profile = sys.argv[3] if len(sys.argv) > 3 else "test-small"
    run = Run(out)
    try:
        globals()[scenario](run, profile)
    finally:
        run.save()


if __name__ == "__main__":
    main()
