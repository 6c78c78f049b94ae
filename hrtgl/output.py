"""Writing results: atomic files (temporary name, then rename), quilts, output folders."""
from __future__ import annotations

import hashlib
import io
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from .errors import HrtglError


_UMASK = os.umask(0o022)
os.umask(_UMASK)


def temp_beside(path: Path) -> Path:
    """A new, empty temporary file in ``path``'s folder (``.<name>.XXXX.tmp``, the usual mode)
    for a writer that needs a file name (a video muxer); finish with commit_temp or discard_temp."""
    fd, tmp = _mkstemp_beside(Path(path))
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)   # mkstemp makes 0600; outputs get the usual mode
    finally:
        os.close(fd)
    return Path(tmp)


def commit_temp(tmp: Path, path: Path) -> None:
    """fsync the finished temporary file ``tmp`` and rename it to ``path`` (readers see the old
    file or the whole new one); on failure it is deleted and HrtglError names ``path``."""
    try:
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except OSError as exc:
        discard_temp(tmp)
        raise HrtglError(f"{path}: cannot write: {exc.strerror or exc}") from None


def discard_temp(tmp: Path) -> None:
    try:
        os.unlink(tmp)
    except OSError:
        pass


def _mkstemp_beside(path: Path) -> tuple[int, str]:
    try:
        return tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except FileNotFoundError:
        raise HrtglError(f"{path.parent}: output folder does not exist") from None
    except PermissionError:
        raise HrtglError(f"{path.parent}: output folder is not writable (permission denied)") from None
    except OSError as exc:
        raise HrtglError(f"{path}: cannot write: {exc.strerror or exc}") from None


def replace_block(path: Path, begin: str, end: str, text: str) -> None:
    """Replace what lies between the marker lines ``begin`` and ``end`` in the file at
    ``path`` (a README's generated block) with ``text``, atomically."""
    from .errors import HrtglError
    path = Path(path)
    try:
        doc = path.read_text()
    except OSError as exc:
        raise HrtglError(f"{path}: cannot read: {exc.strerror or exc}") from None
    a = doc.find(begin)
    b = doc.find(end, a + len(begin)) if a >= 0 else -1
    if a < 0 or b < 0:
        raise HrtglError(f"{path}: no '{begin}' ... '{end}' block to fill")
    atomic_write_bytes(path, (doc[:a + len(begin)] + "\n" + text + doc[b:]).encode())


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one."""
    path = Path(path)
    fd, tmp = _mkstemp_beside(path)
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), 0o666 & ~_UMASK)   # mkstemp makes 0600; outputs get the usual mode
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        discard_temp(tmp)
        raise HrtglError(f"{path}: cannot write: {exc.strerror or exc}") from None


def png_bytes(image: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(image)).save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def write_png(path: Path, image: np.ndarray) -> str:
    """Write a PNG atomically; returns the SHA-256 (hex) of the bytes written."""
    data = png_bytes(image)
    atomic_write_bytes(path, data)
    return hashlib.sha256(data).hexdigest()


def file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def verify_png(path: Path, shape, sha256: str | None = None) -> str | None:
    """None if ``path`` is a complete PNG of ``shape`` (H, W, C) whose bytes hash to
    ``sha256`` (when given); otherwise why not, in a few words."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return "missing"
    except OSError as exc:
        return f"unreadable ({exc.strerror or exc})"
    if sha256 is not None and hashlib.sha256(data).hexdigest() != sha256:
        return "contents differ from the SHA-256 recorded"
    try:
        with Image.open(io.BytesIO(data)) as im:
            im.load()   # decodes every row: a truncated file fails here
            got = (im.height, im.width, len(im.getbands()))
    except Exception as exc:  # PIL raises many kinds for a broken file
        return f"does not decode ({type(exc).__name__})"
    if got != tuple(shape):
        return f"is {got[1]}x{got[0]}x{got[2]}, expected {shape[1]}x{shape[0]}x{shape[2]}"
    return None


def remove_stale_temps(targets) -> int:
    """Delete the temporary files that atomic writes of ``targets`` left unfinished (a killed run)."""
    count = 0
    for target in targets:
        target = Path(target)
        for tmp in target.parent.glob(f".{glob_escape(target.name)}.*.tmp"):
            try:
                tmp.unlink()
                count += 1
            except OSError:
                pass
    return count


def glob_escape(name: str) -> str:
    import glob
    return glob.escape(name)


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


# folders prepare_out_dir made in this process (parents first): a failed command removes the
# ones still empty (hrtgl.cli.main), so that a run that wrote nothing leaves nothing behind
_created: list[Path] = []


def prepare_out_dir(path: Path) -> Path:
    """Create the output folder (and parents); a clear error if impossible. The folders it
    creates are remembered for remove_created_empty_dirs."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise HrtglError(f"{path}: output path exists and is not a folder")
    missing = []
    for folder in (path.absolute(), *path.absolute().parents):
        if os.path.lexists(folder):
            break
        missing.append(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except PermissionError:
        raise HrtglError(f"{path}: cannot create output folder (permission denied)") from None
    except OSError as exc:
        raise HrtglError(f"{path}: cannot create output folder: {exc.strerror}") from None
    finally:
        _created.extend(f for f in reversed(missing) if f.is_dir())
    if not os.access(path, os.W_OK):
        raise HrtglError(f"{path}: output folder is not writable (permission denied)")
    return path


def remove_created_empty_dirs() -> list[Path]:
    """Remove the folders prepare_out_dir created in this process that are still empty, deepest
    first (a folder that existed before, or that holds anything, stays); returns those removed."""
    removed = []
    for folder in reversed(_created):
        try:
            folder.rmdir()   # only ever removes an empty folder
            removed.append(folder)
        except OSError:
            pass
    _created.clear()
    return removed


def forget_created_dirs() -> None:
    """A command succeeded (or starts): its folders are kept."""
    _created.clear()


def refuse_overwrite(paths, force: bool, hint: str = "") -> None:
    existing = [p for p in paths if Path(p).exists()]
    if existing and not force:
        more = f" (and {len(existing) - 1} more)" if len(existing) > 1 else ""
        raise HrtglError(f"{existing[0]} exists{more}; use --force to overwrite" + (f", {hint}" if hint else ""))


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
