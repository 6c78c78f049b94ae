"""Looking Glass calibration (``visual.json``) as a display profile, and converters to and from Eq. 11.

A Looking Glass device stores its calibration as JSON, each value wrapped as
``{"value": x}``: ``pitch`` (lenses per inch across the lens), ``slope``
(pixel rows per pixel of lens shift), ``center`` (phase offset), ``viewCone``
(degrees), ``invView``, ``DPI``, ``screenW``, ``screenH``, ``flipImageX``,
``flipImageY``, ``flipSubp``. Their lenticular shader computes, for screen
coordinates (u, v) and subpixel i = 0, 1, 2 of a pixel::

    pitch' = pitch * screenW / DPI * cos(atan(1 / slope))
    tilt   = screenH / (screenW * slope)      (negated when flipImageX)
    subp   = 1 / (3 * screenW)                (negated when flipImageX)
    z      = fract((u + i * subp + v * tilt) * pitch' - center);  z -> 1 - z when invView
    view   = floor(z * N)

and writes sample i to the red channel (i = 2 when flipSubp), i = 1 to green
and the remaining one to blue. (u, v) is the texture coordinate of a
fullscreen pass: the pixel *centre*, with v = 0 at the *bottom* edge. For
panel pixel x (from the left) and row l (from the top) that is
``u = (x + 0.5) / W`` and ``v = (H - l - 0.5) / H``.

Substituting gives hrtgl's one linear phase per subpixel (hrtgl/viewmap.py)
with the seed's Eq. 11 parameters::

    P      = 3 W / pitch' = 3 DPI / (pitch cos(alpha))   lens period along a row, subpixels
    slant  = 3 tan(alpha) = 3 s / slope                  lens shift per row, subpixels
    offset = o + slant (H - 0.5) - P center              calibration offset, subpixels
    invert = invView

where ``tan(alpha) = 1 / slope``, ``s = -1`` when flipImageX (else 1),
``o = -0.5`` when flipImageX (else 1.5: the centre of a pixel's first
subpixel position plus the half subpixel of the pixel-centre convention),
and the subpixel order within a pixel is BGR when exactly one of
flipImageX and flipSubp is set. So the GPU interleaves a Looking Glass
exactly like any Eq. 11 display, through the same float64-computed tables.
Phases on an exact view boundary follow hrtgl's rule (they count as the
higher view, see viewmap.EPS) rather than whatever float32 rounding gives in
the Looking Glass shader.

flipImageY mirrors the image that views are sampled from, which the
interleave pass does not do: a calibration with flipImageY = 1 is refused.
The view count is not part of a calibration: it defaults to 48 (an 8x6
quilt) and comes from the quilt or ``--views`` otherwise.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from .viewmap import MAX_PANEL, SUBPIXEL_ORDERS, Display
from .errors import HrtglError
from .infile import check_file, read_file

DEFAULT_VIEWS = 48          # an 8x6 quilt; a calibration does not say
DEFAULT_REFS = 4
FIELDS = ("pitch", "slope", "center", "viewCone", "invView", "DPI", "screenW", "screenH",
          "flipImageX", "flipImageY", "flipSubp")
FLAGS = ("invView", "flipImageX", "flipImageY", "flipSubp")


@dataclass(frozen=True)
class Calibration:
    """The values of a visual.json, unwrapped. Flags are bools, sizes ints."""
    pitch: float
    slope: float
    center: float
    viewCone: float
    invView: bool
    DPI: float
    screenW: int
    screenH: int
    flipImageX: bool = False
    flipImageY: bool = False
    flipSubp: bool = False
    serial: str = ""

    def eq11(self) -> dict:
        """The same map as Eq. 11 parameters: period, slant, offset (subpixels), invert, subpixel order."""
        sign = -1.0 if self.flipImageX else 1.0
        alpha = math.atan(1.0 / self.slope)
        period = 3.0 * self.DPI / (self.pitch * math.cos(alpha))
        slant = 3.0 * sign / self.slope
        first = -0.5 if self.flipImageX else 1.5
        base = first + slant * (self.screenH - 0.5)
        order = SUBPIXEL_ORDERS["bgr" if self.flipImageX != self.flipSubp else "rgb"]
        return {"period": period, "slant": slant, "offset": math.fmod(base - period * self.center, period),
                "invert": bool(self.invView), "subpixel_order": order,
                # the phase constant straight from the calibration (no detour through offset)
                "phase_c": math.fmod(base / period - self.center, 1.0)}

    def to_json(self) -> dict:
        data = {"configVersion": "1.0", "serial": self.serial}
        for key in FIELDS:
            value = getattr(self, key)
            data[key] = {"value": float(value)}
        return data


def _field(data: dict, key: str, path) -> float:
    if key not in data:
        raise HrtglError(f"{path}: Looking Glass calibration: '{key}' is missing "
                         f"(needs {', '.join(FIELDS)}, each as {{\"value\": number}})")
    entry = data[key]
    if not isinstance(entry, dict) or "value" not in entry:
        raise HrtglError(f"{path}: Looking Glass calibration: '{key}' = {json.dumps(entry)}: "
                         "must be an object {\"value\": number}")
    value = entry["value"]
    if isinstance(value, bool):
        value = float(value)
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise HrtglError(f"{path}: Looking Glass calibration: '{key}' value {json.dumps(value)}: "
                         "must be a finite number")
    return float(value)


def _bad(path, key, value, allowed):
    raise HrtglError(f"{path}: Looking Glass calibration: '{key}' value {value:g}: {allowed}")


def parse_calibration(data, path="visual.json") -> Calibration:
    """Validate a decoded visual.json (extra fields are ignored)."""
    if not isinstance(data, dict):
        raise HrtglError(f"{path}: Looking Glass calibration must be a JSON object, got {type(data).__name__}")
    v = {key: _field(data, key, path) for key in FIELDS}
    for key in FLAGS:
        if v[key] not in (0.0, 1.0):
            _bad(path, key, v[key], "must be 0 or 1")
    for key in ("screenW", "screenH"):
        if v[key] != int(v[key]) or not 1 <= v[key] <= MAX_PANEL:
            _bad(path, key, v[key], f"must be a whole number of pixels in 1..{MAX_PANEL}")
    if v["DPI"] <= 0:
        _bad(path, "DPI", v["DPI"], "must be > 0")
    if v["pitch"] <= 0:
        _bad(path, "pitch", v["pitch"], "must be > 0 (lenses per inch)")
    if v["slope"] == 0:
        _bad(path, "slope", v["slope"], "must not be 0 (pixel rows per pixel of lens shift)")
    if not 0 < v["viewCone"] < 180:
        _bad(path, "viewCone", v["viewCone"], "must be in (0, 180) degrees")
    if v["flipImageY"] == 1.0:
        _bad(path, "flipImageY", 1.0, "a vertically mirrored image is not supported (the interleave pass "
                                       "samples views upright); use 0")
    serial = data.get("serial", "")
    cal = Calibration(pitch=v["pitch"], slope=v["slope"], center=v["center"], viewCone=v["viewCone"],
                      invView=v["invView"] == 1.0, DPI=v["DPI"], screenW=int(v["screenW"]),
                      screenH=int(v["screenH"]), flipImageX=v["flipImageX"] == 1.0,
                      flipImageY=False, flipSubp=v["flipSubp"] == 1.0,
                      serial=serial if isinstance(serial, str) else str(serial))
    eq = cal.eq11()
    if abs(eq["slant"]) >= eq["period"]:
        raise HrtglError(f"{path}: Looking Glass calibration: slope {cal.slope:g} with pitch {cal.pitch:g} "
                         f"gives a lens shift per row ({eq['slant']:g} subpixels) not smaller than the lens "
                         f"period ({eq['period']:g} subpixels)")
    return cal


def read_calibration(path) -> Calibration:
    path = Path(path)
    check_file(path, "Looking Glass calibration")
    try:
        text = read_file(path, "Looking Glass calibration").decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise HrtglError(f"{path}: Looking Glass calibration is not UTF-8 text ({exc.reason})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise HrtglError(f"{path}: Looking Glass calibration is not valid JSON: {exc.msg} "
                         f"(line {exc.lineno}, column {exc.colno})") from None
    return parse_calibration(data, path)


def default_view_size(width: int, height: int) -> tuple[int, int]:
    """A quarter of the panel each way (the panel's aspect, like Looking Glass quilt tiles)."""
    return (max(16, round(width / 4)), max(16, round(height / 4)))


def display_from_calibration(cal: Calibration, name: str = "lookingglass", source: str = "",
                             views: int = DEFAULT_VIEWS, view_size=None, refs: int = DEFAULT_REFS) -> Display:
    """The calibration as a Display (Eq. 11 fields and the linear phase both filled in)."""
    eq = cal.eq11()
    size = tuple(view_size) if view_size is not None else default_view_size(cal.screenW, cal.screenH)
    return Display(name=name, width=cal.screenW, height=cal.screenH, pixel_pitch_mm=25.4 / cal.DPI,
                   period=eq["period"], slant=eq["slant"], offset=eq["offset"], invert=eq["invert"],
                   views=views, viewing_angle=cal.viewCone, view_size=(int(size[0]), int(size[1])),
                   refs=refs, phase_a=1.0 / eq["period"], phase_b=-eq["slant"] / eq["period"],
                   phase_c=eq["phase_c"], source=source, subpixel_order=eq["subpixel_order"])


def load_visual_json(path) -> Display:
    """A Looking Glass visual.json as a display profile (load_display dispatches .json files here)."""
    path = Path(path)
    cal = read_calibration(path)
    name = f"lookingglass-{cal.serial}" if cal.serial else path.stem
    return display_from_calibration(cal, name=name, source=str(path))


def calibration_from_display(display: Display, serial: str = "") -> Calibration:
    """An Eq. 11 display as a Looking Glass calibration with the identical subpixel map
    (flipImageX = 0; a BGR panel becomes flipSubp = 1)."""
    if display.slant == 0:
        raise HrtglError(f"display '{display.name}': vertical lenses (slant 0) have no Looking Glass form "
                         "(slope = 3 / slant)")
    if display.subpixel_order not in SUBPIXEL_ORDERS.values():
        raise HrtglError(f"display '{display.name}': subpixel order {display.subpixel_order} has no "
                         "Looking Glass form (RGB or BGR only)")
    period, slant, h = display.period, display.slant, display.height
    alpha = math.atan(slant / 3.0)
    dpi = 25.4 / display.pixel_pitch_mm
    center = math.fmod((1.5 + slant * (h - 0.5) - display.offset) / period, 1.0)
    return Calibration(pitch=3.0 * dpi / (period * math.cos(alpha)), slope=3.0 / slant, center=center,
                       viewCone=display.viewing_angle, invView=display.invert, DPI=dpi,
                       screenW=display.width, screenH=display.height, flipImageX=False, flipImageY=False,
                       flipSubp=display.subpixel_order == SUBPIXEL_ORDERS["bgr"],
                       serial=serial or display.name)


def write_visual_json(path, cal: Calibration, force: bool = False) -> None:
    from .output import refuse_overwrite, write_json
    refuse_overwrite([path], force)
    write_json(Path(path), cal.to_json())


def eq11_toml(display: Display) -> str:
    """A display profile TOML with Eq. 11 parameters (the Looking Glass -> Eq. 11 direction)."""
    order = next(k for k, v in SUBPIXEL_ORDERS.items() if v == display.subpixel_order)
    w, h = display.view_size
    return (f'name = "{display.name}"\n'
            f'description = "Eq. 11 form of {display.source or display.name}"\n\n'
            f"[panel]\nwidth = {display.width}\nheight = {display.height}\n"
            f"pixel_pitch_mm = {display.pixel_pitch_mm!r}\nsubpixel_order = \"{order}\"\n\n"
            f"[lens]\nperiod_subpixels = {display.period!r}\nslant_subpixels_per_row = {display.slant!r}\n"
            f"offset_subpixels = {display.offset!r}\ninvert = {str(display.invert).lower()}\n\n"
            f"[views]\ncount = {display.views}\nviewing_angle = {display.viewing_angle!r}\n"
            f"view_size = [{w}, {h}]\nrefs = {display.refs}\n")
