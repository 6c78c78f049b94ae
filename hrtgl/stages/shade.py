"""Stages 3+4: deferred Blinn-Phong shading of the dense views, fused with interleaving.

``render_panel`` shades only the subpixels the panel shows, straight into the
output framebuffer. ``render_views`` is the evaluation path: the same shading
(glsl/common_dense.glsl) for every pixel of every view.
"""
from __future__ import annotations

import numpy as np

from .. import gl
from .common import (UNIT_DENSE_KEYS, UNIT_DENSE_LINKS, UNIT_REF_DEPTH, UNIT_REF_MATERIAL,
                     UNIT_REF_NORMAL, VIEW_BUFFER, defines, read_layers, set_camera, set_lights,
                     set_uniform)

EVAL_CHUNK = 64  # views written per layered draw in the evaluation path


class DenseViewPasses:
    """The two fragment passes that read the dense views: one displayed subpixel per
    fragment into the panel, or every pixel of every view into an (N, H, W, 3) array.
    Subclasses bind their inputs in ``_prepare(prog, scene, cams, *inputs)``."""

    def __init__(self, ctx, programs, extra_defines: dict, panel_shader: str, views_shader: str):
        self.ctx = ctx
        self.programs = programs
        self.panel_prog = programs.get(defines(**extra_defines), vertex_shader="fullscreen.vert",
                                       fragment_shader=panel_shader)
        self.views_prog = programs.get(defines(**extra_defines), vertex_shader="fullscreen.vert",
                                       fragment_shader=views_shader)
        self.panel_vao = ctx.vertex_array(self.panel_prog, [])
        self.views_vao = ctx.vertex_array(self.views_prog, [])

    def _prepare(self, prog, scene, cams, *inputs):
        raise NotImplementedError

    def _prepare_common(self, prog, scene, cams, dense):
        dense.bind()
        set_camera(prog, cams)
        set_uniform(prog, "ref_view", np.asarray(cams.rig.ref_views, dtype=np.int32))
        set_uniform(prog, "px_per_unit", float(cams.rig.view_size[0] / cams.zpp_width))
        set_uniform(prog, "background", tuple(float(c) for c in scene.background))

    def render_panel(self, framebuffer, panel_map, scene, cams, *inputs) -> None:
        framebuffer.use()
        self.ctx.viewport = (0, 0, *panel_map.display.size)
        self._prepare(self.panel_prog, scene, cams, *inputs)
        panel_map.bind(self.panel_prog, cams.rig.views)
        self.panel_vao.render(vertices=3)

    def render_views(self, scene, cams, *inputs) -> np.ndarray:
        """(N, H, W, 3) uint8 views, rows top-down."""
        w, h = cams.rig.view_size
        n = cams.rig.views
        out = np.empty((n, h, w, 3), dtype=np.uint8)
        self._prepare(self.views_prog, scene, cams, *inputs)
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


class DeferredShading(DenseViewPasses):
    """HRT: Blinn-Phong shading of the reference G-buffer samples the dense views point to.
    Inputs: ``view_buffer`` (per-view eyes), ``gbuffers``, ``dense``."""

    def __init__(self, ctx, programs, layout, refs: int, scene_defs: dict):
        super().__init__(ctx, programs, dict(N_REFS=refs, **scene_defs, **layout.defines()),
                         "shade_interleave.frag", "shade_views.frag")

    def _prepare(self, prog, scene, cams, view_buffer, gbuffers, dense):
        gbuffers.bind()
        view_buffer.bind_to_storage_buffer(VIEW_BUFFER)
        for name, unit in (("ref_depth", UNIT_REF_DEPTH), ("ref_normal", UNIT_REF_NORMAL),
                           ("ref_material", UNIT_REF_MATERIAL), ("dense_keys", UNIT_DENSE_KEYS),
                           ("dense_links", UNIT_DENSE_LINKS)):
            set_uniform(prog, name, unit)
        set_lights(prog, scene)
        self._prepare_common(prog, scene, cams, dense)
