#!/usr/bin/env python3
"""Regenerate docs/how-it-works.png: the four HRT stages on the default scene.

A reference view (shaded) with its depth and normal G-buffers (stage 1), a dense
view halfway between two references, reprojected, filled and shaded (stages 2-3),
and a crop of the interleaved panel (stage 4).

    .venv/bin/python tools/figures.py [--display seed-8k] [--out docs/how-it-works.png]
"""
import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hrtgl import Renderer, load_display, load_scene  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "knot.toml"))
    ap.add_argument("--display", default="seed-8k")
    ap.add_argument("--out", default=str(ROOT / "docs" / "how-it-works.png"))
    args = ap.parse_args()
    scene, display = load_scene(args.scene), load_display(args.display)
    with Renderer(scene, display) as r:
        rig = r.rig
        panel = r.panel(0)
        gbuf = r.gbuffers()
        views = r.views(0)
        view = (rig.ref_views[0] + rig.ref_views[1]) // 2
        stats = r.dense_stats()
    z = gbuf["z"][0]
    drawn = np.isfinite(z)
    zimg = np.zeros_like(z)
    zimg[drawn] = (z[drawn] - z[drawn].min()) / max(np.ptp(z[drawn]), 1e-9)
    zimg[~drawn] = 1.0
    normal = np.where(drawn[..., None], gbuf["normal"][0] * 0.5 + 0.5, 0.0)
    # a crop of the panel over the object, shown enlarged so that the subpixel stripes show
    ph, pw = panel.shape[:2]
    cy, cx = int(ph * 0.38), int(pw * 0.42)
    crop = panel[cy - 45: cy + 45, cx - 80: cx + 80]
    fig, axes = plt.subplots(1, 5, figsize=(20, 3.6))
    tiles = [
        (views[rig.ref_views[0]], f"1. reference view {rig.ref_views[0]}, shaded"),
        (zimg, "1. its depth G-buffer (near dark; with guard band)"),
        (normal, "1. its normal G-buffer"),
        (views[view], f"2+3. dense view {view} of {rig.views}, shaded"),
        (crop, "4. panel crop (160x90 px, interleaved)"),
    ]
    for ax, (img, title) in zip(axes, tiles):
        ax.imshow(img, cmap="gray" if img.ndim == 2 else None, interpolation="nearest")
        ax.set_title(title, fontsize=10)
        ax.axis("off")
    fig.suptitle(f"HRT on {scene.name}: {rig.views} views of {rig.view_size[0]}x{rig.view_size[1]}, "
                 f"{rig.refs} references {list(rig.ref_views)}, panel {display.width}x{display.height}; "
                 f"holes before fill: {stats['holes']} of {rig.views * rig.view_size[0] * rig.view_size[1]} "
                 "dense pixels", fontsize=10)
    fig.tight_layout()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=90)
    tmp.replace(out)
    print(out)


if __name__ == "__main__":
    main()
