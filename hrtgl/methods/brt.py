"""BRT, backward ray tracing (the seed's Table 3 baseline): one primary ray per panel
subpixel, through the view that subpixel shows, traced through BVHs (one per motion
group) built once per scene on the CPU (hrtgl/bvh.py) and shaded with the shared
Blinn-Phong.
No view is ever rendered: the cost grows with the panel's subpixels, not the view count.

Stages (r.timings): 'bvh' (only in the frame that builds the scene's BVHs), 'trace'
(the panel), 'copy' (the panel image into the output framebuffer), 'trace_views' and
'readback' (r.views(): every pixel of every view, for comparison with ECVIR)."""
from __future__ import annotations

from ..stages.trace import RayTracer, SceneBVH
from .base import Method, register


@register
class BRT(Method):
    name = "brt"

    def scene_bvh(self) -> SceneBVH:
        r = self.r

        def build():
            with r.timer.stage("bvh"):
                return SceneBVH(r.ctx, r.scene, r.geometry)
        return r.stage("brt_bvh", (), build)

    def tracer(self, mode: str) -> RayTracer:
        r = self.r
        bvh = self.scene_bvh()
        if mode == "panel":
            key, size, layers = (r.display.size,), r.display.size, 1
        elif mode == "views":
            key, size, layers = (r.rig.views, r.rig.view_size), r.rig.view_size, r.rig.views
        else:
            key, size, layers = (), None, 1
        return r.stage(f"brt_{mode}", key,
                       lambda: RayTracer(r.ctx, r.programs, bvh, mode, r.scene_defs, size, layers))

    def prepare(self, frame):
        self.scene_bvh().set_frame(frame)

    def render_panel(self, framebuffer):
        r = self.r
        tracer = self.tracer("panel")
        with r.timer.stage("trace"):
            tracer.trace_panel(r.panel_map, r.scene, r.cams)
        with r.timer.stage("copy"):
            tracer.copy_panel(framebuffer)

    def views(self):
        r = self.r
        tracer = self.tracer("views")
        with r.timer.stage("trace_views"):
            tracer.trace_views(r.scene, r.cams)
        with r.timer.stage("readback"):
            return tracer.read_views()

    def trace_rays(self, frame, origins, dirs, t_min, t_max) -> dict:
        """Nearest hits of world-space rays at a frame (tests; see RayTracer.trace_rays)."""
        self.scene_bvh().set_frame(frame)
        return self.tracer("rays").trace_rays(origins, dirs, t_min, t_max)
