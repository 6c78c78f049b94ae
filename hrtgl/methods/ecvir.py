"""ECVIR: each camera's view rendered independently (the ground truth)."""
from __future__ import annotations

from ..stages.forward import ForwardViews
from .base import Method, register


@register
class ECVIR(Method):
    name = "ecvir"

    def forward(self) -> ForwardViews:
        f = self.inputs
        rig = f.rig
        return f.stages.get("forward", (rig.views, rig.view_size),
                            lambda: ForwardViews(f.ctx, f.programs, rig.view_size, rig.views, f.scene_defs))

    def prepare(self, frame, panel_only=False):
        f = self.inputs
        fwd = self.forward()
        with f.timer.stage("views"):
            fwd.render(f.geometry, f.scene, f.view_buffer, frame)

    def render_panel(self, framebuffer):
        self.interleave(framebuffer, self.forward().colors)

    def views(self):
        with self.inputs.timer.stage("readback"):
            return self.forward().read()
