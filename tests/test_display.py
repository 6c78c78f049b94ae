"""Eq. 11 subpixel -> view map: numpy reference, the GPU pass, view shares."""
import math

import numpy as np
import pytest

from hrtgl.display import load_display, _parse
from hrtgl.viewmap import EPS
from hrtgl.errors import HrtglError
from hrtgl.tomlread import Table


def eq11_reference(width, height, n_views, period, slant, offset, invert=False, rows=None):
    """Paper Eq. 11 as the method notes fix it, in float64, written independently:
    v = frac((k + offset - 3 l tan(alpha)) / P) * N, view = floor(v) (EPS for boundaries)."""
    k = np.arange(3 * width, dtype=np.float64)[None, :]
    l = (np.arange(height, dtype=np.float64) if rows is None else np.asarray(rows, np.float64))[:, None]
    v = np.mod((k + offset - slant * l) / period, 1.0)
    if invert:
        v = 1.0 - v
    return np.mod(np.floor(v * n_views + EPS), n_views).astype(np.int64)


def profile(tmp_path, period=4.0, slant=0.25, offset=0.0, invert=False, w=40, h=24, views=16):
    text = f"""
name = "t"
[panel]
width = {w}
height = {h}
[lens]
period_subpixels = {period}
slant_subpixels_per_row = {slant}
offset_subpixels = {offset}
invert = {str(invert).lower()}
[views]
count = {views}
viewing_angle = 20.0
view_size = [32, 24]
"""
    path = tmp_path / "p.toml"
    path.write_text(text)
    return load_display(path)


@pytest.mark.parametrize("period,slant,offset,invert,n", [
    (4.0, 0.25, 0.0, False, 16), (10.0, 0.1, 0.0, False, 100), (4.6, 0.37, 1.3, True, 9),
    (7.25, -0.5, 2.0, False, 24)])
def test_tables_match_eq11(tmp_path, period, slant, offset, invert, n):
    d = profile(tmp_path, period, slant, offset, invert)
    assert np.array_equal(d.view_map(n), eq11_reference(d.width, d.height, n, period, slant, offset, invert))


def render_map(ctx, display, n):
    """Run the GPU interleave pass on views whose pixels hold their view index."""
    from hrtgl.gl import release_framebuffer
    from hrtgl.shaders import ProgramCache
    from hrtgl.stages.interleave import ColorInterleave, PanelMap
    programs = ProgramCache(ctx)
    w, h = display.view_size
    data = np.zeros((n, h, w, 4), np.uint8)
    data[..., :3] = np.arange(n, dtype=np.uint8)[:, None, None, None]
    colors = ctx.texture_array((w, h, n), 4, data.tobytes())
    colors.filter = (0x2600, 0x2600)
    panel_map = PanelMap(ctx, display)
    inter = ColorInterleave(ctx, programs)
    rb = ctx.renderbuffer(display.size, 4)
    fbo = ctx.framebuffer([rb])
    inter.render(fbo, panel_map, colors, n, (w, h))
    out = np.frombuffer(fbo.read(components=3, alignment=1), np.uint8).reshape(display.height, display.width, 3)
    release_framebuffer(ctx, fbo, rb)
    colors.release()
    inter.release()
    panel_map.release()
    programs.release()
    return out[::-1].reshape(display.height, 3 * display.width).astype(np.int64)


@pytest.mark.parametrize("period,slant,offset,invert,n", [
    (4.0, 0.25, 0.0, False, 16), (4.6, 0.37, 1.3, True, 9), (10.0, 0.1, 0.5, False, 100)])
def test_gpu_interleave_exact(ctx, tmp_path, period, slant, offset, invert, n):
    d = profile(tmp_path, period, slant, offset, invert, w=60, h=33)
    assert np.array_equal(render_map(ctx, d, n), eq11_reference(d.width, d.height, n, period, slant, offset, invert))


def test_default_profile_shares_equal():
    d = load_display("seed-8k")
    assert (d.width, d.height, d.views) == (7680, 4320, 100)
    counts = np.zeros(d.views, np.int64)
    for start in range(0, d.height, 480):
        rows = np.arange(start, min(start + 480, d.height))
        counts += np.bincount(eq11_reference(d.width, d.height, d.views, d.period, d.slant, d.offset,
                                             rows=rows).ravel(), minlength=d.views)
    share = counts / counts.sum()
    assert np.all(np.abs(share - 0.01) <= 0.01 * 0.01), (share.min(), share.max())
    assert math.isclose(d.viewing_angle, 49.97, abs_tol=0.05)


def test_small_profile_shares_equal(small_display):
    counts = np.bincount(small_display.view_map(16).ravel(), minlength=16)
    assert counts.min() == counts.max()


def test_degenerate_slant_is_an_error(tmp_path):
    d = profile(tmp_path, period=10.0, slant=0.0)
    with pytest.raises(HrtglError, match="leave 90 of 100 views without subpixels"):
        d.check_views(100)


def test_profile_errors_name_key(tmp_path):
    for body, match in [
        ("[panel]\nwidth = 0\nheight = 4\n[lens]\nperiod_subpixels = 4.0\n[views]\ncount = 4\nviewing_angle = 10.0",
         r"\[panel\] width = 0: must be >= 1"),
        ("[panel]\nwidth = 8\nheight = 4\n[lens]\nperiod_subpixels = -1.0\n[views]\ncount = 4\nviewing_angle = 10.0",
         r"\[lens\] period_subpixels = -1.0: must be > 0"),
        ("[panel]\nwidth = 8\nheight = 4\n[lens]\nperiod_subpixels = 4.0\nfocal = 2\n[views]\ncount = 4\n"
         "viewing_angle = 10.0", r"\[lens\]: unknown key 'focal'"),
        ("[panel]\nwidth = 99999\nheight = 4\n[lens]\nperiod_subpixels = 4.0\n[views]\ncount = 4\n"
         "viewing_angle = 10.0", r"width = 99999: must be >= 1 and <= 16384"),
    ]:
        path = tmp_path / "bad.toml"
        path.write_text(body)
        with pytest.raises(HrtglError, match=match):
            load_display(path)
    with pytest.raises(HrtglError, match="unknown display profile 'nope'"):
        load_display("nope")


def test_optics_give_period(tmp_path):
    path = tmp_path / "o.toml"
    path.write_text("[panel]\nwidth = 100\nheight = 50\npixel_pitch_mm = 0.3\n[lens]\nlens_pitch_mm = 1.0\n"
                    "viewing_distance_mm = 1000.0\nfocal_length_mm = 10.0\nslant_deg = 0.0\n"
                    "[views]\ncount = 10\nviewing_angle = 30.0\n")
    d = load_display(path)
    m = 1000.0 / 10.0
    assert math.isclose(d.period, (m + 1) * 1.0 / (m * 0.1))
