"""Scene loading: the shipped scenes, and clear errors naming file and key."""
import pytest

from helpers import MINIMAL_SCENE, SCENES, write_scene
from hrtgl.errors import HrtglError
from hrtgl.meshes import build_mesh
from hrtgl.scene import load_scene

SHIPPED = sorted(SCENES.glob("*.toml"))


def test_minimal_scene(tmp_path):
    s = load_scene(write_scene(tmp_path, MINIMAL_SCENE))
    assert s.name == "scene" and len(s.lights) == 1 and len(s.objects) == 1
    assert s.objects[0].material.diffuse == (0.8, 0.4, 0.2)
    assert s.rig.views is None and s.turntable is None


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenes_load(path):
    s = load_scene(path)
    assert s.objects and s.lights


def test_shipped_scene_triangle_classes():
    tris = {p.stem: sum(build_mesh(o).triangles for o in load_scene(p).objects) for p in SHIPPED}
    assert 800 <= tris["knot"] <= 1500            # the seed's "monkey" class (948)
    assert 80_000 <= tris["bumpy"] <= 150_000     # "heart" class (124 K)
    assert 1_300_000 <= tris["city"] <= 1_700_000 # "buildings" class (1.5 M)


@pytest.mark.parametrize("edit,match", [
    (("[camera]", "[camera]\nbogus = 1"), r"\[camera\]: unknown key 'bogus'"),
    (("fov_y = 40.0", "fov_y = 180.0"), r"\[camera\] fov_y = 180.0: must be > 0 and < 180"),
    (("fov_y = 40.0", "fov_y = 0"), r"fov_y = 0: must be > 0"),
    (("fov_y = 40.0", 'fov_y = "wide"'), r"fov_y = 'wide': must be a number, got str"),
    (("far = 50.0", "far = 0.25"), r"\[camera\] far = 0.25: must be greater than near \(0.5\)"),
    (("radius = 1.0", "radius = -1.0"), r"objects\[0\]\.params\] radius = -1.0: must be >= 1e-06"),
    (('primitive = "icosphere"', 'primitive = "teapot"'), r"primitive = 'teapot': must be one of"),
    (("diffuse = [0.8, 0.4, 0.2]", "diffuse = [0.8, 0.4]"), r"diffuse = \[0.8, 0.4\]: must be an array of 3"),
    (("diffuse = [0.8, 0.4, 0.2]", "diffuse = [0.8, 0.4, 2.0]"), r"each component must be in \[0, 1\]"),
    (("[[lights]]", "[rig]\nzero_parallax = 0.1\n[[lights]]"), r"zero_parallax = 0.1: must be greater than"),
    (("[[lights]]", "[rig]\nviews = 4\nrefs = 8\n[[lights]]"), r"refs = 8: must be at most views \(4\)"),
])
def test_errors_name_key_and_range(tmp_path, edit, match):
    text = MINIMAL_SCENE.replace(*edit)
    assert text != MINIMAL_SCENE
    path = write_scene(tmp_path, text)
    with pytest.raises(HrtglError, match=match) as info:
        load_scene(path)
    assert str(path) in str(info.value)


def test_missing_file_and_syntax(tmp_path):
    with pytest.raises(HrtglError, match=r"nope.toml: scene file not found"):
        load_scene(tmp_path / "nope.toml")
    with pytest.raises(HrtglError, match="TOML syntax error"):
        load_scene(write_scene(tmp_path, "[camera\nposition = 1"))


def test_missing_mesh_file(tmp_path):
    text = MINIMAL_SCENE.replace('primitive = "icosphere"\nparams = { radius = 1.0, subdivisions = 3 }',
                                 'mesh = "missing.obj"')
    scene = load_scene(write_scene(tmp_path, text))
    with pytest.raises(HrtglError, match=r"missing.obj: mesh file not found"):
        build_mesh(scene.objects[0])


def test_obj_mesh_file(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    text = MINIMAL_SCENE.replace('primitive = "icosphere"\nparams = { radius = 1.0, subdivisions = 3 }',
                                 'mesh = "tri.obj"')
    mesh = build_mesh(load_scene(write_scene(tmp_path, text)).objects[0])
    assert mesh.triangles == 1
    assert abs(abs(mesh.normals[0, 2]) - 1.0) < 1e-6


def test_turntable(tmp_path):
    text = MINIMAL_SCENE + "\n[animation]\nframes = 10\nturntable_degrees_per_frame = 90.0\n"
    s = load_scene(write_scene(tmp_path, text))
    m = s.object_matrix(s.objects[0], 1)
    assert abs(m[0, 2] - 1.0) < 1e-12  # 90 degrees about +Y maps +Z to +X
