"""Warnings before a known failure (hrtgl/preflight.py): checked on the scene, rig and meshes
alone (no GL), then once through the command line (stderr, --quiet, render.json, compare --json)."""
import json
import math

import numpy as np
import pytest

from helpers import MINIMAL_SCENE, SCENES, write_scene
from hrtgl import preflight
from hrtgl.cameras import CameraArray, resolve_rig
from hrtgl.cli import main
from hrtgl.display import load_display
from hrtgl.fit import fit_scene
from hrtgl.meshes import build_mesh
from hrtgl.scene import load_scene
from hrtgl.sweeps import depth_range_scene

SMALL = ["--display", "test-small", "--views", "4", "--view-size", "64x48"]


def warnings_for(scene, display="test-small", frames=None, **rig):
    display = load_display(display)
    meshes = [build_mesh(o) for o in scene.objects]
    frames = range(scene.frames) if frames is None else frames
    return preflight.check(scene, display, resolve_rig(scene, display, **rig), meshes, frames)


def knot_with_camera(tmp_path, position, target, near=0.5):
    text = (SCENES / "knot.toml").read_text()
    old = "position = [0.0, 0.6, 6.0]\ntarget = [0.0, 0.0, 0.0]"
    assert old in text
    text = text.replace(old, f"position = {list(position)}\ntarget = {list(target)}").replace("near = 0.5",
                                                                                             f"near = {near}")
    return load_scene(write_scene(tmp_path, text, "knot-camera.toml"))


# the knot's tube passes through (1.1, 0, 0) (the centre line of its p=2, q=3 torus knot, scale 1.1)
INSIDE = ((1.1, 0.0, 0.0), (1.1, 0.0, -5.0), 0.05)


def test_camera_inside_a_model_warns(tmp_path):
    found = warnings_for(knot_with_camera(tmp_path, *INSIDE), frames=range(1))
    near = [w for w in found if "between neighbouring references" in w]
    assert len(near) == 1 and near[0].startswith("the camera is inside 'knot' (a closed mesh): geometry at depth 0.05")
    assert "more than the 256-pixel view width" in near[0] and "move [camera] position out of it" in near[0], found
    assert all("\n" not in w for w in found)
    # just outside the tube (radius 0.31) the nearest geometry is as near, but no mesh holds the camera
    outside = warnings_for(knot_with_camera(tmp_path, (1.1, 0.0, 0.4), (1.1, 0.0, -5.0), 0.05), frames=range(1))
    near = [w for w in outside if "between neighbouring references" in w]
    assert len(near) == 1 and near[0].startswith("geometry at depth") and "move the camera back" in near[0]


def test_camera_in_a_room_is_no_failure(tmp_path):
    """Inside a closed box 40 units across, its walls far from the rig: nothing to warn of."""
    room = MINIMAL_SCENE.replace("far = 50.0", "far = 100.0") + (
        '\n[[objects]]\nname = "room"\nprimitive = "box"\nparams = { extents = [40.0, 40.0, 40.0] }\n')
    scene = load_scene(write_scene(tmp_path, room))
    cams = CameraArray(scene.camera, resolve_rig(scene, load_display("test-small")))
    meshes = [build_mesh(o) for o in scene.objects]
    assert preflight.camera_inside(scene, meshes, cams) == ["room"]
    assert warnings_for(scene) == []


@pytest.mark.parametrize("name", ["knot", "spheres", "bumpy", "materials", "deep"])
def test_shipped_scenes_do_not_warn(name):
    """Every frame of their animations, at the test profile; and (but deep, whose thin poles
    stand 1.96 units from the eye with d_h = 6) at the 8K profile's rig too."""
    scene = load_scene(SCENES / f"{name}.toml")
    assert warnings_for(scene) == []
    if name != "deep":
        assert warnings_for(scene, "seed-8k") == []


def test_depth_range_warning_names_fit():
    """The failure sweeps' depth-range scene (a sphere 3 cm from the eye, d_h = 1, a wall 9 km
    away) warns, and names --fit; fitted, it does not."""
    scene = depth_range_scene()
    found = warnings_for(scene)
    depth = [w for w in found if "comfortable" in w]
    assert len(depth) == 1 and "--fit" in depth[0] and "far outside its comfortable range" in depth[0], found
    fitted, _ = fit_scene(scene, load_display("test-small"))
    assert not any("comfortable" in w for w in warnings_for(fitted)), warnings_for(fitted)


def test_depth_range_warning_alone(tmp_path):
    """The MINIMAL sphere at 4..6 with the zero-parallax plane at 30 moves (1 - 30/4) / q pixels
    per view, about 38 at the test rig: past MAX_VIEW_SHIFT (16), while its 5-view reference
    gap moves it less than the view width: only the depth warning."""
    scene = load_scene(write_scene(tmp_path, MINIMAL_SCENE + "\n[rig]\nzero_parallax = 30.0\n"))
    found = warnings_for(scene)
    assert len(found) == 1 and "comfortable" in found[0] and "--fit" in found[0], found
    assert warnings_for(scene, zero_parallax=5.0) == []


def test_frustum_depth_range_matches_sampled_points():
    """The clipped extremes bound, and are approached by, points sampled on the triangles that lie
    inside some view's frustum (the knot: 1,026 triangles over a floor larger than the views)."""
    scene = load_scene(SCENES / "knot.toml")
    display = load_display("test-small")
    rig = resolve_rig(scene, display)
    meshes = [build_mesh(o) for o in scene.objects]
    cams = CameraArray(scene.camera, rig)
    lo, hi = preflight.frustum_depth_range(scene, meshes, cams)
    rng = np.random.default_rng(1)
    best_lo, best_hi = math.inf, -math.inf
    for obj, mesh in zip(scene.objects, meshes):
        m = scene.object_matrix(obj, 0)
        tri = (mesh.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3])[mesh.indices.astype(np.int64)]
        w = rng.dirichlet((1, 1, 1), size=(len(tri), 400))                          # (F, 400, 3)
        pts = np.einsum("fsk,fkj->fsj", w, tri).reshape(-1, 3)
        clip = np.stack([np.c_[pts, np.ones(len(pts))] @ cams.view_projection(n).T for n in range(rig.views)])
        x, y, z, ww = np.moveaxis(clip, -1, 0)
        inside = ((np.abs(x) <= ww) & (np.abs(y) <= ww) & (z >= 0) & (z <= ww)).any(0)
        depth = (pts[inside] - cams.position) @ cams.forward
        best_lo, best_hi = min(best_lo, depth.min()), max(best_hi, depth.max())
    assert lo <= best_lo + 1e-9 and hi >= best_hi - 1e-9, (lo, best_lo, hi, best_hi)
    assert best_lo - lo < 0.02 * lo and hi - best_hi < 0.02 * hi, (lo, best_lo, hi, best_hi)


def test_point_inside_closed_and_open_meshes():
    sphere = build_mesh(load_scene(SCENES / "spheres.toml").objects[0])   # an icosphere of radius 0.7
    tri = sphere.positions.astype(np.float64)[sphere.indices.astype(np.int64)]
    assert preflight.point_inside(tri, (0.0, 0.0, 0.0)) and preflight.point_inside(tri, (0.3, -0.2, 0.4))
    assert not preflight.point_inside(tri, (0.0, 0.0, 0.9)) and not preflight.point_inside(tri, (2.0, 0.0, 0.0))
    floor = np.array([[[-1, 0, -1], [1, 0, -1], [1, 0, 1]], [[-1, 0, -1], [1, 0, 1], [-1, 0, 1]]], float)
    assert not preflight.point_inside(floor, (0.1, -0.5, 0.2))   # below an open floor: one ray crosses it


# ----------------------------------------------------------------- the command line


def run_main(argv, capsys):
    rc = main([str(a) for a in argv])
    return rc, capsys.readouterr().err


def test_render_prints_records_and_quiet_silences(tmp_path, capsys):
    scene = knot_with_camera(tmp_path, *INSIDE).path
    rc, err = run_main(["render", scene, *SMALL, "--out", tmp_path / "a"], capsys)
    lines = [line for line in err.splitlines() if line.startswith("hrtgl: warning: ")]
    record = json.loads((tmp_path / "a" / "render.json").read_text())
    assert rc == 0 and record["warnings"] and lines == [f"hrtgl: warning: {w}" for w in record["warnings"]], err
    assert any("inside 'knot'" in w for w in record["warnings"])
    rc, err = run_main(["render", scene, *SMALL, "--out", tmp_path / "b", "--quiet"], capsys)
    assert rc == 0 and "warning" not in err, err
    assert json.loads((tmp_path / "b" / "render.json").read_text())["warnings"] == record["warnings"]
    # a scene that does not warn records an empty list
    rc, err = run_main(["render", SCENES / "knot.toml", *SMALL, "--out", tmp_path / "c"], capsys)
    assert rc == 0 and "warning" not in err
    assert json.loads((tmp_path / "c" / "render.json").read_text())["warnings"] == []


def test_compare_json_carries_the_warnings(tmp_path, capsys):
    scene = write_scene(tmp_path, MINIMAL_SCENE + "\n[rig]\nzero_parallax = 30.0\n")
    rc, err = run_main(["compare", scene, *SMALL, "--json", tmp_path / "c.json", "--quiet"], capsys)
    data = json.loads((tmp_path / "c.json").read_text())
    assert rc == 0 and "warning" not in err and len(data["warnings"]) == 1 and "--fit" in data["warnings"][0]
