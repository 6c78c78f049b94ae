"""Which dense samples the panel shows (glsl/shown.comp): stage 4's subpixel -> view map
read backwards, once per rig, into an r8ui array of the dense views' size (1 = shown), and
a list of those pixels.

A panel frame traces only the shown pixels (glsl/common_trace_list.glsl) and, on the
two-pass path, shades only the listed ones (glsl/shade_list.comp): the other pixels are
never read by the panel passes, so the panel is the same, bit for bit
(tests/test_resolve.py). With --resolve trace it shades fewer still: edges.comp, which
runs over the list, also flags the blocks of SURFACE_BLOCK entries that will show a
surface, and only those are shaded (the colour array is cleared to the background).
The evaluation path (Renderer.views) traces and shades every pixel. On the seed's rig (100 views of 1024x768 on the 8K panel) the panel shows 56 % of
the dense samples, at 200 views 28 %; where each view pixel covers several subpixels of its
view (100 views of 512x384 there) it shows all of them, and nothing is saved.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from .. import gl
from ..errors import HrtglError
from .common import (SHOWN_IMAGE, SHOWN_LIST_BUFFER, SHOWN_PASSES, SURFACE_BLOCK, SURFACE_BLOCKS_BUFFER, SURFACE_FLAGS_BUFFER, UNIT_SHOWN_LIST, barrier,
                     buffer_texture_texels, defines, run_over_list, set_uniform)

SHOWN_WG = 64
LIST_HEADER = 4   # uint: pixels listed
BLOCKS_HEADER = 16   # uvec4: shade_list.comp's workgroups x, y, z over the surface blocks, blocks listed
SHARE_ROWS = 32          # view rows the estimate samples ...
SHARE_COLUMNS = 256      # ... and at most this many view columns of each, from the left ...
SHARE_ELEMENTS = 1 << 18  # ... fewer where their subpixels would pass this many (small views)


@functools.lru_cache(maxsize=64)
def shown_share(display, views: int, view_size) -> float:
    """The share of the N x W x H dense samples the panel shows, estimated on the CPU
    before any frame (the panel-pass cost model, stages/shade.py choose_panel_pass): the
    numpy twin of shown.comp's marks (viewmap.Display's view map, and
    common_interleave.glsl's subpixel_source), counted exactly over SHARE_ROWS view rows
    spread over the view and the first columns of each (the lens pattern repeats along
    the row), at most about SHARE_ELEMENTS subpixels a row (under 0.3 s, a few MB).
    Within 1 % of the count shown.comp makes at the rigs measured."""
    w, h = int(view_size[0]), int(view_size[1])
    pw, ph = display.size
    k = np.arange(3 * pw)
    sx = np.clip(np.floor((k // 3 + (k % 3 + 0.5) / 3.0) * w / pw).astype(np.int64), 0, w - 1)
    window_rows = np.arange(ph)
    sy = np.clip(np.floor((window_rows + 0.5) * h / ph).astype(np.int64), 0, h - 1)
    shown = total = 0
    for y in np.unique(np.linspace(0, h - 1, min(h, SHARE_ROWS)).round().astype(np.int64)):
        rows = window_rows[sy == y]
        if rows.size == 0:
            continue
        per_column = 3 * pw / w   # subpixels a view column takes in one panel row
        columns = int(np.clip(SHARE_ELEMENTS / (rows.size * per_column), 1, min(w, SHARE_COLUMNS)))
        # a view row over more panel rows than that allows: an even subset of them (a lower
        # bound then, where each view pixel covers a great many subpixels)
        keep = max(1, int(SHARE_ELEMENTS // (per_column * columns)))
        if rows.size > keep:
            rows = rows[np.linspace(0, rows.size - 1, keep).round().astype(np.int64)]
        inside = sx < columns
        vm = display.view_map(views, rows=ph - 1 - rows, columns=inside)   # its rows count from the top
        marked = np.zeros(views * columns, bool)
        marked[vm * columns + sx[inside][None, :]] = True
        shown += int(marked.sum())
        total += marked.size
    return shown / total


class ShownSamples:
    """The shown-sample mask and list of one rig's views on one panel."""

    def __init__(self, ctx, programs, panel_map, views: int, view_size):
        self.ctx = ctx
        self.programs = programs
        self.views = int(views)
        self.view_size = (int(view_size[0]), int(view_size[1]))
        w, h = self.view_size
        self.texture = ctx.texture_array((w, h, self.views), 1, dtype="u1")
        self.texture.filter = (ctx.NEAREST, ctx.NEAREST)   # an integer texture: texelFetch only
        gl.clear_texture_u32(self.texture.glo, 0)
        mark = programs.compute("shown.comp", defines(WG_X=SHOWN_WG, SHOWN_PASS=SHOWN_PASSES["mark"]))
        listing = programs.compute("shown.comp", defines(WG_X=SHOWN_WG, SHOWN_PASS=SHOWN_PASSES["list"]))
        try:
            panel_map.bind(mark, self.views)
            pw, ph = panel_map.display.size
            entries = min(w * h * self.views, 3 * pw * ph)
            texels = buffer_texture_texels(ctx)
            if LIST_HEADER // 4 + entries > texels:
                raise HrtglError(f"{self.views} views of {w}x{h} on a {pw}x{ph} panel may show {entries} samples, "
                                 f"over this GL's buffer-texture limit of {texels}: use fewer or smaller views")
            self.list = ctx.buffer(reserve=LIST_HEADER + 4 * entries)
            # the passes that run over the list read it as texels (glsl/common_shown_list.glsl)
            self.list_texture = gl.BufferTexture(self.list, gl.GL_R32UI)
            self.list.write(np.zeros(1, np.uint32).tobytes())
            for prog in (mark, listing):
                set_uniform(prog, "view_size", self.view_size)
            self.texture.bind_to_image(SHOWN_IMAGE, read=False, write=True)
            mark.run(math.ceil(pw / SHOWN_WG), ph, 1)
            barrier(ctx, "image")
            self.texture.bind_to_image(SHOWN_IMAGE, read=True, write=False)
            self.list.bind_to_storage_buffer(SHOWN_LIST_BUFFER)
            run_over_list(listing, h * self.views, SHOWN_WG)   # one invocation per view row
            barrier(ctx, "storage", "texture", "buffer")
            gl.unbind_image(SHOWN_IMAGE)
            self.count = int(np.frombuffer(self.list.read(size=LIST_HEADER), np.uint32)[0])
            # per frame, the blocks of SURFACE_BLOCK entries that show a surface (edges.comp
            # flags them, shade_list.comp lists the flagged ones)
            self.block_count = math.ceil(self.count / SURFACE_BLOCK)
            self.blocks = ctx.buffer(reserve=BLOCKS_HEADER + 4 * max(1, self.block_count))
            self.flags = ctx.buffer(reserve=4 * max(1, self.block_count))
            self.reset_blocks()
        finally:
            programs.put(mark)
            programs.put(listing)

    def use(self, unit: int) -> None:
        self.texture.use(unit)

    def bind_list(self) -> None:
        self.list.bind_to_storage_buffer(SHOWN_LIST_BUFFER)
        self.blocks.bind_to_storage_buffer(SURFACE_BLOCKS_BUFFER)
        self.flags.bind_to_storage_buffer(SURFACE_FLAGS_BUFFER)
        self.list_texture.use(UNIT_SHOWN_LIST)

    def reset_blocks(self) -> None:
        """No surface block flagged or listed (before edges.comp flags a frame's)."""
        self.flags.clear()
        self.blocks.write(np.array([0, 1, 1, 0], np.uint32).tobytes(), offset=0)

    def surface_blocks(self) -> np.ndarray:
        """The surface blocks listed this frame (tests), sorted."""
        n = int(np.frombuffer(self.blocks.read(size=BLOCKS_HEADER), np.uint32)[3])
        if n == 0:
            return np.zeros(0, np.uint32)
        return np.sort(np.frombuffer(self.blocks.read(size=4 * n, offset=BLOCKS_HEADER), np.uint32))

    def read(self) -> np.ndarray:
        """(N, H, W) bool, rows bottom-up (tests)."""
        w, h = self.view_size
        return np.frombuffer(self.texture.read(), np.uint8).reshape(self.views, h, w) != 0

    def release(self) -> None:
        if self.texture is not None:
            self.texture.release()
            self.list_texture.release()
            self.list.release()
            self.blocks.release()
            self.flags.release()
            self.texture = self.list = self.list_texture = self.blocks = self.flags = None
