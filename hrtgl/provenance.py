"""Where a result came from: the commit of the hrtgl it ran and the machine's CPU count
(render.json, compare --json, batch.json and the bench record them), and for the bench
whether the sources had uncommitted changes."""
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


def source_state() -> dict:
    """The commit this runs from and whether hrtgl/ or glsl/ have uncommitted changes."""
    commit = git_commit()
    dirty = None
    if commit is None and os.environ.get("HRTGL_BENCH_COMMIT"):
        # a run from an exported tree (git archive) of that commit: clean by construction
        return {"commit": os.environ["HRTGL_BENCH_COMMIT"], "dirty": False}
    if commit and not (PACKAGE.parent / ".git").exists():
        # an installed package: tools/setup marked the commit when the sources had changes
        return {"commit": commit, "dirty": commit.endswith("+uncommitted")}
    if commit:
        try:
            out = subprocess.run(["git", "-C", str(PACKAGE.parent), "status", "--porcelain", "--", "hrtgl", "glsl"],
                                 capture_output=True, text=True, timeout=10)
            dirty = bool(out.stdout.strip())
        except (OSError, subprocess.TimeoutExpired):
            dirty = None
    return {"commit": commit, "dirty": dirty}
