#!/usr/bin/env python3
"""HRT's and DIBR's reference views against ECVIR: every view a reference (9 views of
512x384), so nothing is warped: what is left for HRT is the G-buffer's precision and the
deferred shading, for DIBR (which shades its references with ECVIR's own pass) nothing.

    .venv/bin/python tools/refview_psnr.py [--scenes knot,spheres,materials,bumpy] [--out docs]

Writes docs/refview-psnr.{json,md}: per scene and method the mean and worst PSNR over the
views, the share of pixels off by one level or more, and the largest difference.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from hrtgl import Renderer, load_display, load_scene  # noqa: E402
from hrtgl.commands.common import git_commit  # noqa: E402
from hrtgl.metrics import psnr_per_view  # noqa: E402
from hrtgl.output import atomic_write_bytes, write_json  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default="knot,spheres,materials,bumpy")
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args(argv)
    rows, renderer = [], None
    for name in args.scenes.split(","):
        scene = load_scene(ROOT / "scenes" / f"{name}.toml")
        with Renderer(scene, load_display("test-small"), views=9, refs=9, view_size=(512, 384)) as r:
            renderer = r.renderer_string
            truth = r.views(0, method="ecvir")
            got = {method: r.views(0, method=method) for method in ("hrt", "dibr")}
        for method, views in got.items():
            p = psnr_per_view(views, truth)
            diff = np.abs(views.astype(np.int16) - truth).max(-1)
            rows.append({"scene": name, "method": method, "mean": float(p.mean()), "worst": float(p.min()),
                         "off_by_one_or_more": float((diff > 0).mean()), "max_diff": int(diff.max())})
            print(f"{name} {method}: {p.mean():.2f} / {p.min():.2f} dB", flush=True)
    lines = [f"HRT's and DIBR's reference views against ECVIR, 9 views of 512x384, all of them references (nothing "
             f"warped: for HRT the G-buffer's precision and the deferred shading, for DIBR, whose references are "
             f"ECVIR's own pass from the same cameras, nothing; PSNR is capped at 100 dB where a view is exact); "
             f"{renderer}, commit {git_commit()}.", "",
             "    .venv/bin/python tools/refview_psnr.py", "",
             "| scene | method | mean (dB) | worst (dB) | pixels off by >= 1 level | largest difference |",
             "|---|---|---:|---:|---:|---:|"]
    for row in rows:
        lines.append(f"| {row['scene']} | {row['method'].upper()} | {row['mean']:.2f} | {row['worst']:.2f} | "
                     f"{100 * row['off_by_one_or_more']:.3f} % | {row['max_diff']} |")
    text = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "refview-psnr.json", {"renderer": renderer, "commit": git_commit(), "rows": rows})
    atomic_write_bytes(args.out / "refview-psnr.md", text.encode())
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
