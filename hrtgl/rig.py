"""The rig (N views, M references, the zero-parallax distance d_h, the camera spacing or
the viewing angle of Eq. 2, the view size) and the one table of its limits.

A :class:`Rig` validates itself where it is made, against the limits below, with a
one-line HrtglError; nothing downstream checks it again. :func:`resolve_rig` makes one
from a scene, a display profile and the command line's values. The scene's [rig], the
display's [views], the command line and the player read their bounds from this table,
so an input is refused with its own file, key or flag named, by the same numbers.
"""
from __future__ import annotations

import math
from dataclasses import InitVar, dataclass, fields, replace

import numpy as np

from .errors import HrtglError

# ----------------------------------------------------------------- the limits
MAX_VIEWS = 2048          # one texture-array layer a view: GL_MAX_ARRAY_TEXTURE_LAYERS (llvmpipe, common GPUs)
MAX_REFS = 64
MIN_VIEW_SIDE = 16        # pixels, each side of a view
MAX_TEXTURE_SIDE = 16384  # llvmpipe's (and most GPUs') largest texture / framebuffer side: views and panels
MAX_ANGLE = 180.0         # the viewing angle lies in [0, MAX_ANGLE) degrees
MAX_TEXTURE_BYTES = 2 ** 31   # llvmpipe's per-texture limit
# |world| <= 1e15 keeps every product the shaders form finite in float32 (squared lengths
# below 3e38): object coordinates, the cameras' offsets, and the zero-parallax distance.
# d_h is not capped at the camera's far plane: a zero-parallax plane beyond it is a valid rig
# (everything then lies in front of the screen; sweeps.zero_parallax_values walks d_h to
# 1000x the scene depth), so the player's d_h keys stop at this bound too.
MAX_COORDINATE = 1e15
FILLS = ("linear", "background")   # the row fill (Eq. 5): interpolate, or prefer the background side
RESOLVES = ("fill", "trace")       # the dense pixels no reference sample stands for: filled, or traced
DEFAULT_FILL = "linear"
DEFAULT_RESOLVE = "trace"
DEFAULT_FREE_SPACE = None         # HRT's free-space test: None = with --resolve trace only (free_space_for)


def free_space_for(free_space: bool | None, resolve: str) -> bool:
    """Whether HRT runs the free-space test of background samples: as asked, else with
    --resolve trace (it turns unproven background into holes, which the trace resolves
    exactly; the row fill would fill them from the neighbours, worse than the background
    they replace: knot 40.8 -> 38.0 dB mean, measured)."""
    return bool(free_space) if free_space is not None else resolve == "trace"


def spacing_from_angle(angle_deg: float, zero_parallax: float, views: int) -> float:
    """Eq. 2: d = 2 d_h tan(theta/2) / (N-1) for odd N, / N for even N; 0 for N = 1."""
    if views <= 1:
        return 0.0
    div = views - 1 if views % 2 else views
    return 2.0 * zero_parallax * math.tan(math.radians(angle_deg) / 2.0) / div


def angle_from_spacing(spacing: float, zero_parallax: float, views: int) -> float:
    """Inverse of Eq. 2, in degrees."""
    if views <= 1:
        return 0.0
    div = views - 1 if views % 2 else views
    return math.degrees(2.0 * math.atan(spacing * div / (2.0 * zero_parallax)))


def reference_indices(views: int, refs: int) -> tuple[int, ...]:
    """M reference cameras spread evenly over the array, first and last included."""
    if refs == 1:
        return ((views - 1) // 2,)
    return tuple(int(round(i * (views - 1) / (refs - 1))) for i in range(refs))


def check_zero_parallax(zero_parallax: float, near: float | None) -> None:
    """The zero-parallax plane lies beyond the camera's near plane (beyond 0 when unknown)."""
    if near is None:
        if not (math.isfinite(zero_parallax) and zero_parallax > 0.0):
            raise HrtglError(f"zero_parallax = {zero_parallax:g}: must be greater than 0")
    elif not (math.isfinite(zero_parallax) and zero_parallax > near):
        raise HrtglError(f"zero_parallax = {zero_parallax:g}: must be greater than the near plane ({near:g})")


@dataclass(frozen=True)
class Rig:
    """A fully resolved rig. Distances in scene units, angle in degrees, size in pixels.

    Give ``spacing`` or ``viewing_angle`` as None and it follows from the other (Eq. 2);
    with both given they are taken as they are. ``near``, the camera's near plane, when
    known: the zero-parallax distance must lie beyond it (:func:`check_zero_parallax`).
    ``display``, when known: its lens must give every view some subpixels
    (Display.check_views). The rig remembers both, so that a Renderer meeting it with the
    same camera and display checks neither again (:meth:`checked_for`)."""
    views: int
    refs: int
    zero_parallax: float
    spacing: float | None
    viewing_angle: float | None
    view_size: tuple[int, int]
    near: InitVar[float | None] = None
    display: InitVar[object] = None

    def __post_init__(self, near, display):
        n, m, d_h = self.views, self.refs, self.zero_parallax
        if not 1 <= n <= MAX_VIEWS:
            raise HrtglError(f"views = {n}: must be in 1..{MAX_VIEWS} (the GL texture-array layer limit)")
        if not 1 <= m <= min(n, MAX_REFS):
            raise HrtglError(f"refs = {m}: must be in 1..{min(n, MAX_REFS)} (at most views = {n})")
        check_zero_parallax(d_h, near)
        w, h = self.view_size
        if not (MIN_VIEW_SIDE <= w <= MAX_TEXTURE_SIDE and MIN_VIEW_SIDE <= h <= MAX_TEXTURE_SIDE):
            raise HrtglError(f"view size {w}x{h}: each side must be in {MIN_VIEW_SIDE}..{MAX_TEXTURE_SIDE}")
        if self.spacing is None and self.viewing_angle is None:
            raise HrtglError("a rig needs its camera spacing or its viewing angle")
        if self.viewing_angle is None:
            if not (math.isfinite(self.spacing) and self.spacing >= 0):
                raise HrtglError(f"spacing = {self.spacing:g}: must be >= 0")
            object.__setattr__(self, "viewing_angle", angle_from_spacing(self.spacing, d_h, n))
        elif self.spacing is None:
            object.__setattr__(self, "spacing", spacing_from_angle(self.viewing_angle, d_h, n))
        angle, spacing = self.viewing_angle, self.spacing
        if not (math.isfinite(angle) and 0.0 <= angle < MAX_ANGLE):
            raise HrtglError(f"viewing_angle = {angle:g}: must be in [0, {MAX_ANGLE:g}) degrees")
        extent = (n - 1) / 2.0 * spacing
        if not (math.isfinite(spacing) and spacing >= 0.0 and extent <= MAX_COORDINATE and d_h <= MAX_COORDINATE):
            raise HrtglError(f"spacing = {spacing:g}, zero_parallax = {d_h:g}: cameras must stay "
                             f"within {MAX_COORDINATE:g} of the centre camera (spacing >= 0)")
        layer_bytes = w * h * 4
        if n * layer_bytes > MAX_TEXTURE_BYTES:
            raise HrtglError(f"views = {n} at {w}x{h}: a 4-byte-per-pixel view array would exceed the "
                             f"2 GiB texture limit; at most {MAX_TEXTURE_BYTES // layer_bytes} views at this size")
        if display is not None:
            display.check_views(n)
        # what it was checked against (not fields: equality, as_dict and asdict leave them out)
        object.__setattr__(self, "_near", near)
        object.__setattr__(self, "_display", display)

    @property
    def ref_views(self) -> tuple[int, ...]:
        return reference_indices(self.views, self.refs)

    def checked_for(self, near: float, display) -> "Rig":
        """This rig, met with a camera's near plane and a display: itself when it was made
        for them, else a copy checked against them as it is made."""
        if self._near == near and self._display == display:
            return self
        return replace(self, near=near, display=display)

    def with_changes(self, near: float | None = None, display=None, **changes) -> "Rig":
        """A copy with some values changed, validated (against ``near`` and ``display`` when
        given); angle and spacing stay consistent (the spacing follows the angle unless only
        the spacing changes)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        values["viewing_angle" if "spacing" in changes and "viewing_angle" not in changes else "spacing"] = None
        return Rig(**values, near=near, display=display)

    def as_dict(self, ref_views: bool = False) -> dict:
        """The rig as JSON values (render.json, batch.json, the bench), ``ref_views`` included when asked."""
        out = {"views": self.views, "refs": self.refs}
        if ref_views:
            out["ref_views"] = list(self.ref_views)
        out.update(zero_parallax=self.zero_parallax, viewing_angle=self.viewing_angle, spacing=self.spacing,
                   view_size=list(self.view_size))
        return out


def resolve_rig(scene, display, views=None, refs=None, zero_parallax=None,
                viewing_angle=None, spacing=None, view_size=None) -> Rig:
    """The rig of ``scene`` on ``display``, checked against the camera's near plane and the
    display's lens. Precedence: explicit arguments (the CLI) > the scene's [rig] > the display
    profile; d_h defaults to the camera's distance to its target."""
    spec = scene.rig
    cam = scene.camera

    def pick(arg, from_scene, from_display):
        return arg if arg is not None else (from_scene if from_scene is not None else from_display)

    d_h = pick(zero_parallax, spec.zero_parallax, None)
    if d_h is None:
        d_h = float(np.linalg.norm(np.subtract(cam.target, cam.position)))
    if spacing is None and viewing_angle is None and spec.spacing is not None:
        spacing = spec.spacing
    angle = None if spacing is not None else float(pick(viewing_angle, spec.viewing_angle, display.viewing_angle))
    size = tuple(pick(view_size, spec.view_size, display.view_size))
    return Rig(views=int(pick(views, spec.views, display.views)), refs=int(pick(refs, spec.refs, display.refs)),
               zero_parallax=float(d_h), spacing=None if spacing is None else float(spacing), viewing_angle=angle,
               view_size=(int(size[0]), int(size[1])), near=cam.near, display=display)
