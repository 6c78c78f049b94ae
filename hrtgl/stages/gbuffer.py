"""Stage 1: the M reference views' G-buffers in one layered geometry pass.

Per reference pixel, 16 bytes: DEPTH_COMPONENT32F reversed-Z depth (4 B),
RG16F octahedral normal (4 B), RG32UI material (8 B: diffuse and specular
as unorm8, shininess as float16). See glsl/common_gbuffer.glsl.
"""
from __future__ import annotations

import numpy as np

from .. import gl
from .common import (UNIT_REF_DEPTH, UNIT_REF_MATERIAL, UNIT_REF_NORMAL, VIEW_BUFFER, defines,
                     read_layers)

BYTES_PER_PIXEL = 4 + 4 + 8


class GBuffers:
    def __init__(self, ctx, programs, size: tuple[int, int], refs: int):
        self.ctx = ctx
        self.programs = programs
        self.size = size
        self.refs = refs
        self.prog = programs.get(defines(), vertex_shader="geometry.vert", fragment_shader="gbuffer.frag")
        self.prog_textured = None   # HAS_DIFFUSE_TEXTURE variant, made for scenes with textured parts
        w, h = size
        self.normal = ctx.texture_array((w, h, refs), 2, dtype="f2")
        self.material = ctx.texture_array((w, h, refs), 2, dtype="u4")
        for tex in (self.normal, self.material):
            tex.filter = (0x2600, 0x2600)
        self.target = gl.LayeredTarget(ctx, size, refs, [self.normal, self.material])

    def render(self, geometry, ref_view_buffer, frame: int) -> None:
        self.target.use(depth=0.0)
        self.ctx.enable(self.ctx.DEPTH_TEST)
        self.ctx.depth_func = ">"
        ref_view_buffer.bind_to_storage_buffer(VIEW_BUFFER)
        if geometry.textured and self.prog_textured is None:
            self.prog_textured = self.programs.get(defines(HAS_DIFFUSE_TEXTURE=1), vertex_shader="geometry.vert",
                                                   fragment_shader="gbuffer.frag")
        geometry.draw(self.prog, frame, layer_base=0, instances=self.refs, textured_prog=self.prog_textured)
        self.ctx.disable(self.ctx.DEPTH_TEST)

    def bind(self) -> None:
        """Bind depth, normal and material arrays to their texture units for reading."""
        gl.bind_texture_array(UNIT_REF_DEPTH, self.target.depth_glo)
        self.normal.use(UNIT_REF_NORMAL)
        self.material.use(UNIT_REF_MATERIAL)

    def read(self, near: float, far: float) -> dict[str, np.ndarray]:
        """Decoded G-buffers, rows top-down: depth_raw (M,H,W) reversed-Z window depth,
        z (M,H,W) view depth (inf where nothing was drawn), normal (M,H,W,3),
        diffuse/specular (M,H,W,3) float, shininess (M,H,W)."""
        raw = gl.read_depth_array(self.target.depth_glo, self.size, self.refs)[:, ::-1]
        with np.errstate(divide="ignore"):
            z = np.where(raw > 0, near * far / (raw.astype(np.float64) * (far - near) + near), np.inf)
        enc = read_layers(self.normal, np.float16, 2).astype(np.float64)
        mat = read_layers(self.material, np.uint32, 2)
        return {"depth_raw": raw, "z": z, "normal": decode_octahedral(enc), **decode_material(mat)}

    def release(self):
        if self.target is not None:
            self.target.release()
            self.normal.release()
            self.material.release()
            self.programs.put(self.prog)
            if self.prog_textured is not None:
                self.programs.put(self.prog_textured)
            self.target = None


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


def decode_material(m: np.ndarray) -> dict[str, np.ndarray]:
    """numpy twin of common_gbuffer.glsl decode_material."""
    x, y = m[..., 0], m[..., 1]
    b = lambda v, i: ((v >> (8 * i)) & 0xFF).astype(np.float64) / 255.0
    diffuse = np.stack([b(x, 0), b(x, 1), b(x, 2)], -1)
    specular = np.stack([b(x, 3), b(y, 0), b(y, 1)], -1)
    shininess = (y >> 16).astype(np.uint16).view(np.float16).astype(np.float64)
    return {"diffuse": diffuse, "specular": specular, "shininess": shininess}
