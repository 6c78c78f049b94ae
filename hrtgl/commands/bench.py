"""``hrtgl bench``: the seed's tables and figures as named sweeps (hrtgl/bench/):
raw results as JSON, PNG charts and markdown tables, resumable."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import HrtglError
from .common import positive_int, view_size


def int_list(text: str) -> list[int]:
    return [positive_int(t) for t in _items(text)]


def size_list(text: str) -> list[tuple[int, int]]:
    return [view_size(t) for t in _items(text)]


def float_list(text: str) -> list[float]:
    out = []
    for t in _items(text):
        try:
            v = float(t)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{t}' is not a number") from None
        if not 0.0 <= v <= 65504.0:   # the G-buffer keeps shininess as float16
            raise argparse.ArgumentTypeError(f"'{t}': shininess must be in 0..65504")
        out.append(v)
    return out


def name_list(text: str) -> list[str]:
    return list(_items(text))


def _items(text: str):
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise argparse.ArgumentTypeError(f"'{text}': give a comma-separated list")
    return items


def add_parser(sub):
    from ..bench import NAMES
    p = sub.add_parser(
        "bench", help="speed and accuracy sweeps (the seed's Tables 3-4, Figs. 10-14), JSON + charts",
        description="Run named sweeps and write <out>/results.json (every measurement: per-stage median "
                    "times, PSNR against ECVIR, GL renderer, CPU count, commit), PNG charts and tables.md. "
                    "Reruns resume: measurements already in results.json (same GL renderer, at least as many "
                    "frames) are kept; --force starts anew. Sweeps: " + ", ".join(NAMES) + ".")
    p.add_argument("sweeps", nargs="+", metavar="SWEEP", help="table3, table4, fig10, scenes, fig12, fig13, fig14-views, "
                   "fig14-size, fig14-refs, fig14-triangles, all (every sweep), charts (redraw only)")
    p.add_argument("--out", metavar="DIR", help="output folder (default out/bench, or out/bench-quick with --quick)")
    p.add_argument("--quick", action="store_true", help="tiny sizes (test-small panel, a few small views): seconds")
    p.add_argument("--frames", type=positive_int, metavar="K", help="timed frames after the warm-up, median kept "
                   "(default 3; 1 with --quick)")
    p.add_argument("--warmup", type=int, choices=range(0, 10), metavar="W", help="untimed first frames (default 1)")
    p.add_argument("--display", metavar="PROFILE", help="display profile (default seed-8k; test-small with --quick)")
    p.add_argument("--scene-dir", metavar="DIR", default="scenes", help="folder of the shipped scenes (default scenes)")
    p.add_argument("--scenes", type=name_list, metavar="A,B", help="scenes (file stems) of Table 3/4 and Fig. 10 "
                   "(default every scene in --scene-dir)")
    p.add_argument("--methods", type=name_list, metavar="A,B", help="methods (default hrt,dibr,ecvir and brt "
                   "where registered)")
    p.add_argument("--view-counts", type=int_list, metavar="N,..", help="Fig. 14 (a) view counts")
    p.add_argument("--sizes", type=size_list, metavar="WxH,..", help="Fig. 14 (b) view sizes")
    p.add_argument("--ref-counts", type=int_list, metavar="M,..", help="Fig. 12 / Fig. 14 reference counts")
    p.add_argument("--blocks", type=int_list, metavar="B,..", help="Fig. 14 city sizes (B x B blocks, ~870 B^2 "
                   "triangles)")
    p.add_argument("--shininess", type=float_list, metavar="S,..", help="Fig. 13 shininess values")
    p.add_argument("--readme", metavar="FILE", help="also replace the generated block of FILE (README.md) with "
                   "the tables and charts")
    from ..rig import DEFAULT_RESOLVE, RESOLVES
    from ..stages.shade import PANEL_PASS_CHOICES
    p.add_argument("--resolve", choices=RESOLVES, default=DEFAULT_RESOLVE,
                   help=f"HRT's pixels no reference saw: fill or trace (default {DEFAULT_RESOLVE})")
    p.add_argument("--panel-pass", choices=PANEL_PASS_CHOICES, default="auto",
                   help="fused, two-pass or auto (default): how hrt and dibr make the panel")
    p.add_argument("--force", action="store_true", help="discard an existing results.json and start anew")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args) -> int:
    from .. import bench
    from ..methods import REGISTRY
    bench.pyplot()   # the charts' matplotlib (the bench extra), before anything is measured
    for m in args.methods or ():
        if m not in REGISTRY:
            raise HrtglError(f"--methods {m}: must be one of {', '.join(REGISTRY)}")
    names = bench.expand(args.sweeps)
    make = bench.Settings.quick if args.quick else bench.Settings.full
    settings = make(frames=args.frames, warmup=args.warmup, display=args.display, scene_dir=Path(args.scene_dir),
                    table_scenes=args.scenes, methods=args.methods, views_list=args.view_counts,
                    sizes=args.sizes, refs_list=args.ref_counts, blocks=args.blocks, shininess=args.shininess,
                    resolve=args.resolve, panel_pass=args.panel_pass)
    out = Path(args.out) if args.out else Path("out") / ("bench-quick" if args.quick else "bench")
    with bench.Bench(out, settings, force=args.force, progress=not args.no_progress) as b:
        print(f"renderer: {b.renderer}; {b.state['commit'] or 'no commit'}"
              f"{' (uncommitted changes)' if b.state['dirty'] else ''}; results: {b.results.path}")
        data = b.run(names)
    done = bench.write_outputs(data, out, Path(args.readme) if args.readme else None)
    sys.stdout.write(bench.tables_markdown(data, done["summary"], str(out)))
    print(f"wrote {out / bench.RESULTS}, {out / bench.TABLES} and {len(done['charts'])} charts"
          + (f"; updated {args.readme}" if args.readme else ""))
    return 0
