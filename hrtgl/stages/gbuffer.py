"""Stage 1: the M reference views' G-buffers in one layered geometry pass.

Per reference pixel, 20 bytes: DEPTH_COMPONENT32F reversed-Z depth (4 B; the
depth test and the warp) and one RGBA32UI attribute texel (16 B: snorm16
octahedral normal, unorm 11:11:10 diffuse texture colour, material index,
float32 view depth), so the deferred pass reads a sample in one texel fetch.
Diffuse, specular and shininess come exactly from the scene's material table
(SceneGeometry.material_records). See glsl/common_gbuffer.glsl. With
``--resolve trace`` the attribute array has layers past the references for the
samples it traces (stages/resolve.py).
"""
from __future__ import annotations

import numpy as np

from .. import gl
from ..cameras import view_depth
from ..rig import MAX_TEXTURE_BYTES
from ..errors import HrtglError
from .common import MATERIAL_MASK, UNIT_REF_ATTRIBUTES, UNIT_REF_DEPTH, VIEW_BUFFER, defines, read_layers, set_uniform

BYTES_PER_TEXEL = 16   # the RGBA32UI attribute texel
BYTES_PER_PIXEL = 4 + BYTES_PER_TEXEL


class GBuffers:
    def __init__(self, ctx, programs, size: tuple[int, int], refs: int, extra_layers: int = 0):
        """``extra_layers``: attribute layers past the references, for traced samples."""
        self.ctx = ctx
        self.programs = programs
        self.size = size
        self.refs = refs
        self.prog = programs.get(defines(), vertex_shader="geometry.vert", fragment_shader="gbuffer.frag")
        self.prog_textured = None   # HAS_DIFFUSE_TEXTURE variant, made for scenes with textured parts
        w, h = size
        layers = refs + extra_layers   # past the references: --resolve trace's samples (stages/resolve.py)
        self.check_size(size, refs, extra_layers)
        self.attributes = ctx.texture_array((w, h, layers), 4, dtype="u4")
        self.attributes.filter = (0x2600, 0x2600)
        self.target = gl.LayeredTarget(ctx, size, refs, [self.attributes])

    @staticmethod
    def check_size(size: tuple[int, int], refs: int, extra_layers: int = 0) -> None:
        """Raise HrtglError if the attribute array would pass the texture size limit."""
        w, h = size
        layers = refs + extra_layers
        if w * h * layers * BYTES_PER_TEXEL > MAX_TEXTURE_BYTES:
            fix = ("--resolve fill, fewer or smaller views or fewer references"
                   if extra_layers and w * h * refs * BYTES_PER_TEXEL <= MAX_TEXTURE_BYTES
                   else "smaller views or fewer references")
            raise HrtglError(f"{refs} references of {w}x{h} (and {extra_layers} layers for traced samples) need "
                             f"{w * h * layers * BYTES_PER_TEXEL / 2**30:.1f} GiB of G-buffer attributes, over the "
                             f"2 GiB texture limit: use {fix}")

    def render(self, geometry, ref_view_buffer, frame: int) -> None:
        near, far = geometry.scene.camera.near, geometry.scene.camera.far   # fixed for a Renderer
        self.target.use(depth=0.0, depth_only=True)
        gl.clear_texture_u32(self.attributes.glo, 0, components=4)   # z = 0: nothing drawn
        for prog in (self.prog, self.prog_textured):
            if prog is not None:
                set_uniform(prog, "near_plane", float(near))
                set_uniform(prog, "far_plane", float(far))
        self.ctx.enable(self.ctx.DEPTH_TEST)
        self.ctx.depth_func = ">"
        ref_view_buffer.bind_to_storage_buffer(VIEW_BUFFER)
        if geometry.textured and self.prog_textured is None:
            self.prog_textured = self.programs.get(defines(HAS_DIFFUSE_TEXTURE=1), vertex_shader="geometry.vert",
                                                   fragment_shader="gbuffer.frag")
            set_uniform(self.prog_textured, "near_plane", float(near))
            set_uniform(self.prog_textured, "far_plane", float(far))
        geometry.draw(self.prog, frame, layer_base=0, instances=self.refs, textured_prog=self.prog_textured)
        self.ctx.disable(self.ctx.DEPTH_TEST)

    def bind(self) -> None:
        """Bind the depth and attribute arrays to their texture units for reading."""
        gl.bind_texture_array(UNIT_REF_DEPTH, self.target.depth_glo)
        self.attributes.use(UNIT_REF_ATTRIBUTES)

    def read(self, near: float, far: float, materials: np.ndarray) -> dict[str, np.ndarray]:
        """Decoded G-buffers, rows top-down: depth_raw (M,H,W) reversed-Z window depth,
        z (M,H,W) view depth (inf where nothing was drawn), view_z (M,H,W) the attribute
        texel's float32 view depth (0 where nothing was drawn), normal (M,H,W,3),
        diffuse/specular (M,H,W,3) float, shininess (M,H,W), material (M,H,W) index.
        ``materials``: the scene's (K, 8) float32 material records."""
        raw = gl.read_depth_array(self.target.depth_glo, self.size, self.refs)[:, ::-1]
        att = read_layers(self.attributes, np.uint32, 4)[:self.refs]
        return {"depth_raw": raw, "z": view_depth(raw, near, far), **decode_attributes(att, materials)}

    def release(self):
        if self.target is not None:
            self.target.release()
            self.attributes.release()
            self.programs.put(self.prog)
            if self.prog_textured is not None:
                self.programs.put(self.prog_textured)
            self.target = None


def decode_attributes(att: np.ndarray, materials: np.ndarray) -> dict[str, np.ndarray]:
    """numpy twin of common_gbuffer.glsl's attribute decoding, with the material table."""
    x, y, index, w = (att[..., i] for i in range(4))
    index = index & MATERIAL_MASK   # (refedges.comp's bits above it)
    snorm = lambda v: np.clip(v.astype(np.uint16).view(np.int16).astype(np.float64) / 32767.0, -1.0, 1.0)
    enc = np.stack([snorm(x & 0xFFFF), snorm(x >> 16)], -1)
    tex = np.stack([(y & 0x7FF) / 2047.0, ((y >> 11) & 0x7FF) / 2047.0, (y >> 22) / 1023.0], -1)
    rec = np.asarray(materials, np.float64)[np.minimum(index, len(materials) - 1)]
    return {"view_z": w.view(np.float32), "normal": decode_octahedral(enc), "diffuse": rec[..., 0:3] * tex,
            "specular": rec[..., 4:7], "shininess": rec[..., 7], "material": index}


def decode_octahedral(e: np.ndarray) -> np.ndarray:
    """numpy twin of common_gbuffer.glsl decode_normal."""
    x, y = e[..., 0], e[..., 1]
    zc = 1.0 - np.abs(x) - np.abs(y)
    t = np.maximum(-zc, 0.0)
    x = x + np.where(x >= 0, -t, t)
    y = y + np.where(y >= 0, -t, t)
    n = np.stack([x, y, zc], -1)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.where(length > 1e-15, n / np.maximum(length, 1e-15), [0.0, 0.0, 1.0])
