"""hrtgl batch on Dask distributed: a LocalCluster of 2 worker processes on 127.0.0.1; the frames
must equal the single-process render pixel for pixel; resume keeps complete frames."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from helpers import ROOT, SCENES
from hrtgl import distributed
from hrtgl.rig import resolve_rig
from hrtgl.distributed import Job, parse_frames, run_batch
from hrtgl.errors import HrtglError
from hrtgl.manifest import BATCH_MANIFEST, resume
from hrtgl.output import make_quilt, verify_png
from hrtgl.renderer import Renderer


@pytest.fixture(scope="module")
def cluster():
    """The local cluster hrtgl batch starts without --scheduler: 2 worker processes on 127.0.0.1."""
    c = distributed._local_cluster(2)
    assert len(c.workers) == 2 and c.scheduler_address.startswith("tcp://127.0.0.1:")
    yield c
    c.close()


def read(path):
    return np.asarray(Image.open(path))


def test_parse_frames():
    assert parse_frames("2:5", 60) == range(2, 5)
    assert parse_frames("3:", 10) == range(3, 10)
    assert parse_frames(":2", 10) == range(0, 2)
    assert parse_frames("7", 10) == range(7, 8)
    for text in ("5:5", "3:1", "-1:2", "a:b", "1:2:3"):
        with pytest.raises(HrtglError, match="--frames"):
            parse_frames(text, 10)


def test_batch_identical_to_single_process(ctx, cluster, tmp_path, knot, small_display):
    rig = resolve_rig(knot, small_display, views=8)
    job = Job(scene=knot, display=small_display, rig=rig, quilt=True)
    frames = range(3, 6)
    said = []
    rec = run_batch(job, frames, tmp_path, scheduler=cluster.scheduler_address, workers=2, progress=False,
                    say=said.append)
    assert [e["frame"] for e in rec["frames"]] == rec["rendered"] == list(frames) and rec["skipped"] == []
    assert rec["worker_count"] == 2
    # one renderer per worker process, created on its first frame and reused after
    firsts = [e["worker"] for e in rec["frames"] if not e["renderer_reused"]]
    assert sorted(firsts) == sorted(set(firsts)) == sorted(rec["workers"])
    assert sum(rec["workers"].values()) == 3
    with Renderer(knot, small_display, rig, ctx=ctx) as r:
        for f in frames:
            panel_name, quilt_name = job.files(f)
            assert np.array_equal(read(tmp_path / panel_name), r.panel(f)), f
            assert np.array_equal(read(tmp_path / quilt_name), make_quilt(r.views(f))), f
    assert (tmp_path / "batch.json").is_file()
    assert not list(tmp_path.glob(".*.tmp"))


def test_batch_resume(cluster, tmp_path, knot, small_display):
    rig = resolve_rig(knot, small_display, views=4, view_size=(128, 96))
    job = Job(scene=knot, display=small_display, rig=rig, method="ecvir")
    run_batch(job, range(0, 3), tmp_path, scheduler=cluster.scheduler_address, progress=False, say=lambda s: None)
    names = [tmp_path / job.files(f)[0] for f in range(3)]
    kept = names[0].stat()
    names[1].write_bytes(names[1].read_bytes()[:100])       # a truncated copy
    names[2].unlink()
    assert verify_png(names[1], job.panel_shape()) and verify_png(names[0], job.panel_shape()) is None
    found = resume(job, job.params(), tmp_path, BATCH_MANIFEST, range(0, 3), unrecorded=True)
    assert sorted(found.kept) == [0] and [f for f, _ in found.failed] == [1, 2]   # truncated, missing
    said = []
    rec = run_batch(job, range(0, 3), tmp_path, scheduler=cluster.scheduler_address, progress=False,
                    say=said.append)
    assert rec["skipped"] == [0] and rec["rendered"] == [1, 2]
    assert [e["frame"] for e in rec["frames"]] == [0, 1, 2]
    assert "1 of 3 frames already complete" in said[0]
    assert names[0].stat().st_mtime_ns == kept.st_mtime_ns and all(verify_png(n, job.panel_shape()) is None
                                                                   for n in names)
    rec = run_batch(job, range(0, 3), tmp_path, scheduler=cluster.scheduler_address, progress=False,
                    say=said.append)
    assert rec["skipped"] == [0, 1, 2] and rec["rendered"] == []
    # a complete PNG with other pixels than batch.json recorded is rendered again
    Image.fromarray(np.zeros((288, 384, 3), np.uint8)).save(names[2])
    rec = run_batch(job, range(0, 3), tmp_path, scheduler=cluster.scheduler_address, progress=False,
                    say=said.append)
    assert rec["skipped"] == [0, 1] and rec["rendered"] == [2]
    # another batch's folder: refused, unless --force
    other = Job(scene=knot, display=small_display, rig=rig, method="hrt")
    with pytest.raises(HrtglError, match="that batch has method = 'ecvir', this run 'hrt'; use --force"):
        run_batch(other, range(0, 3), tmp_path, scheduler=cluster.scheduler_address, progress=False)
    rec = run_batch(job, range(0, 3), tmp_path, scheduler=cluster.scheduler_address, force=True, progress=False,
                    say=said.append)
    assert [e["frame"] for e in rec["frames"]] == rec["rendered"] == [0, 1, 2]


def test_cli(ctx, cluster, tmp_path, knot, small_display):
    """The command line, against the running scheduler."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = tmp_path / "o"
    res = subprocess.run([sys.executable, "-m", "hrtgl", "batch", SCENES / "knot.toml", "--display", "test-small",
                          "--views", "6", "--frames", "10:12", "--out", out, "--workers", "2", "--no-progress",
                          "--scheduler", cluster.scheduler_address],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[0] == str(out / "batch.json")
    assert "2 frames rendered" in res.stdout
    assert json.loads((out / "batch.json").read_text())["warnings"] == [] and "hrtgl: warning" not in res.stderr
    rig = resolve_rig(knot, small_display, views=6)
    with Renderer(knot, small_display, rig, ctx=ctx) as r:
        for f in (10, 11):
            assert np.array_equal(read(out / f"panel_{f:04d}.png"), r.panel(f))
    bad = subprocess.run([sys.executable, "-m", "hrtgl", "batch", SCENES / "knot.toml", "--frames", "4:2"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=60, env=env)
    assert bad.returncode == 2 and "--frames 4:2: need 0 <= A < B" in bad.stderr


def test_unreachable_scheduler(monkeypatch):
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT_S", 2.0)
    with pytest.raises(HrtglError, match="--scheduler tcp://127.0.0.1:9: cannot connect"):
        distributed.connect("tcp://127.0.0.1:9", 1)


def test_cli_video(cluster, tmp_path):
    """batch --video: the finished panels, in frame order, in one lossless video (and batch.json says
    so); an existing video is kept without --force."""
    from hrtgl.video import VideoReader
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out, video = tmp_path / "o", tmp_path / "clip.mkv"
    args = [sys.executable, "-m", "hrtgl", "batch", SCENES / "knot.toml", "--display", "test-small", "--views", "4",
            "--view-size", "64x48", "--frames", "2:5", "--out", out, "--no-progress", "--scheduler",
            cluster.scheduler_address, "--video", video, "--fps", "10"]
    res = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert res.returncode == 0, res.stderr
    assert f"{video}: 3 frames at 10 fps" in res.stdout
    with VideoReader(video) as reader:
        assert (reader.frames, reader.fps) == (3, 10.0)
        for f, image in zip(range(2, 5), reader, strict=True):
            assert np.array_equal(image, read(out / f"panel_{f:04d}.png")), f
    import json
    assert json.loads((out / "batch.json").read_text())["video"]["frames"] == 3
    again = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300, env=env)
    assert again.returncode == 2 and "clip.mkv exists; use --force" in again.stderr
