"""Writing results: atomic files (temporary name, then rename), quilts, output folders."""
from __future__ import annotations

import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from .errors import HrtglError


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one."""
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except FileNotFoundError:
        raise HrtglError(f"{path.parent}: output folder does not exist") from None
    except PermissionError:
        raise HrtglError(f"{path.parent}: output folder is not writable (permission denied)") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise HrtglError(f"{path}: cannot write: {exc.strerror or exc}") from None


def png_bytes(image: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def write_png(path: Path, image: np.ndarray) -> None:
    atomic_write_bytes(path, png_bytes(image))


def write_json(path: Path, data) -> None:
    atomic_write_bytes(path, (json.dumps(data, indent=2, default=_json_default) + "\n").encode())


def _json_default(value):
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating,)):
        return float(value)
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serializable: {type(value).__name__}")


def prepare_out_dir(path: Path) -> Path:
    """Create the output folder (and parents); a clear error if impossible."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise HrtglError(f"{path}: output path exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except PermissionError:
        raise HrtglError(f"{path}: cannot create output folder (permission denied)") from None
    except OSError as exc:
        raise HrtglError(f"{path}: cannot create output folder: {exc.strerror}") from None
    if not os.access(path, os.W_OK):
        raise HrtglError(f"{path}: output folder is not writable (permission denied)")
    return path


def refuse_overwrite(paths, force: bool) -> None:
    existing = [p for p in paths if Path(p).exists()]
    if existing and not force:
        more = f" (and {len(existing) - 1} more)" if len(existing) > 1 else ""
        raise HrtglError(f"{existing[0]} exists{more}; use --force to overwrite")


# ---------------------------------------------------------------- quilts
def quilt_grid(n: int, width: int, height: int) -> tuple[int, int]:
    """(columns, rows) for n tiles: few empty tiles, roughly square overall."""
    best = None
    for cols in range(1, n + 1):
        rows = math.ceil(n / cols)
        score = (rows * cols - n) + 4.0 * abs(math.log(cols * width / (rows * height)))
        if best is None or score < best[0]:
            best = (score, cols, rows)
    return best[1], best[2]


def aspect_text(width: int, height: int) -> str:
    return f"{width / height:.4f}".rstrip("0").rstrip(".")


def quilt_name(stem: str, cols: int, rows: int, width: int, height: int, views: int | None = None) -> str:
    """Looking Glass convention: <stem>_qs{cols}x{rows}a{aspect}.png, plus _v{views} when
    fewer than cols * rows tiles hold views (hrtgl.quilts reads it back)."""
    count = f"_v{views}" if views is not None and views < cols * rows else ""
    return f"{stem}_qs{cols}x{rows}a{aspect_text(width, height)}{count}.png"


def make_quilt(views: np.ndarray, cols: int | None = None, rows: int | None = None) -> np.ndarray:
    """Tile (N, H, W, 3) views: view 0 bottom-left, left to right, then bottom to top."""
    n, h, w, c = views.shape
    if cols is None or rows is None:
        cols, rows = quilt_grid(n, w, h)
    if cols * rows < n:
        raise HrtglError(f"a {cols}x{rows} quilt holds {cols * rows} views, not {n}")
    quilt = np.zeros((rows * h, cols * w, c), dtype=views.dtype)
    for i in range(n):
        col, row = i % cols, i // cols
        top = (rows - 1 - row) * h
        quilt[top:top + h, col * w:(col + 1) * w] = views[i]
    return quilt


def split_quilt(quilt: np.ndarray, cols: int, rows: int, n: int | None = None) -> np.ndarray:
    """Inverse of make_quilt: (N, H, W, C) views from a quilt image."""
    qh, qw = quilt.shape[:2]
    if qw % cols or qh % rows:
        raise HrtglError(f"quilt of {qw}x{qh} pixels does not divide into {cols}x{rows} tiles")
    w, h = qw // cols, qh // rows
    n = cols * rows if n is None else n
    views = np.empty((n, h, w) + quilt.shape[2:], dtype=quilt.dtype)
    for i in range(n):
        col, row = i % cols, i // cols
        top = (rows - 1 - row) * h
        views[i] = quilt[top:top + h, col * w:(col + 1) * w]
    return views
