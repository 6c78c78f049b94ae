"""BRT, backward ray tracing (the seed's Table 3 baseline): one primary ray per panel
subpixel, through the view that subpixel shows, traced through BVHs (one per motion
group) built once per scene on the CPU (hrtgl/bvh.py) and shaded with the shared
Blinn-Phong.
No view is ever rendered: the cost grows with the panel's subpixels, not the view count.

Stages (f.timings): 'bvh' (only in the frame that builds the scene's BVHs), 'trace'
(the panel), 'copy' (the panel image into the output framebuffer), 'trace_views' and
'readback' (f.views(): every pixel of every view, for comparison with ECVIR)."""
from __future__ import annotations

from ..stages.trace import RayTracer, SceneBVH
from .base import Method, register

BVH_NOTICE_TRIANGLES = 100_000   # the BVH of a scene this large takes a second or more to build: say so first


@register
class BRT(Method):
    name = "brt"

    def scene_bvh(self) -> SceneBVH:
        f = self.inputs

        def build():
            triangles = f.geometry.triangles
            if f.status is not None and triangles >= BVH_NOTICE_TRIANGLES:
                f.status(f"building the ray-tracing BVH over {triangles:,} triangles (once per scene; seconds)")
            with f.timer.stage("bvh"):
                return SceneBVH(f.ctx, f.scene, f.geometry)
        return f.stages.get("brt_bvh", (), build)

    def tracer(self, mode: str) -> RayTracer:
        f = self.inputs
        bvh = self.scene_bvh()
        if mode == "panel":
            key, size, layers = (f.panel_size,), f.panel_size, 1
        elif mode == "views":
            key, size, layers = (f.rig.views, f.rig.view_size), f.rig.view_size, f.rig.views
        else:
            key, size, layers = (), None, 1
        return f.stages.get(f"brt_{mode}", key,
                            lambda: RayTracer(f.ctx, f.programs, bvh, mode, f.scene_defs, size, layers))

    def prepare(self, frame, panel_only=False):
        self.scene_bvh().set_frame(frame)

    def render_panel(self, framebuffer):
        f = self.inputs
        tracer = self.tracer("panel")
        with f.timer.stage("trace"):
            tracer.trace_panel(f.panel_map, f.scene, f.cams)
        with f.timer.stage("copy"):
            tracer.copy_panel(framebuffer)

    def views(self):
        f = self.inputs
        tracer = self.tracer("views")
        with f.timer.stage("trace_views"):
            tracer.trace_views(f.scene, f.cams)
        with f.timer.stage("readback"):
            return tracer.read_views()

    def trace_rays(self, frame, origins, dirs, t_min, t_max) -> dict:
        """Nearest hits of world-space rays at a frame (tests; see RayTracer.trace_rays)."""
        self.scene_bvh().set_frame(frame)
        return self.tracer("rays").trace_rays(origins, dirs, t_min, t_max)
