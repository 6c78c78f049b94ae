"""Display profiles (TOML) and the subpixel-to-view map of paper Eq. 11.

Every supported lens model reduces to one linear phase per subpixel:

    phase(k, l) = frac(a * k + b * l + c)      k: subpixel column, l: row from the top
    view(k, l)  = floor(phase * N + EPS) mod N  (phase -> 1 - phase when inverted)

For Eq. 11, ``a = 1 / P``, ``b = -3 tan(alpha) / P``, ``c = offset / P``.
On a BGR panel (``subpixel_order``) k is the subpixel's position, so the
blue channel of pixel x takes the phase of column 3x and red that of 3x + 2.
Looking Glass calibrations (hrtgl/lookingglass.py) reduce to the same form.
The GPU receives the column term ``frac(a k + c)`` and the row term
``frac(b l)`` as float32 tables computed here in float64, so a subpixel's
view is exact even on a 23040-subpixel-wide panel. ``EPS`` decides phases
that fall exactly on a view boundary (they do on well-chosen panels): they
count as the higher view whatever the rounding.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import HrtglError
from .tomlread import Table, load_toml

EPS = 1e-4  # in views; see module docstring
MAX_PANEL = 16384  # llvmpipe's (and most GPUs') largest texture / framebuffer side
# [panel] subpixel_order: where the R, G, B subpixels of a pixel sit, left to right
SUBPIXEL_ORDERS = {"rgb": (0, 1, 2), "bgr": (2, 1, 0)}


@dataclass(frozen=True)
class Display:
    """A panel and its lens sheet. Lengths in mm, period and offsets in subpixels."""
    name: str
    width: int
    height: int
    pixel_pitch_mm: float
    period: float          # P, lens period along a row, in subpixels
    slant: float           # 3 tan(alpha): lens shift per row, in subpixels
    offset: float          # calibration offset, in subpixels
    invert: bool           # view order reversed (phase -> 1 - phase)
    views: int             # N_tot, the default number of views
    viewing_angle: float   # degrees, the default rig angle
    view_size: tuple[int, int]
    refs: int
    phase_a: float = 0.0
    phase_b: float = 0.0
    phase_c: float = 0.0
    source: str = ""
    subpixel_order: tuple[int, int, int] = (0, 1, 2)  # position of R, G, B in the pixel: RGB stripe, or (2, 1, 0) BGR

    @property
    def size(self) -> tuple[int, int]:
        return (self.width, self.height)

    def phase_tables(self) -> tuple[np.ndarray, np.ndarray]:
        """(column term over 3*width subpixels, row term over height rows), float64 in [0, 1)."""
        k = np.arange(3 * self.width, dtype=np.int64)
        k = (k - k % 3 + np.asarray(self.subpixel_order, dtype=np.int64)[k % 3]).astype(np.float64)
        l = np.arange(self.height, dtype=np.float64)
        col = np.mod(self.phase_a * k + self.phase_c, 1.0)
        row = np.mod(self.phase_b * l, 1.0)
        return col, row

    def view_map(self, n_views: int, rows=None) -> np.ndarray:
        """(rows, 3*width) int view index per subpixel, computed like the GPU does (tables)."""
        col, row = self.phase_tables()
        if rows is not None:
            row = row[rows]
        phase = np.mod(col[None, :].astype(np.float32) + row[:, None].astype(np.float32), np.float32(1.0))
        return phase_to_view(phase.astype(np.float64), n_views, self.invert)

    def check_views(self, n_views: int) -> None:
        """Raise if the lens leaves some of the N views without any subpixel."""
        rows = np.arange(min(self.height, 512))
        used = np.bincount(self.view_map(n_views, rows)[:, : 3 * min(self.width, 2048)].ravel(),
                           minlength=n_views)
        missing = np.flatnonzero(used == 0)
        if missing.size:
            raise HrtglError(
                f"{self.source + ': ' if self.source else ''}display '{self.name}': lens period {self.period:g} and slant {self.slant:g} "
                f"leave {missing.size} of {n_views} views without subpixels (e.g. view {missing[0]}); "
                "choose a slant and period whose phases reach every view")


def phase_to_view(phase: np.ndarray, n_views: int, invert: bool) -> np.ndarray:
    if invert:
        phase = 1.0 - phase
    return np.mod(np.floor(phase * n_views + EPS).astype(np.int64), n_views)


def builtin_profiles() -> dict[str, Path]:
    base = Path(str(resources.files("hrtgl.displays")))
    return {p.stem: p for p in sorted(base.glob("*.toml")) + sorted(base.glob("*.json"))}


def load_display(name_or_path) -> Display:
    """Load a display profile by built-in name (e.g. 'seed-8k') or TOML path."""
    text = str(name_or_path)
    profiles = builtin_profiles()
    if text in profiles:
        path = profiles[text]
    else:
        path = Path(text)
        if not path.exists() and path.suffix == "":
            raise HrtglError(f"unknown display profile '{text}' (built-in: {', '.join(profiles)}; "
                             "or a .toml path, or a Looking Glass visual.json)")
    if path.suffix.lower() == ".json":
        from .lookingglass import load_visual_json  # Looking Glass calibration
        return load_visual_json(path)
    return _parse(Table(load_toml(path, "display profile"), path), path)


def _parse(top: Table, path: Path) -> Display:
    name = top.string("name", default=path.stem)
    top.string("description", default="")
    panel = top.table("panel", required=True)
    width = panel.integer("width", required=True, lo=1, hi=MAX_PANEL)
    height = panel.integer("height", required=True, lo=1, hi=MAX_PANEL)
    pitch = panel.number("pixel_pitch_mm", 0.1, lo=0.0, lo_open=True)
    order = SUBPIXEL_ORDERS[panel.string("subpixel_order", "rgb", choices=set(SUBPIXEL_ORDERS))]
    panel.finish()

    lens = top.table("lens", required=True)
    period = lens.number("period_subpixels", lo=0.0, lo_open=True)
    lens_pitch = lens.number("lens_pitch_mm", lo=0.0, lo_open=True)
    distance = lens.number("viewing_distance_mm", lo=0.0, lo_open=True)
    focal = lens.number("focal_length_mm", lo=0.0, lo_open=True)
    slant = lens.number("slant_subpixels_per_row")
    slant_deg = lens.number("slant_deg", lo=-60.0, hi=60.0)
    offset = lens.number("offset_subpixels", 0.0)
    invert = lens.boolean("invert", False)
    lens.finish()
    if slant is not None and slant_deg is not None:
        lens.fail("slant_deg", "give either slant_deg or slant_subpixels_per_row, not both")
    if slant is None:
        slant = 3.0 * math.tan(math.radians(slant_deg or 0.0))
    alpha = math.atan(slant / 3.0)
    if period is None:
        if None in (lens_pitch, distance, focal):
            lens.fail("period_subpixels", "give period_subpixels, or lens_pitch_mm with "
                                          "viewing_distance_mm and focal_length_mm")
        m = distance / focal
        period = (m + 1.0) * lens_pitch / (m * (pitch / 3.0) * math.cos(alpha))
        if not 0.0 < period < 1e6:
            lens.fail("lens_pitch_mm", f"gives a lens period of {period:g} subpixels, outside (0, 1e6)")
    elif lens_pitch is not None:
        lens.fail("lens_pitch_mm", "give either period_subpixels or the lens optics, not both")
    if abs(slant) >= period:
        lens.fail("slant_subpixels_per_row", f"lens shift per row must be smaller than the period ({period:g})")

    views = top.table("views", required=True)
    count = views.integer("count", required=True, lo=1, hi=2048)
    angle = views.number("viewing_angle", lo=0.0, hi=180.0, lo_open=True, hi_open=True)
    spacing = views.number("spacing_mm", lo=0.0, lo_open=True)
    dist = views.number("distance_mm", lo=0.0, lo_open=True)
    size = views.raw("view_size", [1024, 768])
    refs = views.integer("refs", 4, lo=1, hi=64)
    views.finish()
    if (not isinstance(size, list) or len(size) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and 16 <= v <= 16384 for v in size)):
        views.fail("view_size", "must be [width, height], integers in 16..16384")
    if angle is None:
        if spacing is None or dist is None:
            views.fail("viewing_angle", "give viewing_angle, or spacing_mm with distance_mm")
        from .cameras import angle_from_spacing
        angle = angle_from_spacing(spacing, dist, count)
    elif spacing is not None:
        views.fail("spacing_mm", "give either viewing_angle or spacing_mm, not both")
    top.finish()
    return Display(name=name, width=width, height=height, pixel_pitch_mm=pitch, period=period,
                   slant=slant, offset=offset, invert=invert, views=count, viewing_angle=angle,
                   view_size=(int(size[0]), int(size[1])), refs=refs,
                   phase_a=1.0 / period, phase_b=-slant / period, phase_c=offset / period,
                   source=str(path), subpixel_order=order)
