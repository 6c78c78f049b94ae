"""The few raw OpenGL calls moderngl does not offer, through ctypes.

moderngl refuses texture arrays as depth attachments, so a layered render
target (a DEPTH_COMPONENT32F array plus moderngl colour arrays) is built
here with raw calls and wrapped with ``ctx.detect_framebuffer``. Also here:
reversed-Z clip control, clearing integer texture arrays, copying array regions, and counting live
GL objects (for leak tests). All calls go through glvnd's libOpenGL, which
dispatches to whichever context (EGL or GLX) is current.
"""
from __future__ import annotations

import ctypes
import ctypes.util

from .errors import HrtglError

GL_TEXTURE_2D_ARRAY = 0x8C1A
GL_DEPTH_COMPONENT32F = 0x8CAC
GL_DEPTH_COMPONENT = 0x1902
GL_FLOAT = 0x1406
GL_FRAMEBUFFER = 0x8D40
GL_COLOR_ATTACHMENT0 = 0x8CE0
GL_DEPTH_ATTACHMENT = 0x8D00
GL_FRAMEBUFFER_COMPLETE = 0x8CD5
GL_TEXTURE_MIN_FILTER = 0x2801
GL_TEXTURE_MAG_FILTER = 0x2800
GL_NEAREST = 0x2600
GL_LOWER_LEFT = 0x8CA1
GL_ZERO_TO_ONE = 0x935F
GL_NEGATIVE_ONE_TO_ONE = 0x935E
GL_RED_INTEGER = 0x8D94
GL_RGBA_INTEGER = 0x8D99
GL_UNSIGNED_INT = 0x1405
GL_RGBA = 0x1908

_lib = None


def _gl():
    global _lib
    if _lib is None:
        for name in ("libOpenGL.so.0", "libOpenGL.so", "libGL.so.1", ctypes.util.find_library("OpenGL")):
            if not name:
                continue
            try:
                _lib = ctypes.CDLL(name)
                break
            except OSError:
                continue
        if _lib is None:
            raise HrtglError("cannot load libOpenGL.so.0 (install the Debian package libopengl0)")
        u, i, p, f = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p, ctypes.c_float
        sig = {
            "glClipControl": (None, [u, u]),
            "glClearBufferfv": (None, [u, i, ctypes.POINTER(f)]),
            "glGenTextures": (None, [i, ctypes.POINTER(u)]),
            "glDeleteTextures": (None, [i, ctypes.POINTER(u)]),
            "glBindTexture": (None, [u, u]),
            "glTexStorage3D": (None, [u, i, u, i, i, i]),
            "glTexParameteri": (None, [u, u, i]),
            "glGenFramebuffers": (None, [i, ctypes.POINTER(u)]),
            "glDeleteFramebuffers": (None, [i, ctypes.POINTER(u)]),
            "glBindFramebuffer": (None, [u, u]),
            "glFramebufferTexture": (None, [u, u, u, i]),
            "glFramebufferTextureLayer": (None, [u, u, u, i, i]),
            "glDrawBuffers": (None, [i, ctypes.POINTER(u)]),
            "glCheckFramebufferStatus": (u, [u]),
            "glClearTexImage": (None, [u, i, u, u, p]),
            "glIsTexture": (ctypes.c_ubyte, [u]),
            "glIsBuffer": (ctypes.c_ubyte, [u]),
            "glIsFramebuffer": (ctypes.c_ubyte, [u]),
            "glIsProgram": (ctypes.c_ubyte, [u]),
            "glIsVertexArray": (ctypes.c_ubyte, [u]),
            "glIsRenderbuffer": (ctypes.c_ubyte, [u]),
            "glIsQuery": (ctypes.c_ubyte, [u]),
            "glGetIntegerv": (None, [u, ctypes.POINTER(i)]),
            "glActiveTexture": (None, [u]),
            "glBindImageTexture": (None, [u, u, i, ctypes.c_ubyte, i, u, u]),
            "glUseProgram": (None, [u]),
            "glGenQueries": (None, [i, ctypes.POINTER(u)]),
            "glDeleteQueries": (None, [i, ctypes.POINTER(u)]),
            "glBeginQuery": (None, [u, u]),
            "glEndQuery": (None, [u]),
            "glGetQueryObjectui64v": (None, [u, u, ctypes.POINTER(ctypes.c_uint64)]),
            "glPixelStorei": (None, [u, i]),
            "glGetTexImage": (None, [u, i, u, u, p]),
            "glTexSubImage3D": (None, [u, i, i, i, i, i, i, i, u, u, p]),
            "glReadBuffer": (None, [u]),
            "glReadPixels": (None, [i, i, i, i, u, u, p]),
            "glCopyImageSubData": (None, [u, u, i, i, i, i, u, u, i, i, i, i, i, i, i]),
            "glTexBuffer": (None, [u, u, u]),
        }
        for fname, (res, args) in sig.items():
            fn = getattr(_lib, fname)
            fn.restype = res
            fn.argtypes = args
        del f
    return _lib


def set_reversed_z(enabled: bool = True) -> None:
    """Depth in [0, 1] with near -> 1, far -> 0 (float depth keeps relative precision)."""
    _gl().glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE if enabled else GL_NEGATIVE_ONE_TO_ONE)


def clear_texture_u32(glo: int, value: int, components: int = 1) -> None:
    """Fill every layer of an unsigned-integer texture (array) with ``value``."""
    data = (ctypes.c_uint * 4)(value, value, value, value)
    fmt = GL_RED_INTEGER if components == 1 else GL_RGBA_INTEGER
    _gl().glClearTexImage(glo, 0, fmt, GL_UNSIGNED_INT, ctypes.cast(data, ctypes.c_void_p))


def clear_texture_rgba(glo: int, rgba) -> None:
    """Fill every layer of a colour texture (array) with the float colour ``rgba``
    (converted to the texture's format as an image store of it would be)."""
    data = (ctypes.c_float * 4)(*rgba)
    _gl().glClearTexImage(glo, 0, GL_RGBA, GL_FLOAT, ctypes.cast(data, ctypes.c_void_p))


GL_DEPTH = 0x1801
GL_TEXTURE0 = 0x84C0
GL_TIME_ELAPSED = 0x88BF
GL_QUERY_RESULT = 0x8866


class TimeQuery:
    """A GL_TIME_ELAPSED query whose result is read as 64 bits (nanoseconds)."""

    def __init__(self):
        q = ctypes.c_uint(0)
        _gl().glGenQueries(1, ctypes.byref(q))
        self.name = q.value

    def begin(self):
        _gl().glBeginQuery(GL_TIME_ELAPSED, self.name)

    def end(self):
        _gl().glEndQuery(GL_TIME_ELAPSED)

    def result_ns(self) -> int:
        out = ctypes.c_uint64(0)
        _gl().glGetQueryObjectui64v(self.name, GL_QUERY_RESULT, ctypes.byref(out))
        return int(out.value)

    def release(self):
        if self.name:
            _gl().glDeleteQueries(1, ctypes.byref(ctypes.c_uint(self.name)))
            self.name = 0


def bind_texture_array(unit: int, glo: int) -> None:
    """Bind a raw 2D-array texture (e.g. a LayeredTarget's depth) to a texture unit."""
    g = _gl()
    g.glActiveTexture(GL_TEXTURE0 + unit)
    g.glBindTexture(GL_TEXTURE_2D_ARRAY, glo)


GL_TEXTURE_BUFFER = 0x8C2A
GL_R32F = 0x822E
GL_RGBA32UI = 0x8D70
GL_R32UI = 0x8236
GL_RGBA32F = 0x8814


class BufferTexture:
    """A buffer texture (``samplerBuffer``; ``usamplerBuffer`` with an integer format) over
    a moderngl buffer: a shader that reads the buffer at indices that differ across lanes
    fetches texels (vector gathers on llvmpipe) instead of loading from a storage buffer
    (a loop over the lanes there)."""

    def __init__(self, buffer, internal_format: int = GL_R32F):
        g = _gl()
        name = ctypes.c_uint(0)
        g.glGenTextures(1, ctypes.byref(name))
        self.glo = name.value
        g.glBindTexture(GL_TEXTURE_BUFFER, self.glo)
        g.glTexBuffer(GL_TEXTURE_BUFFER, internal_format, buffer.glo)
        g.glBindTexture(GL_TEXTURE_BUFFER, 0)

    def use(self, unit: int) -> None:
        g = _gl()
        g.glActiveTexture(GL_TEXTURE0 + unit)
        g.glBindTexture(GL_TEXTURE_BUFFER, self.glo)

    def release(self) -> None:
        if self.glo:
            _gl().glDeleteTextures(1, ctypes.byref(ctypes.c_uint(self.glo)))
            self.glo = 0


GL_READ_ONLY = 0x88B8
GL_R8UI = 0x8232


def unbind_image(unit: int) -> None:
    """Leave image unit ``unit`` empty (a texture left bound to one outlives its release)."""
    _gl().glBindImageTexture(unit, 0, 0, 0, 0, GL_READ_ONLY, GL_R8UI)


def unbind_program() -> None:
    """No current program (a released program that is still current lives on until then)."""
    _gl().glUseProgram(0)


def copy_array_region(src: int, dst: int, dst_x: int, size: tuple[int, int], layers: int) -> None:
    """Copy the first ``layers`` layers of 2D-array texture ``src`` (``size`` wide and high,
    same format) into ``dst`` at column ``dst_x`` of each layer (glCopyImageSubData)."""
    w, h = size
    _gl().glCopyImageSubData(src, GL_TEXTURE_2D_ARRAY, 0, 0, 0, 0, dst, GL_TEXTURE_2D_ARRAY, 0, dst_x, 0, 0,
                             w, h, layers)


def read_depth_array(glo: int, size: tuple[int, int], layers: int):
    """All layers of a DEPTH_COMPONENT32F array as (layers, H, W) float32, rows bottom-up."""
    import numpy as np
    g = _gl()
    w, h = size
    out = np.empty((layers, h, w), dtype=np.float32)
    g.glBindTexture(GL_TEXTURE_2D_ARRAY, glo)
    g.glPixelStorei(0x0D05, 4)  # GL_PACK_ALIGNMENT
    g.glGetTexImage(GL_TEXTURE_2D_ARRAY, 0, GL_DEPTH_COMPONENT, GL_FLOAT, out.ctypes.data_as(ctypes.c_void_p))
    g.glBindTexture(GL_TEXTURE_2D_ARRAY, 0)
    return out


def unbind_framebuffer(ctx) -> None:
    """Bind the default framebuffer (name 0), so the one bound so far can be released.

    moderngl rebinds 'the current framebuffer' after creating a new one; if that
    one was released meanwhile, the rebind raises GL_INVALID_OPERATION."""
    home = ctx.screen
    if home is None:
        extra = ctx.extra if isinstance(ctx.extra, dict) else {}
        home = extra.get("hrtgl_home")
        if home is None:
            home = ctx.detect_framebuffer(0)
            extra["hrtgl_home"] = home
            ctx.extra = extra
    home.use()


def release_framebuffer(ctx, framebuffer, *attachments) -> None:
    """Release a framebuffer (and given attachments), unbinding it first if bound."""
    if getattr(ctx, "fbo", None) is framebuffer:
        unbind_framebuffer(ctx)
    framebuffer.release()
    for a in attachments:
        a.release()


GL_READ_FRAMEBUFFER = 0x8CA8
GL_READ_FRAMEBUFFER_BINDING = 0x8CAA
GL_BACK = 0x0405
GL_RGB = 0x1907
GL_UNSIGNED_BYTE = 0x1401


def read_window(size: tuple[int, int]):
    """The window's back buffer (default framebuffer 0) as (H, W, 3) uint8, rows bottom-up.

    moderngl's ``ctx.screen.read`` selects GL_COLOR_ATTACHMENT0 as the read buffer, which is
    GL_INVALID_OPERATION on the default framebuffer (Mesa 22, moderngl 5.13); this reads GL_BACK."""
    import numpy as np
    g = _gl()
    w, h = size
    out = np.empty((h, w, 3), dtype=np.uint8)
    bound = ctypes.c_int(0)
    g.glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, ctypes.byref(bound))
    g.glBindFramebuffer(GL_READ_FRAMEBUFFER, 0)
    g.glReadBuffer(GL_BACK)
    g.glPixelStorei(0x0D05, 1)  # GL_PACK_ALIGNMENT
    g.glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, out.ctypes.data_as(ctypes.c_void_p))
    g.glBindFramebuffer(GL_READ_FRAMEBUFFER, bound.value)
    return out


def write_depth_array(glo: int, data) -> None:
    """Upload (layers, H, W) float32 window depths (rows bottom-up) into a depth array."""
    import numpy as np
    data = np.ascontiguousarray(data, dtype=np.float32)
    layers, h, w = data.shape
    g = _gl()
    g.glBindTexture(GL_TEXTURE_2D_ARRAY, glo)
    g.glPixelStorei(0x0CF5, 4)  # GL_UNPACK_ALIGNMENT
    g.glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, 0, w, h, layers, GL_DEPTH_COMPONENT, GL_FLOAT,
                      data.ctypes.data_as(ctypes.c_void_p))
    g.glBindTexture(GL_TEXTURE_2D_ARRAY, 0)


class LayeredTarget:
    """A framebuffer with every layer of its attachments bound (layered rendering).

    ``colors``: moderngl texture arrays (they stay owned by the caller).
    The DEPTH_COMPONENT32F array is created and owned here; ``depth=False`` leaves
    it out (fullscreen passes that write every pixel once need no depth test).
    """

    def __init__(self, ctx, size: tuple[int, int], layers: int, colors: list, depth: bool = True):
        gl = _gl()
        self.ctx = ctx
        self.size = size
        self.layers = layers
        self.has_depth = bool(depth)
        w, h = size
        self.depth_glo = 0
        if depth:
            tex = ctypes.c_uint(0)
            gl.glGenTextures(1, ctypes.byref(tex))
            gl.glBindTexture(GL_TEXTURE_2D_ARRAY, tex.value)
            gl.glTexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_DEPTH_COMPONENT32F, w, h, layers)
            gl.glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST)
            gl.glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST)
            gl.glBindTexture(GL_TEXTURE_2D_ARRAY, 0)
            self.depth_glo = tex.value
        fbo = ctypes.c_uint(0)
        gl.glGenFramebuffers(1, ctypes.byref(fbo))
        gl.glBindFramebuffer(GL_FRAMEBUFFER, fbo.value)
        for i, color in enumerate(colors):
            gl.glFramebufferTexture(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, color.glo, 0)
        if depth:
            gl.glFramebufferTexture(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, self.depth_glo, 0)
        bufs = (ctypes.c_uint * max(1, len(colors)))(*[GL_COLOR_ATTACHMENT0 + i for i in range(len(colors))])
        gl.glDrawBuffers(len(colors), bufs)
        status = gl.glCheckFramebufferStatus(GL_FRAMEBUFFER)
        gl.glBindFramebuffer(GL_FRAMEBUFFER, 0)
        self.fbo_glo = fbo.value
        if status != GL_FRAMEBUFFER_COMPLETE:
            self.release()
            raise HrtglError(f"layered framebuffer incomplete (status 0x{status:04x})")
        before = ctx.error
        self.framebuffer = ctx.detect_framebuffer(self.fbo_glo)
        # detect_framebuffer queries the attachments' sizes as if they were 2D textures,
        # which raises GL_INVALID_OPERATION for texture arrays; the framebuffer itself is
        # complete (checked above). Consume that one known error, keep any earlier one.
        after = ctx.error
        if before != "GL_NO_ERROR":
            raise HrtglError(f"OpenGL error {before} before creating a layered framebuffer")
        if after not in ("GL_NO_ERROR", "GL_INVALID_OPERATION"):
            raise HrtglError(f"OpenGL error {after} while wrapping a layered framebuffer")
        self._released = False

    def use(self, color=(0.0, 0.0, 0.0, 0.0), depth: float = 0.0, clear: bool = True, depth_only: bool = False):
        """Bind, set the viewport by hand (detect_framebuffer does not know it), clear
        (unless ``clear=False``: a pass that writes every pixel; ``depth_only``: the depth
        alone, for integer colour attachments, which glClear leaves undefined and which
        their owner clears with clear_texture_u32).

        depth 0.0 is the far plane under reversed-Z."""
        self.framebuffer.use()
        self.ctx.viewport = (0, 0, self.size[0], self.size[1])
        if depth_only:
            _gl().glClearBufferfv(GL_DEPTH, 0, (ctypes.c_float * 1)(depth))
        elif clear:
            self.ctx.clear(*color, depth=depth)

    def release(self):
        if getattr(self, "_released", False):
            return
        gl = _gl()
        if getattr(self, "framebuffer", None) is not None and getattr(self.ctx, "fbo", None) is self.framebuffer:
            unbind_framebuffer(self.ctx)
        if getattr(self, "fbo_glo", 0):
            gl.glDeleteFramebuffers(1, ctypes.byref(ctypes.c_uint(self.fbo_glo)))
            self.fbo_glo = 0
        if self.depth_glo:
            gl.glDeleteTextures(1, ctypes.byref(ctypes.c_uint(self.depth_glo)))
            self.depth_glo = 0
        self._released = True


def live_object_count(max_id: int = 4096) -> int:
    """Number of live textures, buffers, framebuffers, programs, VAOs, renderbuffers, queries.

    GL names are small integers handed out lowest-free-first, so probing the
    first ``max_id`` names of each kind finds every live object in practice.
    """
    gl = _gl()
    probes = (gl.glIsTexture, gl.glIsBuffer, gl.glIsFramebuffer, gl.glIsProgram,
              gl.glIsVertexArray, gl.glIsRenderbuffer, gl.glIsQuery)
    return sum(1 for probe in probes for name in range(1, max_id + 1) if probe(name))
