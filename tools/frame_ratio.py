#!/usr/bin/env python3
"""Panel frame time of two methods side by side, in one process, frames alternating
(the machine is shared: a ratio taken this way is steadier than two separate runs).

    .venv/bin/python tools/frame_ratio.py [--scene scenes/knot.toml] [--views 24]
        [--view-size 320x240] [--display seed-8k] [--frames 5] [--methods hrt,ecvir]

After one untimed warm-up panel of each method, FRAMES rounds of one panel each
(``Renderer.panel``: every stage of a frame, read back); prints each method's median
per-stage times (ms, the read-back left out of the total, as in the bench), the ratio
of the medians of the first method's total to the second's, the commit and the load.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hrtgl import Renderer, load_display, load_scene  # noqa: E402
from hrtgl.commands.common import git_commit, positive_int, view_size  # noqa: E402


def add_rig_args(ap) -> None:
    """The probe rig of the side-by-side tools (this one and tools/glsl_ab.py): scene,
    display, views, references and view size, by default the knot at 24 views of 320x240."""
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "knot.toml"))
    ap.add_argument("--display", default="seed-8k")
    ap.add_argument("--views", type=positive_int, default=24)
    ap.add_argument("--refs", type=positive_int, default=4)
    ap.add_argument("--view-size", type=view_size, default="320x240")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_rig_args(ap)
    ap.add_argument("--frames", type=positive_int, default=5)
    ap.add_argument("--methods", default="hrt,ecvir")
    args = ap.parse_args()
    w, h = args.view_size
    methods = [m for m in args.methods.split(",") if m]
    if len(methods) != 2:
        print("frame_ratio: --methods must name two methods", file=sys.stderr)
        return 2
    times: dict[str, dict[str, list[float]]] = {m: {} for m in methods}
    loads = [os.getloadavg()[0]]
    with Renderer(load_scene(args.scene), load_display(args.display), views=args.views, refs=args.refs,
                  view_size=(w, h)) as r:
        for m in methods:
            r.panel(0, m)
        for _ in range(args.frames):
            for m in methods:
                r.panel(0, m)
                for stage, ms in r.timings.items():
                    times[m].setdefault(stage, []).append(ms)
        paths = {m: r.panel_pass_for(m) for m in methods}
        renderer = r.renderer_string
    loads.append(os.getloadavg()[0])
    print(f"{Path(args.scene).name}, {args.views} views of {w}x{h}, {args.refs} refs, {args.display}; "
          f"{renderer}; commit {git_commit()}; 1-minute load {min(loads):.2f}-{max(loads):.2f}; "
          f"medians of {args.frames} frames (ms)")
    for m in methods:
        print(f"  {m} ({paths[m]}): " + ", ".join(f"{k} {statistics.median(v):.0f}" for k, v in times[m].items()))
    a, b = (statistics.median(times[m]["total"]) for m in methods)
    print(f"  {methods[0]} / {methods[1]}: {a / b:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
