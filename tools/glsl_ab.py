#!/usr/bin/env python3
"""Panel frame time of one method under two or more GLSL source trees, in one process,
rounds rotating (the machine is shared: ratios taken this way are steadier than separate runs).

    cp -r glsl /tmp/B && ... edit /tmp/B ...
    .venv/bin/python tools/glsl_ab.py glsl /tmp/B [--scene scenes/knot.toml] [--views 24]
        [--view-size 320x240] [--display seed-8k] [--rounds 5] [--method hrt]

One Renderer per tree (HRTGL_GLSL_DIR is set while it is made and its programs compile,
at one untimed warm-up panel); each Renderer makes its own context current when called.
Prints, per tree, the median of each stage (ms) and of the total, the panel's hash (a change
meant to be exact must keep it), the commit and the load. Uses the Python of this checkout.
"""
from __future__ import annotations

import argparse
import hashlib
import os
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hrtgl import Renderer, load_display, load_scene  # noqa: E402
from hrtgl.commands.common import git_commit, positive_int  # noqa: E402
from tools.frame_ratio import add_rig_args  # noqa: E402  (the same rig options)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("trees", nargs="+", help="GLSL source directories (two or more)")
    add_rig_args(ap)
    ap.add_argument("--rounds", type=positive_int, default=5)
    ap.add_argument("--method", default="hrt")
    args = ap.parse_args()
    trees = [Path(t) for t in args.trees]
    bad = [str(t) for t in trees if not (t / "common_shading.glsl").is_file()]
    if len(trees) < 2 or bad:
        print(f"glsl_ab: needs two or more GLSL directories (not GLSL trees: {bad or 'none'})", file=sys.stderr)
        return 2
    w, h = args.view_size
    scene, display = load_scene(args.scene), load_display(args.display)
    loads = [os.getloadavg()[0]]
    renderers, hashes = [], {}
    saved = os.environ.get("HRTGL_GLSL_DIR")
    try:
        for t in trees:
            os.environ["HRTGL_GLSL_DIR"] = str(t.resolve())
            r = Renderer(scene, display, method=args.method, views=args.views, refs=args.refs, view_size=(w, h))
            renderers.append(r)
            hashes[t] = hashlib.sha256(r.panel(0).tobytes()).hexdigest()[:10]
        if saved is None:
            os.environ.pop("HRTGL_GLSL_DIR")
        else:
            os.environ["HRTGL_GLSL_DIR"] = saved
        times = {t: {} for t in trees}
        for k in range(args.rounds):
            order = trees[k % len(trees):] + trees[:k % len(trees)]
            for t in order:
                r = renderers[trees.index(t)]
                r.panel(0)
                for stage, ms in r.timings.items():
                    times[t].setdefault(stage, []).append(ms)
    finally:
        for r in renderers:
            r.close()
    loads.append(os.getloadavg()[0])
    stages = [s for s in times[trees[0]] if s != "total"] + ["total"]
    print(f"commit {git_commit()}, {args.scene}, {args.method}, {args.views} views of {w}x{h}, {args.refs} refs, "
          f"display {args.display}, {args.rounds} rounds rotating, load {min(loads):.2f}-{max(loads):.2f}")
    print("stage".ljust(14) + "".join(str(t)[-18:].rjust(20) for t in trees))
    for s in stages:
        print(s.ljust(14) + "".join(f"{statistics.median(times[t].get(s, [0.0])):20.1f}" for t in trees))
    print("panel".ljust(14) + "".join(hashes[t].rjust(20) for t in trees))
    return 0


if __name__ == "__main__":
    sys.exit(main())
