"""Where the player's frames come from. A frame source draws animation frame ``frame`` of
its panel into a framebuffer; the player owns the window, the keys and the loop.

A frame source has:

- ``name``: what it shows (the window title, the messages, screenshot file names);
- ``display``: the Display it draws the panel for;
- ``live``: once opened, the :class:`~hrtgl.renderer.Renderer` the rig, camera, method and
  resolve keys change (:class:`~hrtgl.player.controls.Controls`), or None when nothing
  changes live; ``fixed`` then says why (what those keys print);
- ``open(ctx, say)``: make its GL objects on the window's context; ``say`` for messages;
- ``programs``: once opened, its ProgramCache (the overlay shares it);
- ``render_to(framebuffer, frame)``: the panel of that frame, drawn from the bottom-left;
- ``status()``: one line (title, start message, overlay); ``detail()``: the overlay's next;
- ``close()``: release everything, idempotent (the player calls it).

:class:`SceneSource` renders a scene through a Renderer; :class:`QuiltSource` interleaves
quilts (a folder of quilt images or a quilt video, :mod:`hrtgl.quilts`).
"""
from __future__ import annotations

from ..quilts import QuiltInterleaver
from ..renderer import Renderer
from ..rig import DEFAULT_FILL, DEFAULT_RESOLVE, resolve_rig


class SceneSource:
    """``scene`` rendered live for ``display`` by a Renderer on the window's context (the
    fused or two-pass panel path straight into the window's framebuffer). ``rig``, the
    options and ``rig_overrides`` as for :class:`~hrtgl.renderer.Renderer`; the rig is
    resolved here, so a bad one fails before a window opens."""

    fixed = ""

    def __init__(self, scene, display, rig=None, *, method: str = "hrt", fill: str = DEFAULT_FILL,
                 resolve: str = DEFAULT_RESOLVE, panel_pass: str = "auto", meshes=None, **rig_overrides):
        self.scene = scene
        self.display = display
        self.name = scene.name
        self.rig = rig if rig is not None else resolve_rig(scene, display, **rig_overrides)
        self.options = dict(method=method, fill=fill, resolve=resolve, panel_pass=panel_pass, meshes=meshes)
        self.live = self.programs = self.say = None
        self._panel_path = None   # the renderer's last panel path, to say when 'auto' re-picks

    def open(self, ctx, say) -> None:
        self.live = Renderer(self.scene, self.display, self.rig, ctx=ctx, status=lambda line: say(f"player: {line}"),
                             **self.options)
        self.programs = self.live.programs
        self.say = say

    def render_to(self, framebuffer, frame: int) -> None:
        r = self.live
        r.render_to(framebuffer, frame)
        path = r.panel_pass_for()
        if path != self._panel_path and self._panel_path is not None:
            self.say(f"player: panel pass {path} (the cheaper for N {r.rig.views}, "
                     f"{r.rig.view_size[0]}x{r.rig.view_size[1]}, {r.method})")
        self._panel_path = path

    def status(self) -> str:
        r = self.live
        rig = r.rig
        return (f"{r.method}  N {rig.views}  M {rig.refs}  d_h {rig.zero_parallax:.3f}  "
                f"angle {rig.viewing_angle:.1f}  {r.panel_pass_for()}")

    def detail(self) -> str:
        return "trace" if self.live.resolve == "trace" else f"fill {self.live.fill}"

    def close(self) -> None:
        if self.live is not None:
            self.live.close()
            self.live = None


class QuiltSource:
    """The quilts of a :class:`~hrtgl.quilts.QuiltSequence` or
    :class:`~hrtgl.quilts.QuiltVideo`, interleaved live for ``display`` (stage 4's pass,
    :class:`~hrtgl.quilts.QuiltInterleaver`): frame i shows quilt i, looping, each decoded
    and uploaded when it is first shown. Nothing changes live: the quilts fix the views."""

    live = None
    fixed = "playing quilts: the views, the rig, the method and the camera are fixed by the quilt files"

    def __init__(self, sequence, display):
        self.sequence = sequence
        self.display = display
        self.name = sequence.name
        self.quilts = self.programs = None
        self._shown = None        # the quilt in the texture array now

    def open(self, ctx, say) -> None:
        self.quilts = QuiltInterleaver(ctx, self.display)
        self.programs = self.quilts.programs

    def render_to(self, framebuffer, frame: int) -> None:
        index = frame % len(self.sequence)
        if self._shown != index:
            self.quilts.upload(self.sequence.views(index))
            self._shown = index
        self.quilts.render_to(framebuffer)

    def status(self) -> str:
        w, h = self.sequence.view_size
        return f"quilt  N {self.sequence.info.views}  views {w}x{h}"

    def detail(self) -> str:
        n = len(self.sequence)
        return f"{n} quilt{'s' if n != 1 else ''}, looping"

    def close(self) -> None:
        if self.quilts is not None:
            self.quilts.release()
            self.quilts = None
        if self.sequence is not None:
            self.sequence.close()
            self.sequence = None
