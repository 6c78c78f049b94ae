"""A write-only floor for the dense stage (benchmarks only): one compute pass that writes
each pixel of an N-layer r32ui array of the target view size exactly once
(glsl/floor.comp). ``hrtgl bench`` reports the dense stage's time over this one's."""
from __future__ import annotations

import math

from .common import KEY_IMAGE, barrier, defines

FLOOR_WG = 64


class FloorPass:
    def __init__(self, ctx, programs, size: tuple[int, int], views: int):
        self.ctx = ctx
        self.programs = programs
        self.size = size
        self.views = views
        w, h = size
        self.prog = programs.compute("floor.comp", defines(WG_X=FLOOR_WG, VIEW_W=w, FLOOR_IMAGE=KEY_IMAGE))
        self.target = ctx.texture_array((w, h, views), 1, dtype="u4")

    def run(self, timer) -> None:
        """One timed pass (stage name 'floor')."""
        w, h = self.size
        with timer.stage("floor"):
            self.target.bind_to_image(KEY_IMAGE, read=False, write=True)
            self.prog.run(math.ceil(w / FLOOR_WG), h, self.views)
            barrier(self.ctx, "image")

    def read(self):
        """(N, H, W) uint32, rows bottom-up (tests)."""
        import numpy as np
        w, h = self.size
        return np.frombuffer(self.target.read(), np.uint32).reshape(self.views, h, w)

    def release(self):
        if self.target is not None:
            self.target.release()
            self.programs.put(self.prog)
            self.target = None
