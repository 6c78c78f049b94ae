#!/usr/bin/env python3
"""Where HRT's shading pass spends its time on this machine: the two-pass path's shade
stage (each sample the panel shows shaded once, in the blocks that hold a surface) with parts of glsl/common_deferred.glsl's
shade_dense taken out, against ECVIR's views stage, in rounds in one process.

    .venv/bin/python tools/shade_breakdown.py [--scene scenes/knot.toml] [--rounds 3] [--out docs]

Variants (each a copy of glsl/ with shade_dense replaced):
  full       the shipped shade_dense
  fetch      every texel and material fetch, no Blinn-Phong (a cheap mix of the inputs)
  shade      Blinn-Phong of a made-up sample, no fetch at all
  keys       the dense key, link and partner-key fetches only
Writes docs/shade-breakdown.{json,md} (medians over the rounds, with the load average).
"""
from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hrtgl import Renderer, load_display, load_scene  # noqa: E402
from hrtgl.commands.common import git_commit  # noqa: E402
from hrtgl.context import create_context, renderer_string  # noqa: E402
from hrtgl.output import atomic_write_bytes, write_json  # noqa: E402

BODIES = {
    "fetch": None,   # the shipped body with the Blinn-Phong call replaced (below)
    "shade": """vec3 shade_dense(int view, ivec2 px) {
    vec3 eye = view_eye(view);
    float z = zero_parallax + float(px.x & 7) * 0.01;
    vec3 p_world = view_point(eye, view, vec2(px) + 0.5, vec2(view_size), z);
    vec3 n = normalize(vec3(0.1, 0.2, 1.0) + vec3(float(px.y & 3) * 0.01));
    vec4 kd = material_diffuse(0), ks = material_specular(0);
    return blinn_phong(p_world, n, eye, kd.rgb, ks.rgb, ks.a);
}
""",
    "keys": """vec3 shade_dense(int view, ivec2 px) {
    DenseKeys k = dense_keys_at(view, px);
    return vec3(float(k.a.x) * 1e-3, k.t_hole, float(k.b_hole.x) * 1e-3) + (k.bg ? background : vec3(0.0));
}
""",
}
SHADE_CALL = "vec3 color = blinn_phong(p_world, n, eye, kd, ks, shininess);"
CHEAP_MIX = "vec3 color = kd * 0.5 + n * 0.25 + ks * 0.1 + vec3(shininess * 1e-4) + p_world * 1e-3;"


def make_variants(tmp: Path) -> dict[str, Path]:
    src = (ROOT / "glsl" / "common_deferred.glsl").read_text()
    start = src.index("vec3 shade_dense(int view, ivec2 px) {")
    dirs = {}
    for name in ("full", "fetch", "shade", "keys"):
        d = tmp / name
        shutil.copytree(ROOT / "glsl", d)
        if name == "fetch":
            if SHADE_CALL not in src:
                raise SystemExit(f"shade_breakdown: '{SHADE_CALL}' not in common_deferred.glsl; update this tool")
            text = src.replace(SHADE_CALL, CHEAP_MIX)
        elif name in BODIES:
            text = src[:start] + BODIES[name]
        else:
            text = src
        (d / "common_deferred.glsl").write_text(text)
        dirs[name] = d
    return dirs


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "knot.toml"))
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args(argv)
    scene, display = load_scene(args.scene), load_display("seed-8k")
    rig = dict(views=100, refs=4, view_size=(1024, 768))
    times: dict[str, list] = {}
    loads = [os.getloadavg()[0]]
    ctx = create_context()
    old = os.environ.get("HRTGL_GLSL_DIR")
    try:
        with tempfile.TemporaryDirectory() as tmp:
            dirs = make_variants(Path(tmp))
            for _ in range(args.rounds):
                for name in (*dirs, "ecvir"):
                    os.environ["HRTGL_GLSL_DIR"] = str(dirs.get(name, dirs["full"]))
                    method = "ecvir" if name == "ecvir" else "hrt"
                    with Renderer(scene, display, ctx=ctx, panel_pass="two-pass", **rig) as r:
                        r.panel(0, method)                       # warm-up: compile, allocate
                        r.panel(0, method)
                        times.setdefault(name, []).append(r.timings["views" if method == "ecvir" else "shade"])
                loads.append(os.getloadavg()[0])
    finally:
        if old is None:
            os.environ.pop("HRTGL_GLSL_DIR", None)
        else:
            os.environ["HRTGL_GLSL_DIR"] = old
        renderer = renderer_string(ctx)
        ctx.release()
    med = {k: statistics.median(v) for k, v in times.items()}
    pixels = rig["views"] * rig["view_size"][0] * rig["view_size"][1]
    data = {"scene": Path(args.scene).name, "rig": {**rig, "view_size": list(rig["view_size"])},
            "renderer": renderer, "commit": git_commit(), "load_average_1min": loads, "rounds": args.rounds,
            "ms": med, "ms_all": times, "ns_per_pixel": {k: v * 1e6 / pixels for k, v in med.items()}}
    what = {"full": "shade_dense as shipped", "fetch": "its fetches, no Blinn-Phong",
            "shade": "Blinn-Phong, no fetch", "keys": "dense key, link and partner key only",
            "ecvir": "ECVIR's views stage (rasterise + forward shading)"}
    lines = [f"HRT's shade stage (two-pass path: each sample the panel shows shaded once, in the blocks that "
             f"hold a surface; ns are per view pixel, shown or not), {rig['views']} views of "
             f"{rig['view_size'][0]}x{rig['view_size'][1]}, {data['scene']}, with parts of shade_dense taken out; "
             f"medians of {args.rounds} rounds in one process; {renderer}, commit {data['commit']}, 1-minute load "
             f"{min(loads):.1f}-{max(loads):.1f} (noisy where it is high).", "",
             "    .venv/bin/python tools/shade_breakdown.py", "",
             "| variant | what runs | ms | ns per view pixel | of full |", "|---|---|---:|---:|---:|"]
    for k in ("full", "fetch", "shade", "keys", "ecvir"):
        lines.append(f"| {k} | {what[k]} | {med[k]:.0f} | {data['ns_per_pixel'][k]:.1f} | "
                     f"{100 * med[k] / med['full']:.0f} % |")
    text = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    write_json(args.out / "shade-breakdown.json", data)
    atomic_write_bytes(args.out / "shade-breakdown.md", text.encode())
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
