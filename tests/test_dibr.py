"""Colour+depth DIBR: the same dense stage as HRT, references exact (ECVIR's bits), panel = interleaved views."""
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
    # with the row fill and no free-space test, HRT and DIBR share one dense stage (DIBR
    # never traces, nor tests free space)
    with Renderer(scene, small_display, ctx=ctx, views=8, refs=3, resolve="fill", free_space=False) as r:
        truth = r.views(0, method="ecvir")
        hrt = r.views(0, method="hrt")
        hrt_keys = r.method_impl("hrt").dense().read_keys().copy()
        hrt_links = r.method_impl("hrt").dense().read_links().copy()
        hrt_depth = r.gbuffers()["depth_raw"]
        dibr_panel = r.panel(0, method="dibr")
        timings = r.timings
        dibr = r.views(0, method="dibr")
        dibr_keys = r.method_impl("dibr").dense().read_keys().copy()
        dibr_links = r.method_impl("dibr").dense().read_links().copy()
        dibr_depth = r.method_impl("dibr").reference_depths()["depth_raw"]
        same_stage = r.method_impl("dibr").dense() is r.method_impl("hrt").dense()
        stats = r.dense_stats()
        result = compare_frame(r, 0, "dibr")
        refs = list(r.rig.ref_views)
    return dict(truth=truth, hrt=hrt, dibr=dibr, panel=dibr_panel, hrt_keys=hrt_keys, dibr_keys=dibr_keys,
                hrt_links=hrt_links, dibr_links=dibr_links, hrt_depth=hrt_depth, dibr_depth=dibr_depth,
                same_stage=same_stage, stats=stats, compare=result, refs=refs, timings=timings)


def test_dibr_warps_with_hrts_dense_stage(spheres_run):
    assert spheres_run["same_stage"]
    # the same reprojection and fill: where the references' depth is the same, bit-identical
    # dense keys and links. The warp maps rows onto rows, so every row whose depth is the same
    # in all references; they differ only where DIBR's own columns, drawn with ECVIR's frustum,
    # round a silhouette differently from the G-buffer's guard-band frustum.
    same = (spheres_run["hrt_depth"] == spheres_run["dibr_depth"]).all(axis=(0, 2))      # (H,)
    assert same.mean() > 0.5, same.mean()     # 72 % of the rows here: the test is not vacuous
    for name in ("keys", "links"):
        assert np.array_equal(spheres_run[f"hrt_{name}"][:, same], spheres_run[f"dibr_{name}"][:, same]), name
    assert spheres_run["stats"]["unfilled"] == 0


def test_dibr_references_exact_and_quality_floor(spheres_run):
    p = psnr_per_view(spheres_run["dibr"], spheres_run["truth"])
    refs = spheres_run["refs"]
    # a reference view is ECVIR's view from that camera, bit for bit (its own columns are drawn
    # with ECVIR's frustum, not the guard band's wider one, and nothing is warped into them)
    for v in refs:
        assert np.array_equal(spheres_run["dibr"][v], spheres_run["truth"][v]), v
    others = np.delete(p, refs)
    assert others.min() > 30.0, p


@pytest.mark.parametrize("name", ["materials", "knot"])
def test_dibr_references_exact_textured_and_shiny(ctx, small_display, name):
    """Before the references' own columns were drawn with ECVIR's frustum, the guard band's wider
    one left 14 (materials: textured glTF parts) and 10 (knot) pixels of the references one or two
    8-bit levels off at this rig (guard band 128 and 85 pixels); ECVIR against itself is exact."""
    scene = load_scene(SCENES / f"{name}.toml")
    with Renderer(scene, small_display, ctx=ctx, views=8, refs=3, resolve="fill") as r:
        assert r.cams.guard > 0
        truth = r.views(0, method="ecvir")
        dibr = r.views(0, method="dibr")
        again = r.views(0, method="ecvir")
        refs = list(r.rig.ref_views)
    assert np.array_equal(truth, again)
    for v in refs:
        assert np.array_equal(dibr[v], truth[v]), (v, int((dibr[v] != truth[v]).any(-1).sum()))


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
