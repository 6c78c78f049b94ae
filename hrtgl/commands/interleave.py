"""``hrtgl interleave``: an existing quilt (from hrtgl, Blender, Unity, ...) as a panel image, or a
quilt video as a panel video."""
from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

from ..errors import HrtglError
from ..output import prepare_out_dir, refuse_overwrite, write_png
from ..video import fps_arg, is_video
from .common import positive_int


def add_parser(sub):
    p = sub.add_parser("interleave", help="interleave a quilt (image or video) into a panel image (or video)",
                       description="Turn a quilt (<name>_qs{columns}x{rows}a{aspect}.png, view 0 bottom-left, "
                                   "left to right then bottom to top) into the panel image of a display, with "
                                   "the same GPU interleave pass as rendered views. A quilt video (.mp4, .mkv, "
                                   ".mov; needs PyAV) becomes a panel video, encoded losslessly.")
    p.add_argument("quilt", help="quilt image (PNG, JPEG, ...) or video (.mp4, .mkv, .mov) named "
                                 "<name>_qs{columns}x{rows}a{aspect}")
    p.add_argument("--display", default="seed-8k", metavar="PROFILE",
                   help="display profile: built-in name, TOML path or Looking Glass visual.json (default seed-8k)")
    p.add_argument("--views", type=positive_int, metavar="N",
                   help="number of views in the quilt (default: columns x rows, or the name's _v{N})")
    p.add_argument("--out", metavar="FILE", help="panel PNG, or for a quilt video the panel video (default: "
                                                 "<name>_panel.png or <name>_panel.<video extension> next to it)")
    p.add_argument("--fps", type=fps_arg, metavar="FPS",
                   help="frame rate of the panel video (default: the quilt video's)")
    p.add_argument("--force", action="store_true", help="overwrite an existing output")
    return p


def run(args) -> int:
    from ..display import load_display
    from ..quilts import load_quilt
    display = load_display(args.display)
    if is_video(args.quilt):
        return interleave_video(args, display)
    if args.fps is not None:
        raise HrtglError("--fps: only for a quilt video")
    views, info = load_quilt(args.quilt, args.views)
    quilt = Path(args.quilt)
    out = Path(args.out) if args.out else quilt.with_name(f"{info.stem or quilt.stem}_panel.png")
    prepare_out_dir(out.parent if str(out.parent) else Path("."))
    refuse_overwrite([out], args.force)
    with _interleaver(display) as (q, gl):
        panel = q.panel(views)
    write_png(out, panel)
    n, h, w = views.shape[:3]
    print(out)
    print(f"{gl}; {info.cols}x{info.rows} quilt, {n} views of {w}x{h} -> panel {display.width}x{display.height} "
          f"({display.name})")
    return 0


def interleave_video(args, display) -> int:
    """A quilt video, frame by frame, into a panel video (hrtgl.video's lossless panel encoding)."""
    import sys
    from tqdm import tqdm
    from ..quilts import QuiltVideo
    from ..video import DEFAULT_FPS, VideoWriter
    quilt = Path(args.quilt)
    source = QuiltVideo(quilt, args.views)     # opened and its first frame decoded: a bad file fails here
    info = source.info
    out = Path(args.out) if args.out else quilt.with_name(f"{info.stem or quilt.stem}_panel{quilt.suffix}")
    if not is_video(out):
        raise HrtglError(f"--out {out}: a quilt video interleaves into a panel video: give a .mp4, .mkv or .mov name")
    prepare_out_dir(out.parent if str(out.parent) else Path("."))
    refuse_overwrite([out], args.force)
    fps = args.fps or source.fps or DEFAULT_FPS
    try:
        with _interleaver(display) as (q, gl), VideoWriter(out, "panel", fps=fps) as video:
            for frame in tqdm(range(len(source)), desc="interleave", unit="frame", file=sys.stderr,
                              disable=len(source) == 1):
                video.write(q.panel(source.views(frame)))
    finally:
        source.close()
    n, (w, h) = info.views, source.view_size
    print(out)
    print(f"{gl}; {info.cols}x{info.rows} quilt video, {video.frames} frames of {n} views of {w}x{h} -> panel video "
          f"{display.width}x{display.height} ({display.name}) at {float(video.rate):g} fps")
    return 0


@contextmanager
def _interleaver(display):
    """A headless context and a QuiltInterleaver for ``display``: yields (interleaver, GL renderer string)."""
    from ..context import create_context, renderer_string
    from ..quilts import QuiltInterleaver
    ctx = create_context()
    try:
        with QuiltInterleaver(ctx, display) as q:
            yield q, renderer_string(ctx)
    finally:
        ctx.release()
