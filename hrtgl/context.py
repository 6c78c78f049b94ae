"""The one place where OpenGL contexts are created.

Headless: an EGL standalone context. Window: whatever GLFW window is current
(the player creates the window, then calls :func:`create_context` with
``window=True``). Either way the renderer sees the same kind of object and
the same global state (reversed-Z clip control).
"""
from __future__ import annotations

import moderngl

from . import gl
from .errors import HrtglError

REQUIRED_GL = 430


def create_context(window: bool = False) -> moderngl.Context:
    """Return a moderngl context with GL >= 4.3, reversed-Z depth set up.

    ``window=False``: a new headless EGL context (llvmpipe on a CPU-only
    machine, the GPU's driver elsewhere). ``window=True``: wrap the context
    current on this thread (a GLFW window's).
    """
    try:
        if window:
            ctx = moderngl.create_context(require=REQUIRED_GL)
        else:
            ctx = moderngl.create_standalone_context(require=REQUIRED_GL, backend="egl")
    except Exception as exc:  # moderngl/glcontext raise plain Exceptions
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        if "require" in text.lower() or "version" in text.lower():
            raise HrtglError(
                f"OpenGL {REQUIRED_GL // 100}.{REQUIRED_GL % 100 // 10} or newer is required: {text}") from None
        how = "the current window" if window else "EGL (install libegl1 libegl-mesa0 libgl1-mesa-dri)"
        raise HrtglError(f"cannot create an OpenGL context through {how}: {text}") from None
    if ctx.version_code < REQUIRED_GL:
        found = ctx.info.get("GL_VERSION", str(ctx.version_code))
        ctx.release()
        raise HrtglError(f"OpenGL 4.3 or newer is required, found {found}")
    gl.set_reversed_z(True)
    ctx.gc_mode = "context_gc" if window else None
    return ctx


def renderer_string(ctx: moderngl.Context) -> str:
    """'GL_RENDERER (GL_VERSION)', e.g. 'llvmpipe (LLVM 15.0.6, 256 bits) (4.5 (Core Profile) Mesa 22.3.6)'."""
    info = ctx.info
    return f"{info.get('GL_RENDERER', '?')} ({info.get('GL_VERSION', '?')})"


def check_gl(ctx: moderngl.Context, stage: str) -> None:
    """Raise GLStageError naming ``stage`` if the context has a pending GL error."""
    err = ctx.error
    if err != "GL_NO_ERROR":
        from .errors import GLStageError
        raise GLStageError(stage, err)
