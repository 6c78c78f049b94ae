#!/usr/bin/env python3
"""Why panel videos are RGB 4:4:4 and lossless: a rendered panel (and its quilt) encoded with
each setting, decoded again and compared with the PNG, in PSNR.

    .venv/bin/python tools/video_chroma.py [--scene knot] [--display test-small] [--views 16] [--frames 3]

An interleaved panel puts subpixels of different views side by side, so 4:2:0
chroma (one Cb, Cr pair per 2x2 pixels) mixes views. "parallax subpixels" are
those where the views disagree (the largest minus the smallest of the views'
values under the subpixel > 16 levels): where the mixing shows. Writes
docs/video-chroma.md (the command, the commit, the numbers).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from hrtgl import Renderer, load_display, load_scene  # noqa: E402
from hrtgl.commands.common import git_commit  # noqa: E402
from hrtgl.metrics import psnr  # noqa: E402
from hrtgl.output import atomic_write_bytes, make_quilt, quilt_grid  # noqa: E402
from hrtgl.quilts import QuiltInterleaver, quilt_tiles  # noqa: E402
from hrtgl.video import ENCODINGS, Encoding, VideoReader, VideoWriter  # noqa: E402

DISAGREE = 16   # levels: a subpixel whose views differ by more than this is a parallax subpixel
# the settings compared: hrtgl's two, and the steps between them
SETTINGS = [
    ("hrtgl `render --video`", ENCODINGS["panel"]),
    ("yuv444 lossless", Encoding("yuv444", "libx264", "yuv444p", {"qp": "0", "preset": "veryfast"},
                                 "H.264 4:4:4 Y'CbCr, qp 0 (RGB -> BT.709 rounding only)", yuv=True)),
    ("yuv420 lossless", Encoding("yuv420", "libx264", "yuv420p", {"qp": "0", "preset": "veryfast"},
                                 "H.264 4:2:0, qp 0 (the chroma subsampling alone)", yuv=True)),
    ("the quilt setting, on a panel", ENCODINGS["quilt"]),
]


def round_trip(images, encoding: Encoding, folder: Path) -> tuple[list[np.ndarray], int]:
    """(decoded frames, file size in bytes) of ``images`` encoded with ``encoding``."""
    path = folder / f"{encoding.name}.mp4"
    with VideoWriter(path, encoding, fps=30) as writer:
        for image in images:
            writer.write(image)
    with VideoReader(path) as reader:
        return list(reader), path.stat().st_size


def table_row(what: str, setting: str, enc: Encoding, size: int, decoded, truth, masks) -> dict:
    """One line of the table: PSNR per frame over all pixels and (given masks) the parallax subpixels."""
    return {"what": what, "setting": setting, "description": enc.description, "bytes": size,
            "psnr": [psnr(a, b) for a, b in zip(decoded, truth)],
            "parallax_psnr": None if masks is None else [psnr(a[m], b[m]) for a, b, m in zip(decoded, truth, masks)],
            "exact": all(np.array_equal(a, b) for a, b in zip(decoded, truth))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="knot")
    ap.add_argument("--display", default="test-small")
    ap.add_argument("--views", type=int, default=16)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args(argv)
    display = load_display(args.display)
    with Renderer(load_scene(ROOT / "scenes" / f"{args.scene}.toml"), display, views=args.views) as r:
        renderer = r.renderer_string
        panels, quilts, masks, views_of = [], [], [], []
        with QuiltInterleaver(r.ctx, display) as q:
            for f in range(args.frames):
                views = r.views(f)
                panels.append(r.panel(f))
                quilts.append(make_quilt(views))
                views_of.append(views)
                spread = (views.max(0).astype(np.int16) - views.min(0)).clip(0, 255).astype(np.uint8)
                masks.append(q.panel(np.broadcast_to(spread, views.shape).copy()) > DISAGREE)
            assert all(np.array_equal(q.panel(v), p) for v, p in zip(views_of, panels))   # the interleave is exact
            rows = []
            with tempfile.TemporaryDirectory() as tmp:
                for label, enc in SETTINGS:
                    back, size = round_trip(panels, enc, Path(tmp))
                    rows.append(table_row("panel", label, enc, size, back, panels, masks))
                    print(f"panel, {label}: {np.mean(rows[-1]['psnr']):.2f} dB", flush=True)
                enc = ENCODINGS["quilt"]
                back, size = round_trip(quilts, enc, Path(tmp))
                rows.append(table_row("quilt", "hrtgl `render --video --quilt`", enc, size, back, quilts, None))
                cols, grid_rows = quilt_grid(args.views, *r.rig.view_size)
                again = [q.panel(quilt_tiles(b, cols, grid_rows, args.views)) for b in back]
                rows.append(table_row("panel, interleaved from the decoded quilt", "quilt video, then `interleave`",
                                      enc, size, again, panels, masks))
        share = float(np.mean([m.mean() for m in masks]))
        view_size = r.rig.view_size
    w, h = display.size
    qh, qw = quilts[0].shape[:2]
    command = "    .venv/bin/python tools/video_chroma.py" + "".join(
        f" --{k} {v}" for k, v in (("scene", args.scene), ("display", args.display), ("views", args.views),
                                   ("frames", args.frames)) if v != ap.get_default(k))
    lines = [
        "# Video: why panels are encoded RGB 4:4:4, lossless",
        "",
        "Generated by `tools/video_chroma.py` (edits here are overwritten).",
        "",
        f"The `{args.scene}` scene on `{args.display}` ({args.views} views of {view_size[0]}x"
        f"{view_size[1]}, panel {w}x{h}, quilt {qw}x{qh}), frames 0-{args.frames - 1}, rendered with "
        f"{renderer}, commit {git_commit()}; each encoded with PyAV's FFmpeg, decoded again and compared "
        f"with the PNG (PSNR over all pixels, mean over the frames; *parallax subpixels*: the "
        f"{100 * share:.1f} % of the panel's subpixels whose views differ by more than {DISAGREE} levels, "
        "where an interleaved panel's neighbouring subpixels belong to views that disagree).",
        "",
        command,
        "",
        "| image | setting | encoding | PSNR (dB) | parallax subpixels (dB) | exact | file |",
        "|---|---|---|---:|---:|---|---:|",
    ]
    for row in rows:
        par = f"{np.mean(row['parallax_psnr']):.2f}" if row["parallax_psnr"] is not None else "-"
        lines.append(f"| {row['what']} | {row['setting']} | {row['description']} | "
                     f"{np.mean(row['psnr']):.2f} | {par} | {'yes' if row['exact'] else 'no'} | "
                     f"{row['bytes'] / 1024:.0f} KiB |")
    lines += [
        "",
        "100 dB stands for identical (hrtgl.metrics caps PSNR there). The 4:2:0 rows show the chroma "
        "point: the same subsampling that a quilt's views survive mixes the interleaved views of a panel. "
        "So `--video` encodes panels as RGB losslessly, and quilts (ordinary images, interleaved at display "
        "time) as the common 4:2:0 H.264.",
    ]
    text = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(args.out / "video-chroma.md", text.encode())
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
