"""Video (hrtgl.video): panel videos decode to the panels exactly, quilt videos (4:2:0) within a
PSNR floor; render --video, interleave and play --quilts with a quilt video; atomic writes; the
one-line errors, PyAV missing included."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from helpers import ROOT, SCENES, interleave_reference, run_main, source_panels
from hrtgl.errors import HrtglError
from hrtgl.metrics import psnr
from hrtgl.output import make_quilt
from hrtgl.player import QuiltSource
from hrtgl.quilts import QuiltVideo, quilt_sequence, quilt_tiles
from hrtgl.video import Encoding, VideoReader, VideoWriter, require_av

# the quilt encoding (4:2:0, crf 15) measured 37.7-38.2 dB on the knot's 16-view quilts
# (tools/video_chroma.py, docs/video-chroma.md) and 38.3-39.0 dB on these 8-view ones
QUILT_PSNR_FLOOR = 35.0
KNOT = SCENES / "knot.toml"


@pytest.fixture(scope="module")
def rendered(ctx, knot, small_display):
    """Three frames of the knot, 8 views of 256x192 on test-small: (panels, quilts)."""
    from hrtgl.renderer import Renderer
    with Renderer(knot, small_display, views=8, ctx=ctx) as r:
        return [r.panel(f) for f in range(3)], [make_quilt(r.views(f)) for f in range(3)]


def decode(path) -> list[np.ndarray]:
    with VideoReader(path) as video:
        return list(video)


def leftovers(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def run_cli(*args, cwd, env=None):
    env = env or dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "hrtgl", *map(str, args)], cwd=cwd, capture_output=True,
                          text=True, timeout=300, env=env)


@pytest.mark.parametrize("suffix", [".mp4", ".mkv"])
def test_panel_video_is_lossless(tmp_path, rendered, suffix):
    """Rendered panels and a frame of noise (every subpixel independent) come back bit for bit."""
    panels = rendered[0] + [np.random.default_rng(5).integers(0, 256, (288, 384, 3), dtype=np.uint8)]
    path = tmp_path / f"panels{suffix}"
    with VideoWriter(path, "panel", fps=25) as video:
        for panel in panels:
            video.write(panel)
    assert video.record()["frames"] == 4 and video.record()["pix_fmt"] == "rgb24"
    with VideoReader(path) as reader:
        assert (reader.frames, reader.size, reader.fps, reader.codec) == (4, (384, 288), 25.0, "h264")
        back = list(reader)
    assert len(back) == 4
    for got, want in zip(back, panels):
        assert got.dtype == np.uint8 and np.array_equal(got, want)
    assert leftovers(tmp_path) == []


def test_quilt_video_round_trip(tmp_path, rendered):
    """Quilts through 4:2:0 H.264 keep a PSNR floor; the same encoding ruins a panel (why panels
    get the lossless RGB encoding)."""
    quilts = rendered[1]
    path = tmp_path / "knot_qs2x4a1.3333.mp4"
    with VideoWriter(path, "quilt", fps=30) as video:
        for quilt in quilts:
            video.write(quilt)
    back = decode(path)
    assert len(back) == 3 and back[0].shape == (768, 512, 3)
    scores = [psnr(got, want) for got, want in zip(back, quilts)]
    assert min(scores) >= QUILT_PSNR_FLOOR, scores
    with VideoWriter(tmp_path / "panel420.mp4", "quilt") as video:
        video.write(rendered[0][0])
    assert psnr(decode(tmp_path / "panel420.mp4")[0], rendered[0][0]) < min(scores) - 5   # 29.2 vs 37.5 dB
    sequence = quilt_sequence(path)
    assert isinstance(sequence, QuiltVideo) and len(sequence) == 3 and sequence.view_size == (256, 192)
    assert sequence.views(2).shape == (8, 192, 256, 3) and sequence.name == "knot"
    sequence.close()


def test_writer_is_atomic(tmp_path):
    """The target changes only when the writer closes cleanly; no temporary file is left either way."""
    target = tmp_path / "clip.mp4"
    target.write_bytes(b"the old file")
    frames = np.zeros((2, 32, 48, 3), np.uint8)
    with pytest.raises(RuntimeError, match="stop"):
        with VideoWriter(target, "panel") as video:
            video.write(frames[0])
            assert leftovers(tmp_path)   # the frames go to a temporary file beside the target
            raise RuntimeError("stop")
    assert target.read_bytes() == b"the old file" and leftovers(tmp_path) == []
    with pytest.raises(HrtglError, match="frame 1 is 32x32, the video's frames are 48x32"):
        with VideoWriter(target, "panel") as video:
            video.write(frames[0])
            video.write(np.zeros((32, 32, 3), np.uint8))
    with pytest.raises(HrtglError, match="no frames to write"):
        VideoWriter(target, "panel").close()
    with pytest.raises(HrtglError, match="4:2:0 video needs an even width and height"):
        with VideoWriter(tmp_path / "odd.mp4", "quilt") as video:
            video.write(np.zeros((32, 17, 3), np.uint8))
    with pytest.raises(HrtglError, match="FFmpeg has no libnope encoder"):   # e.g. a PyAV built without x264
        with VideoWriter(tmp_path / "none.mp4", Encoding("none", "libnope", "yuv420p")) as video:
            video.write(frames[0])
    assert target.read_bytes() == b"the old file" and leftovers(tmp_path) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.mp4"]
    with VideoWriter(target, "panel") as video:
        video.write(frames[1])
    assert len(decode(target)) == 1


def test_render_video_cli(tmp_path, ctx, knot, small_display):
    """render --video: the panels, exactly, at the frame rate asked; FILE.json records it; an existing
    video is kept without --force; --quilt names the file after the quilt and encodes the quilts."""
    from hrtgl.renderer import Renderer
    path = tmp_path / "v" / "knot.mp4"
    args = ["render", KNOT, "--display", "test-small", "--views", "8", "--frames", "3", "--video", path]
    res = run_cli(*args, "--fps", "24", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[0] == str(path)
    with VideoReader(path) as video:
        assert (video.frames, video.size, video.fps) == (3, (384, 288), 24.0)
    record = json.loads(path.with_name("knot.mp4.json").read_text())
    assert record["video"]["frames"] == 3 and record["video"]["encoding"] == "panel"
    assert [e["frame"] for e in record["frames"]] == [0, 1, 2] and "gbuffer" in record["frames"][0]["timings_ms"]
    back = decode(path)
    with Renderer(knot, small_display, views=8, ctx=ctx) as r:
        assert all(np.array_equal(back[f], r.panel(f)) for f in range(3))
        quilts = [make_quilt(r.views(f)) for f in range(2)]
    before = path.stat().st_mtime_ns
    again = run_cli(*args, cwd=tmp_path)
    assert again.returncode == 2 and again.stderr.count("\n") == 1
    assert "knot.mp4 exists" in again.stderr and "--force" in again.stderr
    assert path.stat().st_mtime_ns == before
    res = run_cli("render", KNOT, "--display", "test-small", "--views", "8", "--frames", "2", "--quilt",
                  "--video", path, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    qpath = tmp_path / "v" / "knot_qs2x4a1.3333.mp4"
    assert res.stdout.splitlines()[0] == str(qpath)
    back = decode(qpath)
    assert len(back) == 2 and back[0].shape == (768, 512, 3)
    assert min(psnr(g, w) for g, w in zip(back, quilts)) >= QUILT_PSNR_FLOOR
    assert json.loads(qpath.with_name(qpath.name + ".json").read_text())["video"]["encoding"] == "quilt"
    assert leftovers(path.parent) == [] and path.stat().st_mtime_ns == before


@pytest.mark.parametrize("failure", [HrtglError("the GPU fell over"), KeyboardInterrupt()], ids=["error", "interrupt"])
def test_render_video_failure_leaves_nothing(tmp_path, monkeypatch, capsys, failure):
    """A frame that fails mid-video: no video, no half-written temporary file, no FILE.json."""
    from hrtgl.renderer import Renderer
    real = Renderer.panel

    def panel(self, frame=0, *a, **k):
        if frame == 2:
            raise failure
        return real(self, frame, *a, **k)

    monkeypatch.setattr(Renderer, "panel", panel)
    out = tmp_path / "v"
    rc, err = run_main(["render", KNOT, "--display", "test-small", "--views", "4", "--view-size", "64x48",
                        "--frames", "4", "--video", out / "clip.mp4"], capsys)
    if isinstance(failure, KeyboardInterrupt):
        assert rc == 130 and "interrupted" in err
    else:
        last = err.rstrip("\n").split("\n")[-1]   # after the progress bar: the error, one line
        assert rc == 2 and last.startswith("hrtgl: error: the GPU fell over; no video written"), err
    assert not out.exists()   # the folder the command made for the video is removed, being empty


def test_interleave_quilt_video(tmp_path, small_display):
    """hrtgl interleave of a quilt video: a panel video whose frames are the decoded quilts
    interleaved, exactly, at the quilt video's frame rate."""
    rng = np.random.default_rng(6)
    quilt = tmp_path / "clip_qs4x2a1.3333.mp4"
    with VideoWriter(quilt, "quilt", fps=12) as video:
        for _ in range(2):
            video.write(make_quilt(rng.integers(0, 256, (8, 24, 32, 3), dtype=np.uint8), 4, 2))
    res = run_cli("interleave", quilt, "--display", "test-small", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    out = tmp_path / "clip_panel.mp4"
    assert res.stdout.splitlines()[0] == str(out) and "2 frames of 8 views of 32x24" in res.stdout
    with VideoReader(out) as video:
        assert (video.frames, video.size, video.fps) == (2, (384, 288), 12.0)
    for panel, image in zip(decode(out), decode(quilt), strict=True):
        assert np.array_equal(panel, interleave_reference(small_display, quilt_tiles(image, 4, 2, 8)))
    bad = run_cli("interleave", quilt, "--display", "test-small", "--out", tmp_path / "p.png", cwd=tmp_path)
    assert bad.returncode == 2 and "a quilt video interleaves into a panel video" in bad.stderr


def random_quilt_video(path, frames: int, views: int, seed: int) -> list:
    """A 4x2 quilt video of random 32x24 views; returns each decoded frame's views."""
    rng = np.random.default_rng(seed)
    with VideoWriter(path, "quilt") as video:
        for _ in range(frames):
            video.write(make_quilt(rng.integers(0, 256, (views, 24, 32, 3), dtype=np.uint8), 4, 2))
    return [quilt_tiles(image, 4, 2, views) for image in decode(path)]


def test_quilt_video_playback(ctx, tmp_path, small_display):
    """The player's quilt source reads a video in order and starts over when it loops."""
    path = tmp_path / "loop_qs4x2a1.3333_v7.mkv"
    views = random_quilt_video(path, 3, 7, seed=7)
    source = QuiltSource(quilt_sequence(path), small_display)
    assert source.name == "loop" and source.sequence.info.views == 7
    frames = (0, 1, 2, 3, 5, 4)
    for frame, shown in zip(frames, source_panels(ctx, source, frames)):
        assert np.array_equal(shown, interleave_reference(small_display, views[frame % 3])), frame
    assert source.sequence is None                      # closed, with its video reader


def test_play_quilt_video_in_a_window(tmp_path, small_display):
    """hrtgl play --quilts VIDEO under Xvfb shows the video's quilts interleaved, looping."""
    from PIL import Image
    from helpers import x_env, xvfb
    path = tmp_path / "clip_qs4x2a1.3333.mp4"
    views = random_quilt_video(path, 2, 8, seed=8)
    with xvfb(640, 480) as display:
        res = run_cli("play", "--quilts", path, "--display", "test-small", "--windowed", "--frames", "3",
                      "--record", tmp_path / "rec", cwd=tmp_path, env=x_env(display))
    assert res.returncode == 0, res.stderr + res.stdout
    for frame in range(3):
        shown = np.asarray(Image.open(tmp_path / "rec" / f"panel_{frame:04d}.png"))
        assert np.array_equal(shown, interleave_reference(small_display, views[frame % 2])), frame


def test_missing_av_is_one_clear_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "av", None)   # import av raises ImportError
    with pytest.raises(HrtglError, match=r"video needs PyAV, which is not installed: pip install 'hrtgl\[video\]'"):
        require_av()
    rc, err = run_main(["render", KNOT, "--display", "test-small", "--video", tmp_path / "x.mp4"], capsys)
    assert rc == 2 and err.count("\n") == 1 and "pip install 'hrtgl[video]'" in err
    (tmp_path / "q_qs2x2a1.mp4").write_bytes(b"")
    rc, err = run_main(["interleave", tmp_path / "q_qs2x2a1.mp4", "--display", "test-small"], capsys)
    assert rc == 2 and err.count("\n") == 1 and "pip install 'hrtgl[video]'" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["q_qs2x2a1.mp4"]
    # without --video nothing needs PyAV
    rc, err = run_main(["render", KNOT, "--display", "test-small", "--views", "4", "--view-size", "64x48",
                        "--out", tmp_path / "png"], capsys)
    assert rc == 0, err


def _garbage(tmp_path):
    path = tmp_path / "bad_qs2x2a1.mp4"
    path.write_bytes(b"\x00not a video" * 100)
    return path


BAD = [
    ("extension", lambda t: ["render", KNOT, "--video", t / "x.avi"], "unknown video extension '.avi'"),
    ("no-extension", lambda t: ["render", KNOT, "--video", t / "x"], "unknown video extension '(none)'"),
    ("fps-zero", lambda t: ["render", KNOT, "--video", t / "x.mp4", "--fps", "0"], "argument --fps: '0' must be"),
    ("fps-negative", lambda t: ["render", KNOT, "--video", t / "x.mp4", "--fps", "-5"], "argument --fps"),
    ("fps-inf", lambda t: ["batch", KNOT, "--video", t / "x.mp4", "--fps", "inf"], "argument --fps: 'inf'"),
    ("fps-text", lambda t: ["render", KNOT, "--video", t / "x.mp4", "--fps", "fast"], "'fast' is not a number"),
    ("fps-alone", lambda t: ["render", KNOT, "--fps", "24"], "--fps: only with --video"),
    ("video-resume", lambda t: ["render", KNOT, "--video", t / "x.mp4", "--resume"], "--video and --resume"),
    ("video-out", lambda t: ["render", KNOT, "--video", t / "x.mp4", "--out", t / "o"], "--video and --out"),
    ("odd-quilt", lambda t: ["render", KNOT, "--display", "test-small", "--views", "2", "--refs", "2",
                             "--view-size", "17x16",
                             "--quilt", "--video", t / "x.mp4"], "17x32 frames: 4:2:0 video needs an even width"),
    ("name-grid", lambda t: ["render", KNOT, "--display", "test-small", "--views", "8", "--quilt",
                             "--video", t / "x_qs3x3a1.mp4"], "the name says a 3x3 quilt of 9 views"),
    ("unreadable", lambda t: ["interleave", _garbage(t), "--display", "test-small"], "cannot read the video"),
    ("missing", lambda t: ["interleave", t / "none_qs2x2a1.mp4", "--display", "test-small"],
     "video file not found"),
    ("play-unreadable", lambda t: ["play", "--quilts", _garbage(t), "--display", "test-small"],
     "cannot read the video"),
    ("not-quilt-name", lambda t: ["interleave", t / "plain.mp4", "--display", "test-small"], "not a quilt name"),
]


@pytest.mark.parametrize("argv, needle", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_video_input(tmp_path, capsys, argv, needle):
    rc, err = run_main(argv(tmp_path), capsys)
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert needle in err, err
    assert not list(tmp_path.glob("x*")) and leftovers(tmp_path) == []
