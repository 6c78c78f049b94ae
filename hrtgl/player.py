"""The player: the panel image, straight from the fused shading + interleave pass, in a
fullscreen GLFW window on the SMV display, with the rig changed live from the keyboard.

    with Player(scene, display, monitor=None) as p:   # opens the window
        p.run()                                        # until Q / Esc / --frames

The window's context comes from :func:`hrtgl.context.create_context` (``window=True``)
and the frames from the same :class:`~hrtgl.renderer.Renderer` as headless, rendering
into the window's framebuffer (``ctx.screen``). Key handling is :meth:`Player.on_key`,
a plain method (tests call it directly); :meth:`Player.tick` draws one frame.
"""
from __future__ import annotations

import math
import time
import traceback
from collections import deque
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import gl
from .cameras import camera_basis
from .context import create_context
from .errors import HrtglError
from .methods import REGISTRY
from .output import write_png
from .renderer import Renderer
from .rig import DEFAULT_FILL, DEFAULT_RESOLVE, FILLS, MAX_ANGLE, MAX_COORDINATE, MAX_REFS, MAX_VIEWS, resolve_rig

# What F cycles through: (resolve, fill) for the dense pixels no reference sample stands for
HOLE_MODES = (("trace", DEFAULT_FILL),) + tuple(("fill", fill) for fill in FILLS)
# Steps of the live keys (Shift picks the coarse one).
D_H_FINE, D_H_COARSE = 0.01, 0.10        # fractions of the starting zero-parallax distance d_h
ANGLE_FINE, ANGLE_COARSE = 1.0, 5.0      # degrees
ANGLE_MAX = MAX_ANGLE - ANGLE_FINE       # the rig allows [0, MAX_ANGLE)
MOVE_FINE, MOVE_COARSE = 0.02, 0.10      # fractions of the starting camera-to-target distance

# (keys, what they do): the table H prints and the overlay shows (docs/player.md has it too).
KEY_TABLE = (
    ("H", "this key table on the terminal; on-screen overlay on/off"),
    ("= / -", "d_h up / down by 1% of its starting value (Shift: 10%)"),
    ("0 / 9", "viewing angle up / down by 1 degree (Shift: 5)"),
    ("] / [", "views N up / down by 1 (Shift: double / halve)"),
    (". / ,", "reference views M up / down by 1"),
    ("Tab", "next method (" + ", ".join(REGISTRY) + ")"),
    ("F", "next way to resolve what no reference saw ("
     + ", ".join("trace" if res == "trace" else f"fill {fill}" for res, fill in HOLE_MODES) + ")"),
    ("Space", "pause / resume the animation"),
    ("arrows / WASD", "move the centre camera left, right, forward, back (Shift: 5x)"),
    ("C", "screenshot of the panel (PNG)"),
    ("R", "reset everything to the start"),
    ("Q / Esc", "quit"),
)


def key_table_text() -> str:
    width = max(len(k) for k, _ in KEY_TABLE)
    return "\n".join(f"  {k:<{width}}  {what}" for k, what in KEY_TABLE)


def choose_monitor(monitors, spec, panel_size) -> tuple[int, str]:
    """Pick a monitor. ``monitors``: (name, (width, height), refresh_hz) of each current mode,
    the primary first (GLFW's order). ``spec``: None, an index or a name (exact, else a unique
    case-insensitive part). Default: the first whose current mode is the panel's resolution,
    else the primary. Returns (index, a message saying which and why)."""
    if not monitors:
        raise HrtglError("no monitor found (is the display connected? under X, is DISPLAY set?)")
    listing = ", ".join(f"{i} '{n}' {w}x{h}" for i, (n, (w, h), _) in enumerate(monitors))

    def describe(i):
        name, (w, h), hz = monitors[i]
        return f"monitor {i} '{name}' ({w}x{h} @ {hz} Hz)"

    if spec is not None:
        text = str(spec).strip()
        if text.isdigit():
            i = int(text)
            if i >= len(monitors):
                raise HrtglError(f"--monitor {text}: no such monitor index (connected: {listing})")
        else:
            exact = [i for i, (n, _, _) in enumerate(monitors) if n == text]
            part = [i for i, (n, _, _) in enumerate(monitors) if text.lower() in n.lower()]
            found = exact or part
            if len(found) != 1:
                why = "matches several monitors" if found else "matches no monitor"
                raise HrtglError(f"--monitor '{text}': {why} (connected: {listing})")
            i = found[0]
        return i, f"{describe(i)}, as asked"
    for i, (_, size, _) in enumerate(monitors):
        if tuple(size) == tuple(panel_size):
            return i, f"{describe(i)}: its current mode is the panel's resolution"
    pw, ph = panel_size
    return 0, (f"no monitor's current mode is the panel's {pw}x{ph}; using the primary, {describe(0)} "
               f"(pick another with --monitor NAME_OR_INDEX; connected: {listing})")


def collect_garbage(ctx) -> int:
    """``ctx.gc()`` for a "context_gc" context, minus a moderngl 5.13 trap: a wrapper released
    explicitly is queued again when Python collects it (as an InvalidObject, which has no
    ``release``), and ``ctx.gc()`` then raises AttributeError. Returns how many it released."""
    count = 0
    queue = ctx.objects
    while queue:
        obj = queue.popleft()
        release = getattr(obj, "release", None)
        if release is not None:
            release()
            count += 1
    return count


def _glfw():
    try:
        import glfw
    except ImportError as exc:   # the wheel bundles libglfw; a broken install lands here
        raise HrtglError(f"cannot load GLFW: {exc}") from None
    return glfw


class Overlay:
    """Text rasterized with Pillow's default font into a small texture, blended in a corner."""

    MARGIN = 8

    def __init__(self, ctx, programs):
        self.ctx = ctx
        self.programs = programs
        self.prog = programs.get(vertex_shader="overlay.vert", fragment_shader="overlay.frag")
        self.vao = ctx.vertex_array(self.prog, [])
        self.texture = None
        self.text = None

    def _upload(self, text: str) -> None:
        """Lines of text; a tab splits a line into two columns (Pillow's default font is proportional)."""
        from PIL import Image, ImageDraw, ImageFont
        font = ImageFont.load_default()
        rows = [line.split("\t", 1) for line in text.split("\n")]
        ascent, descent = font.getmetrics()
        line_h, pad, gap = ascent + descent + 2, 4, 10
        col = max((font.getlength(r[0]) for r in rows if len(r) == 2), default=0) + gap
        width = max(font.getlength(r[0]) if len(r) == 1 else col + font.getlength(r[1]) for r in rows)
        size = (int(math.ceil(width)) + 2 * pad, line_h * len(rows) + 2 * pad)
        image = Image.new("RGBA", size, (0, 0, 0, 190))
        draw = ImageDraw.Draw(image)
        for n, parts in enumerate(rows):
            y = pad + n * line_h
            draw.text((pad, y), parts[0], font=font, fill=(255, 255, 255, 255))
            if len(parts) == 2:
                draw.text((pad + col, y), parts[1], font=font, fill=(255, 255, 255, 255))
        if self.texture is not None and self.texture.size != size:
            self.texture.release()
            self.texture = None
        if self.texture is None:
            self.texture = self.ctx.texture(size, 4)
            self.texture.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
        self.texture.write(image.tobytes())
        self.text = text

    def draw(self, text: str, framebuffer_size) -> None:
        """Blend ``text`` into the top-left corner, magnified by a whole factor on big panels."""
        if text != self.text:
            self._upload(text)
        fw, fh = framebuffer_size
        scale = max(1, fh // 600)
        w, h = self.texture.size[0] * scale, self.texture.size[1] * scale
        m = self.MARGIN * scale
        self.ctx.screen.use()
        self.ctx.viewport = (m, fh - m - h, w, h)
        self.texture.use(0)
        self.prog["overlay_text"].value = 0
        self.ctx.enable(self.ctx.BLEND)
        self.ctx.blend_func = self.ctx.SRC_ALPHA, self.ctx.ONE_MINUS_SRC_ALPHA
        self.vao.render(self.ctx.TRIANGLE_STRIP, vertices=4)
        self.ctx.disable(self.ctx.BLEND)
        self.ctx.blend_func = self.ctx.ONE, self.ctx.ZERO

    def release(self) -> None:
        if self.vao is None:
            return
        self.vao.release()
        if self.texture is not None:
            self.texture.release()
        self.programs.put(self.prog)
        self.vao = self.texture = None


class Player:
    """A window on the SMV display showing ``scene`` live; see the module docstring.

    ``monitor``: index or name (default: see :func:`choose_monitor`); ``windowed``: a window
    of the panel's size instead of fullscreen; ``frames``: stop after that many displayed
    frames; ``record``: a folder for every displayed panel (``panel_0000.png`` ...; checked
    by the caller); ``screenshots``: the folder C writes to; ``say``: where messages go.
    ``rig_overrides`` as for :func:`~hrtgl.cameras.resolve_rig`. ``source``: a callable
    ``ctx -> renderer-like`` used instead of a Renderer on the window's context (e.g.
    :class:`hrtgl.quilts.QuiltPlayback` for ``--quilts``; it needs ``scene``, ``rig``,
    ``method``, ``fill``, ``programs``, ``render_to(framebuffer, frame)`` and ``close()``).
    """

    def __init__(self, scene, display, *, method: str = "hrt", fill: str = DEFAULT_FILL, monitor=None,
                 windowed: bool = False, frames: int | None = None, record=None, screenshots=".",
                 say=None, source=None, panel_pass: str = "auto", resolve: str = DEFAULT_RESOLVE,
                 meshes=None, **rig_overrides):
        if method not in REGISTRY:
            raise HrtglError(f"method '{method}': must be one of {', '.join(REGISTRY)}")
        self.scene = scene
        self.display = display
        self.frames = frames
        self.record = Path(record) if record is not None else None
        self.screenshots = Path(screenshots)
        self.say = say or (lambda text: print(text, flush=True))
        self.start_rig = resolve_rig(scene, display, **rig_overrides)
        self.start_camera = scene.camera
        self.start_method, self.start_fill, self.start_resolve = method, fill, resolve
        cam = scene.camera
        self.move_unit = float(np.linalg.norm(np.subtract(cam.target, cam.position)))
        self.frame = 0            # animation frame (advances unless paused)
        self.shown = 0            # frames displayed
        self.paused = False
        self.overlay_on = False
        self.on_frame = None      # called with the player after drawing, before the swap (tests)
        self.frame_ms: list[float] = []
        self._swaps: deque = deque(maxlen=32)
        self._shot_pending = False
        self._warned_size = None
        self._panel_path = None   # the renderer's last panel path, to say when 'auto' re-picks
        self.glfw = _glfw()
        self._keys = self._bindings()
        self.window = None
        self.renderer = self.overlay = self.ctx = None
        self._glfw_up = False
        try:
            self._open(monitor, windowed)
            self.renderer = (source(self.ctx) if source is not None else   # e.g. hrtgl.quilts.QuiltPlayback
                             Renderer(scene, display, self.start_rig, method=method, fill=fill, ctx=self.ctx,
                                      panel_pass=panel_pass, resolve=resolve, meshes=meshes))
            self.overlay = Overlay(self.ctx, self.renderer.programs)
        except BaseException:
            self.close()
            raise
        self._update_title()

    # ----------------------------------------------------------------- window
    def _open(self, monitor_spec, windowed: bool) -> None:
        glfw = self.glfw
        if not glfw.init():
            raise HrtglError("cannot initialise GLFW: no display to open a window on "
                             "(set DISPLAY, or run under Xvfb for a virtual one)")
        self._glfw_up = True
        monitors = glfw.get_monitors() or []
        modes = [glfw.get_video_mode(m) for m in monitors]
        listing = [(glfw.get_monitor_name(m).decode(errors="replace"), tuple(v.size), v.refresh_rate)
                   for m, v in zip(monitors, modes)]
        if windowed and monitor_spec is None:
            monitor = None
        else:
            index, message = choose_monitor(listing, monitor_spec, self.display.size)
            monitor, mode = monitors[index], modes[index]
            self.say(f"player: {message}")
        hints = {glfw.CONTEXT_VERSION_MAJOR: 4, glfw.CONTEXT_VERSION_MINOR: 3,
                 glfw.OPENGL_PROFILE: glfw.OPENGL_CORE_PROFILE, glfw.OPENGL_FORWARD_COMPAT: True,
                 glfw.DOUBLEBUFFER: True, glfw.SAMPLES: 0, glfw.SRGB_CAPABLE: False,
                 glfw.DEPTH_BITS: 0, glfw.STENCIL_BITS: 0,
                 # one panel pixel per framebuffer pixel: no HiDPI scaling anywhere
                 glfw.SCALE_TO_MONITOR: False, glfw.COCOA_RETINA_FRAMEBUFFER: False,
                 glfw.AUTO_ICONIFY: False, glfw.RESIZABLE: windowed}
        glfw.default_window_hints()
        for hint, value in hints.items():
            glfw.window_hint(hint, value)
        title = f"hrtgl {self.scene.name}"
        if windowed:
            w, h = self.display.size
            self.window = glfw.create_window(w, h, title, None, None)
            if monitor is not None and self.window:
                x, y = glfw.get_monitor_pos(monitor)
                glfw.set_window_pos(self.window, x, y)
        else:
            # windowed fullscreen: the monitor's current mode and refresh rate, no mode switch
            glfw.window_hint(glfw.RED_BITS, mode.bits.red)
            glfw.window_hint(glfw.GREEN_BITS, mode.bits.green)
            glfw.window_hint(glfw.BLUE_BITS, mode.bits.blue)
            glfw.window_hint(glfw.REFRESH_RATE, mode.refresh_rate or glfw.DONT_CARE)
            self.window = glfw.create_window(mode.size.width, mode.size.height, title, monitor, None)
        if not self.window:
            raise HrtglError("cannot open an OpenGL 4.3 core window through GLFW "
                             "(the driver offers no 4.3 core context for this display?)")
        glfw.make_context_current(self.window)
        glfw.swap_interval(1)   # vsync
        self.ctx = create_context(window=True)
        self.fb_size = tuple(glfw.get_framebuffer_size(self.window))
        self._check_size()
        glfw.set_key_callback(self.window, lambda win, key, scancode, action, mods: self.on_key(key, action, mods))
        glfw.set_framebuffer_size_callback(self.window, lambda win, w, h: self.on_framebuffer_size(w, h))
        glfw.set_window_iconify_callback(self.window, lambda win, iconified: self.on_iconify(iconified))

    def _check_size(self) -> None:
        size = self.fb_size
        if size == self.display.size or size == self._warned_size or 0 in size:
            return
        self._warned_size = size
        pw, ph = self.display.size
        self.say(f"player: WARNING: the window's framebuffer is {size[0]}x{size[1]}, not the panel's native "
                 f"{pw}x{ph}: the panel is drawn 1:1 from the bottom-left corner, cropped or padded, "
                 f"never scaled (a scaled interleaved image is wrong on a lenticular display)")

    def on_framebuffer_size(self, width: int, height: int) -> None:
        self.fb_size = (int(width), int(height))
        if 0 not in self.fb_size:
            self._check_size()

    def on_iconify(self, iconified) -> None:
        self.say("player: iconified, not rendering" if iconified else "player: restored")

    def poll(self) -> None:
        self.glfw.poll_events()

    # ----------------------------------------------------------------- keys
    def _bindings(self):
        g = self.glfw
        step = lambda fn, *a: (lambda shift: fn(*a, shift))      # noqa: E731
        once = lambda fn, *a: (lambda shift: fn(*a))             # noqa: E731
        return {
            g.KEY_H: (once(self.toggle_help), False),
            g.KEY_EQUAL: (step(self.step_zero_parallax, +1), True),
            g.KEY_KP_ADD: (step(self.step_zero_parallax, +1), True),
            g.KEY_MINUS: (step(self.step_zero_parallax, -1), True),
            g.KEY_KP_SUBTRACT: (step(self.step_zero_parallax, -1), True),
            g.KEY_0: (step(self.step_angle, +1), True),
            g.KEY_9: (step(self.step_angle, -1), True),
            g.KEY_RIGHT_BRACKET: (step(self.step_views, +1), True),
            g.KEY_LEFT_BRACKET: (step(self.step_views, -1), True),
            g.KEY_PERIOD: (once(self.step_refs, +1), True),
            g.KEY_COMMA: (once(self.step_refs, -1), True),
            g.KEY_TAB: (once(self.next_method), False),
            g.KEY_F: (once(self.next_fill), False),
            g.KEY_SPACE: (once(self.toggle_pause), False),
            g.KEY_LEFT: (step(self.move_camera, -1, 0), True),
            g.KEY_A: (step(self.move_camera, -1, 0), True),
            g.KEY_RIGHT: (step(self.move_camera, +1, 0), True),
            g.KEY_D: (step(self.move_camera, +1, 0), True),
            g.KEY_UP: (step(self.move_camera, 0, +1), True),
            g.KEY_W: (step(self.move_camera, 0, +1), True),
            g.KEY_DOWN: (step(self.move_camera, 0, -1), True),
            g.KEY_S: (step(self.move_camera, 0, -1), True),
            g.KEY_C: (once(self.request_screenshot), False),
            g.KEY_R: (once(self.reset), False),
            g.KEY_Q: (once(self.quit), False),
            g.KEY_ESCAPE: (once(self.quit), False),
        }

    def on_key(self, key: int, action: int, mods: int = 0) -> None:
        """GLFW's key callback, callable directly. Steps act on press and repeat, toggles on
        press. Any error is printed (with its traceback unless it is an HrtglError); the
        loop goes on."""
        g = self.glfw
        if action not in (g.PRESS, g.REPEAT):
            return
        entry = self._keys.get(key)
        if entry is None:
            return
        handler, repeats = entry
        if action == g.REPEAT and not repeats:
            return
        try:
            handler(bool(mods & g.MOD_SHIFT))
        except HrtglError as exc:
            self.say(f"player: {exc}")
        except Exception:
            name = g.get_key_name(key, 0) if self._glfw_up else None
            self.say(f"player: error handling key {name or key}; the player goes on:\n"
                     + traceback.format_exc().rstrip())
        self._update_title()

    def _clamped(self, name: str, value, current, lo, hi, why_lo: str, why_hi: str):
        """``value`` clamped to [lo, hi], saying so when it had to be."""
        if lo <= value <= hi:
            return value
        bound, why = (lo, why_lo) if value < lo else (hi, why_hi)
        if bound == current:
            self.say(f"player: {name} stays {bound:g} ({why})")
        else:
            side = "below" if value < lo else "above"
            self.say(f"player: {name} = {value:g} is {side} {bound:g} ({why}); clamped to {bound:g}")
        return bound

    def _set_rig(self, **changes) -> bool:
        """renderer.set_rig, printing a refusal (lens, texture limits) instead of raising."""
        rig = self.renderer.rig
        if all(getattr(rig, k) == v for k, v in changes.items()):
            return False
        try:
            self.renderer.set_rig(**changes)
        except HrtglError as exc:
            self.say(f"player: {exc}; kept " + ", ".join(f"{k} = {getattr(rig, k):g}" for k in changes))
            return False
        return True

    def zero_parallax_step(self, coarse: bool) -> float:
        return (D_H_COARSE if coarse else D_H_FINE) * self.start_rig.zero_parallax

    def step_zero_parallax(self, sign: int, coarse: bool = False) -> None:
        cam = self.renderer.scene.camera
        current = self.renderer.rig.zero_parallax
        lo = cam.near + self.zero_parallax_step(False)
        # the rig's own bound, not the far plane: a zero-parallax plane beyond it is a valid rig (hrtgl/rig.py)
        value = self._clamped("d_h", current + sign * self.zero_parallax_step(coarse), current, lo, MAX_COORDINATE,
                              f"it must stay beyond the near plane {cam.near:g}",
                              "the rig's limit, kept finite in float32")
        self._set_rig(zero_parallax=float(value))

    def step_angle(self, sign: int, coarse: bool = False) -> None:
        current = self.renderer.rig.viewing_angle
        value = current + sign * (ANGLE_COARSE if coarse else ANGLE_FINE)
        value = self._clamped("viewing angle", value, current, 0.0, ANGLE_MAX, "no negative angles",
                              f"the rig allows less than {MAX_ANGLE:g} degrees")
        self._set_rig(viewing_angle=float(value))

    def step_views(self, sign: int, coarse: bool = False) -> None:
        rig = self.renderer.rig
        if coarse:
            value = rig.views * 2 if sign > 0 else rig.views // 2
        else:
            value = rig.views + sign
        value = self._clamped("N", value, rig.views, rig.refs, MAX_VIEWS,
                              f"at least M = {rig.refs} views; lower M with ,", "the GL texture-array layer limit")
        self._set_rig(views=int(value))

    def step_refs(self, sign: int) -> None:
        rig = self.renderer.rig
        hi = min(rig.views, MAX_REFS)
        value = self._clamped("M", rig.refs + sign, rig.refs, 1, hi, "at least one reference",
                              f"at most min(N = {rig.views}, {MAX_REFS})")
        self._set_rig(refs=int(value))

    def next_method(self) -> None:
        names = list(REGISTRY)
        r = self.renderer
        r.method = names[(names.index(r.method) + 1) % len(names)] if r.method in names else names[0]
        self.say(f"player: method {r.method}")

    def next_fill(self) -> None:
        """F: the next of HOLE_MODES (quilts, which have no dense views: the next fill)."""
        r = self.renderer
        if not hasattr(r, "set_resolve"):
            r.set_fill(FILLS[(FILLS.index(r.fill) + 1) % len(FILLS)])
            self.say(f"player: fill {r.fill}")
            return
        now = (r.resolve, r.fill if r.resolve == "fill" else DEFAULT_FILL)
        i = HOLE_MODES.index(now) if now in HOLE_MODES else -1
        resolve, fill = HOLE_MODES[(i + 1) % len(HOLE_MODES)]
        r.set_resolve(resolve)
        r.set_fill(fill)
        self.say(f"player: {'trace' if resolve == 'trace' else 'fill ' + fill}")

    def toggle_pause(self) -> None:
        self.paused = not self.paused
        self.say(f"player: animation {'paused' if self.paused else 'playing'} at frame {self.frame}")

    def camera_axes(self, camera=None):
        """(right, forward) unit vectors of the centre camera, as the camera array computes them."""
        forward, right, _ = camera_basis(camera or self.renderer.scene.camera)
        return right, forward

    def move_step(self, coarse: bool) -> float:
        return (MOVE_COARSE if coarse else MOVE_FINE) * self.move_unit

    def move_camera(self, right: int, forward: int, coarse: bool = False) -> None:
        """Move the centre camera (position and target together, so it keeps its direction)."""
        cam = self.renderer.scene.camera
        r_axis, f_axis = self.camera_axes(cam)
        delta = self.move_step(coarse) * (right * r_axis + forward * f_axis)
        moved = replace(cam, position=tuple(float(v) for v in np.add(cam.position, delta)),
                        target=tuple(float(v) for v in np.add(cam.target, delta)))
        self.renderer.set_camera(moved)
        self.say("player: camera at (" + ", ".join(f"{v:.3f}" for v in moved.position) + ")")

    def request_screenshot(self) -> None:
        self._shot_pending = True

    def reset(self) -> None:
        r = self.renderer
        if r.scene.camera != self.start_camera:
            r.set_camera(self.start_camera)
        if r.rig != self.start_rig:
            r.set_rig(self.start_rig)
        r.method = self.start_method
        if r.fill != self.start_fill:
            r.set_fill(self.start_fill)
        if getattr(r, "resolve", self.start_resolve) != self.start_resolve:
            r.set_resolve(self.start_resolve)
        self.frame = 0
        self.paused = False
        self.say("player: reset to the start")

    def toggle_help(self) -> None:
        self.overlay_on = not self.overlay_on
        self.say("player keys:\n" + key_table_text() + f"\n(overlay {'on' if self.overlay_on else 'off'})")

    def quit(self) -> None:
        self.glfw.set_window_should_close(self.window, True)

    # ----------------------------------------------------------------- frames
    def panel_path(self) -> str | None:
        """The panel path the renderer takes now ('fused' / 'two-pass'; None for quilts)."""
        pick = getattr(self.renderer, "panel_pass_for", None)
        return pick() if pick is not None else None

    def _note_panel_path(self) -> None:
        path = self.panel_path()
        if path != self._panel_path and self._panel_path is not None:
            self.say(f"player: panel pass {path} (the cheaper for N {self.renderer.rig.views}, "
                     f"{self.renderer.rig.view_size[0]}x{self.renderer.rig.view_size[1]}, {self.renderer.method})")
        self._panel_path = path

    def status_text(self) -> str:
        r = self.renderer
        rig = r.rig
        path = self.panel_path()
        return (f"{r.method}  N {rig.views}  M {rig.refs}  d_h {rig.zero_parallax:.3f}  "
                f"angle {rig.viewing_angle:.1f}" + (f"  {path}" if path else ""))

    @property
    def fps(self) -> float:
        if len(self._swaps) < 2:
            return 0.0
        span = self._swaps[-1] - self._swaps[0]
        return (len(self._swaps) - 1) / span if span > 0 else 0.0

    def _update_title(self) -> None:
        if self.window:
            self.glfw.set_window_title(self.window, f"hrtgl {self.scene.name} | {self.fps:.3g} fps | "
                                                    + self.status_text())

    def overlay_text(self) -> str:
        r = self.renderer
        state = "paused" if self.paused else "playing"
        holes = f"fill {r.fill}" if getattr(r, "resolve", "fill") == "fill" else "trace"
        return (f"hrtgl player  (H hides this)\n{self.status_text()}\n{holes}  frame {self.frame} "
                f"({state})\n\n" + "\n".join(f"{k}\t{what}" for k, what in KEY_TABLE))

    def read_screen(self) -> np.ndarray:
        """The window's framebuffer as drawn so far this frame: (H, W, 3) uint8, rows top-down."""
        return np.ascontiguousarray(gl.read_window(self.fb_size)[::-1])

    def read_panel(self) -> np.ndarray:
        """The panel as displayed (before the overlay), cropped to the framebuffer: rows top-down."""
        size = tuple(min(a, b) for a, b in zip(self.fb_size, self.display.size))
        return np.ascontiguousarray(gl.read_window(size)[::-1])

    def _screenshot_path(self) -> Path:
        for i in range(100000):
            path = self.screenshots / f"{self.scene.name}-shot-{i:04d}.png"
            if not path.exists():
                return path
        raise HrtglError(f"{self.screenshots}: 100000 screenshots already; clear some")

    def tick(self) -> bool:
        """Draw and show one frame; False (nothing drawn) while the framebuffer is 0x0 (iconified)."""
        w, h = self.fb_size
        if w == 0 or h == 0:
            return False
        start = time.perf_counter()
        screen = self.ctx.screen
        if self.fb_size != self.display.size:
            screen.use()
            self.ctx.viewport = (0, 0, w, h)
            self.ctx.clear(0.0, 0.0, 0.0, 1.0)
        self.renderer.render_to(screen, self.frame)
        self._note_panel_path()
        if self.record is not None or self._shot_pending:
            panel = self.read_panel()
            if self.record is not None:
                write_png(self.record / f"panel_{self.shown:04d}.png", panel)
            if self._shot_pending:
                self._shot_pending = False
                path = self._screenshot_path()
                write_png(path, panel)
                self.say(f"player: screenshot {path}")
        if self.overlay_on:
            self.overlay.draw(self.overlay_text(), self.fb_size)
        if self.on_frame is not None:
            self.on_frame(self)
        self.glfw.swap_buffers(self.window)
        collect_garbage(self.ctx)
        now = time.perf_counter()
        self.frame_ms.append((now - start) * 1000.0)
        self._swaps.append(now)
        self.shown += 1
        if not self.paused:
            self.frame += 1
        self._update_title()
        return True

    def run(self) -> int:
        """The loop: events, frames, until Q / Esc / the window closes / ``frames`` are shown."""
        glfw = self.glfw
        self.say(f"player: {self.scene.name} on {self.display.name} ({self.display.width}x{self.display.height}), "
                 f"{self.status_text()}; press H for the keys")
        while not glfw.window_should_close(self.window):
            if self.frames is not None and self.shown >= self.frames:
                break
            glfw.poll_events()
            if not self.tick():
                glfw.wait_events_timeout(0.1)
        self.say(self.summary())
        return 0

    def summary(self) -> str:
        ms = self.frame_ms
        if not ms:
            return "player: no frames shown"
        rest = ms[1:] or ms   # the first frame compiles shaders and allocates
        mean = sum(rest) / len(rest)
        return (f"player: {len(ms)} frames; frame time {mean:.1f} ms = {1000.0 / mean:.3g} fps "
                f"(mean over frames 2..{len(ms)}; the first took {ms[0]:.1f} ms)")

    # ----------------------------------------------------------------- teardown
    def close(self) -> None:
        """Release the renderer and overlay, then the window and GLFW. Idempotent."""
        if self.overlay is not None:
            self.overlay.release()
            self.overlay = None
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        if self.ctx is not None:
            collect_garbage(self.ctx)
            self.ctx.release()
            self.ctx = None
        if self.window:
            self.glfw.destroy_window(self.window)
            self.window = None
        if self._glfw_up:
            self.glfw.terminate()
            self._glfw_up = False

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


__all__ = ["Player", "choose_monitor", "key_table_text", "KEY_TABLE"]
