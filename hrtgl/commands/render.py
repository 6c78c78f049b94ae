"""``hrtgl render``: panel images (and optionally quilts of the views) for K frames, or one video of them."""
from __future__ import annotations

import json
import sys
from pathlib import Path

from .. import __version__
from ..errors import HrtglError
from ..output import (input_params, make_quilt, prepare_out_dir, quilt_grid, quilt_name, refuse_overwrite,
                      remove_stale_temps, verify_png, write_json, write_png)
from ..renderer import Renderer
from ..rig import free_space_for, resolve_rig
from ..video import DEFAULT_FPS, fps_arg
from .common import (add_free_space_arg, add_panel_pass_arg, add_scene_args, cpu_count, frame_range, git_commit,
                     load_inputs_and_meshes, positive_int, preflight_warnings, rig_overrides, rig_record)


def add_parser(sub):
    p = sub.add_parser("render", help="render panel images headless",
                       description="Render interleaved panel images (and with --save-views the views "
                                   "as quilts) to an output folder, with a render.json of parameters "
                                   "and per-stage timings; or, with --video, the panels (with --quilt the "
                                   "quilts) of all frames as one video file.")
    add_scene_args(p)
    add_free_space_arg(p)
    add_panel_pass_arg(p)
    p.add_argument("--method", default="hrt", help="hrt (default), ecvir, or another registered method")
    p.add_argument("--frames", type=positive_int, metavar="K", help="number of frames (default 1)")
    p.add_argument("--out", metavar="DIR", help="output folder (default out/<scene name>)")
    p.add_argument("--save-views", "--quilt", dest="save_views", action="store_true",
                   help="also write the views as one quilt PNG per frame (Looking Glass layout)")
    p.add_argument("--video", metavar="FILE",
                   help="write the frames as one video (.mp4, .mkv or .mov; needs PyAV) instead of PNGs: the "
                        "panels losslessly, or with --quilt the quilts as 4:2:0 H.264 (FILE gets the quilt "
                        "name's _qs{cols}x{rows}a{aspect}); the record goes to FILE.json")
    p.add_argument("--fps", type=fps_arg, metavar="FPS",
                   help=f"frame rate of the --video (default {DEFAULT_FPS:g})")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs (start the batch over)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted batch in --out: keep the frames its render.json records "
                        "once they verify (decode, size, SHA-256), render the others")
    return p


def output_names(scene_name: str, frame: int, frames: int, n: int, size) -> tuple[str, str]:
    cols, rows = quilt_grid(n, *size)
    stem = scene_name if frames == 1 else f"{scene_name}_{frame:04d}"
    return f"panel_{frame:04d}.png", quilt_name(stem, cols, rows, *size, views=n)


def batch_params(args, scene, display, rig) -> dict:
    """What a resumed batch must share with the batch it continues (JSON-normalized)."""
    return input_params(scene, display, rig, method=args.method, fill=args.fill,
                        free_space=free_space_for(args.free_space, args.resolve),
                        resolve=args.resolve, save_views=bool(args.save_views), fit=bool(getattr(args, "fit", False)))


def verified_frames(out: Path, params: dict, names: dict, panel_shape, quilt_shape) -> tuple[dict, list, bool]:
    """Frames of the batch recorded in out/render.json whose files still verify.

    Returns (kept {frame: entry}, failed [(frame, why)], found a render.json). Raises
    HrtglError when the batch there was made with other parameters."""
    path = out / "render.json"
    if not path.exists():
        return {}, [], False
    try:
        old = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise HrtglError(f"{path}: cannot resume: not a readable render.json ({exc}); "
                         "use --force to start the batch over") from None
    old_params = old.get("params") if isinstance(old, dict) else None
    if not isinstance(old_params, dict):
        raise HrtglError(f"{path}: cannot resume: it records no batch parameters (written by an older hrtgl?); "
                         "use --force to start the batch over")
    for key, value in params.items():
        there = old_params.get(key)
        if there != value:
            if isinstance(value, dict) and isinstance(there, dict):   # name the sub-key that differs
                sub = next(k for k in sorted(set(value) | set(there)) if value.get(k) != there.get(k))
                key, there, value = f"{key}.{sub}", there.get(sub), value.get(sub)
            raise HrtglError(f"{path}: cannot resume: that batch has {key} = {there!r}, this run {value!r}; "
                             "use --force to start over, or another --out")
    kept, failed = {}, []
    for entry in old.get("frames", []):
        frame = entry.get("frame") if isinstance(entry, dict) else None
        if not isinstance(frame, int) or frame not in names:
            continue
        panel_name, quilt_file = names[frame]
        if entry.get("panel") != panel_name:
            failed.append((frame, f"recorded as {entry.get('panel')!r}"))
            continue
        why = verify_png(out / panel_name, panel_shape, entry.get("panel_sha256"))
        if why is None and params["save_views"]:
            why = (verify_png(out / quilt_file, quilt_shape, entry.get("quilt_sha256"))
                   if entry.get("quilt") == quilt_file else f"quilt recorded as {entry.get('quilt')!r}")
        if why is None:
            kept[frame] = entry
        else:
            failed.append((frame, why))
    return kept, failed, True


def run(args) -> int:
    from tqdm import tqdm
    scene, display, meshes = load_inputs_and_meshes(args)
    frames = frame_range(args.frames)
    Renderer._check_method(args.method)   # before anything is created
    Renderer._check_fill(args.fill)
    if args.resume and args.force:
        raise HrtglError("--resume and --force: give one (--resume continues a batch, --force starts it over)")
    if args.video is None and args.fps is not None:
        raise HrtglError("--fps: only with --video FILE")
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
    rig = resolve_rig(scene, display, **rig_overrides(args))
    display.check_views(rig.views)
    if args.video is not None:
        return render_video(args, scene, display, rig, frames)
    names = {f: output_names(scene.name, f, len(frames), rig.views, rig.view_size) for f in frames}
    targets = [out / "render.json"] + [out / p for p, _ in names.values()]
    if args.save_views:
        targets += [out / q for _, q in names.values()]
    out = prepare_out_dir(out)
    params = batch_params(args, scene, display, rig)
    kept, failed, found = {}, [], False
    if args.resume:
        kept, failed, found = verified_frames(out, params, names, (display.height, display.width, 3),
                                              _quilt_shape(rig))
    if not found:
        refuse_overwrite(targets, args.force, hint="or --resume to continue the batch it belongs to"
                         if not args.resume else "")
    if args.resume:
        removed = remove_stale_temps([out / t.name for t in targets])
        why = "; ".join(f"frame {f}: {w}" for f, w in failed[:3]) + (" ..." if len(failed) > 3 else "")
        print(f"resume {out}: {len(kept)} of {len(frames)} frames verified"
              + (f", {len(failed)} failed verification and are rendered again ({why})" if failed else "")
              + (f", {removed} unfinished temporary files removed" if removed else ""), file=sys.stderr)
    record = {
        "hrtgl": __version__, "commit": git_commit(), "command": sys.argv,
        "scene": str(scene.path), "display": display.name, "method": args.method, "fill": args.fill,
        "resolve": args.resolve,
        "free_space": free_space_for(args.free_space, args.resolve), "panel_pass": args.panel_pass,
        "rig": rig_record(rig),
        "panel_size": list(display.size), "renderer": None, "cpu_count": cpu_count(),
        "params": params, "warnings": [], "frames": [],
    }
    done = dict(kept)
    todo = [f for f in frames if f not in done]
    if not todo:
        print(out / names[frames[-1]][0])
        print(f"all {len(frames)} frames verified; nothing to render")
        return 0
    with Renderer(scene, display, rig, method=args.method, fill=args.fill, free_space=args.free_space,
                  panel_pass=args.panel_pass, resolve=args.resolve, meshes=meshes) as r:
        record["warnings"] = preflight_warnings(args, scene, display, rig, meshes, frames)
        record["renderer"] = r.renderer_string
        record["panel_path"] = r.panel_pass_for()
        bar = tqdm(todo, desc="render", unit="frame", disable=len(todo) == 1, file=sys.stderr)
        for frame in bar:
            panel_name, quilt_file = names[frame]
            panel = r.panel(frame)
            timings = r.timings
            try:
                entry = {"frame": frame, "panel": panel_name, "panel_sha256": write_png(out / panel_name, panel),
                         "timings_ms": timings}
                if r.method_impl().reads_dense_views:
                    entry["dense"] = r.dense_stats(args.method)   # holes, unfilled, traced, untraced
                if args.save_views:
                    entry["quilt"] = quilt_file
                    entry["quilt_sha256"] = write_png(out / quilt_file, make_quilt(r.views(frame)))
                done[frame] = entry
                record["frames"] = [done[f] for f in sorted(done)]
                write_json(out / "render.json", record)
            except HrtglError as exc:
                complete = len(done) - (frame in done)
                raise HrtglError(f"{exc}; frame {frame} is not complete, the {complete} complete frames are kept "
                                 f"in {out} (rerun with --resume to finish)") from None
        last = done[todo[-1]]
        print(out / last["panel"])
        stages = ", ".join(f"{k} {v:.1f}" for k, v in last["timings_ms"].items() if k != "readback")
        print(f"{r.renderer_string}; {args.method}, {rig.views} views of {rig.view_size[0]}x{rig.view_size[1]}, "
              f"{rig.refs} refs, panel {display.width}x{display.height} ({r.panel_pass_for()} panel pass)")
        print(f"ms per stage: {stages}")
    return 0


def render_video(args, scene, display, rig, frames: range) -> int:
    """``--video FILE``: every frame's panel (or with --quilt its quilt) into one video, written
    atomically (hrtgl.video), then FILE.json with the parameters and per-frame timings."""
    from tqdm import tqdm
    from ..quilts import quilt_video_path
    from ..video import ENCODINGS, VideoWriter
    kind = "quilt" if args.save_views else "panel"
    path = Path(args.video)
    if kind == "quilt":
        cols, rows = quilt_grid(rig.views, *rig.view_size)
        path = quilt_video_path(path, cols, rows, rig.view_size, rig.views)
        size = (cols * rig.view_size[0], rows * rig.view_size[1])
    else:
        size = display.size
    ENCODINGS[kind].check_size(*size, path)
    prepare_out_dir(path.parent)
    sidecar = path.with_name(path.name + ".json")
    refuse_overwrite([path, sidecar], args.force)
    record = {
        "hrtgl": __version__, "commit": git_commit(), "command": sys.argv,
        "scene": str(scene.path), "display": display.name, "method": args.method, "fill": args.fill,
        "resolve": args.resolve, "free_space": free_space_for(args.free_space, args.resolve), "panel_pass": args.panel_pass,
        "rig": rig_record(rig), "panel_size": list(display.size), "renderer": None, "cpu_count": cpu_count(),
        "params": batch_params(args, scene, display, rig), "video": None, "frames": [],
    }
    with Renderer(scene, display, rig, method=args.method, fill=args.fill, free_space=args.free_space,
                  panel_pass=args.panel_pass, resolve=args.resolve) as r:
        record["renderer"] = r.renderer_string
        record["panel_path"] = r.panel_pass_for()
        try:
            with VideoWriter(path, kind, fps=args.fps or DEFAULT_FPS) as video:
                for frame in tqdm(frames, desc="render", unit="frame", disable=len(frames) == 1, file=sys.stderr):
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


def _quilt_shape(rig) -> tuple[int, int, int]:
    cols, rows = quilt_grid(rig.views, *rig.view_size)
    return (rows * rig.view_size[1], cols * rig.view_size[0], 3)
