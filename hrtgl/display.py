"""Display profiles: TOML files (Eq. 11 parameters or lens optics) and Looking Glass
calibrations (visual.json, hrtgl/lookingglass.py), loaded into a :class:`Display`
(hrtgl/viewmap.py: the panel, its lens sheet and the subpixel-to-view map of Eq. 11).
"""
from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

from .errors import HrtglError
from .lookingglass import load_visual_json
from .tomlread import Table, load_toml
from .rig import MAX_ANGLE, MAX_REFS, MAX_TEXTURE_SIDE, MAX_VIEWS, MIN_VIEW_SIDE, angle_from_spacing
from .viewmap import MAX_PANEL, SUBPIXEL_ORDERS, Display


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
        return load_visual_json(path)   # a Looking Glass calibration
    return display_from_dict(load_toml(path, "display profile"), path)


def display_from_dict(data: dict, path) -> Display:
    """Validate a display profile's tables (as a TOML profile parses to) into a Display, as
    load_display does; ``path`` names the profile in errors and gives the default name."""
    path = Path(path)
    top = Table(data, path)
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
    count = views.integer("count", required=True, lo=1, hi=MAX_VIEWS)
    angle = views.number("viewing_angle", lo=0.0, hi=MAX_ANGLE, lo_open=True, hi_open=True)
    spacing = views.number("spacing_mm", lo=0.0, lo_open=True)
    dist = views.number("distance_mm", lo=0.0, lo_open=True)
    size = views.raw("view_size", [1024, 768])
    refs = views.integer("refs", 4, lo=1, hi=MAX_REFS)
    views.finish()
    if (not isinstance(size, list) or len(size) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and MIN_VIEW_SIDE <= v <= MAX_TEXTURE_SIDE
                       for v in size)):
        views.fail("view_size", f"must be [width, height], integers in {MIN_VIEW_SIDE}..{MAX_TEXTURE_SIDE}")
    if angle is None:
        if spacing is None or dist is None:
            views.fail("viewing_angle", "give viewing_angle, or spacing_mm with distance_mm")
        angle = angle_from_spacing(spacing, dist, count)
    elif spacing is not None:
        views.fail("spacing_mm", "give either viewing_angle or spacing_mm, not both")
    top.finish()
    return Display(name=name, width=width, height=height, pixel_pitch_mm=pitch, period=period,
                   slant=slant, offset=offset, invert=invert, views=count, viewing_angle=angle,
                   view_size=(int(size[0]), int(size[1])), refs=refs,
                   phase_a=1.0 / period, phase_b=-slant / period, phase_c=offset / period,
                   source=str(path), subpixel_order=order)
