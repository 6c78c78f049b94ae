"""ECVIR: each camera's view rendered independently (the ground truth)."""
from __future__ import annotations

from ..stages.forward import ForwardViews
from .base import Method, register


@register
class ECVIR(Method):
    name = "ecvir"

    def forward(self) -> ForwardViews:
        r = self.r
        rig = r.rig
        return r.stage("forward", (rig.views, rig.view_size),
                       lambda: ForwardViews(r.ctx, r.programs, rig.view_size, rig.views, r.scene_defs))

    def prepare(self, frame):
        r = self.r
        fwd = self.forward()
        with r.timer.stage("views"):
            fwd.render(r.geometry, r.scene, r.view_buffer, frame)

    def render_panel(self, framebuffer):
        self.interleave(framebuffer, self.forward().colors)

    def views(self):
        with self.r.timer.stage("readback"):
            return self.forward().read()
