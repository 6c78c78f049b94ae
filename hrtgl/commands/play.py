"""``hrtgl play``: the panel live in a fullscreen window on the SMV display, with keyboard tweaks."""
from __future__ import annotations

from pathlib import Path

from ..errors import HrtglError
from ..output import prepare_out_dir, refuse_overwrite
from .common import (add_panel_pass_arg, add_scene_args, load_inputs_and_meshes, positive_int, preflight_warnings,
                     rig_overrides)


def add_parser(sub):
    p = sub.add_parser("play", help="play a scene fullscreen on the SMV display, live keyboard tweaks",
                       description="Show the interleaved panel, rendered straight into a fullscreen window on "
                                   "the display's monitor, and change d_h, the viewing angle, N, M, the "
                                   "method, the fill and the camera live from the keyboard (H lists the keys).")
    add_scene_args(p, scene_optional=True)
    add_panel_pass_arg(p)
    p.add_argument("--quilts", metavar="DIR_OR_VIDEO",
                   help="instead of a scene: play the quilts in DIR (<name>_qs{cols}x{rows}a{aspect}.png, in name "
                        "order, looping), or the frames of a quilt video (<name>_qs{cols}x{rows}a{aspect}.mp4, "
                        ".mkv or .mov; needs PyAV), interleaved live for the display")
    p.add_argument("--monitor", metavar="NAME_OR_INDEX",
                   help="monitor by index or name (default: the one whose current mode is the panel's "
                        "resolution, else the primary)")
    p.add_argument("--windowed", action="store_true", help="a window of the panel's size instead of fullscreen")
    p.add_argument("--method", default="hrt", help="hrt (default), ecvir, or another registered method")
    p.add_argument("--frames", type=positive_int, metavar="K", help="quit after K displayed frames")
    p.add_argument("--record", metavar="DIR", help="save every displayed panel as DIR/panel_0000.png ...")
    p.add_argument("--screenshots", metavar="DIR", default=".",
                   help="folder for the C key's screenshots (default: the current folder)")
    p.add_argument("--force", action="store_true", help="overwrite existing --record frames")
    return p


def check_record(folder: Path, frames: int | None, force: bool) -> Path:
    """Create the --record folder; refuse to overwrite earlier frames without --force."""
    folder = prepare_out_dir(folder)
    if frames is not None:
        refuse_overwrite([folder / f"panel_{i:04d}.png" for i in range(frames)], force)
    else:
        refuse_overwrite(sorted(folder.glob("panel_[0-9][0-9][0-9][0-9]*.png")), force)
    return folder


def run(args) -> int:
    from ..methods import REGISTRY
    from ..player import Player, SceneSource
    if args.method not in REGISTRY:
        raise HrtglError(f"--method {args.method}: must be one of {', '.join(REGISTRY)}")
    if args.quilts is not None:
        return play_quilts(args)
    if args.scene is None:
        raise HrtglError("give a SCENE to play, or --quilts DIR")
    from ..cameras import resolve_rig
    scene, display, meshes = load_inputs_and_meshes(args)
    rig = resolve_rig(scene, display, **rig_overrides(args))
    preflight_warnings(args, scene, display, rig, meshes, range(args.frames or scene.frames))
    record = check_record(Path(args.record), args.frames, args.force) if args.record else None
    shots = Path(args.screenshots)
    if not shots.is_dir():
        raise HrtglError(f"--screenshots {shots}: not a folder")
    source = SceneSource(scene, display, rig, method=args.method, fill=args.fill, resolve=args.resolve,
                         panel_pass=args.panel_pass, meshes=meshes)
    with Player(source, monitor=args.monitor, windowed=args.windowed, frames=args.frames, record=record,
                screenshots=shots) as player:
        return player.run()


def play_quilts(args) -> int:
    """``--quilts DIR_OR_VIDEO``: the player's window and keys, frames from hrtgl.player.QuiltSource."""
    from ..display import load_display
    from ..player import Player, QuiltSource
    from ..quilts import quilt_sequence
    if args.scene is not None:
        raise HrtglError(f"give a SCENE or --quilts DIR, not both (got {args.scene} and --quilts {args.quilts})")
    for flag in ("refs", "view_size", "zero_parallax", "viewing_angle", "fit"):
        if getattr(args, flag, None):
            raise HrtglError(f"--{flag.replace('_', '-')}: not with --quilts (the quilts fix the views)")
    display = load_display(args.display)
    sequence = quilt_sequence(args.quilts, views=args.views)
    record = check_record(Path(args.record), args.frames, args.force) if args.record else None
    shots = Path(args.screenshots)
    if not shots.is_dir():
        raise HrtglError(f"--screenshots {shots}: not a folder")
    with Player(QuiltSource(sequence, display), monitor=args.monitor, windowed=args.windowed, frames=args.frames,
                record=record, screenshots=shots) as player:
        return player.run()
