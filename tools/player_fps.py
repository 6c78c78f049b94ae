#!/usr/bin/env python3
"""The player's own frame rate at a few view counts and sizes: `hrtgl play --windowed`
under an Xvfb server of the panel's size, one run per setting, the exit line it prints
(mean frame time of the displayed frames, the first one excluded).

    .venv/bin/python tools/player_fps.py [--scene scenes/knot.toml] [--frames 4] [--out docs]

Writes docs/player-fps.{json,md}.
"""
from __future__ import annotations

import argparse
import os
import re
import select
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hrtgl.commands.common import git_commit  # noqa: E402
from hrtgl.output import atomic_write_bytes, write_json  # noqa: E402

SETTINGS = [(100, "1024x768"), (50, "1024x768"), (100, "512x384"), (24, "320x240")]
EXIT_LINE = re.compile(r"player: (\d+) frames; frame time ([\d.]+) ms = ([\d.]+) fps")


def start_xvfb(width: int, height: int):
    exe = shutil.which("Xvfb")
    if exe is None:
        raise SystemExit("player_fps: Xvfb is not installed (tools/setup installs it)")
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(write_fd), "-screen", "0", f"{width}x{height}x24",
                             "-nolisten", "tcp", "-noreset"], pass_fds=(write_fd,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    ready, _, _ = select.select([read_fd], [], [], 30)
    number = os.read(read_fd, 64).decode().strip() if ready else ""
    os.close(read_fd)
    if not number.isdigit():
        proc.kill()
        raise SystemExit("player_fps: Xvfb did not start")
    return proc, f":{number}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="scenes/knot.toml")
    ap.add_argument("--frames", type=int, default=4)
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args(argv)
    proc, display = start_xvfb(7680, 4320)
    rows = []
    try:
        env = dict(os.environ, DISPLAY=display)
        env.pop("WAYLAND_DISPLAY", None)
        for views, size in SETTINGS:
            with tempfile.TemporaryDirectory() as shots:
                cmd = [sys.executable, "-m", "hrtgl", "play", str(ROOT / args.scene), "--windowed",
                       "--frames", str(args.frames), "--views", str(views), "--view-size", size,
                       "--screenshots", shots]
                done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1800)
            m = EXIT_LINE.search(done.stdout)
            if done.returncode != 0 or m is None:
                raise SystemExit(f"player_fps: {' '.join(cmd)} failed: {done.stderr.strip()[-400:]}")
            paths = re.findall(r"panel pass (\S+)", done.stdout)
            w, h = map(int, size.split("x"))
            rows.append({"views": views, "view_size": size, "view_pixels": views * w * h,
                         "frames": int(m.group(1)), "frame_ms": float(m.group(2)), "fps": float(m.group(3)),
                         "load_average_1min": os.getloadavg()[0], "panel_pass_messages": paths})
            print(f"{views} views of {size}: {m.group(2)} ms = {m.group(3)} fps", flush=True)
    finally:
        proc.terminate()
        proc.wait(10)
    base = rows[0]
    lines = [f"`hrtgl play {args.scene} --windowed` (seed-8k panel, default --panel-pass auto) under Xvfb, one "
             f"run per setting, {args.frames} frames each (the player's exit line: mean frame time, first frame "
             f"excluded); commit {git_commit()}, 1-minute load {min(r['load_average_1min'] for r in rows):.1f}-"
             f"{max(r['load_average_1min'] for r in rows):.1f}.", "",
             "    .venv/bin/python tools/player_fps.py", "",
             "| views | view size | view pixels | frame (ms) | fps | view pixels vs first | frame time vs first |",
             "|---:|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['views']} | {r['view_size']} | {r['view_pixels']:,} | {r['frame_ms']:.0f} | "
                     f"{r['fps']:.3g} | {r['view_pixels'] / base['view_pixels']:.3f} | "
                     f"{r['frame_ms'] / base['frame_ms']:.3f} |")
    text = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "player-fps.json", {"scene": args.scene, "commit": git_commit(), "rows": rows})
    atomic_write_bytes(args.out / "player-fps.md", text.encode())
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
