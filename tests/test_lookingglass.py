"""Looking Glass calibrations: their shader's map, the Eq. 11 form, the GPU pass, converters, errors."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from hrtgl.display import load_display
from hrtgl.viewmap import EPS
from hrtgl.errors import HrtglError
from hrtgl.lookingglass import (Calibration, calibration_from_display, display_from_calibration, eq11_toml,
                                load_visual_json, parse_calibration, write_visual_json)
from helpers import eq11_reference, profile, render_map


def lg_reference(cal: Calibration, n_views: int) -> np.ndarray:
    """The Looking Glass lenticular shader, written out literally in float64 from its published
    values: uv at pixel centres with v = 0 at the bottom, sample i -> red (ri), green, blue (bi).
    Returns (rows from the top, 3 * width) view indices in R, G, B order per pixel."""
    W, H = cal.screenW, cal.screenH
    pitch = cal.pitch * W / cal.DPI * math.cos(math.atan(1.0 / cal.slope))
    tilt = H / (W * cal.slope)
    subp = 1.0 / (3.0 * W)
    if cal.flipImageX:
        tilt, subp = -tilt, -subp
    ri, bi = (2, 0) if cal.flipSubp else (0, 2)
    x = np.arange(W, dtype=np.float64)[None, :]
    y_gl = np.arange(H, dtype=np.float64)[:, None]          # GL row, 0 at the bottom
    u, v = (x + 0.5) / W, (y_gl + 0.5) / H
    out = np.zeros((H, W, 3), np.int64)
    for channel, i in enumerate((ri, 1, bi)):
        z = np.mod((u + i * subp + v * tilt) * pitch - cal.center, 1.0)
        if cal.invView:
            z = 1.0 - z
        out[..., channel] = np.mod(np.floor(z * n_views + EPS), n_views)
    return out[::-1].reshape(H, 3 * W)                      # rows from the top


def eq11_with_order(d, n):
    """Eq. 11 with k the subpixel's position (BGR panels: blue at 3x, red at 3x + 2)."""
    ref = eq11_reference(d.width, d.height, n, d.period, d.slant, d.offset, d.invert)
    if d.subpixel_order == (0, 1, 2):
        return ref
    return ref.reshape(d.height, d.width, 3)[..., list(d.subpixel_order)].reshape(d.height, 3 * d.width)


CALS = [
    # (pitch, slope, center, invView, DPI, W, H, flipImageX, flipSubp), views
    ((49.96, 5.5025, 0.1435, True, 338.0, 48, 30, False, False), 45),
    ((52.43, -7.0825, 0.2917, True, 324.0, 40, 56, False, False), 48),
    ((47.58, 6.11, 0.73, False, 283.0, 52, 28, True, False), 32),
    ((50.10, -5.87, 0.05, True, 300.0, 44, 36, False, True), 45),
    ((51.20, 6.70, 0.61, False, 310.0, 36, 40, True, True), 16),
]


def make_cal(values):
    pitch, slope, center, inv, dpi, w, h, fx, fs = values
    return Calibration(pitch=pitch, slope=slope, center=center, viewCone=40.0, invView=inv, DPI=dpi,
                       screenW=w, screenH=h, flipImageX=fx, flipSubp=fs)


@pytest.mark.parametrize("values,n", CALS)
def test_linear_phase_matches_lg_shader(values, n):
    cal = make_cal(values)
    d = display_from_calibration(cal, views=n, view_size=(32, 24))
    assert np.array_equal(d.view_map(n), lg_reference(cal, n))


@pytest.mark.parametrize("values,n", CALS)
def test_eq11_form_matches_lg_shader(values, n):
    """The Eq. 11 parameters (P, slant, offset, invert, subpixel order) the docs give, evaluated by
    the independent Eq. 11 reference, are the same map as the Looking Glass shader."""
    cal = make_cal(values)
    d = display_from_calibration(cal, views=n, view_size=(32, 24))
    alpha = math.atan(1.0 / cal.slope)
    assert math.isclose(d.period, 3 * cal.DPI / (cal.pitch * math.cos(alpha)))
    assert math.isclose(d.slant, (-3.0 if cal.flipImageX else 3.0) / cal.slope)
    assert d.subpixel_order == ((2, 1, 0) if cal.flipImageX != cal.flipSubp else (0, 1, 2))
    assert np.array_equal(eq11_with_order(d, n), lg_reference(cal, n))


@pytest.mark.parametrize("values,n", [CALS[0], CALS[2], CALS[3]])
def test_gpu_interleave_lg(ctx, values, n):
    cal = make_cal(values)
    d = display_from_calibration(cal, views=n, view_size=(32, 24))
    assert np.array_equal(render_map(ctx, d, n), lg_reference(cal, n))


@pytest.mark.parametrize("period,slant,offset,invert,order,n", [
    (4.0, 0.25, 0.0, False, "rgb", 16), (10.0, 0.1, 0.0, False, "rgb", 100), (4.6, 0.37, 1.3, True, "rgb", 9),
    (7.25, -0.5, 2.0, False, "bgr", 24), (18.7, -0.42, -3.3, True, "bgr", 48)])
def test_eq11_to_lg_identical_map(tmp_path, period, slant, offset, invert, order, n):
    d = profile(tmp_path, period, slant, offset, invert, w=60, h=33, views=n)
    if order == "bgr":
        text = (tmp_path / "p.toml").read_text().replace("[lens]", 'subpixel_order = "bgr"\n[lens]')
        (tmp_path / "p.toml").write_text(text)
        d = load_display(tmp_path / "p.toml")
    cal = calibration_from_display(d)
    # through the file format too
    write_visual_json(tmp_path / "visual.json", cal)
    back = load_visual_json(tmp_path / "visual.json")
    assert np.array_equal(back.view_map(n), d.view_map(n))
    assert np.array_equal(lg_reference(cal, n), d.view_map(n))
    assert math.isclose(back.period, d.period, rel_tol=1e-12)
    assert math.isclose(back.slant, d.slant, rel_tol=1e-12)


def test_builtin_profiles_to_lg_and_back():
    for name in ("test-small", "seed-8k"):
        d = load_display(name)
        back = display_from_calibration(calibration_from_display(d), views=d.views)
        rows = np.arange(0, min(d.height, 64))
        assert np.array_equal(back.view_map(d.views, rows), d.view_map(d.views, rows))


@pytest.mark.parametrize("values,n", CALS)
def test_lg_to_eq11_toml_identical_map(tmp_path, values, n):
    cal = make_cal(values)
    d = display_from_calibration(cal, views=n, view_size=(32, 24))
    path = tmp_path / "eq11.toml"
    path.write_text(eq11_toml(d))
    back = load_display(path)
    assert back.subpixel_order == d.subpixel_order
    assert np.array_equal(back.view_map(n), lg_reference(cal, n))


def test_example_calibration():
    d = load_display("lookingglass-example")
    assert (d.width, d.height, d.views, d.viewing_angle) == (1536, 2048, 48, 40.0)
    assert d.view_size == (384, 512) and d.invert
    d.check_views(48)
    cal = make_cal((52.4318, -7.0825, 0.2917, True, 324.0, 1536, 2048, False, False))
    rows = np.arange(0, 2048, 97)
    assert np.array_equal(d.view_map(48, rows), lg_reference(cal, 48)[rows])


def _json(tmp_path, data, name="visual.json"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def test_calibration_errors(tmp_path):
    good = json.loads(Path(load_display("lookingglass-example").source).read_text())
    assert load_visual_json(_json(tmp_path, good)).width == 1536        # extra fields are tolerated
    cases = [
        ({k: v for k, v in good.items() if k != "slope"}, "'slope' is missing"),
        ({**good, "pitch": 52.4}, r"'pitch' = 52.4: must be an object \{\"value\": number\}"),
        ({**good, "DPI": {"value": "324"}}, "'DPI' value \"324\": must be a finite number"),
        ({**good, "screenW": {"value": 1536.5}}, "'screenW' value 1536.5: must be a whole number"),
        ({**good, "invView": {"value": 2}}, "'invView' value 2: must be 0 or 1"),
        ({**good, "slope": {"value": 0}}, "'slope' value 0: must not be 0"),
        ({**good, "viewCone": {"value": 0}}, r"'viewCone' value 0: must be in \(0, 180\)"),
        ({**good, "flipImageY": {"value": 1}}, "'flipImageY' value 1: a vertically mirrored image is not supported"),
        ({**good, "pitch": {"value": 400.0}, "slope": {"value": 0.5}}, "not smaller than the lens period"),
        ([1, 2], "must be a JSON object, got list"),
    ]
    for data, match in cases:
        with pytest.raises(HrtglError, match=match):
            load_visual_json(_json(tmp_path, data))
    with pytest.raises(HrtglError, match=r"not valid JSON: .*line 1"):
        load_visual_json(_json(tmp_path, "{pitch: 1"))
    with pytest.raises(HrtglError, match="calibration file not found"):
        load_display(tmp_path / "none.json")
    with pytest.raises(HrtglError, match="vertical lenses"):
        calibration_from_display(profile(tmp_path, period=10.0, slant=0.0))
    with pytest.raises(HrtglError, match="exists; use --force"):
        write_visual_json(_json(tmp_path, good), parse_calibration(good))
