"""The method contract: :class:`Method`, what it renders from (:class:`FrameInputs`, the
stages it caches in a :class:`StageCache`), and the registry that :func:`register` fills."""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:   # the types of FrameInputs' fields
    import moderngl
    from ..cameras import CameraArray
    from ..rig import Rig
    from ..scene import Scene
    from ..shaders import ProgramCache
    from ..stages.common import StageTimer
    from ..stages.dense import KeyLayout
    from ..stages.geometry import SceneGeometry
    from ..stages.interleave import PanelMap

REGISTRY: dict[str, type] = {}


def register(cls):
    REGISTRY[cls.name] = cls
    return cls


class StageCache:
    """The stages a Renderer's methods built, by name, each with the key (the rig values its
    allocation depends on) it was built for. Released in reverse order of building."""

    def __init__(self):
        self._entries: dict[str, tuple] = {}

    def get(self, name: str, key, factory):
        """The stage ``name``, rebuilt by ``factory()`` when ``key`` changed since it was built."""
        entry = self._entries.get(name)
        if entry is not None and entry[0] != key:
            self._entries.pop(name)[1].release()
            entry = None
        if entry is None:
            entry = (key, factory())
            self._entries[name] = entry
        return entry[1]

    def __contains__(self, name: str) -> bool:
        return name in self._entries

    def built(self, name: str):
        """The stage ``name`` as last built, whatever its key (it must exist)."""
        return self._entries[name][1]

    def release(self) -> None:
        for name in reversed(list(self._entries)):
            self._entries.pop(name)[1].release()


@dataclass(frozen=True)
class FrameInputs:
    """Everything a method renders from, built by the Renderer for its current rig, camera
    and options (a method reads nothing else of it). The renderer's GL resources: ``ctx``,
    ``programs``, ``timer``, ``stages`` (its stage cache), ``geometry`` (the scene's meshes
    and materials on the GPU), ``panel_map`` (the Eq. 11 map), ``scene_defs`` (the scene's
    shader defines). The frame's inputs: ``scene``, ``panel_size`` (width, height), ``rig``,
    ``cams``, ``layout`` (the depth-key layout), ``view_buffer`` / ``ref_buffer`` (the views'
    and the references' camera records), and the options ``fill``, ``resolve``,
    ``free_space`` (resolved), ``warp_refs``, ``panel_pass`` (as asked: fused, two-pass or
    auto) and ``shown_only`` (an HRT panel frame traces, and on the two-pass path shades,
    only the pixels the panel shows); ``status``: the Renderer's callback for a one-line
    message before long one-time work, or None."""
    ctx: moderngl.Context
    programs: ProgramCache
    timer: StageTimer
    stages: StageCache
    geometry: SceneGeometry
    panel_map: PanelMap
    scene_defs: dict
    scene: Scene
    panel_size: tuple[int, int]
    rig: Rig
    cams: CameraArray
    layout: KeyLayout
    view_buffer: moderngl.Buffer
    ref_buffer: moderngl.Buffer
    fill: str
    resolve: str
    free_space: bool
    warp_refs: int | None
    panel_pass: str
    shown_only: bool = True
    status: object = None


def panel_path(method: type, panel_pass: str, rig, display, shown_only: bool = True) -> str:
    """The panel path ('fused' or 'two-pass') the method class ``method`` takes at ``rig``
    on ``display`` when ``panel_pass`` (fused, two-pass or auto) is asked; ``shown_only``
    as FrameInputs (whether its two-pass path shades only the samples the panel shows)."""
    if not method.reads_dense_views:
        return "fused"   # colour views (ecvir) or traced subpixels (brt): one path only
    if panel_pass != "auto":
        return panel_pass
    from ..stages.shade import choose_panel_pass
    share = 1.0
    if method.shades_shown_only and shown_only:
        from ..stages.shown import shown_share
        share = shown_share(display, rig.views, tuple(rig.view_size))
    return choose_panel_pass("auto", method.name, rig.views, rig.view_size, display.size, shaded_share=share)


class Method:
    """One way of producing a frame, from ``inputs`` (a :class:`FrameInputs`; the Renderer
    makes its methods again when their inputs change). A method keeps no state of its own:
    what it builds lives in ``inputs.stages``."""
    name = ""
    # traits that the renderer, the bench and the sweeps read
    uses_refs = False           # its frame depends on the reference views (their count and placement)
    warps = False               # it synthesizes the views from the references (compared against ECVIR)
    reads_dense_views = False   # its panel comes from stage 2's dense views (fused or two-pass)
    shades_shown_only = False   # ... and its two-pass path shades only the samples the panel shows

    def __init__(self, inputs: FrameInputs):
        self.inputs = inputs

    def check(self) -> None:
        """Raise HrtglError for a rig this method cannot render (memory limits), before any frame."""

    def prepare(self, frame: int, panel_only: bool = False) -> None:
        """Everything before the final pass (records stage times in inputs.timer).
        ``panel_only``: only the panel will be drawn from it, not views() (a method may
        then leave out what the panel never shows)."""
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
        f = self.inputs
        inter = f.stages.get("interleave", (), lambda: ColorInterleave(f.ctx, f.programs))
        with f.timer.stage("interleave"):
            inter.render(framebuffer, f.panel_map, colors, f.rig.views, f.rig.view_size)

    def render_dense_panel(self, framebuffer, passes, fused_stage: str, shade_stage: str, *inputs,
                           shown=None, surface_blocks: bool = False) -> None:
        """The panel of a method that reads dense views through ``passes`` (a
        stages.shade.DenseViewPasses): fused (one pass, timed as ``fused_stage``) or
        two-pass (``shade_stage`` into a colour array, then 'interleave'), as the
        panel pass asked says for this rig. ``shown`` (a stages.shown.ShownSamples): two-pass
        shades only the pixels the panel shows (``surface_blocks``: only its blocks that
        show a surface this frame, DenseViewPasses.shade_colors)."""
        f = self.inputs
        if panel_path(type(self), f.panel_pass, f.rig, f.panel_map.display, f.shown_only) == "two-pass":
            with f.timer.stage(shade_stage):
                colors = passes.shade_colors(f.scene, f.cams, *inputs, shown=shown, surface_blocks=surface_blocks)
            self.interleave(framebuffer, colors)
        else:
            with f.timer.stage(fused_stage):
                passes.render_panel(framebuffer, f.panel_map, f.scene, f.cams, *inputs)
