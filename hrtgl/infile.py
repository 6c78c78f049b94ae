"""Checked reads of input files (scenes, display profiles, meshes, Looking Glass
calibrations): each error is one line naming the path and what the file is for."""
from __future__ import annotations

from pathlib import Path

from .errors import HrtglError


def check_file(path: Path, what: str, detail: str = "") -> int:
    """The size in bytes of ``path``, after checking that it exists and is a file; HrtglError
    otherwise ('{path}: {what} file not found{detail}', '... path is not a file{detail}',
    '... file is not readable (permission denied)'). ``detail``, e.g. " (object 'tree')",
    ends the not-found and not-a-file messages."""
    path = Path(path)
    try:
        found, is_file = path.exists(), path.is_file()
        size = path.stat().st_size if is_file else 0
    except PermissionError:   # a folder on the way cannot be searched
        raise HrtglError(f"{path}: {what} file is not readable (permission denied)") from None
    except OSError as exc:
        raise HrtglError(f"{path}: cannot read {what} file: {exc.strerror or exc}") from None
    if not found:
        raise HrtglError(f"{path}: {what} file not found{detail}")
    if not is_file:
        raise HrtglError(f"{path}: {what} path is not a file{detail}")
    return size


def read_file(path: Path, what: str, size: int = -1) -> bytes:
    """The bytes of ``path`` (the first ``size`` when given: a readability probe), with the
    errors of check_file."""
    try:
        with open(path, "rb") as f:
            return f.read(size)
    except PermissionError:
        raise HrtglError(f"{path}: {what} file is not readable (permission denied)") from None
    except OSError as exc:
        raise HrtglError(f"{path}: cannot read {what} file: {exc.strerror or exc}") from None
