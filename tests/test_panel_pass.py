"""The two panel paths (fused shade + interleave, shade-then-interleave) give the same
panel, and 'auto' picks by the cost model."""
import json
import subprocess
import sys

import numpy as np
import pytest

from helpers import SCENES, interleave_reference
from hrtgl.errors import HrtglError
from hrtgl.renderer import Renderer
from hrtgl.scene import load_scene
from hrtgl.stages.shade import PANEL_PASSES, choose_panel_pass, panel_cost
from hrtgl.stages.shown import shown_share


@pytest.mark.parametrize("method", ["hrt", "dibr"])
@pytest.mark.parametrize("scene_name", ["knot.toml", "deep.toml"])
def test_both_panel_paths_give_the_same_panel(ctx, small_display, method, scene_name):
    scene = load_scene(SCENES / scene_name)
    with Renderer(scene, small_display, ctx=ctx, views=8, refs=3, method=method, panel_pass="fused") as r:
        fused = r.panel(0)
        assert "interleave" not in r.timings
        r.set_panel_pass("two-pass")
        two = r.panel(0)
        assert r.panel_pass_for() == "two-pass"
        assert {"interleave"} <= set(r.timings)
        np.testing.assert_array_equal(fused, two)
        # the two-pass path's colour array is the evaluation path's views, interleaved
        np.testing.assert_array_equal(two, interleave_reference(small_display, r.views(0)))
        # a live change of N reallocates the colour array; both paths still agree
        r.set_rig(views=5)
        two = r.panel(0)
        r.set_panel_pass("fused")
        np.testing.assert_array_equal(two, r.panel(0))


def test_auto_follows_the_cost_model():
    cost = {"methods": {"hrt": {"fused_ns_per_subpixel": 50.0, "shade_ns_per_sample": 40.0,
                                "interleave_ns_per_subpixel": 5.0}}}
    panel = (100, 100)                       # 30,000 subpixels: fused 1.5 ms
    # two-pass: 40 x N x W x H + 5 x 30,000 ns; cheaper while N x W x H < 33,750
    assert choose_panel_pass("auto", "hrt", 32, (32, 32), panel, cost) == "two-pass"   # 32,768 px
    assert choose_panel_pass("auto", "hrt", 33, (32, 32), panel, cost) == "fused"      # 33,792 px
    assert choose_panel_pass("auto", "hrt", 1, (16, 16), panel, cost) == "two-pass"
    # shading only the half the panel shows: cheaper while N x W x H < 67,500
    assert choose_panel_pass("auto", "hrt", 64, (32, 32), panel, cost, shaded_share=0.5) == "two-pass"
    assert choose_panel_pass("auto", "hrt", 66, (32, 32), panel, cost, shaded_share=0.5) == "fused"
    for name in PANEL_PASSES:
        assert choose_panel_pass(name, "hrt", 1, (16, 16), panel, cost) == name


def test_auto_at_the_seed_rig_and_small_views():
    """With the constants measured on this machine (panel_cost.json), small views on the 8K
    panel take the two-pass path, and every constant is a positive number."""
    cost = panel_cost()
    for method in ("hrt", "dibr"):
        c = cost["methods"][method]
        assert all(v > 0 for v in c.values())
        assert choose_panel_pass("auto", method, 24, (320, 240), (7680, 4320)) == "two-pass"


def test_bad_panel_pass_is_refused(knot, small_display, ctx):
    with pytest.raises(HrtglError, match="panel pass 'both': must be one of fused, two-pass, auto"):
        Renderer(knot, small_display, ctx=ctx, views=4, refs=2, panel_pass="both")


def test_ecvir_has_one_panel_path(knot, small_display, ctx):
    with Renderer(knot, small_display, ctx=ctx, views=4, refs=2, panel_pass="two-pass", method="ecvir") as r:
        assert r.panel_pass_for() == "fused"
        assert r.panel_pass_for("hrt") == "two-pass"


def test_render_records_the_panel_path(tmp_path):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "hrtgl", "render", str(SCENES / "knot.toml"), "--display", "test-small",
           "--views", "4", "--refs", "2", "--view-size", "64x48", "--panel-pass", "two-pass", "--out", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stderr
    record = json.loads((out / "render.json").read_text())
    assert record["panel_pass"] == "two-pass" and record["panel_path"] == "two-pass"
    assert {"shade", "interleave"} <= set(record["frames"][0]["timings_ms"])
    assert "two-pass panel pass" in done.stdout


@pytest.mark.parametrize("scene_name", ["knot.toml", "spheres.toml", "materials.toml"])
def test_reference_views_match_ecvir(ctx, small_display, scene_name):
    """Where every view is a reference, HRT's deferred shading of its G-buffers is ECVIR's
    forward shading up to the G-buffer's precision: at least 60 dB in every view (the
    snorm16 normal, the exact material table and the float32 depth; the unorm8 material
    and float16 normal before gave 57 dB on the knot)."""
    from hrtgl.metrics import psnr_per_view
    scene = load_scene(SCENES / scene_name)
    with Renderer(scene, small_display, ctx=ctx, views=5, refs=5, resolve="fill") as r:
        p = psnr_per_view(r.views(0), r.views(0, method="ecvir"))
        gbuf = r.gbuffers()
    assert p.min() >= 60.0, p
    if scene_name == "knot.toml":   # untextured: the material table's values, exactly
        drawn = gbuf["view_z"] > 0
        kd = {tuple(np.round(m.diffuse, 6)) for m in (o.material for o in scene.objects)}
        got = {tuple(v) for v in np.round(gbuf["diffuse"][drawn].reshape(-1, 3), 6)}
        assert got <= kd


@pytest.mark.parametrize("views, view_size", [(8, (256, 192)), (5, (200, 150)), (8, (64, 48))])
def test_the_shown_share_estimate_matches_the_shown_pass(ctx, small_display, knot, views, view_size):
    """The cost model's CPU estimate of the shown share (sampled rows and columns of the
    view map) against the count shown.comp makes on the GPU."""
    with Renderer(knot, small_display, ctx=ctx, views=views, view_size=view_size) as r:
        exact = r.method_impl("hrt").shown_samples().count / (views * view_size[0] * view_size[1])
    assert shown_share(small_display, views, view_size) == pytest.approx(exact, abs=0.02)


def test_the_shown_share_of_tiny_views_on_a_large_panel_stays_small():
    """24 views of 64x48 on the 8K panel (each view pixel covers about 90 panel rows):
    the estimate samples a bounded number of subpixels a row, so it stays within a few MB
    (it took 1.9 GB before the bound), and every sample is shown."""
    import tracemalloc
    from hrtgl.display import load_display
    display = load_display("seed-8k")
    shown_share.cache_clear()
    tracemalloc.start()
    try:
        share = shown_share(display, 24, (64, 48))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert share == 1.0
    assert peak < 64 * 2**20, peak
