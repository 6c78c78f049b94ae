#!/usr/bin/env python3
"""Failure-regime sweeps and turntable flicker (issue 6), charted.

Writes docs/failure_sweeps.json (every configuration's raw numbers), docs/failure_sweeps.png
(PSNR against ECVIR per regime, for every warping method and both fill modes) and
docs/flicker.json (per shipped scene: flicker of ECVIR, HRT and DIBR, and the ratios).

    .venv/bin/python tools/failure_sweeps.py [--views 16] [--view-size 256x192] [--frames 30]
                                             [--only sweeps|flicker] [--scenes knot,deep] [--out docs]

Sizes: the sweeps' panel is the sweep display (hrtgl.sweeps.sweep_display: 384x288, lens
phases that reach any N up to 2048); above 256 views the views are 16x16 (the point there
is the layer limit). The seed's full size is --views 100 --view-size 1024x768 (slow on
llvmpipe: ECVIR renders every view).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hrtgl import sweeps  # noqa: E402
from hrtgl.commands.common import cpu_count, git_commit, view_size  # noqa: E402
from hrtgl.context import create_context, renderer_string  # noqa: E402
from hrtgl.output import atomic_write_bytes, write_json  # noqa: E402
from hrtgl.renderer import Renderer  # noqa: E402
from hrtgl.scene import load_scene  # noqa: E402

SHIPPED = ["knot", "bumpy", "city", "spheres", "deep"]


def log(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def run_sweeps(ctx, views: int, size) -> list[dict]:
    display = sweeps.sweep_display(view_size=size, views=views)
    rig = dict(views=views, view_size=size)
    rows = []

    def timed(name, fn):
        t0 = time.perf_counter()
        got = fn()
        log(f"  {name}: {len(got)} rows, {time.perf_counter() - t0:.0f} s")
        return [dict(row, scene=name.split()[0]) for row in got]

    knot = load_scene(ROOT / "scenes" / "knot.toml")
    with Renderer(knot, display, ctx=ctx, **rig) as r:
        rows += timed("knot angle", lambda: sweeps.sweep_angles(r))
        rows += timed("knot zero_parallax", lambda: sweeps.sweep_zero_parallax(r))
        rows += timed("knot views", lambda: sweeps.sweep_views(r))
    with Renderer(load_scene(ROOT / "scenes" / "deep.toml"), display, ctx=ctx, **rig) as r:
        rows += timed("deep angle", lambda: sweeps.sweep_angles(r))
    rows += timed("shiny shininess", lambda: sweeps.sweep_shininess(display, ctx, rig=rig))
    with Renderer(sweeps.depth_range_scene(), display, ctx=ctx, **rig) as r:
        rows += timed("depth-range angle", lambda: [dict(row, sweep="depth_range") for row in
                                                    sweeps.sweep_angles(r, angles=(1.0, 2.0, 5.0, 10.0, 20.0))])
    return rows


def run_flicker(ctx, scenes, views: int, size, frames: int) -> dict:
    display = sweeps.sweep_display(view_size=size, views=views)
    out = {}
    for name in scenes:
        t0 = time.perf_counter()
        scene = sweeps.turntable_scene(load_scene(ROOT / "scenes" / f"{name}.toml"))
        with Renderer(scene, display, ctx=ctx, views=views, view_size=size) as r:
            res = sweeps.flicker(r, frames=frames)
        res["degrees_per_frame"] = scene.turntable.degrees_per_frame
        res["seconds"] = round(time.perf_counter() - t0, 1)
        out[name] = res
        log(f"  flicker {name}: ratio " + ", ".join(f"{m} {v:.3f}" for m, v in res["ratio"].items())
            + f" ({res['seconds']:.0f} s)")
    return out


def chart(rows: list[dict], flicker: dict | None, path: Path) -> None:
    panels = [("angle", "knot", "viewing angle (degrees)", "linear"),
              ("angle", "deep", "viewing angle (degrees), deep.toml (thin objects, far wall)", "linear"),
              ("zero_parallax", "knot", "zero-parallax distance d_h (spacing kept)", "log"),
              ("views", "knot", "views N (4 references; 16x16 views above 256)", "log"),
              ("shininess", "shiny", "shininess (specular colour 1)", "symlog"),
              ("depth_range", "depth-range", "viewing angle (degrees), near 1e-3 / far 1e4", "linear")]
    fig, axes = plt.subplots(2, 4 if flicker else 3, figsize=(22 if flicker else 16, 9))
    axes = axes.ravel()
    styles = {("hrt", "linear"): ("C0", "-"), ("hrt", "background"): ("C0", "--"),
              ("dibr", "linear"): ("C1", "-"), ("dibr", "background"): ("C1", "--")}
    for ax, (sweep, scene, xlabel, scale) in zip(axes, panels):
        sel = [row for row in rows if row["sweep"] == sweep and row["scene"] == scene]
        for (method, fill), (color, ls) in styles.items():
            pts = sorted((row["value"], row["psnr"], row["unfilled"]) for row in sel
                         if row["method"] == method and row["fill"] == fill)
            if not pts:
                continue
            x, y, unfilled = map(np.asarray, zip(*pts))
            ax.plot(x, y, color=color, ls=ls, marker="o", ms=3, label=f"{method.upper()} {fill}")
            bad = unfilled > 0
            if bad.any():
                ax.plot(x[bad], y[bad], "x", color="red", ms=8)
        ax.set_xscale(scale) if scale != "symlog" else ax.set_xscale("symlog", linthresh=1e-3)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("PSNR vs ECVIR (dB, all views)")
        ax.grid(alpha=0.3)
    axes[0].legend(title="red x: unfilled pixels > 0", fontsize=8)
    if flicker:
        ax = axes[6]
        names = list(flicker)
        methods = [m for m in ("hrt", "dibr") if m in next(iter(flicker.values()))["ratio"]]
        for i, m in enumerate(methods):
            ax.bar(np.arange(len(names)) + 0.4 * i - 0.2, [flicker[n]["ratio"][m] for n in names], 0.4,
                   label=m.upper(), color=f"C{i}")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(1.2, color="r", lw=0.8, ls=":", label="target 1.2")
        ax.set_xticks(range(len(names)), names)
        ax.set_ylim(0.8, max(1.3, max(flicker[n]["ratio"][m] for n in names for m in methods) + 0.05))
        ax.set_ylabel("flicker / ECVIR flicker")
        ax.legend(fontsize=8)
        axes[7].axis("off")
    fig.suptitle("hrtgl failure regimes: PSNR of synthesized views against ECVIR (llvmpipe)")
    fig.tight_layout()
    import io
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    atomic_write_bytes(path, buf.getvalue())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--views", type=int, default=16)
    ap.add_argument("--view-size", type=view_size, default=(256, 192))
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--scenes", default=",".join(SHIPPED), help="flicker scenes (comma-separated)")
    ap.add_argument("--only", choices=("sweeps", "flicker", "chart"),
                    help="run one part (the other part's JSON in --out, if any, is charted too)")
    ap.add_argument("--out", default=str(ROOT / "docs"))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = create_context() if args.only != "chart" else None
    meta = {"renderer": renderer_string(ctx) if ctx else None, "cpu_count": cpu_count(), "commit": git_commit(),
            "views": args.views, "view_size": list(args.view_size), "command": sys.argv}
    rows = flick = None
    sweeps_json, flicker_json = out / "failure_sweeps.json", out / "flicker.json"
    if args.only in (None, "sweeps"):
        log("sweeps")
        rows = run_sweeps(ctx, args.views, tuple(args.view_size))
        write_json(sweeps_json, dict(meta, rows=rows))
    elif sweeps_json.exists():
        rows = json.loads(sweeps_json.read_text())["rows"]
    if args.only in (None, "flicker"):
        log("flicker")
        flick = run_flicker(ctx, args.scenes.split(","), args.views, tuple(args.view_size), args.frames)
        write_json(flicker_json, dict(meta, frames=args.frames, scenes=flick))
    elif flicker_json.exists():
        flick = json.loads(flicker_json.read_text())["scenes"]
    if rows:
        chart(rows, flick, out / "failure_sweeps.png")
        worst = {}
        for row in rows:
            key = (row["method"], row["fill"])
            worst[key] = min(worst.get(key, 1e9), row["psnr"])
        print("worst pooled PSNR per method/fill:", {f"{m}/{f}": round(v, 2) for (m, f), v in worst.items()})
        print("non-finite total:", sum(row["nonfinite"] for row in rows),
              "; configurations with unfilled pixels:",
              sorted({(row["scene"], row["sweep"], row["value"]) for row in rows if row["unfilled"] > 0}))
    if flick:
        for name, res in flick.items():
            print(f"flicker {name}: " + ", ".join(f"{m} {v:.3f}" for m, v in res["flicker"].items())
                  + " | ratio " + ", ".join(f"{m} {v:.3f}" for m, v in res["ratio"].items()))
    if ctx is not None:
        ctx.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
