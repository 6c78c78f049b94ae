"""ECVIR: every view rasterized and forward-shaded directly (the ground truth)."""
from __future__ import annotations

import numpy as np

from .. import gl
from .common import VIEW_BUFFER, defines, read_layers, set_lights


class ForwardViews:
    """N colour views (RGBA8 array) rendered by one layered draw per object."""

    def __init__(self, ctx, programs, size: tuple[int, int], views: int, scene_defs: dict):
        self.ctx = ctx
        self.programs = programs
        self.size = size
        self.views = views
        self.prog = programs.get(defines(**scene_defs), vertex_shader="geometry.vert",
                                 fragment_shader="forward.frag")
        self.scene_defs = scene_defs
        self.prog_textured = None   # HAS_DIFFUSE_TEXTURE variant, made for scenes with textured parts
        self.colors = ctx.texture_array((size[0], size[1], views), 4, dtype="f1")
        self.colors.filter = (0x2600, 0x2600)  # GL_NEAREST
        self.target = gl.LayeredTarget(ctx, size, views, [self.colors])

    def render(self, geometry, scene, view_buffer, frame: int) -> None:
        self.target.use(color=(*scene.background, 1.0), depth=0.0)
        self.ctx.enable(self.ctx.DEPTH_TEST)
        self.ctx.depth_func = ">"
        view_buffer.bind_to_storage_buffer(VIEW_BUFFER)
        set_lights(self.prog, scene)
        if geometry.textured and self.prog_textured is None:
            self.prog_textured = self.programs.get(defines(HAS_DIFFUSE_TEXTURE=1, **self.scene_defs),
                                                   vertex_shader="geometry.vert", fragment_shader="forward.frag")
        if self.prog_textured is not None:
            set_lights(self.prog_textured, scene)
        geometry.draw(self.prog, frame, layer_base=0, instances=self.views, textured_prog=self.prog_textured)
        self.ctx.disable(self.ctx.DEPTH_TEST)

    def read(self) -> np.ndarray:
        """(N, H, W, 3) uint8, rows top-down."""
        return np.ascontiguousarray(read_layers(self.colors, np.uint8, 4)[..., :3])

    def release(self):
        if self.target is not None:
            self.target.release()
            self.colors.release()
            self.programs.put(self.prog)
            if self.prog_textured is not None:
                self.programs.put(self.prog_textured)
            self.target = None
