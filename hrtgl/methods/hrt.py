"""HRT, the hybrid rendering technique (Xing et al. 2020): reference G-buffers (stage 1),
dense views by compute reprojection and hole filling (stage 2), with --resolve trace the
pixels no reference saw traced exactly (stage 2c), deferred shading and interleaving
(stages 3+4: fused in one pass, or shade-then-interleave)."""
from __future__ import annotations

from ..rig import MAX_VIEWS
from ..errors import HrtglError
from ..stages.dense import DenseViews
from ..stages.gbuffer import GBuffers
from ..stages.resolve import TraceList, TraceResolve, trace_layers, trace_list_capacity
from ..stages.shade import DeferredShading, stage_sizes
from ..stages.shown import ShownSamples
from .base import Method, register


@register
class HRT(Method):
    name = "hrt"
    uses_refs = True
    warps = True
    reads_dense_views = True
    shades_shown_only = True     # a panel frame shades only the samples the panel shows (stages/shown.py)

    def trace_layers(self) -> int:
        """Attribute layers past the references for traced samples (0 without tracing)."""
        f = self.inputs
        if f.resolve != "trace":
            return 0
        return trace_layers(f.rig.views, f.rig.view_size, f.cams.ref_size, f.rig.refs, max_layers=MAX_VIEWS,
                            max_entries=trace_list_capacity(f.ctx))

    def check(self) -> None:
        GBuffers.check_size(self.inputs.cams.ref_size, self.inputs.rig.refs, self.trace_layers())

    def gbuffers(self) -> GBuffers:
        f = self.inputs
        rig = f.rig
        size = f.cams.ref_size
        extra = self.trace_layers()
        return f.stages.get("gbuffers", (rig.refs, size, extra),
                            lambda: GBuffers(f.ctx, f.programs, size, rig.refs, extra_layers=extra))

    @staticmethod
    def _dense_name(resolve: str, free_space: bool) -> str:
        return ("dense" if resolve == "fill" else f"dense_{resolve}") + ("_free" if free_space else "")

    def dense(self, resolve: str | None = None, free_space: bool | None = None) -> DenseViews:
        """The dense stage for ``resolve`` and ``free_space`` (default: the renderer's); DIBR's
        is the fill one without the free-space test."""
        f = self.inputs
        rig = f.rig
        resolve = resolve or f.resolve
        free_space = f.free_space if free_space is None else free_space
        capacity = (min(f.cams.ref_size[0] * f.cams.ref_size[1] * self.trace_layers(), trace_list_capacity(f.ctx))
                    if resolve == "trace" else None)
        key = (rig.views, rig.refs, rig.view_size, f.layout, f.fill, f.warp_refs, free_space, capacity)

        def build():
            trace_list = TraceList(f.ctx, capacity, rig.views * rig.view_size[1]) if capacity else None
            return DenseViews(f.ctx, f.programs, f.cams, f.layout, f.fill, f.warp_refs, free_space=free_space,
                              trace_list=trace_list)
        return f.stages.get(self._dense_name(resolve, free_space), key, build)

    def resolver(self) -> TraceResolve:
        from .brt import BRT   # here, not at the top: REGISTRY's order is the import order in __init__
        f = self.inputs
        bvh = BRT(f).scene_bvh()   # the scene's BVHs, built once, shared with BRT
        dense = self.dense("trace")
        key = (f.rig.views, f.rig.refs, f.rig.ref_views, f.rig.view_size, f.layout, dense.trace_list.capacity)   # (views: unseen_boxes)
        return f.stages.get("resolve", key,
                            lambda: TraceResolve(f.ctx, f.programs, bvh, f.layout, f.cams, dense.trace_list))

    def shown_samples(self) -> ShownSamples:
        f = self.inputs
        rig = f.rig
        return f.stages.get("shown", (rig.views, rig.view_size),
                            lambda: ShownSamples(f.ctx, f.programs, f.panel_map, rig.views, rig.view_size))

    def shading(self) -> DeferredShading:
        f = self.inputs
        rig = f.rig
        hole_links = f.resolve != "trace"   # the trace mode fills no hole along the row
        sizes = stage_sizes(f.cams)
        return f.stages.get("shading", (rig.refs, f.layout, hole_links, tuple(sizes.values())),
                            lambda: DeferredShading(f.ctx, f.programs, f.layout, rig.refs, f.scene_defs, sizes, hole_links))

    def prepare(self, frame, panel_only=False):
        f = self.inputs
        gbuf = self.gbuffers()
        with f.timer.stage("gbuffer"):
            gbuf.render(f.geometry, f.ref_buffer, frame)
        dense = self.dense()
        if dense.trace_list is not None:
            dense.trace_list.reset()
            # a panel frame traces only what the panel shows (stages/shown.py)
            dense.trace_list.shown = self.shown_samples() if panel_only and f.shown_only else None
        far_depth = f.geometry.farthest_depth(f.cams, frame) if dense.free_space else None
        # boxes over the scene: the free-space test's cover, and the trace's boxes out of the references' frames
        boxes = f.geometry.cover_boxes(f.cams, frame) if dense.free_space or f.resolve == "trace" else None
        cover = f.geometry.cover_rects(f.cams, frame, boxes) if dense.free_space else None
        dense.run(gbuf.target.depth_glo, f.cams, f.timer, far_depth, cover)
        if f.resolve == "trace":
            resolver = self.resolver()
            with f.timer.stage("edges"):
                resolver.list_edges(gbuf, dense, f.cams, boxes)
            with f.timer.stage("trace"):
                resolver.run(gbuf, dense, f.cams, frame)
                dense.fill_overflow()

    def dense_stats(self) -> dict[str, int]:
        """Pixels of the last frame no reference reached ('holes'), none could fill
        ('unfilled'), and with --resolve trace the pixels traced ('traced') and those past
        the trace list's capacity that were filled instead ('untraced'), and of the traced
        those of the trace's second round ('grown': stages/resolve.py TRACE_GROW); over all views."""
        f = self.inputs
        name = self._dense_name(f.resolve, f.free_space)
        if name not in f.stages:
            raise HrtglError("no HRT frame has been rendered yet")
        stats = self.dense().stats()
        if f.resolve == "trace":
            stats.update(self.resolver().stats(self.dense()))
        return stats

    def read_gbuffers(self) -> dict:
        """Decoded reference G-buffers of the last frame (see GBuffers.read)."""
        f = self.inputs
        if "gbuffers" not in f.stages:
            raise HrtglError("no HRT frame has been rendered yet")
        cam = f.scene.camera
        return f.stages.built("gbuffers").read(cam.near, cam.far, f.geometry.material_records)

    def render_panel(self, framebuffer):
        f = self.inputs
        dense = self.dense()
        # this frame's edges.comp ran over the shown list (prepare), so it flagged the surface blocks
        blocks = dense.trace_list is not None and dense.trace_list.shown is not None
        self.render_dense_panel(framebuffer, self.shading(), "shade_interleave", "shade",
                                f.view_buffer, self.gbuffers(), dense, f.geometry,
                                shown=self.shown_samples() if f.shown_only else None, surface_blocks=blocks)

    def views(self):
        f = self.inputs
        with f.timer.stage("shade_views"):
            return self.shading().render_views(f.scene, f.cams, f.view_buffer, self.gbuffers(), self.dense(),
                                               f.geometry)
