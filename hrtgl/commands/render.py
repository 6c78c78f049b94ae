"""``hrtgl render``: panel images (and optionally quilts of the views) for K frames."""
from __future__ import annotations

import sys
from pathlib import Path

from .. import __version__
from ..output import make_quilt, prepare_out_dir, quilt_grid, quilt_name, refuse_overwrite, write_json, write_png
from ..renderer import Renderer
from .common import add_scene_args, cpu_count, frame_range, git_commit, load_inputs, positive_int, rig_overrides


def add_parser(sub):
    p = sub.add_parser("render", help="render panel images headless",
                       description="Render interleaved panel images (and with --save-views the views "
                                   "as quilts) to an output folder, with a render.json of parameters "
                                   "and per-stage timings.")
    add_scene_args(p)
    p.add_argument("--method", default="hrt", help="hrt (default), ecvir, or another registered method")
    p.add_argument("--frames", type=positive_int, metavar="K", help="number of frames (default 1)")
    p.add_argument("--out", metavar="DIR", help="output folder (default out/<scene name>)")
    p.add_argument("--save-views", "--quilt", dest="save_views", action="store_true",
                   help="also write the views as one quilt PNG per frame (Looking Glass layout)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    return p


def output_names(scene_name: str, frame: int, frames: int, n: int, size) -> tuple[str, str]:
    cols, rows = quilt_grid(n, *size)
    stem = scene_name if frames == 1 else f"{scene_name}_{frame:04d}"
    return f"panel_{frame:04d}.png", quilt_name(stem, cols, rows, *size, views=n)


def run(args) -> int:
    from tqdm import tqdm
    scene, display = load_inputs(args)
    frames = frame_range(args.frames, scene)
    out = Path(args.out) if args.out else Path("out") / scene.name
    with Renderer(scene, display, method=args.method, fill=args.fill, **rig_overrides(args)) as r:
        rig = r.rig
        names = [output_names(scene.name, f, len(frames), rig.views, rig.view_size) for f in frames]
        targets = [out / "render.json"] + [out / p for p, _ in names]
        if args.save_views:
            targets += [out / q for _, q in names]
        out = prepare_out_dir(out)
        refuse_overwrite(targets, args.force)
        record = {
            "hrtgl": __version__, "commit": git_commit(), "command": sys.argv,
            "scene": str(scene.path), "display": display.name, "method": args.method, "fill": args.fill,
            "rig": {"views": rig.views, "refs": rig.refs, "ref_views": list(rig.ref_views),
                    "zero_parallax": rig.zero_parallax, "viewing_angle": rig.viewing_angle,
                    "spacing": rig.spacing, "view_size": list(rig.view_size)},
            "panel_size": list(display.size), "renderer": r.renderer_string, "cpu_count": cpu_count(),
            "frames": [],
        }
        bar = tqdm(frames, desc="render", unit="frame", disable=len(frames) == 1, file=sys.stderr)
        for frame, (panel_name, quilt_file) in zip(bar, names):
            panel = r.panel(frame)
            timings = r.timings
            write_png(out / panel_name, panel)
            entry = {"frame": frame, "panel": panel_name, "timings_ms": timings}
            if args.save_views:
                write_png(out / quilt_file, make_quilt(r.views(frame)))
                entry["quilt"] = quilt_file
            record["frames"].append(entry)
            write_json(out / "render.json", record)
        last = record["frames"][-1]
        print(out / last["panel"])
        stages = ", ".join(f"{k} {v:.1f}" for k, v in last["timings_ms"].items() if k != "readback")
        print(f"{r.renderer_string}; {args.method}, {rig.views} views of {rig.view_size[0]}x{rig.view_size[1]}, "
              f"{rig.refs} refs, panel {display.width}x{display.height}")
        print(f"ms per stage: {stages}")
    return 0
