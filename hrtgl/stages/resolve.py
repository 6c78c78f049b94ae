"""Stage 2c, ``--resolve trace``: exact samples for the dense pixels no reference saw.

The hole fill (glsl/holefill.comp, built with RESOLVE_MODE = RESOLVE_TRACE) fills
nothing: it leaves every pixel no reference sample can stand for (holes, cracks,
unproven background) empty. glsl/edges.comp, one invocation per pixel, lists those
and the reached pixels that lie on a silhouette in their reference's sampling (their
two resampled samples are not one surface), where a forward warp can be a pixel off,
in a storage buffer with an atomic counter; glsl/resolve.comp sizes its own dispatch
from the count, then traces each listed pixel's own camera ray against the scene's
BVHs (stages/trace.py SceneBVH, shared with BRT) in an indirect dispatch, so the cost
follows their number, and writes a G-buffer sample into the extra layer of the
reference attribute array that the pixel's link points to. Shading reads it like any
reference sample (glsl/common_dense.glsl, common_trace.glsl).

At most ``capacity`` pixels a frame are traced (trace_layers() attribute layers, each
the size of a reference, and no more than the GL's storage-block size lets the list
hold: trace_list_capacity); past it, holes take their nearer neighbour's sample in the
row (DenseViews.fill_overflow, dispatched with the size resolve.comp writes: the frame
reads no count back) and edges keep their warped sample, and stats() says how many.
Which ones are traced then does not depend on the order of the listing's atomics: two
more runs of the listing, dispatched only there, count the pixels it lists per dense row
and list again those of the first rows that fit (glsl/common_trace_overflow.glsl).
"""
from __future__ import annotations

import math

import numpy as np

from .. import gl
from ..cameras import bracketing_refs
from ..rig import MAX_TEXTURE_BYTES, MAX_VIEWS
from .dense import holefill_groups, same_surface_bins
from .gbuffer import BYTES_PER_TEXEL
from .geometry import project_rects
from .common import (ATTRIBUTE_IMAGE, COVER_BOXES, CRACK_SURFACE, EDGES_OVERS, GROW_BUFFER, GROW_STEPS, KEY_IMAGE, LINK_IMAGE, OVERFLOW_DISPATCH_BUFFER, RESOLVE_STEPS, RESOLVE_WG,
                     SAME_SURFACE, TRACE_LIST_BUFFER, TRACE_LISTINGS, TRACE_OVERFLOW_BUFFER, UNIT_REF_ATTRIBUTES, UNIT_SHOWN, UNIT_UNSEEN_BOXES,
                     barrier, defines, groups_in_rows, set_camera, set_uniform, storage_block_entries)

LIST_HEADER = 16   # uvec4: workgroups x, y, z of resolve.comp, pixels listed
# glsl/common_trace_overflow.glsl's TraceOverflow: three uvec4 (relist_shape, relist_dispatch,
# cut), then a count a row; the byte offset of relist_dispatch and the uint indices of cut.x, cut.y
OVERFLOW_HEADER = 48
RELIST_DISPATCH_OFFSET = 16
CUT_LISTED, CUT_ROWS = 8, 9
ENTRY_BYTES = 4    # an entry: the pixel's index in the dense views (glsl/common_trace_list.glsl)
TRACE_SHARE = 0.30  # room for tracing this share of all dense pixels (deep at 100x512x384 lists 22 %) ...
TRACE_SHARE_MIN = 0.15  # ... or, where that would pass the texture limit, as much as fits, down to this
TRACE_FLOOR = 1 << 22  # ... or for this many (every pixel of a smaller rig: no overflow there)
EDGES_WG = 64
SAME_CENTRE = 1e-3  # pixels: a dense pixel's centre this close to its sample's is that sample (edges.comp)
CREASE_COS = 0.985  # cos 10 degrees: neighbouring reference samples whose normals part more lie across a crease
SANDWICH_REACH = 4  # pixels either side edges.comp looks for one surface in front of a sample
UNSEEN_MARGIN = 1e-3  # relative: a box must reach this far in front of a sample (the box of its own surface holds it)
UNSEEN_STRIDE = 1 + 2 * COVER_BOXES   # texels a view of unseen_boxes: a header, then two a box
# A second round of the trace (glsl/resolve_grow.comp): the warped samples, surface or
# background, beside a traced pixel whose hit lies in front of them. Deep at 24 views of
# 320x240: the worst view 56.85 -> 71.43 dB against ECVIR, 152 more rays; at 120 degrees,
# 16 views of 256x192, view 7 32.80 -> 56.4 dB once it takes background samples too
# (tests/test_resolve.py).
TRACE_GROW = True


def frame_exit(x: np.ndarray, d: np.ndarray, w: int, guard: int) -> np.ndarray:
    """Where pixel centres x + 0.5 of a view leave a reference's frame: the point at view
    depth z of a pixel's ray lies at column u = x + 0.5 - D + D t of the reference (target
    pixels; t = d_h / z, D its offset ``d`` from the view in target pixels at t = 1, as
    glsl/common_freespace.glsl), which holds u in [-guard, w + guard); past this t (nearer)
    the ray is outside it (inf where D = 0: the view is the reference's). As edges.comp."""
    d = np.asarray(d, np.float64)
    safe = np.where(d == 0.0, 1.0, d)
    return np.where(d == 0.0, np.inf, (np.where(d > 0.0, w + guard, -guard) - (x + 0.5 - d)) / safe)


def pair_reach(cams, pairs: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per dense view: the offsets D (target pixels) of the two references that bracket it
    ((views, 2), nearer first; the one twice at the rig's ends), the farthest view depth at
    which some pixel's ray is out of both their frames, and that at which it is out of the
    nearer one's ((views,) each; inf where a ray is out of them everywhere). The first bounds
    what a surface sample may hide (in the other reference's frame, what hides it would show:
    the pair disagree), the second what a background sample may (the free-space test proves
    the stretch of a ray nearer than all the nearer reference sees in the row free without a
    walk, which holds inside its frame only). Where the larger of the pair's frame_exit, each
    linear in x, is least: at an end of the row or where the two cross.
    ``pairs``: cameras.bracketing_refs."""
    rig = cams.rig
    w = rig.view_size[0]
    refs = np.asarray(rig.ref_views)
    pairs = bracketing_refs(rig.views, refs) if pairs is None else pairs
    second = np.where(pairs[:, 1] >= 0, pairs[:, 1], pairs[:, 0])
    px_per_unit = w / cams.zpp_width
    d_pair = np.stack([(cams.offsets - cams.offsets[refs[pairs[:, 0]]]) * px_per_unit,
                       (cams.offsets - cams.offsets[refs[second]]) * px_per_unit], axis=1)

    def exit_at(x):
        return np.maximum(frame_exit(x, d_pair[:, 0], w, cams.guard), frame_exit(x, d_pair[:, 1], w, cams.guard))

    ta0, tb0 = frame_exit(0.0, d_pair[:, 0], w, cams.guard), frame_exit(0.0, d_pair[:, 1], w, cams.guard)
    ta1, tb1 = frame_exit(w - 1.0, d_pair[:, 0], w, cams.guard), frame_exit(w - 1.0, d_pair[:, 1], w, cams.guard)
    with np.errstate(divide="ignore", invalid="ignore"):
        cross = np.clip(np.nan_to_num((tb0 - ta0) / ((ta1 - ta0) - (tb1 - tb0)) * (w - 1.0), nan=0.0), 0.0, w - 1.0)
        t_pair = np.minimum(np.minimum(exit_at(0.0), exit_at(w - 1.0)), exit_at(cross))
        t_near = np.minimum(ta0, ta1)   # (linear in x: least at an end)
        return (d_pair, np.where(t_pair > 0.0, rig.zero_parallax / t_pair, np.inf),
                np.where(t_near > 0.0, rig.zero_parallax / t_near, np.inf))


def unseen_boxes(cams, boxes: np.ndarray, pairs: np.ndarray | None = None) -> np.ndarray:
    """(views, UNSEEN_STRIDE, 4) float32 for edges.comp: per dense view, the boxes over the
    scene (``boxes``: (n, 8, 3) world corners, geometry.cover_boxes) that some pixel's ray
    may meet in front of its sample where no reference vouches for that stretch of the ray:
    for a surface sample, where neither reference that brackets the view has it in its frame
    (nearer than the depth where it leaves the second of the pair's frames: frame_exit), for
    a background sample where the nearer one has not (pair_reach). What lies there, no
    reference saw: a sphere beside the cameras that the views between two references see and
    the references do not, a pole in rows where they see nothing, or the side of a pole
    beside the cameras that the other reference sees from behind. Texel 0: (boxes listed,
    the pair's offsets D in target pixels); then each box's low and high corners (the
    nearest first; past COVER_BOXES the farther ones merged into one). A view at a
    reference lists none (its pixels show what it rasterized). ``pairs``:
    cameras.bracketing_refs of the rig, where the caller has them."""
    rig = cams.rig
    out = np.zeros((rig.views, UNSEEN_STRIDE, 4), np.float32)
    d_pair, _, reach = pair_reach(cams, pairs)   # (the nearer one's reach: the farther of the two)
    near = ((boxes - cams.position) @ cams.forward).min(axis=1)   # view depth: the views share one orientation
    candidate = (near[None, :] < reach[:, None]) & (reach[:, None] > cams.camera.near)
    listed = np.flatnonzero(candidate.any(axis=1))
    if listed.size == 0:
        return out   # (the shipped scenes: nothing that near)
    lo, hi = boxes.min(axis=1), boxes.max(axis=1)
    rects = project_rects(cams, listed, boxes)
    for v, r in zip(listed, rects):
        pick = np.flatnonzero(candidate[v] & (r[:, 0] <= r[:, 2]) & (r[:, 1] <= r[:, 3]))   # and in the view at all
        if pick.size == 0:
            continue
        pick = pick[np.argsort(near[pick], kind="stable")]
        box_lo, box_hi = lo[pick], hi[pick]
        if len(pick) > COVER_BOXES:   # the farther ones as one box over them
            box_lo = np.vstack([box_lo[:COVER_BOXES - 1], box_lo[COVER_BOXES - 1:].min(axis=0)])
            box_hi = np.vstack([box_hi[:COVER_BOXES - 1], box_hi[COVER_BOXES - 1:].max(axis=0)])
        n = len(box_lo)
        out[v, 0] = (n, d_pair[v, 0], d_pair[v, 1], 0.0)
        out[v, 1:1 + 2 * n:2, :3] = box_lo
        out[v, 2:2 + 2 * n:2, :3] = box_hi
    return out


def trace_list_capacity(ctx) -> int:
    """Entries the trace list holds at most: what the GL's storage-block size allows
    (llvmpipe: 128 MiB, 33.5 M pixels; the seed rig's TRACE_SHARE asks for 23.6 M)."""
    return storage_block_entries(ctx, LIST_HEADER, ENTRY_BYTES)


def trace_layers(views: int, view_size, ref_size, refs: int, max_layers: int = MAX_VIEWS,
                 max_entries: int | None = None) -> int:
    """Attribute layers (each of the reference size) for the traced samples: room for
    TRACE_SHARE of the N x W x H pixels, at least TRACE_FLOOR of them (all of a rig that
    has fewer), within the texture-array layer limit; where that passes the texture's
    byte limit, as many layers as fit, but never fewer than TRACE_SHARE_MIN's share
    (GBuffers.check_size then says the rig is too large). ``max_entries``: no more layers
    than that many traced samples fill (trace_list_capacity)."""
    pixels = views * view_size[0] * view_size[1]
    per_layer = ref_size[0] * ref_size[1]
    if max_entries is not None:
        max_layers = min(max_layers, refs + max(1, math.ceil(max_entries / per_layer)))

    def layers(share):
        room = min(pixels, max(math.ceil(share * pixels), TRACE_FLOOR))
        return max(1, min(math.ceil(room / per_layer), max_layers - refs))
    fit = MAX_TEXTURE_BYTES // (per_layer * BYTES_PER_TEXEL) - refs
    return max(min(layers(TRACE_SHARE), fit), layers(TRACE_SHARE_MIN))


class TraceList:
    """The list of pixels to trace (owned by the dense stage, filled by its hole fill)."""

    def __init__(self, ctx, capacity: int, rows: int):
        """``rows``: the dense rows, N x H (the listing's counts past the capacity)."""
        self.capacity = int(capacity)
        self.rows = int(rows)
        self.buffer = ctx.buffer(reserve=LIST_HEADER + ENTRY_BYTES * self.capacity)
        # past the capacity: the listing's two more runs, its counts and choice (reset every frame)
        self.overflow = ctx.buffer(reserve=OVERFLOW_HEADER + 4 * self.rows)
        # the overflow pass's indirect dispatch (resolve.comp's size step writes it every
        # frame before DenseViews.fill_overflow reads it)
        self.overflow_dispatch = ctx.buffer(np.array([0, 1, 1, 0], np.uint32).tobytes())
        self.shown = None   # a ShownSamples: list only the pixels the panel shows (None: all)

    def defines(self) -> dict:
        return {"TRACE_CAPACITY": self.capacity, "RESOLVE_WG": RESOLVE_WG, "TRACE_ROWS": self.rows}

    def reset(self) -> None:
        self.buffer.write(np.array([0, 1, 1, 0], np.uint32).tobytes(), offset=0)
        self.overflow.clear()

    def set_listing_shape(self, shape) -> None:
        """The dispatch of edges.comp's listing this frame (its runs past the capacity use it)."""
        self.overflow.write(np.array([*shape, 0], np.uint32).tobytes(), offset=0)

    def run_relist(self, prog) -> None:
        """One of the listing's two more runs: relist_dispatch's workgroups (none unless the
        first listing passed the capacity)."""
        prog.run_indirect(self.overflow, offset=RELIST_DISPATCH_OFFSET)

    def bind(self, prog) -> None:
        """For ``prog`` (one that lists pixels: edges.comp; resolve.comp reads the list)."""
        self.buffer.bind_to_storage_buffer(TRACE_LIST_BUFFER)
        self.overflow.bind_to_storage_buffer(TRACE_OVERFLOW_BUFFER)
        set_uniform(prog, "shown_only", self.shown is not None)
        if self.shown is not None:
            self.shown.use(UNIT_SHOWN)

    def listed(self) -> int:
        """Pixels the frame's listing listed (some past the capacity, maybe)."""
        return int(np.frombuffer(self.overflow.read(size=OVERFLOW_HEADER), np.uint32)[CUT_LISTED])

    def read_overflow(self) -> tuple[int, np.ndarray]:
        """Past the capacity, the rows listed again (0 .. rows - 1, rows v * H + y) and the
        pixels the counting run listed per row; 0 and zeros where nothing overflowed."""
        data = np.frombuffer(self.overflow.read(), np.uint32)
        return int(data[CUT_ROWS]), data[OVERFLOW_HEADER // 4:].copy()

    def release(self) -> None:
        if self.buffer is not None:
            self.buffer.release()
            self.overflow_dispatch.release()
            self.overflow.release()
            self.buffer = self.overflow_dispatch = self.overflow = None


class TraceResolve:
    """The trace pass: the listed pixels' rays -> G-buffer samples (resolve.comp)."""

    def __init__(self, ctx, programs, bvh, layout, cams, trace_list: TraceList):
        """``trace_list``: the dense stage's, for its capacity (list_edges() and run() take the
        list from the dense stage they are given)."""
        self.ctx = ctx
        self.programs = programs
        self.bvh = bvh
        refs = cams.rig.refs
        w, h = cams.rig.view_size
        trace = dict(N_REFS=refs, WG_X=RESOLVE_WG, VIEW_W=w, VIEW_H=h, **bvh.defines(), **layout.defines(), **trace_list.defines(),
                     OVERFLOW_GROUPS=holefill_groups(cams.rig.views, cams.rig.view_size))
        self.prog = programs.compute("resolve.comp", defines(**dict(trace, RESOLVE_STEP=RESOLVE_STEPS["rays"])))
        self.size_prog = programs.compute("resolve.comp", defines(**dict(trace, WG_X=1, RESOLVE_STEP=RESOLVE_STEPS["size"])))
        # past the capacity: the listing's two more runs sized, then the rows listed again chosen
        self.overflow_prog = programs.compute("resolve.comp", defines(**dict(trace, WG_X=1, RESOLVE_STEP=RESOLVE_STEPS["overflow"])))
        self.cut_prog = programs.compute("resolve.comp", defines(**dict(trace, WG_X=1, RESOLVE_STEP=RESOLVE_STEPS["cut"])))
        near, far = cams.camera.near, cams.camera.far
        same_bins = same_surface_bins(layout, near, far, SAME_SURFACE)
        # the second round: its listing, its size, and the first-round count the size step keeps
        self.grow = TRACE_GROW
        self.grow_prog = programs.compute("resolve_grow.comp", defines(**dict(trace, GROW_STEP=GROW_STEPS["list"], SAME_SURFACE_BINS=same_bins)))
        self.grow_size_prog = programs.compute("resolve_grow.comp", defines(**dict(trace, WG_X=1, GROW_STEP=GROW_STEPS["size"])))
        self.grow_buffer = ctx.buffer(np.array([0, 1, 1, 0, 0, 0, 0, 0], np.uint32).tobytes())
        edges = dict(N_REFS=refs, WG_X=EDGES_WG, VIEW_W=w, VIEW_H=h, SAME_CENTRE=SAME_CENTRE,
                     SANDWICH_REACH=SANDWICH_REACH, SAME_SURFACE_BINS=same_bins,
                     CRACK_SURFACE_BINS=same_surface_bins(layout, near, far, CRACK_SURFACE),
                     UNSEEN_STRIDE=UNSEEN_STRIDE, UNSEEN_MARGIN=float(UNSEEN_MARGIN),
                     **layout.defines(), **trace_list.defines())
        # the boxes each view's rays may meet out of the bracketing pair's frames (unseen_boxes)
        self.pairs = bracketing_refs(cams.rig.views, cams.rig.ref_views)
        self.unseen = ctx.buffer(reserve=UNSEEN_STRIDE * 16 * cams.rig.views)
        self.unseen_texture = gl.BufferTexture(self.unseen, gl.GL_RGBA32F)
        self.ref_views = np.asarray(cams.rig.ref_views, dtype=np.int32)
        set_uniform(self.prog, "ref_view", self.ref_views)
        # over every dense pixel (Renderer.views), and over the shown list (a panel frame);
        # with unseen_boxes' test only in frames that list a box (edges_program)
        self.edges_defines = edges
        self.edges_progs = {}
        for shown in (False, True):
            self.edges_program(shown, False)
        # edges.comp's test between neighbouring reference pixels, made once per reference pixel
        self.refedges = programs.compute("refedges.comp", defines(N_REFS=refs, WG_X=EDGES_WG, CREASE_COS=CREASE_COS))

    def edges_program(self, shown: bool, unseen: bool):
        """edges.comp over the shown list or over every dense pixel, with the test of
        unseen_boxes or without: llvmpipe runs a branch's code in every lane whatever the
        condition, and the test that found nothing to do cost the knot's listing 606-631 ->
        874-1232 ms at the seed rig (alternating processes, 3 each, 2 frames each)."""
        key = (shown, unseen)
        if key not in self.edges_progs:
            extra = dict(EDGES_OVER=EDGES_OVERS["shown"]) if shown else {}
            prog = self.programs.compute("edges.comp", defines(**dict(self.edges_defines, UNSEEN_TEST=int(unseen), **extra)))
            set_uniform(prog, "ref_view", self.ref_views)
            self.edges_progs[key] = prog
        return self.edges_progs[key]

    def list_edges(self, gbuffers, dense, cams, boxes: np.ndarray) -> None:
        """edges.comp: list the holes the hole fill left empty, the silhouette pixels, and
        those whose ray may meet one of ``boxes`` (geometry.cover_boxes) out of the
        bracketing references' frames (unseen_boxes); where the dense stage's trace list
        takes only shown pixels, over the shown list, and there it flags the shown list's
        surface blocks too (stages/shown.py)."""
        w, h = cams.rig.view_size
        shown = dense.trace_list.shown
        unseen = unseen_boxes(cams, boxes, self.pairs)
        test_unseen = bool(unseen[:, 0, 0].any())
        prog = self.edges_program(shown is not None, test_unseen)
        rw, rh = cams.ref_size
        gbuffers.attributes.bind_to_image(ATTRIBUTE_IMAGE, read=True, write=True)
        set_uniform(self.refedges, "ref_size", (int(rw), int(rh)))
        self.refedges.run(math.ceil(rw / EDGES_WG), rh, cams.rig.refs)
        barrier(self.ctx, "texture", "image")
        set_camera(prog, cams)
        set_uniform(prog, "px_per_unit", float(w / cams.zpp_width))
        set_uniform(prog, "ref_attributes", UNIT_REF_ATTRIBUTES)
        gbuffers.attributes.use(UNIT_REF_ATTRIBUTES)
        if test_unseen:   # (the program without the test reads no box)
            self.unseen.write(unseen.tobytes())
            self.unseen_texture.use(UNIT_UNSEEN_BOXES)
        dense.keys.bind_to_image(KEY_IMAGE, read=True, write=True)
        trace_list = dense.trace_list
        trace_list.bind(prog)
        if shown is None:
            shape = (math.ceil(w / EDGES_WG), h, cams.rig.views)
        else:
            shown.reset_blocks()
            shown.bind_list()
            shape = groups_in_rows(math.ceil(shown.count / EDGES_WG))
        trace_list.set_listing_shape(shape)
        barrier(self.ctx, "image", "storage")
        set_uniform(prog, "listing", TRACE_LISTINGS["first"])
        if shape[0]:
            prog.run(*shape)
        # past the capacity, the two more runs of the listing (no workgroups elsewhere)
        barrier(self.ctx, "storage")
        self.overflow_prog.run(1, 1, 1)
        barrier(self.ctx, "command", "storage")
        set_uniform(prog, "listing", TRACE_LISTINGS["count"])
        trace_list.run_relist(prog)
        barrier(self.ctx, "storage")
        self.cut_prog.run(1, 1, 1)
        barrier(self.ctx, "storage")
        set_uniform(prog, "listing", TRACE_LISTINGS["again"])
        trace_list.run_relist(prog)

    def run(self, gbuffers, dense, cams, frame: int) -> None:
        self.bvh.set_frame(frame)
        self.bvh.bind(self.prog)
        set_camera(self.prog, cams)
        set_uniform(self.prog, "px_per_unit", float(cams.rig.view_size[0] / cams.zpp_width))
        set_uniform(self.prog, "ref_attributes", UNIT_REF_ATTRIBUTES)
        gbuffers.attributes.use(UNIT_REF_ATTRIBUTES)
        dense.keys.bind_to_image(KEY_IMAGE, read=True, write=True)
        dense.links.bind_to_image(LINK_IMAGE, read=True, write=True)   # a traced pixel's link: its slot
        gbuffers.attributes.bind_to_image(ATTRIBUTE_IMAGE, read=False, write=True)
        dense.trace_list.bind(self.prog)
        dense.trace_list.overflow_dispatch.bind_to_storage_buffer(OVERFLOW_DISPATCH_BUFFER)
        self.grow_buffer.bind_to_storage_buffer(GROW_BUFFER)
        barrier(self.ctx, "storage")
        self.size_prog.run(1, 1, 1)
        barrier(self.ctx, "command", "storage", "image")
        set_uniform(self.prog, "grow_round", False)
        self.prog.run_indirect(dense.trace_list.buffer, offset=0)
        barrier(self.ctx, "image", "texture")
        if not self.grow:
            return
        # the second round: the neighbours the first one's hits show something in front of
        dense.trace_list.bind(self.grow_prog)
        set_uniform(self.grow_prog, "listing", TRACE_LISTINGS["first"])
        self.grow_prog.run_indirect(dense.trace_list.buffer, offset=0)   # (the first round's workgroups)
        barrier(self.ctx, "storage")
        self.grow_size_prog.run(1, 1, 1)
        barrier(self.ctx, "command", "storage")
        set_uniform(self.prog, "grow_round", True)
        self.prog.run_indirect(self.grow_buffer, offset=0)
        barrier(self.ctx, "image", "texture")

    def stats(self, dense) -> dict[str, int]:
        """Pixels traced (both rounds), of them in the second round ('grown'), and listed but
        not traced (past the capacity)."""
        grow = np.frombuffer(self.grow_buffer.read(), np.uint32)
        first, grown = int(grow[4]), int(grow[3]) if self.grow else 0   # (resolve_grow.comp)
        return {"traced": first + grown, "grown": grown, "untraced": dense.trace_list.listed() - first}

    def release(self) -> None:
        if self.prog is not None:
            self.programs.put(self.prog)
            self.programs.put(self.size_prog)
            self.programs.put(self.overflow_prog)
            self.programs.put(self.cut_prog)
            self.programs.put(self.grow_prog)
            self.programs.put(self.grow_size_prog)
            self.grow_buffer.release()
            for prog in self.edges_progs.values():
                self.programs.put(prog)
            self.programs.put(self.refedges)
            self.unseen_texture.release()
            self.unseen.release()
            self.prog = None
