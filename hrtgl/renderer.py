"""The public API: a Renderer for one scene, rig and display, returning numpy arrays.

    with Renderer(load_scene("scenes/knot.toml"), load_display("seed-8k")) as r:
        panel = r.panel(frame=0)          # (Hp, Wp, 3) uint8, rows top-down
        views = r.views(frame=0)          # (N, H, W, 3) uint8, rows top-down
        print(r.timings)                  # ms per stage of the last frame

Methods (hrtgl/methods/): 'hrt' (the hybrid rendering technique), 'ecvir'
(every view rasterized and shaded: the ground truth), and any others registered.
"""
from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np

from . import gl
from .cameras import CameraArray, check_in_view, guard_pixels
from .context import create_context, renderer_string
from .display import Display
from .errors import HrtglError
from .methods import REGISTRY
from .methods.base import FrameInputs, StageCache, panel_path
from .rig import DEFAULT_FILL, DEFAULT_FREE_SPACE, DEFAULT_RESOLVE, free_space_for, FILLS, RESOLVES, Rig, resolve_rig
from .scene import Scene
from .shaders import ProgramCache
from .stages.common import StageTimer, scene_defines
from .stages.dense import key_layout
from .stages.geometry import SceneGeometry
from .stages.interleave import PanelMap, PanelTarget
from .stages.shade import check_panel_pass


def _make_current(ctx) -> None:
    """Make ``ctx`` the thread's current GL context, and leave it current (as creating one
    does): the caller's own GL calls after a Renderer call (a window's swap, a stage's
    readback) go to the context that call used."""
    ctx.__enter__()


def _in_own_context(method):
    """Run a Renderer method with the renderer's context current. Two renderers in one process
    (two scenes, or a probe against a baseline) each own a context, and GL calls go to whichever
    is current: without this the one made last would draw every renderer's frames."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        ctx = getattr(self, "ctx", None)
        if ctx is not None:
            _make_current(ctx)
        return method(self, *args, **kwargs)
    return wrapper


class Renderer:
    """Renders one scene for one display. A context manager; ``close()`` releases everything.

    ``ctx``: an existing moderngl context (e.g. a window's); by default a headless
    EGL context is created (and released by close()). Each call makes the renderer's
    context current and leaves it so: renderers of several scenes may live in one process. ``rig_overrides``: views,
    refs, zero_parallax, viewing_angle, spacing, view_size (see resolve_rig).
    ``warp_refs``: which references may serve a dense view: 1 the nearer of the two
    that bracket it, 2 the bracketing pair, more (the default: all) also the farther
    ones, for the pixels the pair leaves without a sample (stages/dense.py; with
    ``resolve='trace'`` those pixels are traced, so the farther ones are not warped). ``panel_pass``: how methods that read dense views (hrt,
    dibr) make the panel: 'fused' (shade and interleave in one pass), 'two-pass'
    (shade every view pixel once, then interleave) or 'auto' (the cheaper for the
    rig by the measured cost model, stages/shade.py choose_panel_pass); the panels
    are identical. ``resolve``: what becomes of the dense pixels no reference sample
    stands for (holes, cracks, unproven background): 'fill' (the seed's row fill, Eq. 5,
    with ``fill``) or 'trace' (each one's own ray traced against the scene's BVH,
    stages/resolve.py). DIBR always fills (it has no G-buffer to trace into). ``meshes``:
    the scene objects' MeshData (meshes.build_mesh, in order) when the caller has built them
    (the commands do, for hrtgl.preflight); by default they are built here.
    ``shown_only``: an HRT panel frame traces (resolve 'trace') and, on the two-pass
    path, shades only the dense pixels the panel shows (stages/shown.py; the same panel,
    bit for bit); views() always traces and shades every pixel. False: every pixel for the
    panel too. ``status``: called with a one-line message before long one-time work (the
    BVH of a scene of 100 K triangles or more, methods/brt.py BVH_NOTICE_TRIANGLES: the city's
    1.5 M triangles about 10 s on two llvmpipe cores); the commands print it.
    """

    def __init__(self, scene: Scene, display: Display, rig: Rig | None = None, *, method: str = "hrt",
                 fill: str = DEFAULT_FILL, free_space: bool | None = DEFAULT_FREE_SPACE, ctx=None, warp_refs: int | None = None,
                 panel_pass: str = "auto", resolve: str = DEFAULT_RESOLVE, meshes=None, shown_only: bool = True,
                 status=None, **rig_overrides):
        self._check_method(method)
        self._check_fill(fill)
        self._check_resolve(resolve)
        self.resolve = resolve
        check_panel_pass(panel_pass)
        self.panel_pass = panel_pass
        self.scene = scene
        self.display = display
        self.method = method
        self.fill = fill
        self._free_space = None if free_space is None else bool(free_space)
        self.warp_refs = warp_refs
        self.shown_only = bool(shown_only)
        self.status = status
        self._own_ctx = ctx is None
        self.ctx = ctx if ctx is not None else create_context()
        self.programs = ProgramCache(self.ctx)
        self.timer = StageTimer(self.ctx)
        self.scene_defs = scene_defines(scene)
        self._stages = StageCache()
        self._inputs: FrameInputs | None = None   # what the methods render from, made on first use
        self._methods: dict[str, object] = {}      # the methods made for those inputs
        self._panel = None        # the PanelTarget panel() draws into, made on first use
        self._ready = None
        self.rig = None
        self.view_buffer = self.ref_buffer = None
        try:
            _make_current(self.ctx)   # a ctx passed in may not be the current one
            self.geometry = SceneGeometry(self.ctx, scene, meshes)
            self.panel_map = PanelMap(display)
            self.set_rig(rig if rig is not None else resolve_rig(scene, display, **rig_overrides))
            check_in_view(scene, self.geometry.meshes, self.cams)   # a clear error, not a blank panel
            self.method_impl(method).check()                        # and before the first frame
        except BaseException:
            self.close()
            raise

    # ----------------------------------------------------------------- set-up
    @staticmethod
    def _check_method(method):
        if method not in REGISTRY:
            raise HrtglError(f"method '{method}': must be one of {', '.join(REGISTRY)}")

    @staticmethod
    def _check_resolve(resolve):
        if resolve not in RESOLVES:
            raise HrtglError(f"resolve '{resolve}': must be one of {', '.join(RESOLVES)}")

    @staticmethod
    def _check_fill(fill):
        if fill not in FILLS:
            raise HrtglError(f"fill '{fill}': must be one of {', '.join(FILLS)}")

    @property
    @_in_own_context
    def renderer_string(self) -> str:
        return renderer_string(self.ctx)

    @property
    def gpu_timings(self) -> dict[str, float]:
        """On a GPU: milliseconds per stage from GL timer queries (64-bit); {} on llvmpipe."""
        return dict(self.timer.gpu_times)

    @property
    def timings(self) -> dict[str, float]:
        """Milliseconds per stage of the last frame, plus 'total' (readback excluded)."""
        t = dict(self.timer.times)
        t["total"] = sum(v for k, v in t.items() if k != "readback")
        return t

    @_in_own_context
    def set_rig(self, rig: Rig | None = None, **changes) -> Rig:
        """Switch to a new rig, or change some of its values (views, refs, zero_parallax,
        viewing_angle, spacing, view_size). Arrays are reallocated lazily, and only those
        whose size changed. A bad value raises HrtglError and keeps the old rig."""
        cam = self.scene.camera
        if rig is None:
            new = self.rig.with_changes(near=cam.near, display=self.display, **changes)   # validated as it is made
        else:
            new = rig.checked_for(cam.near, self.display)   # a rig made for another camera or display is checked here
        probe = CameraArray(cam, new)
        cams = CameraArray(cam, new, guard_pixels(new, probe.zpp_width, self.geometry.nearest_depth(probe)))
        layout = key_layout(cams.ref_size[0], new.refs, cam.near, cam.far)   # may refuse the rig
        self.cams, self.layout, self.rig = cams, layout, new
        records = self.cams.view_records()
        for buf in (self.view_buffer, self.ref_buffer):
            if buf is not None:
                buf.release()
        self.view_buffer = self.ctx.buffer(records.tobytes())
        self.ref_buffer = self.ctx.buffer(self.cams.reference_records().tobytes())
        self._ready = None
        self._new_inputs()
        return new

    @_in_own_context
    def set_camera(self, camera) -> None:
        """Move the centre camera (position, target, up, fov_y; near and far stay): the camera
        array is rebuilt, no array is reallocated. A bad camera raises HrtglError, keeps the old."""
        old = self.scene.camera
        if (camera.near, camera.far) != (old.near, old.far):
            raise HrtglError(f"camera near/far {camera.near:g}/{camera.far:g}: must stay "
                             f"{old.near:g}/{old.far:g} (the depth-key layout depends on them)")
        self.scene = replace(self.scene, camera=camera)
        try:
            self.set_rig(self.rig)
        except HrtglError:
            self.scene = replace(self.scene, camera=old)
            self.set_rig(self.rig)
            raise

    def set_panel_pass(self, panel_pass: str) -> None:
        """'fused', 'two-pass' or 'auto' (see the class docstring)."""
        check_panel_pass(panel_pass)
        self.panel_pass = panel_pass
        self._new_inputs()

    def panel_pass_for(self, method: str | None = None) -> str:
        """The panel path ('fused' or 'two-pass') ``method`` takes at the current rig."""
        method = method or self.method
        self._check_method(method)
        return panel_path(REGISTRY[method], self.panel_pass, self.rig, self.display, self.shown_only)

    @property
    def free_space(self) -> bool:
        """Whether HRT runs the free-space test (as asked; by default with --resolve trace)."""
        return free_space_for(self._free_space, self.resolve)

    def set_resolve(self, resolve: str) -> None:
        """'fill' or 'trace' (see the class docstring)."""
        self._check_resolve(resolve)
        self.resolve = resolve
        self._ready = None
        self._new_inputs()

    def set_fill(self, fill: str) -> None:
        self._check_fill(fill)
        self.fill = fill
        self._ready = None
        self._new_inputs()

    def _new_inputs(self) -> None:
        """The rig, the camera or an option changed: the methods are made again, for new inputs."""
        self._inputs = None
        self._methods.clear()

    def frame_inputs(self) -> FrameInputs:
        """What the methods render from at the current rig, camera and options."""
        if self._inputs is None:
            self._inputs = FrameInputs(
                ctx=self.ctx, programs=self.programs, timer=self.timer, stages=self._stages, geometry=self.geometry,
                panel_map=self.panel_map, scene_defs=self.scene_defs, scene=self.scene, panel_size=self.display.size,
                rig=self.rig, cams=self.cams, layout=self.layout, view_buffer=self.view_buffer,
                ref_buffer=self.ref_buffer, fill=self.fill, resolve=self.resolve, free_space=self.free_space,
                warp_refs=self.warp_refs, panel_pass=self.panel_pass, shown_only=self.shown_only, status=self.status)
        return self._inputs

    @_in_own_context
    def method_impl(self, method: str | None = None):
        """The method ``method`` (default: the renderer's), made for the current inputs."""
        method = method or self.method
        self._check_method(method)
        if method not in self._methods:
            self._methods[method] = REGISTRY[method](self.frame_inputs())
        return self._methods[method]

    @_in_own_context
    def panel_framebuffer(self):
        """The offscreen framebuffer of the panel's size that panel() renders into (for
        timing render_to without a readback)."""
        return self._panel_target().framebuffer

    def _panel_target(self) -> PanelTarget:
        if self._panel is None:
            self._panel = PanelTarget(self.ctx, self.display.size)
        return self._panel

    # ----------------------------------------------------------------- frames
    def _prepare(self, frame: int, method: str, panel_only: bool = False) -> None:
        """Everything before the final pass, once per (frame, method, rig, fill, resolve);
        ``panel_only``: for the panel alone (what views() needs besides is left out)."""
        key = (frame, method, self.rig, self.fill, self.resolve)
        if self._ready is not None and self._ready[0] == key and (panel_only or not self._ready[1]):
            return
        self.timer.reset()
        self.method_impl(method).prepare(frame, panel_only)
        self._ready = (key, panel_only)

    @_in_own_context
    def render_to(self, framebuffer, frame: int = 0, method: str | None = None) -> None:
        """Render the panel image into a moderngl framebuffer of the panel's size (no readback)."""
        method = method or self.method
        self._ready = None
        self._prepare(frame, method, panel_only=True)
        self.method_impl(method).render_panel(framebuffer)

    @_in_own_context
    def panel(self, frame: int = 0, method: str | None = None) -> np.ndarray:
        """The interleaved panel image: (display height, display width, 3) uint8, rows top-down."""
        target = self._panel_target()
        self.render_to(target.framebuffer, frame, method)
        with self.timer.stage("readback"):
            return target.read()

    @_in_own_context
    def views(self, frame: int = 0, method: str | None = None) -> np.ndarray:
        """Every view, shaded: (N, H, W, 3) uint8, rows top-down. For HRT these are the
        dense views through the same deferred shading as the panel (evaluation path)."""
        method = method or self.method
        self._prepare(frame, method)
        return self.method_impl(method).views()

    @_in_own_context
    def gbuffers(self) -> dict[str, np.ndarray]:
        """Decoded reference G-buffers of the last HRT frame (see GBuffers.read)."""
        return self.method_impl("hrt").read_gbuffers()

    @_in_own_context
    def dense_stats(self, method: str = "hrt") -> dict[str, int]:
        """The dense stage's counts of the last frame of ``method`` (hrt, dibr): see HRT.dense_stats."""
        impl = self.method_impl(method)
        if not impl.reads_dense_views:
            raise HrtglError(f"method '{method}' has no dense views")
        return impl.dense_stats()

    # ----------------------------------------------------------------- teardown
    def close(self) -> None:
        """Release every GL object (stages in reverse order), then the context if owned. Idempotent."""
        if getattr(self, "ctx", None) is None:
            return
        _make_current(self.ctx)
        self._release_objects()
        if self._own_ctx:
            self.ctx.release()
        self.ctx = None

    def _release_objects(self) -> None:
        self._stages.release()
        self._new_inputs()
        if self._panel is not None:
            self._panel.release()
        self._panel = None
        for buf in (self.view_buffer, self.ref_buffer):
            if buf is not None:
                buf.release()
        self.view_buffer = self.ref_buffer = None
        for name in ("panel_map", "geometry"):
            part = getattr(self, name, None)
            if part is not None:
                part.release()
                setattr(self, name, None)
        self.programs.release()
        gl.unbind_program()   # the last one used would outlive its release while current
        self.timer.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
