#!/usr/bin/env python3
"""HRT against ECVIR on every shipped scene at the seed's rig, with the row fill and traced.

For each scene: ECVIR's views once, then HRT's views with --resolve fill (the seed's linear
row fill, Eq. 5) and --resolve trace (the pixels no reference sample stands for traced);
PSNR (8-bit RGB, all pixels) per view, the mean and worst over all views and over the new
(non-reference) views, unfilled dense pixels, traced pixels, non-finite G-buffer values,
and the share of the squared error that is background leaking into disocclusions.
Writes docs/quality.json (raw per-view numbers) and docs/quality.md (the table README quotes).

    .venv/bin/python tools/quality_table.py [--display seed-8k] [--views 100] [--view-size 1024x768]
                                            [--refs 4] [--scenes knot,deep] [--out docs] [--stem NAME] [--dibr]

--scenes takes shipped scene names, scene files and folders of scene files (every *.toml in it),
comma-separated. --dibr adds colour-DIBR (same rig, row fill) on the new views and traced HRT's
lead over it.
The real-model scenes (after tools/fetch-models; about a minute in all):

    .venv/bin/python tools/quality_table.py --scenes scenes/models --views 24 --view-size 320x240 \
        --dibr --stem quality-models          # docs/quality-models.{json,md}

About 1-2 minutes a scene at the default rig on two llvmpipe cores (ECVIR renders every view).
"""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from hrtgl.commands.common import cpu_count, git_commit, view_size  # noqa: E402
from hrtgl.context import create_context, renderer_string  # noqa: E402
from hrtgl.display import load_display  # noqa: E402
from hrtgl.errors import HrtglError  # noqa: E402
from hrtgl.metrics import count_nonfinite, psnr_per_view  # noqa: E402
from hrtgl.output import atomic_write_bytes, replace_block, write_json  # noqa: E402
from hrtgl.renderer import Renderer  # noqa: E402
from hrtgl.rig import DEFAULT_FREE_SPACE  # noqa: E402
from hrtgl.scene import load_scene  # noqa: E402

SHIPPED = ["knot", "bumpy", "city", "spheres", "deep", "materials"]
RESOLVES = ("fill", "trace")
TARGET_MEAN, TARGET_WORST = 40.0, 36.0   # dB, over all views and over the new views (issue 12)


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


def scene_paths(spec: str) -> list[Path]:
    """Shipped scene names, scene files and folders of scene files, comma-separated, in order."""
    paths = []
    for item in filter(None, (s.strip() for s in spec.split(","))):
        p = Path(item)
        if p.suffix != ".toml" and "/" not in item and not p.is_dir():
            p = ROOT / "scenes" / f"{item}.toml"     # a shipped scene's name
        if p.is_dir():
            found = sorted(p.glob("*.toml"))
            if not found:
                raise HrtglError(f"{p}: no scene files (*.toml) in this folder")
            paths += found
        elif not p.is_file():
            raise HrtglError(f"{p}: scene file not found")
        else:
            paths.append(p)
    if not paths:
        raise HrtglError("--scenes: no scenes given")
    return paths


def stats(p: np.ndarray, new: np.ndarray) -> dict:
    return {"psnr": [round(float(v), 3) for v in p], "mean": float(p.mean()), "worst": float(p.min()),
            "worst_view": int(p.argmin()), "mean_new": float(p[new].mean()) if len(new) else None,
            "worst_new": float(p[new].min()) if len(new) else None}


def measure(ctx, path: Path, display, views: int, size, refs: int, free_space: bool, dibr: bool = False) -> dict:
    scene = load_scene(path)
    with Renderer(scene, display, ctx=ctx, views=views, view_size=size, refs=refs, free_space=free_space) as r:
        truth = r.views(0, method="ecvir")
        new = np.setdiff1d(np.arange(r.rig.views), np.asarray(r.rig.ref_views))
        try:
            rel = str(path.resolve().relative_to(ROOT))
        except ValueError:
            rel = str(path)
        row = {"scene": scene.name, "path": rel, "ref_views": list(r.rig.ref_views),
               "pixels": int(r.rig.views * r.rig.view_size[0] * r.rig.view_size[1])}
        for resolve in RESOLVES:
            r.set_resolve(resolve)
            views = r.views(0, method="hrt")
            p = psnr_per_view(views, truth)
            dense = r.dense_stats()
            row[resolve] = dict(stats(p, new), unfilled=int(dense["unfilled"]), traced=int(dense.get("traced", 0)),
                                untraced=int(dense.get("untraced", 0)), nonfinite=count_nonfinite(r.gbuffers()),
                                background_leak=background_leak(views, truth, r.scene.background))
        if dibr:
            row["dibr"] = stats(psnr_per_view(r.views(0, method="dibr"), truth), new)
        return row


def meets(res: dict) -> bool:
    return min(res["mean"], res["mean_new"]) >= TARGET_MEAN and min(res["worst"], res["worst_new"]) >= TARGET_WORST


def table(rows: list[dict], meta: dict) -> str:
    dibr = all("dibr" in row for row in rows)
    fs = {None: " (the free-space test with trace only, hrtgl's default)", True: " with --free-space",
          False: " with --no-free-space"}[meta["free_space"]]
    lines = [f"HRT{fs} against ECVIR, {meta['views']} views of "
             f"{meta['view_size'][0]}x{meta['view_size'][1]}, {meta['refs']} references, {meta['display']} panel; "
             f"PSNR in dB over all views and over the new (non-reference) views, with --resolve fill (the row "
             f"fill) and --resolve trace; traced: the share of all dense pixels traced; background leak (the "
             f"share of the squared error in pixels that show the background colour where ECVIR shows a surface) "
             f"as fill / trace; target: mean >= {TARGET_MEAN:g} and worst >= {TARGET_WORST:g} over all and over "
             f"new views" + ("; DIBR: colour-DIBR from the same references (row fill), its mean over the new "
                             "views and traced HRT's lead over it there" if dibr else "")
             + f"; {meta['renderer']}, commit {meta['commit']}.", ""]
    if meta.get("command"):
        lines[-1:-1] = ["", f"    {meta['command']}"]
    lines += ["| scene | fill mean | fill worst | trace mean | trace worst | trace mean (new) | trace worst (new) | "
              "target | traced | unfilled | non-finite | background leak |"
              + (" DIBR mean (new) | trace - DIBR (new) |" if dibr else ""),
              "|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|" + ("---:|---:|" if dibr else "")]
    for row in rows:
        f, t = row["fill"], row["trace"]
        cells = [f"{f['mean']:.2f}", f"{f['worst']:.2f}", f"{t['mean']:.2f}", f"{t['worst']:.2f}",
                 f"{t['mean_new']:.2f}", f"{t['worst_new']:.2f}", "met" if meets(t) else "missed",
                 f"{100 * t['traced'] / row['pixels']:.2f} %" + (f" (+{t['untraced']} untraced)" if t["untraced"] else ""),
                 f"{f['unfilled']} / {t['unfilled']}", f"{f['nonfinite']} / {t['nonfinite']}",
                 f"{100 * f['background_leak']:.0f} % / {100 * t['background_leak']:.0f} %"]
        if dibr:
            cells += [f"{row['dibr']['mean_new']:.2f}", f"{t['mean_new'] - row['dibr']['mean_new']:+.2f}"]
        lines.append(f"| {row['scene']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--display", default="seed-8k")
    ap.add_argument("--views", type=int, default=100)
    ap.add_argument("--view-size", type=view_size, default=(1024, 768))
    ap.add_argument("--refs", type=int, default=4)
    ap.add_argument("--scenes", default=",".join(SHIPPED),
                    help="shipped scene names, scene files, folders of scene files; comma-separated")
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    ap.add_argument("--stem", help="output file name without .json/.md (default: quality; "
                    "quality-free-space with --free-space, quality-no-free-space with --no-free-space)")
    ap.add_argument("--dibr", action="store_true", help="also colour-DIBR on the new views, and HRT's lead over it")
    ap.add_argument("--free-space", action=argparse.BooleanOptionalAction, default=DEFAULT_FREE_SPACE,
                    help="HRT with or without the free-space test of background samples in both columns "
                    "(default: as hrtgl, with trace only)")
    ap.add_argument("--readme", type=Path, metavar="FILE",
                    help="also put the table into FILE's block <!-- quality:STEM:begin --> ... <!-- quality:STEM:end -->")
    ap.add_argument("--readme-only", action="store_true",
                    help="measure nothing: put the table last written (OUT/STEM.md) into --readme's block")
    args = ap.parse_args(argv)
    stem = args.stem or {None: "quality", True: "quality-free-space", False: "quality-no-free-space"}[args.free_space]
    if args.readme_only:
        if args.readme is None:
            print("quality_table: error: --readme-only needs --readme FILE", file=sys.stderr)
            return 2
        return update_readme(args.readme, stem, (args.out / f"{stem}.md").read_text())
    command = shlex.join([".venv/bin/python", "tools/quality_table.py", *(sys.argv[1:] if argv is None else argv)])
    try:
        paths = scene_paths(args.scenes)
        display = load_display(args.display)
    except HrtglError as exc:
        print(f"quality_table: error: {exc}", file=sys.stderr)
        return 2
    ctx = create_context()
    meta = {"command": command, "dibr": args.dibr, "free_space": args.free_space, "display": display.name, "views": args.views, "view_size": list(args.view_size), "refs": args.refs,
            "renderer": renderer_string(ctx), "cpu_count": cpu_count(), "commit": git_commit()}
    rows = []
    try:
        for path in paths:
            t0 = time.perf_counter()
            try:
                rows.append(measure(ctx, path, display, args.views, args.view_size, args.refs, args.free_space,
                                    args.dibr))
            except HrtglError as exc:
                hint = " (the real-model scenes need tools/fetch-models first)" if "mesh file not found" in str(exc) else ""
                print(f"quality_table: error: {exc}{hint}", file=sys.stderr)
                return 2
            f, t, name = rows[-1]["fill"], rows[-1]["trace"], rows[-1]["scene"]
            print(f"{name}: fill {f['mean']:.2f} / {f['worst']:.2f} dB, trace {t['mean']:.2f} / "
                  f"{t['worst']:.2f} dB (mean / worst), {time.perf_counter() - t0:.0f} s",
                  file=sys.stderr, flush=True)
    finally:
        ctx.release()
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / f"{stem}.json", dict(meta, rows=rows))
    text = table(rows, meta)
    atomic_write_bytes(args.out / f"{stem}.md", text.encode())
    print(text)
    return update_readme(args.readme, stem, text) if args.readme else 0


def update_readme(readme: Path, stem: str, text: str) -> int:
    """Replace the generated block of ``stem`` in ``readme`` with ``text``."""
    begin, end = f"<!-- quality:{stem}:begin (generated by tools/quality_table.py; edits here are overwritten) -->", \
        f"<!-- quality:{stem}:end -->"
    try:
        replace_block(readme, begin, end, text)
    except HrtglError as exc:
        print(f"quality_table: error: {exc}", file=sys.stderr)
        return 2
    print(f"updated {readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
