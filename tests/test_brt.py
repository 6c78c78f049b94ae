"""BRT (backward ray tracing): the BVH builder, the GPU traversal against a brute-force
numpy nearest hit, and BRT's panel and views against ECVIR's (the rasterized truth)."""
from dataclasses import replace

import numpy as np
import pytest

from helpers import SCENES, write_scene
from hrtgl import bvh
from hrtgl.display import load_display
from hrtgl.gl import release_framebuffer
from hrtgl.meshes import build_mesh
from hrtgl.metrics import psnr, psnr_per_view
from hrtgl.renderer import Renderer
from hrtgl.scene import load_scene

# ------------------------------------------------------------------ numpy references


def check_bvh(b: bvh.BVH, positions, indices) -> None:
    """Every triangle in exactly one leaf, every box holding its triangles and children."""
    tri = np.asarray(positions, dtype=np.float64)[np.asarray(indices, dtype=np.int64)]
    n = len(indices)
    assert np.array_equal(np.sort(b.order), np.arange(n)), "leaf slots are not a permutation"
    leaf = np.flatnonzero(b.count > 0)
    assert np.all(b.count[leaf] <= bvh.MAX_LEAF)
    slots = np.concatenate([np.arange(f, f + c) for f, c in zip(b.first[leaf], b.count[leaf])])
    owner = np.repeat(leaf, b.count[leaf])
    assert np.array_equal(np.sort(slots), np.arange(n)), "leaves do not cover each slot once"
    t = tri[b.order[slots]]
    assert np.all(t.min(axis=1) >= b.lo[owner]) and np.all(t.max(axis=1) <= b.hi[owner])
    inner = np.flatnonzero(b.count == 0)
    children = np.concatenate([b.first[inner], b.first[inner] + 1])
    parents = np.concatenate([inner, inner])
    assert np.all(children > parents) and np.all(children < b.nodes)
    assert len(np.unique(children)) == len(children) == b.nodes - 1, "a node has several parents"
    assert np.all(b.lo[children] >= b.lo[parents]) and np.all(b.hi[children] <= b.hi[parents])
    # depth: walk down from the root
    depth = np.zeros(b.nodes, dtype=np.int64)
    for p, c in sorted(zip(parents, children)):
        depth[c] = depth[p] + 1
    assert depth.max() == b.depth


def brute_force(tri: np.ndarray, origins: np.ndarray, dirs: np.ndarray, t_min: float, t_max: float):
    """Nearest hit over every world-space triangle (K, 3, 3), float64 Moller-Trumbore:
    (t (inf: miss), triangle (-1), front-facing, distance of the hit to the nearest edge
    in barycentric units)."""
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    ng = np.cross(e1, e2)
    k = len(origins)
    best_t, best_i = np.full(k, np.inf), np.full(k, -1)
    front, margin = np.zeros(k, dtype=bool), np.full(k, np.inf)
    for r in range(k):
        o, d = origins[r], dirs[r]
        pv = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, pv)
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = o - v0
        u = np.einsum("ij,ij->i", tv, pv) * inv
        qv = np.cross(tv, e1)
        v = (qv @ d) * inv
        t = np.einsum("ij,ij->i", e2, qv) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= t_min) & (t < t_max)
        if hit.any():
            i = np.flatnonzero(hit)[np.argmin(t[hit])]
            best_t[r], best_i[r] = t[i], i
            front[r] = ng[i] @ d < 0
            margin[r] = min(u[i], v[i], 1 - u[i] - v[i])
    return best_t, best_i, front, margin


def world_triangles(scene, meshes, frame):
    """(K, 3, 3) world-space triangles of every object, and each one's (object, triangle)."""
    tris, ids = [], []
    for i, (obj, mesh) in enumerate(zip(scene.objects, meshes)):
        m = scene.object_matrix(obj, frame)
        p = mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
        tris.append(p[mesh.indices.astype(np.int64)])
        ids.append(np.stack([np.full(mesh.triangles, i), np.arange(mesh.triangles)], 1))
    return np.concatenate(tris), np.concatenate(ids)


# ------------------------------------------------------------------ the BVH on the CPU


@pytest.mark.parametrize("kind", ["soup", "knot", "duplicates"])
def test_bvh_is_well_formed(kind):
    rng = np.random.default_rng(1)
    if kind == "soup":       # triangles of every size, thin and overlapping
        centres = rng.normal(size=(3000, 1, 3)) * np.array([5.0, 0.5, 2.0])
        pos = (centres + rng.normal(size=(3000, 3, 3)) * rng.uniform(0.001, 1.0, (3000, 1, 1))).reshape(-1, 3)
        idx = np.arange(len(pos)).reshape(-1, 3)
    elif kind == "knot":
        mesh = build_mesh(load_scene(SCENES / "knot.toml").objects[0])
        pos, idx = mesh.positions, mesh.indices
    else:                    # many triangles with one centroid: only median splits can separate them
        base = rng.normal(size=(3, 3))
        pos = np.concatenate([base * s for s in rng.uniform(0.5, 2.0, 700)])
        idx = np.arange(len(pos)).reshape(-1, 3)
    pos = np.asarray(pos, dtype=np.float32)      # what meshes hold, and what the bounds are exact for
    b = bvh.build(pos, idx)
    check_bvh(b, pos, idx)
    assert b.depth <= bvh.MAX_DEPTH
    if kind == "knot":       # a SAH tree over 1 K triangles is shallow, not a list
        assert b.depth <= 16


def test_small_nodes_split_by_surface_area():
    # the knot scene (1 K triangles and a floor) lies in nodes of under SAH_MIN below the
    # root: splitting those at the highest differing bit of their Morton codes, as hrtgl
    # once did, gave a tree of cost 21.1 (with leaves of 4); the SAH tree costs 15.9
    pos, idx, base = [], [], 0
    for obj in load_scene(SCENES / "knot.toml").objects:
        mesh, m = build_mesh(obj), obj.model_matrix()
        pos.append(mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3])
        idx.append(mesh.indices.astype(np.int64) + base)
        base += len(mesh.positions)
    b = bvh.build(np.concatenate(pos).astype(np.float32), np.concatenate(idx))
    assert b.surface_area_cost() < 18.0


def test_bvh_depth_is_bounded():
    rng = np.random.default_rng(2)
    # exponentially spaced triangles pull SAH splits far off-centre
    x = np.geomspace(1e-3, 1e3, 4000)
    pos = np.stack([np.c_[x, 0 * x, 0 * x], np.c_[x, 1e-3 + 0 * x, 0 * x], np.c_[x, 0 * x, 1e-3 + 0 * x]], 1)
    pos = pos[rng.permutation(len(pos))].reshape(-1, 3).astype(np.float32)
    idx = np.arange(len(pos)).reshape(-1, 3)
    b = bvh.build(pos, idx, max_depth=12)
    check_bvh(b, pos, idx)
    assert b.depth <= 12


# ------------------------------------------------------------------ GPU traversal


MIRRORED = 2.0    # the knot scaled by (-1.1, 1.1, 1.1): a model matrix with det < 0


def test_traversal_matches_brute_force(ctx, small_display):
    """Random rays (half from around the scene, half from the camera into it) against every
    triangle in numpy: the same nearest hit, the same side, at a turntable frame, with a
    mirrored object."""
    scene = load_scene(SCENES / "knot.toml")
    knot = scene.objects[0]
    scene = replace(scene, objects=(replace(knot, scale=(-1.1, 1.1, 1.1)),) + scene.objects[1:])
    frame = 17
    rng = np.random.default_rng(3)
    k = 1500
    o1 = rng.uniform(-3.0, 3.0, (k // 2, 3))
    d1 = rng.normal(size=(k // 2, 3))
    o2 = np.asarray(scene.camera.position) + rng.normal(scale=0.3, size=(k - k // 2, 3))
    d2 = rng.uniform([-2.0, -1.5, -1.5], [2.0, 1.5, 1.5], (k - k // 2, 3)) - o2
    origins, dirs = np.r_[o1, o2], np.r_[d1, d2]
    t_min, t_max = 0.05, 50.0
    with Renderer(scene, small_display, method="brt", ctx=ctx) as r:
        got = r.method_impl("brt").trace_rays(frame, origins, dirs, t_min, t_max)
        tri, ids = world_triangles(scene, r.geometry.meshes, frame)
    t, i, front, margin = brute_force(tri, origins, dirs, t_min, t_max)
    hit = np.isfinite(t)
    assert hit.sum() > 0.4 * k and (~hit).sum() > 0.1 * k      # the rays test both outcomes
    # float32 on the GPU, float64 here: only rays within 1e-4 of an edge may disagree
    # (BARY_SLACK admits either neighbour there)
    clear = margin > 1e-4
    same = np.isfinite(got["t"]) == hit
    assert np.all(same | (hit & ~clear))
    assert np.count_nonzero(~same) <= 2
    both = hit & np.isfinite(got["t"])
    assert np.allclose(got["t"][both], t[both], rtol=1e-4, atol=1e-5)
    tri_ok = (got["obj"][both] == ids[i[both], 0]) & (got["tri"][both] == ids[i[both], 1])
    assert np.all(tri_ok | ~clear[both])
    assert np.array_equal(got["front"][both & clear], front[both & clear])
    assert np.any(~front[both]) and np.any(front[both])           # both sides were seen


# ------------------------------------------------------------------ against ECVIR

# Measured on llvmpipe (test-small: 16 views of 256x192, 384x288 panel, frame 0), share of
# panel subpixels within 2/255 of ECVIR's and panel PSNR: knot 99.9988 % (4 of 331,776
# beyond), 61.5 dB; deep 99.9979 %, 52.3 dB (docs/how-it-works.md's BRT section has every shipped
# scene). Differences are pixels whose centre falls on a silhouette, where the
# rasterizer's coverage rule and the float32 ray test can pick different sides.
PANEL_WITHIN_2 = 0.9995      # share of subpixels within 2/255 of ECVIR
PANEL_PSNR = 50.0


def silhouette_pixels(views: np.ndarray) -> np.ndarray:
    """(N, H, W) mask of pixels next to a colour edge of at least 24/255 (4-neighbours)."""
    v = views.astype(np.int16)
    edge = np.zeros(v.shape[:3], dtype=bool)
    for axis in (1, 2):
        d = np.abs(np.diff(v, axis=axis)).max(axis=-1) >= 24
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        edge[tuple(lo)] |= d
        edge[tuple(hi)] |= d
    return edge


@pytest.mark.parametrize("name", ["knot", "deep"])
def test_panel_matches_ecvir(ctx, small_display, name):
    scene = load_scene(SCENES / f"{name}.toml")
    with Renderer(scene, small_display, method="brt", ctx=ctx) as r:
        panel = r.panel(0)
        assert "trace" in r.timings and "bvh" in r.timings          # first frame builds the BVHs
        assert panel.shape == (small_display.height, small_display.width, 3) and panel.dtype == np.uint8
        truth = r.panel(0, method="ecvir")
    diff = np.abs(panel.astype(np.int16) - truth.astype(np.int16))
    assert np.mean(diff <= 2) >= PANEL_WITHIN_2
    assert psnr(panel, truth) >= PANEL_PSNR


VIEWS_RIG = dict(views=8, view_size=(128, 96))


@pytest.mark.parametrize("name,frame", [("knot", 0), ("deep", 9)])
def test_views_match_ecvir(ctx, small_display, name, frame):
    """Every view traced against every view rasterized: every pixel that differs by more
    than 2/255 lies on a silhouette, and there are few. (Measured: 4 of 98,304 pixels on
    deep, frame 9, each one pixel of a thin pole that one side covers and the other does
    not; one such pixel costs a 128x96 view ~43 dB, hence the per-view floor of 40 dB.)"""
    scene = load_scene(SCENES / f"{name}.toml")
    with Renderer(scene, small_display, method="brt", ctx=ctx, **VIEWS_RIG) as r:
        views = r.views(frame)
        truth = r.views(frame, method="ecvir")
    assert views.shape == truth.shape == (8, 96, 128, 3)
    p = psnr_per_view(views, truth)
    assert p.min() >= 40.0 and p.mean() >= 55.0
    off = np.abs(views.astype(np.int16) - truth.astype(np.int16)).max(axis=-1) > 2
    assert np.mean(off) <= 5e-4
    assert np.all(silhouette_pixels(truth)[off] | silhouette_pixels(views)[off])


BACKFACES = """
background = [0.0, 0.0, 0.0]
[camera]
position = [0.0, 0.5, 5.0]
target = [0.0, 0.0, 0.0]
fov_y = 40.0
near = 0.5
far = 30.0
[rig]
views = 6
view_size = [96, 72]
viewing_angle = 20.0
[[lights]]
position = [1.0, 3.0, 6.0]
ambient = 0.2
[[objects]]                 # a quad turned away: the camera sees its back face
primitive = "plane"
params = { size = [2.0, 2.0] }
rotate = [-90.0, 25.0, 0.0]
translate = [-0.9, 0.0, 0.0]
[objects.material]
diffuse = [0.9, 0.5, 0.3]
specular = [0.5, 0.5, 0.5]
shininess = 20.0
[[objects]]                 # a closed cylinder: where the near plane cuts it, its inside shows
primitive = "cylinder"
params = { radius = 0.6, height = 1.5, sections = 24 }
rotate = [60.0, 0.0, 0.0]
translate = [1.0, 0.0, 0.0]
[objects.material]
diffuse = [0.3, 0.6, 0.9]
"""


def test_back_faces_and_near_plane_like_the_rasterizer(ctx, tmp_path, small_display):
    """Back faces are shaded with the flipped normal (forward.frag's gl_FrontFacing), and
    geometry cut by the near plane is cut the same way."""
    scene = load_scene(write_scene(tmp_path, BACKFACES))
    for near in (0.5, 4.6):   # 4.6: the near plane slices through both objects
        s = replace(scene, camera=replace(scene.camera, near=near))
        with Renderer(s, small_display, method="brt", ctx=ctx) as r:
            views = r.views(0)
            truth = r.views(0, method="ecvir")
        lit = views.max(axis=-1) > 0
        assert lit.mean() > 0.05
        p = psnr_per_view(views, truth)
        assert p.min() >= 40.0, (near, p)


def test_render_to_and_release(ctx, small_display, knot):
    """render_to() into a caller's framebuffer gives r.panel()'s image, without building the
    BVHs again; close() leaves no GL error."""
    with Renderer(knot, small_display, method="brt", ctx=ctx, views=8) as r:
        panel = r.panel(3)
        rb = ctx.renderbuffer(small_display.size, components=4)
        fbo = ctx.framebuffer(color_attachments=[rb])
        r.render_to(fbo, 3)
        assert "bvh" not in r.timings and r.timings["trace"] > 0
        w, h = small_display.size
        data = np.frombuffer(fbo.read(components=3, alignment=1), dtype=np.uint8).reshape(h, w, 3)[::-1]
        release_framebuffer(ctx, fbo, rb)
        assert np.array_equal(data, panel)


def test_multi_material_textured_scene_matches_ecvir(ctx, small_display):
    """The shipped glTF of six materials, two of them textured: each hit takes its part's
    material-table record and samples its texture with the rasterizer's mip level
    (glsl/common_hit_surface.glsl). (Before, BRT shaded every part of a mesh with the
    object's one material: 8 dB. Measured now: 54.3-57.3 dB per view, 0.9 % of the pixels
    off by more than 2/255, at texels where the mip level from ray differentials and
    the rasterizer's 2x2 quads round apart, and at silhouettes.)"""
    scene = load_scene(SCENES / "materials.toml")
    with Renderer(scene, small_display, method="brt", ctx=ctx, **VIEWS_RIG) as r:
        views = r.views(0)
        truth = r.views(0, method="ecvir")
    assert psnr_per_view(views, truth).min() >= 50.0
    assert np.mean(np.abs(views.astype(np.int16) - truth.astype(np.int16)).max(axis=-1) > 2) <= 0.02


def test_status_note_before_a_large_scenes_bvh(ctx, small_display, knot):
    """The Renderer's status callback hears once, before the build, that a large scene's BVH
    is being built (it takes seconds); a small scene's builds without a note."""
    notes, live = [], {}

    def note(line):   # the frame's stages so far: the build is not among them yet
        notes.append((line, "bvh" in live["r"].timer.times))

    bumpy = load_scene(SCENES / "bumpy.toml")
    with Renderer(bumpy, small_display, method="brt", ctx=ctx, views=4, view_size=(32, 24), status=note) as r:
        live["r"] = r
        r.panel(0)
        assert "bvh" in r.timings                # this frame built it
        r.panel(1)
        triangles = r.geometry.triangles
    assert triangles >= 100_000
    assert len(notes) == 1
    line, built = notes[0]
    assert not built and f"{triangles:,} triangles" in line and "BVH" in line
    with Renderer(knot, small_display, method="brt", ctx=ctx, views=4, view_size=(32, 24), status=note) as r:
        live["r"] = r
        r.panel(0)
        assert "bvh" in r.timings
    assert len(notes) == 1


def test_triangles_past_one_storage_block_take_a_second(ctx, small_display, monkeypatch):
    """Where one storage block cannot hold the scene's triangles (llvmpipe caps a block at
    128 MiB: about 2.8 M), the BVH puts the rest in a second one: held here to 600
    triangles a block, the knot's 1,026 split, and BRT's views and HRT's traced views are
    the same as unsplit; past two blocks (400 a block) the scene is refused in one line."""
    import hrtgl.stages.trace as trace
    from hrtgl.errors import HrtglError
    scene = load_scene(SCENES / "knot.toml")
    kw = dict(ctx=ctx, views=8, refs=2, view_size=(96, 72))
    with Renderer(scene, small_display, **kw) as r:
        whole = r.views(0, method="brt"), r.views(0, method="hrt")
        assert r.dense_stats()["traced"] > 0
    monkeypatch.setattr(trace, "storage_block_bytes", lambda ctx: 400 * trace.TRIANGLE_BYTES)
    with pytest.raises(HrtglError, match=r"knot.*1,?\d+ triangles, over the 800 that two of this GL's"):
        with Renderer(scene, small_display, **kw) as r:
            r.views(0, method="brt")
    monkeypatch.setattr(trace, "storage_block_bytes", lambda ctx: 600 * trace.TRIANGLE_BYTES)
    with Renderer(scene, small_display, **kw) as r:
        split = r.views(0, method="brt"), r.views(0, method="hrt")
        assert r.method_impl("brt").scene_bvh().split_slot == 600
    assert np.array_equal(split[0], whole[0]) and np.array_equal(split[1], whole[1])
