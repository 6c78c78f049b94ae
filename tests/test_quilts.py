"""Quilts in and out: names, tiles, the GPU interleave of a quilt, round trips, the CLI."""
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from helpers import ROOT, SCENES, interleave_reference, source_panels
from hrtgl.errors import HrtglError
from hrtgl.output import make_quilt, quilt_grid, quilt_name
from hrtgl.player import QuiltSource
from hrtgl.quilts import QuiltInterleaver, QuiltSequence, load_quilt, parse_quilt_name, quilt_tiles


def test_parse_names():
    info = parse_quilt_name("shot_qs8x6a0.75.png")
    assert (info.cols, info.rows, info.aspect, info.views, info.stem) == (8, 6, 0.75, 48, "shot")
    info = parse_quilt_name("/x/y/a_qs5x9a1.6.png")             # columns first: 5 columns, 9 rows
    assert (info.cols, info.rows, info.views) == (5, 9, 45)
    assert parse_quilt_name("knot_0003_qs4x4a1.3333_v14.png").views == 14
    assert parse_quilt_name("knot_qs4x4a1.3333.png", views=10).views == 10
    assert parse_quilt_name("q_QS2X3A1.png").tiles == 6
    for name, match in [("plain.png", "not a quilt name"), ("a_qs0x4a1.png", "must be at least 1"),
                        ("a_qs2x2a1_v5.png", "5 views: a 2x2 quilt holds 1..4"),
                        ("a_qs64x64a1.png", "at most 2048 views")]:
        with pytest.raises(HrtglError, match=match):
            parse_quilt_name(name)
    with pytest.raises(HrtglError, match="9 views"):
        parse_quilt_name("a_qs2x4a1.png", views=9)


def test_own_quilt_names_round_trip():
    for n in (1, 7, 14, 16, 45, 100):
        cols, rows = quilt_grid(n, 256, 192)
        info = parse_quilt_name(quilt_name("s", cols, rows, 256, 192, views=n))
        assert (info.cols, info.rows, info.views) == (cols, rows, n)


def test_uneven_tiles():
    """5 columns of a 4096-wide quilt are 819.2 px: tiles start at the rounded edge."""
    rng = np.random.default_rng(1)
    image = rng.integers(0, 256, (47, 103, 3), dtype=np.uint8)
    views = quilt_tiles(image, 5, 3, 15)
    assert views.shape == (15, 15, 20, 3)
    for i in range(15):
        col, row = i % 5, i // 5
        x0 = round(col * 103 / 5)
        top = 47 - round(row * 47 / 3) - 15
        assert np.array_equal(views[i], image[top:top + 15, x0:x0 + 20])
    even = rng.integers(0, 256, (6, 8, 4, 3), dtype=np.uint8)
    assert np.array_equal(quilt_tiles(make_quilt(even, 4, 2), 4, 2, 6), even)


@pytest.mark.parametrize("profile", ["test-small", "lg"])
def test_gpu_quilt_interleave_matches_numpy(ctx, tmp_path, profile):
    from hrtgl.display import load_display
    from hrtgl.lookingglass import Calibration, display_from_calibration
    if profile == "lg":
        display = display_from_calibration(Calibration(pitch=50.1, slope=-5.87, center=0.05, viewCone=40.0,
                                                       invView=True, DPI=300.0, screenW=90, screenH=120,
                                                       flipSubp=True), views=12)
        n, size = 12, (30, 40)
    else:
        display, n, size = load_display("test-small"), 16, (64, 48)
    rng = np.random.default_rng(2)
    views = rng.integers(0, 256, (n, size[1], size[0], 3), dtype=np.uint8)
    with QuiltInterleaver(ctx, display) as q:
        panel = q.panel(views)
    assert np.array_equal(panel, interleave_reference(display, views))


def test_ecvir_quilt_round_trip(ctx, tmp_path, knot, small_display):
    """A quilt written from ECVIR's views and read back interleaves to ECVIR's own panel."""
    from hrtgl.renderer import Renderer
    with Renderer(knot, small_display, method="ecvir", views=6, ctx=ctx) as r:
        views = r.views(0)
        panel = r.panel(0)
    cols, rows = quilt_grid(6, 256, 192)
    path = tmp_path / quilt_name("knot", cols, rows, 256, 192, views=6)
    Image.fromarray(make_quilt(views)).save(path)
    back, info = load_quilt(path)
    assert info.views == 6 and np.array_equal(back, views)
    with QuiltInterleaver(ctx, small_display) as q:
        assert np.array_equal(q.panel(back), panel)


def test_playback_sequence(ctx, tmp_path, small_display):
    """The player's quilt source: a folder's quilts in name order, looping, interleaved."""
    rng = np.random.default_rng(3)
    seqs = [rng.integers(0, 256, (8, 24, 32, 3), dtype=np.uint8) for _ in range(3)]
    for i, views in enumerate(seqs):
        Image.fromarray(make_quilt(views, 4, 2)).save(tmp_path / f"clip_{i:04d}_qs4x2a1.3333.png")
    (tmp_path / "notes.txt").write_text("not a quilt")
    seq = QuiltSequence(tmp_path)
    assert len(seq) == 3 and seq.view_size == (32, 24) and seq.name == "clip_0000"
    source = QuiltSource(seq, small_display)
    assert source.live is None and "fixed by the quilt files" in source.fixed
    got = source_panels(ctx, source, (0, 1, 2, 3))
    for frame, panel in enumerate(got):
        assert np.array_equal(panel, interleave_reference(small_display, seqs[frame % 3]))
    Image.fromarray(make_quilt(seqs[0][:4], 2, 2)).save(tmp_path / "clip_0009_qs2x2a1.3333.png")
    with pytest.raises(HrtglError, match="unlike the first"):
        QuiltSequence(tmp_path).views(3)
    (tmp_path / "empty").mkdir()
    with pytest.raises(HrtglError, match="no quilts"):
        QuiltSequence(tmp_path / "empty")
    with pytest.raises(HrtglError, match="quilt folder not found"):
        QuiltSequence(tmp_path / "none")


def run_cli(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "hrtgl", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env=env)


def test_render_quilt_then_interleave_cli(tmp_path):
    """render --quilt, then interleave the quilt: ECVIR's panel again, byte for byte; errors in one line."""
    out = tmp_path / "r"
    res = run_cli("render", SCENES / "knot.toml", "--display", "test-small", "--views", "7", "--method", "ecvir",
                  "--quilt", "--out", out, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    quilts = sorted(out.glob("knot_qs*.png"))
    assert len(quilts) == 1 and quilts[0].name.endswith("_v7.png")      # 7 views in a grid of 8 tiles
    res = run_cli("interleave", quilts[0], "--display", "test-small", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    panel_path = out / "knot_panel.png"
    assert res.stdout.splitlines()[0] == str(panel_path)
    assert np.array_equal(np.asarray(Image.open(panel_path)), np.asarray(Image.open(out / "panel_0000.png")))
    again = run_cli("interleave", quilts[0], "--display", "test-small", cwd=tmp_path)
    assert again.returncode == 2 and "exists; use --force" in again.stderr and again.stderr.count("\n") == 1
    bad = tmp_path / "broken_qs2x2a1.png"
    bad.write_bytes(b"not a png")
    res = run_cli("interleave", bad, "--display", "test-small", cwd=tmp_path)
    assert res.returncode == 2 and "cannot decode the quilt image" in res.stderr


def test_play_quilts_in_a_window(tmp_path, small_display):
    """hrtgl play --quilts under Xvfb: the panels it shows (--record) are the quilts interleaved,
    frame after frame, looping."""
    from helpers import x_env, xvfb
    rng = np.random.default_rng(4)
    seqs = [rng.integers(0, 256, (8, 24, 32, 3), dtype=np.uint8) for _ in range(3)]
    (tmp_path / "q").mkdir()
    for i, views in enumerate(seqs):
        Image.fromarray(make_quilt(views, 4, 2)).save(tmp_path / "q" / f"clip_{i:04d}_qs4x2a1.3333.png")
    with xvfb(640, 480) as display:
        res = subprocess.run([sys.executable, "-m", "hrtgl", "play", "--quilts", tmp_path / "q", "--display",
                              "test-small", "--windowed", "--frames", "4", "--record", tmp_path / "rec"],
                             env=x_env(display), capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert res.returncode == 0, res.stderr + res.stdout
    for frame in range(4):
        shown = np.asarray(Image.open(tmp_path / "rec" / f"panel_{frame:04d}.png"))
        assert np.array_equal(shown, interleave_reference(small_display, seqs[frame % 3])), frame
    bad = run_cli("play", SCENES / "knot.toml", "--quilts", tmp_path / "q", cwd=tmp_path)
    assert bad.returncode == 2 and "not both" in bad.stderr
