"""The player's GLFW window: which monitor (:func:`choose_monitor`), windowed fullscreen on it
(or a window of the panel's size), an OpenGL 4.3 core context, vsync, and GLFW's events
turned into calls: keys by name (as in :data:`~hrtgl.player.controls.BINDINGS`), the
framebuffer's size, iconify."""
from __future__ import annotations

from ..context import create_context
from ..errors import HrtglError
from .controls import BINDINGS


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


class Window:
    """A window on the monitor ``monitor`` (index or name; default: see :func:`choose_monitor`)
    for a panel of ``panel_size``: windowed fullscreen in the monitor's current mode, or with
    ``windowed`` a window of the panel's size. ``ctx``: its moderngl context; ``fb_size``: its
    framebuffer's size, kept current (0x0 while iconified). ``on_key(name, repeat, shift)`` is
    called for the keys in BINDINGS; ``say``: where messages go. ``close()`` releases the
    context, the window and GLFW; idempotent."""

    def __init__(self, panel_size, title: str, *, on_key, say, monitor=None, windowed: bool = False):
        self.glfw = _glfw()
        self.panel_size = tuple(panel_size)
        self.say = say
        self.handle = None
        self.ctx = None
        self._warned_size = None
        self._glfw_up = False
        try:
            self._open(title, monitor, windowed, on_key)
        except BaseException:
            self.close()
            raise

    def _open(self, title, monitor_spec, windowed: bool, on_key) -> None:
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
            index, message = choose_monitor(listing, monitor_spec, self.panel_size)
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
        if windowed:
            w, h = self.panel_size
            self.handle = glfw.create_window(w, h, title, None, None)
            if monitor is not None and self.handle:
                x, y = glfw.get_monitor_pos(monitor)
                glfw.set_window_pos(self.handle, x, y)
        else:
            # windowed fullscreen: the monitor's current mode and refresh rate, no mode switch
            glfw.window_hint(glfw.RED_BITS, mode.bits.red)
            glfw.window_hint(glfw.GREEN_BITS, mode.bits.green)
            glfw.window_hint(glfw.BLUE_BITS, mode.bits.blue)
            glfw.window_hint(glfw.REFRESH_RATE, mode.refresh_rate or glfw.DONT_CARE)
            self.handle = glfw.create_window(mode.size.width, mode.size.height, title, monitor, None)
        if not self.handle:
            raise HrtglError("cannot open an OpenGL 4.3 core window through GLFW "
                             "(the driver offers no 4.3 core context for this display?)")
        glfw.make_context_current(self.handle)
        glfw.swap_interval(1)   # vsync
        self.ctx = create_context(window=True)
        self.fb_size = tuple(glfw.get_framebuffer_size(self.handle))
        self._check_size()
        names = {getattr(glfw, f"KEY_{name}"): name for name in BINDINGS}

        def key(win, code, scancode, action, mods):
            if code in names and action in (glfw.PRESS, glfw.REPEAT):
                on_key(names[code], action == glfw.REPEAT, bool(mods & glfw.MOD_SHIFT))

        glfw.set_key_callback(self.handle, key)
        glfw.set_framebuffer_size_callback(self.handle, lambda win, w, h: self.on_framebuffer_size(w, h))
        glfw.set_window_iconify_callback(self.handle, lambda win, iconified: self.on_iconify(iconified))

    def _check_size(self) -> None:
        size = self.fb_size
        if size == self.panel_size or size == self._warned_size or 0 in size:
            return
        self._warned_size = size
        pw, ph = self.panel_size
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

    def wait(self, seconds: float) -> None:
        self.glfw.wait_events_timeout(seconds)

    def should_close(self) -> bool:
        return bool(self.glfw.window_should_close(self.handle))

    def swap(self) -> None:
        self.glfw.swap_buffers(self.handle)

    def set_title(self, title: str) -> None:
        self.glfw.set_window_title(self.handle, title)

    def close(self) -> None:
        if self.ctx is not None:
            collect_garbage(self.ctx)
            self.ctx.release()
            self.ctx = None
        if self.handle:
            self.glfw.destroy_window(self.handle)
            self.handle = None
        if self._glfw_up:
            self.glfw.terminate()
            self._glfw_up = False
