"""The rasterizer's coverage rule, which traced pixel rays follow near an edge
(glsl/common_bvh.glsl raster_covers): corners snapped to a 1/SUBPIXEL-pixel grid, a centre
on a left edge covered and on a right edge not, a centre on a horizontal edge covered when
the triangle lies above it (window y up). Measured here on the context's own rasterizer, so
a GL whose rule differs fails this test rather than the tracer drifting from ECVIR."""
import math

import numpy as np
import moderngl
import pytest

from hrtgl.stages.trace import FLAT_EDGE_COVERS_ABOVE, SUBPIXEL

SIZE = 32


@pytest.fixture(scope="module")
def raster(ctx):
    fbo = ctx.simple_framebuffer((SIZE, SIZE))
    prog = ctx.program(
        vertex_shader="#version 430\nin vec2 p;\nvoid main() { gl_Position = vec4(p / 16.0 - 1.0, 0.0, 1.0); }",
        fragment_shader="#version 430\nout vec4 c;\nvoid main() { c = vec4(1.0); }")

    def covers(points, at):
        """Does the triangle (window coordinates) cover pixel ``at`` = (x, y), window y up?"""
        vbo = ctx.buffer(np.array(points, "f4").tobytes())
        vao = ctx.vertex_array(prog, [(vbo, "2f", "p")])
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        vao.render(moderngl.TRIANGLES)
        img = np.frombuffer(fbo.read(components=1), np.uint8).reshape(SIZE, SIZE)   # row 0: y = 0
        vao.release()
        vbo.release()
        return bool(img[at[1], at[0]])
    yield covers
    prog.release()
    fbo.release()


def test_vertices_snap_to_the_grid_the_tracer_assumes(raster):
    half = 0.5 / SUBPIXEL
    # a left edge at x = 10.5 + d: the centre of pixel 10 (x = 10.5) is covered while d
    # rounds to 0 on the grid, and not beyond
    left = lambda x: [(x, 0.0), (x + 8.0, 16.0), (x, 32.0)]
    assert raster(left(10.5 + 0.9 * half), (10, 16))
    assert not raster(left(10.5 + 1.1 * half), (10, 16))
    assert raster(left(10.5 - 1.1 * half), (10, 16))


def test_ties_go_to_left_edges_and_to_horizontal_edges_below_the_triangle(raster):
    assert raster([(10.5, 0.0), (18.5, 16.0), (10.5, 32.0)], (10, 16))        # left edge on the centre
    assert not raster([(10.5, 0.0), (10.5, 32.0), (2.5, 16.0)], (10, 16))     # right edge on it
    above = raster([(0.0, 10.5), (32.0, 10.5), (16.0, 18.5)], (16, 10))      # the triangle above the edge
    below = raster([(0.0, 10.5), (16.0, 2.5), (32.0, 10.5)], (16, 10))       # ... below it
    assert above != below
    assert above == bool(FLAT_EDGE_COVERS_ABOVE)


EDGE_SCENE = """
background = [0.0, 0.0, 0.0]
[camera]
position = [0.0, 0.0, 0.0]
target = [0.0, 0.0, -1.0]
fov_y = 40.0
near = 0.5
far = 50.0
[rig]
views = 2
refs = 2
view_size = [64, 48]
zero_parallax = 5.0
viewing_angle = 0.0
[[lights]]
position = [0.0, 2.0, 2.0]
ambient = 0.3
[[objects]]
primitive = "box"
params = {{ extents = [{w}, 4.0, 0.5] }}
translate = [{cx}, 0.0, -5.25]
[objects.material]
diffuse = [0.9, 0.6, 0.3]
"""


@pytest.mark.parametrize("side", ["right", "left"])
def test_a_traced_edge_through_pixel_centres_covers_what_the_rasterizer_covers(ctx, tmp_path, small_display, side):
    """A box whose right (left) face lies on the centres of one pixel column, at the
    zero-parallax distance with no baseline: the rasterizer leaves that column out (keeps
    it), and so must BRT's rays, which meet the face's edge there exactly (a ray test alone
    hit both, as on deep's wall, where one such column was half of a view's error)."""
    from hrtgl.renderer import Renderer
    from hrtgl.scene import load_scene
    w, h, zp, k = 64, 48, 5.0, 40
    half_w = zp * math.tan(math.radians(20.0)) * w / h
    edge = -half_w + (k + 0.5) / w * 2.0 * half_w         # the centres of column k, at depth zp
    x0, x1 = (edge - 3.0, edge) if side == "right" else (edge, edge + 3.0)
    path = tmp_path / "edge.toml"
    path.write_text(EDGE_SCENE.format(w=repr(x1 - x0), cx=repr(0.5 * (x0 + x1))))
    scene = load_scene(path)
    with Renderer(scene, small_display, method="brt", ctx=ctx) as r:
        traced = r.views(0)[0]
        truth = r.views(0, method="ecvir")[0]
    column = truth[:, k].max(axis=-1) > 0
    assert column[h // 4: 3 * h // 4].all() == (side == "left")        # the rasterizer's decision
    assert np.array_equal(traced[:, k], truth[:, k])


FAN_SCENE = EDGE_SCENE.split("[[objects]]")[0] + """[[objects]]
mesh = "fan.obj"
[objects.material]
diffuse = [0.9, 0.6, 0.3]
"""


@pytest.mark.parametrize("turn", [0.0, 0.3])
def test_a_traced_fan_vertex_on_a_pixel_centre_covers_what_the_rasterizer_covers(ctx, tmp_path, small_display, turn):
    """Eight triangles around a vertex that lies on a pixel centre: that centre's ray meets
    all eight within TIE_NEAR of an edge, more than the tracer keeps pending at once
    (TIE_PENDING), so it is traced again for the ones behind; the rasterizer covers the
    centre with one of them, and so must BRT."""
    from hrtgl.renderer import Renderer
    from hrtgl.scene import load_scene
    from hrtgl.stages.trace import TIE_PENDING
    w, h, zp, k, j = 64, 48, 5.0, 40, 20                    # the vertex on pixel (k, j), window y up
    half_h = zp * math.tan(math.radians(20.0))
    half_w = half_h * w / h
    px = 2.0 * half_w / w
    centre = (-half_w + (k + 0.5) * px, -half_h + (j + 0.5) * px)
    fan = 8
    assert fan > TIE_PENDING
    lines = [f"v {centre[0]!r} {centre[1]!r} {-zp!r}"]
    for i in range(fan):
        a = turn + 2.0 * math.pi * i / fan
        lines.append(f"v {centre[0] + 2.5 * px * math.cos(a)!r} {centre[1] + 2.5 * px * math.sin(a)!r} {-zp!r}")
    lines += [f"f 1 {2 + i} {2 + (i + 1) % fan}" for i in range(fan)]    # counter-clockwise from the camera
    (tmp_path / "fan.obj").write_text("\n".join(lines) + "\n")
    path = tmp_path / "fan.toml"
    path.write_text(FAN_SCENE)
    scene = load_scene(path)
    with Renderer(scene, small_display, method="brt", ctx=ctx) as r:
        traced = r.views(0)[0].max(axis=-1) > 0
        truth = r.views(0, method="ecvir")[0].max(axis=-1) > 0
    assert truth[h - 1 - j, k]                                # the rasterizer covers the vertex's centre
    assert np.array_equal(traced, truth)
