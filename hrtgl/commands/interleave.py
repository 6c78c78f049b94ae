"""``hrtgl interleave``: an existing quilt (from hrtgl, Blender, Unity, ...) as a panel image."""
from __future__ import annotations

from pathlib import Path

from ..output import prepare_out_dir, refuse_overwrite, write_png
from .common import positive_int


def add_parser(sub):
    p = sub.add_parser("interleave", help="interleave a quilt into a panel image",
                       description="Turn a quilt (<name>_qs{columns}x{rows}a{aspect}.png, view 0 bottom-left, "
                                   "left to right then bottom to top) into the panel image of a display, with "
                                   "the same GPU interleave pass as rendered views.")
    p.add_argument("quilt", help="quilt image (PNG, JPEG, ...) named <name>_qs{columns}x{rows}a{aspect}")
    p.add_argument("--display", default="seed-8k", metavar="PROFILE",
                   help="display profile: built-in name, TOML path or Looking Glass visual.json (default seed-8k)")
    p.add_argument("--views", type=positive_int, metavar="N",
                   help="number of views in the quilt (default: columns x rows, or the name's _v{N})")
    p.add_argument("--out", metavar="FILE", help="panel PNG (default: <name>_panel.png next to the quilt)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    return p


def run(args) -> int:
    from ..context import create_context, renderer_string
    from ..display import load_display
    from ..quilts import QuiltInterleaver, load_quilt
    display = load_display(args.display)
    views, info = load_quilt(args.quilt, args.views)
    quilt = Path(args.quilt)
    out = Path(args.out) if args.out else quilt.with_name(f"{info.stem or quilt.stem}_panel.png")
    prepare_out_dir(out.parent if str(out.parent) else Path("."))
    refuse_overwrite([out], args.force)
    ctx = create_context()
    try:
        with QuiltInterleaver(ctx, display) as q:
            panel = q.panel(views)
        gl = renderer_string(ctx)
    finally:
        ctx.release()
    write_png(out, panel)
    n, h, w = views.shape[:3]
    print(out)
    print(f"{gl}; {info.cols}x{info.rows} quilt, {n} views of {w}x{h} -> panel {display.width}x{display.height} "
          f"({display.name})")
    return 0
