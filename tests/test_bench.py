"""hrtgl bench (--quick: well-formed JSON, decodable charts, tables; never times), its pure
helpers, and the adaptive reference count."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from helpers import ROOT, SCENES
from hrtgl import bench
from hrtgl.errors import HrtglError

RECORD_KEYS = {"key", "scene", "method", "display", "views", "view_size", "refs", "triangles", "frames", "warmup",
               "frame_ms", "frame_ms_all", "first_frame_ms", "stages_ms", "renderer", "cpu_count", "commit", "run"}


@pytest.fixture(scope="module")
def quick(ctx, tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    settings = bench.Settings.quick(scene_dir=SCENES, refs_list=[1, 2])
    with bench.Bench(out, settings, ctx=ctx, progress=False, command=["test"]) as b:
        data = b.run(["all"])
        renderer = b.renderer
    done = bench.write_outputs(data, out)
    return out, done, renderer


def test_quick_results_json(quick):
    out, done, renderer = quick
    data = json.loads((out / bench.RESULTS).read_text())
    assert data["format"] == bench.FORMAT
    assert set(data["sweeps"]) == set(bench.SWEEPS)
    run = data["runs"][-1]
    assert run["renderer"] == renderer and run["cpu_count"] == os.cpu_count() and "commit" in run
    for name, sweep in data["sweeps"].items():
        assert sweep["keys"], name
        for key in sweep["keys"]:
            rec = data["records"][key]
            assert RECORD_KEYS <= set(rec), (key, RECORD_KEYS - set(rec))
            assert rec["key"] == key and len(rec["frame_ms_all"]) == rec["frames"]
            if rec["method"] != "ecvir":
                assert len(rec["psnr_views"]) == rec["views"] and np.isfinite(rec["psnr_mean"])
            if rec["method"] in ("hrt", "dibr"):
                # what every dense stage runs (free_space, edges, trace come with their options)
                assert rec["floor_ms"] > 0 and {"clear", "reproject", "holefill"} <= set(rec["stages_ms"])
                assert rec["dense_ms"] == pytest.approx(sum(rec["stages_ms"].get(k, 0.0) for k in bench.DENSE_STAGES))
            # HRT resolves as asked (quick settings: the default, trace, but the per-scene sweep
            # measures both); DIBR always fills
            want = {"hrt": "trace", "dibr": "fill"}.get(rec["method"])
            if name == "scenes" and rec["method"] == "hrt":
                want = key.rsplit("/", 1)[-1]
            assert rec["resolve"] == want, key
            if rec["resolve"] == "trace" and rec["method"] == "hrt":
                assert {"edges", "trace"} <= set(rec["stages_ms"])
    methods = {r["method"] for r in data["records"].values()}
    assert {"hrt", "dibr", "ecvir"} <= methods
    s = data["summary"]
    assert {"table3", "table4", "fig10", "fig12", "fig13", "fig14-triangles", "crossover", "dense_floor_ratio",
            "shininess_delta"} <= set(s)
    assert [r["scene"] for r in s["table3"]] == ["knot", "deep"]
    assert all("speedup_hrt_over_ecvir" in r and r["same_run"] for r in s["table3"])
    assert [r["shininess"] for r in s["fig13"]] == [0.0, 32.0]
    tris = [r["triangles"] for r in s["fig14-triangles"]]
    assert tris == [1 * 866 + 2, 4 * 866 + 2]      # city blocks 1 and 2, plus the ground quad
    assert s["crossover"]["how"] in ("interpolated", "below-range", "never")
    # the per-scene sweep: HRT at each reference count, fill and trace, beside the others
    per = [data["records"][k] for k in data["sweeps"]["scenes"]["keys"]]
    for scene in ("knot", "deep"):
        got = {(r["method"], r["refs"], r["resolve"]) for r in per if r["scene"] == scene}
        assert {("hrt", m, rv) for m in (2, 3) for rv in ("fill", "trace")} <= got
        assert {"dibr", "ecvir"} <= {m for m, _, _ in got}
        front = bench.scene_front([r for r in per if r["scene"] == scene])
        assert front[-1]["method"] == "ecvir"     # exact: the front ends there
        times = [r["frame_ms"] for r in front]
        assert times == sorted(times) and all(r["frame_ms"] < front[-1]["frame_ms"] for r in front[:-1])


def test_quick_charts_and_tables(quick):
    out, done, _ = quick
    names = {p.rsplit("/", 1)[-1] for p in done["charts"]}
    assert {f"{n}.png" for n, _ in bench.CHARTS} == names
    for name in names:
        with Image.open(out / name) as im:
            im.load()
            assert im.size[0] > 300 and im.size[1] > 200
    md = (out / bench.TABLES).read_text()
    for needle in ("**Table 3", "**Table 4", "**Fig. 10", "**Fig. 12", "**Fig. 13", "**Fig. 14 (d)",
                   "Dense stage / write-only floor", "llvmpipe" if "llvmpipe" in md else "CPUs", "speed-accuracy.png"):
        assert needle in md, needle


def test_quick_resumes_without_measuring_again(quick, ctx):
    out, _, _ = quick
    before = json.loads((out / bench.RESULTS).read_text())
    settings = bench.Settings.quick(scene_dir=SCENES, refs_list=[1, 2])
    with bench.Bench(out, settings, ctx=ctx, progress=False, command=["test"]) as b:
        data = b.run(["table3", "fig14-refs"])
    assert {k: r["measured"] for k, r in data["records"].items()} == \
           {k: r["measured"] for k, r in before["records"].items()}


def test_readme_block(quick, tmp_path):
    out, done, _ = quick
    data = json.loads((out / bench.RESULTS).read_text())
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\n## Measurements\n\n{bench.README_BEGIN}\nold\n{bench.README_END}\n\n## Next\n")
    bench.update_readme(readme, bench.tables_markdown(data, done["summary"], "docs/bench"))
    text = readme.read_text()
    assert "old" not in text and "**Table 3" in text and "](docs/bench/table3.png)" in text
    assert text.endswith(f"{bench.README_END}\n\n## Next\n")
    # the README's block is the headline: Table 3, Fig. 10, the crossover, one chart, and a link
    head = bench.tables_markdown(data, done["summary"], "docs/bench", headline=True)
    assert "**Table 3" in head and "**Fig. 10" in head and "**Fig. 14 (d)" in head
    assert "**Table 4" not in head and "**Fig. 12" not in head and "| triangles | HRT (ms) |" not in head
    assert head.count("![") == 1 and "](docs/bench/speed-accuracy.png)" in head
    assert f"](docs/bench/{bench.TABLES})" in head and len(head.splitlines()) < len(text.splitlines())
    readme.write_text("no markers\n")
    with pytest.raises(HrtglError, match="bench:begin"):
        bench.update_readme(readme, "x")


# ------------------------------------------------------------------ pure helpers


def test_crossover():
    assert bench.crossover([(1e3, 10, 1), (1e4, 10, 5), (1e5, 10, 20), (1e6, 10, 100)]) == (round(10 ** 4.5), "interpolated")
    assert bench.crossover([(1e3, 1, 2), (1e4, 1, 3)]) == (1000, "below-range")
    assert bench.crossover([(1e3, 5, 1), (1e4, 5, 2)]) == (None, "never")
    # a dip back below 1 after crossing: the last crossing counts
    t, how = bench.crossover([(1e3, 1, 0.5), (1e4, 1, 2), (1e5, 1, 0.5), (1e6, 1, 2)])
    assert how == "interpolated" and 1e5 < t < 1e6


def test_pareto():
    pts = [(10, 30), (20, 35), (15, 29), (40, 35), (5, 20), (50, 40)]
    assert bench.pareto(pts) == [4, 0, 1, 5]


def test_variants_built_in_memory():
    city = bench.variant_data(bench.city_variant(8), SCENES)
    p = next(o["params"] for o in city["objects"] if o.get("primitive") == "city")
    assert p["blocks"] == 8 and p["blocks"] * p["block_size"] == pytest.approx(42.0)
    sph = bench.variant_data(bench.sphere_variant(128), SCENES)
    spheres = [o for o in sph["objects"] if o.get("primitive") == "icosphere"]
    assert len(spheres) == 1 and spheres[0]["material"]["shininess"] == 128.0
    assert all("shininess" not in o["material"] for o in sph["objects"] if o.get("primitive") != "icosphere")
    # loaded through the scene loader's validation, from memory: no file is written
    v = bench.Variants(SCENES)
    try:
        scene = v.scene(bench.city_variant(2))
        assert scene.name == "city-b2" and scene.path == SCENES / "city.toml"
        assert dict(next(o.params for o in scene.objects if o.primitive == "city"))["blocks"] == 2
    finally:
        v.close()
    with pytest.raises(HrtglError, match=r"city\.toml: \[objects\[\d\]\.params\] blocks = 500: must be .* <= 400"):
        bench.Variants(SCENES).scene(bench.city_variant(500))


def test_display_variant_reaches_every_view():
    v = bench.Variants(SCENES)
    try:
        d, name = v.display_for("seed-8k", 100)
        assert name == "seed-8k"
        d, name = v.display_for("seed-8k", 200)
        assert name != "seed-8k" and d.size == (7680, 4320)
        d.check_views(200)
    finally:
        v.close()


def test_plan_names_and_errors():
    s = bench.Settings.full(scene_dir=SCENES)
    assert len(bench.sweep_jobs("fig14-triangles", s)) == len(s.blocks)
    assert {j.scene.id for j in bench.sweep_jobs("table3", s)} == {p.stem for p in SCENES.glob("*.toml")}
    assert bench.expand(["table3", "all"])[0] == "table3" and len(bench.expand(["all"])) == len(bench.SWEEPS)
    with pytest.raises(HrtglError, match="sweep 'nope'"):
        bench.expand(["nope"])


# ------------------------------------------------------------------ adaptive references


def test_choose_refs(ctx, knot, small_display):
    from hrtgl.adaptive import choose_refs
    from hrtgl.metrics import psnr_per_view
    from hrtgl.renderer import Renderer
    rig = dict(views=6, view_size=(96, 72))
    low = choose_refs(knot, small_display, 10.0, ctx=ctx, max_refs=3, **rig)
    assert low.refs == 1 and low.met and len(low.tried) == 1
    high = choose_refs(knot, small_display, 99.0, ctx=ctx, max_refs=3, **rig)
    assert not high.met and [t[0] for t in high.tried] == [1, 2, 3]
    assert high.psnr == max(t[1] for t in high.tried)
    mid_target = (high.tried[0][1] + high.tried[1][1]) / 2   # between 1 and 2 references
    mid = choose_refs(knot, small_display, mid_target, ctx=ctx, max_refs=3, **rig)
    assert mid.met
    if high.tried[1][1] > high.tried[0][1]:
        assert mid.refs == 2
    # the measured PSNR is what a render with that count gets
    with Renderer(knot, small_display, ctx=ctx, refs=mid.refs, **rig) as r:
        p = psnr_per_view(r.views(0, method="hrt"), r.views(0, method="ecvir"))
    assert float(p.mean()) == pytest.approx(mid.psnr, abs=1e-9)
    with pytest.raises(HrtglError, match="target-psnr"):
        choose_refs(knot, small_display, 0.0, ctx=ctx, **rig)


def _hrtgl(*args, cwd):
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    return subprocess.run([sys.executable, "-m", "hrtgl", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env=env)


def test_cli_refs_auto_and_bad_input(tmp_path):
    out = tmp_path / "o"
    res = _hrtgl("render", SCENES / "knot.toml", "--display", "test-small", "--views", "6", "--view-size", "96x72",
                 "--refs", "auto", "--target-psnr", "10", "--out", out, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "refs auto: 1 reference (" in res.stderr and ">= target 10 dB" in res.stderr
    assert json.loads((out / "render.json").read_text())["rig"]["refs"] == 1
    for args, needle in [
        (["render", SCENES / "knot.toml", "--refs", "auto"], "--target-psnr"),
        (["render", SCENES / "knot.toml", "--target-psnr", "30"], "only with --refs auto"),
        (["render", SCENES / "knot.toml", "--refs", "many"], "'many' is not an integer"),
        (["bench", "table9"], "sweep 'table9'"),
        (["bench", "table3", "--sizes", "1x1"], "16..16384"),
        (["bench", "table3", "--methods", "nope"], "--methods nope"),
    ]:
        res = _hrtgl(*args, cwd=tmp_path)
        assert res.returncode == 2 and res.stderr.count("\n") == 1 and needle in res.stderr, (args, res.stderr)
