"""HRT core: key packing, the dense stage against a numpy model, references, quality."""
import numpy as np
import pytest

from helpers import SCENES, unchecked_rig, write_scene
from hrtgl import gl
from hrtgl.cameras import CameraArray
from hrtgl.rig import spacing_from_angle
from hrtgl.metrics import count_nonfinite, psnr_per_view
from hrtgl.renderer import Renderer
from hrtgl.scene import Camera, load_scene
from hrtgl.shaders import ProgramCache
from hrtgl.stages.dense import EMPTY_KEY, DenseViews, key_layout, required_depth_bits
from hrtgl.stages.gbuffer import GBuffers
from hrtgl.stages.common import StageTimer

# ------------------------------------------------------------------ key packing


def test_key_roundtrip_and_order():
    lay = key_layout(1024, 4, 0.1, 100.0)
    assert (lay.x_bits, lay.ref_bits, lay.depth_bits) == (11, 2, 19)
    rng = np.random.default_rng(0)
    d, r, x = rng.integers(0, lay.depth_max, 1000), rng.integers(0, 4, 1000), rng.integers(0, 1024, 1000)
    key = lay.pack(d, r, x)
    assert all(np.array_equal(a, b) for a, b in zip(lay.unpack(key), (d, r, x)))
    assert np.all(key != EMPTY_KEY)
    # depth dominates the order, then the reference, then x
    assert lay.pack(5, 3, 1023) < lay.pack(6, 0, 0) and lay.pack(5, 0, 1023) < lay.pack(5, 1, 0)


@pytest.mark.parametrize("near,far", [(0.1, 100.0), (0.5, 40.0), (1e-3, 1e4), (1.0, 1.001e3)])
def test_depth_precision_never_swaps(near, far):
    lay = key_layout(1024, 4, near, far)
    assert lay.depth_bits >= required_depth_bits(near, far)
    z1 = np.geomspace(near, far, 20000)[:-1]
    z1 = z1[z1 + 1e-3 * (far - near) < far]
    z2 = z1 + 1e-3 * (far - near)
    b1, b2 = lay.depth_bin(z1, near, far), lay.depth_bin(z2, near, far)
    assert np.all(b1 < b2)


def test_too_many_bits_is_an_error():
    from hrtgl.errors import HrtglError
    with pytest.raises(HrtglError, match="depth bits"):
        key_layout(16384, 64, 1e-4, 1e4)


# ------------------------------------------------------------------ dense stage vs numpy


def background_seen_model(z, cams, rig):
    """numpy twin of glsl/common_freespace.glsl ray_seen_from for a background sample
    (t_start 0; float32 like the GPU):
    do the references that bracket the view (the FREE_SPACE_RANKS nearest) see every point
    of target pixel (x, y)'s ray free, the nearer one from the ray's far end, the next from
    the first column the one before could not see on?"""
    from hrtgl.stages.common import BOUNDS_BLOCK, FREE_INF, FREE_MARGIN, FREE_SPACE_RANKS
    f = np.float32
    m, h, rw = z.shape
    inf = f(FREE_INF)
    rz = np.where(np.isfinite(z), z, np.inf).astype(np.float32)
    rz = np.where(np.isfinite(rz), rz, inf)
    row_min = rz.min(axis=2)
    far_depth = f(cams.camera.far)   # DenseViews.run without a far_depth: the far plane
    blocks = [rz[:, :, b:b + BOUNDS_BLOCK].min(axis=2) for b in range(0, rw, BOUNDS_BLOCK)]
    dh, g = f(rig.zero_parallax), f(cams.guard)
    margin = f(1) + f(FREE_MARGIN)
    ppu = f(rig.view_size[0] / cams.zpp_width)
    order = np.argsort(cams.reference_ranks(), axis=1)
    off = lambda n: (f(n) - f(0.5) * f(rig.views - 1)) * f(rig.spacing)

    def ray_d(r, v):
        return (off(v) - off(rig.ref_views[r])) * ppu

    def seen(v, x, y):
        span = [f(0), inf]
        for k in range(min(m, FREE_SPACE_RANKS)):
            if free_in(int(order[v, k]), v, x, y, span):
                seen.by_other += k > 0      # proven with the other reference of the pair
                return True
        return False
    seen.by_other = 0

    def free_in(r0, v, x, y, span):
        D = ray_d(r0, v)
        u_inf = f(x) + f(0.5) - D
        if abs(D) < 1e-6:
            c = int(np.floor(u_inf + g))
            if 0 <= c < rw:
                return bool(rz[r0, y, c] >= inf)
        z_lo = row_min[r0, y]
        t_hi = min(f(0) if z_lo >= inf else dh / z_lo, span[1])
        t_lo = max(f(0) if z_lo >= inf else dh / far_depth, span[0])
        if t_lo > t_hi:
            return True
        c0, c1 = int(np.floor(u_inf + D * t_lo + g)), int(np.floor(u_inf + D * t_hi + g))
        step = 1 if c1 >= c0 else -1
        c = c0
        for _ in range(2 * rw + 1):
            lo = f(c if D > 0 else c + 1) - g
            hi = f(c + 1 if D > 0 else c) - g
            ta = max((lo - u_inf) / D, t_lo)
            tb = min((hi - u_inf) / D, t_hi)
            z_far = inf if ta <= 0 else dh / ta * margin
            free_here = False
            if 0 <= c < rw:
                b = c // BOUNDS_BLOCK
                if blocks[b][r0, y] >= inf or blocks[b][r0, y] > z_far:
                    last = b * BOUNDS_BLOCK + BOUNDS_BLOCK - 1 if step > 0 else b * BOUNDS_BLOCK
                    if (c1 - last) * step <= 0:
                        return True
                    c = last + step
                    continue
                free_here = tb <= 0 or rz[r0, y, c] >= z_far
            if not free_here:
                span[:] = [ta, t_hi]      # the rest of the ray, for the next reference
                return False
            if c == c1:
                return True
            c += step
        return False

    return seen


def numpy_dense(z, cams, lay, fill, free_space=False, warp_refs=None):
    """Reference model of stage 2 from the method notes: forward warp by
    dx * (1 - d_h / z) * W / w_zpp, nearest surface wins (ties: lower reference,
    then lower column); each view from the references that bracket it, the nearer one
    first; the other one where the nearer left nothing or saw only something farther
    with nothing as near within 2 pixels; the farther references (nearest first) only
    where the bracketing pair left no sample; background samples only where the
    free-space test proves them; then the row fill; then, between two samples of one
    reference that were neighbours in its row and land apart (a stretched surface), the
    samples behind that surface take it, interpolated."""
    from hrtgl.cameras import bracketing_refs
    from hrtgl.stages.dense import same_surface_bins
    from hrtgl.stages.common import CRACK_SURFACE, SAME_SURFACE, STRETCH_MAX
    tol = same_surface_bins(lay, cams.camera.near, cams.camera.far, SAME_SURFACE)
    crack_tol = same_surface_bins(lay, cams.camera.near, cams.camera.far, CRACK_SURFACE)
    rig = cams.rig
    m, h, w = z.shape
    n = rig.views
    refs = rig.ref_views
    warp_refs = min(m, warp_refs or m)
    ranks = cams.reference_ranks()
    pairs = bracketing_refs(n, refs)
    near, far = cams.camera.near, cams.camera.far
    px_per_unit = np.float32(w / cams.zpp_width)
    yy = np.broadcast_to(np.arange(h)[:, None], (h, w))

    def samples(r, v):
        """(rows, target columns, keys) of reference r's pixels that land in view v."""
        bg = ~np.isfinite(z[r])
        zr = np.where(bg, far, z[r]).astype(np.float32)
        factor = np.where(bg, px_per_unit, (np.float32(1) - np.float32(rig.zero_parallax) / zr) * px_per_unit)
        dbin = np.where(bg, lay.depth_max, lay.depth_bin(zr, near, far))
        dx = np.float32(cams.offsets[v]) - np.float32(cams.offsets[refs[r]])
        tx = np.floor(np.arange(w, dtype=np.float32)[None, :] + np.float32(0.5) + dx * factor).astype(np.int64)
        key = lay.pack(dbin, r, np.broadcast_to(np.arange(w), (h, w))).astype(np.uint64)
        ok = (tx >= 0) & (tx < w)
        return yy[ok], tx[ok], key[ok]

    primary = np.full((n, h, w), EMPTY_KEY, np.uint64)
    others = np.full((n, h, w), EMPTY_KEY, np.uint64)   # (rank, key) order: nearest reference first
    other_rank = np.full((n, h, w), 1 << 30, np.int64)

    def offer(v, r, where=None):
        for y_, x_, k_ in zip(*samples(r, v)):
            if where is not None and not where[y_, x_]:
                continue
            if (ranks[v, r], k_) < (other_rank[v, y_, x_], others[v, y_, x_]):
                other_rank[v, y_, x_], others[v, y_, x_] = ranks[v, r], k_

    numpy_dense.farther = 0
    for v in range(n):
        y_, x_, k_ = samples(int(pairs[v, 0]), v)
        np.minimum.at(primary[v], (y_, x_), k_)
        if pairs[v, 1] >= 0 and warp_refs >= 2:
            offer(v, int(pairs[v, 1]))
        if warp_refs > 2:
            still_empty = (primary[v] == EMPTY_KEY) & (others[v] == EMPTY_KEY)
            first_far = 2 if pairs[v, 1] >= 0 else 1
            for r in np.argsort(ranks[v])[first_far:warp_refs]:
                offer(v, int(r), still_empty)
            numpy_dense.farther += int(np.count_nonzero(still_empty & (others[v] != EMPTY_KEY)))
    depth_of = lambda k: int(lay.unpack(k)[0])
    unproven_key = int(lay.pack(lay.depth_max, 0, (1 << lay.x_bits) - 1))
    seen = background_seen_model(z, cams, rig) if free_space else (lambda v, x, y: True)
    unproven_rows = np.zeros((n, h), bool)
    for v, y, x in zip(*np.nonzero((primary != EMPTY_KEY) | (others != EMPTY_KEY))):
        bg_p = primary[v, y, x] != EMPTY_KEY and depth_of(primary[v, y, x]) == lay.depth_max
        bg_o = others[v, y, x] != EMPTY_KEY and depth_of(others[v, y, x]) == lay.depth_max
        if (bg_p or bg_o) and not seen(v, x, y):
            if bg_p:
                primary[v, y, x] = EMPTY_KEY      # unproven background: a hole
                unproven_rows[v, y] = True
            if bg_o:
                others[v, y, x] = EMPTY_KEY
    numpy_dense.unproven = int(unproven_rows.sum())
    numpy_dense.by_other = getattr(seen, "by_other", 0)

    def at(v, y, i):
        return primary[v, y, i] if 0 <= i < w else EMPTY_KEY

    def in_front(k, of):
        return k != EMPTY_KEY and depth_of(k) + tol < depth_of(of)

    def crack(k, v, y, x):   # behind one surface on both sides, which is stretched here
        dl = 1 if in_front(at(v, y, x - 1), k) else 2
        dr = 1 if in_front(at(v, y, x + 1), k) else 2
        left, right = at(v, y, x - dl), at(v, y, x + dr)
        return (in_front(left, k) and in_front(right, k) and abs(depth_of(left) - depth_of(right)) <= crack_tol
                and int(lay.unpack(right)[2]) - int(lay.unpack(left)[2]) < dl + dr)

    keys = primary.copy()
    for v in range(n):
        for y in range(h):
            for x in range(w):
                p, o = primary[v, y, x], others[v, y, x]
                as_near = lambda k: k != EMPTY_KEY and depth_of(k) <= depth_of(o) + tol
                window = [at(v, y, i) for i in (x - 2, x - 1, x + 1, x + 2)]
                if p == EMPTY_KEY:
                    keys[v, y, x] = EMPTY_KEY if (o != EMPTY_KEY and crack(o, v, y, x)) else o
                elif crack(p, v, y, x):
                    keys[v, y, x] = EMPTY_KEY
                elif o != EMPTY_KEY and not as_near(p) and not any(as_near(k) for k in window):
                    keys[v, y, x] = o
    numpy_dense.overridden = int(np.count_nonzero((primary != EMPTY_KEY) & (keys != primary) & (keys != EMPTY_KEY)))
    numpy_dense.cracks = int(np.count_nonzero((primary != EMPTY_KEY) & (keys == EMPTY_KEY)))
    links = np.zeros((n, h, w), np.uint64)
    out = keys.copy()
    numpy_dense.stretched = 0

    def behind(k, of):
        return k != EMPTY_KEY and depth_of(k) > depth_of(of) + tol

    def stretch(a, b):   # neighbours in one reference's row, one surface
        (da, ra, xa), (db, rb, xb) = (tuple(int(c) for c in lay.unpack(k)) for k in (a, b))
        return (da != lay.depth_max and db != lay.depth_max and ra == rb and abs(xa - xb) == 1
                and abs(da - db) <= crack_tol)
    for v in range(n):
        for y in range(h):
            row = keys[v, y]
            valid = np.flatnonzero(row != EMPTY_KEY)
            if len(valid) == 0 and unproven_rows[v, y]:
                out[v, y] = unproven_key          # nothing but unproven background: shown
                continue
            for x in np.flatnonzero(row == EMPTY_KEY):
                left = valid[valid < x].max() if np.any(valid < x) else -1
                right = valid[valid > x].min() if np.any(valid > x) else -1
                kl = row[left] if left >= 0 else EMPTY_KEY
                kr = row[right] if right >= 0 else EMPTY_KEY
                dl_, dr_ = lay.unpack(kl)[0], lay.unpack(kr)[0]
                bl, br = dl_ == lay.depth_max, dr_ == lay.depth_max
                if left < 0 or right < 0:
                    out[v, y, x] = kr if left < 0 else kl
                    continue
                interp = not bl and not br
                if fill == "background":
                    from hrtgl.stages.dense import same_surface_bins
                    from hrtgl.stages.common import SAME_SURFACE
                    interp = interp and abs(int(dl_) - int(dr_)) <= same_surface_bins(lay, near, far, SAME_SURFACE)
                if interp:
                    out[v, y, x] = kl
                    t = (x - left) / (right - left)
                    links[v, y, x] = ((right - x) << 16) | int(np.clip(np.round(t * 65535), 1, 65534))
                elif fill == "background":
                    out[v, y, x] = (kl if bl else kr) if (bl or br) else (kl if dl_ >= dr_ else kr)
                else:
                    out[v, y, x] = kl if (x - left) <= (right - x) else kr
            # stretched surfaces (holefill.comp close_stretch), on the row as filled
            anchor, ax = EMPTY_KEY, -1
            for x in valid:
                k = row[x]
                if ax >= 0 and x - ax > 1 and stretch(anchor, k):
                    far_end = anchor if depth_of(anchor) >= depth_of(k) else k
                    for xx in range(ax + 1, x):
                        if behind(out[v, y, xx], far_end):
                            out[v, y, xx] = anchor
                            t = (xx - ax) / (x - ax)
                            links[v, y, xx] = ((x - xx) << 16) | int(np.clip(np.round(t * 65535), 1, 65534))
                            numpy_dense.stretched += 1
                if ax < 0 or not behind(k, anchor) or x - ax > STRETCH_MAX:
                    anchor, ax = k, x
    return out.astype(np.uint32), links.astype(np.uint32)


def small_rig(w, h, n=7, m=3):
    cam = Camera(position=(0, 0, 5), target=(0, 0, 0), fov_y=40.0, near=0.5, far=50.0)
    # smaller than a Rig allows (MIN_VIEW_SIDE): a dense stage small enough to model pixel by pixel
    rig = unchecked_rig(views=n, refs=m, zero_parallax=5.0, spacing=spacing_from_angle(60, 5.0, n),
                        viewing_angle=60, view_size=(w, h))
    cams = CameraArray(cam, rig)
    lay = key_layout(w, m, cam.near, cam.far)

    def level(z):   # the centre of z's depth bin: GPU and numpy float32 logs then agree on the bin
        b = lay.depth_bin(z, cam.near, cam.far)
        return cam.near * (cam.far / cam.near) ** ((b + 0.5) / (lay.depth_max - 1))

    return cam, cams, lay, level


def run_dense(ctx, cams, lay, z, fill="linear", free_space=False, warp_refs=None):
    """The GPU dense stage on reference view depths ``z`` (M, H, W; inf = nothing drawn):
    (keys, links, stats, z as float32 depth buffers give it back)."""
    cam = cams.camera
    m, h, w = z.shape
    raw = np.where(np.isfinite(z), cam.near * cam.far / (z * (cam.far - cam.near)) - cam.near / (cam.far - cam.near), 0)
    raw = raw.astype(np.float32)
    z32 = np.where(raw > 0, cam.near * cam.far / (raw.astype(np.float64) * (cam.far - cam.near) + cam.near), np.inf)
    programs = ProgramCache(ctx)
    gbuf = GBuffers(ctx, programs, (w, h), m)
    dense = DenseViews(ctx, programs, cams, lay, fill, warp_refs=warp_refs, free_space=free_space)
    try:
        gl.write_depth_array(gbuf.target.depth_glo, raw[:, ::-1])
        dense.run(gbuf.target.depth_glo, cams, StageTimer(ctx))
        return dense.read_keys(), dense.read_links(), dense.stats(), z32
    finally:
        dense.release()
        gbuf.release()
        programs.release()


@pytest.mark.parametrize("free_space", [False, True])
@pytest.mark.parametrize("fill", ["linear", "background"])
def test_dense_stage_matches_numpy_model(ctx, fill, free_space):
    w, h, m = 48, 7, 3
    cam, cams, lay, level = small_rig(w, h, m=m)
    rng = np.random.default_rng(3)
    # two surfaces at known depths (a near band over a far plane), some background, per reference
    z = np.full((m, h, w), level(12.0))
    z[:, :, 15:27] = level(3.0)
    z[:, 2, 30:36] = np.inf            # nothing drawn there
    z[:, 4] = level(rng.choice([2.0, 3.5, 6.0, 9.0, 14.0, 20.0], (m, w)))
    # a surface slanting away from the cameras: stretched in the views on one side, where
    # the background beside it shifts into its cracks
    z[:, 5] = np.inf
    z[:, 5, 8:40] = level(np.geomspace(0.8, 4.0, 32))
    # ... and one next to the cameras, stretched so far that its neighbouring samples land
    # several pixels apart, with the far plane's samples between them
    z[:, 6, 4:16] = level(0.55 * 1.09 ** np.arange(12))
    keys, links, stats, z32 = run_dense(ctx, cams, lay, z, fill, free_space)
    ref_keys, ref_links = numpy_dense(z32, cams, lay, fill, free_space)
    assert np.array_equal(keys, ref_keys)
    assert np.array_equal(links, ref_links)
    assert stats["unfilled"] == 0 and stats["holes"] > 0
    assert numpy_dense.overridden > 0      # the input exercises the other references' override ...
    assert numpy_dense.cracks > 0          # ... and the crack test
    assert numpy_dense.stretched > 0       # ... and the stretched surfaces
    assert (numpy_dense.unproven > 0) == free_space   # ... and the free-space test
    assert (numpy_dense.by_other > 0) == free_space   # ... with background the other bracketing reference proves
    assert numpy_dense.farther > 0         # ... and the farther references, where the bracketing pair left nothing
    # the known winner: where the near band lands, it hides the far plane
    depth, _, _ = lay.unpack(keys[:, 1])
    assert np.any(depth == lay.depth_bin(3.0, cam.near, cam.far))


@pytest.mark.parametrize("warp_refs", [None, 2])
def test_bracketing_references_first(ctx, warp_refs):
    """View 4 of 7, references at views 0, 3, 6 (indices 0, 1, 2): bracketed by 1 (nearer) and 2;
    0 is farther. Row 0: all three see a plane at depth 40, reference 0 also a nearer surface
    (depth 12) that lands on columns 41-47, where the plane of reference 1 lands too, and that of
    reference 2 on 41-46 only. A depth test over every reference would show reference 0's surface
    there; the bracketing rule shows reference 1's plane, even at column 47, which reference 2
    leaves empty (the old rule's "occluder outside the frame"). Row 1: at column 20 neither
    bracketing reference lands (each one's shift jumps there), reference 0 does: the farther
    reference serves it, unless warp_refs = 2 (the pair only): then it is a hole. (The depths
    need not be consistent between the references: the rule is about where samples land.)"""
    w, h = 48, 2
    cam, cams, lay, level = small_rig(w, h)
    z = np.full((3, h, w), level(40.0))
    z[0, 0, 40:] = level(12.0)
    z[1, 1, :20], z[1, 1, 20:] = level(3.0), np.inf
    z[2, 1, :21], z[2, 1, 21:] = np.inf, level(3.0)
    z[0, 1] = level(12.0)
    keys, links, stats, z32 = run_dense(ctx, cams, lay, z, warp_refs=warp_refs)
    ref_keys, ref_links = numpy_dense(z32, cams, lay, "linear", warp_refs=warp_refs)
    assert np.array_equal(keys, ref_keys) and np.array_equal(links, ref_links)
    depth, ref, x = lay.unpack(keys[4])
    # the input is what the docstring says: reference 0's nearer surface lands on 41-47 of view 4
    shift = cams.disparity_px(z32[0, 0, 40:], cams.offsets[4] - cams.offsets[0])
    assert np.array_equal(np.floor(np.arange(40, w) + 0.5 + shift).astype(int), np.arange(41, w + 1))
    assert np.all(ref[0] == 1) and np.all(depth[0] == lay.depth_bin(40.0, cam.near, cam.far))
    assert np.array_equal(x[0], np.arange(w))   # reference 1's plane, column for column
    assert links[4, 0].max() == 0               # every pixel reached
    if warp_refs is None:
        assert ref[1, 20] == 0 and x[1, 20] == 19 and links[4, 1, 20] == 0
        assert depth[1, 20] == lay.depth_bin(12.0, cam.near, cam.far)
    else:
        # a hole: it takes its left neighbour (next to the background on its right, no interpolation)
        assert keys[4, 1, 20] == keys[4, 1, 19] and ref[1, 20] == 1 and links[4, 1, 20] == 0


# ------------------------------------------------------------------ renders


@pytest.fixture(scope="module")
def knot_small(ctx, knot, small_display):
    with Renderer(knot, small_display, ctx=ctx) as r:
        hrt = r.views(0)
        stats = r.dense_stats()
        gbuf = r.gbuffers()
        keys = r.method_impl("hrt").dense().read_keys()
        layout, rig, guard = r.layout, r.rig, r.cams.guard
        panel = r.panel(0)
        truth = r.views(0, method="ecvir")
    return dict(hrt=hrt, truth=truth, stats=stats, gbuf=gbuf, keys=keys, layout=layout, rig=rig, panel=panel,
                guard=guard)


def test_reference_views_exact(knot_small):
    """A dense view whose camera coincides with a reference shows that reference's pixels, exactly."""
    lay, rig, keys, guard = knot_small["layout"], knot_small["rig"], knot_small["keys"], knot_small["guard"]
    h, w = keys.shape[1:]
    assert guard > 0          # the references are wider than the views by a guard band
    for i, v in enumerate(rig.ref_views):
        depth, ref, x = lay.unpack(keys[v])
        assert np.all(ref == i)                               # its own reference, every pixel
        assert np.array_equal(x, np.broadcast_to(np.arange(w) + guard, (h, w)))
    p = psnr_per_view(knot_small["hrt"], knot_small["truth"])
    assert np.all(p[list(rig.ref_views)] > 50.0)              # only 8-bit material quantization differs


def test_quality_against_ecvir(knot_small):
    p = psnr_per_view(knot_small["hrt"], knot_small["truth"])
    assert p.mean() >= 36.0, p
    assert knot_small["stats"]["unfilled"] == 0
    assert count_nonfinite(knot_small["gbuf"]) == 0
    assert knot_small["panel"].shape == (288, 384, 3)


def highlight_x(view, rows, cols):
    """Column of the brightest pixel in a window (the specular highlight)."""
    window = view[rows, cols].astype(float).sum(-1)
    return cols.start + np.unravel_index(window.argmax(), window.shape)[1]


def test_specular_highlight_moves_like_ecvir(ctx, small_display):
    scene = load_scene(SCENES / "spheres.toml")
    with Renderer(scene, small_display, ctx=ctx, views=16, viewing_angle=40.0) as r:
        hrt = r.views(0)
        truth = r.views(0, method="ecvir")
        cams = r.cams
        centre = np.array([3.6, 0.0, 0.0])                    # the shininess-512 sphere
        sphere_x = [cams.project(v, [centre])[0][0, 0] for v in range(16)]
    h = hrt.shape[1]
    rows = slice(h // 2 - 30, h // 2 + 10)
    hl_hrt, hl_true = [], []
    for v in range(16):
        cols = slice(int(sphere_x[v]) - 14, int(sphere_x[v]) + 14)
        hl_hrt.append(highlight_x(hrt[v], rows, cols))
        hl_true.append(highlight_x(truth[v], rows, cols))
    hl_hrt, hl_true = np.array(hl_hrt), np.array(hl_true)
    # the highlight slides over the sphere between the end views (view-dependent) ...
    rel_true = hl_true - np.array(sphere_x)
    assert abs(rel_true[-1] - rel_true[0]) >= 2.0
    # ... and HRT's follows ECVIR's in every view
    assert np.all(np.abs(hl_hrt - hl_true) <= 1), (hl_hrt, hl_true)
