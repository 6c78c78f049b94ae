"""DIBR's final stage: the shaded reference colours warped through the dense views,
fused with interleaving (the colour+depth baseline; see methods/dibr.py).

The mirror of shade.py: ``render_panel`` reads one dense sample per displayed
subpixel, ``render_views`` every pixel of every view (evaluation path). Both go
through glsl/common_dibr.glsl, which reads the dense views with HRT's own
``dense_lookup`` and mixes colours where HRT mixes G-buffer attributes.
"""
from __future__ import annotations

import numpy as np

from .. import gl
from .common import (UNIT_DENSE_KEYS, UNIT_DENSE_LINKS, UNIT_REF_COLOR, UNIT_REF_DEPTH, defines, read_layers,
                     set_camera, set_uniform)

EVAL_CHUNK = 64  # views written per layered draw in the evaluation path


class DibrShading:
    def __init__(self, ctx, programs, layout, refs: int):
        self.ctx = ctx
        self.programs = programs
        extra = dict(N_REFS=refs, **layout.defines())
        self.panel_prog = programs.get(defines(**extra), vertex_shader="fullscreen.vert",
                                       fragment_shader="dibr_interleave.frag")
        self.views_prog = programs.get(defines(**extra), vertex_shader="fullscreen.vert",
                                       fragment_shader="dibr_views.frag")
        self.panel_vao = ctx.vertex_array(self.panel_prog, [])
        self.views_vao = ctx.vertex_array(self.views_prog, [])

    def _prepare(self, prog, scene, cams, references, dense):
        """``references``: the ForwardViews holding the M shaded reference views."""
        gl.bind_texture_array(UNIT_REF_DEPTH, references.target.depth_glo)
        references.colors.use(UNIT_REF_COLOR)
        dense.bind()
        for name, unit in (("ref_depth", UNIT_REF_DEPTH), ("ref_color", UNIT_REF_COLOR),
                           ("dense_keys", UNIT_DENSE_KEYS), ("dense_links", UNIT_DENSE_LINKS)):
            set_uniform(prog, name, unit)
        set_camera(prog, cams)
        set_uniform(prog, "ref_view", np.asarray(cams.rig.ref_views, dtype=np.int32))
        set_uniform(prog, "px_per_unit", float(cams.rig.view_size[0] / cams.zpp_width))
        set_uniform(prog, "background", tuple(float(c) for c in scene.background))

    def render_panel(self, framebuffer, panel_map, scene, cams, references, dense) -> None:
        framebuffer.use()
        self.ctx.viewport = (0, 0, *panel_map.display.size)
        self._prepare(self.panel_prog, scene, cams, references, dense)
        panel_map.bind(self.panel_prog, cams.rig.views)
        self.panel_vao.render(vertices=3)

    def render_views(self, scene, cams, references, dense) -> np.ndarray:
        """(N, H, W, 3) uint8 warped views, rows top-down."""
        w, h = cams.rig.view_size
        n = cams.rig.views
        out = np.empty((n, h, w, 3), dtype=np.uint8)
        self._prepare(self.views_prog, scene, cams, references, dense)
        chunk = min(EVAL_CHUNK, n)
        colors = self.ctx.texture_array((w, h, chunk), 4, dtype="f1")
        target = gl.LayeredTarget(self.ctx, (w, h), chunk, [colors])
        try:
            for base in range(0, n, chunk):
                count = min(chunk, n - base)
                target.use()
                set_uniform(self.views_prog, "layer_base", base)
                self.views_vao.render(vertices=3, instances=count)
                out[base:base + count] = read_layers(colors, np.uint8, 4)[:count, ..., :3]
        finally:
            target.release()
            colors.release()
        return out

    def release(self):
        if self.panel_vao is None:
            return
        self.panel_vao.release()
        self.views_vao.release()
        self.programs.put(self.panel_prog)
        self.programs.put(self.views_prog)
        self.panel_vao = self.views_vao = None
