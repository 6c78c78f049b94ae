"""Stage 2: the N dense target views, by forward warping and hole linking (GLSL compute).

Per dense pixel, 8 bytes: the packed depth key of the reference pixel it shows
(r32ui, resolved with imageAtomicMin; holes get a neighbour's key) and a link
(r32ui) to the partner pixel and weight where the hole fill interpolates.
Each view is warped from the two references that bracket it (cameras.bracketing_refs):
the nearer one into the keys, the other one into the links where the nearer left the
pixel empty or saw something farther; the farther references only serve the pixels the
pair leaves without a sample (emptyrows.comp finds those, farwarp.comp warps into them).
See glsl/common_keys.glsl, reproject.comp, emptyrows.comp, farwarp.comp and holefill.comp.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import gl
from ..cameras import warp_spans
from ..errors import HrtglError
from .common import (RESOLVE_MODES, BOUNDS_BLOCK, BOUNDS_SUPER, BOUNDS_BUFFER, COVER_BOXES, CRACK_SURFACE, EMPTYROWS_STEPS, FAR_DISPATCH_BUFFER, FILL_MODES, FREE_DISPATCH_BUFFER, FREE_ROWS_BUFFER, FREE_OCTETS_BUFFER, FREE_RECTS_BUFFER, FREE_COVER_BUFFER, FREE_SPACE_RANKS, FREE_SPACE_STEPS, HOLEFILL_PASSES, HOLEFILL_WG, SAME_SURFACE, KEY_IMAGE, LINK_IMAGE, REF_OF_RANK_BUFFER, REPROJECT_WG, SURFACE_WALK_SLOPE, UNIT_DEPTH_BOUNDS,
                     STATS_BUFFER, UNIT_DENSE_KEYS, UNIT_DENSE_LINKS, UNIT_REF_DEPTH, barrier, defines, run_groups,
                     buffer_texture_texels, set_camera, set_uniform, storage_block_entries, whole_cover)

EMPTY_KEY = 0xFFFFFFFF
BYTES_PER_PIXEL = 8
MIN_SEPARATION = 1e-3  # surfaces this fraction of the depth range apart must never swap
MAX_DEPTH_BITS = 20    # float32 log() resolves ~1e-7 of the log range: finer bins would be noise
FAR_ROWS_BUFFER = 7    # emptyrows.comp -> farwarp.comp: the target pixels the bracketing pair left empty
EMPTYROWS_WG = 32      # invocations of 32 pixels each: a 1024-pixel row per workgroup
FREE_OCTET = 8        # pixels of an octet (freespace.comp's list entry): one llvmpipe batch on 256-bit vectors
FREE_TEST_OCTETS = 4  # octets a workgroup of freespace.comp's test
FARWARP_WG = 16       # a workgroup per listed row: few invocations, each over several blocks
# With the free-space test and the trace: the other bracketing reference's surface samples
# that fill the nearer one's disocclusions are verified like background samples, over the
# stretch of the ray in front of them (freespace.comp fills_other); those the pair cannot
# prove are traced. The failure sweeps (16 views of 256x192): the knot at 170 degrees
# 32.04 -> 38.95 dB pooled, deep at 30 degrees 60.22 -> 66.92; no configuration worse.
VERIFY_FILLS = True
# ... and so are the nearer reference's own surface samples, in the views that lie more
# than SURFACE_WALK_SLOPE (of d_h) from it (freespace.comp surface_walk): there the target
# sees, in front of them, what neither reference of the pair saw (the knot at 170 degrees,
# the tube's near side). Measured in the sweeps (16 views of 256x192; how-it-works.md).
WALK_SURFACES = True


@dataclass(frozen=True)
class KeyLayout:
    """Bit widths of the packed 32-bit key (depth bin | reference index | source column)."""
    x_bits: int
    ref_bits: int
    depth_bits: int

    @property
    def depth_max(self) -> int:
        return (1 << self.depth_bits) - 1

    def defines(self) -> dict:
        return {"X_BITS": self.x_bits, "REF_BITS": self.ref_bits, "DEPTH_BITS": self.depth_bits}

    def pack(self, depth_bin, ref, x):
        return (np.asarray(depth_bin, np.uint64) << (self.ref_bits + self.x_bits)
                | np.asarray(ref, np.uint64) << self.x_bits | np.asarray(x, np.uint64)).astype(np.uint32)

    def unpack(self, key):
        key = np.asarray(key, dtype=np.uint64)
        return (key >> (self.ref_bits + self.x_bits),
                (key >> self.x_bits) & ((1 << self.ref_bits) - 1),
                key & ((1 << self.x_bits) - 1))

    def depth_bin(self, z, near: float, far: float):
        """numpy twin of common_keys.glsl depth_bin (float32 like the GPU)."""
        z = np.asarray(z, dtype=np.float32)
        q = np.log(z / np.float32(near)) / np.log(np.float32(far) / np.float32(near))
        return (np.clip(q, 0, 1) * np.float32(self.depth_max - 1)).astype(np.uint32)


def required_depth_bits(near: float, far: float) -> int:
    """Bits so that a log-spaced bin is narrower than MIN_SEPARATION of the depth range at z = far."""
    bins = math.log(far / near) * far / (MIN_SEPARATION * (far - near))
    return max(1, math.ceil(math.log2(bins)) + 1)


def key_layout(width: int, refs: int, near: float, far: float) -> KeyLayout:
    x_bits = width.bit_length()          # x <= width - 1 < 2**x_bits - 1: a key is never EMPTY_KEY
    ref_bits = (refs - 1).bit_length()
    depth_bits = min(32 - x_bits - ref_bits, MAX_DEPTH_BITS)
    need = required_depth_bits(near, far)
    if depth_bits < need:
        raise HrtglError(
            f"view width {width} and {refs} references leave {depth_bits} depth bits in the 32-bit key; "
            f"near {near:g} / far {far:g} need {need}: use fewer references, a narrower view or a "
            "smaller far/near ratio")
    return KeyLayout(x_bits, ref_bits, depth_bits)


def free_octet_capacity(ctx) -> int:
    """Octets freespace.comp's list holds at most: what the GL's storage-block size allows
    (llvmpipe: 128 MiB, 16.8 M octets; past it the test runs over every pixel instead)."""
    return storage_block_entries(ctx, 16, 8)   # (count and padding, then uvec2 entries: freespace.comp)


def holefill_groups(views: int, view_size) -> int:
    """Workgroups of holefill.comp's passes (rows and overflow): an invocation per dense
    view row, HOLEFILL_WG a workgroup (resolve.comp sizes the overflow pass with it)."""
    return math.ceil(views * view_size[1] / HOLEFILL_WG)


def same_surface_bins(layout: KeyLayout, near: float, far: float, rel: float) -> int:
    """Depth-bin difference equal to a relative depth difference ``rel`` (log-spaced bins)."""
    return int(math.log1p(rel) / math.log(far / near) * (layout.depth_max - 1))


class DenseViews:
    def __init__(self, ctx, programs, cams, layout: KeyLayout, fill: str, warp_refs: int | None = None,
                 free_space: bool = False, trace_list=None):
        """``warp_refs``: how many references, bracketing first (cameras.reference_ranks),
        may serve a dense view: 1 the nearer bracketing one only, 2 the bracketing pair, more
        also the farther ones, for the pixels the pair leaves without a sample; default all
        of them (with ``trace_list``, two at most: see self.far). ``free_space``: run the free-space test of background samples
        (depthbounds.comp, freespace.comp) before the hole fill, and with ``trace_list`` of the
        other reference's fills too (VERIFY_FILLS), and in the views far from their nearer
        reference of its own surface samples (WALK_SURFACES, walks_surfaces). ``trace_list``: a
        stages.resolve.TraceList, for --resolve trace: the hole fill leaves the holes
        empty for edges.comp to list there (past its capacity, fill_overflow fills them)."""
        self.ctx = ctx
        self.programs = programs
        rig = cams.rig
        self.size = rig.view_size
        self.views = rig.views
        self.refs = rig.refs
        self.layout = layout
        w, h = self.size
        cam = cams.camera
        self.warp_refs = min(self.refs, warp_refs or self.refs)
        self.mask_words = math.ceil(w / 32)   # 32-pixel words of a row (emptyrows.comp, freespace.comp)
        extra = dict(N_REFS=self.refs, WARP_REFS=self.warp_refs, N_VIEWS=self.views, VIEW_W=w, VIEW_H=h, FILL_MODE=FILL_MODES[fill],
                     SAME_SURFACE_BINS=same_surface_bins(layout, cam.near, cam.far, SAME_SURFACE),
                     CRACK_SURFACE_BINS=same_surface_bins(layout, cam.near, cam.far, CRACK_SURFACE),
                     MASK_WORDS=self.mask_words, FAR_ROWS_BUFFER=FAR_ROWS_BUFFER,
                     WG_X=REPROJECT_WG[0], WG_Y=REPROJECT_WG[1], **layout.defines())
        # references are at most twice the view width (cameras.guard_pixels caps the guard band)
        # row min, first drawn column, block mins, super-block mins; references are at most
        # 2 w + BOUNDS_BLOCK wide (_depth_bounds refuses wider), so one block more than 2 w holds
        blocks = math.ceil(2 * w / BOUNDS_BLOCK) + 1
        self.bounds_stride = 2 + blocks + math.ceil(blocks / BOUNDS_SUPER)
        extra.update(BOUNDS_BLOCK=BOUNDS_BLOCK, BOUNDS_STRIDE=self.bounds_stride, BOUNDS_SUPER_COLS=BOUNDS_SUPER * BOUNDS_BLOCK,
                     BOUNDS_SUPER_BASE=2 + blocks,
                     BOUNDS_MAX_BASE=self.refs * h * self.bounds_stride)   # then the block maxima
        # the farther references, for what the bracketing pair leaves empty; not with the
        # trace, where holefill.comp traces every pixel such a sample would fill (the target
        # may see in front of it what none of the references saw), so warping them only
        # cost time (knot at the seed rig: 0.45 s of reproject's 1.4 s, panel identical)
        self.far = self.warp_refs > 2 and trace_list is None
        self.reproject = programs.compute("reproject.comp", defines(**dict(extra, WARP_PASS=0)))
        # the other bracketing reference (none with one reference, or warp_refs = 1)
        self.reproject_other = (programs.compute("reproject.comp", defines(**dict(extra, WARP_PASS=1)))
                                if self.warp_refs >= 2 else None)
        self.emptyrows = self.farwarp = self.far_rows = self.farsize = self.far_dispatch = None
        if self.far:
            self.emptyrows = programs.compute("emptyrows.comp", defines(**dict(extra, WG_X=EMPTYROWS_WG)))
            self.farsize = programs.compute("emptyrows.comp", defines(**dict(extra, WG_X=1,
                                                                           EMPTYROWS_STEP=EMPTYROWS_STEPS["size"])))
            self.far_dispatch = ctx.buffer(np.array([0, 1, 1, 0], np.uint32).tobytes())
            self.farwarp = programs.compute("farwarp.comp", defines(**dict(extra, WG_X=FARWARP_WG, WG_Y=1)))
            self.far_rows = ctx.buffer(reserve=4 * (1 + (3 + self.mask_words) * self.views * h))
        self.trace_list = trace_list
        trace = (dict(RESOLVE_MODE=RESOLVE_MODES["trace"], **trace_list.defines()) if trace_list is not None
                 else dict(RESOLVE_MODE=RESOLVE_MODES["fill"]))
        self.holefill = programs.compute("holefill.comp", defines(**dict(extra, WG_X=HOLEFILL_WG, **trace)))
        # past the trace list's capacity: the holes the trace did not reach (fill_overflow)
        self.overflow = (programs.compute("holefill.comp", defines(**dict(extra, WG_X=HOLEFILL_WG, **trace,
                                                                          HOLEFILL_PASS=HOLEFILL_PASSES["overflow"])))
                         if trace_list is not None else None)
        self.free_space = free_space
        self.depthbounds = self.freespace = self.freerows = self.freemark = self.freesize = self.freeall = None
        self.bounds_buffer = self.bounds_texture = self.free_rows = self.free_octets = self.free_dispatch = None
        self.free_rects = self.free_cover = None
        if free_space or self.far:     # the free-space test and farwarp.comp read the depth bounds
            self.depthbounds = programs.compute("depthbounds.comp", defines(**dict(extra, WG_X=HOLEFILL_WG)))
            self.bounds_buffer = ctx.buffer(reserve=2 * 4 * self.refs * h * self.bounds_stride)
        if free_space:
            row_octets = self.mask_words * (32 // FREE_OCTET)
            # at most every octet is listed, but the buffer has a limit
            self.free_capacity = min(self.views * h * row_octets, free_octet_capacity(ctx))
            free = dict(extra, WG_X=HOLEFILL_WG, FREE_SPACE_RANKS=min(self.refs, FREE_SPACE_RANKS),
                        FREE_OCTET_CAPACITY=self.free_capacity, WG_ALL=HOLEFILL_WG, FREE_OCTET=FREE_OCTET,
                        ROW_OCTETS=row_octets, GROUP_OCTETS=FREE_TEST_OCTETS, COVER_BOXES=COVER_BOXES,
                        VERIFY_FILLS=int(VERIFY_FILLS and trace_list is not None),   # (the row fill keeps its fills)
                        WALK_SURFACES=int(self.walks_surfaces(cams)), SURFACE_WALK_SLOPE=float(SURFACE_WALK_SLOPE))
            self.freerows = programs.compute("freespace.comp", defines(**dict(free, FREE_SPACE_STEP=FREE_SPACE_STEPS["rows"])))
            self.freemark = programs.compute("freespace.comp", defines(**dict(free, WG_X=EMPTYROWS_WG, FREE_SPACE_STEP=FREE_SPACE_STEPS["mark"])))
            self.freesize = programs.compute("freespace.comp", defines(**dict(free, WG_X=1, FREE_SPACE_STEP=FREE_SPACE_STEPS["size"])))
            self.freespace = programs.compute("freespace.comp", defines(**dict(free, WG_X=FREE_OCTET * FREE_TEST_OCTETS, FREE_SPACE_STEP=FREE_SPACE_STEPS["pixels"])))
            self.freeall = programs.compute("freespace.comp", defines(**dict(free, FREE_SPACE_STEP=FREE_SPACE_STEPS["all"])))
            self.free_rows = ctx.buffer(reserve=16 * self.views * h)
            self.free_octets = ctx.buffer(reserve=16 + 8 * self.free_capacity)
            self.free_dispatch = ctx.buffer(np.array([0, 1, 1, 0] * 2, np.uint32).tobytes())
            self.free_rects = ctx.buffer(reserve=16 * COVER_BOXES * self.views)   # run(): cover_rects
            self.free_cover = ctx.buffer(reserve=16 * self.views * h)   # freespace.comp: four spans a row
            texels = 2 * self.refs * h * self.bounds_stride
            if texels > buffer_texture_texels(ctx):
                raise HrtglError(f"{self.refs} references of {h} rows need {texels} depth-bound texels, over this GL's "
                                 f"buffer-texture limit of {buffer_texture_texels(ctx)}: use --no-free-space or fewer references")
            self.bounds_texture = gl.BufferTexture(self.bounds_buffer)   # the test's reads (common_freespace.glsl)
        # the free-space programs that read the test's uniforms (camera, ref_view, far_depth)
        self.free_tests = tuple(p for p in (self.freerows, self.freemark, self.freespace, self.freeall) if p is not None)
        self.keys = ctx.texture_array((w, h, self.views), 1, dtype="u4")
        self.links = ctx.texture_array((w, h, self.views), 1, dtype="u4")
        for tex in (self.keys, self.links):
            tex.filter = (0x2600, 0x2600)
        ranks = cams.reference_ranks()
        self.ref_of_rank_buffer = ctx.buffer(np.argsort(ranks, axis=1).astype(np.uint32).tobytes())
        self.stats_buffer = ctx.buffer(reserve=8)
        spans = warp_spans(rig.views, rig.ref_views)
        for prog in (self.reproject, self.reproject_other, self.farwarp, *self.free_tests):
            if prog is None:
                continue
            set_uniform(prog, "ref_view", np.asarray(rig.ref_views, dtype=np.int32))
            set_uniform(prog, "warp_span", spans.astype(np.int32))

    def walks_surfaces(self, cams) -> bool:
        """Whether the free-space test walks the nearer reference's surface samples in some
        view of this rig (WALK_SURFACES, traced only; freespace.comp walks_surfaces picks
        the views): compiled out where none lies that far from its nearer reference, so
        narrower rigs pay nothing for it (the seed's: 0.15 d_h at most)."""
        return bool(WALK_SURFACES and self.trace_list is not None
                    and (cams.nearer_reference_baselines() > SURFACE_WALK_SLOPE).any())

    def run(self, depth_glo: int, cams, timer, far_depth: float | None = None,
            cover: np.ndarray | None = None) -> None:
        """Clear, reproject, fill, from the references' depth array ``depth_glo``.
        ``cams``: the current camera array (d_h and spacing may change between frames
        without reallocating anything). ``far_depth``: no surface lies farther from the
        cameras this frame (the free-space test walks each ray up to it; default: the
        far plane). ``cover``: (views, COVER_BOXES, 4) rectangles outside which no ray
        meets a surface this frame (geometry.cover_rects; the free-space test proves the
        background there without a walk); default: each view whole."""
        w, h = self.size
        if self.freespace is not None:
            far = cams.camera.far
            for prog in self.free_tests:
                set_uniform(prog, "far_depth", float(min(far, far_depth) if far_depth else far))
            if cover is None:
                cover = whole_cover(self.views, self.size)
            if cover.shape != (self.views, COVER_BOXES, 4):
                raise ValueError(f"cover rectangles of shape {cover.shape}, not {(self.views, COVER_BOXES, 4)}")
            self.free_rects.write(np.ascontiguousarray(cover, np.int32).tobytes())
        for prog in (self.reproject, self.reproject_other, self.farwarp, *self.free_tests, self.depthbounds):
            if prog is None:
                continue
            set_camera(prog, cams)
            set_uniform(prog, "px_per_unit", float(w / cams.zpp_width))
            set_uniform(prog, "ref_depth", UNIT_REF_DEPTH)
        with timer.stage("clear"):
            gl.clear_texture_u32(self.keys.glo, EMPTY_KEY)
            gl.clear_texture_u32(self.links.glo, 0)   # complemented ranked keys: 0 = none
            self.stats_buffer.write(np.zeros(2, np.uint32).tobytes())
            if self.far_rows is not None:
                self.far_rows.clear()
        with timer.stage("reproject"):
            gl.bind_texture_array(UNIT_REF_DEPTH, depth_glo)
            self.keys.bind_to_image(KEY_IMAGE, read=True, write=True)
            self.links.bind_to_image(LINK_IMAGE, read=True, write=True)
            gx, gy = REPROJECT_WG
            self.reproject.run(math.ceil(cams.ref_size[0] / gx), math.ceil(h / gy), self.refs)
            barrier(self.ctx, "image")    # the other reference's pass reads the keys
            if self.reproject_other is not None:
                self.reproject_other.run(math.ceil(cams.ref_size[0] / gx), math.ceil(h / gy), self.refs)
                barrier(self.ctx, "image")
            bounds_done = False
            if self.far:
                self.far_rows.bind_to_storage_buffer(FAR_ROWS_BUFFER)
                self.emptyrows.run(math.ceil(self.mask_words / EMPTYROWS_WG), h, self.views)
                barrier(self.ctx, "storage")
                # farwarp.comp's dispatch sized on the GPU from the rows listed (none: no
                # workgroups): the frame reads no count back
                self.far_dispatch.bind_to_storage_buffer(FAR_DISPATCH_BUFFER)
                self.farsize.run(1, 1, 1)
                barrier(self.ctx, "command", "storage")
                self._depth_bounds(depth_glo, cams)
                bounds_done = True
                self.ref_of_rank_buffer.bind_to_storage_buffer(REF_OF_RANK_BUFFER)
                self.farwarp.run_indirect(self.far_dispatch)
                barrier(self.ctx, "image")
        if self.free_space:
            with timer.stage("free_space"):
                if not bounds_done:
                    self._depth_bounds(depth_glo, cams)
                self.bounds_texture.use(UNIT_DEPTH_BOUNDS)
                self.keys.bind_to_image(KEY_IMAGE, read=True, write=True)
                self.links.bind_to_image(LINK_IMAGE, read=True, write=True)
                self.ref_of_rank_buffer.bind_to_storage_buffer(REF_OF_RANK_BUFFER)
                self.free_octets.write(np.zeros(1, np.uint32).tobytes())
                self.free_rows.bind_to_storage_buffer(FREE_ROWS_BUFFER)
                self.free_octets.bind_to_storage_buffer(FREE_OCTETS_BUFFER)
                self.free_rects.bind_to_storage_buffer(FREE_RECTS_BUFFER)
                self.free_cover.bind_to_storage_buffer(FREE_COVER_BUFFER)
                run_groups(self.freerows, holefill_groups(self.views, self.size))   # a row each, as the hole fill
                barrier(self.ctx, "storage")
                self.freemark.run(math.ceil(self.mask_words / EMPTYROWS_WG), h, self.views)
                barrier(self.ctx, "storage")
                self.free_dispatch.bind_to_storage_buffer(FREE_DISPATCH_BUFFER)
                self.freesize.run(1, 1, 1)
                barrier(self.ctx, "command", "storage")
                self.freespace.run_indirect(self.free_dispatch)
                barrier(self.ctx, "image")
                self.freeall.run_indirect(self.free_dispatch, offset=16)   # none unless the list overflowed
                barrier(self.ctx, "image")
        with timer.stage("holefill"):
            self.keys.bind_to_image(KEY_IMAGE, read=True, write=True)
            self.links.bind_to_image(LINK_IMAGE, read=True, write=True)
            self.stats_buffer.bind_to_storage_buffer(STATS_BUFFER)
            self.ref_of_rank_buffer.bind_to_storage_buffer(REF_OF_RANK_BUFFER)
            run_groups(self.holefill, holefill_groups(self.views, self.size))
            barrier(self.ctx, "texture", "buffer")

    def fill_overflow(self) -> None:
        """--resolve trace, after the trace: where more pixels were listed than the trace
        list holds, the holes left empty take their nearer neighbour's sample along the row
        (holefill.comp HOLEFILL_OVERFLOW). Dispatched indirectly with the size resolve.comp
        wrote (no workgroups where nothing overflowed): no count is read back."""
        if self.trace_list is None:
            return
        self.keys.bind_to_image(KEY_IMAGE, read=True, write=True)
        self.links.bind_to_image(LINK_IMAGE, read=True, write=True)
        self.overflow.run_indirect(self.trace_list.overflow_dispatch)
        barrier(self.ctx, "image", "texture")

    def _depth_bounds(self, depth_glo: int, cams) -> None:
        """depthbounds.comp: per reference row, the nearest and farthest surface and block minima."""
        w, h = self.size
        if cams.ref_size[0] > 2 * w + BOUNDS_BLOCK:
            raise HrtglError(f"reference width {cams.ref_size[0]} beyond the depth bounds' room "
                             f"(2 x {w}); cameras.guard_pixels must cap the guard band")
        gl.bind_texture_array(UNIT_REF_DEPTH, depth_glo)
        self.bounds_buffer.bind_to_storage_buffer(BOUNDS_BUFFER)
        self.depthbounds.run(math.ceil(h * self.refs / HOLEFILL_WG), 1, 1)
        barrier(self.ctx, "storage", "texture")

    def bind(self) -> None:
        """Bind keys and links for the shading pass."""
        self.keys.use(UNIT_DENSE_KEYS)
        self.links.use(UNIT_DENSE_LINKS)

    def stats(self) -> dict[str, int]:
        holes, unfilled = np.frombuffer(self.stats_buffer.read(), dtype=np.uint32)
        return {"holes": int(holes), "unfilled": int(unfilled)}

    def read_keys(self) -> np.ndarray:
        """(N, H, W) uint32 keys, rows top-down."""
        w, h = self.size
        return np.frombuffer(self.keys.read(), np.uint32).reshape(self.views, h, w)[:, ::-1]

    def read_links(self) -> np.ndarray:
        w, h = self.size
        return np.frombuffer(self.links.read(), np.uint32).reshape(self.views, h, w)[:, ::-1]

    def release(self):
        if self.keys is not None:
            self.programs.put(self.reproject)
            for prog in (self.reproject_other, self.emptyrows, self.farsize, self.farwarp, self.depthbounds,
                         self.freerows, self.freemark, self.freesize, self.freespace, self.freeall, self.overflow):
                if prog is not None:
                    self.programs.put(prog)
            self.programs.put(self.holefill)
        for name in ("keys", "links", "ref_of_rank_buffer", "stats_buffer", "bounds_texture", "bounds_buffer", "far_rows",
                     "far_dispatch", "free_rows", "free_octets", "free_dispatch", "free_rects", "free_cover", "trace_list"):
            obj = getattr(self, name, None)
            if obj is not None:
                obj.release()
                setattr(self, name, None)
