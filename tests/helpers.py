"""Helpers the tests share (tests import these, never each other or conftest)."""
from __future__ import annotations

import io
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

import hrtgl
from hrtgl.cli import main
from hrtgl.display import load_display
from hrtgl.viewmap import EPS

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "scenes"


def unchecked_rig(views, refs, zero_parallax, spacing, viewing_angle, view_size):
    """A Rig made without its limits (hrtgl/rig.py), e.g. views smaller than MIN_VIEW_SIDE,
    for a unit test of one stage at a size that can be followed by hand; the Renderer and
    resolve_rig never see such a rig."""
    from hrtgl.rig import Rig
    rig = object.__new__(Rig)
    for key, value in dict(views=views, refs=refs, zero_parallax=zero_parallax, spacing=spacing,
                           viewing_angle=viewing_angle, view_size=tuple(view_size)).items():
        object.__setattr__(rig, key, value)
    return rig


def write_scene(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


MINIMAL_SCENE = """
[camera]
position = [0.0, 0.0, 5.0]
target = [0.0, 0.0, 0.0]
fov_y = 40.0
near = 0.5
far = 50.0

[[lights]]
position = [3.0, 3.0, 5.0]

[[objects]]
primitive = "icosphere"
params = { radius = 1.0, subdivisions = 3 }
[objects.material]
diffuse = [0.8, 0.4, 0.2]
"""


def interleave_reference(display, views):
    """numpy twin of the colour interleave (glsl/interleave.frag, common_interleave.glsl):
    each subpixel takes its channel from its view's pixel under the subpixel's centre."""
    n, h, w, _ = views.shape
    W, H = display.size
    vmap = display.view_map(n).reshape(H, W, 3)
    y_gl = (H - 1 - np.arange(H))[:, None, None]
    x = np.arange(W)[None, :, None]
    i = np.arange(3)[None, None, :]
    px = np.clip(np.floor((x + (i + 0.5) / 3.0) * w / W).astype(int), 0, w - 1)
    py = np.clip(np.floor((y_gl + 0.5) * h / H).astype(int), 0, h - 1)
    row = h - 1 - py                                   # view rows top-down
    return views[vmap, np.broadcast_to(row, vmap.shape), np.broadcast_to(px, vmap.shape),
                 np.broadcast_to(i, vmap.shape)]


def eq11_reference(width, height, n_views, period, slant, offset, invert=False, rows=None):
    """Paper Eq. 11 as the method notes fix it, in float64, written independently:
    v = frac((k + offset - 3 l tan(alpha)) / P) * N, view = floor(v) (EPS for boundaries)."""
    k = np.arange(3 * width, dtype=np.float64)[None, :]
    l = (np.arange(height, dtype=np.float64) if rows is None else np.asarray(rows, np.float64))[:, None]
    v = np.mod((k + offset - slant * l) / period, 1.0)
    if invert:
        v = 1.0 - v
    return np.mod(np.floor(v * n_views + EPS), n_views).astype(np.int64)


def profile(tmp_path, period=4.0, slant=0.25, offset=0.0, invert=False, w=40, h=24, views=16):
    text = f"""
name = "t"
[panel]
width = {w}
height = {h}
[lens]
period_subpixels = {period}
slant_subpixels_per_row = {slant}
offset_subpixels = {offset}
invert = {str(invert).lower()}
[views]
count = {views}
viewing_angle = 20.0
view_size = [32, 24]
"""
    path = tmp_path / "p.toml"
    path.write_text(text)
    return load_display(path)


def source_panels(ctx, source, frames) -> list[np.ndarray]:
    """The panels a player frame source (hrtgl.player.source) draws for ``frames``, through an
    offscreen framebuffer on ``ctx``: (H, W, 3) uint8, rows top-down. Opens and closes it."""
    from hrtgl.gl import release_framebuffer
    rb = ctx.renderbuffer(source.display.size, 4)
    fbo = ctx.framebuffer([rb])
    w, h = source.display.size
    source.open(ctx, print)
    try:
        panels = []
        for frame in frames:
            source.render_to(fbo, frame)
            panels.append(np.frombuffer(fbo.read(components=3, alignment=1), np.uint8).reshape(h, w, 3)[::-1])
        return panels
    finally:
        source.close()
        release_framebuffer(ctx, fbo, rb)

def render_map(ctx, display, n):
    """Run the GPU interleave pass on views whose pixels hold their view index."""
    from hrtgl.gl import release_framebuffer
    from hrtgl.shaders import ProgramCache
    from hrtgl.stages.interleave import ColorInterleave, PanelMap
    programs = ProgramCache(ctx)
    w, h = display.view_size
    data = np.zeros((n, h, w, 4), np.uint8)
    data[..., :3] = np.arange(n, dtype=np.uint8)[:, None, None, None]
    colors = ctx.texture_array((w, h, n), 4, data.tobytes())
    colors.filter = (0x2600, 0x2600)
    panel_map = PanelMap(display)
    inter = ColorInterleave(ctx, programs)
    rb = ctx.renderbuffer(display.size, 4)
    fbo = ctx.framebuffer([rb])
    inter.render(fbo, panel_map, colors, n, (w, h))
    out = np.frombuffer(fbo.read(components=3, alignment=1), np.uint8).reshape(display.height, display.width, 3)
    release_framebuffer(ctx, fbo, rb)
    colors.release()
    inter.release()
    panel_map.release()
    programs.release()
    return out[::-1].reshape(display.height, 3 * display.width).astype(np.int64)


SOURCES = Path(hrtgl.__file__).resolve().parent.parent   # the hrtgl this session imports


@contextmanager
def xvfb(width: int, height: int):
    """An Xvfb server with one WxHx24 screen on a free display number; yields ':N'.
    -noreset: an X server resets when its last client disconnects, and a client connecting
    during the reset is refused (the robust scenario closes one player and opens another)."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.fail("Xvfb is not installed: the player tests need it (tools/setup installs the Debian "
                    "package xvfb)")
    read_fd, write_fd = os.pipe()
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen([exe, "-displayfd", str(write_fd), "-screen", "0", f"{width}x{height}x24",
                             "-nolisten", "tcp", "-noreset"], pass_fds=(write_fd,), stdout=log, stderr=log)
    os.close(write_fd)
    try:
        ready, _, _ = select.select([read_fd], [], [], 30)
        number = os.read(read_fd, 64).decode().strip() if ready else ""
        if not number.isdigit():
            log.seek(0)
            pytest.fail(f"Xvfb did not start: {log.read().decode(errors='replace')[-500:]}")
        yield f":{number}"
    finally:
        os.close(read_fd)
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


def x_env(display: str) -> dict:
    env = dict(os.environ, DISPLAY=display, PYTHONPATH=str(SOURCES))
    env.pop("WAYLAND_DISPLAY", None)
    return env


def unprivileged(fn) -> dict:
    """Run fn() in a forked child without root's file-permission override (uid nobody when
    run as root); returns what fn returned (a JSON-able dict). The child makes no GL calls."""
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        try:
            os.close(r)
            if os.geteuid() == 0:
                os.setgroups([])
                os.setgid(65534)
                os.setuid(65534)
            result = fn()
        except BaseException as exc:
            result = {"crash": repr(exc)}
        os.write(w, json.dumps(result).encode())
        os._exit(0)
    os.close(w)
    with os.fdopen(r) as f:
        data = f.read()
    os.waitpid(pid, 0)
    return json.loads(data)


def cli_in_child(argv) -> dict:
    err = io.StringIO()
    old = sys.stderr
    sys.stderr = err
    try:
        try:
            rc = main([str(a) for a in argv])
        except SystemExit as exc:
            rc = exc.code
    finally:
        sys.stderr = old
    return {"rc": rc, "err": err.getvalue()}


def run_main(argv, capsys) -> tuple[int, str]:
    """hrtgl's CLI in this process: (exit status, what it printed on stderr)."""
    from hrtgl.cli import main
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:   # argparse usage errors
        rc = exc.code
    return rc, capsys.readouterr().err
