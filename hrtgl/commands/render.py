"""``hrtgl render``: panel images (and optionally quilts of the views) for K frames, or one video of them."""
from __future__ import annotations

import sys
from pathlib import Path

from ..errors import HrtglError
from ..manifest import RENDER_MANIFEST, Manifest, Resumed, resume, write_frame
from ..output import make_quilt, png_bytes, prepare_out_dir, refuse_overwrite, remove_stale_temps, write_json
from ..rig import resolve_rig
from .common import (add_batch_args, batch_job, check_batch_args, cpu_count, frame_range, load_inputs_and_meshes,
                     positive_int, preflight_warnings, rig_overrides, status_printer, video_target)


def add_parser(sub):
    p = sub.add_parser("render", help="render panel images headless",
                       description="Render interleaved panel images (and with --save-views the views "
                                   "as quilts) to an output folder, with a render.json of parameters "
                                   "and per-stage timings; or, with --video, the panels (with --quilt the "
                                   "quilts) of all frames as one video file.")
    add_batch_args(p)
    p.add_argument("--frames", type=positive_int, metavar="K", help="number of frames (default 1)")
    p.add_argument("--video", metavar="FILE",
                   help="write the frames as one video (.mp4, .mkv or .mov; needs PyAV) instead of PNGs: the "
                        "panels losslessly, or with --quilt the quilts as 4:2:0 H.264 (FILE gets the quilt "
                        "name's _qs{cols}x{rows}a{aspect}); the record goes to FILE.json")
    return p


def run(args) -> int:
    from tqdm import tqdm
    scene, display, meshes = load_inputs_and_meshes(args)
    frames = frame_range(args.frames)
    check_batch_args(args)   # before anything is created
    if args.video is not None:
        from ..video import require_av, video_format
        require_av()
        video_format(args.video)
        if args.out is not None or args.resume:
            flag = "--out" if args.out is not None else "--resume"
            raise HrtglError(f"--video and {flag}: a video is written whole, in one go, instead of the PNG "
                             "frames of an --out folder")
    out = Path(args.out) if args.out else Path("out") / scene.name
    # inputs, rig, display and output folder are checked before a GL context exists
    job = batch_job(args, scene, display, resolve_rig(scene, display, **rig_overrides(args)))
    rig = job.rig
    if args.video is not None:
        return render_video(args, job, frames)
    numbered = len(frames) > 1
    targets = [out / RENDER_MANIFEST] + job.outputs(out, frames, numbered)
    out = prepare_out_dir(out)
    params = job.params()
    found = resume(job, params, out, RENDER_MANIFEST, frames, numbered) if args.resume else Resumed({}, [], False)
    if not found.found:
        refuse_overwrite(targets, args.force, hint="or --resume to continue the batch it belongs to"
                         if not args.resume else "")
    if args.resume:
        removed = remove_stale_temps(targets)
        failed = found.failed
        why = "; ".join(f"frame {f}: {w}" for f, w in failed[:3]) + (" ..." if len(failed) > 3 else "")
        print(f"resume {out}: {len(found.kept)} of {len(frames)} frames verified"
              + (f", {len(failed)} failed verification and are rendered again ({why})" if failed else "")
              + (f", {removed} unfinished temporary files removed" if removed else ""), file=sys.stderr)
    record = job.record(sys.argv)
    record.update(renderer=None, cpu_count=cpu_count(), params=params, warnings=[], frames=[])
    manifest = Manifest(out / RENDER_MANIFEST, record, dict(found.kept))
    todo = [f for f in frames if f not in manifest.done]
    if not todo:
        print(out / job.files(frames[-1], numbered)[0])
        print(f"all {len(frames)} frames verified; nothing to render")
        return 0
    with job.renderer(meshes=meshes, status=status_printer(args)) as r:
        record["warnings"] = preflight_warnings(args, scene, display, rig, meshes, frames)
        record["renderer"] = r.renderer_string
        record["panel_path"] = r.panel_pass_for()
        bar = tqdm(todo, desc="render", unit="frame", disable=args.no_progress or len(todo) == 1, file=sys.stderr)
        for frame in bar:
            panel = r.panel(frame)
            timings = r.timings
            try:
                dense = r.dense_stats(args.method) if r.method_impl().reads_dense_views else None
                quilt = png_bytes(make_quilt(r.views(frame))) if job.quilt else None
                entry = write_frame(out, frame, job.files(frame, numbered), png_bytes(panel), quilt)
                entry["timings_ms"] = timings
                if dense is not None:
                    entry["dense"] = dense   # holes, unfilled, traced, untraced
                manifest.add(entry)
            except HrtglError as exc:
                complete = len(manifest.done) - (frame in manifest.done)
                raise HrtglError(f"{exc}; frame {frame} is not complete, the {complete} complete frames are kept "
                                 f"in {out} (rerun with --resume to finish)") from None
        last = manifest.done[todo[-1]]
        print(out / last["panel"])
        stages = ", ".join(f"{k} {v:.1f}" for k, v in last["timings_ms"].items() if k != "readback")
        print(f"{r.renderer_string}; {args.method}, {rig.views} views of {rig.view_size[0]}x{rig.view_size[1]}, "
              f"{rig.refs} refs, panel {display.width}x{display.height} ({r.panel_pass_for()} panel pass)")
        print(f"ms per stage: {stages}")
    return 0


def render_video(args, job, frames: range) -> int:
    """``--video FILE``: every frame's panel (or with --quilt its quilt) into one video, written
    atomically (hrtgl.video), then FILE.json with the parameters and per-frame timings."""
    from tqdm import tqdm
    from ..video import DEFAULT_FPS, ENCODINGS, VideoWriter
    rig = job.rig
    path, kind, size = video_target(job, args.video)
    sidecar = path.with_name(path.name + ".json")
    refuse_overwrite([path, sidecar], args.force)
    record = job.record(sys.argv)
    record.update(renderer=None, cpu_count=cpu_count(), params=job.params(), video=None, frames=[])
    with job.renderer(status=status_printer(args)) as r:
        record["renderer"] = r.renderer_string
        record["panel_path"] = r.panel_pass_for()
        try:
            with VideoWriter(path, kind, fps=args.fps or DEFAULT_FPS) as video:
                for frame in tqdm(frames, desc="render", unit="frame", disable=args.no_progress or len(frames) == 1,
                                  file=sys.stderr):
                    video.write(make_quilt(r.views(frame)) if kind == "quilt" else r.panel(frame))
                    entry = {"frame": frame, "timings_ms": r.timings}
                    if r.method_impl().reads_dense_views:
                        entry["dense"] = r.dense_stats(args.method)
                    record["frames"].append(entry)
        except HrtglError as exc:
            raise HrtglError(f"{exc}; no video written (it is written whole or not at all)") from None
        record["video"] = video.record()
        write_json(sidecar, record)
        print(path)
        print(f"{r.renderer_string}; {args.method}, {rig.views} views of {rig.view_size[0]}x{rig.view_size[1]}, "
              f"{len(frames)} frames of {size[0]}x{size[1]} at {float(video.rate):g} fps, "
              f"{ENCODINGS[kind].description}")
    return 0
