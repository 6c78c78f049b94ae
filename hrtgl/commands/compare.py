"""``hrtgl compare``: a method's views against ECVIR from the same rig: PSNR per view,
holes, non-finite G-buffer values, per-stage timings."""
from __future__ import annotations

import sys
from pathlib import Path


from ..rig import free_space_for, resolve_rig
from ..metrics import count_nonfinite, psnr_per_view
from ..output import write_json
from ..renderer import Renderer
from .common import (add_free_space_arg, add_panel_pass_arg, add_scene_args, cpu_count, frame_range, git_commit,
                     load_inputs_and_meshes, positive_int, preflight_warnings, rig_overrides, rig_record, status_printer)


def add_parser(sub):
    p = sub.add_parser("compare", help="PSNR of HRT (or another method) against ECVIR",
                       description="Render a method and ECVIR from the same rig and report per-view PSNR "
                                   "(8-bit RGB, all pixels), mean and worst view, unfilled pixels, "
                                   "non-finite G-buffer values and per-stage timings.")
    add_scene_args(p)
    add_free_space_arg(p)
    add_panel_pass_arg(p)
    p.add_argument("--method", default="hrt", help="method to compare against ECVIR (default hrt)")
    p.add_argument("--frames", type=positive_int, metavar="K", help="number of frames (default 1)")
    p.add_argument("--json", metavar="FILE", help="write the full results as JSON")
    p.add_argument("--force", action="store_true", help="overwrite an existing --json file")
    return p


def compare_frame(r: Renderer, frame: int, method: str) -> dict:
    """One frame: the method's panel (for its timings), its views, ECVIR's views, the numbers."""
    r.panel(frame, method=method)
    result = {"frame": frame, "timings_ms": r.timings}
    if r.gpu_timings:
        result["gpu_timings_ms"] = r.gpu_timings
    views = r.views(frame, method=method)
    result["nonfinite"] = 0
    if r.method_impl(method).reads_dense_views:
        result.update(r.dense_stats(method))
        # HRT: its G-buffers; DIBR (no G-buffers): its shaded references' depth
        refs = r.gbuffers() if method == "hrt" else r.method_impl(method).reference_depths()
        result["nonfinite"] = count_nonfinite(refs)
    r.panel(frame, method="ecvir")
    result["ecvir_timings_ms"] = r.timings
    truth = r.views(frame, method="ecvir")
    p = psnr_per_view(views, truth)
    result.update(psnr=[round(float(v), 3) for v in p], mean_psnr=float(p.mean()), worst_psnr=float(p.min()),
                  worst_view=int(p.argmin()))
    return result


def run(args) -> int:
    scene, display, meshes = load_inputs_and_meshes(args)
    if args.json and Path(args.json).exists() and not args.force:
        from ..errors import HrtglError
        raise HrtglError(f"{args.json} exists; use --force to overwrite")
    frames = frame_range(args.frames)
    rig = resolve_rig(scene, display, **rig_overrides(args))
    with Renderer(scene, display, rig, method=args.method, fill=args.fill, free_space=args.free_space,
                  panel_pass=args.panel_pass, resolve=args.resolve, meshes=meshes, status=status_printer(args)) as r:
        warnings = preflight_warnings(args, scene, display, rig, meshes, frames)
        print(f"{scene.name}: {args.method} vs ecvir, {rig.views} views of {rig.view_size[0]}x{rig.view_size[1]}, "
              f"{rig.refs} refs {list(rig.ref_views)}, fill {args.fill}, resolve {args.resolve}, panel {display.width}x{display.height}, "
              f"{r.panel_pass_for(args.method)} panel pass")
        print(f"renderer: {r.renderer_string}")
        results = []
        for frame in frames:
            res = compare_frame(r, frame, args.method)
            results.append(res)
            holes = f", holes {res['holes']}, unfilled {res['unfilled']}" if "holes" in res else ""
            if "traced" in res:
                holes += f", traced {res['traced']}" + (f" (untraced {res['untraced']})" if res["untraced"] else "")
            print(f"frame {frame}: mean PSNR {res['mean_psnr']:.2f} dB, worst {res['worst_psnr']:.2f} dB "
                  f"(view {res['worst_view']}){holes}, non-finite {res['nonfinite']}")
            print("  per view: " + " ".join(f"{v:.1f}" for v in res["psnr"]))
            for name in ("timings_ms", "ecvir_timings_ms"):
                label = args.method if name == "timings_ms" else "ecvir"
                print(f"  {label} ms: " + ", ".join(f"{k} {v:.1f}" for k, v in res[name].items()))
        if args.json:
            write_json(Path(args.json), {
                "scene": str(scene.path), "display": display.name, "method": args.method, "fill": args.fill, "resolve": args.resolve,
                "free_space": free_space_for(args.free_space, args.resolve), "panel_pass": args.panel_pass,
                "panel_path": r.panel_pass_for(args.method), "rig": rig_record(rig),
                "renderer": r.renderer_string, "cpu_count": cpu_count(), "commit": git_commit(),
                "command": sys.argv, "warnings": warnings, "frames": results})
    return 0
