#!/usr/bin/env python3
"""Measure the per-sample cost of both panel paths on this machine and write the
constants the 'auto' panel pass uses (hrtgl/stages/panel_cost.json).

    .venv/bin/python tools/panel_pass_cost.py [--scene scenes/knot.toml] [--rounds 3] [--out FILE]
    .venv/bin/python tools/panel_pass_cost.py --check     # print, write nothing

For HRT and DIBR, in one process and in rounds (same load for each path): the
fused pass (ns per panel subpixel), the shading of the dense pixels into a colour
array (ns per shaded sample: every one for DIBR, for an HRT panel frame the ones the
panel shows) and the colour interleave (ns per panel subpixel), at
two rigs (the seed's 100 views of 1024x768 and 24 views of 320x240, the 8K
panel); medians over rounds, the constants from the seed rig. It also checks that
both paths give the same panel, and prints what the cost model predicts at each
rig next to what was measured.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hrtgl import Renderer, load_display, load_scene  # noqa: E402
from hrtgl.stages.shade import PANEL_COST_FILE, choose_panel_pass  # noqa: E402

RIGS = {"seed": dict(views=100, view_size=(1024, 768)), "small": dict(views=24, view_size=(320, 240))}
FUSED_STAGE = {"hrt": "shade_interleave", "dibr": "warp_interleave"}
SHADE_STAGE = {"hrt": "shade", "dibr": "warp_colors"}


def measure(scene, display, rig: dict, rounds: int) -> dict:
    out = {}
    with Renderer(scene, display, refs=4, **rig) as r:
        w, h = r.rig.view_size
        pixels = r.rig.views * w * h
        shaded = {"hrt": r.method_impl("hrt").shown_samples().count, "dibr": pixels}
        subpixels = 3 * display.size[0] * display.size[1]
        for method in ("hrt", "dibr"):
            times = {"fused": [], "shade": [], "interleave": []}
            panels = {}
            for path in ("fused", "two-pass"):   # warm-up: compile, allocate
                r.set_panel_pass(path)
                r.render_to(r.panel_framebuffer(), 0, method)
            for _ in range(rounds):
                for path in ("fused", "two-pass"):
                    r.set_panel_pass(path)
                    panels[path] = r.panel(0, method)
                    t = r.timings
                    if path == "fused":
                        times["fused"].append(t[FUSED_STAGE[method]])
                    else:
                        times["shade"].append(t[SHADE_STAGE[method]])
                        times["interleave"].append(t["interleave"])
            med = {k: statistics.median(v) for k, v in times.items()}
            out[method] = {
                "fused_ms": med["fused"], "shade_ms": med["shade"], "interleave_ms": med["interleave"],
                "fused_ns_per_subpixel": med["fused"] * 1e6 / subpixels,
                "shade_ns_per_sample": med["shade"] * 1e6 / shaded[method],
                "interleave_ns_per_subpixel": med["interleave"] * 1e6 / subpixels,
                "identical_panels": bool((panels["fused"] == panels["two-pass"]).all()),
                "view_pixels": pixels, "shaded_samples": shaded[method], "panel_subpixels": subpixels,
            }
    return out


def git_commit() -> str | None:
    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip() or None
    except (OSError, subprocess.CalledProcessError):
        return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "knot.toml"))
    ap.add_argument("--display", default="seed-8k")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "hrtgl" / "stages" / PANEL_COST_FILE))
    ap.add_argument("--check", action="store_true", help="print the measurements, write nothing")
    args = ap.parse_args(argv)
    scene, display = load_scene(args.scene), load_display(args.display)
    load = os.getloadavg()[0]
    measured = {name: measure(scene, display, rig, args.rounds) for name, rig in RIGS.items()}
    renderer = None
    with Renderer(scene, display, views=2, refs=1, view_size=(16, 16)) as r:
        renderer = r.renderer_string
    cost = {
        "about": "ns per sample of the two panel paths (stages/shade.py choose_panel_pass), "
                 "measured by tools/panel_pass_cost.py at the seed rig; regenerate with that tool",
        "renderer": renderer, "cpus": os.cpu_count(), "commit": git_commit(),
        "load_average_1min": round(load, 2), "scene": Path(args.scene).name, "rounds": args.rounds,
        "measured_at": time.strftime("%Y-%m-%d %H:%M"),
        "methods": {m: {k: round(v, 3) for k, v in measured["seed"][m].items()
                        if k.endswith(("_per_subpixel", "_per_sample"))} for m in ("hrt", "dibr")},
        "rigs": {name: {m: {k: (round(v, 3) if isinstance(v, float) else v) for k, v in res.items()}
                        for m, res in per.items()} for name, per in measured.items()},
    }
    for name, per in measured.items():
        rig = RIGS[name]
        for m, res in per.items():
            pick = choose_panel_pass("auto", m, rig["views"], rig["view_size"], display.size, cost,
                                     shaded_share=res["shaded_samples"] / res["view_pixels"])
            two = res["shade_ms"] + res["interleave_ms"]
            print(f"{name:5s} {m:4s}: fused {res['fused_ms']:9.1f} ms, two-pass {two:9.1f} ms "
                  f"(shade {res['shade_ms']:.1f} + interleave {res['interleave_ms']:.1f}); "
                  f"auto picks {pick}; panels identical: {res['identical_panels']}")
    print(json.dumps(cost["methods"], indent=1))
    if not args.check:
        with tempfile.NamedTemporaryFile("w", dir=Path(args.out).parent, delete=False, suffix=".tmp") as f:
            json.dump(cost, f, indent=1)
            f.write("\n")
        os.replace(f.name, args.out)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
