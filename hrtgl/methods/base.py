"""The method contract: :class:`Method`, and the registry that :func:`register` fills."""
from __future__ import annotations

import numpy as np

REGISTRY: dict[str, type] = {}


def register(cls):
    REGISTRY[cls.name] = cls
    return cls


class Method:
    """One way of producing a frame. ``r`` is the owning Renderer."""
    name = ""
    # traits that the renderer, the bench and the sweeps read
    uses_refs = False           # its frame depends on the reference views (their count and placement)
    warps = False               # it synthesizes the views from the references (compared against ECVIR)
    reads_dense_views = False   # its panel comes from stage 2's dense views (fused or two-pass)

    def __init__(self, renderer):
        self.r = renderer

    def check(self) -> None:
        """Raise HrtglError for a rig this method cannot render (memory limits), before any frame."""

    def prepare(self, frame: int) -> None:
        """Everything before the final pass (records stage times in r.timer)."""
        raise NotImplementedError

    def render_panel(self, framebuffer) -> None:
        """The final pass: the interleaved panel into ``framebuffer``."""
        raise NotImplementedError

    def views(self) -> np.ndarray:
        """(N, H, W, 3) uint8 views of the prepared frame, rows top-down."""
        raise NotImplementedError

    def interleave(self, framebuffer, colors) -> None:
        """Stage 4 from colour views: ``colors`` (an RGBA8 array, one layer per view) into
        the panel (timed as 'interleave')."""
        from ..stages.interleave import ColorInterleave
        r = self.r
        inter = r.stage("interleave", (), lambda: ColorInterleave(r.ctx, r.programs))
        with r.timer.stage("interleave"):
            inter.render(framebuffer, r.panel_map, colors, r.rig.views, r.rig.view_size)

    def render_dense_panel(self, framebuffer, passes, fused_stage: str, shade_stage: str, *inputs) -> None:
        """The panel of a method that reads dense views through ``passes`` (a
        stages.shade.DenseViewPasses): fused (one pass, timed as ``fused_stage``) or
        two-pass (``shade_stage`` into a colour array, then 'interleave'), as the
        renderer's panel pass says for this rig."""
        r = self.r
        if r.panel_pass_for(self.name) == "two-pass":
            with r.timer.stage(shade_stage):
                colors = passes.shade_colors(r.scene, r.cams, *inputs)
            self.interleave(framebuffer, colors)
        else:
            with r.timer.stage(fused_stage):
                passes.render_panel(framebuffer, r.panel_map, r.scene, r.cams, *inputs)
