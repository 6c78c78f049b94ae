"""The player's frame loop: events, a frame from the source, the recording and screenshots,
the overlay, the swap; the frame times it prints at the end."""
from __future__ import annotations

import time
from collections import deque
from pathlib import Path

import numpy as np

from .. import gl
from ..errors import HrtglError
from ..output import write_png
from .controls import Controls
from .overlay import Overlay, overlay_text
from .window import Window, collect_garbage


class Player:
    """A window on the SMV display showing the frames of ``source`` (a
    :class:`~hrtgl.player.source.SceneSource` or :class:`~hrtgl.player.source.QuiltSource`),
    which it opens on the window's context and closes at the end.

    ``monitor``: index or name (default: see :func:`~hrtgl.player.window.choose_monitor`);
    ``windowed``: a window of the panel's size instead of fullscreen; ``frames``: stop after
    that many displayed frames; ``record``: a folder for every displayed panel
    (``panel_0000.png`` ...; checked by the caller); ``screenshots``: the folder C writes to;
    ``say``: where messages go. ``on_frame``: called with the player after drawing, before
    the swap (tests).
    """

    def __init__(self, source, *, monitor=None, windowed: bool = False, frames: int | None = None, record=None,
                 screenshots=".", say=None):
        self.source = source
        self.display = source.display
        self.frames = frames
        self.record = Path(record) if record is not None else None
        self.screenshots = Path(screenshots)
        self.say = say or (lambda text: print(text, flush=True))
        self.shown = 0            # frames displayed
        self.on_frame = None
        self.frame_ms: list[float] = []
        self._swaps: deque = deque(maxlen=32)
        self.window = self.ctx = self.controls = self.overlay = None
        try:
            self.window = Window(self.display.size, f"hrtgl {source.name}", on_key=self.on_key, say=self.say,
                                 monitor=monitor, windowed=windowed)
            self.ctx = self.window.ctx
            source.open(self.ctx, self.say)
            self.controls = Controls(source.live, self.say, source.fixed)
            self.overlay = Overlay(self.ctx, source.programs)
        except BaseException:
            self.close()
            raise
        self._update_title()

    def on_key(self, name: str, repeat: bool = False, shift: bool = False) -> None:
        """The window's key callback (see :meth:`Controls.on_key`), then the title."""
        self.controls.on_key(name, repeat, shift)
        self._update_title()

    @property
    def fps(self) -> float:
        if len(self._swaps) < 2:
            return 0.0
        span = self._swaps[-1] - self._swaps[0]
        return (len(self._swaps) - 1) / span if span > 0 else 0.0

    def _update_title(self) -> None:
        self.window.set_title(f"hrtgl {self.source.name} | {self.fps:.3g} fps | {self.source.status()}")

    def read_screen(self) -> np.ndarray:
        """The window's framebuffer as drawn so far this frame: (H, W, 3) uint8, rows top-down."""
        return np.ascontiguousarray(gl.read_window(self.window.fb_size)[::-1])

    def read_panel(self) -> np.ndarray:
        """The panel as displayed (before the overlay), cropped to the framebuffer: rows top-down."""
        size = tuple(min(a, b) for a, b in zip(self.window.fb_size, self.display.size))
        return np.ascontiguousarray(gl.read_window(size)[::-1])

    def _screenshot_path(self) -> Path:
        for i in range(100000):
            path = self.screenshots / f"{self.source.name}-shot-{i:04d}.png"
            if not path.exists():
                return path
        raise HrtglError(f"{self.screenshots}: 100000 screenshots already; clear some")

    def tick(self) -> bool:
        """Draw and show one frame; False (nothing drawn) while the framebuffer is 0x0 (iconified)."""
        c = self.controls
        w, h = self.window.fb_size
        if w == 0 or h == 0:
            return False
        start = time.perf_counter()
        screen = self.ctx.screen
        if (w, h) != self.display.size:
            screen.use()
            self.ctx.viewport = (0, 0, w, h)
            self.ctx.clear(0.0, 0.0, 0.0, 1.0)
        self.source.render_to(screen, c.frame)
        if self.record is not None or c.shot_pending:
            panel = self.read_panel()
            if self.record is not None:
                write_png(self.record / f"panel_{self.shown:04d}.png", panel)
            if c.shot_pending:
                c.shot_pending = False
                path = self._screenshot_path()
                write_png(path, panel)
                self.say(f"player: screenshot {path}")
        if c.overlay_on:
            text = overlay_text(self.source.status(), self.source.detail(), c.frame, c.paused)
            self.overlay.draw(text, (w, h))
        if self.on_frame is not None:
            self.on_frame(self)
        self.window.swap()
        collect_garbage(self.ctx)
        now = time.perf_counter()
        self.frame_ms.append((now - start) * 1000.0)
        self._swaps.append(now)
        self.shown += 1
        c.advance()
        self._update_title()
        return True

    def run(self) -> int:
        """The loop: events, frames, until Q / Esc / the window closes / ``frames`` are shown."""
        d = self.display
        self.say(f"player: {self.source.name} on {d.name} ({d.width}x{d.height}), {self.source.status()}; "
                 f"press H for the keys")
        while not (self.window.should_close() or self.controls.quit_requested):
            if self.frames is not None and self.shown >= self.frames:
                break
            self.window.poll()
            if not self.tick():
                self.window.wait(0.1)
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

    def close(self) -> None:
        """Release the overlay and the source, then the window (its context) and GLFW. Idempotent."""
        if self.overlay is not None:
            self.overlay.release()
            self.overlay = None
        if self.source is not None:
            self.source.close()
            self.source = None
        if self.window is not None:
            self.window.close()
            self.window = self.ctx = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
