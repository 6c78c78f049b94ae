"""Quilts in: reading quilt images (Looking Glass convention) and interleaving them on the GPU.

A quilt holds N views as tiles: view 0 bottom-left, left to right, then bottom
to top, named ``<name>_qs{cols}x{rows}a{aspect}.png`` (columns first). hrtgl
adds ``_v{N}`` after the aspect when fewer than cols * rows tiles are views
(its own quilts leave the last tiles blank then). Quilts, not interleaved
panels, are what to store or encode: chroma subsampling and any rescaling
destroy a subpixel-interleaved image.

    views, info = load_quilt("clip_qs8x6a0.75.png")          # (N, H, W, 3) uint8, rows top-down
    frames = quilt_sequence("clip_qs8x6a0.75.mp4")           # a quilt video (hrtgl.video) or a folder
    views = frames.views(3)                                  # frame 3's views
    with QuiltInterleaver(ctx, display) as q:
        panel = q.panel(views)                               # (Hp, Wp, 3) uint8, rows top-down

The interleave pass is stage 4's (hrtgl/stages/interleave.py, ColorInterleave
with the display's PanelMap): a quilt is interleaved exactly like rendered
views, every display profile (Eq. 11 or a Looking Glass calibration) included.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .rig import MAX_TEXTURE_SIDE, MAX_VIEWS
from .errors import HrtglError
from .output import split_quilt
from .stages.interleave import ColorInterleave, PanelMap, PanelTarget

QUILT_NAME = re.compile(r"_qs(\d+)x(\d+)a(\d+(?:\.\d*)?|\.\d+)(?:_v(\d+))?", re.IGNORECASE)
QUILT_SUFFIXES = (".png", ".jpg", ".jpeg", ".webp", ".bmp", ".tif", ".tiff")
MAX_QUILT_PIXELS = MAX_TEXTURE_SIDE ** 2


@dataclass(frozen=True)
class QuiltInfo:
    """What a quilt's name says: grid (columns, rows), the aspect of one view, the view count."""
    cols: int
    rows: int
    aspect: float
    views: int          # cols * rows unless the name (``_v{N}``) or the caller says fewer
    stem: str           # the name before ``_qs``

    @property
    def tiles(self) -> int:
        return self.cols * self.rows


def parse_quilt_name(path, views: int | None = None) -> QuiltInfo:
    """Grid, aspect and view count from ``<stem>_qs{cols}x{rows}a{aspect}[_v{N}]``; ``views``
    (e.g. a --views option) overrides the count. HrtglError naming the file otherwise."""
    name = Path(path).name
    matches = list(QUILT_NAME.finditer(Path(path).stem))
    if not matches:
        raise HrtglError(f"{path}: not a quilt name: expected <name>_qs{{columns}}x{{rows}}a{{aspect}} "
                         "(e.g. clip_qs8x6a0.75.png)")
    m = matches[-1]
    cols, rows, aspect = int(m.group(1)), int(m.group(2)), float(m.group(3))
    if cols < 1 or rows < 1 or cols * rows > MAX_VIEWS:
        raise HrtglError(f"{name}: a {cols}x{rows} quilt: columns and rows must be at least 1 and "
                         f"hold at most {MAX_VIEWS} views")
    if aspect <= 0:
        raise HrtglError(f"{name}: quilt aspect a{m.group(3)} must be > 0")
    count = int(m.group(4)) if m.group(4) else cols * rows
    if views is not None:
        count = views
    if not 1 <= count <= cols * rows:
        raise HrtglError(f"{name}: {count} views: a {cols}x{rows} quilt holds 1..{cols * rows}")
    return QuiltInfo(cols=cols, rows=rows, aspect=aspect, views=count, stem=Path(path).stem[:m.start()])


def read_image(path) -> np.ndarray:
    """(H, W, 3) uint8 RGB of an image file (any mode Pillow reads; alpha dropped)."""
    from PIL import Image
    path = Path(path)
    if not path.is_file():
        raise HrtglError(f"{path}: quilt file not found")
    Image.MAX_IMAGE_PIXELS = MAX_QUILT_PIXELS
    try:
        with Image.open(path) as im:
            if im.width * im.height > MAX_QUILT_PIXELS:
                raise HrtglError(f"{path}: {im.width}x{im.height} pixels, over the {MAX_TEXTURE_SIDE}x{MAX_TEXTURE_SIDE} limit")
            return np.asarray(im.convert("RGB"))
    except HrtglError:
        raise
    except PermissionError:
        raise HrtglError(f"{path}: quilt file is not readable (permission denied)") from None
    except Exception as exc:   # Pillow raises many types for broken files
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise HrtglError(f"{path}: cannot decode the quilt image: {text}") from None


def quilt_tiles(image: np.ndarray, cols: int, rows: int, n: int) -> np.ndarray:
    """(n, h, w, 3) views of a quilt image, rows top-down. Tiles that do not divide the image
    evenly (e.g. 4096 / 5 columns) start at the rounded fractional edge and are all
    floor(width / cols) x floor(height / rows) pixels (nearest sampling, at most a pixel off)."""
    qh, qw = image.shape[:2]
    if qw < cols or qh < rows:
        raise HrtglError(f"a {qw}x{qh} image cannot hold {cols}x{rows} tiles")
    if qw % cols == 0 and qh % rows == 0:
        return split_quilt(image, cols, rows, n)
    w, h = qw // cols, qh // rows
    views = np.empty((n, h, w) + image.shape[2:], dtype=image.dtype)
    for i in range(n):
        col, row = i % cols, i // cols
        x0 = min(int(round(col * qw / cols)), qw - w)
        bottom = min(int(round(row * qh / rows)), qh - h)   # from the bottom edge
        top = qh - bottom - h
        views[i] = image[top:top + h, x0:x0 + w]
    return views


def load_quilt(path, views: int | None = None) -> tuple[np.ndarray, QuiltInfo]:
    """((N, H, W, 3) uint8 views rows top-down, QuiltInfo) of a quilt file."""
    info = parse_quilt_name(path, views)
    image = read_image(path)
    try:
        tiles = quilt_tiles(image, info.cols, info.rows, info.views)
    except HrtglError as exc:
        raise HrtglError(f"{path}: {exc}") from None
    if min(tiles.shape[1:3]) < 1:
        raise HrtglError(f"{path}: tiles would be empty")
    return tiles, info


class QuiltInterleaver:
    """Interleaves views (e.g. a quilt's) onto a display's panel with stage 4's GPU pass.

    ``upload(views)`` puts (N, H, W, 3) uint8 views (rows top-down) in a texture array
    (reallocated only when N or the size changes); ``render_to(framebuffer)`` draws the panel
    into any framebuffer of the panel's size; ``panel(views)`` does both and reads it back.
    """

    def __init__(self, ctx, display):
        from .shaders import ProgramCache
        self.ctx = ctx
        self.display = display
        self.programs = ProgramCache(ctx)
        self.colors = None
        self.shape = None
        self.target = None   # the PanelTarget panel() draws into, made on first use
        self.panel_map = PanelMap(display)
        self.inter = ColorInterleave(ctx, self.programs)

    def upload(self, views: np.ndarray) -> None:
        views = np.asarray(views)
        if views.ndim != 4 or views.shape[3] != 3 or views.dtype != np.uint8:
            raise HrtglError(f"views must be (N, H, W, 3) uint8, got {views.shape} {views.dtype}")
        n, h, w, _ = views.shape
        if not 1 <= n <= MAX_VIEWS:
            raise HrtglError(f"{n} views: at most {MAX_VIEWS} (the GL texture-array layer limit)")
        if self.shape != (n, h, w):
            self.display.check_views(n)
            if self.colors is not None:
                self.colors.release()
            self.colors = self.ctx.texture_array((w, h, n), 3, alignment=1)
            self.colors.filter = (self.ctx.NEAREST, self.ctx.NEAREST)
            self.shape = (n, h, w)
        self.colors.write(np.ascontiguousarray(views[:, ::-1]).tobytes())   # GL rows bottom-up

    def render_to(self, framebuffer) -> None:
        if self.colors is None:
            raise HrtglError("no views uploaded")
        n, h, w = self.shape
        self.inter.render(framebuffer, self.panel_map, self.colors, n, (w, h))

    def panel(self, views: np.ndarray | None = None) -> np.ndarray:
        """(display height, display width, 3) uint8, rows top-down."""
        if views is not None:
            self.upload(views)
        if self.target is None:
            self.target = PanelTarget(self.ctx, self.display.size)
        self.render_to(self.target.framebuffer)
        return self.target.read()

    def release(self) -> None:
        if self.inter is None:
            return
        if self.target is not None:
            self.target.release()
            self.target = None
        if self.colors is not None:
            self.colors.release()
            self.colors = None
        self.inter.release()
        self.panel_map.release()
        self.programs.release()
        self.inter = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


# ------------------------------------------------------------------ playback
def quilt_files(folder) -> list[Path]:
    """The quilts in a folder, sorted by name (frame order)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise HrtglError(f"{folder}: quilt folder not found (or not a folder)")
    files = sorted(p for p in folder.iterdir()
                   if p.suffix.lower() in QUILT_SUFFIXES and QUILT_NAME.search(p.stem) and p.is_file())
    if not files:
        raise HrtglError(f"{folder}: no quilts (<name>_qs{{columns}}x{{rows}}a{{aspect}}.png) in this folder")
    return files


class QuiltSequence:
    """The quilts of a folder, in name order, decoded on demand. Frame i is quilt i mod len;
    every quilt must have the first one's grid, view count and tile size. ``name``: the first
    quilt's name before ``_qs`` (else the folder's). The player plays it through
    :class:`hrtgl.player.QuiltSource`."""

    def __init__(self, folder, views: int | None = None):
        self.folder = Path(folder)
        self.files = quilt_files(folder)
        self.views_override = views
        self.first, self.info = load_quilt(self.files[0], views)
        self.name = self.info.stem or self.folder.name

    def __len__(self) -> int:
        return len(self.files)

    @property
    def view_size(self) -> tuple[int, int]:
        return (self.first.shape[2], self.first.shape[1])

    def views(self, frame: int) -> np.ndarray:
        """(N, H, W, 3) uint8 views of frame ``frame`` (rows top-down)."""
        index = frame % len(self.files)
        if index == 0:
            return self.first
        views, info = load_quilt(self.files[index], self.views_override)
        if (info.cols, info.rows, info.views) != (self.info.cols, self.info.rows, self.info.views) \
                or views.shape[1:3] != self.first.shape[1:3]:
            raise HrtglError(f"{self.files[index]}: a {info.cols}x{info.rows} quilt of {info.views} views of "
                             f"{views.shape[2]}x{views.shape[1]}, unlike the first, {self.files[0].name} "
                             f"({self.info.cols}x{self.info.rows}, {self.info.views} views of "
                             f"{self.view_size[0]}x{self.view_size[1]})")
        return views

    def close(self) -> None:
        pass


class QuiltVideo:
    """The quilts of a video file (``<name>_qs{cols}x{rows}a{aspect}.mp4``), shaped like a
    QuiltSequence: frame i is video frame i mod len, decoded on demand (hrtgl.video.VideoReader:
    in order, starting over when playback loops). ``name``: the file's name before ``_qs``."""

    def __init__(self, path, views: int | None = None):
        from .video import VideoReader
        self.path = Path(path)
        self.info = parse_quilt_name(self.path, views)
        self.name = self.info.stem or self.path.stem
        self.reader = VideoReader(self.path)
        w, h = self.reader.size
        if w < self.info.cols or h < self.info.rows:
            raise HrtglError(f"{self.path}: a {w}x{h} video cannot hold {self.info.cols}x{self.info.rows} tiles")
        self.first = self.views(0)

    def __len__(self) -> int:
        return self.reader.frames

    @property
    def fps(self) -> float | None:
        return self.reader.fps

    @property
    def view_size(self) -> tuple[int, int]:
        return (self.reader.size[0] // self.info.cols, self.reader.size[1] // self.info.rows)

    def views(self, frame: int) -> np.ndarray:
        """(N, H, W, 3) uint8 views of frame ``frame`` (rows top-down)."""
        image = self.reader.frame(frame % len(self))
        return quilt_tiles(image, self.info.cols, self.info.rows, self.info.views)

    def close(self) -> None:
        self.reader.close()


def quilt_sequence(path, views: int | None = None):
    """The quilts at ``path``: a QuiltVideo for a video file, else a QuiltSequence of a folder."""
    from .video import is_video
    if is_video(path) and not Path(path).is_dir():
        return QuiltVideo(path, views)
    return QuiltSequence(path, views)


def quilt_video_path(path, cols: int, rows: int, view_size, views: int) -> Path:
    """``path`` for a quilt video, with the quilt name's ``_qs{cols}x{rows}a{aspect}[_v{N}]``
    appended to the stem unless it is there already; HrtglError if the name says another grid."""
    from .output import quilt_name
    path = Path(path)
    matches = list(QUILT_NAME.finditer(path.stem))
    if matches:
        info = parse_quilt_name(path)
        if (info.cols, info.rows, info.views) != (cols, rows, views):
            raise HrtglError(f"{path}: the name says a {info.cols}x{info.rows} quilt of {info.views} views, the "
                             f"render makes {cols}x{rows} of {views} (drop the _qs... part and hrtgl names it)")
        return path
    name = quilt_name(path.stem, cols, rows, *view_size, views=views)
    return path.with_name(name[:-len(".png")] + path.suffix)
