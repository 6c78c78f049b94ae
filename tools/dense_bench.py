#!/usr/bin/env python3
"""Time the dense stage (clear + reproject [+ far refs] + holefill) against the write-only floor
(glsl/floor.comp) on one scene's real reference depths, in one process, medians of --repeat.

    .venv/bin/python tools/dense_bench.py [--scene knot] [--views 100] [--view-size 1024x768]
                                          [--refs 4] [--repeat 5] [--old DIR] [--check]

``--old DIR``: also time the dense stage of another checkout (its hrtgl/stages/dense.py and
glsl/, e.g. ``git archive HEAD~1 | tar -x -C DIR``) on the same depths, interleaved with this
one and the floor so that all see the same machine load. ``--check``: also report how many
dense pixels differ between the two (keys, links).
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from hrtgl.commands.common import view_size  # noqa: E402
from hrtgl.context import create_context, renderer_string  # noqa: E402
from hrtgl.display import load_display  # noqa: E402
from hrtgl.renderer import Renderer  # noqa: E402
from hrtgl.scene import load_scene  # noqa: E402
from hrtgl.shaders import ProgramCache  # noqa: E402
from hrtgl.stages.common import StageTimer  # noqa: E402
from hrtgl.stages.floor import FloorPass  # noqa: E402


def load_dense_module(root: Path):
    spec = importlib.util.spec_from_file_location("hrtgl.stages._dense_old", root / "hrtgl" / "stages" / "dense.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="knot")
    ap.add_argument("--display", default="seed-8k")
    ap.add_argument("--views", type=int, default=None)
    ap.add_argument("--view-size", type=view_size, default=None)
    ap.add_argument("--refs", type=int, default=None)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--old", type=Path, default=None)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--warp-refs", default="", help="also time these warp_refs values (comma-separated)")
    args = ap.parse_args(argv)
    ctx = create_context()
    scene = load_scene(ROOT / "scenes" / f"{args.scene}.toml")
    display = load_display(args.display)
    with Renderer(scene, display, ctx=ctx, views=args.views, view_size=args.view_size, refs=args.refs) as r:
        hrt = r.method_impl("hrt")
        gbuf = hrt.gbuffers()
        gbuf.render(r.geometry, r.ref_buffer, 0)
        ctx.finish()
        rig, cams = r.rig, r.cams
        print(f"{args.scene}: {rig.views} views of {rig.view_size[0]}x{rig.view_size[1]}, {rig.refs} refs, "
              f"references {cams.ref_size[0]} wide (guard {cams.guard}); {renderer_string(ctx)}", flush=True)
        variants = {"new": hrt.dense()}
        extra_programs = ProgramCache(ctx)
        mine = sys.modules[type(variants["new"]).__module__]
        for k in filter(None, args.warp_refs.split(",")):
            variants[f"warp_refs={k}"] = mine.DenseViews(ctx, extra_programs, cams, r.layout, r.fill, int(k),
                                                         free_space=r.free_space)
        old_programs = None
        if args.old is not None:
            mod = load_dense_module(args.old)
            os.environ["HRTGL_GLSL_DIR"] = str(args.old / "glsl")
            old_programs = ProgramCache(ctx)
            variants["old"] = mod.DenseViews(ctx, old_programs, cams, r.layout, r.fill, free_space=r.free_space)
            del os.environ["HRTGL_GLSL_DIR"]
        floor = FloorPass(ctx, r.programs, rig.view_size, rig.views)
        timer = StageTimer(ctx)
        times = {name: [] for name in [*variants, "floor"]}
        stages = {name: [] for name in variants}
        try:
            for i in range(args.repeat + 1):     # the first round warms up
                for name, dense in variants.items():
                    timer.reset()
                    dense.run(gbuf.target.depth_glo, cams, timer)
                    if i:
                        times[name].append(sum(timer.times.values()))
                        stages[name].append(dict(timer.times))
                timer.reset()
                floor.run(timer)
                if i:
                    times["floor"].append(timer.times["floor"])
            fl = statistics.median(times["floor"])
            print(f"floor {fl:.0f} ms (runs {', '.join(f'{t:.0f}' for t in times['floor'])})")
            for name in variants:
                med = statistics.median(times[name])
                per = {k: statistics.median(s[k] for s in stages[name]) for k in stages[name][0]}
                print(f"{name}: dense {med:.0f} ms = {med / fl:.2f} x floor; "
                      + ", ".join(f"{k} {v:.0f}" for k, v in per.items())
                      + f"; {variants[name].stats()}", flush=True)
            if args.check and "old" in variants:
                for name in variants:
                    variants[name].run(gbuf.target.depth_glo, cams, timer)
                    variants[name]._snap = (variants[name].read_keys(), variants[name].read_links())
                ko, lo = variants["old"]._snap
                kn, ln = variants["new"]._snap
                print(f"differ: keys {np.count_nonzero(ko != kn)} links {np.count_nonzero(lo != ln)} "
                      f"of {ko.size} pixels")
        finally:
            floor.release()
            for name, dense in variants.items():
                if name != "new":
                    dense.release()
            extra_programs.release()
            if old_programs is not None:
                old_programs.release()
    ctx.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
