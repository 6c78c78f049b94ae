"""Stages 3+4: deferred Blinn-Phong shading of the dense views, and interleaving.

Two panel paths give the same panel, bit for bit:
- ``fused`` (``render_panel``): one fragment pass that shades only the subpixels
  the panel shows, straight into the output framebuffer; its cost follows the
  panel (3 shaded samples per panel pixel);
- ``two-pass`` (``shade_colors`` then the colour interleave of stages/interleave.py):
  every dense pixel shaded once into an RGBA8 array, then interleaved; its cost
  follows N x W x H. For a panel frame HRT shades only the pixels the panel shows
  (stages/shown.py, glsl/shade_list.comp, a compute pass over their list; 56 % of them
  at the seed's rig), so there it costs less than the model below says.
:func:`choose_panel_pass` picks per rig from measured per-sample costs
(panel_cost.json, written by tools/panel_pass_cost.py). ``render_views`` is the
evaluation path: the same shading for every pixel of every view, read back.
"""
from __future__ import annotations

import functools
import json
import math
from importlib import resources

import numpy as np

from .. import gl
from ..errors import HrtglError
from .common import (COLOR_IMAGE, SHADE_LIST_STEPS, SURFACE_BLOCK, UNIT_DENSE_KEYS, UNIT_DENSE_LINKS,
                     UNIT_REF_ATTRIBUTES, VIEW_BUFFER, barrier, defines, read_layers, run_over_list, set_camera,
                     set_lights, set_uniform)

EVAL_CHUNK = 64  # views written per layered draw in the evaluation path
SHADE_LIST_WG = 64
PANEL_PASSES = ("fused", "two-pass")   # and "auto": choose_panel_pass
PANEL_PASS_CHOICES = (*PANEL_PASSES, "auto")
PANEL_COST_FILE = "panel_cost.json"


@functools.lru_cache(maxsize=1)
def panel_cost() -> dict:
    """Measured ns per sample of each panel path (tools/panel_pass_cost.py writes the file)."""
    with resources.files(__package__).joinpath(PANEL_COST_FILE).open() as f:
        return json.load(f)


def check_panel_pass(name: str) -> None:
    if name not in PANEL_PASS_CHOICES:
        raise HrtglError(f"panel pass '{name}': must be one of {', '.join(PANEL_PASS_CHOICES)}")


def choose_panel_pass(requested: str, method: str, views: int, view_size, panel_size,
                      cost: dict | None = None, shaded_share: float = 1.0) -> str:
    """'fused' or 'two-pass' for ``requested`` ('auto' compares the two paths' modelled
    cost: fused = c_fused x panel subpixels; two-pass = c_shade x the samples it shades +
    c_interleave x panel subpixels, with the method's constants from panel_cost.json).
    ``shaded_share``: the share of the N x W x H samples the two-pass path shades (an HRT
    panel frame shades only the ones the panel shows: stages/shown.py shown_share)."""
    check_panel_pass(requested)
    if requested != "auto":
        return requested
    c = (cost or panel_cost())["methods"][method]
    subpixels = 3 * panel_size[0] * panel_size[1]
    samples = views * view_size[0] * view_size[1] * shaded_share
    fused = c["fused_ns_per_subpixel"] * subpixels
    two_pass = c["shade_ns_per_sample"] * samples + c["interleave_ns_per_subpixel"] * subpixels
    return "two-pass" if two_pass < fused else "fused"


def stage_sizes(cams) -> dict:
    """The defines of the reference and view sizes (glsl/common_dense.glsl): a pass that
    reads the dense views is built for them."""
    (rw, rh), (w, h) = cams.ref_size, cams.rig.view_size
    return {"REF_W": int(rw), "REF_H": int(rh), "VIEW_W": int(w), "VIEW_H": int(h)}


class DenseViewPasses:
    """The two fragment passes that read the dense views: one displayed subpixel per
    fragment into the panel, or every pixel of every view into an (N, H, W, 3) array.
    Subclasses bind their inputs in ``_prepare(prog, scene, cams, *inputs)``."""

    def __init__(self, ctx, programs, extra_defines: dict, panel_shader: str, views_shader: str,
                 list_shader: str | None = None):
        """``extra_defines`` must hold the sizes REF_W, REF_H (the references', guard band
        included) and VIEW_W, VIEW_H (stage_sizes)."""
        self.ctx = ctx
        self.programs = programs
        # a compute pass that shades listed pixels alone (the two-pass path of a panel frame):
        # every shown one, or those of the surface blocks (and the step sizing that dispatch)
        self.list_prog = self.blocks_prog = self.blocks_size_prog = self.compact_prog = None
        if list_shader:
            self.list_prog = programs.compute(list_shader, defines(WG_X=SHADE_LIST_WG, **extra_defines))
            self.compact_prog = programs.compute(list_shader, defines(
                WG_X=SHADE_LIST_WG, SHADE_LIST_STEP=SHADE_LIST_STEPS["compact"], **extra_defines))
            self.blocks_prog = programs.compute(list_shader, defines(
                WG_X=SURFACE_BLOCK, SHADE_LIST_STEP=SHADE_LIST_STEPS["blocks"], **extra_defines))
            self.blocks_size_prog = programs.compute(list_shader, defines(
                WG_X=1, SHADE_LIST_STEP=SHADE_LIST_STEPS["size"], **extra_defines))
        self.panel_prog = programs.get(defines(**extra_defines), vertex_shader="fullscreen.vert",
                                       fragment_shader=panel_shader)
        self.views_prog = programs.get(defines(**extra_defines), vertex_shader="fullscreen.vert",
                                       fragment_shader=views_shader)
        self.panel_vao = ctx.vertex_array(self.panel_prog, [])
        self.views_vao = ctx.vertex_array(self.views_prog, [])
        self.colors = self._colors_target = None   # the two-pass path's shaded views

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

    def shade_colors(self, scene, cams, *inputs, shown=None, surface_blocks: bool = False):
        """Every pixel of every view shaded once into an RGBA8 texture array of N layers
        (the two-pass path's first pass; kept, and reallocated when N or W x H change).
        ``shown`` (a stages.shown.ShownSamples, where the passes have a list shader): only
        the pixels the panel shows, the others left as they were (the interleave never
        reads them). ``surface_blocks``: this frame's edges.comp flagged the shown list's
        surface blocks; only those are shaded, into an array cleared to the background."""
        w, h = cams.rig.view_size
        n = cams.rig.views
        if self.colors is None or self.colors.size != (w, h, n):
            self._release_colors()
            self.colors = self.ctx.texture_array((w, h, n), 4, dtype="f1")
            self.colors.filter = (0x2600, 0x2600)  # GL_NEAREST
            self._colors_target = gl.LayeredTarget(self.ctx, (w, h), n, [self.colors], depth=False)
        if shown is not None and self.list_prog is not None:
            shown.bind_list()
            self.colors.bind_to_image(COLOR_IMAGE, read=False, write=True)
            if surface_blocks:
                # every pixel outside the blocks shows the background (edges.comp)
                gl.clear_texture_rgba(self.colors.glo, (*(float(c) for c in scene.background), 1.0))
                run_over_list(self.compact_prog, shown.block_count, SHADE_LIST_WG)
                barrier(self.ctx, "storage")
                self.blocks_size_prog.run(1, 1, 1)
                barrier(self.ctx, "command", "storage")
                self._prepare(self.blocks_prog, scene, cams, *inputs)
                self.blocks_prog.run_indirect(shown.blocks)
            else:
                self._prepare(self.list_prog, scene, cams, *inputs)
                run_over_list(self.list_prog, shown.count, SHADE_LIST_WG)
            barrier(self.ctx, "image", "texture")
            gl.unbind_image(COLOR_IMAGE)
            return self.colors
        self._colors_target.use(clear=False)   # every pixel of every layer is written
        self._prepare(self.views_prog, scene, cams, *inputs)
        set_uniform(self.views_prog, "layer_base", 0)
        self.views_vao.render(vertices=3, instances=n)
        return self.colors

    def _release_colors(self):
        if self._colors_target is not None:
            self._colors_target.release()
            self.colors.release()
        self.colors = self._colors_target = None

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
        self._release_colors()
        self.panel_vao.release()
        self.views_vao.release()
        self.programs.put(self.panel_prog)
        self.programs.put(self.views_prog)
        for prog in (self.list_prog, self.compact_prog, self.blocks_prog, self.blocks_size_prog):
            if prog is not None:
                self.programs.put(prog)
        self.panel_vao = self.views_vao = None


class DeferredShading(DenseViewPasses):
    """HRT: Blinn-Phong shading of the reference G-buffer samples the dense views point to.
    Inputs: ``view_buffer`` (per-view eyes), ``gbuffers``, ``dense``, ``geometry`` (the
    scene's SceneGeometry: its material table)."""

    def __init__(self, ctx, programs, layout, refs: int, scene_defs: dict, sizes: dict, hole_links: bool = True):
        """``sizes``: stage_sizes(cams). ``hole_links``: the dense views may hold holes filled
        along the row (--resolve fill); without them (trace) the shading never reads a partner's key."""
        super().__init__(ctx, programs, dict(N_REFS=refs, HOLE_LINKS=int(hole_links), **scene_defs, **sizes, **layout.defines()),
                         "shade_interleave.frag", "shade_views.frag", "shade_list.comp")

    def _prepare(self, prog, scene, cams, view_buffer, gbuffers, dense, geometry):
        gbuffers.bind()
        view_buffer.bind_to_storage_buffer(VIEW_BUFFER)
        geometry.bind_materials()
        for name, unit in (("ref_attributes", UNIT_REF_ATTRIBUTES), ("dense_keys", UNIT_DENSE_KEYS),
                           ("dense_links", UNIT_DENSE_LINKS)):
            set_uniform(prog, name, unit)
        set_lights(prog, scene)
        self._prepare_common(prog, scene, cams, dense)
