#!/usr/bin/env python3
"""What a rule of the dense stage costs and buys: HRT without it against HRT with it, one
process, frames alternating.

    .venv/bin/python tools/rule_cost.py --rule walk|grow [--scene scenes/deep.toml]
        [--views 100] [--view-size 1024x768] [--display seed-8k] [--frames 3]

--rule walk: the default against every view walking its nearer reference's surface samples
(SURFACE_WALK_SLOPE 0; the default compiles the walk out at the seed's rig). --rule grow:
without the trace's second round (stages/resolve.py TRACE_GROW) against with it.
Prints, for each: the median free_space, edges, trace and total (ms), the pixels traced,
the views' pixels pooled PSNR against ECVIR, the mean and worst view, and how many pixels
are more than 32 levels off in some channel; then how many pixels the rule changed by more
than 8 levels; the commit and the load. Uses the Python of this checkout.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from hrtgl import Renderer, load_display, load_scene  # noqa: E402
from hrtgl.commands.common import git_commit, positive_int  # noqa: E402
from hrtgl.metrics import psnr, psnr_per_view  # noqa: E402
from hrtgl.stages import dense, resolve  # noqa: E402
from tools.frame_ratio import add_rig_args  # noqa: E402

OFF = 32


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_rig_args(ap)
    ap.add_argument("--rule", choices=("walk", "grow"), required=True)
    ap.add_argument("--frames", type=positive_int, default=3)
    ap.set_defaults(scene=str(ROOT / "scenes" / "deep.toml"), views=100, view_size=(1024, 768))
    args = ap.parse_args()
    w, h = args.view_size
    scene, display = load_scene(args.scene), load_display(args.display)
    loads = [os.getloadavg()[0]]
    # (both read as the stages are made: their programs' defines)
    slope, grow = dense.SURFACE_WALK_SLOPE, resolve.TRACE_GROW
    if args.rule == "walk":
        settings = (("default", slope, grow), ("every view walks", 0.0, grow))
    else:
        settings = (("no second round", slope, False), ("second round", slope, True))
    renderers = {}
    try:
        for name, name_slope, name_grow in settings:
            dense.SURFACE_WALK_SLOPE, resolve.TRACE_GROW = name_slope, name_grow
            r = Renderer(scene, display, views=args.views, refs=args.refs, view_size=(w, h))
            r.panel(0, "hrt")   # warm-up: programs compiled, BVH built
            renderers[name] = r
    finally:
        dense.SURFACE_WALK_SLOPE, resolve.TRACE_GROW = slope, grow
    times = {n: {} for n in renderers}
    for k in range(args.frames):
        for n in (list(renderers) if k % 2 == 0 else list(renderers)[::-1]):
            renderers[n].panel(0, "hrt")
            for stage, ms in renderers[n].timings.items():
                times[n].setdefault(stage, []).append(ms)
    loads.append(os.getloadavg()[0])
    first, second = renderers
    truth = renderers[first].views(0, method="ecvir")
    views = {}
    print(f"{Path(args.scene).name}, {args.views} views of {w}x{h}, {args.refs} refs, {args.display}; "
          f"{renderers[first].renderer_string}; commit {git_commit()}; 1-minute load "
          f"{min(loads):.2f}-{max(loads):.2f}; medians of {args.frames} frames (ms)")
    for n, r in renderers.items():
        v = views[n] = r.views(0, method="hrt")
        p = psnr_per_view(v, truth)
        off = int((np.abs(v.astype(np.int16) - truth.astype(np.int16)).max(-1) > OFF).sum())
        med = {s: statistics.median(times[n][s]) for s in ("free_space", "edges", "trace", "total")}
        print(f"  {n}: free_space {med['free_space']:.0f}, edges {med['edges']:.0f}, trace {med['trace']:.0f}, total {med['total']:.0f}; "
              f"traced {r.dense_stats()['traced']}; PSNR pooled {psnr(v, truth):.2f} dB, views mean "
              f"{p.mean():.2f}, worst {p.min():.2f} (view {int(p.argmin())}); {off} pixels more than {OFF} levels off")
    changed = np.abs(views[second].astype(np.int16) - views[first].astype(np.int16)).max(-1) > 8
    print(f"  pixels the rule changed by more than 8 levels: {int(changed.sum())}")
    for r in renderers.values():
        r.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
