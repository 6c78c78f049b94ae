"""A batch of frames and its manifest, shared by ``hrtgl render`` (render.json) and ``hrtgl
batch`` (batch.json).

A :class:`Job` is what every frame of a batch is rendered from (scene, display, rig, method
and its options). The manifest in the output folder records the job's parameters (everything
that changes a pixel, :meth:`Job.params`) and an entry per complete frame (its files and their
SHA-256, timings); :class:`Manifest` rewrites it whole, atomically, after every frame.
:func:`resume` reads it back: a manifest made with other parameters is refused, the frames
whose files still verify (decode completely at the right size, hash as recorded) are kept and
the others rendered again.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

from . import __version__
from .display import Display
from .errors import HrtglError
from .output import atomic_write_bytes, file_sha256, quilt_grid, quilt_name, verify_png, write_json
from .provenance import git_commit
from .rig import DEFAULT_FILL, DEFAULT_FREE_SPACE, DEFAULT_RESOLVE, Rig, free_space_for
from .scene import Scene

RENDER_MANIFEST = "render.json"   # hrtgl render's
BATCH_MANIFEST = "batch.json"     # hrtgl batch's


@dataclass(frozen=True)
class Job:
    """What every frame of a batch is rendered from (pickled to batch's workers). ``quilt``:
    each frame's views also as a quilt PNG; ``fit``: the scene was fitted (--fit), which the
    scene file's SHA-256 cannot say."""
    scene: Scene
    display: Display
    rig: Rig
    method: str = "hrt"
    fill: str = DEFAULT_FILL
    resolve: str = DEFAULT_RESOLVE
    free_space: bool | None = DEFAULT_FREE_SPACE
    panel_pass: str = "auto"
    quilt: bool = False
    fit: bool = False

    def renderer(self, **kwargs):
        """A Renderer for this job (``kwargs``: ctx, meshes, status)."""
        from .renderer import Renderer
        return Renderer(self.scene, self.display, self.rig, method=self.method, fill=self.fill,
                        free_space=self.free_space, panel_pass=self.panel_pass, resolve=self.resolve, **kwargs)

    def params(self) -> dict:
        """What a resumed batch must share with the batch whose frames it keeps, JSON-normalized:
        the scene, mesh and display files by SHA-256, the display's name, the method and its
        options, and the rig."""
        scene, display = self.scene, self.display
        source = Path(display.source) if display.source else None
        params = {
            "scene": str(Path(scene.path).resolve()),
            "scene_sha256": file_sha256(scene.path) if Path(scene.path).is_file() else None,
            "mesh_sha256": {str(o.mesh): file_sha256(o.mesh) for o in scene.objects
                            if o.mesh is not None and Path(o.mesh).is_file()},
            "display": display.name,
            "display_sha256": file_sha256(source) if source is not None and source.is_file() else None,
            "method": self.method, "fill": self.fill, "free_space": free_space_for(self.free_space, self.resolve),
            "resolve": self.resolve, "save_views": self.quilt, "fit": self.fit,
            "rig": self.rig.as_dict(),
        }
        return json.loads(json.dumps(params))

    def record(self, command) -> dict:
        """The manifest's first fields: provenance, the command line, the job as asked."""
        return {
            "hrtgl": __version__, "commit": git_commit(), "command": command,
            "scene": str(self.scene.path), "display": self.display.name, "method": self.method, "fill": self.fill,
            "resolve": self.resolve, "free_space": free_space_for(self.free_space, self.resolve),
            "panel_pass": self.panel_pass, "rig": self.rig.as_dict(ref_views=True),
            "panel_size": list(self.display.size),
        }

    def files(self, frame: int, numbered: bool = True) -> tuple[str, str]:
        """(panel, quilt) file names of ``frame``; the quilt's stem is the scene's name, with the
        frame number when ``numbered`` (a batch of more than one frame)."""
        cols, rows = quilt_grid(self.rig.views, *self.rig.view_size)
        stem = f"{self.scene.name}_{frame:04d}" if numbered else self.scene.name
        return f"panel_{frame:04d}.png", quilt_name(stem, cols, rows, *self.rig.view_size, views=self.rig.views)

    def outputs(self, out: Path, frames: range, numbered: bool = True) -> list[Path]:
        """The files of ``frames`` in ``out``: panels, and quilts with ``quilt``."""
        names = [self.files(f, numbered) for f in frames]
        return [out / p for p, _ in names] + ([out / q for _, q in names] if self.quilt else [])

    def panel_shape(self) -> tuple[int, int, int]:
        return (self.display.height, self.display.width, 3)

    def quilt_shape(self) -> tuple[int, int, int]:
        cols, rows = quilt_grid(self.rig.views, *self.rig.view_size)
        return (rows * self.rig.view_size[1], cols * self.rig.view_size[0], 3)


def write_frame(out: Path, frame: int, names: tuple[str, str], panel_png: bytes, quilt_png: bytes | None) -> dict:
    """Write a frame's PNG bytes atomically into ``out``; returns its manifest entry (file
    names and SHA-256)."""
    panel, quilt = names
    atomic_write_bytes(out / panel, panel_png)
    entry = {"frame": frame, "panel": panel, "panel_sha256": hashlib.sha256(panel_png).hexdigest()}
    if quilt_png is not None:
        atomic_write_bytes(out / quilt, quilt_png)
        entry.update(quilt=quilt, quilt_sha256=hashlib.sha256(quilt_png).hexdigest())
    return entry


@dataclass
class Manifest:
    """The manifest being written at ``path``: ``record`` (its fields; ``frames`` is filled
    here) and ``done`` ({frame: entry} of the complete frames). Written whole, atomically."""
    path: Path
    record: dict
    done: dict[int, dict] = field(default_factory=dict)

    def add(self, entry: dict) -> None:
        """A frame is complete: record it and write the manifest."""
        self.done[entry["frame"]] = entry
        self.write()

    def write(self) -> None:
        self.record["frames"] = [self.done[f] for f in sorted(self.done)]
        write_json(self.path, self.record)


@dataclass(frozen=True)
class Resumed:
    """What :func:`resume` found: ``kept`` {frame: entry} (verified), ``failed`` [(frame, why)]
    (recorded but no longer verifying), and whether a manifest was there."""
    kept: dict[int, dict]
    failed: list[tuple[int, str]]
    found: bool


def resume(job: Job, params: dict, out: Path, name: str, frames: range, numbered: bool = True,
           unrecorded: bool = False) -> Resumed:
    """The frames of ``frames`` that the manifest ``out/name`` records, made with ``params``
    (the job's), whose files still verify; with ``unrecorded`` also those it does not record
    whose files decode completely at the right size (batch: a frame written, then killed before
    its record). Raises HrtglError when the manifest there is unreadable or was made with other
    parameters."""
    path = out / name
    entries = read_entries(path, params)
    kept, failed = {}, []
    for frame in frames:
        entry = entries.get(frame) if entries is not None else None
        if entry is None and not unrecorded:
            continue
        names = job.files(frame, numbered)
        why = verify_frame(out, entry, names, job.panel_shape(), job.quilt_shape() if job.quilt else None)
        if why is None:
            kept[frame] = entry if entry is not None else {"frame": frame, "panel": names[0],
                                                           **({"quilt": names[1]} if job.quilt else {})}
        elif entry is not None:
            failed.append((frame, why))
    return Resumed(kept, failed, entries is not None)


def read_entries(path: Path, params: dict) -> dict[int, dict] | None:
    """{frame: entry} of the manifest ``path`` when it was made with ``params``; None when
    there is none. HrtglError when it is unreadable or was made with other parameters."""
    if not path.exists():
        return None
    hint = "use --force to start over, or another --out"
    try:
        old = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise HrtglError(f"{path}: cannot resume: not a readable {path.name} ({exc}); {hint}") from None
    there = old.get("params") if isinstance(old, dict) else None
    if not isinstance(there, dict):
        raise HrtglError(f"{path}: cannot resume: it records no batch parameters (written by an older hrtgl?); "
                         f"{hint}")
    for key, value in params.items():
        was = there.get(key)
        if was != value:
            if isinstance(value, dict) and isinstance(was, dict):   # name the sub-key that differs
                sub = next(k for k in sorted(set(value) | set(was)) if value.get(k) != was.get(k))
                key, was, value = f"{key}.{sub}", was.get(sub), value.get(sub)
            raise HrtglError(f"{path}: cannot resume: that batch has {key} = {was!r}, this run {value!r}; {hint}")
    frames = old.get("frames", [])
    return {e["frame"]: e for e in frames if isinstance(e, dict) and isinstance(e.get("frame"), int)} \
        if isinstance(frames, list) else {}


def verify_frame(out: Path, entry: dict | None, names: tuple[str, str], panel_shape, quilt_shape) -> str | None:
    """None when the frame's files (``names``: panel, quilt) are complete PNGs of the shapes
    (no quilt checked when ``quilt_shape`` is None) with the SHA-256 ``entry`` records (when it
    is not None); otherwise why not, in a few words."""
    entry = entry if entry is not None else {}
    panel, quilt = names
    if "frame" in entry and entry.get("panel") != panel:
        return f"recorded as {entry.get('panel')!r}"
    why = verify_png(out / panel, panel_shape, entry.get("panel_sha256"))
    if why is None and quilt_shape is not None:
        if "frame" in entry and entry.get("quilt") != quilt:
            return f"quilt recorded as {entry.get('quilt')!r}"
        why = verify_png(out / quilt, quilt_shape, entry.get("quilt_sha256"))
    return why
