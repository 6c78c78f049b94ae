"""No leaks (50 renders with changing N and M end with the GL object count they started
with), two renderers in one process each draw in their own context, and a GL error inside
a stage raises an error naming that stage."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from helpers import SCENES
from hrtgl import gl, sweeps
from hrtgl.cli import main
from hrtgl.errors import GLStageError
from hrtgl.methods import REGISTRY
from hrtgl.renderer import Renderer
from hrtgl.scene import load_scene
from hrtgl.stages.common import StageTimer
from hrtgl.stages.gbuffer import GBuffers

SIZE = (32, 24)
DISPLAY = sweeps.sweep_display(width=96, height=72, view_size=SIZE, views=8)
METHODS = [m for m in ("hrt", "ecvir", "dibr") if m in REGISTRY]


def test_fifty_renders_changing_n_and_m_do_not_leak(ctx, knot):
    configs = [(8, 4), (5, 3), (12, 2), (3, 3), (1, 1), (16, 4), (7, 1), (9, 5)]
    with Renderer(knot, DISPLAY, ctx=ctx, views=8, refs=4, view_size=SIZE) as r:
        for m in METHODS:                       # every method once at the first rig
            r.panel(0, method=m)
        after_first = gl.live_object_count()
        renders = len(METHODS)
        for (n, refs), m in zip(itertools.islice(itertools.cycle(configs[1:]), 50 - 2 * len(METHODS)),
                                itertools.cycle(METHODS)):
            r.set_rig(views=n, refs=refs, view_size=(SIZE[0] + 16 * (n % 2), SIZE[1]))
            r.panel(n % 3, method=m)
            renders += 1
        r.set_rig(views=8, refs=4, view_size=SIZE)
        for m in METHODS:                       # and again at the first rig
            r.panel(0, method=m)
            renders += 1
        assert renders == 50
        assert gl.live_object_count() == after_first
    # and nothing of the renderer outlives close()
    before = gl.live_object_count()
    for n in (4, 6):
        with Renderer(knot, DISPLAY, ctx=ctx, views=n, view_size=SIZE) as r:
            r.panel(0)
    assert gl.live_object_count() == before


def test_two_renderers_in_one_process_each_draw_their_own_scene(knot):
    """Each Renderer owns a context; GL calls go to the current one. Before its calls made
    their own context current, the renderer made last drew every renderer's frames."""
    spheres = load_scene(SCENES / "spheres.toml")
    rig = dict(views=4, refs=2, view_size=SIZE)
    with Renderer(knot, DISPLAY, **rig) as r:
        alone = {"knot": (r.panel(0), r.views(0))}
    with Renderer(spheres, DISPLAY, **rig) as r:
        alone["spheres"] = (r.panel(0), r.views(0))
    assert not np.array_equal(alone["knot"][0], alone["spheres"][0])
    with Renderer(knot, DISPLAY, **rig) as a, Renderer(spheres, DISPLAY, **rig) as b:
        for _ in range(2):                  # alternating, the one made last first
            for name, r in (("spheres", b), ("knot", a)):
                panel, views = r.panel(0), r.views(0)
                assert np.array_equal(panel, alone[name][0]), name
                assert np.array_equal(views, alone[name][1]), name


def test_gl_error_names_the_stage(ctx):
    timer = StageTimer(ctx)
    with pytest.raises(GLStageError, match=r"OpenGL error GL_INVALID_ENUM after stage 'provoked'") as info:
        with timer.stage("provoked"):
            gl._gl().glBindTexture(0xDEAD, 0)            # not a texture target
    assert info.value.stage == "provoked"
    assert ctx.error == "GL_NO_ERROR"                   # reported once, not left behind


def _broken_gbuffer_render(original):
    def render(self, *args, **kwargs):
        original(self, *args, **kwargs)
        gl._gl().glBindTexture(0xDEAD, 0)                # a GL error inside stage 'gbuffer'
    return render


def test_gl_error_in_a_renderer_stage(ctx, knot, monkeypatch):
    with Renderer(knot, DISPLAY, ctx=ctx, views=4, view_size=SIZE) as r:
        good = r.panel(0)
        monkeypatch.setattr(GBuffers, "render", _broken_gbuffer_render(GBuffers.render))
        with pytest.raises(GLStageError, match=r"after stage 'gbuffer'"):
            r.panel(1)
        monkeypatch.undo()
        assert (r.panel(0) == good).all()               # the renderer goes on afterwards


def test_gl_error_on_the_command_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(GBuffers, "render", _broken_gbuffer_render(GBuffers.render))
    rc = main([str(a) for a in ["render", SCENES / "knot.toml", "--display", "test-small", "--views", "4",
                                "--view-size", "32x24", "--out", tmp_path / "out"]])
    err = capsys.readouterr().err
    assert rc == 2 and err == "hrtgl: error: OpenGL error GL_INVALID_ENUM after stage 'gbuffer'\n", err
    assert not (tmp_path / "out" / "panel_0000.png").exists()
