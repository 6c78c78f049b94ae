"""``hrtgl batch``: frames A..B-1 of a scene sharded across Dask distributed workers (and, with
--video, the finished frames encoded into one video)."""
from __future__ import annotations

import sys
from pathlib import Path

from .common import (add_batch_args, batch_job, check_batch_args, cpu_count, load_inputs_and_meshes, positive_int,
                     preflight_warnings, rig_overrides, video_target)


def add_parser(sub):
    p = sub.add_parser("batch", help="render frames on Dask workers (several machines or local processes)",
                       description="Render frames A to B-1 as panel PNGs (with --quilt also quilts), one Dask "
                                   "task per frame, on the workers of a Dask scheduler, or without --scheduler "
                                   "on a local cluster of worker processes. Frames whose PNGs are already "
                                   "complete are kept (resume); every file is written atomically.")
    add_batch_args(p)
    p.add_argument("--frames", default="0:", metavar="A:B",
                   help="frames A to B-1 (default 0: = every frame of the scene's [animation])")
    p.add_argument("--video", metavar="FILE",
                   help="once every frame is complete, also encode the panels (with --quilt the quilts) in "
                        "frame order into one video (.mp4, .mkv or .mov; needs PyAV; as hrtgl render --video)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="a running Dask scheduler (default: start a local cluster of worker processes)")
    p.add_argument("--workers", type=positive_int, default=2, metavar="N",
                   help="local worker processes to start; with --scheduler, workers to wait for (default 2)")
    return p


def run(args) -> int:
    from ..rig import resolve_rig
    from ..distributed import parse_frames, run_batch
    scene, display, meshes = load_inputs_and_meshes(args)
    check_batch_args(args)
    frames = parse_frames(args.frames, scene.frames)
    job = batch_job(args, scene, display, resolve_rig(scene, display, **rig_overrides(args)))
    video = None
    if args.video is not None:
        from ..output import refuse_overwrite
        video = video_target(job, args.video)[0]
        refuse_overwrite([video], args.force)
    warnings = preflight_warnings(args, scene, display, job.rig, meshes, frames)
    out = Path(args.out) if args.out else Path("out") / scene.name
    record = job.record(sys.argv)
    record.update(frame_range=[frames.start, frames.stop], client_cpu_count=cpu_count(), warnings=warnings)
    result = run_batch(job, frames, out, scheduler=args.scheduler, workers=args.workers, force=args.force,
                       record=record, progress=not args.no_progress,
                       say=lambda text: print(text, file=sys.stderr, flush=True))
    rendered = len(result["rendered"])
    if video is not None:   # from the PNGs, in frame order, once all are complete (kept ones too)
        from ..distributed import encode_video
        from ..output import write_json
        from ..video import DEFAULT_FPS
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
