"""Stage 4: the subpixel -> view map (Eq. 11) on the GPU, and interleaving of colour views.

The map (hrtgl/viewmap.py) is passed as the display's phase coefficients; the fused
HRT pass (shade.py) and the colour interleave pass here both read them
through glsl/common_interleave.glsl. PanelTarget is the offscreen panel that
the Renderer and the quilt interleaver draw into and read back.
"""
from __future__ import annotations

import numpy as np

from ..gl import release_framebuffer
from .common import UNIT_VIEW_COLORS, defines, set_uniform


class PanelMap:
    """The display's subpixel -> view map (Eq. 11) as the uniforms of
    glsl/common_interleave.glsl, which computes each subpixel's phase from them as
    Display.phase_tables does (in double precision; no table texture)."""

    def __init__(self, display):
        self.display = display

    def bind(self, prog, n_views: int) -> None:
        d = self.display
        for name, value in (("phase_a", d.phase_a), ("phase_b", d.phase_b), ("phase_c", d.phase_c)):
            set_uniform(prog, name, float(value))
        set_uniform(prog, "subpixel_order", tuple(int(i) for i in d.subpixel_order))
        set_uniform(prog, "panel_size", d.size)
        set_uniform(prog, "panel_views", int(n_views))
        set_uniform(prog, "invert_views", bool(d.invert))

    def release(self):
        pass   # (it holds no GL object; owners release it with their others)


class PanelTarget:
    """An offscreen framebuffer of the panel's size (an RGBA8 renderbuffer) and its readback."""

    def __init__(self, ctx, size: tuple[int, int]):
        self.ctx = ctx
        self.size = (int(size[0]), int(size[1]))
        self.renderbuffer = ctx.renderbuffer(self.size, components=4)
        self.framebuffer = ctx.framebuffer(color_attachments=[self.renderbuffer])

    def read(self) -> np.ndarray:
        """What was drawn: (height, width, 3) uint8, rows top-down."""
        w, h = self.size
        data = np.frombuffer(self.framebuffer.read(components=3, alignment=1), dtype=np.uint8)
        return np.ascontiguousarray(data.reshape(h, w, 3)[::-1])

    def release(self) -> None:
        if self.framebuffer is not None:
            release_framebuffer(self.ctx, self.framebuffer, self.renderbuffer)
            self.framebuffer = self.renderbuffer = None


class ColorInterleave:
    """Panel from a colour texture array (one layer per view)."""

    def __init__(self, ctx, programs):
        self.ctx = ctx
        self.programs = programs
        self.prog = programs.get(defines(), vertex_shader="fullscreen.vert", fragment_shader="interleave.frag")
        self.vao = ctx.vertex_array(self.prog, [])

    def render(self, framebuffer, panel_map: PanelMap, colors, n_views: int, view_size) -> None:
        framebuffer.use()
        self.ctx.viewport = (0, 0, *panel_map.display.size)
        panel_map.bind(self.prog, n_views)
        colors.use(UNIT_VIEW_COLORS)
        set_uniform(self.prog, "view_colors", UNIT_VIEW_COLORS)
        set_uniform(self.prog, "view_size", tuple(view_size))
        self.vao.render(vertices=3)

    def release(self):
        if self.vao is not None:
            self.vao.release()
            self.programs.put(self.prog)
            self.vao = None
