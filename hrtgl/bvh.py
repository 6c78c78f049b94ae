"""Bounding volume hierarchies on the CPU (numpy), for BRT's ray tracing (glsl/brt.comp).

The GPU side (hrtgl/stages/trace.py) builds one per motion group, once per
scene: the turntable moves a group by one affine transform, so a ray is carried
into the group's space instead of rebuilding the hierarchy every frame (an
affine map keeps the ray parameter t, so hits in different groups compare
directly).

The build is level-synchronous and vectorized: every node of one tree level is split
in the same few numpy passes, and the triangles are partitioned with prefix sums
(stable, so each node's triangles stay in Morton order), so the city's 1.5 M
triangles take 9-11 s, not minutes.

Every node splits by binned SAH (surface area heuristic) evaluated on a sample of at
most SAH_SAMPLES of its triangles: on BINS planes per axis for nodes of more than
SAH_MIN triangles, on SMALL_BINS for the smaller ones, whose levels hold nearly
every node (the per-node bin tables are what a level's split costs); a node of at
most TINY splits at the median of its Morton order. Splitting the small nodes at the
highest differing bit of their Morton codes (LBVH), as hrtgl did before, builds the
city in 4-5 s, but into trees whose surface-area cost (the sum over the nodes of
their area over the root's, weighted by the tests a visit makes) is 16 % (city: 96.8
against 82.6) to 109 % (deep: 17.5 against 8.4) higher (knot 21.1 against 15.9,
spheres 55.4 against 45.4; leaves of 4 in both). HRT's trace stage in one process,
rounds alternating, 24 views, leaves of 4: knot at 320x240 48 -> 42 ms, city at
512x384 778 -> 662 ms (medians of 8 and 4 rounds). The panels stay the same but
where a ray meets two coincident triangles at one t, and the first met wins: 0.008 %
of the city's subpixels at 24 views of 512x384; at the seed rig the city's mean PSNR
against ECVIR moved by -0.07 dB, the materials scene's by -0.01, the others' not at
all. Nodes that cannot be split that way, or that would make the tree deeper than
``max_depth``, split at their median instead, so the depth (and the shader's
traversal stack) is bounded.

Layout (trace.py packs it into the shader's 32-byte node records): node i has bounds ``lo[i]``, ``hi[i]`` and
``count[i]``; an inner node (count 0) has its two children at ``first[i]`` and
``first[i] + 1``; a leaf has ``count[i]`` triangles starting at ``first[i]`` in
``order`` (the mesh's triangle index of each leaf slot).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import HrtglError

BINS = 16            # SAH bins per axis (BINS - 1 candidate planes) of a node of more than SAH_MIN triangles
SMALL_BINS = 8       # ... of a smaller node (with leaves of 4, the city's tree as good as with 16, built in 9 s, not 13)
MAX_LEAF = 2         # a node with at most this many triangles becomes a leaf (the leaf loop runs
                     # MAX_LEAF tests in every lane: 4 cost the city's trace 17 % more, deep's 20 %)
SAH_MIN = 512        # nodes of more triangles take BINS bins, the others SMALL_BINS
TINY = 4             # a node of at most this many splits at its Morton median (SAH there: the city's build 3 s longer, its tree no better)
SAH_SAMPLES = 256    # triangles per node the SAH evaluates
MAX_DEPTH = 48       # root at depth 0; the shader's stack holds one entry per level


@dataclass(frozen=True)
class BVH:
    """A binary BVH over ``len(order)`` triangles (see the module docstring for the layout)."""
    lo: np.ndarray       # (nodes, 3) float32 node bounds
    hi: np.ndarray       # (nodes, 3) float32
    first: np.ndarray    # (nodes,) int64: first child (inner) or first leaf slot (leaf)
    count: np.ndarray    # (nodes,) int64: 0 for an inner node, else the leaf's triangle count
    order: np.ndarray    # (triangles,) int64: mesh triangle of each leaf slot
    depth: int           # deepest node's depth (root 0)

    @property
    def nodes(self) -> int:
        return len(self.count)

    @property
    def leaves(self) -> int:
        return int(np.count_nonzero(self.count))

    def surface_area_cost(self) -> float:
        """The tree's expected traversal work for a ray through the root (the measure the
        SAH splits minimize): over the nodes, each one's surface area over the root's,
        times the tests a visit makes (2 boxes for an inner node, MAX_LEAF triangles for
        a leaf: the shader's leaf loop runs them all)."""
        area = _surface(self.hi.astype(np.float64) - self.lo)
        inner = self.count == 0
        return float((2.0 * area[inner].sum() + MAX_LEAF * area[~inner].sum()) / area[0])


def _surface(extent: np.ndarray) -> np.ndarray:
    """Half the surface area of boxes with the given extents (..., 3); empty boxes count 0."""
    e = np.maximum(extent, 0.0)
    return e[..., 0] * e[..., 1] + e[..., 1] * e[..., 2] + e[..., 2] * e[..., 0]


def _bin_bounds(axis_key, k, n_bins, elem_lo, elem_hi):
    """Bounds of the triangles in each (node, axis, bin) of ``k`` nodes: (k, 3, n_bins, 3) lo
    and hi, empty bins +inf / -inf. ``axis_key``: (m, 3) each element's flat (node, axis,
    bin) index, per axis. Per axis one stable sort by that index and one segment reduction
    (ufunc.at would be simpler but runs ~10x slower; a masked reduction per (axis, bin)
    took 1.7x as long with 16 bins, 1.5 M triangles in nodes of 8, and the same with 4)."""
    flat_lo = np.full((k * 3 * n_bins, 3), np.inf)
    flat_hi = np.full((k * 3 * n_bins, 3), -np.inf)
    for a in range(3):
        order = np.argsort(axis_key[:, a], kind="stable")
        key = axis_key[order, a]
        starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        flat_lo[key[starts]] = np.minimum.reduceat(elem_lo[order], starts)
        flat_hi[key[starts]] = np.maximum.reduceat(elem_hi[order], starts)
    return flat_lo.reshape(k, 3, n_bins, 3), flat_hi.reshape(k, 3, n_bins, 3)


def _morton(points: np.ndarray) -> np.ndarray:
    """30-bit Morton codes (10 bits per axis) of points, quantized in their bounding box."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    q = np.clip(((points - lo) / span * 1024.0).astype(np.int64), 0, 1023)
    code = np.zeros(len(points), dtype=np.int64)
    for bit in range(10):
        for a in range(3):
            code |= ((q[:, a] >> bit) & 1) << (3 * bit + 2 - a)
    return code


def _sah_splits(c, seg, offsets, cmin, scale, tri_lo, tri_hi, n_bins):
    """Best binned-SAH split (axis, bin) of each node from its sampled triangles: the
    left side takes bins 0..bin. bin -1: no plane separates the sampled centroids."""
    k = len(offsets)
    # the same float64 arithmetic as _sah_partition's, so samples bin as they will be split
    bins = np.clip(((c.astype(np.float64) - cmin[seg]) * scale[seg]).astype(np.int64), 0, n_bins - 1)
    axis_key = (seg[:, None] * 3 + np.arange(3)) * n_bins + bins
    b_count = np.bincount(axis_key.ravel(), minlength=k * 3 * n_bins).reshape(k, 3, n_bins)
    b_lo, b_hi = _bin_bounds(axis_key, k, n_bins, tri_lo, tri_hi)
    # left side = bins 0..i, right side = bins i+1..n_bins-1, for split i = 0..n_bins-2
    l_cnt = np.cumsum(b_count, axis=2)[:, :, :-1]
    r_cnt = np.cumsum(b_count[:, :, ::-1], axis=2)[:, :, ::-1][:, :, 1:]
    l_area = _surface(np.maximum.accumulate(b_hi, axis=2) - np.minimum.accumulate(b_lo, axis=2))[:, :, :-1]
    r_area = _surface(np.maximum.accumulate(b_hi[:, :, ::-1], axis=2)
                      - np.minimum.accumulate(b_lo[:, :, ::-1], axis=2))[:, :, ::-1][:, :, 1:]
    cost = np.where((l_cnt > 0) & (r_cnt > 0), l_area * l_cnt + r_area * r_cnt, np.inf).reshape(k, -1)
    best = np.argmin(cost, axis=1)
    ok = np.isfinite(cost[np.arange(k), best])
    return np.where(ok, best // (n_bins - 1), 0), np.where(ok, best % (n_bins - 1), -1)


def build(positions: np.ndarray, indices: np.ndarray, *, max_depth: int = MAX_DEPTH) -> BVH:
    """BVH of a triangle mesh: positions (V, 3), rounded to float32 like the GPU's copy (the
    node bounds are exact for those), indices (F, 3). Binned SAH (on at most
    SAH_SAMPLES triangles per node, spread over their Morton order) at every node: on BINS
    bins per axis for nodes of more than SAH_MIN triangles, SMALL_BINS below, but for nodes of
    at most TINY, which split at their Morton median."""
    positions = np.asarray(positions, dtype=np.float32)
    indices = np.asarray(indices, dtype=np.int64)
    n = len(indices)
    if n == 0:
        raise HrtglError("BVH: the mesh has no triangles")
    if max_depth < 1 or (1 << max_depth) * MAX_LEAF < n:
        raise HrtglError(f"BVH: max_depth = {max_depth} cannot hold {n} triangles "
                         f"(needs at least {math.ceil(math.log2(n / MAX_LEAF))})")
    p0, p1, p2 = positions[indices[:, 0]], positions[indices[:, 1]], positions[indices[:, 2]]
    t_lo = np.minimum(np.minimum(p0, p1), p2)    # float32 like the vertices: the bounds are exact
    t_hi = np.maximum(np.maximum(p0, p1), p2)
    del p0, p1, p2
    t_cen = 0.5 * (t_lo + t_hi)
    t_code = _morton(t_cen.astype(np.float64))

    cap = 2 * n                                  # a binary tree over n leaves has < 2n nodes
    lo = np.zeros((cap, 3), dtype=np.float32)
    hi = np.zeros((cap, 3), dtype=np.float32)
    first = np.zeros(cap, dtype=np.int64)
    count = np.zeros(cap, dtype=np.int64)
    order = np.empty(n, dtype=np.int64)

    # The active triangles (those of the frontier's nodes, the nodes the previous level
    # made), segment after segment, each segment in Morton order (so that a node's SAH
    # sample spreads over its extent): every partition below is stable, so it stays so.
    # a_box: (m, 6) float32 bounds (lo, hi); a_tri: (m,) int64 the mesh triangle.
    srt = np.argsort(t_code, kind="stable")
    a_box = np.concatenate([t_lo, t_hi], axis=1)[srt]
    a_tri = srt
    del t_lo, t_hi, t_cen, t_code
    f_id = np.array([0])
    f_start = np.array([0])                      # where each frontier segment lands in `order`
    f_count = np.array([n])
    used = 1
    depth = 0
    while True:
        k = len(f_id)
        offsets = np.cumsum(f_count) - f_count
        seg = np.repeat(np.arange(k), f_count)
        rank = np.arange(len(seg)) - offsets[seg]
        a_lo, a_hi = a_box[:, :3], a_box[:, 3:]
        lo[f_id] = np.minimum.reduceat(a_lo, offsets)
        hi[f_id] = np.maximum.reduceat(a_hi, offsets)

        leaf = f_count <= MAX_LEAF
        e_leaf = leaf[seg]
        order[(f_start[seg] + rank)[e_leaf]] = a_tri[e_leaf]
        first[f_id[leaf]] = f_start[leaf]
        count[f_id[leaf]] = f_count[leaf]
        inner = ~leaf
        if not inner.any():
            break

        half = f_count // 2
        goes_left = rank < half[seg]             # the median, unless a better split is found below
        big = inner & (f_count > SAH_MIN)
        if big.any():
            goes_left = _sah_partition(big, seg, rank, offsets, f_count, a_box, goes_left)
        small = inner & ~big & (f_count > TINY)
        if small.any():
            goes_left = _sah_partition(small, seg, rank, offsets, f_count, a_box, goes_left, SMALL_BINS)
        # keep the depth bounded: a node too deep for lopsided splits halves instead
        need = np.ceil(np.log2(f_count / MAX_LEAF)).astype(np.int64)
        halve = (depth + need >= max_depth)[seg]
        goes_left = np.where(halve, rank < half[seg], goes_left)

        n_left = np.add.reduceat(goes_left.astype(np.int64), offsets)
        bad = inner & ((n_left == 0) | (n_left == f_count))      # cannot happen; never leave a child empty
        if bad.any():
            goes_left = np.where(bad[seg], rank < half[seg], goes_left)
            n_left = np.add.reduceat(goes_left.astype(np.int64), offsets)
        # stable partition of each inner segment by prefix sums; leaves' triangles drop out
        cum_left = np.cumsum(goes_left) - goes_left                 # lefts before each element
        left_rank = cum_left - cum_left[offsets][seg]
        local = np.where(goes_left, left_rank, n_left[seg] + rank - left_rank)
        kept = np.where(inner, f_count, 0)
        keep = ~e_leaf
        dest = ((np.cumsum(kept) - kept)[seg] + local)[keep]
        perm = np.empty(int(kept.sum()), dtype=np.int64)
        perm[dest] = np.flatnonzero(keep)            # one 1-D scatter, then row gathers (faster)
        a_box = np.take(a_box, perm, axis=0)
        a_tri = np.take(a_tri, perm)

        ids = f_id[inner]
        child = used + 2 * np.arange(len(ids))
        used += 2 * len(ids)
        first[ids] = child
        nl = n_left[inner]
        st = f_start[inner]
        # children interleaved (left, right, left, ...): segments stay in order
        f_id = np.stack([child, child + 1], axis=1).ravel()
        f_start = np.stack([st, st + nl], axis=1).ravel()
        f_count = np.stack([nl, f_count[inner] - nl], axis=1).ravel()
        depth += 1
    return BVH(lo=lo[:used], hi=hi[:used], first=first[:used], count=count[:used], order=order, depth=depth)


def _sah_partition(big, seg, rank, offsets, counts, box, goes_left, n_bins=BINS):
    """goes_left with the binned-SAH split of every ``big`` node (chosen on at most
    SAH_SAMPLES of its triangles, evenly spread over its Morton order)."""
    e_big = big[seg]
    stride = np.maximum(1, -(-counts // SAH_SAMPLES))
    sample = np.flatnonzero(e_big & (rank % stride[seg] == 0))
    remap = np.cumsum(big) - 1
    s_seg = remap[seg[sample]]
    s_count = np.bincount(s_seg, minlength=int(big.sum()))
    s_off = np.cumsum(s_count) - s_count
    s_box = box[sample]
    s_cen = 0.5 * (s_box[:, :3] + s_box[:, 3:])
    # bins span the samples' centroid bounds; the other triangles clip to the end bins
    cmin = np.minimum.reduceat(s_cen, s_off).astype(np.float64)
    cmax = np.maximum.reduceat(s_cen, s_off).astype(np.float64)
    extent = cmax - cmin
    scale = np.where(extent > 0, n_bins / np.where(extent > 0, extent, 1.0), 0.0)
    axis, split = _sah_splits(s_cen, s_seg, s_off, cmin, scale, s_box[:, :3], s_box[:, 3:], n_bins)
    elems = np.flatnonzero(e_big)
    b_seg = remap[seg[elems]]
    ax = axis[b_seg]
    x = (0.5 * (box[elems, ax] + box[elems, ax + 3])).astype(np.float64)
    bins = np.clip(((x - cmin[b_seg, ax]) * scale[b_seg, ax]).astype(np.int64), 0, n_bins - 1)
    e_split = split[b_seg]
    out = goes_left.copy()
    out[elems] = np.where(e_split >= 0, bins <= e_split, goes_left[elems])
    return out

