"""One EGL context for the whole test session; every test starts and ends without a GL
error, on that context and on every context the test makes itself."""
from __future__ import annotations

import pytest

from helpers import SCENES


@pytest.fixture(scope="session")
def ctx():
    from hrtgl.context import create_context
    context = create_context()
    yield context
    context.release()


@pytest.fixture(autouse=True)
def _gl_error_check(request, monkeypatch):
    """Assert ctx.error == GL_NO_ERROR before and after each test that uses the session
    context, and on each context the test creates (a Renderer's own, e.g. in an in-process
    CLI run): when it is released, and at the end of the test for those still open."""
    import moderngl
    made = []       # [context, its GL error when released (None while open)]

    def tracked(create):
        def make(*args, **kwargs):
            new = create(*args, **kwargs)
            if any(entry[0] is new for entry in made):   # create_standalone_context calls create_context
                return new
            entry = [new, None]
            release = new.release

            def checked_release():
                if entry[1] is None:
                    entry[1] = new.error
                release()
            new.release = checked_release
            made.append(entry)
            return new
        return make

    # hrtgl.context.create_context calls these through the module: every context is seen
    monkeypatch.setattr(moderngl, "create_standalone_context", tracked(moderngl.create_standalone_context))
    monkeypatch.setattr(moderngl, "create_context", tracked(moderngl.create_context))
    context = request.getfixturevalue("ctx") if "ctx" in request.fixturenames else None
    if context is not None:
        assert context.error == "GL_NO_ERROR", "GL error left by an earlier test"
    yield
    if context is not None:
        assert context.error == "GL_NO_ERROR", "GL error raised by this test"
    errors = [entry[1] if entry[1] is not None else entry[0].error for entry in made]
    assert all(e == "GL_NO_ERROR" for e in errors), f"GL error on a context this test made: {errors}"


@pytest.fixture(scope="session")
def small_display():
    from hrtgl.display import load_display
    return load_display("test-small")


@pytest.fixture(scope="session")
def knot():
    from hrtgl.scene import load_scene
    return load_scene(SCENES / "knot.toml")


