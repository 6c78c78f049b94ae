"""HRT, the hybrid rendering technique (Xing et al. 2020): reference G-buffers (stage 1),
dense views by compute reprojection and hole filling (stage 2), deferred shading and
interleaving (stages 3+4: fused in one pass, or shade-then-interleave)."""
from __future__ import annotations

from ..stages.dense import DenseViews
from ..stages.gbuffer import GBuffers
from ..stages.shade import DeferredShading
from . import Method, register


@register
class HRT(Method):
    name = "hrt"
    reads_dense_views = True

    def gbuffers(self) -> GBuffers:
        r = self.r
        rig = r.rig
        size = r.cams.ref_size
        return r.stage("gbuffers", (rig.refs, size),
                       lambda: GBuffers(r.ctx, r.programs, size, rig.refs))

    def dense(self) -> DenseViews:
        r = self.r
        rig = r.rig
        return r.stage("dense", (rig.views, rig.refs, rig.view_size, r.layout, r.fill, r.warp_refs, r.free_space),
                       lambda: DenseViews(r.ctx, r.programs, r.cams, r.layout, r.fill, r.warp_refs,
                                          free_space=r.free_space))

    def shading(self) -> DeferredShading:
        r = self.r
        rig = r.rig
        return r.stage("shading", (rig.refs, r.layout),
                       lambda: DeferredShading(r.ctx, r.programs, r.layout, rig.refs, r.scene_defs))

    def prepare(self, frame):
        r = self.r
        gbuf = self.gbuffers()
        with r.timer.stage("gbuffer"):
            gbuf.render(r.geometry, r.ref_buffer, frame)
        self.dense().run(gbuf.target.depth_glo, r.cams, r.timer)

    def render_panel(self, framebuffer):
        r = self.r
        self.render_dense_panel(framebuffer, self.shading(), "shade_interleave", "shade",
                                r.view_buffer, self.gbuffers(), self.dense(), r.geometry.material_buffer)

    def views(self):
        r = self.r
        with r.timer.stage("shade_views"):
            return self.shading().render_views(r.scene, r.cams, r.view_buffer, self.gbuffers(), self.dense(),
                                               r.geometry.material_buffer)
