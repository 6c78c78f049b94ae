"""The public API: a Renderer for one scene, rig and display, returning numpy arrays.

    with Renderer(load_scene("scenes/knot.toml"), load_display("seed-8k")) as r:
        panel = r.panel(frame=0)          # (Hp, Wp, 3) uint8, rows top-down
        views = r.views(frame=0)          # (N, H, W, 3) uint8, rows top-down
        print(r.timings)                  # ms per stage of the last frame

Methods: 'hrt' (the hybrid rendering technique: reference G-buffers, compute
reprojection, fused deferred shading + interleave) and 'ecvir' (every view
rasterized and shaded: the ground truth).
"""
from __future__ import annotations

import numpy as np

from .cameras import CameraArray, Rig, check_rig, resolve_rig
from .context import create_context, renderer_string
from .display import Display
from .errors import HrtglError
from .scene import Scene
from .shaders import ProgramCache
from .stages.common import StageTimer, scene_defines
from .stages.dense import DenseViews, key_layout
from .stages.forward import ForwardViews
from .stages.gbuffer import GBuffers
from .stages.geometry import SceneGeometry
from .stages.interleave import ColorInterleave, PanelMap
from .stages.shade import DeferredShading

METHODS = ("hrt", "ecvir")
FILLS = ("linear", "background")


class Renderer:
    """Renders one scene for one display. A context manager; ``close()`` releases everything."""

    def __init__(self, scene: Scene, display: Display, rig: Rig | None = None, *, method: str = "hrt",
                 fill: str = "linear", ctx=None, **rig_overrides):
        self._check_method(method)
        if fill not in FILLS:
            raise HrtglError(f"fill '{fill}': must be one of {', '.join(FILLS)}")
        self.scene = scene
        self.display = display
        self.method = method
        self.fill = fill
        self._own_ctx = ctx is None
        self.ctx = ctx if ctx is not None else create_context()
        self.programs = ProgramCache(self.ctx)
        self.timer = StageTimer(self.ctx)
        self.geometry = SceneGeometry(self.ctx, scene)
        self.scene_defs = scene_defines(scene)
        self.panel_map = PanelMap(self.ctx, display)
        self._stages: dict[str, object] = {}
        self._panel_fbo = None
        self._ready = None
        self.rig = None
        self.set_rig(rig if rig is not None else resolve_rig(scene, display, **rig_overrides))

    # ----------------------------------------------------------------- set-up
    @staticmethod
    def _check_method(method):
        if method not in METHODS:
            raise HrtglError(f"method '{method}': must be one of {', '.join(METHODS)}")

    @property
    def renderer_string(self) -> str:
        return renderer_string(self.ctx)

    @property
    def timings(self) -> dict[str, float]:
        """Milliseconds per stage of the last frame, plus 'total' (readback excluded)."""
        t = dict(self.timer.times)
        t["total"] = sum(v for k, v in t.items() if k != "readback")
        return t

    def set_rig(self, rig: Rig | None = None, **changes) -> Rig:
        """Switch to a new rig (or change some of its values). Only arrays whose size
        changes are reallocated; a bad value raises HrtglError and keeps the old rig."""
        new = rig if rig is not None else self.rig.with_changes(**changes)
        check_rig(new, self.scene.camera)
        self.display.check_views(new.views)
        layout = key_layout(new.view_size[0], new.refs, self.scene.camera.near, self.scene.camera.far)
        old = self.rig
        if old is None or (old.views, old.view_size) != (new.views, new.view_size):
            self._drop("forward", "dense")
        if old is None or (old.refs, old.view_size) != (new.refs, new.view_size):
            self._drop("gbuffers", "dense", "shading")
        if old is not None and new.ref_views != old.ref_views:
            self._drop("dense")
        self.rig = new
        self.layout = layout
        self.cams = CameraArray(self.scene.camera, new)
        self._drop("view_buffer", "ref_buffer", "dense")
        records = self.cams.view_records()
        self._stages["view_buffer"] = self.ctx.buffer(records.tobytes())
        self._stages["ref_buffer"] = self.ctx.buffer(records[list(new.ref_views)].tobytes())
        self._ready = None
        return new

    def set_fill(self, fill: str) -> None:
        if fill not in FILLS:
            raise HrtglError(f"fill '{fill}': must be one of {', '.join(FILLS)}")
        if fill != self.fill:
            self.fill = fill
            self._drop("dense")
            self._ready = None

    def _drop(self, *names):
        for name in names:
            stage = self._stages.pop(name, None)
            if stage is not None:
                stage.release()

    def _stage(self, name):
        if name not in self._stages:
            ctx, rig = self.ctx, self.rig
            if name == "forward":
                stage = ForwardViews(ctx, self.programs, rig.view_size, rig.views, self.scene_defs)
            elif name == "gbuffers":
                stage = GBuffers(ctx, self.programs, rig.view_size, rig.refs)
            elif name == "dense":
                stage = DenseViews(ctx, self.programs, self.cams, self.layout, self.fill)
            elif name == "shading":
                stage = DeferredShading(ctx, self.programs, self.layout, rig.refs, self.scene_defs)
            elif name == "interleave":
                stage = ColorInterleave(ctx, self.programs)
            else:
                raise KeyError(name)
            self._stages[name] = stage
        return self._stages[name]

    def _panel_target(self):
        if self._panel_fbo is None:
            rb = self.ctx.renderbuffer(self.display.size, components=4)
            self._panel_fbo = (self.ctx.framebuffer(color_attachments=[rb]), rb)
        return self._panel_fbo[0]

    # ----------------------------------------------------------------- frames
    def _prepare(self, frame: int, method: str) -> None:
        """Everything up to the final shading/interleave pass, once per (frame, method, rig)."""
        key = (frame, method, id(self.rig), self.fill)
        if self._ready == key:
            return
        self.timer.reset()
        if method == "ecvir":
            with self.timer.stage("views"):
                self._stage("forward").render(self.geometry, self.scene, self._stages["view_buffer"], frame)
        else:
            gbuf = self._stage("gbuffers")
            with self.timer.stage("gbuffer"):
                gbuf.render(self.geometry, self._stages["ref_buffer"], frame)
            self._stage("dense").run(gbuf, self.timer)
        self._ready = key

    def render_to(self, framebuffer, frame: int = 0, method: str | None = None) -> None:
        """Render the panel image into a moderngl framebuffer of the panel's size (no readback)."""
        method = method or self.method
        self._check_method(method)
        self._ready = None
        self._prepare(frame, method)
        if method == "ecvir":
            with self.timer.stage("interleave"):
                self._stage("interleave").render(framebuffer, self.panel_map, self._stage("forward").colors,
                                                 self.rig.views, self.rig.view_size)
        else:
            with self.timer.stage("shade_interleave"):
                self._stage("shading").render_panel(framebuffer, self.panel_map, self.scene, self.cams,
                                                    self._stages["view_buffer"], self._stage("gbuffers"),
                                                    self._stage("dense"))

    def panel(self, frame: int = 0, method: str | None = None) -> np.ndarray:
        """The interleaved panel image: (display height, display width, 3) uint8, rows top-down."""
        fbo = self._panel_target()
        self.render_to(fbo, frame, method)
        with self.timer.stage("readback"):
            w, h = self.display.size
            data = np.frombuffer(fbo.read(components=3, alignment=1), dtype=np.uint8)
        return np.ascontiguousarray(data.reshape(h, w, 3)[::-1])

    def views(self, frame: int = 0, method: str | None = None) -> np.ndarray:
        """Every view, shaded: (N, H, W, 3) uint8, rows top-down. For HRT these are the
        dense views through the same deferred shading as the panel (evaluation path)."""
        method = method or self.method
        self._check_method(method)
        self._prepare(frame, method)
        if method == "ecvir":
            with self.timer.stage("readback"):
                return self._stage("forward").read()
        with self.timer.stage("shade_views"):
            return self._stage("shading").render_views(self.scene, self.cams, self._stages["view_buffer"],
                                                       self._stage("gbuffers"), self._stage("dense"))

    def gbuffers(self) -> dict[str, np.ndarray]:
        """Decoded reference G-buffers of the last HRT frame (see GBuffers.read)."""
        if "gbuffers" not in self._stages:
            raise HrtglError("no HRT frame has been rendered yet")
        cam = self.scene.camera
        return self._stages["gbuffers"].read(cam.near, cam.far)

    def dense_stats(self) -> dict[str, int]:
        """Pixels of the last HRT frame that no reference reached ('holes') and that no
        fill could reach either ('unfilled'), summed over all views."""
        if "dense" not in self._stages:
            raise HrtglError("no HRT frame has been rendered yet")
        return self._stages["dense"].stats()

    # ----------------------------------------------------------------- teardown
    def close(self) -> None:
        """Release every GL object (stages in reverse order), then the context if owned. Idempotent."""
        if getattr(self, "ctx", None) is None:
            return
        for name in reversed(list(self._stages)):
            self._drop(name)
        if self._panel_fbo is not None:
            for obj in self._panel_fbo:
                obj.release()
            self._panel_fbo = None
        self.panel_map.release()
        self.geometry.release()
        self.programs.release()
        if self._own_ctx:
            self.ctx.release()
        self.ctx = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
