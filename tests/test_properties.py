"""Property tests (hypothesis): the scene and display loaders meet hundreds of random
valid and invalid values and answer only with HrtglError or a valid object (whose
camera array, meshes and visibility check then work without any other exception);
the camera math keeps its invariants (ZPP points project identically, the disparity
formula, symmetric offsets, Eq. 2) over random cameras and rigs. No GL here."""
from __future__ import annotations

import atexit
import copy
import json
import math
import os
import shutil
import tempfile
import tomllib
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, assume, given, settings, strategies as st

from hrtgl.cameras import CameraArray, check_in_view
from hrtgl.rig import MAX_TEXTURE_BYTES, Rig, angle_from_spacing, reference_indices, resolve_rig, spacing_from_angle
from hrtgl.display import load_display
from hrtgl.errors import HrtglError
from hrtgl.meshes import build_mesh
from hrtgl.scene import PRIMITIVES, Camera, Scene, load_scene, primitive_triangles

WORK = Path(tempfile.mkdtemp(prefix="hrtgl-props-"))
atexit.register(shutil.rmtree, WORK, True)
# Reproducible in the suite (derandomize); HRTGL_EXPLORE=K runs K times as many random examples.
EXPLORE = int(os.environ.get("HRTGL_EXPLORE", "0"))
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None,
                derandomize=not EXPLORE)


def examples(n: int) -> int:
    return n * max(EXPLORE, 1)

# ------------------------------------------------------------------ TOML text from a dict


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        text = repr(v)
        return text if any(c in text for c in ".e") else text + ".0"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(d: dict) -> str:
    """Every top-level key as `key = value` (tables as inline tables): valid TOML that
    tomllib reads back as the same dict."""
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in d.items())


BASE_SCENE = {
    "name": "prop",
    "background": [0.1, 0.1, 0.1],
    "camera": {"position": [0.0, 0.5, 6.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
               "fov_y": 35.0, "near": 0.5, "far": 50.0},
    "rig": {"views": 8, "refs": 2, "viewing_angle": 20.0},
    "lights": [{"position": [3.0, 4.0, 5.0], "color": [1.0, 1.0, 1.0], "ambient": 0.1}],
    "objects": [{"primitive": "icosphere", "params": {"radius": 1.0, "subdivisions": 1},
                 "translate": [0.0, 0.0, 0.0], "scale": 1.0,
                 "material": {"diffuse": [0.8, 0.5, 0.2], "specular": [0.5, 0.5, 0.5], "shininess": 16.0}}],
    "animation": {"frames": 4, "turntable_degrees_per_frame": 1.0},
}

SCENE_PATHS = (
    [("name",), ("background",), ("bogus",), ("camera",), ("rig",), ("lights",), ("objects",), ("animation",)]
    + [("camera", k) for k in ("position", "target", "up", "fov_y", "near", "far", "fov")]
    + [("rig", k) for k in ("views", "refs", "zero_parallax", "viewing_angle", "spacing", "view_size", "count")]
    + [("lights", 0, k) for k in ("position", "color", "ambient", "intensity")]
    + [("objects", 0, k) for k in ("primitive", "mesh", "params", "translate", "rotate", "scale", "animated",
                                   "name", "material", "colour")]
    + [("objects", 0, "params", k) for k in sorted({k for spec in PRIMITIVES.values() for k in spec})]
    + [("objects", 0, "material", k) for k in ("diffuse", "specular", "shininess", "gloss")]
    + [("animation", k) for k in ("frames", "turntable_degrees_per_frame", "axis", "center", "speed")]
)

EDGE_FLOATS = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, 5e-324, 1e-8, 1e-3, 179.999, 180.0, 1e4, 1e5, 1e15, 1e16,
               1e300, -1e300, math.nan, math.inf, -math.inf, 2048.0, 16.0]
EDGE_INTS = [0, 1, 2, 3, 7, 8, 16, 64, 65, 2048, 2049, 16384, -1, 2**63 - 1, -2**63]

numbers = st.one_of(st.sampled_from(EDGE_FLOATS), st.sampled_from(EDGE_INTS),
                    st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**63, 2**63 - 1))
values = st.one_of(
    numbers,
    st.booleans(),
    st.sampled_from(sorted(PRIMITIVES) + ["teapot", "", "m.obj", "missing.ply"]),
    st.text(max_size=6),
    st.lists(numbers, max_size=4),
    st.lists(st.sampled_from([0.0, 1.0, 0.5, 16, 64]), min_size=2, max_size=3),
    st.just({}),
    st.just([]),
    st.dictionaries(st.sampled_from(["a", "radius", "position"]), numbers, max_size=2),
)


def mutate(base: dict, edits) -> dict:
    d = copy.deepcopy(base)
    for path, delete, value in edits:
        node = d
        for key in path[:-1]:
            if isinstance(node, dict) and key in node:
                node = node[key]
            elif isinstance(node, list) and isinstance(key, int) and key < len(node):
                node = node[key]
            else:
                node = None
                break
        if not isinstance(node, dict):
            continue
        if delete:
            node.pop(path[-1], None)
        else:
            node[path[-1]] = value
    return d


def edits_for(paths):
    return st.lists(st.tuples(st.sampled_from(paths), st.booleans(), values), min_size=0, max_size=4)


def write(name: str, text: str) -> Path:
    path = WORK / name
    path.write_text(text)
    return path


SMALL = load_display("test-small")


def exercise_scene(scene: Scene) -> None:
    """What the renderer does with a loaded scene before any GL call."""
    try:
        rig = resolve_rig(scene, SMALL)
    except HrtglError:
        return
    cams = CameraArray(scene.camera, rig)
    assert np.isfinite(cams.view_records()).all()
    if sum(primitive_triangles(o.primitive, dict(o.params)) for o in scene.objects if o.primitive) > 5_000:
        return   # the loader's bound is 50 M triangles per object; don't build big ones here
    try:
        meshes = [build_mesh(o) for o in scene.objects]
    except HrtglError:
        return
    for m in meshes:
        assert np.isfinite(m.positions).all() and np.isfinite(m.normals).all()
    try:
        check_in_view(scene, meshes, cams)
    except HrtglError:
        pass


@settings(max_examples=examples(300), **SETTINGS)
@given(edits_for(SCENE_PATHS))
def test_scene_loader_only_clear_errors(edits):
    path = write("scene.toml", to_toml(mutate(BASE_SCENE, edits)))
    try:
        scene = load_scene(path)
    except HrtglError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
        return
    assert isinstance(scene, Scene)
    exercise_scene(scene)


@settings(max_examples=examples(100), **SETTINGS)
@given(st.text(alphabet=st.sampled_from(list("[]{}=\"',.#\n -_abcdefgijklmnoprstuvwxyz0123456789")), max_size=80))
def test_scene_text_only_clear_errors(text):
    path = write("text.toml", text)
    try:
        load_scene(path)
    except HrtglError as exc:
        assert str(path) in str(exc)


BASE_PROFILE = tomllib.loads((Path(__file__).parent.parent / "hrtgl/displays/test-small.toml").read_text())
PROFILE_PATHS = (
    [("name",), ("panel",), ("lens",), ("views",), ("extra",)]
    + [("panel", k) for k in ("width", "height", "pixel_pitch_mm", "subpixel_order", "depth")]
    + [("lens", k) for k in ("period_subpixels", "slant_subpixels_per_row", "slant_deg", "offset_subpixels",
                             "invert", "lens_pitch_mm", "viewing_distance_mm", "focal_length_mm")]
    + [("views", k) for k in ("count", "viewing_angle", "spacing_mm", "distance_mm", "view_size", "refs")]
)


@settings(max_examples=examples(200), **SETTINGS)
@given(edits_for(PROFILE_PATHS))
def test_display_loader_only_clear_errors(edits):
    path = write("profile.toml", to_toml(mutate(BASE_PROFILE, edits)))
    try:
        d = load_display(path)
    except HrtglError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
        return
    assert 1 <= d.width <= 16384 and 1 <= d.height <= 16384 and d.period > 0 and abs(d.slant) < d.period
    col, row = d.phase_tables()
    assert np.isfinite(col).all() and np.isfinite(row).all()
    # in [0, 1]: np.mod(-1e-17, 1.0) is 1.0, which the map folds to view 0 like phase 0 (checked next)
    assert (col >= 0).all() and (col <= 1).all() and (row >= 0).all() and (row <= 1).all()
    rows = np.arange(min(d.height, 64))
    views = d.view_map(d.views, rows)
    assert views.min() >= 0 and views.max() < d.views
    try:
        d.check_views(d.views)
    except HrtglError as exc:
        assert "views without subpixels" in str(exc)


# ------------------------------------------------------------------ camera math


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


coords = st.floats(-50.0, 50.0)
vectors = st.tuples(coords, coords, coords)


@st.composite
def cameras_and_rigs(draw):
    pos = np.array(draw(vectors))
    direction = np.array(draw(vectors))
    assume(np.linalg.norm(direction) > 1e-2)
    up = np.array(draw(vectors))
    assume(np.linalg.norm(np.cross(unit(direction), up)) > 1e-2)
    near = draw(st.floats(1e-3, 10.0))
    far = near * draw(st.floats(1.01, 1e6))
    cam = Camera(position=tuple(pos), target=tuple(pos + direction), up=tuple(up),
                 fov_y=draw(st.floats(1.0, 170.0)), near=near, far=far)
    n = draw(st.integers(1, 200))
    d_h = near * draw(st.floats(1.0001, 1e4))
    angle = draw(st.floats(0.0, 170.0))
    size = (draw(st.integers(16, 2048)), draw(st.integers(16, 2048)))
    assume(n * size[0] * size[1] * 4 <= MAX_TEXTURE_BYTES)   # a Rig refuses view arrays over the GL limit
    rig = Rig(views=n, refs=draw(st.integers(1, min(n, 8))), zero_parallax=d_h,
              spacing=spacing_from_angle(angle, d_h, n), viewing_angle=angle, view_size=size)
    return cam, rig


def cancellation(cam, cams) -> float:
    """Absolute float64 error of view depth. CameraArray.view_matrix builds camera n's
    look-at from eye + shift and target + shift, so the viewing direction loses
    eps |eye| / |target - position| of its precision and depth eps |eye|^2 / |target - position|:
    negligible unless the cameras sit far from the origin compared with the target distance."""
    eye = np.linalg.norm(cams.position) + np.abs(cams.offsets).max()
    dist = np.linalg.norm(np.subtract(cam.target, cam.position))
    return 8 * np.finfo(np.float64).eps * (eye + dist) ** 2 / dist


@settings(max_examples=examples(200), **SETTINGS)
@given(cameras_and_rigs(), st.floats(-1.0, 1.0), st.floats(-1.0, 1.0))
def test_zpp_points_project_identically(cr, a, b):
    cam, rig = cr
    cams = CameraArray(cam, rig)
    p = cams.position + rig.zero_parallax * cams.forward + a * cams.half_w * cams.right + b * cams.half_h * cams.up
    views = sorted({0, rig.views - 1, rig.views // 2})
    pix = np.array([cams.project(v, [p])[0][0] for v in views])
    tol = 1e-6 * max(rig.view_size) * (1.0 + rig.spacing * rig.views / cams.half_w)
    assert np.allclose(pix, pix[0], atol=tol), (pix, tol)
    # and it lands where the centre camera's window puts it
    assert np.allclose(pix[0], [(a + 1) / 2 * rig.view_size[0], (b + 1) / 2 * rig.view_size[1]], atol=tol)


@settings(max_examples=examples(200), **SETTINGS)
@given(cameras_and_rigs(), st.floats(0.0, 1.0), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_disparity_formula_and_rows(cr, t, a, b):
    """Between any two views, a point at depth z moves by dx (1 - d_h / z) W / w_zpp pixels
    along its row and not at all across rows (parallel cameras, shared ZPP window)."""
    cam, rig = cr
    assume(rig.views >= 2)
    cams = CameraArray(cam, rig)
    z = cam.near * (cam.far / cam.near) ** t                     # anywhere in [near, far], log-uniform
    p = cams.position + z * cams.forward + (a * cams.right * cams.half_w + b * cams.up * cams.half_h) * z / rig.zero_parallax
    i, j = 0, rig.views - 1
    pi, zi = cams.project(i, [p])
    pj, zj = cams.project(j, [p])
    z_tol = 1e-9 * z + cancellation(cam, cams)
    assert abs(zi[0] - z) <= z_tol and abs(zj[0] - z) <= z_tol, (zi, zj, z)
    dx = cams.offsets[j] - cams.offsets[i]
    expected = cams.disparity_px(z, dx)
    px_tol = 1e-7 * max(1.0, abs(float(expected)), max(rig.view_size)) * (1 + cancellation(cam, cams) / z)
    assert math.isclose(pj[0, 0] - pi[0, 0], float(expected), abs_tol=px_tol), (pj, pi, expected)
    assert math.isclose(pj[0, 1], pi[0, 1], abs_tol=px_tol)
    # nearer than the ZPP moves against the camera, farther with it
    if dx > 0 and abs(z - rig.zero_parallax) > 1e-6 * rig.zero_parallax:
        assert (pj[0, 0] - pi[0, 0] > 0) == (z > rig.zero_parallax) or abs(expected) < 1e-6


@settings(max_examples=examples(200), **SETTINGS)
@given(cameras_and_rigs())
def test_array_layout_and_depth(cr):
    cam, rig = cr
    cams = CameraArray(cam, rig)
    assert np.allclose(cams.offsets, -cams.offsets[::-1], atol=1e-12 * (1 + abs(cams.offsets).max()))
    if rig.views > 1:
        assert np.allclose(np.diff(cams.offsets), rig.spacing)
        assert math.isclose(angle_from_spacing(rig.spacing, rig.zero_parallax, rig.views), rig.viewing_angle,
                            abs_tol=1e-6)
    refs = reference_indices(rig.views, rig.refs)
    assert len(set(refs)) == rig.refs and list(refs) == sorted(refs)
    assert all(0 <= r < rig.views for r in refs)
    if rig.refs > 1:
        assert refs[0] == 0 and refs[-1] == rig.views - 1
    ranks = cams.reference_ranks()
    assert all(sorted(row) == list(range(rig.refs)) for row in ranks)
    # reversed-Z: near -> 1, far -> 0, monotonic in between, the same in every view
    zs = np.geomspace(cam.near, cam.far, 7)
    pts = cams.position + np.outer(zs, cams.forward)
    for v in sorted({0, rig.views - 1}):
        clip = np.c_[pts, np.ones(len(pts))] @ cams.view_projection(v).T
        d = clip[:, 2] / clip[:, 3]
        # |dd/dz| <= far / ((far - near) near) over [near, far]
        tol = 1e-9 + 2 * cancellation(cam, cams) * cam.far / ((cam.far - cam.near) * cam.near)
        assert math.isclose(d[0], 1.0, abs_tol=tol) and math.isclose(d[-1], 0.0, abs_tol=tol), (d, tol)
        assert np.all(np.diff(d) < 0)
    assert np.isfinite(cams.view_records()).all()
