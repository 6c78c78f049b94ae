"""--resolve trace: the dense pixels no reference sample stands for (holes, cracks,
unproven background, silhouettes) are traced against the scene's BVH."""
import numpy as np
import pytest

from helpers import MINIMAL_SCENE, SCENES, write_scene
from hrtgl.display import load_display
from hrtgl.errors import HrtglError
from hrtgl.metrics import psnr_per_view
from hrtgl.renderer import Renderer
from hrtgl.scene import load_scene

RIG = dict(views=8, refs=3, view_size=(256, 192))


def background_mask(views, scene):
    return np.all(np.abs(views.astype(np.float64) - np.asarray(scene.background) * 255.0) < 1.5, axis=-1)


def traced_mask(r):
    dense = r.method_impl("hrt").dense()
    depth, _, x = r.layout.unpack(dense.read_keys())
    return (x == (1 << r.layout.x_bits) - 1) & (depth != r.layout.depth_max)


@pytest.fixture(scope="module")
def deep_run(ctx, small_display):
    scene = load_scene(SCENES / "deep.toml")
    out = {"scene": scene}
    with Renderer(scene, small_display, ctx=ctx, free_space=True, resolve="fill", **RIG) as r:
        out["truth"] = r.views(0, method="ecvir")
        out["fill"] = r.views(0)
        out["fill_stats"] = r.dense_stats()
        out["fill_keys"] = r.method_impl("hrt").dense().read_keys()
        r.set_resolve("trace")
        out["trace"] = r.views(0)
        out["trace_stats"] = r.dense_stats()
        out["traced"] = traced_mask(r)
        out["keys"] = r.method_impl("hrt").dense().read_keys()
        out["layout"], out["ranks"] = r.layout, r.cams.reference_ranks()
        out["timings"] = r.timings
        out["dibr"] = r.views(0, method="dibr")
        out["refs"] = list(r.rig.ref_views)
    return out


def test_trace_lists_every_hole_and_traces_it(deep_run):
    fill, trace = deep_run["fill_stats"], deep_run["trace_stats"]
    # trace has more: the pixels only a farther reference could fill are holes there
    assert trace["holes"] >= fill["holes"] > 0
    # every hole, and the silhouette pixels besides, within the capacity
    assert trace["traced"] > trace["holes"] and trace["untraced"] == 0
    assert int(deep_run["traced"].sum()) <= trace["traced"]      # a miss shows the background
    assert {"edges", "trace"} <= set(deep_run["timings"])


def test_farther_references_samples_are_traced(deep_run):
    """A pixel that both bracketing references left empty is traced, not given a farther
    reference's sample: that reference sees into their shared disocclusion from far off,
    past what the target may see in front (the far side of an object between two others)."""
    lay = deep_run["layout"]

    def sample_ranks(keys):
        _, ref, x = lay.unpack(keys)
        sampled = x != (1 << lay.x_bits) - 1               # not traced, nor unproven background
        views = np.broadcast_to(np.arange(len(ref))[:, None, None], ref.shape)
        return deep_run["ranks"][views, ref.astype(np.int64)][sampled]

    traced_run = sample_ranks(deep_run["keys"])
    assert len(traced_run) > 0 and np.all(traced_run < 2)
    # with --resolve fill they do serve (the input exercises the farther references)
    assert np.count_nonzero(sample_ranks(deep_run["fill_keys"]) >= 2) > 0


def test_traced_pixels_are_exact(deep_run):
    """A traced pixel shows what ECVIR's rasterizer shows there (deep is untextured)."""
    traced = deep_run["traced"]
    diff = np.abs(deep_run["trace"].astype(int) - deep_run["truth"]).max(-1)
    assert traced.sum() > 1000
    assert np.mean(diff[traced] <= 2) >= 0.99, np.mean(diff[traced] <= 2)


def test_traced_textured_pixels_sample_the_texture(ctx, small_display):
    """On a textured part a traced pixel samples the texture as the rasterizer does (its
    texture coordinates and mip level; glsl/common_hit_surface.glsl), not a reference's
    colour or the texture's mean. (Measured on the shipped materials scene: 99.8 % of
    3,923 traced pixels within 2/255 of ECVIR; with the texture's mean colour the traced
    floor showed flat grey where ECVIR shows its checker.)"""
    scene = load_scene(SCENES / "materials.toml")
    with Renderer(scene, small_display, ctx=ctx, free_space=True, **RIG) as r:
        truth = r.views(0, method="ecvir")
        views = r.views(0)
        traced = traced_mask(r)
    diff = np.abs(views.astype(int) - truth).max(-1)
    assert traced.sum() > 1000
    assert np.mean(diff[traced] <= 2) >= 0.99, np.mean(diff[traced] <= 2)


def test_trace_beats_the_row_fill_and_dibr(deep_run):
    truth = deep_run["truth"]
    new = [v for v in range(truth.shape[0]) if v not in deep_run["refs"]]
    fill = psnr_per_view(deep_run["fill"], truth)
    trace = psnr_per_view(deep_run["trace"], truth)
    dibr = psnr_per_view(deep_run["dibr"], truth)
    assert trace[new].mean() >= fill[new].mean() + 1.0, (trace[new], fill[new])
    assert trace.min() >= fill.min()
    assert trace[new].mean() >= dibr[new].mean() + 1.0, (trace[new], dibr[new])


def test_background_leaks_caught(deep_run):
    """With the free-space test, pixels that show the background where ECVIR shows a
    surface (background leaking into disocclusions) all but vanish when traced."""
    scene = deep_run["scene"]
    truth_bg = background_mask(deep_run["truth"], scene)
    leak_fill = np.sum(background_mask(deep_run["fill"], scene) & ~truth_bg)
    leak_trace = np.sum(background_mask(deep_run["trace"], scene) & ~truth_bg)
    assert leak_fill > 0
    assert leak_trace <= 0.5 * leak_fill, (leak_trace, leak_fill)


def test_geometry_next_to_the_cameras_is_traced(ctx, small_display, tmp_path):
    """A sphere just past the near plane, to one side: between the references it uncovers
    wide disocclusions that the row fill smears; traced, the views match ECVIR."""
    text = MINIMAL_SCENE.replace('''[[objects]]
primitive = "icosphere"''', '''[[objects]]
primitive = "icosphere"
translate = [0.9, 0.2, 3.6]
params = { radius = 0.35, subdivisions = 3 }
[objects.material]
diffuse = [0.2, 0.7, 0.3]

[[objects]]
primitive = "icosphere"''')
    scene = load_scene(write_scene(tmp_path, text))
    with Renderer(scene, small_display, ctx=ctx, resolve="fill", **RIG) as r:
        truth = r.views(0, method="ecvir")
        fill = psnr_per_view(r.views(0), truth)
        r.set_resolve("trace")
        trace = psnr_per_view(r.views(0), truth)
        stats = r.dense_stats()
    assert stats["traced"] > 0 and stats["untraced"] == 0
    assert trace.min() >= fill.min() + 1.0, (trace, fill)


def test_reference_views_are_not_traced(ctx, small_display, knot):
    """A view at a reference shows that reference's own rasterized pixels: nothing there
    is listed (every centre sits on its sample's centre), so both paths give it alike."""
    with Renderer(knot, small_display, ctx=ctx, resolve="fill", **RIG) as r:
        fill = r.views(0)
        r.set_resolve("trace")
        trace = r.views(0)
        traced = traced_mask(r)
        refs = list(r.rig.ref_views)
    assert traced.any()
    for v in refs:
        assert not traced[v].any()
        assert np.array_equal(fill[v], trace[v])


def test_bad_resolve_is_refused(ctx, small_display, knot):
    with pytest.raises(HrtglError, match="resolve 'exact': must be one of fill, trace"):
        Renderer(knot, small_display, ctx=ctx, resolve="exact", **RIG)


@pytest.mark.parametrize("panel_pass", ["fused", "two-pass"])
def test_a_panel_frame_traces_only_what_the_panel_shows(ctx, small_display, knot, panel_pass):
    """Large views for the panel (8 views of 256x192 on its 384x288 pixels): each view pixel
    covers about 7 subpixels, of 8 views, so the panel shows only some of the dense samples
    (5/8 here). A panel frame traces just those (and two-pass shades just those), and its
    panel is the one tracing and shading every pixel gives, bit for bit."""
    kw = dict(ctx=ctx, views=8, view_size=(256, 192), resolve="trace", panel_pass=panel_pass)
    with Renderer(knot, small_display, **kw) as shown, Renderer(knot, small_display, shown_only=False, **kw) as every:
        panel = shown.panel(0)
        traced_shown = shown.dense_stats()["traced"]
        assert np.array_equal(panel, every.panel(0))
        traced_every = every.dense_stats()["traced"]
        assert 0 < traced_shown < traced_every
        samples = shown.method_impl("hrt").shown_samples()
        mask = samples.read()
        assert 0.3 < mask.mean() < 0.8 and samples.count == mask.sum()
        # the evaluation path traces every pixel again
        shown.views(0)
        assert shown.dense_stats()["traced"] == traced_every


def test_a_two_pass_panel_frame_shades_only_the_blocks_that_show_a_surface(ctx, small_display, knot):
    """With --resolve trace, edges.comp flags the blocks of SURFACE_BLOCK shown-list entries
    where a pixel shows a surface or is traced; the two-pass shading shades those alone into
    a colour array cleared to the background. Every block holding a shown surface pixel is
    listed, some blocks are not, and the panel is the fused pass's, bit for bit, also with a
    background whose channels lie half-way between two 8-bit levels (the clear must round
    like the shader's store). The shown list holds each view row's pixels in order."""
    import dataclasses
    from hrtgl.stages.common import SURFACE_BLOCK
    scene = dataclasses.replace(knot, background=(12.5 / 255, 100.5 / 255, 200.5 / 255))
    kw = dict(ctx=ctx, views=8, view_size=(256, 192), resolve="trace")
    with Renderer(scene, small_display, panel_pass="two-pass", **kw) as two, \
            Renderer(scene, small_display, panel_pass="fused", **kw) as fused:
        panel = two.panel(0)
        assert np.array_equal(panel, fused.panel(0))
        impl = two.method_impl("hrt")
        samples, dense = impl.shown_samples(), impl.dense()
        entries = np.frombuffer(samples.list.read(), np.uint32)[1:1 + samples.count].astype(np.int64)
        listed = samples.surface_blocks()
        keys = dense.read_keys()[:, ::-1].ravel()          # rows bottom-up, like the entries
    w, h = 256, 192
    rows = entries // w
    assert np.all((np.diff(rows) != 0) | (np.diff(entries) > 0))   # in order along each row
    assert np.array_equal(np.sort(entries), np.unique(entries))
    layout = dense.layout
    surface = (keys[entries] >> (layout.ref_bits + layout.x_bits)) != layout.depth_max
    need = np.unique(np.flatnonzero(surface) // SURFACE_BLOCK)
    blocks = -(-samples.count // SURFACE_BLOCK)
    assert np.isin(need, listed).all()
    assert len(np.unique(listed)) == len(listed) and listed.max() < blocks
    assert 0 < len(listed) < 0.95 * blocks, (len(listed), blocks)


def test_list_dispatches_split_into_rows_give_the_same_frame(ctx, small_display, knot, monkeypatch):
    """GL guarantees only 65535 workgroups along a dispatch's x, fewer than a large trace
    list or shown list needs: the trace (sized on the GPU by resolve.comp's RESOLVE_SIZE
    step), edges.comp, the list shading and the hole fill's rows go in rows of at most
    MAX_GROUPS workgroups. With MAX_GROUPS = 3 every one of them takes several rows, and
    the frame is the same."""
    import hrtgl.stages.common as common
    kw = dict(ctx=ctx, views=8, view_size=(256, 192), resolve="trace", panel_pass="two-pass")
    with Renderer(knot, small_display, **kw) as r:
        panel, views = r.panel(0), r.views(0)
        traced = r.dense_stats()["traced"]
    assert traced > 3 * 64 * 2
    monkeypatch.setattr(common, "MAX_GROUPS", 3)
    with Renderer(knot, small_display, **kw) as r:
        assert np.array_equal(r.panel(0), panel)
        assert np.array_equal(r.views(0), views)
        assert r.dense_stats()["traced"] == traced


def test_past_the_trace_capacity_holes_take_a_neighbours_sample(ctx, small_display, monkeypatch):
    """A trace list held to 80,000 entries (in one attribute layer of 98 K), on the deep
    scene at 16 views and 2 references, which lists 117 K of its 786 K pixels: the listed
    pixels of the first dense rows (v * H + y) that fit are traced, every one of them, so
    those rows are what they are with no limit, whatever the order of the listing's
    atomics; past them the holes take the sample of a neighbour in the row (the nearer,
    or the farther across a depth step: holefill.comp HOLEFILL_OVERFLOW), so no dense pixel
    is left empty, and the views lie between the row fill's and the full trace's
    (measured at 12f70bd: 33.3, 59.4, 73.2 dB). Two renderers give
    the same views. The overflow pass is sized on the GPU (no count read back), here in
    rows of at most 5 workgroups (MAX_GROUPS: its 48 take 10)."""
    import hrtgl.methods.hrt as hrt
    import hrtgl.stages.common as common
    scene = load_scene(SCENES / "deep.toml")
    rig = dict(RIG, views=16, refs=2)
    h = rig["view_size"][1]
    with Renderer(scene, small_display, ctx=ctx, **rig) as r:
        truth = r.views(0, method="ecvir")
        whole = r.views(0)
        full = psnr_per_view(whole, truth).mean()
        listed = r.dense_stats()["traced"] - r.dense_stats()["grown"]   # (the second round lists more)
        r.set_resolve("fill")
        fill = psnr_per_view(r.views(0), truth).mean()
    monkeypatch.setattr(hrt, "trace_layers", lambda *args, **kw: 1)
    monkeypatch.setattr(hrt, "trace_list_capacity", lambda ctx: 80_000)
    monkeypatch.setattr(common, "MAX_GROUPS", 5)
    runs = []
    for _ in range(2):
        with Renderer(scene, small_display, ctx=ctx, **rig) as r:
            runs.append(r.views(0))
            stats = r.dense_stats()
            dense = r.method_impl("hrt").dense()
            keys, capacity = dense.read_keys(), dense.trace_list.capacity
            rows, counts = dense.trace_list.read_overflow()
    short = psnr_per_view(runs[0], truth).mean()
    # the rows chosen: the longest run of first rows whose listed pixels fit
    assert counts.sum() == listed == stats["traced"] + stats["untraced"]
    assert stats["traced"] == counts[:rows].sum() <= capacity < counts[:rows + 1].sum()
    assert stats["grown"] == 0   # (no second round past the capacity)
    assert stats["untraced"] > 0 and not (keys == 0xFFFFFFFF).any()
    assert np.array_equal(runs[0], runs[1])
    # those rows as with no limit (views' rows top-down: dense row v * H + y is image row H - 1 - y)
    for row in range(rows):
        v, y = divmod(row, h)
        assert np.array_equal(runs[0][v, h - 1 - y], whole[v, h - 1 - y]), row
    assert fill + 5.0 < short < full - 5.0, (fill, short, full)


def test_a_panel_frame_past_the_trace_capacity_is_reproducible(ctx, small_display, monkeypatch):
    """A panel frame lists only the pixels the panel shows (edges.comp over the shown list:
    deep at 16 views lists 46 K); held to 20,000 entries it traces the first rows' that fit,
    and two renderers give the same panel."""
    import hrtgl.methods.hrt as hrt
    monkeypatch.setattr(hrt, "trace_list_capacity", lambda ctx: 20_000)
    panels = []
    for _ in range(2):
        with Renderer(load_scene(SCENES / "deep.toml"), small_display, ctx=ctx, **dict(RIG, views=16, refs=2)) as r:
            panels.append(r.panel(0))
            stats = r.dense_stats()
            rows, counts = r.method_impl("hrt").dense().trace_list.read_overflow()
        assert stats["untraced"] > 0 and stats["traced"] == counts[:rows].sum() <= 20_000
    assert np.array_equal(panels[0], panels[1])


def test_the_trace_list_holds_no_more_than_a_storage_block_allows(ctx, small_display, monkeypatch):
    """The trace list is one storage block: at the seed rig TRACE_SHARE asks for 15 layers
    of 2048x768 (23.6 M pixels, 94 MB of 4-byte entries), within the 128 MiB a GL may cap a
    block at; a block of 64 MiB would stop the layers at 11 and the list at what it holds
    (16.8 M). On the GPU, with a block held
    to 50,000 entries (deep, 16 views, 2 references: 123 K listed): at most that many are
    traced (the first rows' that fit), the rest counted untraced, and one attribute layer
    past the references."""
    import hrtgl.methods.hrt as hrt
    from hrtgl.stages.resolve import ENTRY_BYTES, LIST_HEADER, trace_layers, trace_list_capacity
    limit = int(ctx.info["GL_MAX_SHADER_STORAGE_BLOCK_SIZE"])
    assert LIST_HEADER + ENTRY_BYTES * trace_list_capacity(ctx) <= limit
    seed = dict(views=100, view_size=(1024, 768), ref_size=(2048, 768), refs=4)
    assert trace_layers(**seed) == 15
    assert trace_layers(**seed, max_entries=((1 << 27) - LIST_HEADER) // ENTRY_BYTES) == 15
    assert trace_layers(**seed, max_entries=((1 << 26) - LIST_HEADER) // ENTRY_BYTES) == 11
    monkeypatch.setattr(hrt, "trace_list_capacity", lambda ctx: 50_000)
    with Renderer(load_scene(SCENES / "deep.toml"), small_display, ctx=ctx, **dict(RIG, views=16, refs=2)) as r:
        r.views(0)
        stats = r.dense_stats()
        dense = r.method_impl("hrt").dense()
        assert dense.trace_list.capacity == 50_000
        assert r.method_impl("hrt").trace_layers() == 1
    assert 50_000 - 256 < stats["traced"] <= 50_000 and stats["untraced"] > 0   # (a row holds 256 pixels)


def test_the_shown_mask_is_the_panel_map_read_backwards(ctx, small_display, knot):
    """Every subpixel's (view, source pixel) by the numpy view map is marked, and nothing else."""
    views, (w, h) = 8, (200, 150)
    with Renderer(knot, small_display, ctx=ctx, views=views, view_size=(w, h)) as r:
        mask = r.method_impl("hrt").shown_samples().read()          # (N, H, W), rows bottom-up
    pw, ph = small_display.size
    vm = small_display.view_map(views)                                # (rows from the top, 3 * width)
    k = np.arange(3 * pw)
    sx = np.floor((k // 3 + (k % 3 + 0.5) / 3.0) * w / pw).astype(int)
    y_window = ph - 1 - np.arange(ph)                                 # panel row from the top -> window y
    sy = np.floor((y_window + 0.5) * h / ph).astype(int)
    want = np.zeros_like(mask)
    want[vm, np.broadcast_to(sy[:, None], vm.shape), np.broadcast_to(sx[None, :], vm.shape)] = True
    assert np.array_equal(mask, want)


def test_reference_edge_flags_match_the_test_they_stand_for(ctx, small_display):
    """refedges.comp flags each reference pixel whose left / right neighbour is not one
    surface with it (one drawn and one not, depths apart, two materials, a crease), for
    edges.comp; the flags equal that test made in numpy on the decoded attributes, but
    within float rounding of its two thresholds."""
    from hrtgl.stages.common import EDGE_LEFT_BIT, EDGE_RIGHT_BIT, RESAMPLE_SAME_SURFACE, read_layers
    from hrtgl.stages.gbuffer import decode_attributes
    from hrtgl.stages.resolve import CREASE_COS

    scene = load_scene(SCENES / "materials.toml")   # creases, several materials, background
    with Renderer(scene, small_display, ctx=ctx, resolve="trace", **RIG) as r:
        r.views(0)
        att = read_layers(r.method_impl("hrt").gbuffers().attributes, np.uint32, 4)[:r.rig.refs]
        decoded = decode_attributes(att, r.geometry.material_records)
    flags_left, flags_right = (att[..., 2] & EDGE_LEFT_BIT) != 0, (att[..., 2] & EDGE_RIGHT_BIT) != 0
    material, normal = decoded["material"], decoded["normal"]
    z = decoded["view_z"].astype(np.float64)
    a, b = np.s_[..., :-1], np.s_[..., 1:]        # each pixel and its right neighbour
    drawn = z > 0
    za, zb = z[a], z[b]
    both = drawn[a] & drawn[b]
    cos = np.sum(normal[..., :-1, :] * normal[..., 1:, :], axis=-1)
    # the depth step as the flagging pixel sees it: A's flag for its right neighbour, B's for its left
    for flags, apart, name in ((flags_right[a], np.abs(za - zb) - RESAMPLE_SAME_SURFACE * za, "right"),
                               (flags_left[b], np.abs(za - zb) - RESAMPLE_SAME_SURFACE * zb, "left")):
        expect = (drawn[a] != drawn[b]) | (both & ((apart > 0) | (material[a] != material[b]) | (cos < CREASE_COS)))
        close = both & ((np.abs(apart) < 1e-5 * za) | (np.abs(cos - CREASE_COS) < 1e-5))
        wrong = (flags.astype(bool) != expect) & ~close
        assert not wrong.any(), (name, int(wrong.sum()))
        assert expect.sum() > 100 and (~expect).sum() > 100
    # no pixel flags a neighbour past its row's end
    assert not flags_left[..., 0].any() and not flags_right[..., -1].any()


def test_past_the_free_space_lists_capacity_every_pixel_is_tested(ctx, small_display, monkeypatch):
    """freespace.comp lists the octets (8 pixels) its test must visit, up to what the GL's
    storage-block size allows; where more are marked, the test runs over every pixel
    instead (FREE_SPACE_ALL, dispatched only then, sized on the GPU): the same views and
    the same traced count as with room for all of them."""
    import hrtgl.stages.dense as dense_mod
    scene = load_scene(SCENES / "deep.toml")
    with Renderer(scene, small_display, ctx=ctx, **RIG) as r:
        roomy = r.views(0)
        roomy_stats = r.dense_stats()
        dense = r.method_impl("hrt").dense()
        marked = int(np.frombuffer(dense.free_octets.read(size=4), np.uint32)[0])
    assert marked > 100       # the input lists enough octets for the capacity below to cut
    monkeypatch.setattr(dense_mod, "free_octet_capacity", lambda ctx: 10)
    with Renderer(scene, small_display, ctx=ctx, **RIG) as r:
        short = r.views(0)
        dense = r.method_impl("hrt").dense()
        assert dense.free_capacity == 10
        assert int(np.frombuffer(dense.free_octets.read(size=4), np.uint32)[0]) == marked
        np.testing.assert_array_equal(short, roomy)
        assert r.dense_stats() == roomy_stats


def test_cover_rectangles_hold_every_surface_point(ctx, small_display):
    """The free-space test proves background outside the cover rectangles without a walk
    (geometry.cover_rects): every point of every triangle, at every frame of the turntable,
    projects into one of its view's rectangles, and on deep (thin poles, a ring, boxes
    before a wall) the rectangles leave a third of the background outside them (measured:
    half of it, over the 8 views of frame 0)."""
    from hrtgl.stages.common import COVER_BOXES
    from hrtgl.stages.geometry import cover_tree
    scene = load_scene(SCENES / "deep.toml")
    rng = np.random.default_rng(5)
    outside = []
    with Renderer(scene, small_display, ctx=ctx, **RIG) as r:
        geometry, cams = r.geometry, r.cams
        w, h = RIG["view_size"]
        background = background_mask(r.views(0, method="ecvir"), scene)[:, ::-1]   # rows bottom-up
        for frame in (0, 7):
            rects = geometry.cover_rects(cams, frame)
            assert rects.shape == (RIG["views"], COVER_BOXES, 4)
            points = []
            for obj, mesh in zip(scene.objects, geometry.meshes):
                tri = mesh.positions.astype(np.float64)[mesh.indices.astype(np.int64)]
                # each level of the mesh's cover tree holds its triangles
                lo, hi, children = cover_tree(mesh)
                leaves = children[:, 0] < 0
                held = ((tri[:, None] >= lo[leaves][None, :, None] - 1e-12)
                        & (tri[:, None] <= hi[leaves][None, :, None] + 1e-12)).all(-1).all(-1)
                assert held.any(axis=1).all()
                inner = ~leaves
                kids = children[inner]
                assert (lo[kids].min(axis=1) >= lo[inner] - 1e-9).all() and (hi[kids].max(axis=1) <= hi[inner] + 1e-9).all()
                bary = rng.dirichlet(np.ones(3), size=(len(tri), 8))            # 8 points a triangle
                pts = np.einsum("tkc,tcd->tkd", bary, tri).reshape(-1, 3)
                pts = np.r_[pts, tri.reshape(-1, 3)]                              # and the vertices
                m = scene.object_matrix(obj, frame)
                points.append(pts @ m[:3, :3].T + m[:3, 3])
            points = np.concatenate(points)
            for v in range(RIG["views"]):
                px, depth = cams.project(v, points)
                x, y = np.floor(px[:, 0]).astype(int), np.floor(px[:, 1]).astype(int)
                shown = (depth > cams.camera.near) & (x >= 0) & (x < w) & (y >= 0) & (y < h)
                x, y = x[shown], y[shown]
                r4 = rects[v]
                held = ((x[:, None] >= r4[:, 0]) & (x[:, None] <= r4[:, 2])
                        & (y[:, None] >= r4[:, 1]) & (y[:, None] <= r4[:, 3])).any(axis=1)
                assert held.all(), (frame, v, int((~held).sum()))
                if frame == 0:
                    covered = np.zeros((h, w), bool)
                    for x0, y0, x1, y1 in r4:
                        covered[y0:y1 + 1, x0:x1 + 1] = True
                    assert not (covered < ~background[v]).any()   # (what the views show is covered)
                    outside.append((background[v] & ~covered).sum() / background[v].sum())
        assert np.mean(outside) > 1 / 3, outside


def test_more_objects_than_cover_boxes_cover_each_view_whole(ctx, small_display, tmp_path):
    """A scene of more objects than COVER_BOXES gets no cover (each view whole: the walk
    tests every background sample, as before the cover), and renders: not refused."""
    from hrtgl.stages.common import COVER_BOXES
    spheres = "".join(f"""
[[objects]]
primitive = "icosphere"
translate = [{-1.6 + 0.1 * k:.2f}, {0.3 * (k % 3) - 0.3:.2f}, {-0.05 * k:.2f}]
params = {{ radius = 0.06, subdivisions = 1 }}
""" for k in range(COVER_BOXES + 1))
    text = MINIMAL_SCENE.split("[[objects]]")[0] + spheres
    scene = load_scene(write_scene(tmp_path, text))
    assert len(scene.objects) == COVER_BOXES + 1
    with Renderer(scene, small_display, ctx=ctx, **RIG) as r:
        w, h = RIG["view_size"]
        rects = r.geometry.cover_rects(r.cams, 0)
        assert (rects == np.array([0, 0, w - 1, h - 1])).all()
        views = r.views(0)
        truth = r.views(0, method="ecvir")
    assert psnr_per_view(views, truth).min() > 36.0


def test_the_cover_rectangles_change_no_view_and_spare_rays(ctx, small_display, monkeypatch):
    """Background proven by the cover rectangles is background the walk would have proven
    or the trace found: deep's views are bit-identical with each view wholly covered (the
    walk everywhere), and fewer pixels are traced. (Background alone: the other reference's
    fills, verified where the cover holds them, add the same rays to both.)"""
    from hrtgl.stages import dense as dense_stage
    from hrtgl.stages.geometry import SceneGeometry
    monkeypatch.setattr(dense_stage, "VERIFY_FILLS", False)
    scene = load_scene(SCENES / "deep.toml")
    out = {}
    for name in ("cover", "whole"):
        if name == "whole":
            monkeypatch.setattr(SceneGeometry, "cover_rects", lambda self, cams, frame, boxes=None: None)
        with Renderer(scene, small_display, ctx=ctx, **RIG) as r:
            out[name] = (r.views(0), r.dense_stats())
    np.testing.assert_array_equal(out["cover"][0], out["whole"][0])
    assert out["cover"][1]["traced"] < 0.9 * out["whole"][1]["traced"], (out["cover"][1], out["whole"][1])


def test_with_trace_the_hole_fill_leaves_links_in_holes_alone(ctx, small_display, monkeypatch):
    """edges.comp reads no link: it may not, because with --resolve trace the hole fill
    (holefill.comp) leaves a link (the other references' sample) only where it left the
    key empty, a hole to trace; everywhere else it clears the link. Checked as edges.comp
    would read them, on the deep scene (disocclusions, and samples the other references
    fill in)."""
    from hrtgl.stages.dense import EMPTY_KEY
    from hrtgl.stages.resolve import TraceResolve
    seen = {}
    list_edges = TraceResolve.list_edges

    def spy(self, gbuffers, dense, cams, boxes):
        seen["keys"], seen["links"] = dense.read_keys().copy(), dense.read_links().copy()
        return list_edges(self, gbuffers, dense, cams, boxes)

    monkeypatch.setattr(TraceResolve, "list_edges", spy)
    with Renderer(load_scene(SCENES / "deep.toml"), small_display, ctx=ctx, free_space=True, **RIG) as r:
        r.views(0)
    keys, links = seen["keys"], seen["links"]
    assert (keys == EMPTY_KEY).any() and (links != 0).any()   # holes, some with another reference's sample
    assert not ((links != 0) & (keys != EMPTY_KEY)).any()


def test_what_no_reference_had_in_its_frame_is_traced(ctx):
    """A sphere 3 cm from the eye with the ZPP at 1 m (sweeps.depth_range_scene), at a 20 degree
    viewing angle: between two references it moves by more than their guard band, so neither has
    it in its frame, and their samples of the box behind it land where the views between them
    show the sphere. The box over it (geometry.cover_boxes) is listed for those views
    (resolve.unseen_boxes), not for the references' own, and the pixels whose ray meets it in
    front of their sample are traced: every view within 36 dB of ECVIR (19.4 dB in the worst
    view without; tools/failure_sweeps.py). The shipped knot lists no box at all."""
    from hrtgl import sweeps
    from hrtgl.stages.resolve import unseen_boxes
    with Renderer(sweeps.depth_range_scene(), sweeps.sweep_display(), ctx=ctx, views=16, view_size=(256, 192)) as r:
        r.set_rig(viewing_angle=20.0)
        listed = unseen_boxes(r.cams, r.geometry.cover_boxes(r.cams, 0))[:, 0, 0]
        assert (listed[list(r.rig.ref_views)] == 0).all()
        assert listed[7] > 0 and listed[8] > 0, listed
        truth = r.views(0, method="ecvir")
        views = r.views(0)
        traced = traced_mask(r)
    assert psnr_per_view(views, truth).min() > 36.0, psnr_per_view(views, truth)
    assert traced[7].sum() > 0 and traced[8].sum() > 0
    with Renderer(load_scene(SCENES / "knot.toml"), sweeps.sweep_display(), ctx=ctx, views=16, view_size=(256, 192)) as r:
        assert (unseen_boxes(r.cams, r.geometry.cover_boxes(r.cams, 0))[:, 0, 0] == 0).all()


@pytest.mark.parametrize("angle, views", [(150.0, range(16)), (120.0, [8])])
def test_a_pole_beside_the_cameras_is_traced_where_no_reference_vouches(ctx, angle, views):
    """deep.toml's pole beside the cameras, at wide viewing angles: the references see
    nothing in some rows (150 degrees), or one sees the pole from behind while the other has
    it outside its frame, so that the background beside its side that faces the target passes
    the free-space test with the nearer reference alone (120 degrees, view 8). Traced, those
    views are within 36 dB of ECVIR (before: 24.9 dB in views 7 and 8 at 150 degrees, 23.4 in
    view 8 at 120; view 7 there is still off in a column beside the pole: reliability.md)."""
    from hrtgl import sweeps
    with Renderer(load_scene(SCENES / "deep.toml"), sweeps.sweep_display(), ctx=ctx, views=16, view_size=(256, 192)) as r:
        r.set_rig(viewing_angle=angle)
        p = psnr_per_view(r.views(0), r.views(0, method="ecvir"))
    assert p[list(views)].min() > 36.0, p


def views_without_and_with(ctx, monkeypatch, module, flag, scene, display, angle=None, check=None, **rig):
    """HRT with ``module.flag`` False, then True (read as the stages are made): per-view PSNR
    against ECVIR and dense_stats, each keyed by the flag; ``angle``: the viewing angle set
    first; ``check(renderer, flag)``: called on each renderer before it renders."""
    psnr, stats = {}, {}
    for on in (False, True):
        monkeypatch.setattr(module, flag, on)
        with Renderer(scene, display, ctx=ctx, **rig) as r:
            if angle is not None:
                r.set_rig(viewing_angle=angle)
            if check is not None:
                check(r, on)
            if not psnr:
                truth = r.views(0, method="ecvir")
            psnr[on] = psnr_per_view(r.views(0), truth)
            stats[on] = r.dense_stats()
    return psnr, stats


def test_the_other_references_fills_are_verified(ctx, monkeypatch):
    """The knot at 170 degrees: between references 5 and 10, view 8 shows in patches inside
    the knot a surface that reference 5 saw behind a part of the tube, where reference 10 (the
    nearer) saw nothing: neither saw that part of the tube, which the target sees. The other
    reference's fills of the nearer one's disocclusions are verified over the stretch of the
    ray in front of them (stages/dense.py VERIFY_FILLS), and those the pair cannot prove
    are traced: views 6-9 from 30.8 / 26.0 / 25.3 / 27.1 dB to 46.9 / 36.4 / 47.5 / 52.4
    (measured), with more pixels traced."""
    from hrtgl import sweeps
    from hrtgl.stages import dense as dense_stage
    psnr, stats = views_without_and_with(ctx, monkeypatch, dense_stage, "VERIFY_FILLS", load_scene(SCENES / "knot.toml"),
                                         sweeps.sweep_display(), angle=170.0, views=16, view_size=(256, 192))
    assert psnr[False][8] < 30.0, psnr[False]
    assert psnr[True][6:10].min() > 35.0, psnr[True]
    assert (psnr[True] >= psnr[False] - 0.05).all(), (psnr[False], psnr[True])
    assert stats[True]["traced"] > stats[False]["traced"]


def test_a_traced_surface_in_front_of_a_warped_neighbour_traces_it_too(ctx, monkeypatch):
    """Deep at 24 views of 320x240 (seed-8k): at the edge of a pole the warped samples fell a
    pixel short, and the pixel beside the pole's traced ones kept the wall behind it. The
    trace's second round (stages/resolve.py TRACE_GROW, resolve_grow.comp) traces a warped
    surface sample beside a traced hit in front of it: the worst view 56.85 -> 71.43 dB
    against ECVIR (measured), 152 more pixels traced, none listed and left untraced."""
    from hrtgl.stages import resolve
    psnr, stats = views_without_and_with(ctx, monkeypatch, resolve, "TRACE_GROW", load_scene(SCENES / "deep.toml"),
                                         load_display("seed-8k"), views=24, view_size=(320, 240))
    assert psnr[False].min() < 60.0, psnr[False]
    assert psnr[True].min() > 68.0, psnr[True]
    assert (psnr[True] >= psnr[False] - 0.05).all(), (psnr[False], psnr[True])
    assert 0 < stats[True]["traced"] - stats[False]["traced"] < 1000, stats
    assert stats[True]["untraced"] == stats[False]["untraced"] == 0, stats


def test_background_beside_a_traced_hit_in_front_of_it_is_traced_too(ctx, monkeypatch):
    """Deep at 120 degrees (16 views of 256x192, the failure sweeps' rig): in view 7 a pole
    that no reference put in the dense view shows the sky in a column beside its traced
    pixels, where the pair's depth proved the rays free. The trace's second round
    (resolve_grow.comp) takes a warped background sample beside a traced hit as it takes a
    surface one: view 7 below 34 dB without the second round, 32.80 with it taking surface
    samples alone, 56.4 with background samples too (measured), the worst view 44.67 dB,
    113 more rays than surface samples alone."""
    from hrtgl import sweeps
    from hrtgl.stages import resolve
    psnr, stats = views_without_and_with(ctx, monkeypatch, resolve, "TRACE_GROW", load_scene(SCENES / "deep.toml"),
                                         sweeps.sweep_display(), angle=120.0, views=16, view_size=(256, 192))
    assert psnr[False][7] < 34.0, psnr[False]
    assert psnr[True][7] > 50.0 and psnr[True].min() > 42.0, psnr[True]
    assert (psnr[True] >= psnr[False] - 0.05).all(), (psnr[False], psnr[True])
    assert 0 < stats[True]["grown"] < 1000, stats


def test_far_views_walk_the_nearer_references_surface_samples(ctx, monkeypatch):
    """The knot at 170 degrees: in the views two from their nearer reference, that reference
    saw the far side of the tube where the target sees its near side in front of it, which
    neither reference of the pair saw. Walked over the stretch of the ray in front of them
    (stages/dense.py WALK_SURFACES), those samples are withdrawn and traced: views 3 / 7 / 11
    / 12 from 37.8 / 36.4 / 33.6 / 29.9 dB to 55.2 / 55.3 / 51.7 / 51.0 (measured), no view
    worse, more pixels traced."""
    from hrtgl import sweeps
    from hrtgl.stages import dense as dense_stage
    walks = {}

    def walks_here(r, on):
        walks[on] = r.method_impl("hrt").dense().walks_surfaces(r.cams)
    psnr, stats = views_without_and_with(ctx, monkeypatch, dense_stage, "WALK_SURFACES", load_scene(SCENES / "knot.toml"),
                                         sweeps.sweep_display(), angle=170.0, check=walks_here, views=16, view_size=(256, 192))
    assert walks == {False: False, True: True}
    far = [3, 7, 11, 12]
    assert psnr[False][far].max() < 40.0 and psnr[False][12] < 32.0, psnr[False]
    assert psnr[True][far].min() > 48.0, psnr[True]
    assert (psnr[True] >= psnr[False] - 0.05).all(), (psnr[False], psnr[True])
    assert stats[True]["traced"] > stats[False]["traced"]


def test_background_on_a_pixel_centre_beside_a_silhouette_is_traced(ctx):
    """The knot at 30 degrees (16 views of 256x192, the failure sweeps' rig): the background
    moves exactly 12 pixels from view to view, so every background sample lands on a target
    pixel's centre. That is no reason to trust it beside a silhouette (edges.comp): the target's
    ray and the reference's meet only at infinity, and the target's may cross a sliver of the
    tube that the reference's passed beside, as the rasterizer shows. Listed like any other
    background beside a surface, they are traced: every new view above 60 dB against ECVIR (before:
    47.3-62.5 dB, a few pixels per view shown as background where ECVIR shows the tube, up to
    159 levels off), none shown as background where ECVIR shows a surface."""
    from hrtgl import sweeps
    scene = load_scene(SCENES / "knot.toml")
    with Renderer(scene, sweeps.sweep_display(), ctx=ctx, views=16, view_size=(256, 192)) as r:
        r.set_rig(viewing_angle=30.0)
        shift = r.rig.spacing * r.rig.view_size[0] / r.cams.zpp_width   # the background's, per view
        assert abs(shift - round(shift)) < 1e-6, shift
        truth = r.views(0, method="ecvir")
        views = r.views(0)
        refs = list(r.rig.ref_views)
    new = np.setdiff1d(np.arange(16), refs)
    p = psnr_per_view(views, truth)
    assert p[new].min() > 60.0, p
    off = np.abs(views.astype(int) - truth.astype(int)).max(axis=-1) > 16
    assert not (off & background_mask(views, scene) & ~background_mask(truth, scene)).any()


def test_a_zero_viewing_angle_traces_nothing(ctx):
    """At a viewing angle of 0 every view has the references' camera: each target pixel's ray
    is a reference pixel's own, so each sample, background too, is what the reference
    rasterized there and nothing is traced (before the centre test spared background from
    the reference's camera rather than its view alone: 4,728 pixels traced on the knot)."""
    from hrtgl import sweeps
    with Renderer(load_scene(SCENES / "knot.toml"), sweeps.sweep_display(), ctx=ctx, views=16, view_size=(256, 192)) as r:
        r.set_rig(viewing_angle=0.0)
        views = r.views(0)
        stats = r.dense_stats()
        ref = r.rig.ref_views[0]
    assert stats["traced"] == 0, stats
    assert (views == views[ref]).all()   # every view the references' picture


@pytest.mark.parametrize("angle", [5.0, 20.0, 120.0, 170.0])
def test_the_pairs_reach_is_the_farthest_over_the_row(ctx, angle):
    """resolve.pair_reach takes the least of the pair's larger frame exit at three points
    of the row (its ends and where the two cross, between columns): as far as over every
    column, or a little farther (never nearer: a box it leaves out no column's ray needs)."""
    from hrtgl import sweeps
    from hrtgl.stages.resolve import frame_exit, pair_reach
    with Renderer(sweeps.depth_range_scene(), sweeps.sweep_display(), ctx=ctx, views=16, view_size=(256, 192)) as r:
        r.set_rig(viewing_angle=angle)
        cams = r.cams
        d_pair, reach, reach_near = pair_reach(cams)
    w = cams.rig.view_size[0]
    x = np.arange(w, dtype=np.float64)
    t = np.maximum(frame_exit(x, d_pair[:, :1], w, cams.guard), frame_exit(x, d_pair[:, 1:], w, cams.guard))
    with np.errstate(divide="ignore"):
        every = np.where(t > 0.0, cams.rig.zero_parallax / t, np.inf).max(axis=1)
    assert (reach >= every).all()
    np.testing.assert_allclose(reach, every, rtol=1e-2)
    with np.errstate(divide="ignore"):
        t = frame_exit(x, d_pair[:, :1], w, cams.guard)
        np.testing.assert_allclose(reach_near, np.where(t > 0.0, cams.rig.zero_parallax / t, np.inf).max(axis=1), rtol=1e-9)
    assert (reach_near >= reach).all()
