"""HRT, the hybrid rendering technique (Xing et al. 2020): reference G-buffers (stage 1),
dense views by compute reprojection and hole filling (stage 2), with --resolve trace the
pixels no reference saw traced exactly (stage 2c), deferred shading and interleaving
(stages 3+4: fused in one pass, or shade-then-interleave)."""
from __future__ import annotations

from ..rig import MAX_VIEWS
from ..errors import HrtglError
from ..stages.dense import DenseViews
from ..stages.gbuffer import GBuffers
from ..stages.resolve import TraceList, TraceResolve, trace_layers
from ..stages.shade import DeferredShading
from .base import Method, register


@register
class HRT(Method):
    name = "hrt"
    uses_refs = True
    warps = True
    reads_dense_views = True

    def trace_layers(self) -> int:
        """Attribute layers past the references for traced samples (0 without tracing)."""
        r = self.r
        if r.resolve != "trace":
            return 0
        return trace_layers(r.rig.views, r.rig.view_size, r.cams.ref_size, r.rig.refs, max_layers=MAX_VIEWS)

    def check(self) -> None:
        GBuffers.check_size(self.r.cams.ref_size, self.r.rig.refs, self.trace_layers())

    def gbuffers(self) -> GBuffers:
        r = self.r
        rig = r.rig
        size = r.cams.ref_size
        extra = self.trace_layers()
        return r.stage("gbuffers", (rig.refs, size, extra),
                       lambda: GBuffers(r.ctx, r.programs, size, rig.refs, extra_layers=extra))

    @staticmethod
    def _dense_name(resolve: str, free_space: bool) -> str:
        return ("dense" if resolve == "fill" else f"dense_{resolve}") + ("_free" if free_space else "")

    def dense(self, resolve: str | None = None, free_space: bool | None = None) -> DenseViews:
        """The dense stage for ``resolve`` and ``free_space`` (default: the renderer's); DIBR's
        is the fill one without the free-space test."""
        r = self.r
        rig = r.rig
        resolve = resolve or r.resolve
        free_space = r.free_space if free_space is None else free_space
        capacity = r.cams.ref_size[0] * r.cams.ref_size[1] * self.trace_layers() if resolve == "trace" else None
        key = (rig.views, rig.refs, rig.view_size, r.layout, r.fill, r.warp_refs, free_space, capacity)

        def build():
            trace_list = TraceList(r.ctx, capacity) if capacity else None
            return DenseViews(r.ctx, r.programs, r.cams, r.layout, r.fill, r.warp_refs, free_space=free_space,
                              trace_list=trace_list)
        return r.stage(self._dense_name(resolve, free_space), key, build)

    def resolver(self) -> TraceResolve:
        r = self.r
        bvh = r.method_impl("brt").scene_bvh()   # the scene's BVHs, built once, shared with BRT
        dense = self.dense("trace")
        return r.stage("resolve", (r.rig.refs, r.rig.ref_views, r.rig.view_size, r.layout, dense.trace_list.capacity),
                       lambda: TraceResolve(r.ctx, r.programs, bvh, r.layout, r.cams,
                                            dense.trace_list))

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
        dense = self.dense()
        if dense.trace_list is not None:
            dense.trace_list.reset()
        far_depth = r.geometry.farthest_depth(r.cams, frame) if dense.free_space else None
        dense.run(gbuf.target.depth_glo, r.cams, r.timer, far_depth)
        if r.resolve == "trace":
            resolver = self.resolver()
            with r.timer.stage("edges"):
                resolver.list_edges(gbuf, dense, r.cams)
            with r.timer.stage("trace"):
                resolver.run(gbuf, dense, r.cams, frame)

    def dense_stats(self) -> dict[str, int]:
        """Pixels of the last frame no reference reached ('holes'), none could fill
        ('unfilled'), and with --resolve trace the pixels traced ('traced') and those past
        the trace list's capacity that were filled instead ('untraced'); over all views."""
        r = self.r
        name = self._dense_name(r.resolve, r.free_space)
        if name not in r._stages:
            raise HrtglError("no HRT frame has been rendered yet")
        stats = self.dense().stats()
        if r.resolve == "trace":
            stats.update(TraceResolve.stats(self.dense()))
        return stats

    def render_panel(self, framebuffer):
        r = self.r
        self.render_dense_panel(framebuffer, self.shading(), "shade_interleave", "shade",
                                r.view_buffer, self.gbuffers(), self.dense(), r.geometry.material_buffer)

    def views(self):
        r = self.r
        with r.timer.stage("shade_views"):
            return self.shading().render_views(r.scene, r.cams, r.view_buffer, self.gbuffers(), self.dense(),
                                               r.geometry.material_buffer)
