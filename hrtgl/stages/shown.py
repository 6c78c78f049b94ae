"""Which dense samples the panel shows (glsl/shown.comp): stage 4's subpixel -> view map
read backwards, once per rig, into an r8ui array of the dense views' size (1 = shown).

With it a panel frame traces only the pixels the panel shows (glsl/common_trace_list.glsl):
the other pixels are never read by the panel passes, so the panel is the same, bit for bit
(tests/test_resolve.py). The evaluation path (Renderer.views) traces every pixel. On the
seed's rig (100 views of 1024x768 on the 8K panel) the panel shows 56 % of the dense
samples; where each view pixel covers several panels subpixels of its view (100 views of
512x384 there) it shows all of them, and nothing is saved.
"""
from __future__ import annotations

import math

import numpy as np

from .common import SHOWN_IMAGE, barrier, defines

SHOWN_WG = 64


class ShownSamples:
    """The shown-sample mask of one rig's views on one panel."""

    def __init__(self, ctx, programs, panel_map, views: int, view_size):
        self.ctx = ctx
        self.programs = programs
        self.views = int(views)
        self.view_size = (int(view_size[0]), int(view_size[1]))
        w, h = self.view_size
        self.texture = ctx.texture_array((w, h, self.views), 1, dtype="u1")
        self.texture.filter = (ctx.NEAREST, ctx.NEAREST)   # an integer texture: texelFetch only
        self.prog = programs.compute("shown.comp", defines(WG_X=SHOWN_WG, SHOWN_IMAGE=SHOWN_IMAGE))
        panel_map.bind(self.prog, self.views)
        self.prog["view_size"].value = self.view_size
        self.texture.bind_to_image(SHOWN_IMAGE, read=False, write=True)
        pw, ph = panel_map.display.size
        self.prog.run(math.ceil(pw / SHOWN_WG), ph, 1)
        barrier(ctx, "image", "texture")

    def use(self, unit: int) -> None:
        self.texture.use(unit)

    def read(self) -> np.ndarray:
        """(N, H, W) bool, rows bottom-up (tests)."""
        w, h = self.view_size
        return np.frombuffer(self.texture.read(), np.uint8).reshape(self.views, h, w) != 0

    def release(self) -> None:
        if self.texture is not None:
            self.texture.release()
            self.programs.put(self.prog)
            self.texture = None
