"""One EGL context for the whole test session; every test starts and ends without a GL error."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from helpers import ROOT, SCENES  # noqa: F401


@pytest.fixture(scope="session")
def ctx():
    from hrtgl.context import create_context
    context = create_context()
    yield context
    context.release()


@pytest.fixture(autouse=True)
def _gl_error_check(request):
    """Assert ctx.error == GL_NO_ERROR before and after each test that uses the context."""
    if "ctx" not in request.fixturenames:
        yield
        return
    context = request.getfixturevalue("ctx")
    assert context.error == "GL_NO_ERROR", "GL error left by an earlier test"
    yield
    assert context.error == "GL_NO_ERROR", "GL error raised by this test"


@pytest.fixture(scope="session")
def small_display():
    from hrtgl.display import load_display
    return load_display("test-small")


@pytest.fixture(scope="session")
def knot():
    from hrtgl.scene import load_scene
    return load_scene(SCENES / "knot.toml")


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
