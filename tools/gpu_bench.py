#!/usr/bin/env python3
"""The Table 3 rig on whatever OpenGL 4.3 GPU is present (through EGL): frames per
second per method and scene, and per-stage times from GL timer queries.

    tools/gpu-bench [--scenes knot,city] [--methods hrt,dibr,ecvir] [--frames 20] [--json FILE]
    tools/gpu-bench --quick          # 8 views of 256x192 on the test-small panel (a check, any machine)

Each (scene, method, panel pass) is warmed up with 2 frames, then ``--frames``
panels are rendered into an offscreen framebuffer (no readback); the fps is
frames / wall time with ctx.finish() after the last frame, the stage times are the
medians of the GL_TIME_ELAPSED queries (64-bit) around each stage. On llvmpipe
there are no timer queries: the stage times are then wall times with ctx.finish()
around each stage (the machine has no GPU; the numbers say so). It stops starting
new measurements after ``--budget`` seconds (default 540), so it ends inside 10 minutes.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hrtgl import Renderer, load_display, load_scene  # noqa: E402

TABLE3_SCENES = ("knot", "bumpy", "city", "spheres", "deep", "materials")


def bench_one(r, method: str, frames: int) -> dict:
    fbo = r.panel_framebuffer()
    for _ in range(2):                      # compile, allocate, first-touch
        r.render_to(fbo, 0, method)
    stage_ms: dict[str, list] = {}
    gpu_ms: dict[str, list] = {}
    r.ctx.finish()
    t0 = time.perf_counter()
    for f in range(frames):
        r.render_to(fbo, f, method)
        for k, v in r.timings.items():
            stage_ms.setdefault(k, []).append(v)
        for k, v in r.gpu_timings.items():
            gpu_ms.setdefault(k, []).append(v)
    r.ctx.finish()
    wall = time.perf_counter() - t0
    return {"fps": frames / wall, "frame_ms_wall": wall * 1e3 / frames,
            "stage_ms_wall": {k: statistics.median(v) for k, v in stage_ms.items()},
            "stage_ms_gpu": {k: statistics.median(v) for k, v in gpu_ms.items()},
            "panel_path": r.panel_pass_for(method)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default=",".join(TABLE3_SCENES))
    ap.add_argument("--methods", default="hrt,dibr,ecvir")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--panel-passes", default="auto,fused,two-pass",
                    help="panel passes to time for hrt and dibr (default: all three)")
    ap.add_argument("--quick", action="store_true", help="8 views of 256x192 on test-small (a check)")
    ap.add_argument("--budget", type=float, default=540.0, help="seconds after which no new measurement starts")
    ap.add_argument("--json", help="also write every number to this file")
    args = ap.parse_args(argv)
    start = time.perf_counter()
    display = load_display("test-small" if args.quick else "seed-8k")
    rig = dict(views=8, refs=3, view_size=(256, 192)) if args.quick else dict(views=100, refs=4,
                                                                                view_size=(1024, 768))
    results = []
    device = None
    for name in args.scenes.split(","):
        scene = load_scene(ROOT / "scenes" / f"{name}.toml")
        with Renderer(scene, display, **rig) as r:
            device = r.renderer_string
            if not results:
                timer = "GL timer queries" if r.timer._query is not None else \
                    "no timer queries (llvmpipe): wall times with ctx.finish()"
                print(f"device: {device}; {os.cpu_count()} CPUs; stage times: {timer}", flush=True)
                print(f"rig: {rig['views']} views of {rig['view_size'][0]}x{rig['view_size'][1]}, "
                      f"{rig['refs']} refs, panel {display.width}x{display.height}", flush=True)
            for method in args.methods.split(","):
                passes = args.panel_passes.split(",") if r.method_impl(method).reads_dense_views else ["auto"]
                for panel_pass in passes:
                    if time.perf_counter() - start > args.budget:
                        print(f"budget of {args.budget:.0f} s spent: stopping before {name} {method} {panel_pass}")
                        break
                    r.set_panel_pass(panel_pass)
                    res = bench_one(r, method, args.frames)
                    res.update(scene=name, method=method, panel_pass=panel_pass, triangles=r.geometry.triangles)
                    results.append(res)
                    stages = res["stage_ms_gpu"] or res["stage_ms_wall"]
                    text = ", ".join(f"{k} {v:.2f}" for k, v in stages.items() if k not in ("total", "readback"))
                    print(f"{name:10s} {method:5s} {panel_pass:8s} ({res['panel_path']:8s}) "
                          f"{res['fps']:8.1f} fps  {res['frame_ms_wall']:9.2f} ms/frame | {text}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps({"device": device, "rig": {**rig, "view_size": list(rig["view_size"])},
                                               "panel": list(display.size), "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
