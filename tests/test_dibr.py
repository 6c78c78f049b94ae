"""Colour+depth DIBR: the same dense stage as HRT, references exact, panel = interleaved views."""
import numpy as np
import pytest

from helpers import SCENES, interleave_reference
from hrtgl.commands.compare import compare_frame
from hrtgl.metrics import psnr_per_view
from hrtgl.renderer import Renderer
from hrtgl.scene import load_scene
from hrtgl.stages.common import StageTimer
from hrtgl.stages.floor import FloorPass


@pytest.fixture(scope="module")
def spheres_run(ctx, small_display):
    scene = load_scene(SCENES / "spheres.toml")
    # with the row fill, HRT and DIBR share one dense stage (DIBR never traces)
    with Renderer(scene, small_display, ctx=ctx, views=8, refs=3, resolve="fill") as r:
        truth = r.views(0, method="ecvir")
        hrt = r.views(0, method="hrt")
        hrt_keys = r.method_impl("hrt").dense().read_keys().copy()
        dibr_panel = r.panel(0, method="dibr")
        timings = r.timings
        dibr = r.views(0, method="dibr")
        dibr_keys = r.method_impl("dibr").dense().read_keys().copy()
        same_stage = r.method_impl("dibr").dense() is r.method_impl("hrt").dense()
        stats = r.dense_stats()
        result = compare_frame(r, 0, "dibr")
        refs = list(r.rig.ref_views)
    return dict(truth=truth, hrt=hrt, dibr=dibr, panel=dibr_panel, hrt_keys=hrt_keys, dibr_keys=dibr_keys,
                same_stage=same_stage, stats=stats, compare=result, refs=refs, timings=timings)


def test_dibr_warps_with_hrts_dense_stage(spheres_run):
    assert spheres_run["same_stage"]
    # same geometry pass, same reprojection and fill: bit-identical dense keys
    assert np.array_equal(spheres_run["hrt_keys"], spheres_run["dibr_keys"])
    assert spheres_run["stats"]["unfilled"] == 0


def test_dibr_references_exact_and_quality_floor(spheres_run):
    p = psnr_per_view(spheres_run["dibr"], spheres_run["truth"])
    refs = spheres_run["refs"]
    # a reference view is ECVIR's forward pass from that camera, rendered with a guard band
    # (a wider frustum: interpolants can round one 8-bit level apart on a few pixels)
    for v in refs:
        diff = np.abs(spheres_run["dibr"][v].astype(int) - spheres_run["truth"][v].astype(int)).max(-1)
        assert diff.max() <= 1 and np.count_nonzero(diff) <= 1e-3 * diff.size, (v, diff.max(), np.count_nonzero(diff))
    others = np.delete(p, refs)
    assert others.min() > 30.0, p


def test_dibr_panel_is_its_views_interleaved(spheres_run, small_display):
    expected = interleave_reference(small_display, spheres_run["dibr"])
    assert np.array_equal(spheres_run["panel"], expected)
    assert {"ref_shade", "clear", "reproject", "holefill", "warp_interleave"} <= set(spheres_run["timings"])


def test_compare_handles_dibr(spheres_run):
    res = spheres_run["compare"]
    assert res["nonfinite"] == 0 and res["unfilled"] == 0 and res["holes"] == spheres_run["stats"]["holes"]
    assert len(res["psnr"]) == 8


def test_floor_pass_writes_every_pixel(ctx):
    from hrtgl.shaders import ProgramCache
    programs = ProgramCache(ctx)
    floor = FloorPass(ctx, programs, (70, 5), 3)
    try:
        timer = StageTimer(ctx)
        floor.run(timer)
        got = floor.read()
        assert timer.times["floor"] >= 0.0
    finally:
        floor.release()
        floor.release()
        programs.release()
    x = np.arange(70)[None, None, :]
    y = np.arange(5)[None, :, None]
    assert np.array_equal(got, np.broadcast_to(x ^ (y << 11), (3, 5, 70)).astype(np.uint32))
