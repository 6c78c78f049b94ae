"""Where a result came from: the commit of the hrtgl it ran and the machine's CPU count
(render.json, compare --json, batch.json and the bench record them)."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


def cpu_count() -> int:
    return os.cpu_count() or 1


def git_commit() -> str | None:
    """The commit of the hrtgl checkout this runs from, else the one tools/setup installed
    this package from (hrtgl/_install_commit.txt; '+uncommitted' when hrtgl/ or glsl/ had
    changes then), else None."""
    root = PACKAGE.parent
    if not (root / ".git").exists():
        try:
            return (PACKAGE / "_install_commit.txt").read_text().strip() or None
        except OSError:
            return None
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out.stdout.strip() or None
