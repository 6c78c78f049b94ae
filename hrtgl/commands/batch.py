"""``hrtgl batch``: frames A..B-1 of a scene sharded across Dask distributed workers (and, with
--video, the finished frames encoded into one video)."""
from __future__ import annotations

import sys
from pathlib import Path

from .. import __version__
from ..errors import HrtglError
from ..video import DEFAULT_FPS, fps_arg
from .common import (add_scene_args, cpu_count, git_commit, load_inputs_and_meshes, positive_int, preflight_warnings,
                     rig_overrides, rig_record)


def add_parser(sub):
    p = sub.add_parser("batch", help="render frames on Dask workers (several machines or local processes)",
                       description="Render frames A to B-1 as panel PNGs (with --quilt also quilts), one Dask "
                                   "task per frame, on the workers of a Dask scheduler, or without --scheduler "
                                   "on a local cluster of worker processes. Frames whose PNGs are already "
                                   "complete are kept (resume); every file is written atomically.")
    add_scene_args(p)
    p.add_argument("--method", default="hrt", help="hrt (default), ecvir, or another registered method")
    p.add_argument("--frames", default="0:", metavar="A:B",
                   help="frames A to B-1 (default 0: = every frame of the scene's [animation])")
    p.add_argument("--out", metavar="DIR", help="output folder (default out/<scene name>)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="a running Dask scheduler (default: start a local cluster of worker processes)")
    p.add_argument("--workers", type=positive_int, default=2, metavar="N",
                   help="local worker processes to start; with --scheduler, workers to wait for (default 2)")
    p.add_argument("--quilt", action="store_true", help="also write each frame's views as a quilt PNG")
    p.add_argument("--video", metavar="FILE",
                   help="once every frame is complete, also encode the panels (with --quilt the quilts) in "
                        "frame order into one video (.mp4, .mkv or .mov; needs PyAV; as hrtgl render --video)")
    p.add_argument("--fps", type=fps_arg, metavar="FPS", help=f"frame rate of the --video (default {DEFAULT_FPS:g})")
    p.add_argument("--force", action="store_true",
                   help="render again frames that are already complete (and overwrite the --video)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def run(args) -> int:
    from ..rig import resolve_rig
    from ..distributed import Job, parse_frames, run_batch
    from ..methods import REGISTRY
    if args.method not in REGISTRY:
        raise HrtglError(f"--method {args.method}: must be one of {', '.join(REGISTRY)}")
    scene, display, meshes = load_inputs_and_meshes(args)
    frames = parse_frames(args.frames, scene.frames)
    rig = resolve_rig(scene, display, **rig_overrides(args))
    display.check_views(rig.views)
    if args.video is None and args.fps is not None:
        raise HrtglError("--fps: only with --video FILE")
    video = check_video(args, rig) if args.video is not None else None
    warnings = preflight_warnings(args, scene, display, rig, meshes, frames)
    job = Job(scene=scene, display=display, rig=rig, method=args.method, fill=args.fill, resolve=args.resolve,
              quilt=args.quilt)
    out = Path(args.out) if args.out else Path("out") / scene.name
    record = {
        "hrtgl": __version__, "commit": git_commit(), "command": sys.argv,
        "scene": str(scene.path), "display": display.name, "method": args.method, "fill": args.fill, "resolve": args.resolve,
        "rig": rig_record(rig),
        "panel_size": list(display.size), "frame_range": [frames.start, frames.stop],
        "client_cpu_count": cpu_count(), "warnings": warnings,
    }
    result = run_batch(job, frames, out, scheduler=args.scheduler, workers=args.workers, force=args.force,
                       record=record, progress=not args.no_progress,
                       say=lambda text: print(text, file=sys.stderr, flush=True))
    rendered = len(result["rendered"])
    if video is not None:   # from the PNGs, in frame order, once all are complete (kept ones too)
        from ..distributed import encode_video
        from ..output import write_json
        result["video"] = encode_video(job, frames, out, video, fps=args.fps or DEFAULT_FPS,
                                       progress=not args.no_progress)
        write_json(out / "batch.json", result)
    print(out / "batch.json")
    per = ", ".join(f"{w} {n}" for w, n in sorted(result["workers"].items()))
    wall = f" in {result['wall_s']:.1f} s" if "wall_s" in result else ""
    print(f"{rendered} frames rendered{wall}, {len(result['skipped'])} kept; frames per worker: {per or 'none'}")
    if video is not None:
        print(f"{video}: {len(frames)} frames at {result['video']['fps']:g} fps, {result['video']['description']}")
    return 0


def check_video(args, rig) -> Path:
    """The --video path (with the quilt name for --quilt), checked before anything renders."""
    from ..output import prepare_out_dir, quilt_grid, refuse_overwrite
    from ..quilts import quilt_video_path
    from ..video import ENCODINGS, require_av, video_format
    require_av()
    path = Path(args.video)
    video_format(path)
    if args.quilt:
        cols, rows = quilt_grid(rig.views, *rig.view_size)
        path = quilt_video_path(path, cols, rows, rig.view_size, rig.views)
        ENCODINGS["quilt"].check_size(cols * rig.view_size[0], rows * rig.view_size[1], path)
    prepare_out_dir(path.parent)
    refuse_overwrite([path], args.force)
    return path
