"""The Display (a panel and its lens sheet) and its subpixel-to-view map (paper Eq. 11).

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

Profiles are read by hrtgl/display.py (TOML, and Looking Glass visual.json
through hrtgl/lookingglass.py); this module reads nothing, so both can use it.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import HrtglError
from .rig import MAX_TEXTURE_SIDE

EPS = 1e-4  # in views; see module docstring
MAX_PANEL = MAX_TEXTURE_SIDE   # a panel's width and height, pixels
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

    def view_map(self, n_views: int, rows=None, columns=None) -> np.ndarray:
        """(rows, 3*width) int view index per subpixel, computed like the GPU does (tables);
        ``rows`` (from the top) and ``columns`` (subpixel columns) select some of them."""
        col, row = self.phase_tables()
        if rows is not None:
            row = row[rows]
        if columns is not None:
            col = col[columns]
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
