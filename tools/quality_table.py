#!/usr/bin/env python3
"""HRT against ECVIR on every shipped scene at the seed's rig, both fill modes.

For each scene: ECVIR's views once, then HRT's views with the linear (seed Eq. 5) and the
background fill; PSNR (8-bit RGB, all pixels) per view, the mean and worst over all views and
over the new (non-reference) views, unfilled dense pixels, non-finite G-buffer values, and the share
of the squared error that is background leaking into disocclusions.
Writes docs/quality.json (raw per-view numbers) and docs/quality.md (the table README quotes).

    .venv/bin/python tools/quality_table.py [--display seed-8k] [--views 100] [--view-size 1024x768]
                                            [--refs 4] [--scenes knot,deep] [--out docs]

About 1-2 minutes a scene at the default rig on two llvmpipe cores (ECVIR renders every view).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from hrtgl.commands.common import cpu_count, git_commit, view_size  # noqa: E402
from hrtgl.context import create_context, renderer_string  # noqa: E402
from hrtgl.display import load_display  # noqa: E402
from hrtgl.metrics import count_nonfinite, psnr_per_view  # noqa: E402
from hrtgl.output import atomic_write_bytes, write_json  # noqa: E402
from hrtgl.renderer import Renderer  # noqa: E402
from hrtgl.scene import load_scene  # noqa: E402

SHIPPED = ["knot", "bumpy", "city", "spheres", "deep", "materials"]
FILLS = ("linear", "background")


def background_leak(views: np.ndarray, truth: np.ndarray, background) -> float:
    """Share of the squared error in pixels where the method shows the background colour
    (within 1/255) and ECVIR a surface: background samples that filled a disocclusion."""
    bg = np.round(np.asarray(background, dtype=np.float64) * 255).astype(np.int16)
    total = leak = 0.0
    for v, t in zip(views, truth):   # one view at a time: 100 views of 1024x768 as int16 is 0.5 GB
        v, t = v.astype(np.int16), t.astype(np.int16)
        se = ((v - t).astype(np.float64) ** 2).mean(-1)
        shows_bg = np.abs(v - bg).max(-1) <= 1
        truth_bg = np.abs(t - bg).max(-1) <= 1
        total += se.sum()
        leak += se[shows_bg & ~truth_bg].sum()
    return leak / total if total > 0 else 0.0


def measure(ctx, scene_name: str, display, views: int, size, refs: int, free_space: bool) -> dict:
    scene = load_scene(ROOT / "scenes" / f"{scene_name}.toml")
    with Renderer(scene, display, ctx=ctx, views=views, view_size=size, refs=refs, free_space=free_space) as r:
        truth = r.views(0, method="ecvir")
        new = np.setdiff1d(np.arange(r.rig.views), np.asarray(r.rig.ref_views))
        row = {"scene": scene_name, "ref_views": list(r.rig.ref_views)}
        for fill in FILLS:
            r.set_fill(fill)
            views = r.views(0, method="hrt")
            p = psnr_per_view(views, truth)
            row[fill] = {"psnr": [round(float(v), 3) for v in p],
                         "mean": float(p.mean()), "worst": float(p.min()), "worst_view": int(p.argmin()),
                         "mean_new": float(p[new].mean()) if len(new) else None,
                         "unfilled": int(r.dense_stats()["unfilled"]),
                         "nonfinite": count_nonfinite(r.gbuffers()),
                         "background_leak": background_leak(views, truth, r.scene.background)}
        return row


def table(rows: list[dict], meta: dict) -> str:
    lines = [f"HRT{' with --free-space' if meta['free_space'] else ''} against ECVIR, {meta['views']} views of {meta['view_size'][0]}x{meta['view_size'][1]}, "
             f"{meta['refs']} references, {meta['display']} panel; PSNR in dB over all views (new views: "
             f"the non-reference ones); unfilled, non-finite and background leak (the share of the squared error "
             f"in pixels that show the background colour where ECVIR shows a surface) as linear / background "
             f"fill; {meta['renderer']}, commit {meta['commit']}.", "",
             "| scene | linear mean | linear worst | linear mean (new views) | background mean | "
             "background worst | background mean (new views) | unfilled | non-finite | background leak |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for row in rows:
        lin, bg = row["linear"], row["background"]
        cells = [f"{lin['mean']:.2f}", f"{lin['worst']:.2f}", f"{lin['mean_new']:.2f}",
                 f"{bg['mean']:.2f}", f"{bg['worst']:.2f}", f"{bg['mean_new']:.2f}",
                 f"{lin['unfilled']} / {bg['unfilled']}", f"{lin['nonfinite']} / {bg['nonfinite']}",
                 f"{100 * lin['background_leak']:.0f} % / {100 * bg['background_leak']:.0f} %"]
        lines.append(f"| {row['scene']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--display", default="seed-8k")
    ap.add_argument("--views", type=int, default=100)
    ap.add_argument("--view-size", type=view_size, default=(1024, 768))
    ap.add_argument("--refs", type=int, default=4)
    ap.add_argument("--scenes", default=",".join(SHIPPED))
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    ap.add_argument("--free-space", action="store_true", help="with the free-space test of background samples "
                    "(writes quality-free-space.{json,md})")
    args = ap.parse_args(argv)
    display = load_display(args.display)
    ctx = create_context()
    meta = {"free_space": args.free_space, "display": display.name, "views": args.views, "view_size": list(args.view_size), "refs": args.refs,
            "renderer": renderer_string(ctx), "cpu_count": cpu_count(), "commit": git_commit()}
    rows = []
    try:
        for name in args.scenes.split(","):
            t0 = time.perf_counter()
            rows.append(measure(ctx, name, display, args.views, args.view_size, args.refs, args.free_space))
            lin, bg = rows[-1]["linear"], rows[-1]["background"]
            print(f"{name}: linear {lin['mean']:.2f} / {lin['worst']:.2f} dB, background {bg['mean']:.2f} / "
                  f"{bg['worst']:.2f} dB (mean / worst), {time.perf_counter() - t0:.0f} s",
                  file=sys.stderr, flush=True)
    finally:
        ctx.release()
    args.out.mkdir(parents=True, exist_ok=True)
    stem = "quality-free-space" if args.free_space else "quality"
    write_json(args.out / f"{stem}.json", dict(meta, rows=rows))
    text = table(rows, meta)
    atomic_write_bytes(args.out / f"{stem}.md", text.encode())
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
