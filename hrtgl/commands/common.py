"""Arguments and set-up shared by the commands."""
from __future__ import annotations

import argparse
import re

from ..errors import HrtglError
from ..provenance import cpu_count, git_commit  # noqa: F401  (the commands' imports)
from ..rig import DEFAULT_FILL, DEFAULT_RESOLVE, FILLS, MAX_TEXTURE_SIDE, MIN_VIEW_SIDE, RESOLVES

VIEW_SIZE = re.compile(r"^(\d+)x(\d+)$")


def view_size(text: str) -> tuple[int, int]:
    m = VIEW_SIZE.match(text.strip())
    if not m:
        raise argparse.ArgumentTypeError(f"'{text}' is not WIDTHxHEIGHT (e.g. 1024x768)")
    w, h = int(m.group(1)), int(m.group(2))
    if not (MIN_VIEW_SIDE <= w <= MAX_TEXTURE_SIDE and MIN_VIEW_SIDE <= h <= MAX_TEXTURE_SIDE):
        raise argparse.ArgumentTypeError(f"'{text}': each side must be in {MIN_VIEW_SIDE}..{MAX_TEXTURE_SIDE}")
    return w, h


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"'{text}' must be at least 1")
    return value


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"'{text}' must be finite")
    return value


def add_scene_args(p, methods=True, scene_optional=False) -> None:
    p.add_argument("scene", nargs="?" if scene_optional else None, help="scene TOML file")
    p.add_argument("--display", default="seed-8k", metavar="PROFILE",
                   help="display profile: built-in name (seed-8k, test-small) or TOML path (default seed-8k)")
    p.add_argument("--views", type=positive_int, metavar="N", help="number of views (default: display's)")
    p.add_argument("--refs", type=refs_arg, metavar="M", help="number of reference views (default 4), or 'auto': "
                   "the fewest meeting --target-psnr against ECVIR on a calibration frame")
    p.add_argument("--target-psnr", type=finite_float, metavar="DB", help="with --refs auto: mean PSNR (dB) to meet")
    p.add_argument("--view-size", type=view_size, metavar="WxH", help="size of each view (default: display's)")
    p.add_argument("--zero-parallax", type=finite_float, metavar="D", help="zero-parallax distance d_h")
    p.add_argument("--viewing-angle", type=finite_float, metavar="DEG", help="viewing angle in degrees")
    p.add_argument("--fill", choices=FILLS, default=DEFAULT_FILL,
                   help="hole fill: seed Eq. 5 interpolation, or depth-aware (prefer background)")
    p.add_argument("--resolve", choices=RESOLVES, default=DEFAULT_RESOLVE,
                   help=f"HRT's pixels that no reference saw: fill (the row fill, --fill) or trace (each "
                        f"pixel's own ray traced against the scene's BVH; exact); default {DEFAULT_RESOLVE}")
    p.add_argument("--fit", action="store_true",
                   help="zero-parallax plane at the scene's centre, scene scaled into the display's comfortable "
                        "depth range (at most 1 view pixel between neighbouring views)")
    p.add_argument("--quiet", action="store_true",
                   help="no warnings on stderr (geometry too near the rig, the camera inside a mesh, depth far "
                        "outside the display's comfortable range, a mesh file cut off; they are still recorded), "
                        "nor the note before a large scene's BVH is built")


def refs_arg(text: str):
    return "auto" if text.strip() == "auto" else positive_int(text)


def rig_overrides(args) -> dict:
    """The rig values given on the command line. ``--refs auto`` is resolved here: a
    calibration render picks the count (hrtgl/adaptive.py), reported on stderr."""
    rig = dict(views=args.views, refs=args.refs, view_size=args.view_size,
               zero_parallax=args.zero_parallax, viewing_angle=args.viewing_angle)
    target = getattr(args, "target_psnr", None)
    if args.refs == "auto":
        if target is None:
            raise HrtglError("--refs auto: give the PSNR to meet with --target-psnr DB")
        import sys
        from ..adaptive import choose_refs
        scene, display = load_inputs(args)
        frames = getattr(args, "frames", None)
        first = frame_range(frames)[0] if frames is not None else 0
        choice = choose_refs(scene, display, target, frame=first, fill=getattr(args, "fill", DEFAULT_FILL),
                             **{k: v for k, v in rig.items() if k != "refs"})
        print(f"hrtgl: {choice.describe()}", file=sys.stderr)
        args.refs_choice = choice.as_dict()
        rig["refs"] = choice.refs
    elif target is not None:
        raise HrtglError("--target-psnr: only with --refs auto")
    return rig


def load_inputs(args):
    """(scene, display) of the command line, the scene fitted with --fit."""
    return _load(args, with_meshes=False)[:2]


def load_inputs_and_meshes(args):
    """(scene, display, meshes): as load_inputs, with the objects' MeshData (meshes.build_mesh,
    in order; --fit changes only the objects' transforms, so they serve the fitted scene too)."""
    return _load(args, with_meshes=True)


def _load(args, with_meshes: bool):
    from ..display import load_display
    from ..meshes import build_mesh
    from ..scene import load_scene
    scene = load_scene(args.scene)
    display = load_display(args.display)
    fit = getattr(args, "fit", False)
    meshes = [build_mesh(o) for o in scene.objects] if with_meshes or fit else None
    if fit:
        import sys
        from ..fit import fit_scene
        refs = args.refs if isinstance(args.refs, int) else None
        scene, fitted = fit_scene(scene, display, meshes, views=args.views, refs=refs, view_size=args.view_size,
                                  viewing_angle=args.viewing_angle, zero_parallax=args.zero_parallax)
        print(f"hrtgl: {fitted.describe()}", file=sys.stderr)
    return scene, display, meshes


def status_printer(args):
    """Where a Renderer's one-line notes before long one-time work go (its ``status``):
    stderr, as ``hrtgl: ...``, unless --quiet or --no-progress (through tqdm, so that a
    progress bar on stderr is redrawn below the line, not broken by it)."""
    if getattr(args, "quiet", False) or getattr(args, "no_progress", False):
        return None
    import sys
    from tqdm import tqdm
    return lambda line: tqdm.write(f"hrtgl: {line}", file=sys.stderr)


def preflight_warnings(args, scene, display, rig, meshes, frames) -> list[str]:
    """hrtgl.preflight's warnings for this run, each printed on stderr as one line
    (``hrtgl: warning: ...``) unless --quiet; returned for the run's record. render and
    compare call it once their Renderer exists (it refuses what it cannot render), so that
    no warning comes before an error."""
    import sys
    from ..preflight import check
    found = check(scene, display, rig, meshes, frames)
    if not getattr(args, "quiet", False):
        for line in found:
            print(f"hrtgl: warning: {line}", file=sys.stderr)
    return found


def add_panel_pass_arg(p) -> None:
    from ..stages.shade import PANEL_PASS_CHOICES
    p.add_argument("--panel-pass", choices=PANEL_PASS_CHOICES, default="auto",
                   help="how hrt/dibr make the panel: fused (shade and interleave in one pass), two-pass "
                        "(shade every view pixel once, then interleave) or auto (the cheaper for the rig "
                        "by the measured cost model; default); the panel is the same")


def add_free_space_arg(p) -> None:
    from ..rig import DEFAULT_FREE_SPACE
    p.add_argument("--free-space", action=argparse.BooleanOptionalAction, default=DEFAULT_FREE_SPACE,
                   help="HRT keeps a background sample only where some reference sees the pixel's whole ray "
                        "free; the others are traced or filled like holes (no background leaking into "
                        "disocclusions; costs a pass over the background pixels; default: on with --resolve "
                        "trace, off with fill; DIBR never)")


def rig_record(rig) -> dict:
    """The resolved rig as written to render.json / compare --json."""
    return rig.as_dict(ref_views=True)


def add_batch_args(p) -> None:
    """The options of a batch of frames into an output folder, the same for hrtgl render and
    hrtgl batch (each adds its own --frames and --video)."""
    from ..video import DEFAULT_FPS, fps_arg
    add_scene_args(p)
    add_free_space_arg(p)
    add_panel_pass_arg(p)
    p.add_argument("--method", default="hrt", help="hrt (default), ecvir, or another registered method")
    p.add_argument("--out", metavar="DIR", help="output folder (default out/<scene name>)")
    p.add_argument("--save-views", "--quilt", dest="quilt", action="store_true",
                   help="also write the views as one quilt PNG per frame (Looking Glass layout)")
    p.add_argument("--fps", type=fps_arg, metavar="FPS", help=f"frame rate of the --video (default {DEFAULT_FPS:g})")
    p.add_argument("--force", action="store_true",
                   help="start the batch over: render every frame again, overwriting existing outputs (and the "
                        "--video)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted batch in --out: keep the frames its manifest (render.json, "
                        "batch.json) records once they verify (decode, size, SHA-256), render the others "
                        "(hrtgl batch always does; hrtgl render without it refuses to overwrite)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def check_batch_args(args) -> None:
    """The batch options that cannot go together, and the method and fill, checked before
    anything is created."""
    from ..renderer import Renderer
    Renderer._check_method(args.method)
    Renderer._check_fill(args.fill)
    if args.resume and args.force:
        raise HrtglError("--resume and --force: give one (--resume continues a batch, --force starts it over)")
    if args.video is None and args.fps is not None:
        raise HrtglError("--fps: only with --video FILE")


def video_target(job, video) -> tuple:
    """(path, kind, (width, height)) of the --video ``video`` of ``job``: its panels, or with
    --quilt its quilts (the path then gets the quilt name), checked and its folder made before
    anything renders."""
    from pathlib import Path
    from ..output import prepare_out_dir, quilt_grid
    from ..quilts import quilt_video_path
    from ..video import ENCODINGS, require_av, video_format
    require_av()
    path = Path(video)
    video_format(path)
    kind = "quilt" if job.quilt else "panel"
    rig = job.rig
    if job.quilt:
        cols, rows = quilt_grid(rig.views, *rig.view_size)
        path = quilt_video_path(path, cols, rows, rig.view_size, rig.views)
    height, width, _ = job.quilt_shape() if job.quilt else job.panel_shape()
    ENCODINGS[kind].check_size(width, height, path)
    prepare_out_dir(path.parent)
    return path, kind, (width, height)


def batch_job(args, scene, display, rig):
    """The manifest.Job of the command line's batch options."""
    from ..manifest import Job
    return Job(scene=scene, display=display, rig=rig, method=args.method, fill=args.fill, resolve=args.resolve,
               free_space=args.free_space, panel_pass=args.panel_pass, quilt=args.quilt, fit=bool(args.fit))


def frame_range(frames: int | None) -> range:
    count = frames if frames is not None else 1
    if count < 1:
        raise HrtglError(f"--frames {count}: must be at least 1")
    return range(count)
