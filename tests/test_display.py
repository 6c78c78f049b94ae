"""Eq. 11 subpixel -> view map: numpy reference, the GPU pass, view shares."""
import math

import numpy as np
import pytest

from helpers import eq11_reference, profile, render_map
from hrtgl.display import load_display
from hrtgl.errors import HrtglError
from hrtgl.tomlread import Table


@pytest.mark.parametrize("period,slant,offset,invert,n", [
    (4.0, 0.25, 0.0, False, 16), (10.0, 0.1, 0.0, False, 100), (4.6, 0.37, 1.3, True, 9),
    (7.25, -0.5, 2.0, False, 24)])
def test_tables_match_eq11(tmp_path, period, slant, offset, invert, n):
    d = profile(tmp_path, period, slant, offset, invert)
    assert np.array_equal(d.view_map(n), eq11_reference(d.width, d.height, n, period, slant, offset, invert))


@pytest.mark.parametrize("period,slant,offset,invert,n", [
    (4.0, 0.25, 0.0, False, 16), (4.6, 0.37, 1.3, True, 9), (10.0, 0.1, 0.5, False, 100)])
def test_gpu_interleave_exact(ctx, tmp_path, period, slant, offset, invert, n):
    d = profile(tmp_path, period, slant, offset, invert, w=60, h=33)
    assert np.array_equal(render_map(ctx, d, n), eq11_reference(d.width, d.height, n, period, slant, offset, invert))


def test_default_profile_shares_equal():
    d = load_display("seed-8k")
    assert (d.width, d.height, d.views) == (7680, 4320, 100)
    # The phase steps by slant / period per row, so the map repeats every period / slant rows
    # (100): the panel's counts are 43 periods plus the last 20 rows. That repetition is what
    # lets rows be sampled instead of all 4,320 computed; it is checked, exactly, on every row
    # next to a wrap point (each period's first and last), the last rows, and a spread of rows.
    per = round(d.period / abs(d.slant))
    assert math.isclose(per * abs(d.slant), d.period) and d.height > per

    def view_map(rows):
        return eq11_reference(d.width, d.height, d.views, d.period, d.slant, d.offset, rows=rows)

    period = view_map(np.arange(per))
    tail = np.arange(d.height - d.height % per, d.height)                  # the partial period at the bottom
    wraps = np.arange(per, d.height, per)
    sample = np.unique(np.r_[wraps - 1, wraps, tail, np.arange(0, d.height, 97), d.height - 1])
    for chunk in np.array_split(sample, max(1, len(sample) // 64)):
        assert np.array_equal(view_map(chunk), period[chunk % per]), chunk
    counts = (d.height // per) * np.bincount(period.ravel(), minlength=d.views) \
        + np.bincount(period[tail % per].ravel(), minlength=d.views)
    assert counts.sum() == 3 * d.width * d.height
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
