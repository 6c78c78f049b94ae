"""A batch that loses nothing: `hrtgl render` writes every frame atomically and records it
(with its SHA-256) in render.json; `--resume` keeps the recorded frames that still verify
and renders the rest. Killed with SIGKILL mid-run, out of disk space, or facing a
read-only folder, a batch keeps what it wrote and says so in one line."""
from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from helpers import ROOT, SCENES
from hrtgl.cli import main
from helpers import cli_in_child, unprivileged

FRAMES = 8
ARGS = ["render", SCENES / "knot.toml", "--display", "test-small", "--views", "4", "--view-size", "64x48"]


def run(argv, capsys):
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:
        rc = exc.code
    return rc, capsys.readouterr().err


def panels(out: Path, frames: int) -> list[np.ndarray]:
    return [np.asarray(Image.open(out / f"panel_{f:04d}.png")) for f in range(frames)]


def recorded(out: Path) -> list[int]:
    try:
        return [e["frame"] for e in json.loads((out / "render.json").read_text())["frames"]]
    except (OSError, ValueError, KeyError):
        return []


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of the batch."""
    out = tmp_path_factory.mktemp("reference") / "out"
    assert main([str(a) for a in ARGS + ["--frames", str(FRAMES), "--out", out]]) == 0
    return out, panels(out, FRAMES)


def temporaries(out: Path) -> list[Path]:
    return list(out.glob(".*.tmp"))


def test_sigkill_then_resume_matches_uninterrupted(tmp_path, reference, capsys):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "hrtgl", *map(str, ARGS + ["--frames", str(FRAMES), "--out", out])],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=tmp_path)
    deadline = time.monotonic() + 120
    while len(recorded(out)) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    assert proc.wait(timeout=30) == -signal.SIGKILL
    done = recorded(out)
    assert 2 <= len(done) < FRAMES, done               # killed mid-batch
    # a recorded frame damaged after the fact is found and rendered again
    victim = out / f"panel_{done[0]:04d}.png"
    victim.write_bytes(victim.read_bytes()[:200])
    rc, err = run(ARGS + ["--frames", FRAMES, "--out", out, "--resume"], capsys)
    assert rc == 0, err
    assert f"{len(done) - 1} of {FRAMES} frames verified" in err and "1 failed verification" in err, err
    assert recorded(out) == list(range(FRAMES)) and not temporaries(out)
    for f, (got, want) in enumerate(zip(panels(out, FRAMES), reference[1])):
        assert np.array_equal(got, want), f
    # resuming a complete batch renders nothing and changes nothing
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    rc, err = run(ARGS + ["--frames", FRAMES, "--out", out, "--resume"], capsys)
    assert rc == 0 and {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def test_resume_refuses_other_parameters(tmp_path, capsys):
    out = tmp_path / "out"
    assert run(ARGS + ["--frames", 1, "--out", out], capsys)[0] == 0
    rc, err = run(ARGS + ["--frames", 1, "--out", out, "--resume", "--views", "5"], capsys)
    assert rc == 2 and err.count("\n") == 1, err
    assert "render.json: cannot resume: that batch has rig.views = 4, this run 5; use --force" in err, err
    rc, err = run(ARGS + ["--frames", 1, "--out", out], capsys)     # neither --resume nor --force
    assert rc == 2 and "use --force to overwrite, or --resume to continue the batch" in err, err


def test_disk_full_keeps_what_was_written(tmp_path, reference, capsys, monkeypatch):
    """ENOSPC while writing frame 2: one line, frames 0 and 1 kept and recorded, no
    temporary file left; --resume then finishes the batch."""
    out = tmp_path / "out"
    real_fsync = os.fsync
    calls = {"n": 0}

    def fsync(fd):
        calls["n"] += 1
        if calls["n"] == 5:          # per frame: the panel, then render.json -> 5th: frame 2's panel
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_fsync(fd)
    monkeypatch.setattr(os, "fsync", fsync)
    rc, err = run(ARGS + ["--frames", 4, "--out", out], capsys)
    monkeypatch.setattr(os, "fsync", real_fsync)
    # the error is one line after tqdm's progress bar (frames > 1)
    lines = [line for line in err.replace("\r", "\n").splitlines() if line.strip()]
    assert rc == 2 and lines[-1].startswith("hrtgl: error: "), err
    assert all("frame/s" in line for line in lines[:-1]), err
    err = lines[-1]
    assert "panel_0002.png: cannot write: No space left on device" in err, err
    assert "frame 2 is not complete, the 2 complete frames are kept" in err and "--resume" in err, err
    assert recorded(out) == [0, 1] and not temporaries(out)
    assert not (out / "panel_0002.png").exists()
    for got, want in zip(panels(out, 2), reference[1]):
        assert np.array_equal(got, want)
    rc, err = run(ARGS + ["--frames", 4, "--out", out, "--resume"], capsys)
    assert rc == 0 and "2 of 4 frames verified" in err, err
    for got, want in zip(panels(out, 4), reference[1]):
        assert np.array_equal(got, want)


def test_read_only_folder_keeps_what_was_written(capsys):
    """The folder turns read-only between runs: resuming stops with one line before any
    GL work and leaves the frames as they were (checked as uid nobody when run as root,
    whom file modes do not stop)."""
    base = Path(tempfile.mkdtemp(prefix="hrtgl-ro-"))
    base.chmod(0o755)
    out = base / "out"
    try:
        assert run(ARGS + ["--frames", 2, "--out", out], capsys)[0] == 0
        before = {p.name: p.read_bytes() for p in out.iterdir()}
        out.chmod(0o555)
        res = unprivileged(lambda: cli_in_child(ARGS + ["--frames", 4, "--out", out, "--resume"]))
        assert res.get("rc") == 2, res
        assert res["err"].count("\n") == 1 and f"{out}: output folder is not writable (permission denied)" in res["err"]
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    finally:
        out.chmod(0o755)
        for p in out.iterdir():
            p.unlink()
        out.rmdir()
        base.rmdir()
