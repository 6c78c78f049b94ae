#!/usr/bin/env python3
"""sha256 of the panel and the views of every shipped scene with every method, through
the public Renderer API, so a refactor can show it changed no pixel:

    .venv/bin/python tools/hash_outputs.py --json /tmp/hash_before.json
    ... change the code, tools/setup ...
    .venv/bin/python tools/hash_outputs.py --json /tmp/hash_after.json --compare /tmp/hash_before.json

A small rig (8 views of 256x192, 2 references, display test-small) keeps it to a few
minutes on llvmpipe. Each method is rendered at frame 0 and, for animated scenes, at
frame 1; HRT with both resolves (trace, the default, and fill), the background fill with
free space, and both panel passes. Runs the installed package (tools/setup first). Exits 1 when --compare
finds a hash that differs or is missing.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

RIG = dict(views=8, view_size=(256, 192), refs=2)
DISPLAY = "test-small"
# (label, Renderer keyword arguments)
VARIANTS = (("hrt", dict(method="hrt")), ("hrt-fill", dict(method="hrt", resolve="fill")),
            ("hrt-background", dict(method="hrt", resolve="fill", fill="background", free_space=True)),
            ("hrt-two-pass", dict(method="hrt", panel_pass="two-pass")),
            ("hrt-fused", dict(method="hrt", panel_pass="fused")),
            ("ecvir", dict(method="ecvir")), ("dibr", dict(method="dibr")),
            ("dibr-two-pass", dict(method="dibr", panel_pass="two-pass")), ("brt", dict(method="brt")))


def digest(array) -> str:
    return hashlib.sha256(array.tobytes()).hexdigest()


def hash_all(scenes) -> dict[str, str]:
    from hrtgl import Renderer, create_context, load_display, load_scene
    display = load_display(DISPLAY)
    ctx = create_context()
    out = {}
    try:
        for path in scenes:
            scene = load_scene(path)
            frames = (0, 1) if scene.turntable is not None else (0,)
            for label, kwargs in VARIANTS:
                start = time.perf_counter()
                with Renderer(scene, display, ctx=ctx, **kwargs, **RIG) as r:
                    for frame in frames:
                        key = f"{path.stem}/{label}/frame{frame}"
                        out[f"{key}/panel"] = digest(r.panel(frame))
                        out[f"{key}/views"] = digest(r.views(frame))
                print(f"{path.stem:10s} {label:9s} {time.perf_counter() - start:6.1f} s", file=sys.stderr)
    finally:
        ctx.release()
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--json", type=Path, help="write the hashes here")
    p.add_argument("--compare", type=Path, help="hashes to compare against (exit 1 on any difference)")
    p.add_argument("--scenes", nargs="*", type=Path, help="default: scenes/*.toml")
    args = p.parse_args(argv)
    scenes = args.scenes or sorted((ROOT / "scenes").glob("*.toml"))
    hashes = hash_all(scenes)
    text = json.dumps(hashes, indent=1, sort_keys=True) + "\n"
    if args.json:
        args.json.write_text(text)
    else:
        sys.stdout.write(text)
    if args.compare:
        old = json.loads(args.compare.read_text())
        bad = sorted(k for k in set(old) | set(hashes) if old.get(k) != hashes.get(k))
        for key in bad:
            print(f"differs: {key}: {old.get(key)} -> {hashes.get(key)}", file=sys.stderr)
        print(f"{len(hashes)} hashes, {len(bad)} differ from {args.compare}", file=sys.stderr)
        return 1 if bad else 0
    print(f"{len(hashes)} hashes", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
